#!/usr/bin/env bash
# Every test of isomorph, on a fresh machine included: this is the README's test command
# and what .ci/run calls.
#
#   1. installs what the outside checks need (validation/setup.sh: a venv with LAMMPS and
#      its Python module, numpy, ase, MDAnalysis; pinned; a second run takes a second);
#   2. runs the Rust tests of the whole workspace (unit, integration, doc tests);
#   3. runs the LAMMPS validation checks at a small N, and each papers/ folder's quick
#      reproduction check.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

echo "== 1/3 validation environment (LAMMPS, numpy, ase, MDAnalysis)"
PY=$(bash validation/setup.sh | tail -n 1)
export ISOMORPH_VALIDATION_PYTHON="$PY"

echo "== 2/3 cargo fmt --check, cargo test --workspace"
cargo fmt --all --check
cargo test --workspace --all-targets
cargo test --workspace --doc

echo "== 3/3 validation checks (LAMMPS) and the papers' quick reproductions"
"$PY" -m pytest -q validation/test_validation.py validation/test_ovito.py papers/*/test_*.py

# --- issue 13 (studies): the three-codes study's quick check. The glob above reaches
# papers/*/test_*.py only, not papers/studies/*/; this study runs LAMMPS, so it is pytest. ---
"$PY" -m pytest -q papers/studies/three-codes/test_three_codes.py

# --- issue 14: the Python package (python/) and the tour (tour/) ---
# install.sh builds the wheel with maturin in the workspace's target/ (release profile, the
# crates already compiled for the binary above are reused) and installs it into the venv;
# the tour's notebooks are executed and rendered to tour/_build/*.html.
echo "== python package (build, pytest) and the tour"
bash python/install.sh "$PY"
"$PY" -m pytest -q python/tests/test_package.py
"$PY" tour/build.py
