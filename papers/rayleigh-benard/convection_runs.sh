#!/usr/bin/env bash
# The convecting SPAM runs behind data/convection.json (then `python reproduce.py --extract
# --convection-only` and `python reproduce.py`): eps = G = 1.5 (T_b = 1.75, T_t = 0.25), h = 4,
# one-pass viscosity AND one-pass conduction, the split image rule (`model.walls.image_temperature:
# "split"`), the linear eigenmode at max v_y = 1e-3, dt = 0.35:
#   runs/s5/s27-F   N = 1269 (27 rows), F Ra_c, 12000 steps (8000 at 8 and 16)
#   runs/s5/s54-F   N = 5076 (54 rows), 10000-12000 steps
#   runs/s5/e1-F    eps = G = 1 at N = 1269 (no convection: the lattice stiffness wins)
# N = 1269: 45-110 s a run, N = 5076: 5-10 min a run, on one thread of this busy machine.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"
PY=${PY:-python3}
BIN=${ISOMORPH_BIN:-../../target/release/isomorph}
run() { # folder, rows, epsilon, ra-factor, steps, every
  local d=runs/s5/$1
  "$PY" rb_scene.py "$d" --rows "$2" --epsilon "$3" --G "$3" --h 4 --dt 0.35 --operator one-pass \
    --conduction one-pass --image-temperature split --ra-factor "$4" --amplitude 1e-3 --steps "$5" --every "$6" > /dev/null
  (cd "$d" && /usr/bin/time -f "%e" "$BIN" --threads 1 run scene.json --out out > run.log 2> time.log) || true
  echo "$d $(tail -1 "$d/time.log")"
}
for f in 1.2 1.5 2 3 4 5 6 12; do run s27-$f 27 1.5 $f 12000 100; done
for f in 8 16; do run s27-$f 27 1.5 $f 8000 100; done
for f in 4 8; do run e1-$f 27 1.0 $f 8000 100; done
run s54-8 54 1.5 8 10000 200
run s54-16 54 1.5 16 10000 200
run s54-5 54 1.5 5 12000 200
