#!/usr/bin/env python3
"""Collapsing water column: SPAM (P = rho^3 - rho^2 liquid) against Martin & Moyce (1952), the
talk's size scaling t_10240 = 2 t_2560 = 4 t_640, the talk's own release, and the tensile regions.

Runs each variant and column size with `isomorph.run` (the Python package's `isomorph run`, sized
with the overrides of --set): "gated" (scene.json: the
block settles between hard gates over a free-slip image floor, then the gates vanish) and "talk"
(scene_talk.json: the block settles with periodic sides over a bare reflecting floor, with
Hoover's core and density-gradient potentials, then the periodic sides are removed). From the
trajectories it measures the surge front Z = x/a against T = n t sqrt(g/a) (n^2 = 2), the
residual height H = eta/(n^2 a) against tau = t sqrt(g/a), the times at which the fronts of the
sizes L = 25, 50, 100 reach given Z (ratios 1 : 2 : 4 when times scale as L), and the mesh
pressure <P> of the liquid (tensile.py), and writes results.json, water_column.png,
water_column_scaling.png and water_column_tensile.png next to this file (or into --out-dir).

    PY=$(bash validation/setup.sh | tail -n 1)
    bash python/install.sh "$PY"                        # the isomorph package, into that venv
    $PY papers/water-column/reproduce.py --threads 1   # full: both variants at N = 625, 2500, 10000 (~1 h here)
    $PY papers/water-column/reproduce.py --quick       # N = 625 (both) and 2500 (gated, to T = 2.5): < 1 min
    $PY papers/water-column/reproduce.py --reuse       # redo the analysis and figures from the runs in runs/

It needs the `isomorph` Python package (python/; installed as above), no binary.
Nothing here is a stored result: every number comes from the runs.
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

import isomorph

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
SCENE = HERE / "scene.json"
SCENE_TALK = HERE / "scene_talk.json"
REFERENCE = HERE / "reference.csv"
sys.path.insert(0, str(HERE))
import tensile  # noqa: E402

# Choices (README.md explains them).
G_H0 = 0.02          # g * (column height) with c = 1: hydrostatic compression ~2 %, Ritter front Mach 2 sqrt(gH0) = 0.28
DT = 0.05            # release time step (sound limit 0.25 h / c = 0.75; the energy error falls only as ~dt^0.6, see README)
SETTLE_DT = 0.2      # the damped settle needs no accuracy
DAMP_PER_L = 0.32    # settle drag time, in units of the column height L (critical damping of the slowest mode ~ L/pi)
SETTLE_PER_L = 8.0   # settle duration, in units of L / c
FRAME_DT = 0.1       # frame spacing in T
CONNECTED_RHO = 0.3  # a particle with rho below this has at most one neighbour (lone particle: rho = 5/(9 pi) = 0.18)
PAIR_DIST = 0.6      # a nearest neighbour closer than this (in lattice spacings) counts as a paired/clumped particle
STRIP = 2.0          # half-width of the triangular window in which the residual height is measured
FRONT_K = 3          # the front is the mean |x - centre| of the FRONT_K outermost connected particles on each side

EXTRA_SETS: dict = {}        # sensitivity options of the gated variant
TALK_CORE = {"eps": 0.01, "sigma": 0.9}   # Hoover's core potential eps (1 - r^2/sigma^2)^4 (his values are not known)
TALK_GRADIENT = {"c": 0.02}              # Hoover's surface potential (c/2) sum |grad rho|^2 (README: c = 0.1 and 0.5 hold the column up)
TALK_SETS: dict = {}         # sensitivity options of the talk variant

# (variant, column width = height L = 2a in lattice spacings (N = L^2), T_end)
FULL_PLAN = [("gated", 25, 9.5), ("gated", 50, 9.5), ("gated", 100, 9.5),
             ("talk", 25, 9.5), ("talk", 50, 9.5), ("talk", 100, 9.5)]
QUICK_PLAN = [("gated", 25, 4.5), ("gated", 50, 2.5), ("talk", 25, 4.5)]
SCALING_Z = (1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 12.0)   # front positions whose times are compared
TENSILE_EVERY_T = 0.5        # the tensile fractions every 0.5 in T
MAP_T = {False: (0.0, 1.0, 2.0, 4.0, 8.0), True: (0.0, 1.0, 2.0, 4.0)}
MAP_L = {False: 50, True: 25}


def plan(L: int, t_end: float, settle_per_l: float) -> dict:
    """The per-size overrides: g ~ 1/L keeps g L fixed, so times scale as L (THEORY.md 14.2)."""
    a = L / 2.0
    g = G_H0 / L
    t_unit = math.sqrt(a / (2.0 * g))          # t for T = 1 (T = t sqrt(2 g / a))
    every = max(1, round(FRAME_DT * t_unit / DT))
    settle_steps = every * math.ceil(settle_per_l * L / SETTLE_DT / every)
    release_steps = every * math.ceil(t_end * t_unit / DT / every)
    return {"L": L, "a": a, "g": g, "N": L * L, "t_unit": t_unit, "every": every,
            "settle_steps": settle_steps, "release_steps": release_steps,
            "damping_time": DAMP_PER_L * L}


def variant_scene(variant: str) -> tuple[Path, dict]:
    if variant == "gated":
        return SCENE, dict(EXTRA_SETS)
    return SCENE_TALK, {"model.core": TALK_CORE, "model.gradient": TALK_GRADIENT, **TALK_SETS}


def run(variant: str, p: dict, out: Path, reuse: bool) -> float | None:
    """Runs one column; with `reuse`, keeps a finished run of the same scene and settings (None)."""
    L = p["L"]
    scene, extra = variant_scene(variant)
    sets = {
        "lattice.cells": [L, L],
        "box.lengths": [float(L), 2.0 * L],
        "model.gravity": [0.0, -p["g"]],
        "dt": DT,
        "stages.0.dt": SETTLE_DT,
        "stages.0.steps": p["settle_steps"],
        "stages.0.model.damping.time": p["damping_time"],
        "stages.1.steps": p["release_steps"],
        "output.every": p["every"],
        "output.thermo_every": p["every"],
        **extra,
    }
    # What `isomorph run` would be told: the same scene, outputs and numbers.
    cmd = ["isomorph", "run", str(scene), "--out", str(out)]
    for k, v in sets.items():
        cmd += ["--set", f"{k}={json.dumps(v)}"]
    stamp = {"scene": json.loads(scene.read_text()), "sets": sets}
    if reuse and (out / "summary.json").exists() and (out / "run.json").exists() \
            and json.loads((out / "run.json").read_text()).get("stamp") == stamp:
        print(f"reusing {out}", flush=True)
        return json.loads((out / "run.json").read_text()).get("seconds")
    print(f"+ isomorph.run({scene.name}, {out}, set=...), as", " ".join(cmd), flush=True)
    t0 = time.time()
    try:
        isomorph.run(scene, out, set=sets)
    except isomorph.IsomorphError as e:
        raise SystemExit(f"isomorph run failed for {variant} L = {L}: {e}") from e
    secs = time.time() - t0
    (out / "run.json").write_text(json.dumps({"stamp": stamp, "seconds": secs, "command": cmd}))
    return secs


def frames(path: Path):
    """Plain extended-XYZ reader: yields (time, columns dict of arrays)."""
    with open(path) as f:
        while True:
            line = f.readline()
            if not line:
                return
            n = int(line)
            hdr = f.readline()
            t = float(hdr.split("Time=")[1].split()[0])
            props = hdr.split("Properties=")[1].split()[0].split(":")
            cols, at = {}, 0
            for name, kind, width in zip(props[0::3], props[1::3], props[2::3]):
                cols[name] = (at, int(width), kind)
                at += int(width)
            rows = [f.readline().split() for _ in range(n)]
            arr = np.array([r[1:] for r in rows], dtype=float)  # drop species / type
            out = {}
            for name, (start, width, kind) in cols.items():
                if kind == "S":
                    continue
                s = start - 1
                out[name] = arr[:, s] if width == 1 else arr[:, s:s + width]
            if "velo" in out:  # files since the OVITO names: velo (Velocity); before: vel
                out.setdefault("vel", out["velo"])
            yield t, out


def paired_fraction(pos: np.ndarray) -> float:
    """Fraction of particles whose nearest neighbour is closer than PAIR_DIST (cell grid)."""
    p = pos[:, :2]
    cell = np.floor(p / PAIR_DIST).astype(np.int64)
    key = {}
    for i, c in enumerate(map(tuple, cell)):
        key.setdefault(c, []).append(i)
    close = np.zeros(len(p), bool)
    for (cx, cy), idx in key.items():
        cand = []
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                cand += key.get((cx + dx, cy + dy), [])
        cand = np.array(cand)
        d = np.linalg.norm(p[idx][:, None, :] - p[cand][None, :, :], axis=-1)
        same = np.array(idx)[:, None] == cand[None, :]
        d[same] = np.inf
        close[idx] |= (d < PAIR_DIST).any(axis=1)
    return float(close.mean())


def analyse(p: dict, out: Path) -> dict:
    a, g, L = p["a"], p["g"], p["L"]
    t_rel = p["settle_steps"] * SETTLE_DT
    centre = L / 2.0
    rec = {"T": [], "Z": [], "Z_left": [], "Z_right": [], "tau": [], "H": [], "H_over_2a": [], "H_volume": [], "n": [], "mass": [],
           "disconnected": [], "y_max": []}
    settled = final = eta0 = None
    for t, c in frames(out / "trajectory.xyz"):
        if t < t_rel - 1e-6:
            continue
        x, y = c["pos"][:, 0], c["pos"][:, 1]
        rho, m = c["density"], c["masses"]
        ok = rho > CONNECTED_RHO
        xs = np.sort(x[ok])
        left = centre - xs[:FRONT_K].mean()
        right = xs[-FRONT_K:].mean() - centre
        s = t - t_rel
        # volume per unit width at the centre line: sum of m/rho with a triangular weight of
        # half-width STRIP (an integer), which sums to 1 over any unit-spaced set of columns
        wgt = np.clip(1.0 - np.abs(x - centre) / STRIP, 0.0, None) / STRIP
        volume_height = float(np.sum(wgt * m / rho))
        # the free surface at the centre line: the top particle within one spacing of it, plus
        # half a spacing (so the unsettled lattice gives exactly the column height L)
        near = np.abs(x - centre) < 1.0
        surface_height = float(y[near].max() + 0.5) if near.any() else 0.0
        rec["T"].append(s * math.sqrt(2.0 * g / a))
        rec["tau"].append(s * math.sqrt(g / a))
        rec["Z_left"].append(left / a)
        rec["Z_right"].append(right / a)
        rec["Z"].append(0.5 * (left + right) / a)
        if eta0 is None:
            eta0 = surface_height
        rec["H"].append(surface_height / eta0)
        rec["H_over_2a"].append(surface_height / (2.0 * a))
        rec["H_volume"].append(volume_height / (2.0 * a))
        rec["n"].append(int(len(x)))
        rec["mass"].append(float(m.sum()))
        rec["disconnected"].append(int((~ok).sum()))
        rec["y_max"].append(float(y.max()))
        if settled is None:
            settled = c
        final = c
    summary = json.loads((out / "summary.json").read_text())
    rel = [s for s in summary["stages"] if s["name"] == "release"][0]
    settle_end = [s for s in summary["stages"] if s["name"] == "settle"][0]["thermo"][-1]
    th = rel["thermo"]
    # the energy the release itself adds: removing hard gates changes nothing; removing periodic
    # sides takes neighbours from the particles at the cut (their density, e(rho) and gradient terms)
    jump = th[0]["total"] - settle_end["total"] if th[0]["step"] == settle_end["step"] else None
    e0, e1 = th[0]["total"], th[-1]["total"]
    ke_max = max(r["kinetic"] for r in th)
    # gravitational energy released between the settled and the final state
    pe_released = float(np.sum(final["masses"] * g * (settled["pos"][:, 1].mean() - final["pos"][:, 1].mean())))
    rec.update({
        "L": L, "a": a, "g": g, "N": p["N"], "dt": DT, "settle_dt": SETTLE_DT, "settle_steps": p["settle_steps"],
        "release_steps": p["release_steps"], "damping_time": p["damping_time"],
        "settled_height_over_2a": eta0 / (2.0 * a),
        "settled_max_speed": float(np.linalg.norm(settled["vel"], axis=1).max()),
        "settled_rho_range": [float(settled["density"].min()), float(settled["density"].max())],
        "energy_release_start": e0, "energy_release_end": e1,
        "energy_drift_engine": rel["max_relative_energy_drift"],
        "energy_gain_over_gravity_released": (e1 - e0) / pe_released if pe_released > 0 else None,
        "release_energy_jump": jump,
        "release_energy_jump_over_gravity_released": jump / pe_released if jump is not None and pe_released > 0 else None,
        "gravity_energy_released": pe_released, "kinetic_max": ke_max,
        "paired_fraction_settled": paired_fraction(settled["pos"]),
        "paired_fraction_final": paired_fraction(final["pos"]),
        "floor_contacts_settled": int((settled["pos"][:, 1] < 0.1).sum()),
        "floor_contacts_final": int((final["pos"][:, 1] < 0.1).sum()),
    })
    return rec


def reference():
    Z = {"mm1": ([], []), "mm2": ([], [])}
    H = ([], [])
    with open(REFERENCE) as f:
        for row in csv.DictReader(line for line in f if not line.startswith("#")):
            if row["quantity"] == "Z":
                Z[row["case"]][0].append(float(row["time"]))
                Z[row["case"]][1].append(float(row["value"]))
            else:
                H[0].append(float(row["time"]))
                H[1].append(float(row["value"]))
    return {k: (np.array(v[0]), np.array(v[1])) for k, v in Z.items()}, (np.array(H[0]), np.array(H[1]))


def slope(T, Z, lo, hi):
    T, Z = np.asarray(T), np.asarray(Z)
    sel = (T >= lo) & (T <= hi)
    if sel.sum() < 3 or T[sel].max() - T[sel].min() < 0.6 * (hi - lo):
        return None
    return float(np.polyfit(T[sel], Z[sel], 1)[0])


COLOURS = {25: "tab:blue", 36: "tab:purple", 50: "tab:orange", 100: "tab:green"}
STYLES = {"gated": "-", "talk": "--"}


def colour(L: int) -> str:
    return COLOURS.get(L, "tab:gray")


def plot(results, refZ, refH, path: Path, quick: bool):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 5.2))
    Tline = np.linspace(0, 10, 50)
    ax.plot(Tline, 1 + 2 * Tline, "k--", lw=1, label="Ritter (shallow water): Z = 1 + 2T")
    ax.plot(refZ["mm2"][0], refZ["mm2"][1], "ks", ms=6, mfc="none", label="Martin & Moyce, a = 2.25 in")
    ax.plot(refZ["mm1"][0], refZ["mm1"][1], "k^", ms=6, mfc="none", label="Martin & Moyce, a = 1.125 in")
    for r in results:
        ax.plot(r["T"], r["Z"], STYLES[r["variant"]], color=colour(r["L"]), lw=1.8,
                label=f"SPAM {r['variant']}, N = {r['N']} (a = {r['a']:g})")
    ax.set_xlim(0, 10)
    ax.set_ylim(0, 16)
    ax.set_xlabel(r"$T = n\,t\,\sqrt{g/a}$   ($n^2 = 2$)")
    ax.set_ylabel(r"surge front $Z = x/a$")
    ax.legend(loc="upper left", fontsize=7.5)
    ax.grid(alpha=0.3)
    ax.set_title("surge front (solid: gated release; dashed: the talk's periodic release)", fontsize=10)

    bx.plot(refH[0], refH[1], "ks", ms=6, mfc="none", label="Martin & Moyce (residual column)")
    for r in results:
        bx.plot(r["tau"], r["H"], STYLES[r["variant"]], color=colour(r["L"]), lw=1.8,
                label=f"SPAM {r['variant']}, N = {r['N']}")
    bx.set_xlim(0, 8)
    bx.set_ylim(0, 1.1)
    bx.set_xlabel(r"$\tau = t\,\sqrt{g/a}$")
    bx.set_ylabel(r"residual height $H = \eta/(n^2 a)$ at the centre line")
    bx.legend(loc="upper right", fontsize=7.5)
    bx.grid(alpha=0.3)
    bx.set_title("residual height", fontsize=10)
    fig.suptitle("Collapse of a liquid column (n$^2$ = 2): SPAM, P = $\\rho^3-\\rho^2$, Lucy h = 3, gH = 0.02, "
                 "against Martin & Moyce, Phil. Trans. R. Soc. A 244, 312 (1952)"
                 + ("  [--quick]" if quick else ""), fontsize=10.5)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def first_time_at(t, Z, level):
    """The first time the front reaches `level` (linear interpolation), or None."""
    t, Z = np.asarray(t), np.asarray(Z)
    above = np.where(Z >= level)[0]
    if len(above) == 0:
        return None
    k = int(above[0])
    if k == 0:
        return float(t[0])
    return float(t[k - 1] + (level - Z[k - 1]) / (Z[k] - Z[k - 1]) * (t[k] - t[k - 1]))


def scaling(results: list) -> dict:
    """For each variant: the physical release time t at which each size's front reaches each of
    SCALING_Z, and the ratios t(2L)/t(L), which are 2 when times scale as L (g L fixed)."""
    out = {}
    for variant in sorted({r["variant"] for r in results}):
        runs = sorted((r for r in results if r["variant"] == variant), key=lambda r: r["L"])
        t_at = {}
        for r in runs:
            t = np.array(r["t_release"])
            t_at[r["L"]] = [first_time_at(t, r["Z"], z) for z in SCALING_Z]
        pairs = []
        for small, large in zip(runs, runs[1:]):
            ratios = [None if a is None or b is None or a <= 0 else b / a
                      for a, b in zip(t_at[small["L"]], t_at[large["L"]])]
            got = [x for x in ratios if x is not None]
            pairs.append({"N_small": small["N"], "N_large": large["N"], "L_small": small["L"], "L_large": large["L"],
                          "expected": large["L"] / small["L"], "t_ratio_by_Z": ratios,
                          "mean": float(np.mean(got)) if got else None,
                          "min": float(min(got)) if got else None, "max": float(max(got)) if got else None})
        # the collapse on the scaled time t L_ref / L: the largest spread of Z between sizes
        ref = runs[0]["L"]
        grid = np.linspace(0.5, min(r["T"][-1] for r in runs), 60)
        zs = np.array([np.interp(grid, r["T"], r["Z"]) for r in runs])
        out[variant] = {"sizes": [r["L"] for r in runs], "N": [r["N"] for r in runs], "Z_levels": list(SCALING_Z),
                        "t_at_Z": {str(k): v for k, v in t_at.items()}, "ratios": pairs, "reference_L": ref,
                        "scaled_time": f"t {ref} / L (= T {ref} / (2 sqrt(g H0)) for every size)",
                        "collapse_max_spread_Z": float((zs.max(axis=0) - zs.min(axis=0)).max()) if len(runs) > 1 else None,
                        "collapse_max_spread_over_Z": float(((zs.max(axis=0) - zs.min(axis=0)) / zs.mean(axis=0)).max())
                        if len(runs) > 1 else None}
    return out


def plot_scaling(results: list, sc: dict, path: Path, quick: bool):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(16, 4.8))
    for r in results:
        lab = f"{r['variant']}, N = {r['N']} (L = {r['L']})"
        axes[0].plot(r["t_release"], r["Z"], STYLES[r["variant"]], color=colour(r["L"]), lw=1.6, label=lab)
        ref = sc[r["variant"]]["reference_L"]
        axes[1].plot(np.array(r["t_release"]) * ref / r["L"], r["Z"], STYLES[r["variant"]], color=colour(r["L"]),
                     lw=1.6, label=lab)
    axes[0].set_xlabel("time since release t")
    axes[0].set_title("front against time: the larger columns are slower", fontsize=10)
    ref = min(v["reference_L"] for v in sc.values())
    axes[1].set_xlabel(f"scaled time t x {ref} / L  (g = {G_H0:g}/L: g L fixed, times scale as L)")
    axes[1].set_title("the same fronts on the scaled time", fontsize=10)
    for ax in axes[:2]:
        ax.set_ylabel("front Z = x/a")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
        ax.set_ylim(0, 16)
    ax = axes[2]
    for variant, v in sc.items():
        for pair, mk in zip(v["ratios"], ("o", "s", "^")):
            z = [zz for zz, x in zip(v["Z_levels"], pair["t_ratio_by_Z"]) if x is not None]
            x = [x for x in pair["t_ratio_by_Z"] if x is not None]
            ax.plot(z, x, mk + STYLES[variant], color=colour(pair["L_large"]), ms=5, lw=1.2,
                    label=f"{variant}: t(N = {pair['N_large']}) / t(N = {pair['N_small']})")
    ax.axhline(2.0, color="k", ls="--", lw=1, label="talk: t_10240 = 2 t_2560 = 4 t_640")
    ax.set_xlabel("front position Z reached")
    ax.set_ylabel("ratio of the times at which Z is reached")
    ax.set_ylim(1.0, 3.0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper right")
    ax.set_title("time ratios between sizes", fontsize=10)
    fig.suptitle("Size scaling of the collapse: N = 625, 2500, 10000 (L ratio 1 : 2 : 4), g H0 = 0.02 for all"
                 + ("  [--quick]" if quick else ""), fontsize=10.5)
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    fig.savefig(path, dpi=100)
    plt.close(fig)


def tensile_series(r: dict, run_dir: Path, map_T: tuple) -> tuple[dict, list]:
    """The tensile fractions of one run every TENSILE_EVERY_T in T, and its mesh pressure at map_T."""
    traj = run_dir / "trajectory.xyz"
    times = tensile.frame_times(traj)
    t_rel = r["settle_steps"] * r["settle_dt"]
    unit = math.sqrt(2.0 * r["g"] / r["a"])
    T_all = [(t - t_rel) * unit for t in times]
    targets = sorted(set([round(k * TENSILE_EVERY_T, 6) for k in range(int(r["T"][-1] / TENSILE_EVERY_T) + 1)]
                         + [x for x in map_T if x <= r["T"][-1] + 1e-9]))
    keep = []
    for tt in targets:
        k = int(np.argmin([abs(T - tt) if T > -1e-6 else np.inf for T in T_all]))
        if k not in keep:
            keep.append(k)
    keep.sort()
    copy = run_dir / "pressure.xyz"
    tensile.pressure_copy(traj, copy, keep)
    series = {"T": [], "tensile_fraction": [], "interior_tensile_fraction": [], "min_P": [], "min_P_interior": [],
              "max_P": []}
    maps = []
    for j, k in enumerate(keep):
        f = tensile.mesh_pressure(copy, j, 3.0)
        m = tensile.measures(f, 3.0)
        T = T_all[k]
        series["T"].append(T)
        for key in ("tensile_fraction", "interior_tensile_fraction", "min_P", "min_P_interior", "max_P"):
            series[key].append(m[key])
        if any(abs(T - x) < 0.051 for x in map_T):
            maps.append((T, f, r["a"]))
    return series, maps


def main():
    global G_H0, DT
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="N = 625 (both variants) and N = 2500 (gated, to T = 2.5)")
    ap.add_argument("--out-dir", type=Path, default=HERE, help="where results.json and the PNGs go")
    ap.add_argument("--work", type=Path, default=None, help="where the runs write (default OUT_DIR/runs[-quick])")
    ap.add_argument("--threads", type=int, default=2, help="worker threads (the results are the same bits for any count)")
    ap.add_argument("--reuse", action="store_true", help="keep finished runs of the same scene and settings in the work folder")
    ap.add_argument("--variants", nargs="*", default=None, choices=["gated", "talk"], help="default: both")
    ap.add_argument("--sizes", type=int, nargs="*", default=None, help="column widths L = 2a (default 25 50 100)")
    ap.add_argument("--gh0", type=float, default=None, help=f"g times column height (default {G_H0}); a sensitivity check")
    ap.add_argument("--shear", type=float, default=None, help="gated: add a shear viscosity (default none: inviscid)")
    ap.add_argument("--dt", type=float, default=None, help=f"release time step (default {DT}); a sensitivity check")
    ap.add_argument("--core", type=float, nargs=2, metavar=("EPS", "SIGMA"), default=None,
                    help="gated: add Hoover's core potential eps (1 - r^2/sigma^2)^4 against pairing")
    ap.add_argument("--no-slip", action="store_true", help="gated: a no-slip image floor instead of the free-slip one")
    ap.add_argument("--bare-floor", action="store_true", help="gated: a bare reflecting floor (no images), as the talk variant's")
    ap.add_argument("--slip-floor", action="store_true",
                    help="talk: the gated variant's free-slip image floor (refused with the gradient add-on: use with --gradient 0)")
    ap.add_argument("--gradient", type=float, default=None, help=f"talk: the surface potential's c (default {TALK_GRADIENT['c']}; 0: none)")
    ap.add_argument("--talk-core", type=float, nargs=2, metavar=("EPS", "SIGMA"), default=None,
                    help=f"talk: the core potential (default {TALK_CORE['eps']} {TALK_CORE['sigma']}; 0 0: none)")
    args = ap.parse_args()
    if args.core is not None:
        EXTRA_SETS["model.core"] = {"eps": args.core[0], "sigma": args.core[1]}
    if args.no_slip:
        EXTRA_SETS["model.walls.lower"] = {}
    if args.shear is not None:
        EXTRA_SETS["model.viscosity"] = {"shear": args.shear}
    if args.bare_floor:
        EXTRA_SETS["model.walls"] = None
    if args.slip_floor:
        TALK_SETS["model.walls"] = {"axis": 1, "lower": {"slip": True}}
    if args.gradient is not None:
        TALK_SETS["model.gradient"] = {"c": args.gradient} if args.gradient > 0 else None
    if args.talk_core is not None:
        TALK_SETS["model.core"] = {"eps": args.talk_core[0], "sigma": args.talk_core[1]} if args.talk_core[0] > 0 else None
    if args.gh0 is not None:
        G_H0 = args.gh0
    if args.dt is not None:
        DT = args.dt
    isomorph.set_threads(args.threads)
    runs_plan = QUICK_PLAN if args.quick else FULL_PLAN
    if args.variants:
        runs_plan = [x for x in runs_plan if x[0] in args.variants]
    if args.sizes:
        t_end = QUICK_PLAN[0][2] if args.quick else FULL_PLAN[0][2]
        runs_plan = [(v, L, t_end) for v in sorted({x[0] for x in runs_plan}) for L in args.sizes]
    settle = 6.0 if args.quick else SETTLE_PER_L
    work = args.work or (args.out_dir / ("runs-quick" if args.quick else "runs"))
    work.mkdir(parents=True, exist_ok=True)
    args.out_dir.mkdir(parents=True, exist_ok=True)
    t_start = time.time()

    refZ, refH = reference()
    mmT = np.concatenate([refZ["mm1"][0], refZ["mm2"][0]])
    mmZ = np.concatenate([refZ["mm1"][1], refZ["mm2"][1]])
    windows = {"2-4": (2.0, 4.0), "5-9": (5.0, 9.0)}
    out = {
        "citation": "Martin & Moyce (1952), Phil. Trans. R. Soc. A 244, 312-324, Fig. 3 (front) and residual height; "
                    "Hoover & Hoover, SPAM talk (2010), sections 4.1-4.3 (t_10240 = 2 t_2560 = 4 t_640, periodic sides "
                    "removed, core and density-gradient potentials, tensile regions)",
        "quick": args.quick,
        "parameters": {"g_H0": G_H0, "dt": DT, "settle_dt": SETTLE_DT, "h": 3.0, "eos": "P = rho^3 - rho^2 (cubic, rho0 = 1), c(1) = 1",
                       "shear_viscosity": EXTRA_SETS.get("model.viscosity", {"shear": 0.0})["shear"],
                       "damping_time_per_L": DAMP_PER_L, "settle_time_per_L": settle,
                       "scaling": "g = g_H0 / L: g L / c^2 fixed, so the hydrostatic compression and the front's Mach number "
                                  "are the same for every size and a given stage (a given T) comes at a physical time t "
                                  "proportional to L: t_10000 = 2 t_2500 = 4 t_625",
                       "variants": {"gated": {"scene": "scene.json", "sets": EXTRA_SETS},
                                    "talk": {"scene": "scene_talk.json", "sets": variant_scene("talk")[1]}},
                       "front": f"mean |x - centre| of the {FRONT_K} outermost particles with rho > {CONNECTED_RHO}, both sides averaged",
                       "residual_height": "H: height eta of the top particle within one spacing of the centre line, plus half a spacing, "
                                          "over its value at release (the settled column's n^2 a); H_over_2a: the same over 2a; "
                                          f"H_volume: volume per unit width sum(m/rho) at the centre line (triangular window of half-width {STRIP}), over 2a",
                       "tensile": f"mesh pressure <P> = sum_J P_J m_J w / rho_R of P_i = rho_i^3 - rho_i^2 (isomorph fields, h = 3, "
                                  f"one node per unit length); liquid: rho_R >= {tensile.RHO_LIQUID}; interior: liquid nodes whose "
                                  "disc of radius h is liquid"},
        "martin_moyce": {"slope_" + k: slope(mmT[np.argsort(mmT)], mmZ[np.argsort(mmT)], *w) for k, w in windows.items()},
        "ritter_slope": 2.0,
        "runs": [],
    }
    results = []
    maps = {}
    series_all = {}
    for variant, L, t_end in runs_plan:
        p = plan(L, t_end, settle)
        run_dir = work / f"{variant}-L{L}"
        secs = run(variant, p, run_dir, args.reuse)
        r = analyse(p, run_dir)
        r["variant"] = variant
        r["seconds"] = None if secs is None else round(secs, 1)
        T, Z = np.array(r["T"]), np.array(r["Z"])
        r["t_release"] = (T / math.sqrt(2.0 * p["g"] / p["a"])).tolist()
        r["slopes"] = {k: slope(T, Z, *w) for k, w in windows.items()}
        # relative error against the M&M points inside the simulated range
        inside = (mmT <= T.max())
        zi = np.interp(mmT[inside], T, Z)
        r["mm_points_compared"] = int(inside.sum())
        r["mean_relative_error_vs_mm"] = float(np.mean(np.abs(zi - mmZ[inside]) / mmZ[inside]))
        r["max_relative_error_vs_mm"] = float(np.max(np.abs(zi - mmZ[inside]) / mmZ[inside]))
        r["ritter_excess"] = float(np.max(Z - (1 + 2 * T)))
        r["Z_at"] = {str(tt): float(np.interp(tt, T, Z)) for tt in (1.0, 2.0, 3.0, 4.0, 6.0, 8.0, 9.0) if tt <= T.max()}
        r["left_right_max_difference"] = float(np.max(np.abs(np.array(r["Z_left"]) - np.array(r["Z_right"]))))
        map_T = MAP_T[args.quick] if L == MAP_L[args.quick] else ()
        t_fields = time.time()
        r["tensile"], run_maps = tensile_series(r, run_dir, map_T)
        r["seconds_fields"] = round(time.time() - t_fields, 1)
        if run_maps:
            maps[variant] = run_maps
        series_all[f"{variant} N = {r['N']}"] = (r["tensile"]["T"], r["tensile"]["tensile_fraction"],
                                                 r["tensile"]["interior_tensile_fraction"])
        print(f"{variant} L = {L} (N = {p['N']}): {r['seconds']} s; slopes {r['slopes']}; mean |dZ|/Z vs M&M "
              f"{r['mean_relative_error_vs_mm']:.3f}; energy drift {r['energy_drift_engine']:.3g}; "
              f"paired {r['paired_fraction_settled']:.2f} -> {r['paired_fraction_final']:.2f}; "
              f"tensile fraction max {max(x for x in r['tensile']['tensile_fraction'] if x is not None):.2f}", flush=True)
        results.append(r)
    out["runs"] = results
    out["scaling"] = scaling(results)
    for v, sc in out["scaling"].items():
        for pair in sc["ratios"]:
            print(f"scaling {v}: t(N = {pair['N_large']}) / t(N = {pair['N_small']}) = {pair['mean']:.3f} "
                  f"[{pair['min']:.3f}, {pair['max']:.3f}] (expected {pair['expected']:g})")
    suffix = "_quick" if args.quick else ""
    plot(results, refZ, refH, args.out_dir / f"water_column{suffix}.png", args.quick)
    plot_scaling(results, out["scaling"], args.out_dir / f"water_column_scaling{suffix}.png", args.quick)
    if maps:
        N_map = MAP_L[args.quick] ** 2
        tensile.plot_maps(maps, series_all, args.out_dir / f"water_column_tensile{suffix}.png",
                          f"Tensile regions (blue, P < 0; black: P = 0) of the collapsing column, N = {N_map}: "
                          "mesh pressure <P> of the liquid (rho_R >= 0.5)" + ("  [--quick]" if args.quick else ""))
    out["seconds_total"] = round(time.time() - t_start, 1)
    res_name = f"results{suffix}.json"
    (args.out_dir / res_name).write_text(json.dumps(out, indent=1))
    print(f"wrote {args.out_dir / res_name} and the PNGs in {args.out_dir} ({out['seconds_total']} s)")


if __name__ == "__main__":
    main()
