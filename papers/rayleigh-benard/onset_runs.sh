#!/usr/bin/env bash
# The third resolution of the onset (issue 12 item 2): N = 20196 (108 rows, L = 100.5), the
# convecting case of convection_runs.sh (eps = G = 1.5, h = 4, one-pass viscosity and conduction,
# split image walls, the linear eigenmode at max v_y = 1e-3), to t = 6000 (60 L/sqrt(T_m)) or,
# for a run that has grown to a roll by then, to the end of its first segment; then
#   python reproduce.py --extract --onset-only   (data/onset20k.json)
# The conductive step limit falls as 1/kappa and kappa grows as L/sqrt(Ra): dt kappa = 0.50-0.53
# as in the N = 5076 runs (dt 0.18 at 3 Ra_c, 0.2 at 4, 0.22 at 5, 0.24 at 6).
# A run is made in segments (the team's limit is 15 min a segment): the first stops at step STOP
# (`--stop-at`: a checkpoint in out/checkpoint/), the second continues it with
# `isomorph run --resume out` to the scene's steps, byte for byte the run that never stopped.
# `timeout` is only a guard. One run at a time, one thread, niced;
# ISOMORPH_BIN=/work/bin-baseline/isomorph-rb.
#   ./onset_runs.sh 4 6 5 4big 3     # the runs made on 2026-12-24, in this order
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"
PY=${PY:-python3}
BIN=$(realpath "${ISOMORPH_BIN:-../../target/release/isomorph}")
LIMIT=${LIMIT:-870}
run() { # folder, ra-factor, dt, steps, stop-at (= steps: one segment), amplitude
  local d=runs/onset/$1
  "$PY" rb_scene.py "$d" --rows 108 --epsilon 1.5 --G 1.5 --h 4 --dt "$3" --operator one-pass \
    --conduction one-pass --image-temperature split --ra-factor "$2" --steps "$4" --every 200 \
    --perturbation mode --amplitude "${6:-1e-3}" > /dev/null
  local stop=(--stop-at "$5"); [ "$5" -lt "$4" ] || stop=()
  (cd "$d" && /usr/bin/time -f "%e s wall, %U s user" timeout "$LIMIT" nice -n 10 "$BIN" --threads 1 run scene.json \
    --out out "${stop[@]}" > run1.log 2> time1.log) || true
  echo "$d segment 1 (to step $5): $(tail -1 "$d/time1.log")"
  [ "$5" -lt "$4" ] || return 0
  (cd "$d" && /usr/bin/time -f "%e s wall, %U s user" timeout "$LIMIT" nice -n 10 "$BIN" --threads 1 run \
    --resume out > run2.log 2> time2.log) || true
  echo "$d segment 2 (to step $4): $(tail -1 "$d/time2.log")"
}
[ $# -gt 0 ] || set -- 4 6 5 4big 3
for f in "$@"; do
  case $f in
    3) run s108-3 3 0.18 33334 16000 ;;             # t = 6000.1
    4) run s108-4 4 0.2 30000 12000 ;;              # t = 6000
    5) run s108-5 5 0.22 27273 13636 ;;             # t = 6000.1
    6) run s108-6 6 0.24 25000 12500 ;;             # t = 6000
    # The check of the start's size: 4 Ra_c started at max v_y = 1e-2, one segment to t = 3000.
    4big) run s108-4-a1e-2 4 0.2 15000 15000 1e-2 ;;
    *) echo "no run for $f" >&2; exit 1 ;;
  esac
done
