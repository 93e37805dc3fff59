#!/usr/bin/env python3
"""isomorph against LAMMPS: the same 2D workload, timed back to back on this machine.

Workload (both codes): triangular lattice at number density 1, h = 3, m = 1, kT = 0.01,
dt = 0.01, skin 0.3, velocity Verlet. isomorph times `isomorph bench` (MD and SPAM, Lucy and
embedded-atom models, full list on 1 and 2 threads, half list on 1); LAMMPS times
`pair_style table` (Lucy MD), `eam/alloy` (embedded-atom MD) and the SPH package, on 1 core
and with 2 OpenMP threads for the table.

    python3 validation/speed_vs_lammps.py --n 20000            # prints a table, writes JSON
"""
import argparse
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def isomorph_bench(binary, n, models, threads, lst, steps):
    out = subprocess.run(
        [binary, "bench", "--json", "--model", ",".join(models), "--n", str(n),
         "--bench-threads", ",".join(map(str, threads)), "--list", lst, "--steps", str(steps)],
        check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def lammps_bench(style, n, threads):
    cmd = [sys.executable, os.path.join(HERE, "lammps_bench.py"), "--style", style, "--n", str(n),
           "--repeat", "3", "--target-seconds", "4", "--threads", str(threads)]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    # One JSON object, possibly indented over several lines.
    return json.loads(out[out.index("{"):])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=20000, help="particles (default 20000)")
    ap.add_argument("--steps", type=int, default=300, help="isomorph timed steps (default 300)")
    ap.add_argument("--out", default=os.path.join(ROOT, "target", "speed_vs_lammps.json"))
    ap.add_argument("--binary", default=os.environ.get("ISOMORPH_BIN", os.path.join(ROOT, "target", "release", "isomorph")))
    args = ap.parse_args()
    rows = []
    for r in isomorph_bench(args.binary, args.n, ["lucy", "eam"], [1, 2], "full", args.steps):
        rows.append(("isomorph", f"{r['model']} {r['engine']} full list", r["threads"], r["n_particles"], r["atom_steps_per_second"]))
    for r in isomorph_bench(args.binary, args.n, ["lucy", "eam"], [1], "half", args.steps):
        rows.append(("isomorph", f"{r['model']} {r['engine']} half list", r["threads"], r["n_particles"], r["atom_steps_per_second"]))
    for style, threads in [("table", 1), ("table", 2), ("eam", 1), ("sph", 1)]:
        r = lammps_bench(style, args.n, threads)
        rows.append(("LAMMPS", f"{style}", threads, r["n"], r["atom_steps_per_s"]))
    print(f"{'code':<9} {'case':<26} {'threads':>7} {'N':>7} {'M atom-steps/s':>15}")
    for code, case, t, n, rate in rows:
        print(f"{code:<9} {case:<26} {t:>7} {n:>7} {rate / 1e6:>15.2f}")
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump([dict(code=c, case=k, threads=t, n=n, atom_steps_per_second=r) for c, k, t, n, r in rows], f, indent=1)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
