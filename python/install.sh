#!/usr/bin/env bash
# Builds the Python package `isomorph` (python/) with maturin and installs it into the
# environment of the given Python (the validation venv, by default), replacing any older
# build. The wheel goes to target/wheels/; cargo builds in the workspace's target/, so the
# crates compiled here are the ones `cargo build --release --workspace` uses (and the
# reverse): build the package first and the `isomorph` binary after, and nothing is
# compiled twice.
#
#   bash python/install.sh                       # into validation/.venv (made by validation/setup.sh)
#   bash python/install.sh /path/to/python       # into another environment that has maturin
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
PY="${1:-validation/.venv/bin/python}"
WHEELS=target/wheels
rm -f "$WHEELS"/isomorph-*.whl
"$PY" -m maturin build --release --quiet -m python/Cargo.toml -i "$PY" -o "$WHEELS" >&2
"$PY" -m pip install --quiet --no-deps --force-reinstall "$WHEELS"/isomorph-*.whl >&2
"$PY" -c 'import isomorph; print(f"isomorph {isomorph.__version__} installed in {isomorph.__file__}")' >&2
