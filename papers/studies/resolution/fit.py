"""The floor fit of README.md: for each h, least squares of the signed relative error against
(h/L)^2, error = B + A (h/L)^2, and the order of (error - B) in L."""
import csv
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
for problem in ["sound", "shear"]:
    rows = list(csv.DictReader(open(HERE / problem / "results.csv")))
    print(problem)
    for h in sorted({r["h"] for r in rows}, key=float):
        rs = [r for r in rows if r["h"] == h]
        L = np.array([float(r["cells_per_wavelength"]) for r in rs])
        signed = np.array([(float(r["probe_rate"]) - float(r["probe_expected"])) / float(r["probe_expected"]) for r in rs])
        design = np.vstack([np.ones_like(L), (float(h) / L) ** 2]).T
        (floor, coefficient), *_ = np.linalg.lstsq(design, signed, rcond=None)
        order = -np.polyfit(np.log(L), np.log(np.abs(signed - floor)), 1)[0]
        worst = np.max(np.abs(signed - design @ [floor, coefficient]))
        print(f"  h = {h}: B = {100 * floor:+.3f}%, A = {coefficient:.3f}, order of error - B = {order:.2f}, "
              f"largest residual {100 * worst:.3f}%, density_sum_error {100 * float(rs[0]['density_sum_error']):.3f}%")
