"""Quick checks of papers/rayleigh-benard (issue 12), in the test command.

- The conduction state (one SPAM run, N = 1269, ~15 s): `reproduce.py --quick`.
- The kept results of the long runs (data/, reference/): what the README claims about them,
  recomputed from the kept series (no SPAM or Dedalus run).

    PY=$(bash validation/setup.sh | tail -n 1)
    $PY -m pytest -q papers/rayleigh-benard/test_rayleigh_benard.py

The binary is $ISOMORPH_BIN, else ./target/release/isomorph (built with cargo if missing).
"""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
EXPECTED = json.loads((HERE / "expected.json").read_text())
sys.path.insert(0, str(HERE))


def load_reproduce():
    """This folder's reproduce.py, under its own name: the other papers' test files run in
    the same pytest session and have a `reproduce` module of their own."""
    import importlib.util

    name = "rayleigh_benard_reproduce"
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, HERE / "reproduce.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("rayleigh-benard")
    env = dict(os.environ)
    if not env.get("ISOMORPH_BIN"):
        exe = REPO / "target" / "release" / "isomorph"
        if not exe.exists():
            subprocess.run(["cargo", "build", "--release"], cwd=REPO, check=True)
        env["ISOMORPH_BIN"] = str(exe)
    env.setdefault("OMP_NUM_THREADS", "1")
    res = subprocess.run([sys.executable, str(HERE / "reproduce.py"), "--quick", "--out-dir", str(out)],
                         cwd=REPO, env=env, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stdout + res.stderr
    assert (out / "conduction_quick.png").stat().st_size > 10_000
    return json.loads((out / "results_quick.json").read_text())


def test_conduction_nusselt_is_one_and_heat_in_equals_heat_out(quick):
    e = EXPECTED["conduction"]
    nu = quick["nusselt"]
    assert abs(nu["enthalpy"] - 1.0) < e["nu_tolerance"], nu
    assert abs(nu["wall_bottom"] - 1.0) < e["nu_tolerance"], nu
    assert abs(nu["wall_top"] - 1.0) < e["nu_tolerance"], nu
    assert abs(nu["wall_bottom"] - nu["wall_top"]) < e["wall_balance_tolerance"], nu


def test_conduction_profiles(quick):
    e = EXPECTED["conduction"]
    assert quick["temperature_max_deviation_over_dT"] < e["temperature_max_deviation_over_dT"]
    assert quick["density_interior_spread"] < e["density_interior_spread"]
    assert abs(quick["dPdy"] / quick["minus_rho_g"] - 1.0) < e["hydrostatic_tolerance"]
    assert quick["v_rms"] < e["v_rms_max"]


def test_temperature_wave_decays_with_c_p(quick):
    e = EXPECTED["conduction"]
    w = quick["wave"]
    ratio = w["decay_rate"] / w["theory_cp"]
    assert e["decay_over_cp_theory"][0] < ratio < e["decay_over_cp_theory"][1], ratio
    # The c_v rate is twice the c_p one: the measurement tells them apart.
    assert w["decay_rate"] / w["theory_cv"] < 0.7


def test_linear_theory_against_dedalus_evp():
    ours = json.loads((HERE / "reference" / "linear_stability.json").read_text())
    ded = json.loads((HERE / "reference" / "dedalus_evp.json").read_text())
    e = EXPECTED["linear_theory"]
    assert abs(ours["boussinesq"]["Ra_c"] - e["boussinesq_Ra_c"]) < 0.01
    assert abs(ours["boussinesq"]["k_c"] - e["boussinesq_k_c"]) < 1e-3
    assert abs(ours["boussinesq"]["Ra_at_k_pi"] - e["boussinesq_Ra_at_k_pi"]) < 0.01
    ra = ours["compressible"]["Ra_c_at_k_pi"]
    assert abs(ra - e["compressible_Ra_c_at_k_pi"]) < 0.01
    assert abs(ded["compressible"]["dedalus"]["Ra_at_k_pi"] / ra - 1.0) < 1e-6
    assert abs(ded["boussinesq"]["dedalus"]["Ra_c"] / ours["boussinesq"]["Ra_c"] - 1.0) < 1e-6


def test_dedalus_reference_nusselt_numbers():
    for factor, nu in EXPECTED["dedalus_nu_eps_0.5"].items():
        s = json.loads((HERE / "reference" / "dedalus" / f"ra{factor}" / "summary.json").read_text())
        assert abs(s["Nu_bottom"] - nu) < 1e-4 and abs(s["Nu_top"] - nu) < 1e-4, (factor, s["Nu_bottom"])


@pytest.fixture(scope="module")
def kept():
    reproduce = load_reproduce()

    return json.loads((HERE / "data" / "spam_runs.json").read_text()), reproduce


def test_kept_spam_runs_give_the_claimed_rates(kept):
    runs, reproduce = kept
    for name, claim in EXPECTED["spam_growth"].items():
        s = runs[name]
        t = s["t"]
        lo, hi = claim["window"]
        rate = reproduce.fitted_rate(t, s["roll_amplitude"], lo, hi) * s["params"]["L"]
        assert claim["rate"][0] < rate < claim["rate"][1], (name, rate)


def test_difference_form_runs_all_stopped():
    runs = json.loads((HERE / "data" / "difference_form.json").read_text())
    assert len(runs) >= 5
    for r in runs:
        assert r["stopped_at_t"] is not None and r["stopped_at_t"] < EXPECTED["difference_form_stops_before_t"], r


def test_kelvin_voigt_theory_keeps_the_eps_half_layer_still():
    reproduce = load_reproduce()

    curves = reproduce.theory_curves([1.0, 4.0, 30.0, 100.0])
    fluid, stiff = curves["0.5/0.0"], curves["0.5/0.083"]
    assert all(r > 0 for r in fluid["re"][1:])
    assert all(r < 0 for r in stiff["re"])
    assert math.isclose(fluid["Ra_c"], 3417.34, rel_tol=1e-4)
