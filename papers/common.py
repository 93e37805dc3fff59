"""What the papers' quick checks share (papers/*/test_*.py): where the repository is, the
isomorph binary for what still runs it, and running a folder's `reproduce.py --quick`.

The checks run in the validation venv after the `isomorph` Python package is installed in it
(tests/run-all.sh does both before them):

    PY=$(bash validation/setup.sh | tail -n 1)
    bash python/install.sh "$PY"
    $PY -m pytest -q papers/free-expansion/test_free_expansion.py

A test file imports this module with the papers' folder on its path and makes its `quick`
fixture (the results of one quick run, shared by the file's tests) with `quick_fixture`:

    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    import common
    quick = common.quick_fixture(HERE, "free_expansion_quick.png", ...)
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent


def binary() -> Path:
    """The isomorph binary: $ISOMORPH_BIN, else target/release/isomorph (built with cargo if
    missing)."""
    env = os.environ.get("ISOMORPH_BIN")
    if env:
        return Path(env)
    exe = REPO / "target" / "release" / "isomorph"
    if not exe.exists():
        subprocess.run(["cargo", "build", "--release"], cwd=REPO, check=True)
    return exe


def expected(folder: Path) -> dict:
    """The thresholds of the quick check (the "quick" part of the folder's expected.json)."""
    return json.loads((folder / "expected.json").read_text())["quick"]


def run_quick(folder: Path, out: Path, *, needs_binary: bool = False, env: dict | None = None,
              timeout: float = 600) -> dict:
    """Runs `folder/reproduce.py --quick --out-dir out` in this Python (ISOMORPH_BIN set for a
    script that still runs the binary; `env` added to the environment, unless already set there)
    and returns its results_quick.json; a failing script fails the test with its output."""
    env = {**(env or {}), **os.environ}
    if needs_binary:
        env["ISOMORPH_BIN"] = str(binary())
    res = subprocess.run([sys.executable, str(folder / "reproduce.py"), "--quick", "--out-dir", str(out)],
                         cwd=REPO, env=env, capture_output=True, text=True, timeout=timeout)
    assert res.returncode == 0, res.stdout + res.stderr
    return json.loads((out / "results_quick.json").read_text())


def load_reproduce(folder: Path, name: str):
    """`folder/reproduce.py` imported under its own module `name`: the papers' test files share
    one pytest session and each folder has a `reproduce.py` of its own."""
    import importlib.util

    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, folder / "reproduce.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def assert_figures(out: Path, *names: str, min_bytes: int = 10_000) -> None:
    """Each figure was written and is more than an empty canvas."""
    for name in names:
        assert (out / name).stat().st_size > min_bytes, name


def quick_fixture(folder: Path, *figures: str, **options):
    """A module-scoped pytest fixture: `run_quick(folder, ...)` (with `options`) into a
    temporary folder, the `figures` checked, its results returned."""

    @pytest.fixture(scope="module")
    def quick(tmp_path_factory):
        out = tmp_path_factory.mktemp(folder.name)
        results = run_quick(folder, out, **options)
        assert_figures(out, *figures)
        return results

    return quick
