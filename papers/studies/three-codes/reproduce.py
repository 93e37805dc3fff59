#!/usr/bin/env python3
"""Three codes on one chart (issue 13): the 2D Lucy fluid run by isomorph's MD engine, its SPAM
engine (the Lucy fluid's SPAM twin) and LAMMPS (`pair_style table`, the deck from
`isomorph export-lammps`, its table rewritten at N points: the table resolution is an accuracy
axis of its own), all velocity Verlet, against one reference (isomorph MD, RK4, dt = 0.005).

For each code and time step, and for LAMMPS each table length N:
  trajectory error  rms minimum-image position difference from the reference at t = duration,
                    in lattice spacings;
  energy error      max over the thermo samples (every 10 steps) of |E(t) - E(0)| / |E(0)|, each
                    code's own energies;
  cost              force evaluations (= steps: velocity Verlet evaluates once a step) x N atoms
                    per unit time (deterministic), and the loop's wall seconds per unit time
                    (isomorph's summary `seconds`, LAMMPS's "Loop time"; noisy, shared machine).
and the difference of each code from isomorph MD at the same dt (the same map: what is left is
the table's interpolation error and summation order).

Writes results.csv, results.json, error_cost.png, energy_cost.png, table.png into --out.

  PY=$(bash validation/setup.sh | tail -1)
  ISOMORPH_BIN=target/release/isomorph $PY papers/studies/three-codes/reproduce.py --out papers/studies/three-codes
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(ROOT / "validation"))

import lammps_check as lc  # noqa: E402  (the validation's readers and LAMMPS runner)

H = 3.0


def lucy_table(path: Path, n: int, h: float = H, mass: float = 1.0) -> None:
    """A `pair_style table` file for phi = m^2 w(r), RSQ spacing from r = 1e-6 to h, N points
    (the format `isomorph export-lammps` writes, at another N)."""
    c = 5.0 / (math.pi * h * h)
    rlo = 1e-6
    rsq = np.linspace(rlo * rlo, h * h, n)
    r = np.sqrt(rsq)
    r[0] = rlo
    x = r / h
    e = mass * mass * c * (1 + 3 * x) * (1 - x) ** 3
    f = mass * mass * 12.0 * c * x * (1 - x) ** 2 / h
    with open(path, "w") as fh:
        fh.write(f"# Lucy pair potential phi = m^2 w(r), h = {h}, RSQ, N = {n} (three-codes study)\n\n")
        fh.write(f"LUCY_1_1\nN {n} RSQ {rlo} {h}\n\n")
        for i in range(n):
            fh.write(f"{i + 1} {float(r[i])!r} {float(e[i])!r} {float(f[i])!r}\n")


def set_args(sets: list[str]) -> list[str]:
    out: list[str] = []
    for s in sets:
        out += ["--set", s]
    return out


def energy_error(totals: np.ndarray) -> float:
    return float(np.max(np.abs(totals - totals[0])) / abs(totals[0]))


def run_isomorph(binary: Path, sets: list[str], work: Path) -> dict:
    out = work / "run"
    if out.exists():
        shutil.rmtree(out)
    scene = work / "lucy.json"
    if not scene.exists():
        shown = lc.isomorph(binary, ["scene", "lucy"])
        if shown.returncode != 0:
            raise SystemExit(f"isomorph scene lucy failed:\n{shown.stderr}")
        scene.write_text(shown.stdout)
    r = lc.isomorph(binary, ["--threads", "1", "run", str(scene), "--out", str(out), "--json", *set_args(sets)])
    if r.returncode != 0:
        raise SystemExit(f"isomorph run {' '.join(sets)} failed:\n{r.stderr}")
    summary = json.loads(r.stdout)
    final = lc.read_extxyz(out / "final.xyz")[-1]
    totals = np.array([t["total"] for t in summary["thermo"]])
    return {"positions": final["pos"][:, :2], "lengths": np.diag(final["lattice"])[:2],
            "energy_error": energy_error(totals), "seconds": summary["seconds"]}


def run_lammps(binary: Path, sets: list[str], table_n: int, work: Path) -> dict:
    deck = work / f"lammps_{table_n}"
    lc.export(binary, "lucy", deck, sets)
    lucy_table(deck / "lucy.table", table_n)
    text = (deck / "in.isomorph").read_text()
    text = text.replace("pair_style table linear 100000", f"pair_style table linear {table_n}")
    (deck / "in.isomorph").write_text(text)
    lc.run_lammps(deck, 1)
    log = lc.read_lammps_log(deck / "log.lammps")
    loop = next(line for line in (deck / "log.lammps").read_text().splitlines() if line.startswith("Loop time"))
    frame = lc.read_lammps_dump(deck / "dump.lammpstrj")[-1]
    lengths = frame["bounds"][:2, 1] - frame["bounds"][:2, 0]
    positions = np.stack([frame["x"], frame["y"]], axis=1) - frame["bounds"][:2, 0]
    return {"positions": positions, "lengths": lengths, "energy_error": energy_error(log["TotEng"]),
            "seconds": float(loop.split()[3])}


def rms_difference(a: dict, b: dict, spacing: float) -> float:
    d = lc.min_image(a["positions"] - b["positions"], a["lengths"], [True, True])
    return float(np.sqrt(np.mean(np.sum(d * d, axis=1))) / spacing)


def study(binary: Path, n: int, duration: float, dts: list[float], tables: list[int], work: Path,
          log=print) -> dict:
    base = [f"n={n}", "output.formats=[\"extxyz\"]", "output.thermo_every=10"]

    def sets(dt: float, integrator: str = "velocity-verlet", engine: str = "md") -> list[str]:
        steps = round(duration / dt)
        return [*base, f"dt={dt}", f"steps={steps}", f"integrator={integrator}", f"engine={engine}",
                f"output.every={steps}"]

    reference = run_isomorph(binary, sets(0.005, "rk4"), work)
    count = len(reference["positions"])
    spacing = math.sqrt(float(np.prod(reference["lengths"])) / count)
    rows = []
    for dt in dts:
        steps = round(duration / dt)
        md = run_isomorph(binary, sets(dt), work)
        runs = [("isomorph MD", None, md), ("isomorph SPAM", None, run_isomorph(binary, sets(dt, engine="spam"), work))]
        for table_n in tables:
            runs.append(("LAMMPS", table_n, run_lammps(binary, sets(dt), table_n, work)))
        for code, table_n, r in runs:
            row = {
                "code": code, "table_n": table_n, "dt": dt, "steps": steps, "n_particles": count,
                "trajectory_error": rms_difference(r, reference, spacing),
                "difference_from_md": rms_difference(r, md, spacing),
                "energy_error": r["energy_error"],
                "evaluations_per_time": steps / duration,
                "atom_evaluations_per_time": count * steps / duration,
                "seconds_per_time": r["seconds"] / duration,
            }
            rows.append(row)
            log(f"  {code}{'' if table_n is None else f' N={table_n}'} dt={dt}: trajectory {row['trajectory_error']:.3e}, "
                f"from MD {row['difference_from_md']:.3e}, energy {row['energy_error']:.3e}, {row['seconds_per_time']:.4f} s/time")
    return {"n_particles": count, "duration": duration, "dts": dts, "tables": tables,
            "reference": "isomorph MD, RK4, dt = 0.005", "spacing": spacing, "runs": rows}


def label(row: dict) -> str:
    return row["code"] if row["table_n"] is None else f"LAMMPS table N={row['table_n']}"


def slope(xs, ys) -> float:
    return float(np.polyfit(np.log(xs), np.log(ys), 1)[0])


def summarise(results: dict) -> dict:
    """The orders in dt of each curve, and the table error against N."""
    curves: dict[str, list[dict]] = {}
    for row in results["runs"]:
        curves.setdefault(label(row), []).append(row)
    orders = {}
    for name, rows in curves.items():
        dts = [r["dt"] for r in rows]
        if len(set(dts)) >= 2:
            orders[name] = {"trajectory": slope(dts, [r["trajectory_error"] for r in rows]),
                            "energy": slope(dts, [r["energy_error"] for r in rows])}
    dt_min = min(results["dts"])
    table = sorted((r["table_n"], r["difference_from_md"]) for r in results["runs"]
                   if r["table_n"] is not None and r["dt"] == dt_min)
    table_order = slope([t[0] for t in table], [t[1] for t in table]) if len(table) >= 2 else None
    return {"orders_in_dt": orders, "table_difference_at_smallest_dt": table, "table_order": table_order}


def charts(results: dict, out: Path) -> list[str]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    curves: dict[str, list[dict]] = {}
    for row in results["runs"]:
        curves.setdefault(label(row), []).append(row)
    styles = {"isomorph MD": ("tab:blue", "o", "-"), "isomorph SPAM": ("tab:orange", "s", "--")}
    greens = ["#1b5e20", "#388e3c", "#66bb6a", "#a5d6a7", "#c8e6c9"]
    files = []
    for metric, file, what in [("trajectory_error", "error_cost.png", "trajectory error at t = duration (spacings)"),
                               ("energy_error", "energy_cost.png", "energy error max |E - E0| / |E0|")]:
        fig, axes = plt.subplots(1, 2, figsize=(13, 5.2))
        for ax, cost, cost_label in [(axes[0], "atom_evaluations_per_time", "atom force evaluations per unit time"),
                                     (axes[1], "seconds_per_time", "loop wall seconds per unit time (1 core, noisy)")]:
            k = 0
            for name, rows in curves.items():
                colour, marker, line = styles.get(name, (None, "^", ":"))
                if colour is None:
                    colour = greens[k % len(greens)]
                    k += 1
                rows = sorted(rows, key=lambda r: -r["dt"])  # a curve joins its time steps in order
                ax.plot([r[cost] for r in rows], [max(r[metric], 1e-17) for r in rows], line, marker=marker,
                        color=colour, label=name)
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel(cost_label)
            ax.set_ylabel(what)
            ax.grid(True, which="both", alpha=0.3)
        axes[0].legend(fontsize=8)
        fig.suptitle(f"Lucy fluid, N = {results['n_particles']}, velocity Verlet, t = {results['duration']}: "
                     f"{what.split(' (')[0]} against cost")
        fig.tight_layout()
        fig.savefig(out / file, dpi=90)
        plt.close(fig)
        files.append(file)
    table = results["summary"]["table_difference_at_smallest_dt"]
    if table:
        fig, ax = plt.subplots(figsize=(6.5, 4.8))
        ax.loglog([t[0] for t in table], [t[1] for t in table], "o-", color="tab:green",
                  label=f"LAMMPS - isomorph MD (slope {results['summary']['table_order']:.2f})")
        ax.set_xlabel("table points N (pair_style table linear N, RSQ)")
        ax.set_ylabel("rms position difference from isomorph MD (spacings)")
        ax.set_title(f"the table's own error, dt = {min(results['dts'])}")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
        fig.tight_layout()
        fig.savefig(out / "table.png", dpi=90)
        plt.close(fig)
        files.append("table.png")
    return files


def write(results: dict, out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    (out / "results.json").write_text(json.dumps(results, indent=2) + "\n")
    keys = list(results["runs"][0].keys())
    with open(out / "results.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for row in results["runs"]:
            w.writerow({k: ("" if row[k] is None else row[k]) for k in keys})


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", type=Path, default=Path(__file__).resolve().parent)
    p.add_argument("--n", type=int, default=400, help="particles (the built-in lucy scene's n)")
    p.add_argument("--duration", type=float, default=2.0)
    p.add_argument("--dt", type=float, nargs="+", default=[0.1, 0.05, 0.025])
    p.add_argument("--tables", type=int, nargs="+", default=[300, 1000, 3000, 10000, 100000])
    p.add_argument("--no-charts", action="store_true")
    p.add_argument("--replot", action="store_true", help="redraw the charts from --out/results.json only")
    args = p.parse_args(argv)
    if args.replot:
        results = json.loads((args.out / "results.json").read_text())
        results["charts"] = charts(results, args.out)
        write(results, args.out)
        return 0
    binary = lc.find_binary(quiet=True)
    with tempfile.TemporaryDirectory(prefix="three-codes-") as tmp:
        results = study(binary, args.n, args.duration, args.dt, args.tables, Path(tmp))
    results["summary"] = summarise(results)
    write(results, args.out)
    if not args.no_charts:
        results["charts"] = charts(results, args.out)
        write(results, args.out)
    print(json.dumps(results["summary"], indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
