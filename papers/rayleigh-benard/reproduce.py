"""Rayleigh-Benard (issue 12): redraw every figure from kept data, or run the quick check.

    python reproduce.py                       # figures from data/ and reference/ (no SPAM runs)
    python reproduce.py --quick --out-dir D   # the conduction-state check: one SPAM run (~15 s)
    python reproduce.py --extract             # data/*.json from the long runs in runs/ (long_runs.sh)
    python reproduce.py --extract --convection-only   # data/convection.json from runs/s5 (convection_runs.sh)
    python reproduce.py --extract --onset-only        # data/onset20k.json, onset_dt.json (onset_runs.sh, onset_dt_runs.sh); also
                                                      # --lyapunov-only, --attractors-only

The quick check (test_rayleigh_benard.py runs it in the test command): N = 1269 (27 rows), h = 2.5,
0.8 Ra_c, started from the linear profile plus a temperature wave 0.05 sin(2 pi y/L) at rest. It
measures the wave's decay rate against the conduction theory kappa (2 pi/L)^2/(rho c_p) (isobaric:
D_T with c_p), then, on the relaxed layer: the temperature against the linear profile, the density
profile (uniform for this case: P = rho T falls at rho g), dP/dy against -rho g, the Nusselt number
from the volume-averaged energy flux, and at each wall (heat in at the bottom = heat out at the top).

The binary is $ISOMORPH_BIN, else ../../target/release/isomorph.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import analyse  # noqa: E402
import linear_stability as ls  # noqa: E402

DATA = HERE / "data"
C_P, C_V = 2.0, 1.0


def binary() -> str:
    return os.environ.get("ISOMORPH_BIN") or str(HERE.parent.parent / "target" / "release" / "isomorph")


def write_scene(out: Path, args: list[str]) -> dict:
    res = subprocess.run([sys.executable, str(HERE / "rb_scene.py"), str(out), *args], capture_output=True,
                         text=True, check=True)
    return json.loads(res.stdout)


def run_scene(run: Path) -> float:
    start = time.perf_counter()
    res = subprocess.run([binary(), "--threads", "1", "run", "scene.json", "--out", "out"], cwd=run,
                         capture_output=True, text=True)
    if res.returncode != 0:
        raise SystemExit(f"isomorph run in {run} failed:\n{res.stdout}\n{res.stderr}")
    return time.perf_counter() - start


def wave_amplitude(cols, params, n: int) -> float:
    """Projection of T - T_linear on sin(n pi y/L)."""
    L = params["L"]
    y = cols["pos"][:, 1]
    linear = params["T_bottom"] - (params["T_bottom"] - params["T_top"]) * y / L
    phi = np.sin(n * math.pi * y / L)
    return float((cols["specific_energy"] - linear) @ phi / (phi @ phi))


def conduction_measures(run: Path, bins: int = 9) -> dict:
    """Profiles and Nusselt numbers of the last frame, the wave's decay rate over all frames."""
    params, fr = analyse.load(str(run))
    L, dT = params["L"], params["T_bottom"] - params["T_top"]
    t = np.array([m["time"] for m, _ in fr])
    amp = np.array([wave_amplitude(c, params, 2) for _, c in fr])
    # The start is at constant density, so the first sound crossing (L/c ~ 18) expands the wave
    # adiabatically to about half its amplitude (T'/gamma); after it, the wave decays by
    # conduction toward the profile's residual error (the last frames' value), which is
    # subtracted. Fit from t = 2 L/c while the wave is > 1e-3 above that residual.
    residual = float(amp[-3:].mean())
    sound = L / math.sqrt(2.0 * params["T_bottom"])
    use = (t >= 2 * sound) & (amp - residual > 1e-3)
    rate = -float(np.polyfit(t[use], np.log(amp[use] - residual), 1)[0])
    k2 = (2 * math.pi / L) ** 2
    _, c = fr[-1]
    y, T, rho = c["pos"][:, 1], c["specific_energy"], c["density"]
    P = rho * T  # gamma = 2: P = rho e = rho T
    b = np.minimum((y / L * bins).astype(int), bins - 1)
    yc = np.array([y[b == k].mean() for k in range(bins)])
    rho_b = np.array([rho[b == k].mean() for k in range(bins)])
    P_b = np.array([P[b == k].mean() for k in range(bins)])
    # The interior bins (the first row next to each wall sees a slightly denser image layer).
    inner = slice(1, bins - 1)
    dpdy = float(np.polyfit(yc[inner], P_b[inner], 1)[0])
    linear = params["T_bottom"] - dT * y / L
    nu = analyse.nusselt_of_frame(c, params)
    v = c["vel"][:, :2]
    return {
        "params": {k: params[k] for k in ("L", "width", "n_particles", "T_bottom", "T_top", "g", "eta", "kappa", "Ra",
                                          "Ra_over_Ra_c", "Pr", "epsilon", "G", "h", "dt")},
        "t_end": float(t[-1]),
        "wave": {"t": t.tolist(), "amplitude": amp.tolist(), "decay_rate": rate, "residual": residual,
                 "fit_from": float(t[use][0]), "fit_to": float(t[use][-1]),
                 "theory_cp": params["kappa"] * k2 / (1.0 * C_P), "theory_cv": params["kappa"] * k2 / (1.0 * C_V)},
        "temperature_max_deviation_over_dT": float(np.abs(T - linear).max() / dT),
        "temperature_rms_deviation_over_dT": float(np.sqrt(((T - linear) ** 2).mean()) / dT),
        "density_profile": {"y": yc.tolist(), "rho": rho_b.tolist()},
        "density_interior_spread": float((rho_b[inner].max() - rho_b[inner].min()) / rho_b[inner].mean()),
        "dPdy": dpdy,
        "minus_rho_g": float(-rho_b[inner].mean() * params["g"]),
        "nusselt": nu,
        "v_rms": float(np.sqrt((v**2).sum(1).mean())),
    }


def quick(out_dir: Path) -> dict:
    out_dir.mkdir(parents=True, exist_ok=True)
    run = out_dir / "conduction27"
    t0 = time.perf_counter()
    write_scene(run, ["--rows", "27", "--ra-factor", "0.8", "--operator", "one-pass", "--h", "2.5", "--dt", "0.35",
                      "--perturbation", "tbump2", "--amplitude", "0.05", "--steps", "2000", "--every", "100"])
    seconds_run = run_scene(run)
    result = {"quick": True, "case": "conduction", **conduction_measures(run),
              "seconds": {"run": seconds_run, "total": time.perf_counter() - t0}}
    (out_dir / "results_quick.json").write_text(json.dumps(result, indent=1) + "\n")
    figure_conduction(result, out_dir / "conduction_quick.png")
    return result


def figure_conduction(r: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    w = r["wave"]
    t = np.array(w["t"])
    a = np.array(w["amplitude"]) - w["residual"]
    ax[0].semilogy(t, np.abs(a), "o", label="SPAM, N = %d (minus the final residual %.1e)"
                   % (r["params"]["n_particles"], w["residual"]))
    i0 = int(np.searchsorted(t, w["fit_from"]))
    t1 = t[i0:]
    ax[0].semilogy(t1, a[i0] * np.exp(-w["theory_cp"] * (t1 - t[i0])), "-", label=r"$\kappa k^2/(\rho c_p)$ (isobaric)")
    ax[0].semilogy(t1, a[i0] * np.exp(-w["theory_cv"] * (t1 - t[i0])), "--", label=r"$\kappa k^2/(\rho c_v)$")
    ax[0].axvspan(w["fit_from"], w["fit_to"], color="0.9", label="fit window")
    ax[0].set_ylim(1e-6, 0.1)
    ax[0].set_xlabel("t")
    ax[0].set_ylabel(r"|T' on sin(2$\pi$y/L)|  (start 0.05)")
    ax[0].set_title("decay of a temperature wave: rate %.4g (c_p theory %.4g)" % (w["decay_rate"], w["theory_cp"]),
                    fontsize=9)
    ax[0].legend(fontsize=8)
    d = r["density_profile"]
    nu = r["nusselt"]
    ax[1].plot(d["rho"], d["y"], "o-")
    ax[1].set_xlabel("density (bin mean)")
    ax[1].set_ylabel("y")
    ax[1].set_title("conduction state at t = %.0f: Nu = %.4f (flux), %.4f bottom, %.4f top\n"
                    "T within %.2g Delta T of linear; dP/dy = %.4g vs -rho g = %.4g"
                    % (r["t_end"], nu["enthalpy"], nu["wall_bottom"], nu["wall_top"],
                       r["temperature_max_deviation_over_dT"], r["dPdy"], r["minus_rho_g"]), fontsize=8)
    ax[1].set_xlim(0.98, 1.02)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# ---------------------------------------------------------------- kept data from the long runs

# The SPAM runs whose roll amplitude is kept: (run directory under runs/, label).
GROWTH_RUNS = [
    ("onset54-one-pass-0.8", "eps = 0.5, h = 2.5, N = 5076"),
    ("onset54-one-pass-1.2", "eps = 0.5, h = 2.5, N = 5076"),
    ("onset54-one-pass-1.6", "eps = 0.5, h = 2.5, N = 5076"),
    ("lattice54-4-big", "eps = 0.5, h = 2.5, N = 5076, amplitude 1e-2"),
    ("from-dedalus54-10", "eps = 0.5, h = 2.5, N = 5076, from Dedalus's roll"),
    ("s2/strong27-2", "eps = 1.5, h = 4, N = 1269"),
    ("s2/strong27-4", "eps = 1.5, h = 4, N = 1269"),
    ("s2/strong27-8", "eps = 1.5, h = 4, N = 1269"),
    ("s2/strong27-16", "eps = 1.5, h = 4, N = 1269"),
    ("s3/mid27-2", "eps = 1, h = 4, N = 1269"),
    ("s3/mid27-4", "eps = 1, h = 4, N = 1269"),
    ("s3/mid27-8", "eps = 1, h = 4, N = 1269"),
]

# The shear modulus of the SPAM arrangement under pressure, G_s/P, from the Kelvin-Voigt fit
# of a ringing shear wave (ideal gas at P = 1, triangular lattice 16 x 48, eta = 0.4; NOTES.md
# 4.2, spam/tests/pressure_forms.rs measures the h = 2.5 value again).
SHEAR_MODULUS = {"2.5": 0.083, "3": 0.014, "4": 0.013, "5": 0.0071}


def series(run: Path) -> dict:
    params, fr = analyse.load(str(run))
    t = [m["time"] for m, _ in fr]
    amp = [analyse.roll_amplitude(c, params) for _, c in fr]
    ke = [float(0.5 * (c["masses"] * (c["vel"][:, :2] ** 2).sum(1)).sum()) for _, c in fr]
    nus = [analyse.nusselt_of_frame(c, params) for _, c in fr]
    return {"params": params, "t": t, "roll_amplitude": amp, "kinetic_energy": ke,
            "nu_enthalpy": [n["enthalpy"] for n in nus], "nu_bottom": [n["wall_bottom"] for n in nus],
            "nu_top": [n["wall_top"] for n in nus]}


def failed_runs(folder: Path) -> list[dict]:
    """The difference-form runs: where each stopped (the engine's message in time.log)."""
    import re

    out = []
    for run in sorted(folder.glob("d*")):
        log = (run / "time.log").read_text()
        m = re.search(r"unstable at step (\d+) \(t = ([0-9.]+)\)", log)
        params = json.loads((run / "params.json").read_text())
        out.append({"run": run.name, "Ra_over_Ra_c": params["Ra_over_Ra_c"], "shifting": params["shifting"],
                    "pressure": params["pressure"], "steps_asked": None,
                    "stopped_at_step": int(m.group(1)) if m else None, "stopped_at_t": float(m.group(2)) if m else None})
    return out


# The runs with one-pass conduction and the split wall rule (convection_runs.sh; runs/s5/):
# eps = G = 1.5, h = 4, the linear eigenmode at max v_y = 1e-3.
CONVECTION_FOLDER = "s5"


def pair_amplitude(cols, params, pairs: int) -> float:
    """Amplitude of v_y on `pairs` roll pairs, cos(2 pi pairs x/W + phase) sin(pi y/L), phase-free
    (pairs = 1 is analyse.roll_amplitude)."""
    L, W = params["L"], params["width"]
    x, y = cols["pos"][:, 0], cols["pos"][:, 1]
    s = np.sin(math.pi * y / L)
    a = [float(cols["vel"][:, 1] @ phi / (phi @ phi))
         for phi in (np.cos(2 * math.pi * pairs * x / W) * s, np.sin(2 * math.pi * pairs * x / W) * s)]
    return math.hypot(*a)


def convection_series(run: Path) -> dict:
    """Per frame: roll amplitude, kinetic energy, the flux Nu and the exact wall Nu (the heat the
    images exchange, `analyse.wall_heat`), and the coldest and hottest particle."""
    params, fr = analyse.load(str(run))
    rows = [analyse.nusselt_of_frame(c, params) for _, c in fr]
    return {"params": params, "t": [m["time"] for m, _ in fr],
            "roll_amplitude": [analyse.roll_amplitude(c, params) for _, c in fr],
            "two_pair_amplitude": [pair_amplitude(c, params, 2) for _, c in fr],
            "kinetic_energy": [float(0.5 * (c["masses"] * (c["vel"][:, :2] ** 2).sum(1)).sum()) for _, c in fr],
            "nu_enthalpy": [r["enthalpy"] for r in rows], "nu_bottom": [r["wall_bottom"] for r in rows],
            "nu_top": [r["wall_top"] for r in rows],
            "t_min": [float(c["specific_energy"].min()) for _, c in fr],
            "t_max": [float(c["specific_energy"].max()) for _, c in fr]}


def extract_convection() -> list[str]:
    kept = {}
    for run in sorted((HERE / "runs" / CONVECTION_FOLDER).glob("*")):
        if (run / "out" / "trajectory.xyz").exists():
            kept[run.name] = convection_series(run)
    (DATA / "convection.json").write_text(json.dumps(kept) + "\n")
    return list(kept)


# The wall rules and conduction operators compared at 8 Ra_c (runs/s6, wall_rules_runs.sh).
RULES_FOLDER = "s6"


def extract_wall_rules() -> list[str]:
    import re

    kept = {}
    for run in sorted((HERE / "runs" / RULES_FOLDER).glob("*")):
        params = json.loads((run / "params.json").read_text())
        entry: dict = {"image_temperature": params["image_temperature"], "conduction": params["conduction"]}
        log = (run / "time.log").read_text() if (run / "time.log").exists() else ""
        m = re.search(r"unstable at step (\d+) \(t = ([0-9.]+)\)", log)
        entry["stopped_at_t"] = float(m.group(2)) if m else None
        if (run / "out" / "trajectory.xyz").exists():
            entry |= convection_series(run)
        else:
            entry["params"] = params
        kept[run.name] = entry
    (DATA / "wall_rules.json").write_text(json.dumps(kept) + "\n")
    return list(kept)


def figure_wall_rules(path: Path) -> dict:
    """8 Ra_c, eps = 1.5, N = 1269, one run per wall rule and conduction operator: the roll
    amplitude, the top wall's Nu and the hottest particle against time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = json.loads((DATA / "wall_rules.json").read_text())
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.2))
    out = {}
    for k, (name, r) in enumerate(sorted(runs.items())):
        colour = f"C{k}"
        label = f"{r['image_temperature']} images, {r['conduction']} conduction"
        if r["stopped_at_t"] is not None:
            label += f" (stopped at t = {r['stopped_at_t']:.0f})"
        out[name] = {"label": label, "stopped_at_t": r["stopped_at_t"]}
        if "t" not in r:
            ax[0].plot([], [], color=colour, label=label)
            continue
        t = np.array(r["t"]) / r["params"]["L"]
        ax[0].semilogy(t, np.maximum(r["roll_amplitude"], 1e-7), color=colour, label=label)
        ax[1].plot(t, r["nu_top"], color=colour)
        ax[2].plot(t, r["t_max"], color=colour)
        late = len(t) // 2
        out[name] |= {"t_max": float(np.max(r["t_max"])), "nu_top_late": float(np.mean(r["nu_top"][late:])),
                      "nu_bottom_late": float(np.mean(r["nu_bottom"][late:])),
                      "amplitude_late": float(np.mean(r["roll_amplitude"][late:]))}
    ax[0].set_ylabel("roll amplitude")
    ax[1].set_ylabel("Nu at the top wall (out)")
    ax[2].set_ylabel("hottest particle T (T_b = 1.75)")
    for a in ax:
        a.set_xlabel(r"t $\sqrt{T_m}/L$")
    ax[0].legend(fontsize=7)
    fig.suptitle("eps = 1.5, 8 Ra_c, N = 1269, h = 4: the wall rules and the conduction operator", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return out


def extract(convection_only: bool = False) -> None:
    DATA.mkdir(exist_ok=True)
    if (HERE / "runs" / CONVECTION_FOLDER).exists():
        print("wrote data/convection.json:", ", ".join(extract_convection()))
        print("wrote data/fields/conv_*.csv:", "; ".join(extract_convection_fields()))
    if (HERE / "runs" / RULES_FOLDER).exists():
        print("wrote data/wall_rules.json:", ", ".join(extract_wall_rules()))
    if convection_only:
        return
    runs = HERE / "runs"
    kept = {}
    for name, label in GROWTH_RUNS:
        if (runs / name / "out" / "trajectory.xyz").exists():
            kept[name] = series(runs / name) | {"label": label}
    (DATA / "spam_runs.json").write_text(json.dumps(kept) + "\n")
    (DATA / "difference_form.json").write_text(json.dumps(failed_runs(runs / "s1"), indent=1) + "\n")
    extract_fields()
    print("wrote", ", ".join(kept))


# ---------------------------------------------------------------- theory

def case_for(epsilon: float, stiffness: float = 0.0) -> tuple:
    base = ls.CompressibleCase(epsilon=epsilon, gravity=epsilon, mu=1.0, kc=1.0).at_rayleigh(1e4)
    base = ls.CompressibleCase(epsilon=epsilon, gravity=epsilon, mu=base.mu, kc=base.mu * base.c_p)
    return base, ls.compressible_critical_rayleigh_at(base, math.pi, 32)


def theory_curves(factors) -> dict:
    """Growth rates at k L = pi (units sqrt(T_m)/L) against Ra/Ra_c: the fluid and the
    Kelvin-Voigt layer with the measured G_s/P, for the two cases of the runs."""
    from dataclasses import replace

    out = {}
    for epsilon, stiffness in [(0.5, 0.0), (0.5, SHEAR_MODULUS["2.5"]), (0.5, SHEAR_MODULUS["5"]), (1.0, 0.0),
                               (1.0, SHEAR_MODULUS["4"]), (1.5, 0.0), (1.5, SHEAR_MODULUS["4"])]:
        base, ra_c = case_for(epsilon)
        rates = [ls.compressible_growth_rate(replace(base.at_rayleigh(f * ra_c), lattice_stiffness=stiffness),
                                             math.pi, 32) for f in factors]
        out[f"{epsilon}/{stiffness}"] = {"epsilon": epsilon, "G_s_over_P": stiffness, "Ra_c": ra_c,
                                         "factor": list(factors), "re": [r.real for r in rates],
                                         "im": [abs(r.imag) for r in rates]}
    return out


def zero_crossing(x, y) -> float | None:
    for i in range(len(x) - 1):
        if y[i] <= 0.0 < y[i + 1]:
            lx0, lx1 = math.log(x[i]), math.log(x[i + 1])
            return math.exp(lx0 + (lx1 - lx0) * (-y[i]) / (y[i + 1] - y[i]))
    return None


def phase_rates(t, a) -> dict:
    """The rate of the growth phase (from the amplitude's minimum before its largest value to that
    largest value, when that is > 10x the start) and of the last half of the run."""
    t, a = np.array(t), np.array(a)
    i_max = int(np.argmax(a))
    i_min = int(np.argmin(a[: i_max + 1]))
    out: dict = {"growth": None, "growth_window": None}
    # Growth to > 10x the starting amplitude: a roll that grew, not the swing of an elastic
    # (Kelvin-Voigt) oscillation of the starting mode, which passes near zero and back.
    if a[i_max] > 10 * a[0] and i_max - i_min >= 2:
        out["growth"] = fitted_rate(t, a, t[i_min], t[i_max])
        out["growth_window"] = [float(t[i_min]), float(t[i_max])]
        out["peak_amplitude"] = float(a[i_max])
    out["late"] = fitted_rate(t, a, t[len(t) // 2], t[-1])
    out["late_window"] = [float(t[len(t) // 2]), float(t[-1])]
    return out


def fitted_rate(t, a, t_from: float, t_to: float) -> float | None:
    t, a = np.array(t), np.array(a)
    use = (t >= t_from) & (t <= t_to) & (a > 0)
    if use.sum() < 3:
        return None
    return float(np.polyfit(t[use], np.log(a[use]), 1)[0])


# ---------------------------------------------------------------- figures

def figures(out: Path) -> dict:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    results: dict = {}
    spam = json.loads((DATA / "spam_runs.json").read_text()) if (DATA / "spam_runs.json").exists() else {}
    factors = [0.8, 1.0, 1.2, 1.6, 2, 3, 4, 6, 8, 12, 16, 32, 100]
    theory = theory_curves(factors)
    results["theory"] = {k: {"Ra_c": v["Ra_c"], "onset_factor": zero_crossing(v["factor"], v["re"])}
                         for k, v in theory.items()}

    # Figure 1: growth rate against Ra: fluid, Kelvin-Voigt, SPAM.
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.5))
    styles = {"0.5/0.0": ("C0", "-", "fluid, eps = 0.5"), "0.5/0.083": ("C0", "--", "Kelvin-Voigt G_s/P = 0.083 (h = 2.5)"),
              "0.5/0.0071": ("C0", ":", "Kelvin-Voigt G_s/P = 0.0071 (h = 5)"), "1.5/0.0": ("C3", "-", "fluid, eps = 1.5"),
              "1.0/0.0": ("C2", "-", "fluid, eps = 1"), "1.0/0.013": ("C2", "--", "Kelvin-Voigt G_s/P = 0.013 (h = 4)"),
              "1.5/0.0": ("C3", "-", "fluid, eps = 1.5"),
              "1.5/0.013": ("C3", "--", "Kelvin-Voigt G_s/P = 0.013 (h = 4)")}
    colour = {0.5: "C0", 1.0: "C2", 1.5: "C3"}
    for key, v in theory.items():
        c, ls_, label = styles[key]
        ax[0].semilogx(v["factor"], np.array(v["re"]) * 1.0, color=c, linestyle=ls_, label=label)
    spam_rates = {}
    for name, s in spam.items():
        p = s["params"]
        rates = phase_rates(s["t"], s["roll_amplitude"])
        spam_rates[name] = {"Ra_over_Ra_c": p["Ra_over_Ra_c"], "epsilon": p["epsilon"], "h": p["h"],
                            "n": p["n_particles"], "L": p["L"]} | rates
        c = colour[p["epsilon"]]
        if rates.get("growth") is not None:
            ax[0].semilogx([p["Ra_over_Ra_c"]], [rates["growth"] * p["L"]], "o", color=c)
        if rates.get("late") is not None:
            ax[0].semilogx([p["Ra_over_Ra_c"]], [rates["late"] * p["L"]], "v", color=c, mfc="none")
    results["spam_growth"] = spam_rates
    ax[0].axhline(0, color="k", lw=0.5)
    ax[0].set_xlabel("Ra / Ra_c (fluid onset of each case at k L = pi)")
    ax[0].set_ylabel(r"growth rate of the k L = $\pi$ roll  [$\sqrt{T_m}/L$]")
    ax[0].set_title("fluid theory (lines), Kelvin-Voigt with the measured G_s (dashed),\n"
                    "SPAM: growth phase (filled), late-time decay (open)", fontsize=9)
    ax[0].legend(fontsize=7)
    for name, s in spam.items():
        p = s["params"]
        ax[1].semilogy(np.array(s["t"]) / p["L"], np.maximum(s["roll_amplitude"], 1e-12),
                       label=f"{p['Ra_over_Ra_c']:.3g} Ra_c, {s['label']}")
    ax[1].set_xlabel(r"t $\sqrt{T_m}/L$")
    ax[1].set_ylabel("roll amplitude (v_y on the k L = pi mode)")
    ax[1].legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(out / "onset.png", dpi=110)
    plt.close(fig)

    # Figure 2: Nu against Ra: Dedalus and SPAM (late-time means).
    ded = {}
    for folder, eps in (("dedalus", 0.5), ("dedalus-eps1", 1.0)):
        for d in sorted((HERE / "reference" / folder).glob("ra*")):
            if (d / "summary.json").exists() and "128" not in d.name:
                sm = json.loads((d / "summary.json").read_text())
                ded[f"{eps}/{d.name}"] = {"epsilon": eps, "Ra_over_Ra_c": sm["Ra_over_Ra_c"],
                                          "nu": sm["Nu_bottom"], "summary": {k: sm[k] for k in ("Ra", "Nu_bottom", "Nu_top", "Nu_enthalpy", "seconds", "nx", "nz")}}
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for eps, c in ((0.5, "C0"), (1.0, "C2")):
        pts = sorted((v["Ra_over_Ra_c"], v["nu"]) for v in ded.values() if v["epsilon"] == eps and v["nu"])
        if pts:
            ax.plot(*zip(*pts), "-", color=c, marker="x", label=f"Dedalus 64 x 32, eps = {eps}")
    spam_nu = {}
    for name, s in spam.items():
        p = s["params"]
        half = len(s["t"]) // 2
        nu = float(np.mean(s["nu_enthalpy"][half:]))
        spam_nu[name] = {"Ra_over_Ra_c": p["Ra_over_Ra_c"], "epsilon": p["epsilon"], "nu_enthalpy": nu,
                         "nu_bottom": float(np.mean(s["nu_bottom"][half:])), "nu_top": float(np.mean(s["nu_top"][half:]))}
        ax.plot([p["Ra_over_Ra_c"]], [nu], "o", color=colour[p["epsilon"]], mfc="none")
    for eps, c in colour.items():
        ax.plot([], [], "o", color=c, mfc="none", label=f"SPAM, eps = {eps} (late-time flux Nu)")
    results["dedalus_nu"] = {k: {"Ra_over_Ra_c": v["Ra_over_Ra_c"], "nu": v["nu"]} for k, v in ded.items()}
    results["spam_nu"] = spam_nu
    ax.set_xscale("log")
    ax.set_xlabel("Ra / Ra_c")
    ax.set_ylabel("Nu")
    ax.set_title("heat transport: Dedalus (lines), SPAM late-time flux Nu (symbols)", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "nusselt.png", dpi=110)
    plt.close(fig)

    if (DATA / "fields").exists():
        results["fields"] = figure_fields(out / "fields.png")
    if (DATA / "conduction.json").exists():
        conduction = json.loads((DATA / "conduction.json").read_text())
        figure_conduction(conduction, out / "conduction.png")
        results["conduction"] = {k: conduction[k] for k in ("nusselt", "temperature_max_deviation_over_dT",
                                                            "density_interior_spread", "dPdy", "minus_rho_g")}
        results["conduction"]["decay_rate"] = conduction["wave"]["decay_rate"]
        results["conduction"]["decay_theory_cp"] = conduction["wave"]["theory_cp"]
    if (DATA / "convection.json").exists():
        results["convection"] = figure_convection(out / "convection.png")
        results["convection"]["fields"] = figure_convection_fields(out / "convection_fields.png")
    if (HERE / "reference" / "dedalus-eps1.5").exists() and "convection" in results:
        import dedalus_compare  # Dedalus at eps = 1.5 beside SPAM: nusselt_dedalus.png, fields_dedalus.png

        results["dedalus_eps_1.5"] = dedalus_compare.compare(out, onsets=results["convection"])
    if (DATA / "wall_rules.json").exists():
        results["wall_rules"] = figure_wall_rules(out / "wall_rules.png")
    results |= onset_lyapunov_figures(out, results.get("convection", {}))
    if (DATA / "difference_form.json").exists():
        results["difference_form"] = json.loads((DATA / "difference_form.json").read_text())
    if (DATA / "three_d").is_dir():
        results["three_d"] = figure_three_d(out / "three_d.png")
    (out / "results.json").write_text(json.dumps(results, indent=1) + "\n")
    return results


def figure_three_d(path: Path) -> dict:
    """three_d.png (three_d/rb3d.py figure) from data/three_d/: the runs with kept fields as rows,
    the run started small (r15-12) in the amplitude panels; and each kept run's late means."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("rb3d", HERE / "three_d" / "rb3d.py")
    rb3d = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(rb3d)
    d = DATA / "three_d"
    runs = sorted(p.name[: -len("_fields.npz")] for p in d.glob("*_fields.npz"))
    rb3d.figure(str(d), runs, str(path), "r15-12" if (d / "r15-12.json").exists() else None)
    out = {}
    for p in sorted(d.glob("*.json")):
        r = json.loads(p.read_text())
        out[p.stem] = {"n": r["params"]["n_particles"], "h": r["params"]["h"], "Ra_over_Ra_c": r["params"]["Ra_over_Ra_c"],
                       "t_end": r["frames"][-1]["t"], "late_mean": r["late_mean"], "growth": r.get("growth"),
                       "early_growth": r.get("early_growth"), "fluid_rate_k_pi": r["params"]["linear_rate_k_pi"]}
    return out


def convection_measures(s: dict) -> dict:
    """One convection run: its growth (or decay) rate, and over the last third of the run the
    mean and spread of the roll amplitude and the three Nusselt numbers (flux, bottom wall in,
    top wall out), and the coldest and hottest particle."""
    p = s["params"]
    t, a = np.array(s["t"]), np.array(s["roll_amplitude"])
    out: dict = {"Ra_over_Ra_c": p["Ra_over_Ra_c"], "epsilon": p["epsilon"], "n": p["n_particles"], "L": p["L"],
                 "t_end": float(t[-1]), "perturbation": p["perturbation"], "amplitude": p["amplitude"]}
    if "two_pair_amplitude" in s:
        late = t >= t[0] + (2.0 / 3.0) * (t[-1] - t[0])
        out["two_pair_amplitude"] = float(np.mean(np.array(s["two_pair_amplitude"])[late]))
    i_max = int(np.argmax(a))
    if a[i_max] > 30 * a[0]:
        # A roll that grew: the rate between 3x the start and a tenth of its largest amplitude.
        use = (a > 3 * a[0]) & (a < 0.1 * a[i_max]) & (t < t[i_max])
        out["grew"] = True
    else:
        # From the largest swing of the starting mode down to 3e-5 (the particle noise is 1e-5).
        below = np.nonzero((t > t[i_max]) & (a < 3e-5))[0]
        end = t[below[0]] if len(below) else t[-1]
        use = (t >= t[i_max]) & (t <= end)
        out["grew"] = False
    out["rate"] = float(np.polyfit(t[use], np.log(a[use]), 1)[0]) if use.sum() >= 3 else None
    out["rate_window"] = [float(t[use][0]), float(t[use][-1])] if use.any() else None
    late = t >= t[0] + (2.0 / 3.0) * (t[-1] - t[0])
    for key in ("roll_amplitude", "nu_enthalpy", "nu_bottom", "nu_top"):
        v = np.array(s[key])[late]
        out[key] = {"mean": float(v.mean()), "std": float(v.std())}
    out["t_min"] = float(np.min(s["t_min"]))
    out["t_max"] = float(np.max(s["t_max"]))
    case = ls.CompressibleCase.from_spam(height=p["L"], t_bottom=p["T_bottom"], t_top=p["T_top"], g=p["g"],
                                         eta=p["eta"], kappa=p["kappa"])
    out["rate_fluid"] = float(ls.compressible_growth_rate(case, math.pi, 32).real / p["L"])
    return out


def figure_convection(path: Path) -> dict:
    """The convecting layer (eps = 1.5, one-pass conduction, split walls): roll amplitudes,
    growth rates against the fluid theory, Nu against Ra."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = json.loads((DATA / "convection.json").read_text())
    measures = {name: convection_measures(s) for name, s in runs.items()}
    fig, ax = plt.subplots(1, 3, figsize=(16, 4.6))
    for name, s in sorted(runs.items(), key=lambda kv: (kv[1]["params"]["n_particles"], kv[1]["params"]["Ra_over_Ra_c"])):
        p = s["params"]
        style = "-" if p["epsilon"] == 1.5 else ":"
        ax[0].semilogy(np.array(s["t"]) / p["L"], np.maximum(s["roll_amplitude"], 1e-7), style, lw=1,
                       label=f"{p['Ra_over_Ra_c']:.3g} Ra_c, N = {p['n_particles']}, eps = {p['epsilon']}")
    ax[0].set_xlabel(r"t $\sqrt{T_m}/L$")
    ax[0].set_ylabel("roll amplitude (v_y on the k L = pi mode)")
    ax[0].legend(fontsize=5.5, ncol=2)
    factors = np.geomspace(1.0, 20.0, 24)
    from dataclasses import replace

    base, ra_c = case_for(1.5)
    for stiffness, style, label in ((0.0, "-", "fluid"), (SHEAR_MODULUS["4"], "--", "Kelvin-Voigt G_s/P = 0.013")):
        rates = [ls.compressible_growth_rate(replace(base.at_rayleigh(f * ra_c), lattice_stiffness=stiffness),
                                             math.pi, 32).real for f in factors]
        ax[1].semilogx(factors, rates, "k" + style, lw=1, label=label + " (eps = 1.5)")
    for n, c in ((1269, "C0"), (5076, "C3"), (20196, "C2")):
        for grew, mfc in ((True, c), (False, "none")):
            pts = [(m["Ra_over_Ra_c"], m["rate"] * m["L"]) for m in measures.values() if m["n"] == n and
                   m["epsilon"] == 1.5 and m["perturbation"] == "mode" and m["grew"] == grew and m["rate"] is not None]
            if pts:
                ax[1].semilogx(*zip(*sorted(pts)), "o", color=c, mfc=mfc,
                               label=f"SPAM N = {n}, " + ("growth" if grew else "decay"))
    ax[1].axhline(0, color="k", lw=0.5)
    ax[1].set_xlabel("Ra / Ra_c")
    ax[1].set_ylabel(r"growth rate [$\sqrt{T_m}/L$]")
    ax[1].legend(fontsize=7)
    for n, c in ((1269, "C0"), (5076, "C3"), (20196, "C2")):
        steady = sorted(((m["Ra_over_Ra_c"], m) for m in measures.values()
                         if m["n"] == n and m["epsilon"] == 1.5 and m["perturbation"] == "mode" and m["grew"]),
                        key=lambda fm: fm[0])
        if not steady:
            continue
        f = [x for x, _ in steady]
        for key, marker, label in (("nu_enthalpy", "o-", "flux"), ("nu_bottom", "^--", "bottom wall (in)"),
                                   ("nu_top", "v:", "top wall (out)")):
            ax[2].plot(f, [m[key]["mean"] for _, m in steady], marker, color=c, mfc="none",
                       label=f"SPAM N = {n}, {label}")
    ax[2].set_xscale("log")
    ax[2].set_xlabel("Ra / Ra_c")
    ax[2].set_ylabel("Nu (last third of each run)")
    ax[2].legend(fontsize=7)
    fig.suptitle("eps = 1.5, h = 4, one-pass viscosity and conduction, split image walls", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    out: dict = {"runs": measures}
    for n in (1269, 5076):
        pts = sorted((m["Ra_over_Ra_c"], m["rate"]) for m in measures.values()
                     if m["n"] == n and m["epsilon"] == 1.5 and m["perturbation"] == "mode" and m["rate"] is not None)
        if pts:
            out[f"onset_factor_N{n}"] = zero_crossing([x for x, _ in pts], [y for _, y in pts])
    return out


FIELD_FRAMES = [(0, 0.0), (1, 140.0), (3, 420.0)]


def extract_fields() -> None:
    """Mesh averages (`isomorph fields`, 50 x 25 nodes) of frames of the run started on Dedalus's
    10 Ra_c roll."""
    out = DATA / "fields"
    out.mkdir(parents=True, exist_ok=True)
    trajectory = HERE / "runs" / "from-dedalus54-10" / "out" / "trajectory.xyz"
    for frame, _ in FIELD_FRAMES:
        tmp = out / f"tmp{frame}"
        subprocess.run([binary(), "fields", str(trajectory), "--frame", str(frame), "--grid", "50,25", "--threads", "1",
                        "--out", str(tmp)], check=True, capture_output=True)
        (tmp / f"fields_{frame}.csv").replace(out / f"from-dedalus54-10_frame{frame}.csv")
        for f in tmp.iterdir():
            f.unlink()
        tmp.rmdir()


def figure_fields(path: Path) -> dict:
    """Dedalus's steady roll at 10 Ra_c (eps = 0.5) beside the SPAM mesh averages of the run
    started on it (N = 5076, h = 2.5): temperature and vertical velocity."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ded = np.load(HERE / "reference" / "dedalus" / "ra10" / "fields.npz")
    L = 50.37856687124  # the SPAM layer (54 rows); Dedalus is in units of L
    fig, ax = plt.subplots(2, 1 + len(FIELD_FRAMES), figsize=(16, 5.2))
    vmax = float(np.abs(ded["w"]).max())
    order = np.argsort(ded["z"][0])
    X, Z = ded["x"][:, order], ded["z"][:, order]
    ax[0, 0].pcolormesh(X, Z, ded["T"][:, order], cmap="coolwarm", vmin=0.75, vmax=1.25, shading="auto")
    ax[1, 0].pcolormesh(X, Z, ded["w"][:, order], cmap="PuOr", vmin=-vmax, vmax=vmax, shading="auto")
    ax[0, 0].set_title("Dedalus 64 x 32, steady, Nu = 2.040\nT", fontsize=9)
    ax[1, 0].set_title("w (max %.3f)" % vmax, fontsize=9)
    out = {"dedalus_w_max": vmax}
    for col, (frame, t) in enumerate(FIELD_FRAMES, start=1):
        f = np.loadtxt(DATA / "fields" / f"from-dedalus54-10_frame{frame}.csv", delimiter=",", skiprows=1)
        x, y = np.unique(f[:, 0]), np.unique(f[:, 1])
        grid = lambda c: f[:, c].reshape(len(y), len(x)) if np.allclose(f[: len(x), 1], f[0, 1]) else f[:, c].reshape(len(x), len(y)).T
        T, vy = grid(5), grid(4)
        ax[0, col].pcolormesh(x / L, y / L, T, cmap="coolwarm", vmin=0.75, vmax=1.25, shading="auto")
        ax[1, col].pcolormesh(x / L, y / L, vy, cmap="PuOr", vmin=-vmax, vmax=vmax, shading="auto")
        ax[0, col].set_title(f"SPAM N = 5076, started on it, t = {t:.0f} ({t / L:.1f} L/sqrt(T))\nT (mesh average)",
                             fontsize=9)
        ax[1, col].set_title("v_y (max %.2g)" % np.abs(vy).max(), fontsize=9)
        out[f"spam_vy_max_t{t:.0f}"] = float(np.abs(vy).max())
    for a in ax.ravel():
        a.set_aspect("equal")
        a.set_xticks([])
        a.set_yticks([])
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return out


# The last frame of these convection runs, as mesh averages (data/fields/conv_RUN.csv).
CONVECTION_FIELDS = ["s27-8", "s54-8", "a27-16-sin1", "a27-16-sin2"]


def extract_convection_fields() -> list[str]:
    out = DATA / "fields"
    out.mkdir(parents=True, exist_ok=True)
    done = []
    for name in CONVECTION_FIELDS:
        trajectory = HERE / "runs" / CONVECTION_FOLDER / name / "out" / "trajectory.xyz"
        if not trajectory.exists():
            continue
        params = json.loads((trajectory.parent.parent / "params.json").read_text())
        grid = "50,25" if params["n_particles"] < 2000 else "100,50"
        tmp = out / f"tmp-{name}"
        res = subprocess.run([binary(), "fields", str(trajectory), "--frame", "-1", "--grid", grid, "--threads", "1",
                              "--out", str(tmp)], check=True, capture_output=True, text=True)
        csv = next(tmp.glob("fields_*.csv"))
        csv.replace(out / f"conv_{name}.csv")
        for f in tmp.iterdir():
            f.unlink()
        tmp.rmdir()
        done.append(name + " (" + res.stdout.strip().splitlines()[0] + ")")
    return done


def figure_convection_fields(path: Path) -> dict:
    """The steady SPAM rolls (mesh averages of the last frame): temperature with the velocity
    field, and the density, for each run of CONVECTION_FIELDS that was kept."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = json.loads((DATA / "convection.json").read_text())
    names = [n for n in CONVECTION_FIELDS if (DATA / "fields" / f"conv_{n}.csv").exists() and n in runs]
    fig, ax = plt.subplots(2, len(names), figsize=(4.2 * len(names), 4.6), squeeze=False)
    out = {}
    for col, name in enumerate(names):
        p = runs[name]["params"]
        L = p["L"]
        f = np.loadtxt(DATA / "fields" / f"conv_{name}.csv", delimiter=",", skiprows=1)
        x, y = np.unique(f[:, 0]), np.unique(f[:, 1])
        grid = lambda c: f[:, c].reshape(len(y), len(x))  # noqa: E731 (rows of constant y: x fastest)
        rho, vx, vy, T = grid(2), grid(3), grid(4), grid(5)
        ax[0, col].pcolormesh(x / L, y / L, T, cmap="coolwarm", vmin=p["T_top"], vmax=p["T_bottom"], shading="auto")
        step = max(1, len(x) // 16)
        ax[0, col].quiver(x[::step] / L, y[::step] / L, vx[::step, ::step], vy[::step, ::step], scale=None)
        ax[1, col].pcolormesh(x / L, y / L, rho, cmap="viridis", shading="auto")
        # Rolls: sign changes of v_y along the mid-height row.
        mid = vy[len(y) // 2]
        rolls = int(np.sum(np.sign(mid) != np.sign(np.roll(mid, 1))))
        out[name] = {"rolls": rolls, "vy_max": float(np.abs(vy).max()), "t": runs[name]["t"][-1]}
        ax[0, col].set_title(f"{name}: {p['Ra_over_Ra_c']:.3g} Ra_c, N = {p['n_particles']}, t = {runs[name]['t'][-1]:.0f}\n"
                             f"T and v (mesh averages), {rolls} rolls", fontsize=8)
        ax[1, col].set_title("density (mesh average; the mesh sees no images: low at the walls)", fontsize=7)
    for a in ax.ravel():
        a.set_aspect("equal")
        a.set_xticks([])
        a.set_yticks([])
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return out


# ---------------------------------------------------------------- onset, Lyapunov, attractors
# (issue 12 items 2, 5, 4: onset_lyapunov.py; onset_runs.sh, lyapunov_runs.sh, attractor_runs.sh)

def onset_lyapunov_figures(out: Path, convection: dict) -> dict:
    """onset20k.png, lyapunov.png, attractors.png from their kept series, where kept."""
    import onset_lyapunov as ol

    results = {}
    if (DATA / "onset20k.json").exists():
        onsets = {k: v for k, v in convection.items() if k.startswith("onset_factor_N")}
        results["onset20k"] = ol.figure_onset20k(out / "onset20k.png", onsets)
    if (DATA / "lyapunov.json").exists():
        results["lyapunov"] = ol.figure_lyapunov(out / "lyapunov.png")
    if (DATA / "attractors.json").exists():
        results["attractors"] = ol.figure_attractors(out / "attractors.png")
    return results


def extract_onset_lyapunov(which: str) -> None:
    import onset_lyapunov as ol

    DATA.mkdir(exist_ok=True)
    done = {"onset": ol.extract_onset, "lyapunov": ol.extract_lyapunov, "attractors": ol.extract_attractors}[which]()
    name = "onset20k" if which == "onset" else which
    print(f"wrote data/{name}.json:", ", ".join(done))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--quick", action="store_true")
    p.add_argument("--extract", action="store_true")
    p.add_argument("--convection-only", action="store_true", help="with --extract: data/convection.json alone")
    for which in ("onset", "lyapunov", "attractors"):
        p.add_argument(f"--{which}-only", action="store_true", help=f"with --extract: the {which} series alone")
    p.add_argument("--out-dir", default=str(HERE))
    a = p.parse_args()
    out = Path(a.out_dir)
    if a.quick:
        r = quick(out)
        print(json.dumps({k: r[k] for k in ("nusselt", "temperature_max_deviation_over_dT", "dPdy", "minus_rho_g",
                                            "seconds")} | {"decay": r["wave"]["decay_rate"]}, indent=1))
        return
    only = [w for w in ("onset", "lyapunov", "attractors") if getattr(a, f"{w}_only")]
    if a.extract and only:
        for which in only:
            extract_onset_lyapunov(which)
        return
    if a.extract:
        extract(a.convection_only)
        return
    figures(out)


if __name__ == "__main__":
    main()
