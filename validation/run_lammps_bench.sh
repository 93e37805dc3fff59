#!/usr/bin/env bash
# Reproduce the numbers in validation/BENCH_LAMMPS.md: LAMMPS throughput for the 2D Lucy fluid
# (pair table), the embedded-atom fluid (eam/alloy) and the LAMMPS SPH package, 1 core, then
# 2 cores (2 MPI ranks and 2 OpenMP threads) at the largest N.
#
#   bash validation/run_lammps_bench.sh            # full matrix, >= 4 min (3 repeats), JSON lines to
#                                                  # validation/results/lammps_bench.jsonl
#   QUICK=1 bash validation/run_lammps_bench.sh    # steps / 10, a smoke test (~1 min)
#   REPEAT=3 WAIT_IDLE=600 MAX_OTHER=0.1 RETRIES=3 # defaults: best of 3 timed runs per case;
#                                                  # wait up to 600 s for an idle machine first;
#                                                  # redo a case (<= 3 times) if other jobs used
#                                                  # > 0.1 core meanwhile, keep the cleanest
#   ONLY="table eam" bash validation/run_lammps_bench.sh   # restrict the styles
#
# Step counts are fixed (chosen for ~4-5 s per timed run on a 2-core Xeon VM) so the commands are exact;
# lammps_bench.py without --steps calibrates itself instead.
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
PY="$(bash "$HERE/setup.sh" | tail -1)"
OUT="${OUT:-$HERE/results/lammps_bench.jsonl}"  # truncated at start
mkdir -p "$HERE/results"
: > "$OUT"
div=1; [[ "${QUICK:-0}" == "1" ]] && div=10
REPEAT="${REPEAT:-3}"        # timed runs per case; the best is reported
WAIT_IDLE="${WAIT_IDLE:-600}"  # the machine is shared (cargo builds): wait for it to go idle
MAX_OTHER="${MAX_OTHER:-0.1}"  # accept a case when other processes used <= this many cores
RETRIES="${RETRIES:-3}"        # extra attempts for a disturbed case

summary() {  # one JSON line on stdin -> one readable line on stderr
    "$PY" -c '
import json, sys
d = json.loads(sys.stdin.readline())
cpu = [c for c in d["cpu_use_percent_all"] if c is not None]
print("  %-5s n=%6d steps=%6d ranks=%d threads=%d loop=%.2fs -> %.3f M atom-steps/s"
      "  (all: %s; CPU use %s%%; other load %s cores)" % (
    d["style"], d["n"], d["steps"], d["mpi_ranks"], d["omp_threads"], d["loop_time_s"],
    d["atom_steps_per_s"] / 1e6, " ".join("%.3f" % (r / 1e6) for r in d["atom_steps_per_s_all"]),
    "/".join("%.0f" % c for c in cpu), d["other_load_cores_during"]), file=sys.stderr)'
}

run() {  # run STYLE N STEPS [extra args...]
    # The machine is shared: if other processes used > MAX_OTHER cores during the case, run it
    # again (at most RETRIES more times) and keep the attempt with the least other load.
    local style=$1 n=$2 steps=$(( $3 / div )); shift 3
    [[ -n "${ONLY:-}" && " $ONLY " != *" $style "* ]] && return 0
    local best="" best_load=1e9 line load try
    echo "+ $PY validation/lammps_bench.py --style $style --n $n --steps $steps" \
         "--repeat $REPEAT --wait-idle $WAIT_IDLE $*" >&2
    for (( try = 0; try <= RETRIES; try++ )); do
        line=$("$PY" "$HERE/lammps_bench.py" --style "$style" --n "$n" --steps "$steps" \
                   --repeat "$REPEAT" --wait-idle "$WAIT_IDLE" "$@" \
               | "$PY" -c 'import json,sys; print(json.dumps(json.load(sys.stdin)))')
        load=$(echo "$line" | "$PY" -c 'import json,sys; print(json.loads(sys.stdin.read())["other_load_cores_during"] or 0)')
        echo "$line" | summary
        if awk -v a="$load" -v b="$best_load" 'BEGIN{exit !(a < b)}'; then best=$line; best_load=$load; fi
        awk -v a="$load" -v m="$MAX_OTHER" 'BEGIN{exit !(a <= m)}' && break
        (( try < RETRIES )) && echo "  (other load $load > $MAX_OTHER cores: retrying)" >&2
    done
    echo "$best" >> "$OUT"
}

# 1 core (each timed run ~4-5 s when the machine is idle)
run table  5000  6000
run table 20000  1500
run table 80000   400
run eam    5000  2500
run eam   20000   600
run eam   80000   150
run sph    5000  2400
run sph   20000   600
run sph   80000   150
# 2 cores at N = 80000
run table 80000   750 --mpi 2
run table 80000   750 --threads 2
run eam   80000   300 --mpi 2
run eam   80000   300 --threads 2
run sph   80000   300 --mpi 2
echo "wrote $OUT" >&2
