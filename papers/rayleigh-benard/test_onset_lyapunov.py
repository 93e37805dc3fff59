"""Quick checks of the onset's third resolution, the Lyapunov exponent across onset and the two
initial flows (issue 12 items 2, 5, 4; README "Onset at N = 20196, Lyapunov, two flows"): the
claims recomputed from the kept series (data/onset20k.json, data/lyapunov.json,
data/attractors.json; no SPAM run, ~2 s), against the numbers in expected_onset.json.

    $PY -m pytest -q papers/rayleigh-benard/test_onset_lyapunov.py
"""

import json
import math
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import onset_lyapunov as ol  # noqa: E402

EXPECTED = json.loads((HERE / "expected_onset.json").read_text())
DATA = HERE / "data"


def close(a: float, b: float, rel: float = 1e-6) -> bool:
    return math.isclose(a, b, rel_tol=rel, abs_tol=1e-12)


def synthetic(rate: float, exchange: bool) -> dict:
    """A kept-series stand-in: a standing oscillation (half period 9.5 L/sqrt(T_m)) growing or
    decaying at `rate` (sqrt(T_m)/L), its amplitude traded between the one- and two-pair modes
    (`exchange`) or kept in the one-pair mode, on N = 20196's frames."""
    L = 100.0
    t = np.arange(0.0, 60.0, 0.4)
    a = 1e-3 * np.exp(rate * t) * np.abs(np.cos(math.pi * t / 9.5)) + 1e-7
    # (exchange: the one-pair share of A^2 rises from 0 to 1 over the run, as a_1 took over from
    # a_2 and a_3 at N = 20196, 4 Ra_c, with a faster trade of period 13 L on top)
    share = (t / 60.0) ** 2 * (0.75 + 0.25 * np.cos(2 * math.pi * t / 13.0) ** 2) if exchange else np.ones_like(t)
    return {"params": {"L": L, "Ra_over_Ra_c": 1.0, "n_particles": 0, "amplitude": 1e-3},
            "t": list(t * L), "roll_amplitude": list(a * np.sqrt(share)), "two_pair_amplitude": list(a * np.sqrt(1 - share))}


def test_envelope_rate_is_not_fooled_by_swings_or_modes_trading_energy():
    # The measure recovers the rate of a standing oscillation whose energy moves between the
    # roll modes, within 0.01 sqrt(T_m)/L; the one-pair amplitude alone does not.
    for rate in (-0.08, -0.02, 0.03):
        for exchange in (False, True):
            got = ol.envelope_rate(synthetic(rate, exchange))["rate"]
            assert abs(got - rate) < 0.01, (rate, exchange, got)
    one_pair = ol.envelope_rate(synthetic(0.03, True), pairs=(1,))["rate"]
    assert one_pair - 0.03 > 0.015, one_pair
    # and it is what the module's window says it is
    w = ol.onset_by_envelope({}, {})["window"]
    assert (w["from_L"], w["to_L"], w["period_L"], w["stop"]) == tuple(EXPECTED["envelope"]["window"])


def measured():
    return ol.onset_by_envelope(json.loads((DATA / "onset20k.json").read_text()),
                                json.loads((DATA / "convection.json").read_text()))


def test_envelope_rates_and_the_onset_at_three_resolutions():
    e = EXPECTED["envelope"]
    m = measured()
    for name, rate in e["rates"].items():
        r = m["runs"][name]
        assert close(r["rate"], rate), (name, r["rate"], rate)
        # the same sign with the three-pair mode added and on the one-pair mode alone (N = 20196)
        for key in ("rate_123", "rate_1"):
            if key in r:
                assert (r[key] > 0) == (rate > 0), (name, key, r[key])
    for n, onset in e["onset"].items():
        got = m["onset"][n]
        assert got is not None and close(got["onset"], onset), (n, got)
        assert got["between"][0] < onset < got["between"][1]
    # The bracket at N = 20196: the last decaying and the first growing run at 1e-3.
    assert m["onset"]["20196"]["between"] == e["bracket_20196"]
    # Coarse N: the onset 3.1 (1269), 2.4 (5076); the finest above both and above Kelvin-Voigt.
    o = {n: m["onset"][n]["onset"] for n in ("1269", "5076", "20196")}
    assert o["5076"] < o["1269"] < o["20196"] and o["20196"] > ol.KELVIN_VOIGT_ONSET, o


def test_third_resolution_runs_are_what_they_are_said_to_be():
    kept = json.loads((DATA / "onset20k.json").read_text())
    e = EXPECTED["envelope"]
    assert sorted(kept) == sorted(e["grows"]), sorted(kept)
    for name, s in kept.items():
        p = s["params"]
        assert p["n_particles"] == 20196 and close(p["L"], 100.48880534666534), name
        t_end = s["t"][-1] / p["L"]
        assert close(t_end, e["t_end_L"][name]), (name, t_end)
        a = ol.total_perturbation(s)
        if e["grows"][name]:
            # a roll: Nu in / out well above 1 at the end
            assert a[-1] > 0.15 and s["nu_bottom"][-1] > 1.3 and s["nu_top"][-1] > 1.3, (name, a[-1])
        else:
            # still the conduction state: Nu in = out = 1, the perturbation far below its start
            assert a[-1] < 0.1 * a[0], (name, a[-1], a[0])
            assert abs(s["nu_bottom"][-1] - 1.0) < 0.01 and abs(s["nu_top"][-1] - 1.0) < 0.01, name


def test_the_outcome_follows_the_starting_swing_and_the_start_size():
    # Every 1e-3 run near onset at the three N: it grows if and only if its starting swing (the
    # largest A at 8-20 L/sqrt(T_m)) passes ~0.9e-2; past 1e-2 the growth runs at 0.2-0.32 at
    # 4-5 Ra_c at every N. At N = 20196, 4 Ra_c decays from 1e-3 and grows from 1e-2.
    e = EXPECTED["envelope"]
    m = measured()
    small = {k: r for k, r in m["runs"].items() if r["amplitude"] < 5e-3 and r["rate"] is not None}
    assert len(small) >= 12
    for name, r in small.items():
        assert (r["rate"] > 0) == (r["swing_peak"] > e["swing_threshold"]), (name, r["swing_peak"], r["rate"])
    assert max(r["swing_peak"] for r in small.values() if r["rate"] < 0) < e["swing_threshold"] < \
        min(r["swing_peak"] for r in small.values() if r["rate"] > 0)
    for name, rate in e["growth_phase"].items():
        assert close(m["runs"][name]["growth_phase_rate"], rate), (name, m["runs"][name]["growth_phase_rate"])
    big = m["runs"]["s108-4-a1e-2"]
    assert big["amplitude"] == 1e-2 and big["growth_phase_rate"] > 0.2 and e["grows"]["s108-4-a1e-2"]
    assert m["runs"]["s108-4"]["rate"] < -0.05 and not e["grows"]["s108-4"]


def test_the_swing_has_the_kelvin_voigt_period_at_every_n():
    # The decaying swing's half period (median peak spacing of A) is 8-13 L/sqrt(T_m) at every
    # N; at N = 20196 it is the Kelvin-Voigt layer's pi/Im s (G_s/P = 0.013) within 10% and not
    # shorter: the finest layer's elastic modulus is not larger; its swing is smaller and decays.
    e = EXPECTED["envelope"]["half_period"]
    h = ol.half_periods(json.loads((DATA / "onset20k.json").read_text()),
                        json.loads((DATA / "convection.json").read_text()))
    assert {h[k]["n"] for k in e} == {1269, 5076, 20196}
    for name, hp in e.items():
        assert close(h[name]["half_period_L"], hp), (name, h[name])
        assert 8.0 < hp < 13.0, (name, hp)
        kv = h[name]["kelvin_voigt_half_period_L"]
        if h[name]["n"] == 20196:
            assert 1.0 <= hp / kv < 1.1, (name, hp, kv)


def test_the_step_does_not_set_the_coarse_onset():
    # N = 1269 (3, 3.5, 4 Ra_c) and 5076 (3 Ra_c) at their own step and at the step N = 20196
    # has in units of L/sqrt(T_m): the same swing and the same rate (onset_dt_runs.sh).
    e = EXPECTED["envelope"]["step"]
    got = ol.step_check(json.loads((DATA / "onset_dt.json").read_text()))
    assert sorted(got) == sorted(e)
    for name, r in got.items():
        for key in ("rate", "swing_peak"):
            assert close(r[key], e[name][key]), (name, key, r[key])
    pairs = [(a, b) for a in got for b in got if a < b and a.split("-dt")[0] == b.split("-dt")[0]]
    assert len(pairs) == 4, pairs
    for a, b in pairs:
        ra, rb = got[a], got[b]
        assert max(ra["dt_L"], rb["dt_L"]) > 3 * min(ra["dt_L"], rb["dt_L"])
        assert abs(ra["swing_peak"] / rb["swing_peak"] - 1) < 0.02, (a, b)
        assert abs(ra["rate"] - rb["rate"]) < 0.02 and (ra["rate"] > 0) == (rb["rate"] > 0), (a, b)


def test_lyapunov_exponent_against_ra():
    e = EXPECTED["lyapunov"]
    kept = json.loads((DATA / "lyapunov.json").read_text())
    m = ol.lyapunov_measures(kept)
    got = {f"{r['Ra_over_Ra_c']:.3g}": r for r in m["against_ra"]}
    assert sorted(got) == sorted(e["lambda"]), sorted(got)
    for f, lam in e["lambda"].items():
        assert close(got[f]["lambda"], lam), (f, got[f]["lambda"])
    below = [got[f]["lambda"] for f in e["below_onset"]]
    above = [got[f]["lambda"] for f in e["above_onset"]]
    # Each start is the attractor it was meant to be: conduction below, a steady roll above.
    for f in e["below_onset"]:
        assert got[f]["roll_amplitude"] < 1e-3 and abs(got[f]["nu_bottom"] - 1.0) < 0.02, got[f]
    for f in e["above_onset"]:
        assert got[f]["roll_amplitude"] > 0.1 and got[f]["nu_bottom"] > 1.3, got[f]
    assert max(below) < e["below_max"] and min(below) > e["below_min"], below
    assert min(above) > e["above_min"] and max(above) < e["above_max"], above


def test_lyapunov_converged_in_interval_and_d0_and_seen_by_plain_twins():
    e = EXPECTED["lyapunov"]
    m = ol.lyapunov_measures(json.loads((DATA / "lyapunov.json").read_text()))
    base = next(r["lambda"] for r in m["against_ra"] if close(r["Ra_over_Ra_c"], 8.0))
    # d0 = 1e-10 to 1e-8, K = 5 to 100: the linear regime (at 1e-6 rare discrete events add jumps).
    linear = [r for r in m["convergence_8"] if r["d0"] <= 1e-8]
    assert len(linear) >= 5, m["convergence_8"]
    for r in linear:
        assert abs(r["lambda"] / base - 1.0) < e["convergence_tolerance"], (r, base)
    twin = m["twin_8"]
    assert twin["rate"] is not None
    assert abs(twin["rate"] / base - 1.0) < e["twin_tolerance"], (twin, base)


def test_two_initial_flows_at_n5076_8_ra_c():
    e = EXPECTED["attractors"]
    m = ol.attractor_measures(json.loads((DATA / "attractors.json").read_text()))
    one, two = m["a54-8-sin1"], m["a54-8-sin2"]
    assert [s["pairs"] for s in one["spans"]] == [1] and [s["pairs"] for s in two["spans"]] == [2]
    assert one["t_end"] / one["L"] > 100 and two["t_end"] / two["L"] > 100
    for run, key in ((one, "sin1"), (two, "sin2")):
        for nu in ("nu_bottom", "nu_top", "nu_enthalpy"):
            assert close(run[nu], e[key][nu]), (key, nu, run[nu])
        assert abs(run["nu_bottom"] / run["nu_top"] - 1.0) < 0.01
    assert one["nu_bottom"] - two["nu_bottom"] > 0.1
    # The one-pair flow's two-pair content is its harmonic (constant); inside the two-pair flow
    # the one-pair mode grows: the two-pair flow is not (yet shown to be) a second attractor.
    assert abs(one["rival_rate_L"]) < 1e-3, one["rival_rate_L"]
    assert close(two["rival_rate_L"], e["sin2"]["rival_rate_L"]), two["rival_rate_L"]
    assert two["rival_rate_L"] > 0.02
