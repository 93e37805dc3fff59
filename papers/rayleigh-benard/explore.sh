#!/usr/bin/env bash
# The SPAM exploration runs of NOTES.md, in order (inputs by rb_scene.py, runs by the frozen binary).
#   bash explore.sh [NAME ...]    # all, or the named ones; each writes runs/NAME/{scene.json,initial.xyz,out/}
# One run at a time, one thread each (the machine is shared). Times: NOTES.md section 4.3.
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"; cd "$HERE"
PY="${PY:-$(bash setup_dedalus.sh | tail -n 1)}"; export OMP_NUM_THREADS=1
BIN="${ISOMORPH_BIN:-/work/bin-baseline/isomorph}"
scene() { local name=$1; shift; [ -f runs/$name/scene.json ] || "$PY" rb_scene.py runs/$name "$@" > /dev/null; }
# A run the engine stops (the strong-contrast ones, NOTES.md 4.3) is reported and the rest go on.
run() { (cd runs/$1 && [ -f out/summary.json ] || "$BIN" --threads 1 run scene.json --out out > run.log 2>&1) || echo "$1 stopped: $(tail -n 1 runs/$1/run.log)" >&2; }
declare -A ARGS=(
  # the row mode and the operators, N = 1269, conduction state (0.8 Ra_c), from the lattice
  [row27-two-pass-h2.5]="--rows 27 --ra-factor 0.8 --operator two-pass --perturbation none --h 2.5 --dt 0.35 --steps 2400 --every 60 --thermo-every 10"
  [row27-one-pass-h2.5]="--rows 27 --ra-factor 0.8 --operator one-pass --perturbation none --h 2.5 --dt 0.35 --steps 2400 --every 60 --thermo-every 10"
  [row27-two-pass-rowmode-h2.5]="--rows 27 --ra-factor 0.8 --operator two-pass --perturbation rowmode --amplitude 1e-3 --h 2.5 --dt 0.35 --steps 2400 --every 60 --thermo-every 10"
  [row27-one-pass-rowmode-h2.5]="--rows 27 --ra-factor 0.8 --operator one-pass --perturbation rowmode --amplitude 1e-3 --h 2.5 --dt 0.35 --steps 2400 --every 60 --thermo-every 10"
  [row27-two-pass-none]="--rows 27 --ra-factor 0.8 --operator two-pass --perturbation none --steps 2000 --every 50 --thermo-every 10"
  [row27-one-pass-none]="--rows 27 --ra-factor 0.8 --operator one-pass --perturbation none --steps 2000 --every 50 --thermo-every 10"
  [row27-two-pass-rowmode]="--rows 27 --ra-factor 0.8 --operator two-pass --perturbation rowmode --amplitude 1e-3 --steps 2000 --every 50 --thermo-every 10"
  [row27-one-pass-rowmode]="--rows 27 --ra-factor 0.8 --operator one-pass --perturbation rowmode --amplitude 1e-3 --steps 2000 --every 50 --thermo-every 10"
  # N = 5076: h = 3 settled (drag) states, then h = 2.5 conduction states
  [settle54-one-pass]="--rows 54 --ra-factor 0.8 --perturbation none --settle-steps 3000 --steps 5000 --every 1000 --thermo-every 100 --operator one-pass"
  [settle54-two-pass]="--rows 54 --ra-factor 0.8 --perturbation none --settle-steps 3000 --steps 5000 --every 1000 --thermo-every 100 --operator two-pass"
  [cond54-one-pass]="--rows 54 --ra-factor 0.8 --operator one-pass --perturbation none --h 2.5 --dt 0.35 --steps 6000 --every 500 --thermo-every 50"
  [cond54-two-pass]="--rows 54 --ra-factor 0.8 --operator two-pass --perturbation none --h 2.5 --dt 0.35 --steps 6000 --every 500 --thermo-every 50"
  [cond27-one-pass]="--rows 27 --ra-factor 0.8 --operator one-pass --perturbation none --h 2.5 --dt 0.35 --steps 6000 --every 1000 --thermo-every 100"
  [strong54-h4-cond]="--rows 54 --epsilon 1.5 --G 1.5 --ra-factor 0.8 --operator one-pass --perturbation none --h 4 --dt 0.35 --steps 4000 --every 500 --thermo-every 50"
  # timing only: N = 20196, 500 steps
  [time108]="--rows 108 --ra-factor 1.2 --operator one-pass --perturbation mode --amplitude 1e-3 --h 2.5 --dt 0.25 --steps 500 --every 0 --thermo-every 50"
)
# Runs that start from another run's final state.
declare -A FROM=(
  [onset54-one-pass-0.8]="cond54-one-pass|--rows 54 --ra-factor 0.8 --operator one-pass --amplitude 1e-3 --h 2.5 --dt 0.35 --steps 15000 --every 500 --thermo-every 50"
  [onset54-one-pass-1.2]="cond54-one-pass|--rows 54 --ra-factor 1.2 --operator one-pass --amplitude 1e-3 --h 2.5 --dt 0.35 --steps 15000 --every 500 --thermo-every 50"
  [onset54-one-pass-1.6]="cond54-one-pass|--rows 54 --ra-factor 1.6 --operator one-pass --amplitude 1e-3 --h 2.5 --dt 0.35 --steps 15000 --every 500 --thermo-every 50"
  [lattice54-4-big]="cond54-one-pass|--rows 54 --ra-factor 4 --operator one-pass --amplitude 1e-2 --h 2.5 --dt 0.35 --steps 25000 --every 1000 --thermo-every 50"
  [glass54-0.8]="settle54-one-pass|--rows 54 --ra-factor 0.8 --operator one-pass --amplitude 1e-3 --h 3 --dt 0.4 --steps 15000 --every 500 --thermo-every 50"
  [glass54-1.2]="settle54-one-pass|--rows 54 --ra-factor 1.2 --operator one-pass --amplitude 1e-3 --h 3 --dt 0.4 --steps 15000 --every 500 --thermo-every 50"
  [glass54-4]="settle54-one-pass|--rows 54 --ra-factor 4 --operator one-pass --amplitude 1e-3 --h 3 --dt 0.4 --steps 25000 --every 1000 --thermo-every 50"
  [from-dedalus54-10]="cond54-one-pass|--rows 54 --ra-factor 10 --operator one-pass --perturbation dedalus:reference/dedalus/ra10/fields.npz --h 2.5 --dt 0.35 --steps 12000 --every 400 --thermo-every 50"
  [kv27-1.2]="cond27-one-pass|--rows 27 --ra-factor 1.2 --operator one-pass --amplitude 1e-3 --h 2.5 --dt 0.35 --steps 3000 --every 10 --thermo-every 10"
  [kv27-4]="cond27-one-pass|--rows 27 --ra-factor 4 --operator one-pass --amplitude 1e-3 --h 2.5 --dt 0.35 --steps 3000 --every 10 --thermo-every 10"
  [strong54-h4-2]="strong54-h4-cond|--rows 54 --epsilon 1.5 --G 1.5 --ra-factor 2 --operator one-pass --amplitude 1e-3 --h 4 --dt 0.35 --steps 12000 --every 300 --thermo-every 50"
  [strong54-h4-4]="strong54-h4-cond|--rows 54 --epsilon 1.5 --G 1.5 --ra-factor 4 --operator one-pass --amplitude 1e-3 --h 4 --dt 0.35 --steps 12000 --every 300 --thermo-every 50"
)
ORDER=(row27-two-pass-h2.5 row27-one-pass-h2.5 row27-two-pass-rowmode-h2.5 row27-one-pass-rowmode-h2.5
       row27-two-pass-none row27-one-pass-none row27-two-pass-rowmode row27-one-pass-rowmode
       settle54-one-pass settle54-two-pass cond54-one-pass cond54-two-pass
       onset54-one-pass-0.8 onset54-one-pass-1.2 onset54-one-pass-1.6 lattice54-4-big glass54-0.8 glass54-1.2 glass54-4
       from-dedalus54-10 cond27-one-pass kv27-1.2 kv27-4 strong54-h4-cond strong54-h4-2 strong54-h4-4 time108)
[ $# -gt 0 ] && ORDER=("$@")
for name in "${ORDER[@]}"; do
  if [[ -n "${ARGS[$name]:-}" ]]; then
    scene "$name" ${ARGS[$name]}
  else
    IFS='|' read -r source args <<< "${FROM[$name]}"
    run "$source"
    scene "$name" --from-state runs/$source/out/final.xyz $args
  fi
  run "$name"
  echo "$name done" >&2
done
