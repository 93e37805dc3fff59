"""The onset's third resolution, the Lyapunov exponent across onset and two initial flows (issue 12
items 2, 5, 4): extraction of the kept series from runs/, what they show, and their figures.

    python onset_lyapunov.py perturb IN.xyz OUT.xyz --delta 1e-8   # a copy with positions moved by delta
    python reproduce.py --extract --onset-only       # data/onset20k.json   (onset_runs.sh)
    python reproduce.py --extract --lyapunov-only    # data/lyapunov.json   (lyapunov_runs.sh)
    python reproduce.py --extract --attractors-only  # data/attractors.json (attractor_runs.sh)

reproduce.py draws onset20k.png, lyapunov.png and attractors.png with the functions here.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import analyse  # noqa: E402
import linear_stability as ls  # noqa: E402


def _reproduce():
    """This folder's reproduce.py under its own module name: in the test command's one pytest
    session a bare `import reproduce` finds another paper's (papers/common.py)."""
    sys.path.insert(0, str(HERE.parent))
    import common

    return common.load_reproduce(HERE, "rayleigh_benard_reproduce")

DATA = HERE / "data"
RUNS = HERE / "runs"


def trajectory(run: Path) -> Path:
    """The run's trajectory; a run stopped at the wall-clock limit (SIGTERM) keeps its frames so
    far in its checkpoint (`isomorph run --resume` continues it)."""
    done = run / "out" / "trajectory.xyz"
    return done if done.exists() else run / "out" / "checkpoint" / "trajectory.xyz"


def pair_amplitude(cols, params, pairs: int) -> float:
    """v_y on `pairs` roll pairs, cos(2 pi pairs x/W + phase) sin(pi y/L), phase-free."""
    L, W = params["L"], params["width"]
    x, y = cols["pos"][:, 0], cols["pos"][:, 1]
    s = np.sin(math.pi * y / L)
    a = [float(cols["vel"][:, 1] @ phi / (phi @ phi))
         for phi in (np.cos(2 * math.pi * pairs * x / W) * s, np.sin(2 * math.pi * pairs * x / W) * s)]
    return math.hypot(*a)


def flow_series(run: Path, nusselt: bool = True) -> dict:
    """Per frame: the one-, two- and three-pair roll amplitudes, max |v_y|, the kinetic energy,
    and (with `nusselt`) the flux Nu and the exact wall Nu (`analyse.wall_heat`)."""
    params = json.loads((run / "params.json").read_text())
    out: dict = {"params": params, "t": [], "roll_amplitude": [], "two_pair_amplitude": [],
                 "three_pair_amplitude": [], "max_vy": [], "kinetic_energy": [], "nu_enthalpy": [], "nu_bottom": [], "nu_top": []}
    for meta, c in analyse.frames(str(trajectory(run))):
        out["t"].append(meta["time"])
        for key, pairs in (("roll_amplitude", 1), ("two_pair_amplitude", 2), ("three_pair_amplitude", 3)):
            out[key].append(pair_amplitude(c, params, pairs))
        out["max_vy"].append(float(np.abs(c["vel"][:, 1]).max()))
        out["kinetic_energy"].append(float(0.5 * (c["masses"] * (c["vel"][:, :2] ** 2).sum(1)).sum()))
        if nusselt:
            nu = analyse.nusselt_of_frame(c, params)
            out["nu_enthalpy"].append(nu["enthalpy"])
            out["nu_bottom"].append(nu["wall_bottom"])
            out["nu_top"].append(nu["wall_top"])
    return out


# ---------------------------------------------------------------- the third resolution

def extract_onset() -> list[str]:
    """data/onset20k.json: each run under runs/onset/s108-* (onset_runs.sh: each made in
    segments continued with `isomorph run --resume`, so one trajectory), with a continuation
    RUN + "b" (started from RUN's final state with the clock at 0), where there is one, appended
    on RUN's clock."""
    kept = {}
    for run in sorted((RUNS / "onset").glob("s108-*")):
        if run.name.endswith("b") or not trajectory(run).exists():
            continue
        s = flow_series(run)
        more = run.parent / (run.name + "b")
        if trajectory(more).exists():
            c = flow_series(more)
            t0 = s["t"][-1]
            for key, values in c.items():
                if key == "t":
                    s["t"] += [t0 + t for t in values[1:]]
                elif key != "params":
                    s[key] += values[1:]
            s["continued_from_t"] = t0
        kept[run.name] = s
    (DATA / "onset20k.json").write_text(json.dumps(kept) + "\n")
    # The step check (onset_dt_runs.sh): N = 1269 and 5076 near onset at two steps.
    dt = {run.name: flow_series(run) for run in sorted((RUNS / "onset" / "dt").glob("d*")) if trajectory(run).exists()}
    if dt:
        (DATA / "onset_dt.json").write_text(json.dumps(dt) + "\n")
    return list(kept) + list(dt)


def step_check(kept: dict) -> dict:
    """Each run of onset_dt_runs.sh: its envelope rate and starting swing (envelope_rate), with
    its step in units of L/sqrt(T_m)."""
    out = {}
    for name, s in kept.items():
        p = s["params"]
        r = envelope_rate(s)
        out[name] = {"n": p["n_particles"], "Ra_over_Ra_c": p["Ra_over_Ra_c"], "dt": p["dt"], "dt_L": p["dt"] / p["L"],
                     "rate": r["rate"], "window_L": r["window_L"], "swing_peak": r["swing_peak"],
                     "max": float(total_perturbation(s).max())}
    return out


def log_rate(t, a, t_from: float, t_to: float) -> float | None:
    """Least-squares slope of ln a over from <= t <= to."""
    t, a = np.asarray(t), np.asarray(a)
    use = (t >= t_from) & (t <= t_to) & (a > 0)
    if use.sum() < 3:
        return None
    return float(np.polyfit(t[use], np.log(a[use]), 1)[0])


# ---------------------------------------------------------------- growth or decay, alike at every N

# The roll modes exchange energy (at N = 20196 the one-, two- and three-pair amplitudes swap while
# their sum holds), and the starting mode swings as a standing (elastic) oscillation: neither the
# one-pair amplitude nor its last few frames say whether the perturbation grows. The measure:
# the total perturbation A = sqrt(a_1^2 + a_2^2) (v_y on one and two roll pairs: the pairs kept at
# every N; a_3 is kept only at N = 20196, where the rate with it is reported beside), its envelope
# sqrt(<A^2>) (the mean of A^2 over the trailing ENVELOPE_PERIOD_L, about one swing: for a mode
# growing or decaying as exp(s t) while it oscillates or trades energy with the others, <A^2>
# goes as exp(2 s t)), and the least-squares rate of ln envelope over t sqrt(T_m)/L from
# ENVELOPE_FROM_L (after the starting swing) to ENVELOPE_TO_L, or to where A first passes
# ENVELOPE_STOP (a roll near saturation, 0.2-0.3: the end of the linear growth), whichever is
# first.
ENVELOPE_FROM_L = 20.0
ENVELOPE_TO_L = 60.0
ENVELOPE_PERIOD_L = 10.0
ENVELOPE_STOP = 0.1
# Between the largest starting swing (max A at 8-20 L/sqrt(T_m)) of a 1e-3 run that decays
# (8.6e-3, N = 1269, 3 Ra_c) and the smallest of one that grows (9.5e-3, N = 5076, 3 Ra_c).
SWING_THRESHOLD = 9.0e-3
PAIR_KEYS = {1: "roll_amplitude", 2: "two_pair_amplitude", 3: "three_pair_amplitude"}


def total_perturbation(s: dict, pairs=(1, 2)) -> np.ndarray:
    return np.sqrt(sum(np.asarray(s[PAIR_KEYS[k]], dtype=float) ** 2 for k in pairs))


def swing_envelope(t, a, period: float) -> np.ndarray:
    """sqrt of the mean of a^2 over the trailing `period` (the frames in [t - period, t])."""
    t, a = np.asarray(t), np.asarray(a)
    return np.array([math.sqrt(float(np.mean(a[(t >= ti - period - 1e-9) & (t <= ti)] ** 2))) for ti in t])


def envelope_rate(s: dict, pairs=(1, 2), t_from: float = ENVELOPE_FROM_L, t_to: float = ENVELOPE_TO_L,
                  period: float = ENVELOPE_PERIOD_L, stop: float = ENVELOPE_STOP) -> dict:
    """The growth (> 0) or decay rate, in sqrt(T_m)/L, of the total perturbation's envelope over
    the stated window (see ENVELOPE_*), with the window and the envelope at its ends."""
    p = s["params"]
    t = np.asarray(s["t"]) / p["L"]
    a = total_perturbation(s, pairs)
    env = swing_envelope(t, a, period)
    end = min(t_to, float(t[-1]))
    over = np.nonzero((t >= t_from) & (a > stop))[0]
    if len(over):
        end = min(end, float(t[over[0]]))
    use = (t >= t_from) & (t <= end + 1e-9)
    swing = (t >= 8.0) & (t <= t_from)
    out = {"swing_peak": float(a[swing].max()) if swing.any() else None,"Ra_over_Ra_c": p["Ra_over_Ra_c"], "n": p["n_particles"], "amplitude": p["amplitude"], "pairs": list(pairs),
           "window_L": [t_from, end], "frames": int(use.sum()), "rate": None, "t_end_L": float(t[-1])}
    # The growth phase of a run that grows: the rate of ln A from its first passage above 1e-2
    # (where every run that grows has left the swing) to its first above ENVELOPE_STOP.
    g = growth_window_rate(t, a, 1e-2, stop)
    out["growth_phase_rate"], out["growth_phase_L"] = g["rate"], g.get("window")
    if use.sum() >= 3:
        out["rate"] = float(np.polyfit(t[use], np.log(env[use]), 1)[0])
        out["envelope_from"] = float(env[use][0])
        out["envelope_to"] = float(env[use][-1])
        # The same fit on each half of the window: a rate that changes sign inside the window
        # (decay, then growth) shows here.
        tu, eu = t[use], np.log(env[use])
        half = tu <= 0.5 * (tu[0] + tu[-1])
        out["rate_halves"] = [float(np.polyfit(tu[m], eu[m], 1)[0]) if m.sum() >= 3 else None for m in (half, ~half)]
    return out


def ln_ra_crossing(points) -> dict | None:
    """The zero of the rate, interpolated in ln Ra between the last decaying and the first growing
    run (points: (Ra/Ra_c, rate), every measured Ra), as the README's onsets are."""
    pts = sorted((f, r) for f, r in points if r is not None)
    for (f0, r0), (f1, r1) in zip(pts, pts[1:]):
        if r0 <= 0.0 < r1:
            l0, l1 = math.log(f0), math.log(f1)
            return {"onset": math.exp(l0 + (l1 - l0) * (-r0) / (r1 - r0)), "between": [f0, f1], "rates": [r0, r1]}
    return None


def onset_by_envelope(onset: dict, convection: dict) -> dict:
    """The envelope rate of every eps = 1.5 mode-started run at N = 1269, 5076 (convection.json)
    and 20196 (onset20k.json), and the onset interpolated at each N; at N = 20196 also with the
    three-pair amplitude added and on the one-pair amplitude alone, as checks of the measure."""
    runs = {k: v for k, v in convection.items()
            if v["params"]["perturbation"] == "mode" and v["params"]["epsilon"] == 1.5 and v["params"]["amplitude"] < 5e-3}
    runs.update(onset)  # (a run started larger, as the amplitude check, is measured but not interpolated)
    out: dict = {"window": {"from_L": ENVELOPE_FROM_L, "to_L": ENVELOPE_TO_L, "period_L": ENVELOPE_PERIOD_L,
                            "stop": ENVELOPE_STOP}, "runs": {}, "onset": {}}
    for name, s in runs.items():
        r = envelope_rate(s)
        if "three_pair_amplitude" in s:
            r["rate_123"] = envelope_rate(s, (1, 2, 3))["rate"]
            r["rate_1"] = envelope_rate(s, (1,))["rate"]
        out["runs"][name] = r
    small = [r for r in out["runs"].values() if r["amplitude"] < 5e-3]
    for n in sorted({r["n"] for r in small}):
        out["onset"][str(n)] = ln_ra_crossing([(r["Ra_over_Ra_c"], r["rate"]) for r in small if r["n"] == n])
    for key in ("rate_123", "rate_1"):
        pts = [(r["Ra_over_Ra_c"], r.get(key)) for r in small if r["n"] == 20196]
        out["onset"]["20196_" + key[5:]] = ln_ra_crossing(pts)
    return out


# ---------------------------------------------------------------- Lyapunov

def perturb(src: str, dst: str, delta: float, seed: int = 1) -> None:
    """Copies an extended-XYZ frame with every position moved by a random vector (no net shift),
    scaled so that the whole displacement is `delta` in configuration space."""
    with open(src) as f:
        lines = f.read().splitlines()
    n = int(lines[0])
    props = lines[1].split("Properties=")[1].split()[0].split(":")
    col, offset = None, 0
    for name, _, count in zip(props[::3], props[1::3], props[2::3]):
        if name == "pos":
            col = offset
        offset += int(count)
    if col is None:
        raise SystemExit(f"{src}: no pos column")
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n, 2))
    d -= d.mean(axis=0)
    d *= delta / np.sqrt((d**2).sum())
    out = lines[:2]
    for i in range(n):
        f = lines[2 + i].split()
        for k in range(2):
            f[col + k] = repr(float(f[col + k]) + float(d[i, k]))
        out.append(" ".join(f))
    Path(dst).write_text("\n".join(out) + "\n")


def twin_separation(ref: Path, pert: Path) -> dict:
    """Phase-space distance sqrt(sum |dr|^2 + |dv|^2 + de^2) (minimum image in x) of two runs'
    frames, against time: the Benettin exponent's independent check."""
    params = json.loads((ref / "params.json").read_text())
    W = params["width"]
    t, d = [], []
    for (ma, a), (_, b) in zip(analyse.frames(str(trajectory(ref))), analyse.frames(str(trajectory(pert)))):
        dr = b["pos"][:, :2] - a["pos"][:, :2]
        dr[:, 0] -= W * np.round(dr[:, 0] / W)
        dv = b["vel"][:, :2] - a["vel"][:, :2]
        de = b["specific_energy"] - a["specific_energy"]
        t.append(ma["time"])
        d.append(float(np.sqrt((dr**2).sum() + (dv**2).sum() + (de**2).sum())))
    return {"t": t, "separation": d}


def extract_lyapunov() -> list[str]:
    kept: dict = {"runs": {}, "prepared": {}, "twin": {}}
    for run in sorted((RUNS / "lyapunov").glob("ly-*")):
        report = run / "out" / "lyapunov.json"
        if not report.exists():
            continue
        r = json.loads(report.read_text())
        p = json.loads((run / "params.json").read_text())
        kept["runs"][run.name] = {
            "Ra_over_Ra_c": p["Ra_over_Ra_c"], "L": p["L"], "n": r["n_particles"], "dt": r["dt"],
            "every": round(r["interval_time"] / r["dt"]), "d0": r["initial_separation"],
            "lambda": r["lyapunov_exponent"], "uncertainty": r["uncertainty"], "intervals": r["intervals"],
            "steps": r["steps"], "log_separation": r["log_separation"]}
    for run in sorted((RUNS / "lyapunov").glob("prep-*")):
        if trajectory(run).exists():
            kept["prepared"][run.name] = flow_series(run)
    for ref in sorted((RUNS / "lyapunov").glob("twin-*-ref")):
        pert = ref.parent / ref.name.replace("-ref", "-pert")
        if trajectory(ref).exists() and trajectory(pert).exists():
            kept["twin"][ref.name[: -len("-ref")]] = twin_separation(ref, pert)
    (DATA / "lyapunov.json").write_text(json.dumps(kept) + "\n")
    return list(kept["runs"]) + list(kept["twin"])


def growth_window_rate(t, d, low: float, high: float) -> dict:
    """The separation's growth rate between its first passage above `low` and its first above
    `high`."""
    t, d = np.asarray(t), np.asarray(d)
    above_low = np.nonzero(d > low)[0]
    above_high = np.nonzero(d > high)[0]
    if not len(above_low) or not len(above_high):
        return {"rate": None}
    i0, i1 = int(above_low[0]), int(above_high[0])
    return {"rate": log_rate(t, d, t[i0], t[i1]), "window": [float(t[i0]), float(t[i1])]}


# ---------------------------------------------------------------- two initial flows

def extract_attractors() -> list[str]:
    kept = {run.name: flow_series(run) for run in sorted((RUNS / "attractors").glob("*")) if trajectory(run).exists()}
    (DATA / "attractors.json").write_text(json.dumps(kept) + "\n")
    return list(kept)


# ---------------------------------------------------------------- measures and figures

KELVIN_VOIGT_ONSET = 2.27  # Ra/Ra_c of the Kelvin-Voigt layer with G_s/P = 0.013 (README, onset)


def onset_measures(onset: dict, convection: dict) -> dict:
    """The N = 20196 runs beside the same Ra at N = 1269 and 5076, on the time L/sqrt(T_m) (the
    roll's and the lattice's elastic dynamics both scale with it): the first minimum of the
    starting mode, the amplitude at matching times, the largest amplitude reached, and the rate
    of ln a over the last 4 L/sqrt(T_m) of the N = 20196 run and over the same window at the
    other N."""
    out: dict = {}
    for name, s in onset.items():
        p = s["params"]
        f = p["Ra_over_Ra_c"]
        t = np.array(s["t"]) / p["L"]
        a = np.array(s["roll_amplitude"])
        i_min = int(np.argmin(np.where(t < 8.0, a, np.inf)))  # the starting swing's minimum
        # The swing after that minimum: its peak, the next minimum (where the swing passes near
        # zero, as a standing oscillation does), and the peaks of the swings after it, whose
        # envelope gives the growth or decay rate of an oscillating mode.
        i_peak = i_min + int(np.argmax(a[i_min:]))
        i_next = i_peak + int(np.argmin(a[i_peak:]))
        peaks = [i for i in range(max(i_peak, 1), len(a) - 1) if a[i - 1] < a[i] >= a[i + 1]]
        envelope = (float(np.polyfit(t[peaks], np.log(a[peaks]), 1)[0]) if len(peaks) >= 2 else None)
        window = [float(t[-1] - 4.0), float(t[-1])]
        row = {"Ra_over_Ra_c": f, "n": p["n_particles"], "L": p["L"], "dt": p["dt"], "t_end_L": float(t[-1]),
               "start": float(a[0]), "first_min_t_L": float(t[i_min]), "first_min": float(a[i_min]),
               "swing_peak_t_L": float(t[i_peak]), "swing_peak": float(a[i_peak]),
               "next_min_t_L": float(t[i_next]), "next_min": float(a[i_next]),
               "peaks_t_L": [float(t[i]) for i in peaks], "peaks": [float(a[i]) for i in peaks],
               "envelope_rate": envelope,
               "final": float(a[-1]), "max": float(a.max()), "grew_30x": bool(a.max() > 30 * a[0]),
               "window_L": window, "rate_window": log_rate(t, a, *window),
               "nu_bottom_last": s["nu_bottom"][-1], "nu_top_last": s["nu_top"][-1]}
        others = {}
        for key, c in convection.items():
            q = c["params"]
            if q["perturbation"] != "mode" or q["epsilon"] != 1.5 or abs(q["Ra_over_Ra_c"] - f) > 1e-6:
                continue
            tq = np.array(c["t"]) / q["L"]
            aq = np.array(c["roll_amplitude"])
            others[str(q["n_particles"])] = {
                "run": key, "first_min_t_L": float(tq[int(np.argmin(np.where(tq < 8.0, aq, np.inf)))]),
                "first_min": float(aq[tq < 8.0].min()),
                "at_t_end_L": float(np.interp(t[-1], tq, aq)), "rate_window": log_rate(tq, aq, *window),
                "max_before_t_end": float(aq[tq <= t[-1]].max()),
                "swing_peak": float(aq[(tq > 8.0) & (tq < 20.0)].max())}
        row["same_ra"] = others
        out[name] = row
    return out


def swing_half_period(s: dict, t_from: float = 15.0, t_to: float = ENVELOPE_TO_L, guard: float = 3.0,
                      floor: float = 1e-4) -> dict:
    """The median spacing, in L/sqrt(T_m), of the total perturbation's peaks (each the largest A within
    `guard` either side and above `floor`, 10x the particle noise) between t_from and t_to, before
    A passes ENVELOPE_STOP: half the period
    of a standing oscillation (A is phase-free, so it peaks twice a period). For the
    Kelvin-Voigt layer at G_s/P = 0.013 the oscillating mode has Im s = 0.33-0.35 sqrt(T_m)/L at
    2-4 Ra_c, a half period pi/Im s of 9.0-9.5."""
    p = s["params"]
    t = np.asarray(s["t"]) / p["L"]
    a = total_perturbation(s)
    over = np.nonzero((t >= t_from) & (a > ENVELOPE_STOP))[0]
    stop = min(t_to, float(t[over[0]]) if len(over) else np.inf)
    peaks = [float(t[i]) for i in range(len(a)) if t_from <= t[i] <= stop and 0 < i < len(a) - 1
             and a[i] >= a[np.abs(t - t[i]) <= guard].max() and a[i] > floor]
    # The median spacing: a peak lost where the modes trade energy doubles one spacing.
    spacing = float(np.median(np.diff(peaks))) if len(peaks) >= 3 else None
    return {"peaks_L": peaks, "half_period_L": spacing}


def figure_onset20k(path: Path, onsets: dict | None = None) -> dict:
    """Left: the total perturbation A = sqrt(a_1^2 + a_2^2) on t sqrt(T_m)/L at N = 20196 beside
    N = 1269 and 5076 at 3 and 4 Ra_c; middle: the envelope rate (onset_by_envelope) against
    Ra/Ra_c at the three N, with the fluid and Kelvin-Voigt theory; right: the onset against N
    (this measure, and `onsets`, the README's earlier per-run measure, where given)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker
    from dataclasses import replace

    onset = json.loads((DATA / "onset20k.json").read_text())
    convection = json.loads((DATA / "convection.json").read_text())
    m = onset_measures(onset, convection)
    env = onset_by_envelope(onset, convection)
    fig, ax = plt.subplots(1, 3, figsize=(17, 4.6))
    colors = {1269: "C0", 5076: "C3", 20196: "C2"}
    for key, c in sorted(convection.items()):
        q = c["params"]
        if key in env["runs"] and round(q["Ra_over_Ra_c"], 6) in (3.0, 4.0):
            ax[0].semilogy(np.array(c["t"]) / q["L"], total_perturbation(c), "-" if q["Ra_over_Ra_c"] > 3.5 else "--",
                           color=colors[q["n_particles"]], lw=0.8, alpha=0.6,
                           label=f"N = {q['n_particles']}, {q['Ra_over_Ra_c']:.3g} Ra_c")
    styles = {3.0: "--", 4.0: "-", 5.0: "-.", 6.0: (0, (1, 1))}
    for name, s in sorted(onset.items(), key=lambda kv: kv[1]["params"]["Ra_over_Ra_c"]):
        q = s["params"]
        f = round(q["Ra_over_Ra_c"], 6)
        big = q["amplitude"] > 5e-3
        ax[0].semilogy(np.array(s["t"]) / q["L"], total_perturbation(s), ls=":" if big else styles.get(f, "-"),
                       color="k" if big else colors[20196], lw=1.8,
                       label=f"N = 20196, {f:.3g} Ra_c" + (f", start {q['amplitude']:g}" if big else ""))
    ax[0].axvspan(ENVELOPE_FROM_L, ENVELOPE_TO_L, color="0.9", zorder=0)
    ax[0].axhline(ENVELOPE_STOP, color="0.6", lw=0.8)
    ax[0].axhline(SWING_THRESHOLD, color="C1", lw=0.8, ls="--")
    ax[0].text(31.0, SWING_THRESHOLD * 1.15, "starting swing: grows above, decays below", color="C1", fontsize=7)
    ax[0].set_xlim(0, 62)
    ax[0].set_ylim(1e-5, 0.5)
    ax[0].set_xlabel(r"t $\sqrt{T_m}/L$")
    ax[0].set_ylabel(r"total perturbation $\sqrt{a_1^2 + a_2^2}$ (v_y on 1 and 2 roll pairs)")
    ax[0].legend(fontsize=6.5, ncol=2, loc="lower right")
    rp = _reproduce()
    import linear_stability as ls_

    base, ra_c = rp.case_for(1.5)
    factors = np.geomspace(1.5, 8.0, 16)
    for stiffness, style, label in ((0.0, "-", "fluid"), (rp.SHEAR_MODULUS["4"], "--", "Kelvin-Voigt G_s/P = 0.013")):
        rates = [ls_.compressible_growth_rate(replace(base.at_rayleigh(f * ra_c), lattice_stiffness=stiffness), math.pi,
                                              32).real for f in factors]
        ax[1].semilogx(factors, rates, "k" + style, lw=1, label=label)
    for n in (1269, 5076, 20196):
        pts = sorted((r["Ra_over_Ra_c"], r["rate"]) for name, r in env["runs"].items()
                     if r["n"] == n and r["rate"] is not None and onset.get(name, {}).get("params", {}).get("amplitude", 1e-3) < 5e-3)
        if pts:
            ax[1].semilogx(*zip(*pts), "o-", color=colors[n], lw=1, label=f"SPAM N = {n}")
        o = env["onset"].get(str(n))
        if o:
            ax[1].semilogx([o["onset"]], [0.0], "x", color=colors[n], ms=10, mew=2)
    ax[1].axhline(0, color="k", lw=0.5)
    ax[1].set_xticks([1.5, 2, 3, 4, 5, 6, 8])
    ax[1].xaxis.set_major_formatter(matplotlib.ticker.ScalarFormatter())
    ax[1].xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax[1].set_xlabel("Ra / Ra_c")
    ax[1].set_ylabel(r"envelope rate [$\sqrt{T_m}/L$], window " + f"{ENVELOPE_FROM_L:g}-{ENVELOPE_TO_L:g} L")
    ax[1].legend(fontsize=7)
    pts = sorted((int(n), o["onset"]) for n, o in env["onset"].items() if n.isdigit() and o)
    if pts:
        ax[2].semilogx(*zip(*pts), "ko-", label="SPAM onset, envelope rate (interpolated in ln Ra)")
    if onsets:
        old = sorted((int(k.split("N")[1]), v) for k, v in onsets.items() if v is not None)
        if old:
            ax[2].semilogx(*zip(*old), "s", color="0.5", mfc="none", label="earlier measure (README table)")
    for n, o in env["onset"].items():
        if n.isdigit() and not o:
            rates = sorted((r["Ra_over_Ra_c"], r["rate"]) for r in env["runs"].values() if r["n"] == int(n) and r["rate"] is not None)
            low = max(f for f, r in rates if r <= 0)
            ax[2].semilogx([int(n)], [low], "^", color=colors[int(n)], ms=9, label=f"N = {n}: above {low:.3g} Ra_c (bound)")
    ax[2].axhline(KELVIN_VOIGT_ONSET, color="k", ls="--", lw=1, label="Kelvin-Voigt, G_s/P = 0.013")
    ax[2].axhline(1.0, color="k", ls=":", lw=1, label="fluid")
    ax[2].set_xlabel("N")
    ax[2].set_ylabel("onset Ra / Ra_c")
    ax[2].set_xlim(800, 3e4)
    ax[2].set_ylim(0, 7)
    ax[2].legend(fontsize=7)
    fig.suptitle("eps = G = 1.5, h = 4, one-pass viscosity and conduction, split walls, started on the fluid eigenmode "
                 "at max v_y = 1e-3", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    dt = DATA / "onset_dt.json"
    return {"runs": m, "envelope": env, "half_period": half_periods(onset, convection),
            "step_check": step_check(json.loads(dt.read_text())) if dt.exists() else None}


def half_periods(onset: dict, convection: dict) -> dict:
    """swing_half_period of every run that env measures, with the Kelvin-Voigt (G_s/P = 0.013)
    half period pi/Im s of the oscillating mode at the same Ra."""
    rp = _reproduce()
    import linear_stability as ls_
    from dataclasses import replace

    base, ra_c = rp.case_for(1.5)
    out = {}
    runs = {k: v for k, v in convection.items()
            if v["params"]["perturbation"] == "mode" and v["params"]["epsilon"] == 1.5 and v["params"]["amplitude"] < 5e-3}
    runs.update(onset)
    for name, s in runs.items():
        f = s["params"]["Ra_over_Ra_c"]
        z = ls_.compressible_growth_rate(replace(base.at_rayleigh(f * ra_c), lattice_stiffness=rp.SHEAR_MODULUS["4"]),
                                          math.pi, 32)
        out[name] = swing_half_period(s) | {"n": s["params"]["n_particles"], "Ra_over_Ra_c": f,
                                            "kelvin_voigt_half_period_L": math.pi / abs(z.imag) if z.imag else None,
                                            "kelvin_voigt_rate": z.real}
    return out


def lyapunov_measures(kept: dict) -> dict:
    """The exponent against Ra (K = 20, d0 = 1e-8), its spread over K and d0 at 8 Ra_c, the state
    each measurement started from (the prepared run's last frame), and the twins' growth rate."""
    runs = kept["runs"]
    series = sorted((r for name, r in runs.items() if name.count("-") == 1), key=lambda r: r["Ra_over_Ra_c"])
    out: dict = {"against_ra": []}
    for r in series:
        f = r["Ra_over_Ra_c"]
        prep = kept["prepared"].get(f"prep-{f:g}")
        row = {"Ra_over_Ra_c": f, "lambda": r["lambda"], "uncertainty": r["uncertainty"],
               "lambda_L": r["lambda"] * r["L"], "intervals": r["intervals"]}
        if prep:
            row["roll_amplitude"] = prep["roll_amplitude"][-1]
            row["nu_bottom"] = prep["nu_bottom"][-1]
            row["nu_top"] = prep["nu_top"][-1]
        out["against_ra"].append(row)
    conv = [r for name, r in runs.items() if name.startswith("ly-8")]
    out["convergence_8"] = sorted(({"every": r["every"], "d0": r["d0"], "lambda": r["lambda"],
                                    "uncertainty": r["uncertainty"]} for r in conv), key=lambda r: (r["d0"], r["every"]))
    # The spread over the linear regime (d0 <= 1e-8; at 1e-6 and above discrete events add jumps).
    lam = [r["lambda"] for r in conv if r["d0"] <= 1e-8]
    if lam:
        out["convergence_8_spread"] = (max(lam) - min(lam)) / float(np.mean(lam))
    for name, tw in kept["twin"].items():
        # Between 1e-7 (the random start turned into the growing direction) and 1e-5: beyond,
        # a wall reflection that one copy takes a step before the other jumps the separation.
        d = np.asarray(tw["separation"])
        out[name.replace("-", "_")] = growth_window_rate(tw["t"], d, 1e-7, 1e-5) | {
            "largest_frame_jump": float(np.max(d[1:] / d[:-1]))}
    return out


def figure_lyapunov(path: Path) -> dict:
    """Left: the largest exponent against Ra/Ra_c with the roll amplitude it was measured on;
    middle: its convergence in K and d0 at 8 Ra_c; right: accumulated log separation, and the
    twin runs' separation against the Benettin slope."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    kept = json.loads((DATA / "lyapunov.json").read_text())
    m = lyapunov_measures(kept)
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.4))
    rows = m["against_ra"]
    f = [r["Ra_over_Ra_c"] for r in rows]
    ax[0].errorbar(f, [r["lambda"] for r in rows], yerr=[r["uncertainty"] for r in rows], fmt="o-", color="C0",
                   label="largest Lyapunov exponent (K = 20, d0 = 1e-8)")
    ax[0].set_xscale("log")
    ax[0].set_xlabel("Ra / Ra_c")
    ax[0].set_ylabel("lambda [1/time]", color="C0")
    ax[0].axvline(3.18, color="k", ls=":", lw=0.8, label="SPAM onset, N = 1269 (3.18)")
    tw = ax[0].twinx()
    tw.plot(f, [r.get("roll_amplitude", np.nan) for r in rows], "s--", color="C3", mfc="none")
    tw.set_ylabel("roll amplitude of the start", color="C3")
    ax[0].legend(fontsize=7, loc="center left")
    conv = m["convergence_8"]
    for key, sel, c in (("every", lambda r: r["d0"] == 1e-8, "C0"), ("d0", lambda r: r["every"] == 20, "C2")):
        pts = sorted((r[key], r["lambda"], r["uncertainty"]) for r in conv if sel(r))
        if pts:
            x, y, e = zip(*pts)
            ax[1].errorbar(x, y, yerr=e, fmt="o-", color=c, label=f"against {key}" + (" (d0 = 1e-8)" if key == "every"
                                                                                     else " (K = 20)"))
    ax[1].set_xscale("log")
    ax[1].set_xlabel("K (steps between renormalisations) or d0")
    ax[1].set_ylabel("lambda at 8 Ra_c")
    ax[1].legend(fontsize=7)
    for name, r in sorted(kept["runs"].items(), key=lambda kv: kv[1]["Ra_over_Ra_c"]):
        if name.count("-") == 1:
            t, s = zip(*r["log_separation"])
            ax[2].plot(t, s, lw=1, label=f"{r['Ra_over_Ra_c']:.3g} Ra_c")
    for name, tw_ in kept["twin"].items():
        d = np.array(tw_["separation"])
        ax[2].plot(tw_["t"] - np.array(tw_["t"][0]), np.log(d / d[0]), "k:", lw=1.5, label=f"{name}: ln(d/d(0)), plain runs")
    ax[2].set_xlabel("time")
    ax[2].set_ylabel("accumulated ln(d/d0)")
    ax[2].legend(fontsize=6, ncol=2)
    fig.suptitle("N = 1269, eps = 1.5, h = 4, one-pass viscosity and conduction, split walls: Benettin from the attractor",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return m


def attractor_measures(kept: dict, turnover_from: float = 0.5) -> dict:
    """Each run: how many roll pairs it carries over time (the largest of the 1-, 2-, 3-pair
    amplitudes), the late means (last third) of the amplitudes and wall Nu, and how many turnover
    times each roll count held (turnover L / max|v_y| at the late state)."""
    out = {}
    for name, s in kept.items():
        p = s["params"]
        t = np.array(s["t"])
        amps = np.array([s["roll_amplitude"], s["two_pair_amplitude"], s["three_pair_amplitude"]])
        pairs = 1 + np.argmax(amps, axis=0)
        late = t >= t[0] + (2.0 / 3.0) * (t[-1] - t[0])
        vmax = float(np.mean(np.array(s["max_vy"])[late]))
        turnover = p["L"] / vmax
        spans = []
        start = 0
        for i in range(1, len(t) + 1):
            if i == len(t) or pairs[i] != pairs[start]:
                spans.append({"pairs": int(pairs[start]), "from": float(t[start]), "to": float(t[i - 1]),
                              "turnovers": float((t[i - 1] - t[start]) / turnover)})
                start = i
        # The other roll counts inside this flow, growing (an instability of it) or not: the
        # rate of ln a over the last two thirds (the flow saturated), in sqrt(T_m)/L.
        after = t >= t[0] + (1.0 / 3.0) * (t[-1] - t[0])
        main = int(pairs[-1])
        rival = {1: "two_pair_amplitude", 2: "roll_amplitude"}.get(main, "roll_amplitude")
        rival_rate = log_rate(t[after] / p["L"], np.array(s[rival])[after], -np.inf, np.inf)
        out[name] = {"rival": rival, "rival_rate_L": rival_rate, "rival_final": float(s[rival][-1]),
                     "Ra_over_Ra_c": p["Ra_over_Ra_c"], "n": p["n_particles"], "L": p["L"],
                     "perturbation": p["perturbation"], "t_end": float(t[-1]), "turnover_time": turnover,
                     "spans": spans, "final_pairs": int(pairs[-1]),
                     **{k: float(np.mean(np.array(s[k])[late])) for k in
                        ("roll_amplitude", "two_pair_amplitude", "three_pair_amplitude", "nu_enthalpy", "nu_bottom", "nu_top")}}
    return out


def figure_attractors(path: Path) -> dict:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    kept = json.loads((DATA / "attractors.json").read_text())
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.2))
    for k, (name, s) in enumerate(sorted(kept.items())):
        L = s["params"]["L"]
        t = np.array(s["t"]) / L
        for key, style, lab in (("roll_amplitude", "-", "1 pair"), ("two_pair_amplitude", "--", "2 pairs"),
                                ("three_pair_amplitude", ":", "3 pairs")):
            ax[0].semilogy(t, np.maximum(s[key], 1e-7), style, color=f"C{k}", lw=1, label=f"{name}: {lab}")
        ax[1].plot(t, s["nu_bottom"], "-", color=f"C{k}", lw=1, label=f"{name}: Nu in (bottom)")
        ax[1].plot(t, s["nu_top"], ":", color=f"C{k}", lw=1, label=f"{name}: Nu out (top)")
    for a in ax:
        a.set_xlabel(r"t $\sqrt{T_m}/L$")
        a.legend(fontsize=6)
    ax[0].set_ylabel("v_y amplitude on n roll pairs")
    ax[1].set_ylabel("wall Nu")
    ax[1].set_ylim(0.8, 2.6)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return attractor_measures(kept)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="what", required=True)
    q = sub.add_parser("perturb")
    q.add_argument("src")
    q.add_argument("dst")
    q.add_argument("--delta", type=float, default=1e-8)
    q.add_argument("--seed", type=int, default=1)
    a = p.parse_args()
    if a.what == "perturb":
        if not (a.delta > 0 and math.isfinite(a.delta)):
            raise SystemExit(f"--delta: a displacement > 0, got {a.delta}")
        perturb(a.src, a.dst, a.delta, a.seed)


if __name__ == "__main__":
    main()
