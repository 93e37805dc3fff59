#!/usr/bin/env bash
# The check of the step (README "Onset at N = 20196", why the finest layer is later): the
# coarse layers' near-onset runs again at their own step (dt = 0.35, as data/convection.json) and
# at the step N = 20196 has in units of L/sqrt(T_m) (dt sqrt(T_m)/L = 0.002: dt = 0.05 at
# N = 1269, 0.1 at N = 5076), each to t = 60 L/sqrt(T_m) with a frame every 0.28 L/sqrt(T_m);
# otherwise the scenes of convection_runs.sh (eps = G = 1.5, h = 4, one-pass viscosity and
# conduction, split walls, the linear eigenmode at max v_y = 1e-3). Then
#   python reproduce.py --extract --onset-only   (data/onset20k.json and data/onset_dt.json)
# One thread, niced; N = 1269: 5-40 s a run, N = 5076: 0.5-2.5 min.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"
PY=${PY:-python3}
BIN=$(realpath "${ISOMORPH_BIN:-../../target/release/isomorph}")
run() { # folder, rows, ra-factor, dt, steps, every
  local d=runs/onset/dt/$1
  "$PY" rb_scene.py "$d" --rows "$2" --epsilon 1.5 --G 1.5 --h 4 --dt "$4" --operator one-pass \
    --conduction one-pass --image-temperature split --ra-factor "$3" --steps "$5" --every "$6" \
    --perturbation mode --amplitude 1e-3 > /dev/null
  (cd "$d" && /usr/bin/time -f "%e s wall" nice -n 10 "$BIN" --threads 1 run scene.json --out out > run.log 2> time.log) || true
  echo "$d $(tail -1 "$d/time.log")"
}
for f in 3 3.5 4; do
  run d27-$f-dt0.35 27 $f 0.35 4319 20     # t = 1511.7 = 60.0 L
  run d27-$f-dt0.05 27 $f 0.05 30228 140
done
run d54-3-dt0.35 54 3 0.35 8638 40           # t = 3023.3 = 60.0 L
run d54-3-dt0.1 54 3 0.1 30232 140
