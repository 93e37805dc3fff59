"""Quick check of the free expansion of the 2D Lucy gas (papers/free-expansion): runs
`reproduce.py --quick` (N = 1600, t up to 150; about 30 s with the entropy's mesh fields) into a
temporary folder and asserts what that run can honestly show. Thresholds are in expected.json
(README.md explains them). The script runs on the `isomorph` Python package (papers/common.py
says how to install it).

    PY=$(bash validation/setup.sh | tail -n 1)
    $PY -m pytest -q papers/free-expansion/test_free_expansion.py
"""
import json
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
import common  # noqa: E402  (papers/common.py)

EXPECTED = common.expected(HERE)
quick = common.quick_fixture(HERE, "free_expansion_quick.png", "free_expansion_entropy_quick.png")


def test_keys_and_size(quick):
    for k in ("citation", "quick", "parameters", "temperature", "front", "twins", "conservation", "entropy", "seconds"):
        assert k in quick, k
    assert quick["quick"] is True
    p = quick["parameters"]
    assert p["N"] == EXPECTED["n_particles"]
    assert abs(p["V_final_over_V0"] - 4.0) < 1e-9
    assert p["t_end"] >= EXPECTED["t_end_min"]


def test_twins_bitwise_identical(quick):
    tw = quick["twins"]
    assert tw["all_identical"] is EXPECTED["twins_all_frames_identical"]
    assert tw["frames_identical"] == tw["frames_compared"] > 0
    assert tw["early_run"]["max_position_difference"] == 0.0 and tw["long_run"]["max_position_difference"] == 0.0
    assert tw["thermo_temperature_identical"]
    c = tw["isomorph_compare"]
    assert c["identical_steps"] == c["steps"] == quick["parameters"]["long_steps"]
    assert c["first_difference_step"] is None
    assert c["force_max_relative_difference_t0"] == 0.0


def test_energy_offset_is_n_w0_over_2(quick):
    tw = quick["twins"]
    N, h = quick["parameters"]["N"], quick["parameters"]["h"]
    assert abs(tw["energy_offset_expected"] - N * 5.0 / (2 * np.pi * h * h)) < 1e-9
    assert tw["energy_offset_max_relative_error"] < EXPECTED["energy_offset_max_relative_error"]
    assert tw["isomorph_compare"]["energy_offset_relative_error"] < EXPECTED["energy_offset_max_relative_error"]


def test_energy_and_momentum_conserved(quick):
    c = quick["conservation"]
    assert c["md_relative_energy_drift_max"] < EXPECTED["energy_drift_max"]
    assert c["spam_relative_energy_drift_max"] < EXPECTED["energy_drift_max"]
    assert c["momentum_max_abs_component_md"] < EXPECTED["momentum_max"]
    assert c["momentum_max_abs_component_spam"] < EXPECTED["momentum_max"]


def test_temperature_rises_to_a_plateau_below_mean_field(quick):
    T = quick["temperature"]
    k = T["kT_at"]
    assert 0.0 < k["5"] < k["10"] < k["20"] < T["kT_mean_field"]
    band = EXPECTED["kT_plateau_over_mean_field"]
    assert band["min"] < T["kT_plateau_over_mean_field"] < band["max"], T["kT_plateau_over_mean_field"]
    assert T["kT_plateau_std"] < EXPECTED["kT_plateau_std_max"]
    # the budget: 3/8 - w(0)/2 + lattice excess - surface deficit + final correlation hole = E/N - Phi_F/N = plateau
    b = T["budget"]
    assert abs(b["sum"] - b["equals E/N - Phi_F/N"]) < 1e-12
    assert abs(b["sum"] - T["kT_plateau"]) < EXPECTED["kT_plateau_vs_budget_abs_tol"] + 3 * T["kT_plateau_std"]
    pb = EXPECTED["potential_final_band"]
    assert pb["min"] < T["potential_per_particle_final"] < pb["max"]


def test_final_state_is_thermal(quick):
    f = quick["temperature"]["final_state_md"]
    assert f["flow_energy_fraction"] < EXPECTED["flow_energy_fraction_max"]
    sk = EXPECTED["speed_kurtosis"]
    assert abs(f["speed_kurtosis"] - sk["value"]) < sk["abs_tol"]


def test_rarefaction_fan_follows_ritter(quick):
    fr = quick["front"]
    assert abs(fr["head_speed"] - fr["head_speed_ritter"]) < EXPECTED["head_speed_abs_tol"]
    for lev, v, r in zip(fr["levels"], fr["level_speeds"], fr["level_speeds_ritter"]):
        assert abs(v - r) < EXPECTED["level_speed_abs_tol"][f"{lev:g}"], (lev, v, r)


def test_edge_front_between_c0_and_ritter(quick):
    fr = quick["front"]
    band = EXPECTED["front_speed_over_c0"]
    s = fr["front_speed"] / fr["c0"]
    assert band["min"] < s < band["max"], s
    assert s < fr["ritter_front_speed"] / fr["c0"]
    assert abs(fr["front_speed"] - fr["tip_speed_estimate_lone_particle"]) < EXPECTED["front_speed_vs_tip_estimate_abs_tol"]
    t, d = np.array(fr["t"]), np.array(fr["front_beyond_edge"])
    early = t <= fr["fit_window"][1]
    assert np.all(np.diff(d[early]) > 0)   # the front advances until the image fronts meet


ENTROPY = EXPECTED["entropy"]
FINAL_TERMS = ("energy_seen_as_flow ln(T_bar_F/T_bar_0)", "final_temperature_nonuniformity J_T,F",
               "final_density_nonuniformity -J_n,F")


def test_entropy_rises_to_a_plateau_below_ln4(quick):
    e = quick["entropy"]
    band = ENTROPY["plateau_dS"]
    assert abs(e["ln4"] - np.log(4.0)) < 1e-15
    assert band["min"] < e["plateau"]["dS_spam"] < band["max"] < e["ln4"], e["plateau"]
    # at rest the fields' mean temperature is the SPAM energy per particle (E_MD/N + m w(0)/2),
    # to the mesh quadrature (sum_R dA w(R - x) = 1 to ~1e-5 at node spacing 1); at the plateau
    # it is lower by the energy the fields call flow
    p = e["plateau"]
    T = quick["temperature"]
    assert abs(p["T_bar_0"] - (T["energy_per_particle"] + T["w0"] / 2)) < ENTROPY["T_bar_0_vs_energy_abs_tol"]
    assert p["T_bar_F"] < p["T_bar_0"]


def test_entropy_budget_is_an_identity(quick):
    for row in quick["entropy"]["budget_by_field_h"]:
        b = row["budget"]
        assert abs(b["sum"] - b["equals Delta S/Nk"]) < ENTROPY["budget_identity_abs_tol"], row["field_h"]
    assert abs(quick["entropy"]["budget_by_field_h"][0]["budget"]["sum"] - quick["entropy"]["plateau"]["dS_spam"]) < 1e-3


def test_entropy_of_both_twins(quick):
    e = quick["entropy"]
    tw = e["twins"]
    assert tw["rho_v_fields_identical"] == tw["frames"] > 0
    assert tw["e_spam_minus_e_md_minus_self_term_max_abs"] < ENTROPY["twins_e_offset_abs_tol"]
    for a, b in zip(e["series"]["dS_spam"], e["series"]["dS_md_with_self_term"]):
        assert abs(a - b) < ENTROPY["twins_dS_abs_tol"]
    # without its self term the MD twin's e makes a lone particle cold; where finite, the gap is larger
    for row, spam in zip(e["md_own_e_by_field_h"], e["budget_by_field_h"]):
        assert row["field_h"] == spam["field_h"]
        if row["field_h"] > 4.0:
            assert row["dS"] is not None and row["dS"] < spam["budget"]["sum"]


def test_entropy_early_expansion_is_nearly_isentropic(quick):
    s = quick["entropy"]["series"]
    early = [d for t, d in zip(s["t"], s["dS_spam"]) if 0 < t <= ENTROPY["early_t_max"] + 1e-9]
    assert early and max(abs(d) for d in early) < ENTROPY["early_abs_dS_max"]
    # SPAM's own particles never gain entropy: e_i / rho_i = 1/2 exactly
    assert quick["entropy"]["spam_particles_isentropic_max_abs_e_over_rho_minus_half"] == 0.0


def test_entropy_gap_terms_scale_with_h(quick):
    rows = {r["field_h"]: r for r in quick["entropy"]["budget_by_field_h"]}
    assert set(rows) == {3.0, 4.5, 6.0}
    ds = [rows[h]["budget"]["sum"] for h in (3.0, 4.5, 6.0)]
    assert ds[0] < ds[1] < ds[2] < np.log(4.0)
    final = {h: sum(rows[h]["budget"][k] for k in FINAL_TERMS) for h in rows}
    band = ENTROPY["final_terms_ratio_h3_over_h6"]
    assert band["min"] < final[3.0] / final[6.0] < band["max"]
    for h, r in rows.items():
        pred = r["predictions"]["initial_edge_smear_straight_edges"]
        assert abs(r["budget"]["initial_edge_smear +J_n,0"] / pred - 1) < ENTROPY["edge_smear_vs_straight_edges_rel_tol"], h
        f = r["K_flow_over_K_final"] / r["predictions"]["inverse_N_eff_poisson"]
        assert ENTROPY["flow_fraction_over_poisson"]["min"] < f < ENTROPY["flow_fraction_over_poisson"]["max"], (h, f)


def test_entropy_is_mesh_converged(quick):
    coarse, default, fine = quick["entropy"]["mesh"]
    assert coarse["spacing"][0] > default["spacing"][0] > fine["spacing"][0]
    assert abs(fine["dS_last_frame"] - default["dS_last_frame"]) < ENTROPY["mesh_fine_abs_tol"]
    assert abs(coarse["dS_last_frame"] - default["dS_last_frame"]) < ENTROPY["mesh_coarse_abs_tol"]


FULL = json.loads((HERE / "expected.json").read_text())["full"]


def test_full_run_entropy():
    """README.md's entropy numbers of the full run, read from the committed results.json."""
    e = json.loads((HERE / "results.json").read_text())["entropy"]
    p = e["plateau"]
    assert FULL["entropy_plateau_dS"]["min"] < p["dS_spam"] < FULL["entropy_plateau_dS"]["max"] < e["ln4"]
    assert p["dS_spam_std"] < FULL["entropy_plateau_std_max"]
    assert abs(p["dS_md_with_self_term"] - p["dS_spam"]) < FULL["entropy_twins_abs_tol"]
    assert e["twins"]["rho_v_fields_identical"] == e["twins"]["frames"] > 0
    rows = {r["field_h"]: r for r in e["budget_by_field_h"]}
    for h, (lo, hi) in ((4.5, FULL["entropy_dS_by_field_h"]["4.5"]), (6.0, FULL["entropy_dS_by_field_h"]["6.0"])):
        assert lo < rows[h]["budget"]["sum"] < hi, h
    for r in rows.values():
        b = r["budget"]
        assert abs(b["sum"] - b["equals Delta S/Nk"]) < FULL["entropy_budget_identity_abs_tol"]
        pred = r["predictions"]["initial_edge_smear_straight_edges"]
        assert abs(b["initial_edge_smear +J_n,0"] / pred - 1) < FULL["entropy_edge_smear_vs_straight_edges_rel_tol"]
    s = e["series"]
    early = [d for t, d in zip(s["t"], s["dS_spam"]) if 0 < t <= FULL["entropy_early_t_max"] + 1e-9]
    assert len(early) >= 5 and max(abs(d) for d in early) < FULL["entropy_early_abs_dS_max"]
