#!/usr/bin/env python3
"""Markdown table from lammps_bench.py JSON lines (one or more files, e.g. several passes).

For each case (style, n, MPI ranks, OpenMP threads) it keeps the attempt with the highest
throughput: load from other processes only ever slows a run down, so the best attempt is the
closest to an idle machine. The "other load" column says how disturbed that attempt still was.

  python3 validation/summarize_bench.py validation/results/lammps_bench.jsonl [more.jsonl ...]
"""

import argparse
import json
import statistics


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                epilog=__doc__.split("\n\n", 1)[1],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("files", nargs="+", help="JSON-lines files written by run_lammps_bench.sh")
    args = p.parse_args()

    best: dict = {}
    attempts: dict = {}
    for path in args.files:
        with open(path) as f:
            for line in f:
                if not line.strip():
                    continue
                d = json.loads(line)
                if d.get("skipped"):
                    continue
                sa = d.get("suffix_args", [])
                sfx = sa[sa.index("-sf") + 1] if "-sf" in sa else "-"
                key = (d["style"], d["n"], d["mpi_ranks"], d["omp_threads"], sfx)
                attempts[key] = attempts.get(key, 0) + 1
                if key not in best or d["atom_steps_per_s"] > best[key]["atom_steps_per_s"]:
                    best[key] = d

    order = {"table": 0, "eam": 1, "sph": 2}
    print("| style | N | ranks x threads | suffix | steps | best M atom-steps/s | median of repeats "
          "| Pair % | neigh builds | other load (cores) | files |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for key in sorted(best, key=lambda k: (k[2] * k[3], k[4], order.get(k[0], 9), k[1])):
        d = best[key]
        pair = d["breakdown"].get("Pair", {}).get("percent")
        print(f"| {d['style']} | {d['n']} | {d['mpi_ranks']} x {d['omp_threads']} | {key[4]} "
              f"| {d['steps']} "
              f"| **{d['atom_steps_per_s'] / 1e6:.2f}** "
              f"| {statistics.median(d['atom_steps_per_s_all']) / 1e6:.2f} "
              f"| {pair} | {d.get('neighbor_list_builds')} "
              f"| {d.get('other_load_cores_during')} | {attempts[key]} |")


if __name__ == "__main__":
    main()
