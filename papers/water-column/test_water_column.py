"""Quick check of the collapsing water column (papers/water-column): runs `reproduce.py --quick`
(the gated release at N = 625 to T = 4.5 and N = 2500 to T = 2.5, the talk's release at N = 625
to T = 4.5) into a temporary folder and asserts what those runs can honestly show. Thresholds
are in expected.json; Martin & Moyce's numbers come from reference.csv. The script runs on the
`isomorph` Python package (papers/common.py says how to install it).

    PY=$(bash validation/setup.sh | tail -n 1)
    $PY -m pytest -q papers/water-column/test_water_column.py
"""
import json
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
import common  # noqa: E402  (papers/common.py)

EXPECTED = common.expected(HERE)
quick = common.quick_fixture(HERE, "water_column_quick.png", "water_column_scaling_quick.png",
                             "water_column_tensile_quick.png")


def reference():
    import csv
    rows = list(csv.DictReader(l for l in open(HERE / "reference.csv") if not l.startswith("#")))
    zt = np.array([float(r["time"]) for r in rows if r["quantity"] == "Z"])
    zv = np.array([float(r["value"]) for r in rows if r["quantity"] == "Z"])
    o = np.argsort(zt)
    ht = np.array([float(r["time"]) for r in rows if r["quantity"] == "H"])
    hv = np.array([float(r["value"]) for r in rows if r["quantity"] == "H"])
    return zt[o], zv[o], ht, hv


def run_of(results, variant, L):
    got = [r for r in results["runs"] if r["variant"] == variant and r["L"] == L]
    assert len(got) == 1, (variant, L)
    return got[0]


def gated(results):
    return run_of(results, "gated", 25)


def test_keys(quick):
    for k in ("citation", "quick", "parameters", "martin_moyce", "ritter_slope", "runs", "scaling"):
        assert k in quick
    assert sorted((r["variant"], r["L"]) for r in quick["runs"]) == [("gated", 25), ("gated", 50), ("talk", 25)]
    r = gated(quick)
    for k in ("T", "Z", "tau", "H", "H_volume", "n", "mass", "slopes", "energy_drift_engine", "t_release",
              "mean_relative_error_vs_mm", "paired_fraction_final", "seconds", "tensile", "release_energy_jump"):
        assert k in r, k
    assert quick["quick"] is True
    assert r["T"][-1] >= EXPECTED["T_end_min"]


def test_mass_conserved_and_no_escape(quick):
    for r in quick["runs"]:
        assert set(r["n"]) == {r["N"]}
        assert max(r["mass"]) - min(r["mass"]) == 0.0
        assert max(r["disconnected"]) <= EXPECTED["disconnected_particles_max"]
    assert gated(quick)["N"] == EXPECTED["n_particles"]


def test_settled_before_release(quick):
    assert gated(quick)["settled_max_speed"] < EXPECTED["settled_max_speed_max"]
    assert run_of(quick, "gated", 50)["settled_max_speed"] < EXPECTED["settled_max_speed_max"]


def test_front_advances_monotonically(quick):
    Z = np.array(gated(quick)["Z"])
    assert abs(Z[0] - EXPECTED["front_start"]["value"]) < EXPECTED["front_start"]["abs_tol"]
    assert np.all(np.diff(Z) > -EXPECTED["front_monotone_tolerance"])
    assert Z[-1] > Z[0] + 3.0


def test_front_between_wall_and_ritter(quick):
    for r in quick["runs"]:
        T, Z = np.array(r["T"]), np.array(r["Z"])
        # the talk's cut faces first snap inwards (they lose a third of their neighbours)
        lower = EXPECTED["wall_lower_bound"] - (EXPECTED["talk_snap_inwards_max"] if r["variant"] == "talk"
                                                 else EXPECTED["front_start"]["abs_tol"])
        assert np.all(Z >= lower), r["variant"]
        assert np.all(Z <= 1.0 + 2.0 * T + EXPECTED["ritter_upper_bound_tolerance"]), r["variant"]


def test_front_against_martin_moyce(quick):
    r = gated(quick)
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
    r = gated(quick)
    tau, H = np.array(r["tau"]), np.array(r["H"])
    _, _, ht, hv = reference()
    spec = EXPECTED["H_vs_martin_moyce"]
    for t in spec["tau"]:
        assert abs(np.interp(t, tau, H) - np.interp(t, ht, hv)) < spec["abs_tol"], t
    assert H[0] == 1.0 and H[-1] < 0.7


def test_energy_after_release(quick):
    for r in (gated(quick), run_of(quick, "gated", 50)):
        assert r["energy_drift_engine"] < EXPECTED["release_energy_drift_max"]
        assert r["energy_gain_over_gravity_released"] < EXPECTED["energy_gain_over_gravity_released_max"]


def test_times_scale_as_the_column_size(quick):
    """The talk's t_10240 = 2 t_2560 = 4 t_640: with g L fixed, N = 2500 reaches each front position
    at twice the time of N = 625, and the fronts collapse on t/L."""
    spec = EXPECTED["scaling"]
    pair = quick["scaling"]["gated"]["ratios"][0]
    assert (pair["N_small"], pair["N_large"], pair["expected"]) == (625, 2500, spec["expected_ratio"])
    got = [x for x in pair["t_ratio_by_Z"] if x is not None]
    assert len(got) >= 3
    for x in got:
        assert abs(x - spec["expected_ratio"]) < spec["each_abs_tol"], got
    assert abs(pair["mean"] - spec["expected_ratio"]) < spec["mean_abs_tol"], pair["mean"]
    assert quick["scaling"]["gated"]["collapse_max_spread_over_Z"] < spec["collapse_max_spread_over_Z"]


def test_talk_release_is_slower_and_adds_the_cut_energy(quick):
    g, t = gated(quick), run_of(quick, "talk", 25)
    spec = EXPECTED["talk"]
    assert t["slopes"]["2-4"] < g["slopes"]["2-4"] - spec["slope_2_4_below_gated_by"], (t["slopes"], g["slopes"])
    assert t["Z_at"]["4.0"] < g["Z_at"]["4.0"]
    # removing gates changes no energy; removing periodic sides gives the gradient potential two
    # new faces (the jump counts the add-ons' energy; the EOS part of the cut follows in the first steps)
    assert g["release_energy_jump"] == 0.0
    assert t["release_energy_jump"] > 0.0
    assert t["energy_drift_engine"] < spec["release_energy_drift_max"]
    # the gated block is mirror-symmetric about its centre line and stays so
    assert g["left_right_max_difference"] < spec["symmetric_gated_Z_abs_tol"]


def fractions(r, lo, hi, key="tensile_fraction"):
    T = np.array(r["tensile"]["T"])
    v = np.array([np.nan if x is None else x for x in r["tensile"][key]])
    sel = (T >= lo - 1e-6) & (T <= hi + 1e-6)
    assert sel.any(), (lo, hi)
    return v[sel]


def test_tensile_regions_gated(quick):
    spec = EXPECTED["tensile"]
    r = gated(quick)
    assert fractions(r, 0.0, 0.0)[0] < spec["gated_release_fraction_max"]
    assert np.nanmax(fractions(r, 0.0, spec["gated_interior_early_T_max"], "interior_tensile_fraction")) \
        < spec["gated_interior_early_max"]
    assert np.nanmax(fractions(r, spec["gated_late_T_min"], 99.0)) > spec["gated_late_fraction_min"]
    T, minP = np.array(r["tensile"]["T"]), np.array(r["tensile"]["min_P"])
    assert np.all(minP[T >= 1.0] < 0.0)
    # P = rho^3 - rho^2 > -4/27 for any density: the mesh average of the particles' P too
    assert np.all(minP > -4.0 / 27.0)


def test_tensile_regions_talk(quick):
    spec = EXPECTED["tensile"]
    r, g = run_of(quick, "talk", 25), gated(quick)
    lo, hi = spec["talk_T_range"]
    assert np.all(fractions(r, lo, hi) > spec["talk_fraction_min"])
    # frames fall within 0.05 of T = 0.5
    assert fractions(r, 0.45, 0.55, "interior_tensile_fraction")[0] > spec["talk_interior_at_half_min"]
    assert np.min(fractions(r, lo, hi, "min_P")) < np.min(fractions(g, lo, hi, "min_P"))


FULL = json.loads((HERE / "expected.json").read_text())["full"]


def test_full_run_claims():
    """README.md's numbers of the full run, read from the committed results.json (nothing is run):
    the talk's t_10240 = 2 t_2560 = 4 t_640 with g L fixed, the fronts against Martin & Moyce, the
    talk's release against the gated one, and the tensile regions."""
    res = json.loads((HERE / "results.json").read_text())
    assert res["quick"] is False
    for variant in ("gated", "talk"):
        assert sorted(r["L"] for r in res["runs"] if r["variant"] == variant) == FULL["sizes"], variant
    sc = FULL["scaling_gated"]
    pairs = res["scaling"]["gated"]["ratios"]
    assert [[p["N_small"], p["N_large"]] for p in pairs] == sc["pairs"]
    for pair, each, mean in zip(pairs, sc["each_abs_tol"], sc["mean_abs_tol"]):
        assert pair["expected"] == sc["expected"]
        got = [x for x in pair["t_ratio_by_Z"] if x is not None]
        assert len(got) >= 8, pair
        assert max(abs(x - sc["expected"]) for x in got) < each, pair
        assert abs(pair["mean"] - sc["expected"]) < mean, pair
    # the larger pair is closer to the talk's factor 2 than the smaller one
    assert abs(pairs[1]["mean"] - 2.0) < abs(pairs[0]["mean"] - 2.0)
    assert res["scaling"]["gated"]["collapse_max_spread_over_Z"] < FULL["collapse_gated_spread_over_Z_max"]

    mm = res["martin_moyce"]
    zt, zv, ht, hv = reference()
    for r in res["runs"]:
        if r["variant"] != "gated" or r["N"] < FULL["gated_slopes_vs_martin_moyce_abs_tol"]["N_min"]:
            continue
        assert r["max_relative_error_vs_mm"] < FULL["gated_Z_vs_martin_moyce_max_relative_error"]["max"], r["N"]
        for window in ("2-4", "5-9"):
            assert abs(r["slopes"][window] - mm["slope_" + window]) < FULL["gated_slopes_vs_martin_moyce_abs_tol"]["abs_tol"]
        for tau in FULL["H_vs_martin_moyce"]["tau"]:
            assert abs(np.interp(tau, r["tau"], r["H"]) - np.interp(tau, ht, hv)) < FULL["H_vs_martin_moyce"]["abs_tol"]

    talk = sorted((r for r in res["runs"] if r["variant"] == "talk"), key=lambda r: r["L"])
    gated_runs = sorted((r for r in res["runs"] if r["variant"] == "gated"), key=lambda r: r["L"])
    slopes = [r["slopes"]["2-4"] for r in talk]
    assert slopes == sorted(slopes) and FULL["talk_slope_2_4_rises_with_N"]
    assert abs(slopes[-1] - mm["slope_2-4"]) < FULL["talk_largest_slope_2_4_vs_martin_moyce_abs_tol"]
    for t, g in zip(talk, gated_runs):
        assert t["slopes"]["2-4"] < g["slopes"]["2-4"] and t["slopes"]["5-9"] < g["slopes"]["5-9"], t["L"]
        assert g["release_energy_jump"] == 0.0
    jumps = [r["release_energy_jump_over_gravity_released"] for r in talk]
    band = FULL["talk_release_energy_jump_ratio_per_doubling"]
    for small, large in zip(jumps, jumps[1:]):
        assert band["min"] < small / large < band["max"], jumps

    spec = FULL["tensile"]
    for g in gated_runs:
        assert np.nanmax(fractions(g, 0.0, spec["gated_interior_T_max"], "interior_tensile_fraction")) \
            < spec["gated_interior_fraction_max"], g["N"]
        assert np.min(fractions(g, 0.0, spec["gated_interior_T_max"], "min_P")) > spec["gated_min_P_before_T_max"], g["N"]
        assert np.min(fractions(g, spec["gated_late_T_min"], 99.0)) > spec["gated_late_fraction_min"], g["N"]
    near = (spec["talk_T"] - 0.05, spec["talk_T"] + 0.05)   # frames fall within 0.05 of the target T
    for t in talk:
        assert fractions(t, *near)[0] > spec["talk_fraction_min"], t["N"]
        assert fractions(t, *near, "min_P")[0] < spec["talk_min_P_max"], t["N"]
