"""Quick check of the collapsing water column (papers/water-column): runs `reproduce.py --quick`
(N = 625, T up to 4.5; a few seconds) into a temporary folder and asserts what that run can
honestly show. Thresholds are in expected.json; Martin & Moyce's numbers come from reference.csv.

    PY=$(bash validation/setup.sh | tail -n 1)
    $PY -m pytest -q papers/water-column/test_water_column.py

The binary is $ISOMORPH_BIN, else ./target/release/isomorph (built with cargo if missing).
"""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
EXPECTED = json.loads((HERE / "expected.json").read_text())["quick"]


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("water-column")
    env = dict(os.environ)
    if not env.get("ISOMORPH_BIN"):
        exe = REPO / "target" / "release" / "isomorph"
        if not exe.exists():
            subprocess.run(["cargo", "build", "--release"], cwd=REPO, check=True)
        env["ISOMORPH_BIN"] = str(exe)
    res = subprocess.run([sys.executable, str(HERE / "reproduce.py"), "--quick", "--out-dir", str(out)],
                         cwd=REPO, env=env, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stdout + res.stderr
    assert (out / "water_column_quick.png").stat().st_size > 10_000
    results = json.loads((out / "results_quick.json").read_text())
    return results


def reference():
    import csv
    rows = list(csv.DictReader(l for l in open(HERE / "reference.csv") if not l.startswith("#")))
    zt = np.array([float(r["time"]) for r in rows if r["quantity"] == "Z"])
    zv = np.array([float(r["value"]) for r in rows if r["quantity"] == "Z"])
    o = np.argsort(zt)
    ht = np.array([float(r["time"]) for r in rows if r["quantity"] == "H"])
    hv = np.array([float(r["value"]) for r in rows if r["quantity"] == "H"])
    return zt[o], zv[o], ht, hv


def run0(results):
    assert len(results["runs"]) == 1
    return results["runs"][0]


def test_keys(quick):
    for k in ("citation", "quick", "parameters", "martin_moyce", "ritter_slope", "runs"):
        assert k in quick
    r = run0(quick)
    for k in ("T", "Z", "tau", "H", "H_volume", "n", "mass", "slopes", "energy_drift_engine",
              "mean_relative_error_vs_mm", "paired_fraction_final", "seconds"):
        assert k in r, k
    assert quick["quick"] is True
    assert r["seconds"] < EXPECTED["seconds_max"]
    assert r["T"][-1] >= EXPECTED["T_end_min"]


def test_mass_conserved_and_no_escape(quick):
    r = run0(quick)
    assert set(r["n"]) == {EXPECTED["n_particles"]}
    assert max(r["mass"]) - min(r["mass"]) == 0.0
    assert max(r["disconnected"]) <= EXPECTED["disconnected_particles_max"]


def test_settled_before_release(quick):
    assert run0(quick)["settled_max_speed"] < EXPECTED["settled_max_speed_max"]


def test_front_advances_monotonically(quick):
    Z = np.array(run0(quick)["Z"])
    assert abs(Z[0] - EXPECTED["front_start"]["value"]) < EXPECTED["front_start"]["abs_tol"]
    assert np.all(np.diff(Z) > -EXPECTED["front_monotone_tolerance"])
    assert Z[-1] > Z[0] + 3.0


def test_front_between_wall_and_ritter(quick):
    r = run0(quick)
    T, Z = np.array(r["T"]), np.array(r["Z"])
    assert np.all(Z >= EXPECTED["wall_lower_bound"] - EXPECTED["front_start"]["abs_tol"])
    assert np.all(Z <= 1.0 + 2.0 * T + EXPECTED["ritter_upper_bound_tolerance"])


def test_front_against_martin_moyce(quick):
    r = run0(quick)
    T, Z = np.array(r["T"]), np.array(r["Z"])
    zt, zv, _, _ = reference()
    spec = EXPECTED["Z_vs_martin_moyce"]
    for t in spec["T"]:
        mm = np.interp(t, zt, zv)
        sp = np.interp(t, T, Z)
        assert abs(sp - mm) / mm < spec["max_relative_error"], (t, sp, mm)
    s = r["slopes"]["2-4"]
    assert abs(s - EXPECTED["slope_2_4"]["value"]) < EXPECTED["slope_2_4"]["abs_tol"], s
    assert s < quick["ritter_slope"]


def test_residual_height_against_martin_moyce(quick):
    r = run0(quick)
    tau, H = np.array(r["tau"]), np.array(r["H"])
    _, _, ht, hv = reference()
    spec = EXPECTED["H_vs_martin_moyce"]
    for t in spec["tau"]:
        assert abs(np.interp(t, tau, H) - np.interp(t, ht, hv)) < spec["abs_tol"], t
    assert H[0] == 1.0 and H[-1] < 0.7


def test_energy_after_release(quick):
    r = run0(quick)
    assert r["energy_drift_engine"] < EXPECTED["release_energy_drift_max"]
    assert r["energy_gain_over_gravity_released"] < EXPECTED["energy_gain_over_gravity_released_max"]
