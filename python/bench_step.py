"""Benchmark: a Python loop stepping a Lucy fluid in chunks against `isomorph run` on the same
scene (issue 14: within 5%).

    PY=$(bash validation/setup.sh | tail -n 1)
    $PY python/bench_step.py                      # N = 20000, 600 steps, chunks of 100, 5 rounds
    $PY python/bench_step.py --n 20000 --steps 1000 --rounds 7 --threads 1

Each round runs both, alternating which goes first, in fresh processes (so neither inherits
the other's warm caches or thread pool). What is compared is the stepping time: `isomorph run`'s
own `seconds` (summary.json: the run loop, first evaluation excluded) against the wall time of
the Python loop `for _ in range(steps // chunk): sim.step(chunk)`; the whole-process times are
reported too. Both sample thermodynamics every `output.thermo_every` steps (the scene's 10),
and the Python side also at the end of each chunk (no extra evaluation when the chunk is a
multiple of 10). The machine is shared: the spread over rounds is printed with the medians.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# Run as a script, python/ is sys.path[0], and its isomorph/ (the sources, without the compiled
# extension) would shadow the installed package.
sys.path = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

PY_LOOP = r"""
import json, sys, time
import isomorph
scene_file, steps, chunk, threads = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
if threads:
    isomorph.set_threads(threads)
t0 = time.perf_counter()
sim = isomorph.Simulation(scene_file)
t1, c1 = time.perf_counter(), time.process_time()
for _ in range(steps // chunk):
    sim.step(chunk)
t2, c2 = time.perf_counter(), time.process_time()
print(json.dumps({"setup": t1 - t0, "stepping": t2 - t1, "stepping_cpu": c2 - c1, "total": sim.thermo["total"],
                  "step": sim.step_count}))
"""


def child_cpu() -> float:
    """User + system CPU seconds of the finished children so far."""
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run_cli(binary: Path, scene_file: Path, out: Path, threads: int) -> dict:
    cmd = [str(binary)] + (["--threads", str(threads)] if threads else []) + ["run", str(scene_file), "--out", str(out), "--json"]
    t0, c0 = time.perf_counter(), child_cpu()
    r = subprocess.run(cmd, capture_output=True, text=True, check=True)
    wall, cpu = time.perf_counter() - t0, child_cpu() - c0
    summary = json.loads(r.stdout)
    return {"stepping": summary["seconds"], "wall": wall, "cpu": cpu, "total": summary["thermo"][-1]["total"]}


def run_python(scene_file: Path, steps: int, chunk: int, threads: int) -> dict:
    t0, c0 = time.perf_counter(), child_cpu()
    r = subprocess.run([sys.executable, "-c", PY_LOOP, str(scene_file), str(steps), str(chunk), str(threads)],
                       capture_output=True, text=True, check=True)
    wall, cpu = time.perf_counter() - t0, child_cpu() - c0
    out = json.loads(r.stdout)
    out["wall"], out["cpu"] = wall, cpu
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=20000)
    ap.add_argument("--steps", type=int, default=600)
    ap.add_argument("--chunk", type=int, default=100)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--threads", type=int, default=0, help="0: all cores (the default of both)")
    ap.add_argument("--binary", default=os.environ.get("ISOMORPH_BIN", str(ROOT / "target" / "release" / "isomorph")))
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    import isomorph

    scene = isomorph.Scene.builtin("lucy").with_overrides(
        {"n": args.n, "steps": args.steps, "output.every": 0, "output.formats": ["extxyz"]})
    with tempfile.TemporaryDirectory() as tmp:
        scene_file = Path(tmp) / "scene.json"
        scene_file.write_text(scene.to_json())
        rows = []
        for k in range(args.rounds):
            order = ["cli", "python"] if k % 2 == 0 else ["python", "cli"]
            row = {}
            for which in order:
                if which == "cli":
                    row["cli"] = run_cli(Path(args.binary), scene_file, Path(tmp) / f"out{k}", args.threads)
                else:
                    row["python"] = run_python(scene_file, args.steps, args.chunk, args.threads)
            if row["cli"]["total"] != row["python"]["total"]:
                raise SystemExit(f"round {k}: the final energies differ: {row['cli']['total']} vs {row['python']['total']}")
            row["ratio"] = row["python"]["stepping"] / row["cli"]["stepping"]
            row["cpu_ratio"] = row["python"]["cpu"] / row["cli"]["cpu"]
            rows.append(row)
            print(f"round {k} ({' then '.join(order)}): isomorph run {row['cli']['stepping']:.3f} s stepping "
                  f"({row['cli']['wall']:.3f} s process, {row['cli']['cpu']:.3f} s CPU), Python loop "
                  f"{row['python']['stepping']:.3f} s ({row['python']['wall']:.3f} s process, {row['python']['cpu']:.3f} s "
                  f"CPU), ratio {row['ratio']:.4f} (CPU {row['cpu_ratio']:.4f})", flush=True)
    ratios = [r["ratio"] for r in rows]
    cli = [r["cli"]["stepping"] for r in rows]
    py = [r["python"]["stepping"] for r in rows]
    atom_steps = args.n * args.steps
    result = {
        "n": scene.get("lattice.count"), "steps": args.steps, "chunk": args.chunk, "rounds": args.rounds,
        "threads": args.threads or "all",
        "cli_seconds": {"median": statistics.median(cli), "min": min(cli), "max": max(cli)},
        "python_seconds": {"median": statistics.median(py), "min": min(py), "max": max(py)},
        "ratio": {"median": statistics.median(ratios), "min": min(ratios), "max": max(ratios),
                  "of_best": min(py) / min(cli)},
        # whole-process CPU time (the Python side's includes the interpreter and numpy import):
        # less sensitive than wall time to a loaded machine with --threads 1
        "cpu_seconds": {"cli_best": min(r["cli"]["cpu"] for r in rows), "python_best": min(r["python"]["cpu"] for r in rows)},
        "cpu_ratio": {"median": statistics.median(r["cpu_ratio"] for r in rows),
                      "of_best": min(r["python"]["cpu"] for r in rows) / min(r["cli"]["cpu"] for r in rows)},
        "cli_matoms_per_s_best": atom_steps / min(cli) / 1e6,
        "python_matoms_per_s_best": atom_steps / min(py) / 1e6,
    }
    print(json.dumps(result, indent=2) if args.json else
          f"median ratio Python/CLI {result['ratio']['median']:.4f} (spread {result['ratio']['min']:.4f}-"
          f"{result['ratio']['max']:.4f}; best against best {result['ratio']['of_best']:.4f}; CPU time best against "
          f"best {result['cpu_ratio']['of_best']:.4f}, median {result['cpu_ratio']['median']:.4f}); best "
          f"{result['cli_matoms_per_s_best']:.2f} vs {result['python_matoms_per_s_best']:.2f} M atom-steps/s")


if __name__ == "__main__":
    main()
