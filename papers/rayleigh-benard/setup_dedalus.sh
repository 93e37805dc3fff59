#!/usr/bin/env bash
# Install Dedalus 3.0.5 (spectral PDE solver, built from source) into its own venv,
# papers/rayleigh-benard/.venv-dedalus, for the outside check of the Rayleigh-Benard figure.
#
#   bash papers/rayleigh-benard/setup_dedalus.sh          # installs (idempotent: ~1 s once done)
#   FORCE=1 bash papers/rayleigh-benard/setup_dedalus.sh  # wipe and rebuild the venv
#
# Needs root for apt-get (Debian 12) and PyPI. The last line of stdout is the venv's python,
# so callers can do  PY=$(bash papers/rayleigh-benard/setup_dedalus.sh | tail -n 1).
# Everything else goes to stderr.
#
# Why the environment variables: dedalus's setup.py compiles Cython extensions against
# FFTW and MPI; it looks for them under MPI_PATH and FFTW_PATH, and without them the build
# stops at "mpi.h: No such file or directory" (Debian keeps Open MPI's headers under
# /usr/lib/x86_64-linux-gnu/openmpi/include).
set -euo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
VENV="$HERE/.venv-dedalus"
LOCK="$HERE/requirements-dedalus.txt"
STAMP="$VENV/.setup-stamp"
PYTHON="${PYTHON:-python3}"
log() { echo "[setup_dedalus.sh] $*" >&2; }

check() {
    OMP_NUM_THREADS=1 OMPI_MCA_plm=isolated OMPI_MCA_btl_vader_single_copy_mechanism=none OMPI_MCA_rmaps_base_oversubscribe=yes \
    "$VENV/bin/python" -c "import dedalus, mpi4py, numpy, scipy, h5py, matplotlib; print('dedalus', dedalus.__version__)" >&2
}

if [[ "${FORCE:-0}" == 1 ]]; then rm -rf "$VENV"; fi
if [[ -f "$STAMP" ]] && check; then
    echo "$VENV/bin/python"; exit 0
fi

start=$(date +%s)
log "apt-get: FFTW, Open MPI, HDF5 headers"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq >&2
apt-get install -y -qq libfftw3-dev libfftw3-mpi-dev libopenmpi-dev openmpi-bin libhdf5-dev \
    python3-venv python3-dev build-essential >&2
log "apt-get done after $(( $(date +%s) - start )) s"

rm -rf "$VENV"
"$PYTHON" -m venv "$VENV"
"$VENV/bin/pip" install -q --upgrade pip >&2
export MPI_PATH=/usr/lib/x86_64-linux-gnu/openmpi FFTW_PATH=/usr
if [[ -f "$LOCK" ]]; then
    # The pinned set recorded by the first successful install (pip freeze), mpi4py first:
    # dedalus's build imports it.
    "$VENV/bin/pip" install -q "$(grep -i '^mpi4py==' "$LOCK")" >&2
    "$VENV/bin/pip" install -q -r "$LOCK" >&2
else
    "$VENV/bin/pip" install -q mpi4py >&2
    "$VENV/bin/pip" install -q dedalus==3.0.5 matplotlib pytest >&2
    "$VENV/bin/pip" freeze > "$LOCK"
fi
check
touch "$STAMP"
log "installed in $(( $(date +%s) - start )) s"
echo "$VENV/bin/python"
