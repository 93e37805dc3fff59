#!/usr/bin/env python3
"""isomorph against LAMMPS: the same workloads, timed back to back on this machine.

Workload (both codes): a lattice at number density 1 (2D triangular; 3D simple cubic, the
`square` lattice of isomorph's 3D scenes), h = 3, m = 1, dt = 0.01, skin 0.3, velocity Verlet,
seeded velocities at kT (0.01 and 0.05: the hotter fluid rebuilds its list more often).

Models, and what LAMMPS runs for each:

    lucy-md    isomorph MD, phi = m^2 w           LAMMPS pair_style table
    lucy-spam  isomorph SPAM, P = rho^2/2         LAMMPS SPH package (rhosum + taitwater)
    eam-md     isomorph embedded-atom MD          LAMMPS eam/alloy
    eam-spam   isomorph SPAM, P = rho^3 - rho^2   LAMMPS eam/alloy (its MD twin)

isomorph is timed with `isomorph --threads T run SCENE` (the summary's atom-steps/s of the
stepping alone) and its memory is the process's peak resident set; LAMMPS with
validation/lammps_bench.py (its own "Loop time"), on 1 core, and for 2 threads both with
2 OpenMP threads (`-sf omp`; the SPH styles have no OpenMP version) and with 2 MPI ranks;
its memory is what its log reports per rank ("Per MPI rank memory allocation"), times the
ranks. Each case runs `--repeat` times; the JSON keeps every rate, the best and the median,
and the spread (max/min - 1).

    PY=$(bash validation/setup.sh | tail -1)
    $PY validation/speed_vs_lammps.py                       # the full matrix (hours)
    $PY validation/speed_vs_lammps.py --quick               # N = 1e3, 1e4 in 2D, 1e4 in 3D, kT 0.01
    $PY validation/speed_vs_lammps.py --dims 2 --n 20000 --kt 0.01 --threads 1,2 --models lucy-md

Writes `--out` (JSON: one record per code, case and thread setting) and `--png` (atom-steps/s
against N, one panel per dimension and kT, both codes).
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

MODELS = {
    # name: (builtin scene, engine, LAMMPS style)
    "lucy-md": ("lucy", "md", "table"),
    "lucy-spam": ("lucy", "spam", "sph"),
    "eam-md": ("eam", "md", "eam"),
    "eam-spam": ("eam", "spam", "eam"),
}

# Rough rates (atom-steps/s, 1 thread) to size runs to about --seconds each.
GUESS_RATE = {2: 6e6, 3: 1.5e6}


def steps_for(n, dim, seconds, threads):
    rate = GUESS_RATE[dim] * threads
    return int(min(20000, max(20, round(seconds * rate / n))))


def scene_for(binary, model, dim, n, kt, steps, list_kind):
    builtin, engine, _ = MODELS[model]
    scene = json.loads(subprocess.run([binary, "scene", builtin], check=True, capture_output=True,
                                      text=True).stdout)
    lattice = scene.get("lattice", {})
    kind = "triangular" if dim == 2 else "square"
    new_lattice = {"kind": kind, "count": n, "number_density": 1.0}
    if "jitter" in lattice:
        new_lattice["jitter"] = lattice["jitter"]
    scene.update({
        "dimension": dim, "lattice": new_lattice, "boundaries": ["periodic"] * dim,
        "engine": engine, "dt": 0.01, "temperature": kt, "steps": steps,
        "output": {"every": 0, "thermo_every": steps, "formats": [],
                   "max_relative_energy_drift": 1.0},
    })
    scene.pop("box", None)
    scene["neighbour"] = dict(scene.get("neighbour", {}), list=list_kind, skin=0.3)
    return scene


def run_measured(cmd, **kw):
    """Runs cmd, returns (stdout, peak resident set in bytes) from wait4."""
    with tempfile.TemporaryFile("w+") as out:
        p = subprocess.Popen(cmd, stdout=out, stderr=subprocess.PIPE, text=True, **kw)
        _, status, usage = os.wait4(p.pid, 0)
        err = p.stderr.read()
        p.stderr.close()
        p.returncode = os.waitstatus_to_exitcode(status)
        if p.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)} failed ({p.returncode}): {err[-2000:]}")
        out.seek(0)
        return out.read(), usage.ru_maxrss * 1024


def isomorph_case(args, model, dim, n, kt, threads):
    steps = steps_for(n, dim, args.seconds, threads)
    rates, rss, n_real = [], [], n
    with tempfile.TemporaryDirectory(prefix="isomorph-speed-") as tmp:
        path = os.path.join(tmp, "scene.json")
        with open(path, "w") as f:
            json.dump(scene_for(args.binary, model, dim, n, kt, steps, args.list), f)
        for _ in range(args.repeat):
            out_dir = os.path.join(tmp, "out")
            _, peak = run_measured([args.binary, "--threads", str(threads), "run", path, "--out", out_dir])
            with open(os.path.join(out_dir, "summary.json")) as f:
                summary = json.load(f)
            rates.append(summary["atom_steps_per_second"])
            n_real = summary["n_particles"]
            rss.append(peak)
    return record("isomorph", model, f"{args.list} list", dim, n_real, kt, threads, steps, rates,
                  min(rss) / n_real, "peak resident set of the process")


def lammps_case(args, model, dim, n, kt, threads, parallel):
    style = MODELS[model][2]
    steps = max(10, steps_for(n, dim, args.seconds, threads) // (3 if style != "table" else 1))
    cmd = [args.python, os.path.join(HERE, "lammps_bench.py"), "--style", style, "--n", str(n),
           "--dimension", str(dim), "--temp", str(kt), "--steps", str(steps),
           "--repeat", str(args.repeat)]
    if threads > 1:
        cmd += ["--mpi", str(threads)] if parallel == "mpi" else ["--threads", str(threads)]
    out, _ = run_measured(cmd)
    r = json.loads(out[out.index("{"):])
    if r.get("skipped"):
        return None
    ranks = r.get("mpi_ranks", 1)
    mem = r.get("memory_mbytes_per_rank")
    per_particle = mem * 1e6 * ranks / r["n"] if mem is not None else None
    variant = {"serial": style, "omp": f"{style} OpenMP", "mpi": f"{style} MPI"}[parallel]
    return record("LAMMPS", model, variant, dim, r["n"], kt, threads, r["steps"], r["atom_steps_per_s_all"],
                  per_particle, "LAMMPS log: memory allocation per rank x ranks")


def record(code, model, variant, dim, n, kt, threads, steps, rates, bytes_per_particle, memory_note):
    return {
        "code": code, "model": model, "variant": variant, "dimension": dim, "n": n, "kT": kt,
        "threads": threads, "steps": steps, "atom_steps_per_second_all": rates,
        "atom_steps_per_second": max(rates), "median": statistics.median(rates),
        "spread": max(rates) / min(rates) - 1.0, "memory_bytes_per_particle": bytes_per_particle,
        "memory_counts": memory_note,
    }


def chart(records, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    panels = sorted({(r["dimension"], r["kT"]) for r in records})
    fig, axes = plt.subplots(1, len(panels), figsize=(6 * len(panels), 4.8), squeeze=False)
    for ax, (dim, kt) in zip(axes[0], panels):
        ax.set_prop_cycle(color=plt.cm.tab20.colors)
        series = {}
        for r in records:
            if (r["dimension"], r["kT"]) == (dim, kt):
                key = f"{r['code']} {r['model']} ({r['variant']}, {r['threads']} thr)"
                series.setdefault(key, []).append((r["n"], r["atom_steps_per_second"]))
        for key, pts in sorted(series.items()):
            pts.sort()
            style = "-o" if key.startswith("isomorph") else "--s"
            ax.plot([p[0] for p in pts], [p[1] / 1e6 for p in pts], style, label=key, markersize=4)
        ax.set_xscale("log")
        ax.set_xlabel("N (particles)")
        ax.set_ylabel("M atom-steps/s")
        ax.set_title(f"{dim}D, kT = {kt}")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dims", default="2,3", help="dimensions (default 2,3)")
    ap.add_argument("--n", default=None,
                    help="particle counts (default: 1e3,1e4,1e5,1e6 in 2D; 1e4,1e5,1e6 in 3D)")
    ap.add_argument("--kt", default="0.01,0.05", help="temperatures (default 0.01,0.05)")
    ap.add_argument("--threads", default="1,2", help="thread counts (default 1,2)")
    ap.add_argument("--models", default=",".join(MODELS), help=f"models (default {','.join(MODELS)})")
    ap.add_argument("--list", default="half", choices=["full", "half"], help="isomorph's list (default half, the scenes' default)")
    ap.add_argument("--repeat", type=int, default=3, help="timed runs per case (default 3)")
    ap.add_argument("--seconds", type=float, default=3.0, help="aim of each timed run (default 3 s)")
    ap.add_argument("--quick", action="store_true", help="N = 1e3, 1e4 (2D) and 1e4 (3D), kT 0.01, 2 repeats")
    ap.add_argument("--no-lammps", action="store_true", help="time isomorph only")
    ap.add_argument("--out", default=os.path.join(ROOT, "target", "speed_vs_lammps.json"))
    ap.add_argument("--png", default=os.path.join(ROOT, "target", "speed_vs_lammps.png"))
    ap.add_argument("--binary", default=os.environ.get("ISOMORPH_BIN", os.path.join(ROOT, "target", "release", "isomorph")))
    ap.add_argument("--python", default=sys.executable, help="the venv python with LAMMPS (default: this one)")
    args = ap.parse_args()
    if args.quick:
        args.kt, args.repeat = "0.01", min(args.repeat, 2)
    dims = [int(d) for d in args.dims.split(",")]
    counts = {2: [1000, 10000, 100000, 1000000], 3: [10000, 100000, 1000000]}
    if args.quick:
        counts = {2: [1000, 10000], 3: [10000]}
    if args.n:
        counts = {d: [int(float(x)) for x in args.n.split(",")] for d in dims}
    kts = [float(x) for x in args.kt.split(",")]
    threads = [int(t) for t in args.threads.split(",")]
    models = args.models.split(",")
    records = []
    started = time.time()
    for dim in dims:
        for kt in kts:
            for n in counts[dim]:
                for model in models:
                    for t in threads:
                        records.append(isomorph_case(args, model, dim, n, kt, t))
                        print(summary_line(records[-1]), flush=True)
                    if args.no_lammps or (model == "eam-spam" and "eam-md" in models):
                        continue  # eam/alloy is timed once, for eam-md
                    for t in threads:
                        for parallel in (["serial"] if t == 1 else ["omp", "mpi"]):
                            if parallel == "omp" and MODELS[model][2] == "sph":
                                continue
                            r = lammps_case(args, model, dim, n, kt, t, parallel)
                            if r is not None:
                                records.append(r)
                                print(summary_line(r), flush=True)
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump({"seconds": time.time() - started, "records": records}, f, indent=1)
    print(f"wrote {args.out}")
    print_ratios(records)
    chart(records, args.png)
    print(f"wrote {args.png}")


def summary_line(r):
    mem = r["memory_bytes_per_particle"]
    return (f"{r['code']:<9} {r['model']:<10} {r['variant']:<16} {r['dimension']}D N={r['n']:>8} kT={r['kT']:<5} "
            f"threads={r['threads']} {r['atom_steps_per_second'] / 1e6:7.2f} M atom-steps/s "
            f"(median {r['median'] / 1e6:.2f}, spread {100 * r['spread']:.0f}%) "
            f"{'' if mem is None else f'{mem:.0f} B/particle'}")


def print_ratios(records):
    """isomorph against the LAMMPS style of the same model, same case and thread count."""
    print("ratios isomorph / LAMMPS (best of repeats):")
    for r in records:
        if r["code"] != "isomorph":
            continue
        style = MODELS[r["model"]][2]
        for q in records:
            if (q["code"] == "LAMMPS" and q["variant"].startswith(style) and q["dimension"] == r["dimension"]
                    and q["kT"] == r["kT"] and q["threads"] == r["threads"] and abs(q["n"] - r["n"]) < 0.15 * r["n"]):
                print(f"  {r['model']:<10} {r['dimension']}D N={r['n']:>8} kT={r['kT']:<5} threads={r['threads']} "
                      f"vs {q['variant']:<14}: {r['atom_steps_per_second'] / q['atom_steps_per_second']:.2f}x")


if __name__ == "__main__":
    main()
