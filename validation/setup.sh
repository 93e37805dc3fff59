#!/usr/bin/env bash
# Create (idempotently) the validation venv at validation/.venv with LAMMPS + its Python module,
# numpy, ase, MDAnalysis and matplotlib, all pinned in validation/requirements.txt.
#
#   bash validation/setup.sh          # installs on first run (~25 s with a cold pip cache), ~1 s after
#   FORCE=1 bash validation/setup.sh  # wipe and rebuild the venv
#   PYTHON=/path/to/python3.11 bash validation/setup.sh
#
# Non-interactive, no sudo prompts, needs only PyPI. On success the LAST line of stdout is the
# absolute path of the venv's python (so callers can do  PY=$(bash validation/setup.sh | tail -1)).
# Everything else goes to stderr.
#
# Route: PyPI wheel lammps[mpi] (LAMMPS 22 Jul 2025 - Update 4; MANYBODY, SPH, OPENMP, OPT, ...),
# MPI from the "mpich" wheel (mpirun in .venv/bin; as root it needs no --allow-run-as-root).
# liblammps.so needs libmpi.so.12 from .venv/lib: the .venv/bin/lmp wrapper adds it to
# LD_LIBRARY_PATH by itself; for "import lammps" either export LD_LIBRARY_PATH=.venv/lib or
# preload it with ctypes (lammps_bench.py does the latter). See BENCH_LAMMPS.md.
set -euo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
VENV="$HERE/.venv"
REQ="$HERE/requirements.txt"
STAMP="$VENV/.isomorph-setup-stamp"
PYTHON="${PYTHON:-python3}"

log() { echo "[setup.sh] $*" >&2; }

# Smoke test: the module loads, sees MPI, and has the styles the benchmarks/validations use.
check_venv() {
    LD_LIBRARY_PATH="$VENV/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}" \
    "$VENV/bin/python" - <<'EOF' >&2
import sys
import numpy, ase, MDAnalysis, matplotlib  # noqa: F401
import lammps
lmp = lammps.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
need = [("pair", "table"), ("pair", "eam/alloy"), ("pair", "table/omp"), ("pair", "eam/alloy/omp"),
        ("pair", "sph/rhosum"), ("pair", "sph/taitwater"), ("fix", "enforce2d"), ("atom", "sph")]
missing = [f"{c} {s}" for c, s in need if not lmp.has_style(c, s)]
pk = lmp.installed_packages
print(f"LAMMPS {lmp.version()} mpi={lmp.has_mpi_support} packages={len(pk)} "
      f"(MANYBODY={'MANYBODY' in pk} SPH={'SPH' in pk} OPENMP={'OPENMP' in pk} OPT={'OPT' in pk})")
mpi = lmp.has_mpi_support
lmp.close()
if missing or not mpi:
    print("missing styles:", missing, "mpi:", mpi)
    sys.exit(1)
EOF
}

want_stamp() {
    # What the venv was built from: requirements content + base interpreter version.
    { sha256sum "$REQ" | cut -d' ' -f1; "$PYTHON" -c 'import sys; print(sys.version)'; } 2>/dev/null
}

t0=$(date +%s.%N)

if [[ "${FORCE:-0}" != "1" && -x "$VENV/bin/python" && -f "$STAMP" ]] \
   && [[ "$(cat "$STAMP")" == "$(want_stamp)" ]] && check_venv; then
    log "venv already satisfied ($VENV); nothing to do"
else
    "$PYTHON" -c 'import sys; assert sys.version_info >= (3, 11), sys.version' \
        || { log "need Python >= 3.11 (numpy 2.4 pin); set PYTHON=..."; exit 1; }
    rm -rf "$VENV"
    if ! "$PYTHON" -m venv "$VENV" >&2; then
        # Debian's system python3 lacks ensurepip until python3-venv is installed.
        log "python -m venv failed; trying apt-get install python3-venv"
        rm -rf "$VENV"
        apt-get update -qq >&2 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq python3-venv >&2
        "$PYTHON" -m venv "$VENV" >&2
    fi
    export PIP_DISABLE_PIP_VERSION_CHECK=1 PIP_NO_INPUT=1
    "$VENV/bin/python" -m pip install -q --upgrade pip >&2
    "$VENV/bin/python" -m pip install -q -r "$REQ" >&2
    check_venv || { log "post-install smoke test failed"; exit 1; }
    want_stamp > "$STAMP"
    log "installed in $(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN{printf "%.1f", b-a}') s"
fi

log "python : $VENV/bin/python   (lammps_bench.py preloads libmpi itself)"
log "lmp    : $VENV/bin/lmp -in in.file        (wrapper sets LD_LIBRARY_PATH)"
log "mpirun : $VENV/bin/mpirun -np 2 $VENV/bin/lmp -in in.file   (MPICH hydra; fine as root)"
log "module : LD_LIBRARY_PATH=$VENV/lib $VENV/bin/python -c 'import lammps; lammps.lammps()'"
echo "$VENV/bin/python"
