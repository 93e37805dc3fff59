#!/usr/bin/env python3
"""Collapsing water column: SPAM (P = rho^3 - rho^2 liquid) against Martin & Moyce (1952).

Runs `isomorph run scene.json` for each column size (sized with --set), reads the
trajectories, measures the surge front Z = x/a against T = n t sqrt(g/a) (n^2 = 2) and the
residual height H = eta/(n^2 a) against tau = t sqrt(g/a), and writes results.json and
water_column.png next to this file (or into --out-dir).

    PY=$(bash validation/setup.sh | tail -n 1)
    $PY papers/water-column/reproduce.py            # full: N = 625, 1296, 2500 (~2 min on 2 cores)
    $PY papers/water-column/reproduce.py --quick    # N = 625 to T = 4.5 (a few seconds)

The binary is $ISOMORPH_BIN, else ./target/release/isomorph (built with cargo if missing).
Nothing here is a stored result: every number comes from the runs.
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
SCENE = HERE / "scene.json"
REFERENCE = HERE / "reference.csv"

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

EXTRA_SETS: dict = {}

FULL_SIZES = [25, 36, 50]   # column width = height L = 2a, in lattice spacings: N = L^2
QUICK_SIZES = [25]
FULL_T_END = 9.5
QUICK_T_END = 4.5


def binary() -> Path:
    env = os.environ.get("ISOMORPH_BIN")
    if env:
        return Path(env)
    exe = REPO / "target" / "release" / "isomorph"
    if not exe.exists():
        subprocess.run(["cargo", "build", "--release"], cwd=REPO, check=True)
    return exe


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


def run(exe: Path, p: dict, out: Path, threads: int) -> float:
    L = p["L"]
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
        **EXTRA_SETS,
    }
    cmd = [str(exe), "--threads", str(threads), "run", str(SCENE), "--out", str(out)]
    for k, v in sets.items():
        cmd += ["--set", f"{k}={json.dumps(v)}"]
    print("+", " ".join(cmd), flush=True)
    t0 = time.time()
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        sys.stderr.write(res.stdout + res.stderr)
        raise SystemExit(f"isomorph run failed for L = {L}")
    return time.time() - t0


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
    th = rel["thermo"]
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


def plot(results, refZ, refH, path: Path, quick: bool):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 5.2))
    Tline = np.linspace(0, 10, 50)
    ax.plot(Tline, 1 + 2 * Tline, "k--", lw=1, label="Ritter (shallow water): Z = 1 + 2T")
    ax.plot(refZ["mm2"][0], refZ["mm2"][1], "ks", ms=6, mfc="none", label="Martin & Moyce, a = 2.25 in")
    ax.plot(refZ["mm1"][0], refZ["mm1"][1], "k^", ms=6, mfc="none", label="Martin & Moyce, a = 1.125 in")
    for r, col in zip(results, ["tab:blue", "tab:orange", "tab:green"]):
        ax.plot(r["T"], r["Z"], "-", color=col, lw=1.8, label=f"SPAM N = {r['N']} (a = {r['a']:g})")
    ax.set_xlim(0, 10)
    ax.set_ylim(0, 16)
    ax.set_xlabel(r"$T = n\,t\,\sqrt{g/a}$   ($n^2 = 2$)")
    ax.set_ylabel(r"surge front $Z = x/a$")
    ax.legend(loc="upper left", fontsize=8.5)
    ax.grid(alpha=0.3)
    ax.set_title("surge front")

    bx.plot(refH[0], refH[1], "ks", ms=6, mfc="none", label="Martin & Moyce (residual column)")
    for r, col in zip(results, ["tab:blue", "tab:orange", "tab:green"]):
        bx.plot(r["tau"], r["H"], "-", color=col, lw=1.8, label=f"SPAM N = {r['N']}")
    bx.set_xlim(0, 8)
    bx.set_ylim(0, 1.1)
    bx.set_xlabel(r"$\tau = t\,\sqrt{g/a}$")
    bx.set_ylabel(r"residual height $H = \eta/(n^2 a)$ at the centre line")
    bx.legend(loc="upper right", fontsize=8.5)
    bx.grid(alpha=0.3)
    bx.set_title("residual height")
    fig.suptitle("Collapse of a liquid column (n$^2$ = 2): SPAM, P = $\\rho^3-\\rho^2$, Lucy h = 3, gH = 0.02, "
                 "against Martin & Moyce, Phil. Trans. R. Soc. A 244, 312 (1952)"
                 + ("  [--quick]" if quick else ""), fontsize=10.5)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main():
    global G_H0, DT
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="smallest size only, to T = 4.5 (a few seconds)")
    ap.add_argument("--out-dir", type=Path, default=HERE, help="where results.json and the PNG go")
    ap.add_argument("--work", type=Path, default=None, help="where the runs write (default OUT_DIR/runs[-quick])")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--sizes", type=int, nargs="*", default=None, help="column widths L = 2a (default 25 36 50)")
    ap.add_argument("--gh0", type=float, default=None, help=f"g times column height (default {G_H0}); a sensitivity check")
    ap.add_argument("--shear", type=float, default=None, help="add a shear viscosity (default none: inviscid); a sensitivity check")
    ap.add_argument("--dt", type=float, default=None, help=f"release time step (default {DT}); a sensitivity check")
    ap.add_argument("--core", type=float, nargs=2, metavar=("EPS", "SIGMA"), default=None,
                    help="add Hoover's core potential eps (1 - r^2/sigma^2)^4 against pairing; a sensitivity check")
    ap.add_argument("--no-slip", action="store_true", help="a no-slip image floor instead of the free-slip one; a sensitivity check")
    args = ap.parse_args()
    if args.core is not None:
        EXTRA_SETS["model.core"] = {"eps": args.core[0], "sigma": args.core[1]}
    if args.no_slip:
        EXTRA_SETS["model.walls.lower"] = {}

    if args.gh0 is not None:
        G_H0 = args.gh0
    if args.dt is not None:
        DT = args.dt
    if args.shear is not None:
        EXTRA_SETS["model.viscosity"] = {"shear": args.shear}
    exe = binary()
    sizes = args.sizes or (QUICK_SIZES if args.quick else FULL_SIZES)
    t_end = QUICK_T_END if args.quick else FULL_T_END
    settle = 6.0 if args.quick else SETTLE_PER_L
    work = args.work or (args.out_dir / ("runs-quick" if args.quick else "runs"))
    work.mkdir(parents=True, exist_ok=True)
    args.out_dir.mkdir(parents=True, exist_ok=True)

    refZ, refH = reference()
    mmT = np.concatenate([refZ["mm1"][0], refZ["mm2"][0]])
    mmZ = np.concatenate([refZ["mm1"][1], refZ["mm2"][1]])
    windows = {"2-4": (2.0, 4.0), "5-9": (5.0, 9.0)}
    out = {
        "citation": "Martin & Moyce (1952), Phil. Trans. R. Soc. A 244, 312-324, Fig. 3 (front) and residual height",
        "quick": args.quick,
        "parameters": {"g_H0": G_H0, "dt": DT, "settle_dt": SETTLE_DT, "h": 3.0, "eos": "P = rho^3 - rho^2 (cubic, rho0 = 1), c(1) = 1",
                       "shear_viscosity": EXTRA_SETS.get("model.viscosity", {"shear": 0.0})["shear"],
                       "damping_time_per_L": DAMP_PER_L, "settle_time_per_L": settle, "t_end_T": t_end,
                       "front": f"mean |x - centre| of the {FRONT_K} outermost particles with rho > {CONNECTED_RHO}, both sides averaged",
                       "residual_height": "H: height eta of the top particle within one spacing of the centre line, plus half a spacing, "
                                          "over its value at release (the settled column's n^2 a); H_over_2a: the same over 2a; "
                                          f"H_volume: volume per unit width sum(m/rho) at the centre line (triangular window of half-width {STRIP}), over 2a"},
        "martin_moyce": {"slope_" + k: slope(mmT[np.argsort(mmT)], mmZ[np.argsort(mmT)], *w) for k, w in windows.items()},
        "ritter_slope": 2.0,
        "runs": [],
    }
    results = []
    for L in sizes:
        p = plan(L, t_end, settle)
        run_dir = work / f"L{L}"
        secs = run(exe, p, run_dir, args.threads)
        r = analyse(p, run_dir)
        r["seconds"] = round(secs, 1)
        T, Z = np.array(r["T"]), np.array(r["Z"])
        r["slopes"] = {k: slope(T, Z, *w) for k, w in windows.items()}
        # relative error against the M&M points inside the simulated range
        inside = (mmT <= T.max())
        zi = np.interp(mmT[inside], T, Z)
        r["mm_points_compared"] = int(inside.sum())
        r["mean_relative_error_vs_mm"] = float(np.mean(np.abs(zi - mmZ[inside]) / mmZ[inside]))
        r["max_relative_error_vs_mm"] = float(np.max(np.abs(zi - mmZ[inside]) / mmZ[inside]))
        r["ritter_excess"] = float(np.max(Z - (1 + 2 * T)))
        r["Z_at"] = {str(tt): float(np.interp(tt, T, Z)) for tt in (1.0, 2.0, 3.0, 4.0, 6.0, 8.0, 9.0) if tt <= T.max()}
        print(f"L = {L} (N = {p['N']}): {secs:.1f} s; slopes {r['slopes']}; mean |dZ|/Z vs M&M "
              f"{r['mean_relative_error_vs_mm']:.3f}; energy drift {r['energy_drift_engine']:.3g}; "
              f"paired {r['paired_fraction_settled']:.2f} -> {r['paired_fraction_final']:.2f}", flush=True)
        results.append(r)
    out["runs"] = results
    name = "water_column_quick.png" if args.quick else "water_column.png"
    plot(results, refZ, refH, args.out_dir / name, args.quick)
    res_name = "results_quick.json" if args.quick else "results.json"
    (args.out_dir / res_name).write_text(json.dumps(out, indent=1))
    print(f"wrote {args.out_dir / res_name} and {args.out_dir / name}")


if __name__ == "__main__":
    main()
