#!/usr/bin/env python3
"""Free expansion of a 2D Lucy gas, V0 -> 4 V0: the SPAM and MD twins (THEORY.md 5 and 13).

Runs scene.json twice per engine (`isomorph.run` of the Python package, what `isomorph run
scene.json --set engine=spam` does, and engine=md): a short "early" run with dense frames (the
fronts, t <= 20) and a "long" run to equilibrium (sparse frames, thermo every 20 steps); then
`isomorph.compare("lucy", scene=scene.json)` over the long run's length, and the mesh fields of
the frames with `isomorph.fields`. From the trajectories and summaries it measures

  1. the kinetic temperature kT(t) = KE/N and its plateau, against the mean-field kT_F = 3 m rho0/8,
     with the energy budget that explains the difference (the potential energy per particle of
     the initial lattice and of the final gas, both from the run);
  2. the early edge-front displacement against Ritter's 2 sqrt(rho0) t, the rarefaction head
     against sqrt(rho0) t, and the SPAM density profile against Ritter's rho0 (2 - xi)^2 / 9;
  3. SPAM vs MD: bitwise identity of positions, velocities and forces frame by frame, and the
     energy offset E_SPAM - E_MD = N m^2 w(0)/2;
  4. the energy drift and the total momentum,

and writes results.json and free_expansion.png next to this file (or into --out-dir).

    PY=$(bash validation/setup.sh | tail -n 1)
    bash python/install.sh "$PY"                      # the isomorph package, into that venv
    $PY papers/free-expansion/reproduce.py            # full: to t = 1000 (~1 min on 2 cores)
    $PY papers/free-expansion/reproduce.py --quick    # to t = 150 (~10 s)

It needs the `isomorph` Python package (python/; installed as above), no binary.
Nothing here is a stored result: every number comes from the runs.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

import isomorph

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import mesh_entropy  # noqa: E402
REPO = HERE.parent.parent
SCENE = HERE / "scene.json"

# Choices (README.md explains them).
RHO0 = 1.0             # initial number density (m = 1, so also the mass density)
H = 3.0                # Lucy range
MASS = 1.0
DT = 0.05              # 0.05 h / c0: relative energy error ~1e-5 with velocity Verlet
EARLY_STEPS = 400      # t = 20: the fronts meet their periodic images at t ~ L/4 ~ 9-11
EARLY_EVERY = 10       # a frame every 0.5 time units
FULL_STEPS = 20000     # t = 1000
QUICK_STEPS = 3000     # t = 150
LONG_FRAMES = 20       # frames of the long run (for momentum, twins and the final state)
THERMO_EVERY = 20
FRONT_FIT = (3.0, 9.0)  # fit window for the front and head speeds (before corner signals and image fronts)
LEVELS = (0.97, 0.75, 0.5)  # density levels (x bulk) tracked in the SPAM profile; 0.97 marks the rarefaction head (below ~0.3 the particles do not resolve the profile)
PROFILE_BIN = 1.0      # bin width of the strip density profiles
PROFILE_T = 8.0        # time of the density profile compared with Ritter
SNAP_TIMES = (0.0, 8.0, 20.0)  # early-run snapshots; the last panel is the long run's final frame
FLOW_CELLS = 8         # coarse-graining cells per side for the residual flow energy of the final frame

W0 = 5.0 / (math.pi * H * H)  # Lucy w(0) in 2D

# (5) the entropy from the mesh fields (mesh_entropy.py; README.md "Entropy")
FIELD_H = 3.0                   # smoothing length of the fields: the run's own h, as the talk's mesh averages
FIELD_GRID = (86, 74)           # one node per unit length of the 85.97 x 74.45 box
FIELD_H_SENSITIVITY = (4.5, 6.0)
FIELD_GRID_SENSITIVITY = ((43, 37), (172, 149))   # node spacing 2 and 0.5
ENTROPY_EARLY_EVERY = {False: 1, True: 4}         # every early frame (0.5 time units), quick: every 2.0
ENTROPY_PLATEAU_FRAMES = {False: None, True: 4}   # full: the kT plateau window (t >= t_end/2); quick: the last 4 frames


def timed(call, *args, **kwargs):
    """What `call` returns, and the seconds it took."""
    t0 = time.time()
    return call(*args, **kwargs), time.time() - t0


def run(engine: str, steps: int, every: int, out: Path) -> tuple[dict, float]:
    sets = {"engine": engine, "steps": steps, "dt": DT, "output.every": every,
            "output.thermo_every": THERMO_EVERY}
    print(f"+ isomorph.run({SCENE.name}, {out}, set={sets})", flush=True)
    return timed(isomorph.run, SCENE, out, set=sets)


def frames(path: Path) -> list:
    """Extended-XYZ reader: a list of (time, columns dict of float arrays). float() of the
    full-precision text gives the engine's exact doubles, so equality here is bitwise equality."""
    lines = path.read_text().splitlines()
    out, i = [], 0
    while i < len(lines):
        n = int(lines[i])
        hdr = lines[i + 1]
        t = float(hdr.split("Time=")[1].split()[0])
        props = hdr.split("Properties=")[1].split()[0].split(":")
        arr = np.array([l.split()[1:] for l in lines[i + 2:i + 2 + n]], dtype=float)
        cols, at = {}, 0
        for name, kind, width in zip(props[0::3], props[1::3], props[2::3]):
            w = int(width)
            if kind != "S":  # the first column: species (older files) or type
                cols[name] = arr[:, at:at + w] if w > 1 else arr[:, at]
                at += w
        if "velo" in cols:  # files since the OVITO names: velo (Velocity); before: vel
            cols.setdefault("vel", cols["velo"])
        out.append((t, cols))
        i += n + 2
    return out


def box_lengths() -> tuple[float, float]:
    s = json.loads(SCENE.read_text())
    return s["box"]["lengths"][0], s["box"]["lengths"][1]


def centred(pos: np.ndarray, BX: float, BY: float) -> tuple[np.ndarray, np.ndarray]:
    """Coordinates about the block's centre (BX/4, BY/4), wrapped to [-B/2, B/2)."""
    u = np.mod(pos[:, 0] - BX / 4 + BX / 2, BX) - BX / 2
    v = np.mod(pos[:, 1] - BY / 4 + BY / 2, BY) - BY / 2
    return u, v


def fronts(fr: list, BX: float, BY: float) -> dict:
    """Outermost particle of the central strip on each of the four sides, measured from the
    block's (continuum) edge: sides [4, frame] and their mean."""
    Lx, Ly = BX / 2, BY / 2
    t, right, left, top, bottom = [], [], [], [], []
    for tt, c in fr:
        u, v = centred(c["pos"], BX, BY)
        sx, sy = np.abs(v) < Ly / 4, np.abs(u) < Lx / 4
        t.append(tt)
        right.append(u[sx].max()); left.append(-u[sx].min())
        top.append(v[sy].max()); bottom.append(-v[sy].min())
    t = np.array(t)
    sides = np.array([right, left, top, bottom]) - np.array([Lx, Lx, Ly, Ly])[:, None] / 2
    return {"t": t, "sides": sides, "mean": sides.mean(axis=0)}


def level_fronts(fr: list, BX: float, BY: float, rho_bulk: float) -> np.ndarray:
    """Distance from the block's centre (averaged over the x and y central strips) at which the
    strip-averaged SPAM density profile first falls below each of LEVELS x bulk, per frame:
    array [frame, level]. Ritter puts level rho at xi = c0 (2 - 3 sqrt(rho/rho0)) t from the edge."""
    Lx, Ly = BX / 2, BY / 2
    out = []
    for _tt, c in fr:
        u, v = centred(c["pos"], BX, BY)
        rho = c["density"]
        row = []
        for a, b, L, T in ((u, v, Lx, Ly), (v, u, Ly, Lx)):
            s = np.abs(b) < T / 4
            r, q = np.abs(a[s]), rho[s]
            edges = np.arange(0.0, L + PROFILE_BIN, PROFILE_BIN)
            idx = np.digitize(r, edges) - 1
            keep = [k for k in range(len(edges) - 1) if np.any(idx == k)]
            mid = np.array([r[idx == k].mean() for k in keep])
            prof = np.array([q[idx == k].mean() for k in keep])
            pos = []
            for lev in LEVELS:
                thr = lev * rho_bulk
                below = np.where(prof < thr)[0]
                if len(below) == 0:
                    pos.append(np.nan)
                elif below[0] == 0:
                    pos.append(mid[0])
                else:
                    j = below[0]
                    f = (prof[j - 1] - thr) / (prof[j - 1] - prof[j])
                    pos.append(mid[j - 1] + f * (mid[j] - mid[j - 1]))
            row.append(pos)
        out.append(np.mean(row, axis=0))
    return np.array(out)


def fit_slope(t, y, lo, hi):
    m = (t >= lo - 1e-9) & (t <= hi + 1e-9) & np.isfinite(y)
    return float(np.polyfit(t[m], y[m], 1)[0])


def twins(fa: list, fb: list) -> dict:
    """Frame by frame bitwise comparison of positions, velocities and forces."""
    assert len(fa) == len(fb)
    same, first_diff, maxdx = 0, None, 0.0
    for (ta, a), (tb, b) in zip(fa, fb):
        eq = ta == tb and all(np.array_equal(a[k], b[k]) for k in ("pos", "vel", "forces") if k in a and k in b)
        if eq:
            same += 1
        elif first_diff is None:
            first_diff = ta
        maxdx = max(maxdx, float(np.abs(a["pos"] - b["pos"]).max()))
    return {"frames": len(fa), "identical": same, "first_different_time": first_diff,
            "max_position_difference": maxdx}


def thermo(summary: dict) -> dict:
    th = summary["thermo"]
    return {k: np.array([s[k] for s in th]) for k in ("time", "kinetic", "potential", "total", "temperature")}


def momentum(fr: list) -> float:
    return max(float(np.abs((c["masses"][:, None] * c["vel"]).sum(axis=0)).max()) for _t, c in fr)


def final_state(c: dict, BX: float, BY: float) -> dict:
    """Is the final kinetic energy thermal? Residual coarse-grained flow, and the velocity kurtosis."""
    vel = c["vel"][:, :2]
    m = c["masses"]
    ke = 0.5 * float((m[:, None] * vel ** 2).sum())
    ix = np.minimum((np.mod(c["pos"][:, 0], BX) / BX * FLOW_CELLS).astype(int), FLOW_CELLS - 1)
    iy = np.minimum((np.mod(c["pos"][:, 1], BY) / BY * FLOW_CELLS).astype(int), FLOW_CELLS - 1)
    cell = ix * FLOW_CELLS + iy
    flow = 0.0
    for k in np.unique(cell):
        s = cell == k
        vm = (m[s, None] * vel[s]).sum(axis=0) / m[s].sum()
        flow += 0.5 * m[s].sum() * float(vm @ vm)
    v2 = (vel ** 2).sum(axis=1)
    return {"flow_energy_fraction": flow / ke, "flow_fraction_if_thermal": FLOW_CELLS ** 2 / len(m),
            "speed_kurtosis": float(np.mean(v2 ** 2) / np.mean(v2) ** 2), "kurtosis_maxwell_2d": 2.0,
            "cell_number_density_std_over_mean": float(np.std(np.bincount(cell, minlength=FLOW_CELLS ** 2))
                                                       / np.mean(np.bincount(cell, minlength=FLOW_CELLS ** 2)))}


def entropy_section(work: Path, runs: dict, BX: float, BY: float, quick: bool) -> dict:
    """Delta S/Nk from the mesh fields of both twins (mesh_entropy.py): the series over time,
    the plateau and its exact budget, its dependence on the fields' h and on the mesh."""
    out = work / "fields"
    out.mkdir(parents=True, exist_ok=True)
    copies = {}
    for key, traj in runs.items():
        copies[key] = work / f"{key[0]}-{key[1]}" / "trajectory_half_v2.xyz"
        mesh_entropy.velocity_square_copy(traj["path"], copies[key])

    def terms(eng, run, k, grid=FIELD_GRID, h=FIELD_H):
        area = BX * BY / (grid[0] * grid[1])
        fe = mesh_entropy.mesh_fields(runs[(eng, run)]["path"], k, grid, h)
        fv = mesh_entropy.mesh_fields(copies[(eng, run)], k, grid, h)
        return fe, fv, area

    n_particles = runs[("spam", "early")]["n"]
    V0, VF = BX * BY / 4, BX * BY
    # frames: (run, index, time) for the series; t = 0 once (the early run's first frame)
    early_t, long_t = runs[("spam", "early")]["times"], runs[("spam", "long")]["times"]
    series_frames = [("early", k, early_t[k]) for k in range(0, len(early_t), ENTROPY_EARLY_EVERY[quick])]
    series_frames += [("long", k, long_t[k]) for k in range(1, len(long_t)) if long_t[k] > early_t[-1] + 1e-9]
    n_plateau = ENTROPY_PLATEAU_FRAMES[quick]
    plateau_idx = ([k for k in range(len(long_t)) if long_t[k] >= 0.5 * long_t[-1]] if n_plateau is None
                   else list(range(len(long_t) - n_plateau, len(long_t))))

    series = {"t": [], "dS_spam": [], "dS_md_with_self_term": [], "dS_md_own_e": [], "cold_nodes_md_own_e": []}
    at = {}
    fields_identical, e_offset_err = 0, 0.0
    for run, k, t in series_frames:
        fe_s, fv_s, area = terms("spam", run, k)
        fe_m, fv_m, _ = terms("md", run, k)
        same = all(np.array_equal(fe_s[q], fe_m[q], equal_nan=True) for q in ("rho", "vx", "vy")) \
            and np.array_equal(fv_s["e"], fv_m["e"], equal_nan=True)
        fields_identical += int(same)
        ok = fe_s["rho"] > 0
        e_offset_err = max(e_offset_err, float(np.max(np.abs(fe_s["e"][ok] - fe_m["e"][ok] - MASS * W0 / 2))))
        at[(run, k)] = {"spam": mesh_entropy.entropy_terms(fe_s, fv_s, area),
                        "md_self": mesh_entropy.entropy_terms(fe_m, fv_m, area, MASS * W0 / 2),
                        "md_own": mesh_entropy.entropy_terms(fe_m, fv_m, area)}
    for run, k in [("long", k) for k in plateau_idx if ("long", k) not in at]:
        fe_s, fv_s, area = terms("spam", run, k)
        fe_m, fv_m, _ = terms("md", run, k)
        at[(run, k)] = {"spam": mesh_entropy.entropy_terms(fe_s, fv_s, area),
                        "md_self": mesh_entropy.entropy_terms(fe_m, fv_m, area, MASS * W0 / 2),
                        "md_own": mesh_entropy.entropy_terms(fe_m, fv_m, area)}
    s0 = at[("early", 0)]
    for run, k, t in series_frames:
        a = at[(run, k)]
        series["t"].append(t)
        series["dS_spam"].append(mesh_entropy.delta_s(s0["spam"], a["spam"]))
        series["dS_md_with_self_term"].append(mesh_entropy.delta_s(s0["md_self"], a["md_self"]))
        own = mesh_entropy.delta_s(s0["md_own"], a["md_own"])
        series["dS_md_own_e"].append(own if math.isfinite(own) else None)
        series["cold_nodes_md_own_e"].append(a["md_own"]["cold_nodes"])

    def plateau_of(reading):
        return mesh_entropy.mean_terms([at[("long", k)][reading] for k in plateau_idx])

    pl = {r: plateau_of(r) for r in ("spam", "md_self", "md_own")}
    dS_frames = [mesh_entropy.delta_s(s0["spam"], at[("long", k)]["spam"]) for k in plateau_idx]

    def row(h, t0, tf):
        kin_over_e = tf["K"] / t0["E_internal"]
        return {"field_h": h, "budget": mesh_entropy.budget(t0, tf, V0, VF),
                "K_flow_over_K_final": tf["K_flow"] / tf["K"],
                "predictions": mesh_entropy.predictions(h, n_particles / VF, kin_over_e, BX + BY, n_particles,
                                                        n_particles / V0)}

    rows = [row(FIELD_H, s0["spam"], pl["spam"])]
    md_own_by_h = [{"field_h": FIELD_H, "dS": mesh_entropy.delta_s(s0["md_own"], pl["md_own"])
                    if math.isfinite(pl["md_own"]["S"]) else None,
                    "cold_nodes_per_frame": pl["md_own"]["cold_nodes"]}]
    for h in FIELD_H_SENSITIVITY:
        t0s = mesh_entropy.entropy_terms(*terms("spam", "early", 0, h=h))
        t0m = mesh_entropy.entropy_terms(*terms("md", "early", 0, h=h))
        tfs, tfm = [], []
        for k in plateau_idx:
            tfs.append(mesh_entropy.entropy_terms(*terms("spam", "long", k, h=h)))
            tfm.append(mesh_entropy.entropy_terms(*terms("md", "long", k, h=h)))
        rows.append(row(h, t0s, mesh_entropy.mean_terms(tfs)))
        fm = mesh_entropy.mean_terms(tfm)
        md_own_by_h.append({"field_h": h, "dS": mesh_entropy.delta_s(t0m, fm) if math.isfinite(fm["S"]) else None,
                            "cold_nodes_per_frame": fm["cold_nodes"]})
    mesh_rows = []
    last = plateau_idx[-1]
    for grid in (FIELD_GRID_SENSITIVITY[0], FIELD_GRID, FIELD_GRID_SENSITIVITY[1]):
        a0 = mesh_entropy.entropy_terms(*terms("spam", "early", 0, grid=grid))
        aF = mesh_entropy.entropy_terms(*terms("spam", "long", last, grid=grid))
        mesh_rows.append({"grid": list(grid), "spacing": [BX / grid[0], BY / grid[1]],
                          "dS_last_frame": mesh_entropy.delta_s(a0, aF), "N_from_fields": aF["N"]})

    # SPAM's own particles are isentropic: e_i / rho_i = 1/2 exactly (P = rho^2/2, e = P/rho)
    isentropic = max(float(np.max(np.abs(c["specific_energy"] / c["density"] - 0.5)))
                     for key in (("spam", "early"), ("spam", "long")) for _t, c in runs[key]["frames"])
    early_iso = [d for t, d in zip(series["t"], series["dS_spam"]) if 0 < t <= 10.0 + 1e-9]
    return {
        "definition": "kT_R/m = <e>_R + (<v^2>_R - |<v>_R|^2)/2 (2D: 2kT/m = <v^2> - <v>^2), <f>_R = sum_J f_J m_J w(R - x_J)/rho_R "
                      "from `isomorph fields` (rho, vx, vy, e; <v^2>/2 from a copy of the frame whose specific_energy column "
                      "holds |v|^2/2); S/k = sum over mesh nodes of dA n_R ln(kT_R/n_R), n_R = rho_R/m, empty nodes 0; "
                      "Delta S/Nk = (S(t) - S(0))/N",
        "reading": "P = rho^2/2 is the isentrope of the 2D monatomic ideal gas (gamma = 2): each particle is a parcel "
                   "with internal kT/m = P/rho = e; the mesh adds the velocity spread it cannot resolve as flow",
        "field_h": FIELD_H, "grid": list(FIELD_GRID), "cell_area": BX * BY / (FIELD_GRID[0] * FIELD_GRID[1]),
        "ln4": math.log(4.0),
        "series": series,
        "plateau": {"window": [long_t[plateau_idx[0]], long_t[plateau_idx[-1]]], "frames": len(plateau_idx),
                    "dS_spam": float(np.mean(dS_frames)), "dS_spam_std": float(np.std(dS_frames)),
                    "dS_md_with_self_term": mesh_entropy.delta_s(s0["md_self"], pl["md_self"]),
                    "T_bar_0": s0["spam"]["T_bar"], "T_bar_F": pl["spam"]["T_bar"],
                    "energy_per_particle": s0["spam"]["E_internal"] / n_particles,
                    "K_flow_over_K_final": pl["spam"]["K_flow"] / pl["spam"]["K"]},
        "overshoot_max_dS": float(max(series["dS_spam"])),
        "overshoot_time": float(series["t"][int(np.argmax(series["dS_spam"]))]),
        "early_max_abs_dS_t_le_10": float(max(abs(d) for d in early_iso)) if early_iso else None,
        "budget_by_field_h": rows,
        "md_own_e_by_field_h": md_own_by_h,
        "mesh": mesh_rows,
        "twins": {"frames": len(series_frames), "rho_v_fields_identical": fields_identical,
                  "e_spam_minus_e_md_minus_self_term_max_abs": e_offset_err},
        "spam_particles_isentropic_max_abs_e_over_rho_minus_half": isentropic,
    }


def plot(early_md, early_sp, long_md, long_sp, thm, ths, fr, hd, prof, res, BX, BY, path: Path, quick: bool):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(16, 8.6))
    gs = fig.add_gridspec(2, 4, height_ratios=[1.0, 1.0])
    snaps = []
    for ts in SNAP_TIMES:
        k = int(np.argmin([abs(t - ts) for t, _ in early_md]))
        snaps.append((early_md[k], early_sp[k]))
    snaps.append((long_md[-1], long_sp[-1]))
    for i, ((tm, cm), (_ts, cs)) in enumerate(snaps):
        ax = fig.add_subplot(gs[0, i])
        sc = ax.scatter(np.mod(cs["pos"][:, 0], BX), np.mod(cs["pos"][:, 1], BY), c=cs["density"], s=5,
                        cmap="viridis", vmin=0.0, vmax=1.05, lw=0)
        ax.plot(np.mod(cm["pos"][:, 0], BX), np.mod(cm["pos"][:, 1], BY), "k.", ms=0.8)
        ax.set_xlim(0, BX); ax.set_ylim(0, BY); ax.set_aspect("equal")
        ax.set_title(f"t = {tm:g}", fontsize=10)
        ax.set_xticks([]); ax.set_yticks([])
    cb = fig.colorbar(sc, cax=fig.add_axes([0.972, 0.56, 0.007, 0.33]))
    cb.set_label("SPAM density", fontsize=9)
    fig.axes[0].set_ylabel("MD (black dots) on SPAM (colour)", fontsize=9)

    ax = fig.add_subplot(gs[1, 0])
    m = thm["time"] > 0
    ax.semilogx(thm["time"][m], thm["temperature"][m], "-", color="tab:blue", lw=2.2, label="MD  KE/N")
    ax.semilogx(ths["time"][m], ths["temperature"][m], "--", color="tab:orange", lw=1.2, label="SPAM  KE/N")
    T = res["temperature"]
    ax.axhline(T["kT_mean_field"], color="k", ls="--", lw=1, label=r"mean field $3m\rho_0/8$")
    ax.axhline(T["kT_mean_field_from_initial_lattice"], color="tab:red", ls=":", lw=1.4,
               label=r"$\Phi_0/N - \rho_0/8$ (run's $\Phi_0$)")
    ax.axhline(T["kT_plateau"], color="tab:blue", ls="-", lw=0.6, alpha=0.6)
    ax.set_xlabel("t"); ax.set_ylabel("kT = KE / N")
    ax.set_ylim(0, 0.42); ax.grid(alpha=0.3); ax.legend(fontsize=7.5, loc="upper left")
    ax.set_title("kinetic temperature", fontsize=10)

    ax = fig.add_subplot(gs[1, 1])
    t = fr["t"]
    c0 = math.sqrt(RHO0)
    tl = np.linspace(0, 12, 50)
    for k in range(4):
        ax.plot(t, fr["sides"][k], ".", ms=2.5, color="0.6", label="outermost particle, 4 edges (MD)" if k == 0 else None)
    ax.plot(t, fr["mean"], "-", color="tab:blue", lw=2, label="outermost particle, mean")
    ax.plot(tl, 2 * c0 * tl, "--", color="tab:blue", lw=1, label=r"Ritter front $2\sqrt{\rho_0}\,t$")
    cols = ["tab:green", "tab:olive", "tab:orange"]
    for j, lev in enumerate(LEVELS):
        ax.plot(t, hd[:, j], "-", color=cols[j], lw=1.6, label=rf"SPAM $\rho = {lev:g}\,\rho_{{bulk}}$")
        ax.plot(tl, c0 * (2 - 3 * math.sqrt(lev)) * tl, ":", color=cols[j], lw=1.2)
    ax.axvspan(*FRONT_FIT, color="tab:blue", alpha=0.06)
    ax.set_xlim(0, 12); ax.set_ylim(-13, 25)
    ax.set_xlabel("t"); ax.set_ylabel("distance beyond the block's edge (dotted: Ritter)")
    ax.grid(alpha=0.3); ax.legend(fontsize=7.5, loc="upper left")
    ax.set_title("early fronts (fit window shaded)", fontsize=10)

    ax = fig.add_subplot(gs[1, 2])
    ax.plot(prof["xi"], prof["rho"], ".", ms=2.5, color="tab:orange", label=f"SPAM particles, t = {prof['t']:g}")
    xi = np.linspace(-1.5, 2.5, 200)
    rit = np.where(xi < -1, 1.0, np.where(xi < 2, (2 - np.clip(xi, -1, 2)) ** 2 / 9, 0.0)) * RHO0
    ax.plot(xi, rit, "k-", lw=1.2, label=r"Ritter: $\rho_0(2-\xi)^2/9$")
    ax.set_xlim(-1.5, 2.5); ax.set_ylim(0, 1.1)
    ax.set_xlabel(r"$\xi = (|x| - L/2)/(c_0 t)$, central strips"); ax.set_ylabel("density")
    ax.grid(alpha=0.3); ax.legend(fontsize=7.5)
    ax.set_title("rarefaction profile", fontsize=10)

    ax = fig.add_subplot(gs[1, 3])
    for th, lab, st in ((thm, "MD", "-"), (ths, "SPAM", "--")):
        ax.plot(th["time"], (th["total"] - th["total"][0]) / abs(th["total"][0]), st, lw=1.2, label=lab)
    off = (ths["total"] - thm["total"]) / res["twins"]["energy_offset_expected"] - 1
    ax.plot(thm["time"], off, ":", color="k", lw=1, label=r"$(E_S-E_M)/(N m^2 w(0)/2) - 1$")
    ax.set_xlabel("t"); ax.set_ylabel("relative energy error")
    ax.grid(alpha=0.3); ax.legend(fontsize=7.5)
    ax.set_title("energy", fontsize=10)

    tw = res["twins"]
    fig.suptitle(f"Free expansion of the 2D Lucy fluid (h = 3, N = {res['parameters']['N']}, rho0 = 1, kT0 = 0) "
                 f"from one quarter of a periodic box: SPAM (P = rho^2/2) and MD (phi = w) twins, "
                 f"{tw['frames_identical']}/{tw['frames_compared']} frames bitwise identical"
                 + ("  [--quick]" if quick else ""), fontsize=10.5)
    fig.subplots_adjust(left=0.04, right=0.96, top=0.93, bottom=0.07, wspace=0.28, hspace=0.22)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help=f"long run to t = {QUICK_STEPS * DT:g} instead of {FULL_STEPS * DT:g}")
    ap.add_argument("--out-dir", type=Path, default=HERE, help="where results.json and the PNG go")
    ap.add_argument("--work", type=Path, default=None, help="where the runs write (default OUT_DIR/runs[-quick])")
    ap.add_argument("--threads", type=int, default=2, help="worker threads (the results are the same bits for any count)")
    args = ap.parse_args()
    t_start = time.time()
    isomorph.set_threads(args.threads)
    steps = QUICK_STEPS if args.quick else FULL_STEPS
    every = steps // LONG_FRAMES
    work = args.work or (args.out_dir / ("runs-quick" if args.quick else "runs"))
    work.mkdir(parents=True, exist_ok=True)
    args.out_dir.mkdir(parents=True, exist_ok=True)
    BX, BY = box_lengths()

    secs = {}
    summ = {}
    for eng in ("md", "spam"):
        for kind, st, ev in (("early", EARLY_STEPS, EARLY_EVERY), ("long", steps, every)):
            summ[(eng, kind)], secs[f"{eng}_{kind}"] = run(eng, st, ev, work / f"{eng}-{kind}")
    cmp, secs["compare"] = timed(isomorph.compare, "lucy", scene=SCENE, set={"steps": steps, "dt": DT})

    early_md = frames(work / "md-early" / "trajectory.xyz")
    early_sp = frames(work / "spam-early" / "trajectory.xyz")
    long_md = frames(work / "md-long" / "trajectory.xyz")
    long_sp = frames(work / "spam-long" / "trajectory.xyz")
    N = len(early_md[0][1]["pos"])
    thm, ths = thermo(summ[("md", "long")]), thermo(summ[("spam", "long")])

    # (3) twins
    tw_e, tw_l = twins(early_md, early_sp), twins(long_md, long_sp)
    offset_expected = N * MASS ** 2 * W0 / 2
    offset = ths["total"] - thm["total"]
    twins_res = {
        "early_run": tw_e, "long_run": tw_l,
        "frames_compared": tw_e["frames"] + tw_l["frames"],
        "frames_identical": tw_e["identical"] + tw_l["identical"],
        "all_identical": tw_e["identical"] == tw_e["frames"] and tw_l["identical"] == tw_l["frames"],
        "thermo_temperature_identical": bool(np.array_equal(thm["temperature"], ths["temperature"])),
        "energy_offset_expected": offset_expected,
        "energy_offset_mean": float(offset.mean()),
        "energy_offset_max_relative_error": float(np.max(np.abs(offset / offset_expected - 1))),
        "isomorph_compare": {k: cmp[k] for k in ("steps", "identical_steps", "first_difference_step",
                                                 "force_max_relative_difference_t0", "max_position_difference",
                                                 "max_velocity_difference", "energy_offset", "energy_offset_expected",
                                                 "energy_offset_relative_error", "md_relative_energy_drift",
                                                 "spam_relative_energy_drift") if k in cmp},
    }

    # (1) temperature and the energy budget
    t, kT, pe = thm["time"], thm["temperature"], thm["potential"] / N
    late = t >= 0.5 * t[-1]
    kT_pl = float(kT[late].mean())
    pe0, peF = float(pe[0]), float(pe[late].mean())
    rho_lat = float(np.median(early_sp[0][1]["density"]))   # bulk SPAM density of the lattice (self term included)
    e_per = float(thm["total"][0] / N)
    k90 = int(np.argmax(kT >= 0.9 * kT_pl))
    temp = {
        "kT_mean_field": 3 * MASS * RHO0 / 8,
        "kT_plateau": kT_pl,
        "kT_plateau_std": float(kT[late].std()),
        "plateau_window": [float(t[late][0]), float(t[-1])],
        "kT_plateau_over_mean_field": kT_pl / (3 * MASS * RHO0 / 8),
        "time_to_90_percent_of_plateau": float(t[k90]),
        "kT_at": {str(x): float(np.interp(x, t, kT)) for x in (5, 10, 20, 50, 100, 150, 300, 1000) if x <= t[-1]},
        "energy_per_particle": e_per,
        "potential_per_particle_initial": pe0,
        "potential_per_particle_initial_bulk_lattice": MASS * (rho_lat - MASS * W0) / 2,
        "potential_per_particle_final": peF,
        "potential_per_particle_final_mean_field": MASS * RHO0 / 8,
        "kT_mean_field_from_initial_lattice": pe0 - MASS * RHO0 / 8,
        "budget": {
            "mean_field_3rho0_over_8": 3 * MASS * RHO0 / 8,
            "minus_self_term_w0_over_2 (lattice neighbours sum to rho_lattice - w(0), not rho0)": -MASS ** 2 * W0 / 2,
            "plus_lattice_sum_excess (rho_lattice - rho0)/2": MASS * (rho_lat - RHO0) / 2,
            "minus_surface_deficit of the initial block": pe0 - MASS * (rho_lat - MASS * W0) / 2,
            "plus_final_correlation_hole rho0/8 - Phi_F/N": MASS * RHO0 / 8 - peF,
            "sum": 3 * MASS * RHO0 / 8 - MASS ** 2 * W0 / 2 + MASS * (rho_lat - RHO0) / 2
                   + (pe0 - MASS * (rho_lat - MASS * W0) / 2) + (MASS * RHO0 / 8 - peF),
            "equals E/N - Phi_F/N": e_per - peF,
        },
        "rho_lattice_spam": rho_lat,
        "w0": W0,
        "final_state_md": final_state(long_md[-1][1], BX, BY),
    }

    # (2) fronts
    fr = fronts(early_md, BX, BY)
    hd = level_fronts(early_sp, BX, BY, rho_lat) - (BX + BY) / 8   # from the block's edge
    front_slope = fit_slope(fr["t"], fr["mean"], *FRONT_FIT)
    level_speeds = [fit_slope(fr["t"], hd[:, j], *FRONT_FIT) for j in range(len(LEVELS))]
    level_ritter = [math.sqrt(RHO0) * (2 - 3 * math.sqrt(lev)) for lev in LEVELS]
    kprof = int(np.argmin(np.abs(fr["t"] - PROFILE_T)))
    tp, cp = early_sp[kprof]
    u, v = centred(cp["pos"], BX, BY)
    sx, sy = np.abs(v) < BY / 8, np.abs(u) < BX / 8
    xi = np.concatenate([(np.abs(u[sx]) - BX / 4) / (math.sqrt(RHO0) * tp), (np.abs(v[sy]) - BY / 4) / (math.sqrt(RHO0) * tp)])
    rho_p = np.concatenate([cp["density"][sx], cp["density"][sy]])
    ritter = np.where(xi < -1, 1.0, np.where(xi < 2, (2 - np.clip(xi, -1, 2)) ** 2 / 9, 0.0)) * RHO0
    inner = (xi > -1.2) & (xi < 1.0)
    front = {
        "definition": "outermost MD particle of the central strip (|transverse| < L/4) on each of the 4 sides, distance beyond the block's edge, averaged",
        "c0": math.sqrt(RHO0),
        "ritter_front_speed": 2 * math.sqrt(RHO0),
        "fit_window": list(FRONT_FIT),
        "front_speed": front_slope,
        "front_speed_over_ritter": front_slope / (2 * math.sqrt(RHO0)),
        "tip_speed_estimate_lone_particle": 2 * (math.sqrt(RHO0) - math.sqrt(MASS * W0)),
        "tip_speed_estimate_note": "Ritter's fluid speed u = 2 (c0 - c) where the density has fallen to that of a lone particle, m w(0): "
                                   "below it the particles no longer resolve the fan and coast",
        "front_speed_per_side (right, left, top, bottom)": [fit_slope(fr["t"], d, *FRONT_FIT) for d in fr["sides"]],
        "front_beyond_edge_at": {str(x): float(np.interp(x, fr["t"], fr["mean"])) for x in (2.0, 4.0, 6.0, 8.0, 10.0)},
        "front_ritter_at": {str(x): 2 * math.sqrt(RHO0) * x for x in (2.0, 4.0, 6.0, 8.0, 10.0)},
        "t": fr["t"].tolist(), "front_beyond_edge": fr["mean"].tolist(),
        "levels_definition": "distance beyond the block's edge at which the strip-averaged SPAM density (central strips, "
                             "x and y averaged) first falls below level x bulk; speed = slope over the fit window",
        "levels": list(LEVELS),
        "level_speeds": level_speeds,
        "level_speeds_ritter": level_ritter,
        "level_speed_errors": [a - b for a, b in zip(level_speeds, level_ritter)],
        "head_speed": -level_speeds[0],
        "head_speed_ritter": -level_ritter[0],
        "head_speed_over_c0": -level_speeds[0] / math.sqrt(RHO0),
        "level_positions": [[None if not np.isfinite(x) else float(x) for x in row] for row in hd],
        "profile_time": tp,
        "profile_rms_vs_ritter_inner": float(np.sqrt(np.mean((rho_p[inner] - ritter[inner]) ** 2))),
        "profile_inner_range_xi": [-1.2, 1.0],
    }

    # (4) conservation
    cons = {
        "md_relative_energy_drift_max": float(np.max(np.abs(thm["total"] - thm["total"][0])) / abs(thm["total"][0])),
        "spam_relative_energy_drift_max": float(np.max(np.abs(ths["total"] - ths["total"][0])) / abs(ths["total"][0])),
        "md_relative_energy_drift_end": float((thm["total"][-1] - thm["total"][0]) / abs(thm["total"][0])),
        "momentum_max_abs_component_md": max(momentum(early_md), momentum(long_md)),
        "momentum_max_abs_component_spam": max(momentum(early_sp), momentum(long_sp)),
        "particles": N,
    }

    # (5) entropy from the mesh fields of both twins
    t_ent = time.time()
    runs_ent = {}
    for eng, fa, fb in (("md", early_md, long_md), ("spam", early_sp, long_sp)):
        for kind, fr_ in (("early", fa), ("long", fb)):
            runs_ent[(eng, kind)] = {"path": work / f"{eng}-{kind}" / "trajectory.xyz", "frames": fr_,
                                     "times": [t for t, _ in fr_], "n": N}
    ent = entropy_section(work, runs_ent, BX, BY, args.quick)
    secs["entropy"] = time.time() - t_ent

    res = {
        "citation": "Hoover & Hoover, SPAM talk (2010), /work/shared/reference/seed-hoover-2010-spam-talk.txt: Lucy fluid P = rho^2/2, "
                    "free expansion V0 -> 4 V0, trajectory isomorphism with Lucy-potential MD; Hoover & Posch, J. Stat. Phys. 100 (2000) "
                    "(not read); checks from THEORY.md 5 and 13",
        "quick": args.quick,
        "parameters": {"N": N, "rho0": RHO0, "m": MASS, "h": H, "dt": DT, "integrator": "velocity-verlet",
                       "kT0": 0.0, "lattice": "triangular 40 x 40", "box": [BX, BY], "V_final_over_V0": BX * BY / N * RHO0,
                       "long_steps": steps, "t_end": steps * DT, "early_steps": EARLY_STEPS, "early_every": EARLY_EVERY,
                       "long_every": every, "thermo_every": THERMO_EVERY},
        "temperature": temp,
        "front": front,
        "twins": twins_res,
        "conservation": cons,
        "entropy": ent,
        "seconds": {k: round(v, 2) for k, v in secs.items()},
    }
    res["seconds"]["total"] = round(time.time() - t_start, 1)
    prof = {"t": tp, "xi": xi, "rho": rho_p}
    name = "free_expansion_quick.png" if args.quick else "free_expansion.png"
    plot(early_md, early_sp, long_md, long_sp, thm, ths, fr, hd, prof, res, BX, BY, args.out_dir / name, args.quick)
    ent_name = "free_expansion_entropy_quick.png" if args.quick else "free_expansion_entropy.png"
    mesh_entropy.plot(ent, args.out_dir / ent_name, args.quick)
    res["seconds"]["total"] = round(time.time() - t_start, 1)
    res_name = "results_quick.json" if args.quick else "results.json"
    (args.out_dir / res_name).write_text(json.dumps(res, indent=1))
    print(f"kT plateau {kT_pl:.4f} (mean field 3/8 = 0.375, ratio {kT_pl / 0.375:.3f}; Phi0/N - rho0/8 = {pe0 - RHO0 / 8:.4f}); "
          f"Phi_F/N = {peF:.4f} vs rho0/8 = 0.125")
    print(f"front speed {front_slope:.3f} (Ritter 2); level speeds {np.round(level_speeds, 3).tolist()} "
          f"(Ritter {np.round(level_ritter, 3).tolist()}); twins {twins_res['frames_identical']}/"
          f"{twins_res['frames_compared']} frames identical, compare: {cmp.get('identical_steps')}/{cmp.get('steps')} steps")
    print(f"energy drift MD {cons['md_relative_energy_drift_max']:.2e}, SPAM {cons['spam_relative_energy_drift_max']:.2e}; "
          f"momentum {cons['momentum_max_abs_component_md']:.2e}; {res['seconds']['total']} s")
    pl = ent["plateau"]
    print(f"entropy: Delta S/Nk = {pl['dS_spam']:.4f} +- {pl['dS_spam_std']:.4f} (ln 4 = {math.log(4):.4f}) at h_f = {FIELD_H:g}; "
          + ", ".join(f"h_f = {r['field_h']:g}: {r['budget']['sum']:.4f}" for r in ent["budget_by_field_h"]))
    print(f"wrote {args.out_dir / res_name}, {args.out_dir / name} and {args.out_dir / ent_name}")


if __name__ == "__main__":
    main()
