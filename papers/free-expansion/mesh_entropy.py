"""The entropy of the free expansion from the smooth-particle fields on a mesh (talk 3.1:
"Calculate field values on a mesh: <rho>, <u>, <e>. Entropy increases! 2kT/m = <v^2> - <v>^2,
S/Nk = ln(VT), Delta S/k = ln 4"); used by reproduce.py, explained in README.md.

The reading. P = rho^2/2 is the isentrope of the 2D monatomic ideal gas (gamma = 2, c_v = k per
particle, P = rho kT/m): every smooth particle is a parcel of that gas with the internal
temperature kT/m = P/rho = e (SPAM's specific energy, rho/2). On a mesh the local temperature is
that internal part plus the velocity spread the mesh cannot resolve as flow,

    kT_R/m = <e>_R + (<v^2>_R - |<v>_R|^2) / 2        (2D: 2 kT/m = <v^2> - <v>^2)

with <f>_R = sum_J f_J m_J w(R - x_J) / rho_R the smooth-particle average at node R (core
fields module, `isomorph fields`, `isomorph.fields` from Python), and the ideal-gas entropy S/Nk = ln(V T) + const summed over
the mesh cells:

    S/k = sum_R dA n_R ln(kT_R / n_R)                 (n_R = rho_R / m; empty nodes add 0)

`isomorph fields` averages the specific-energy column, so <v^2>/2 is the same command on a copy
of the frame whose specific_energy column holds |v|^2/2 (the only change to the file).

The budget. With T_bar = sum dA n T / N (the n-weighted mean) and <.> the n-weighted mean over
the mesh, S/Nk = ln T_bar + J_T - <ln n>, J_T = <ln T> - ln T_bar <= 0, so exactly

    Delta S/Nk = ln 4 + ln(T_bar_F / T_bar_0) + (J_T,F - J_T,0) - (J_n,F - J_n,0) + ln(N_0 / N_F)

with J_n = <ln n> - ln(N/V) (V = V_F or V_0), N the mesh sum of n dA of each frame (which
differs from the particle number by the quadrature, ~1e-5 at node spacing 1: the identity carries
that as a last term ln(N_0/N_F)). Energy conservation gives the first term:
sum dA n T = E - K_flow, K_flow = sum dA rho |<v>|^2/2 (the kinetic energy the fields call flow),
and K_flow = 0 at rest, so T_bar_F / T_bar_0 = 1 - K_flow,F / E.
"""
from __future__ import annotations

import math
from pathlib import Path

import isomorph
import numpy as np

# Lucy's kernel in 2D: integral of w^2 over the plane = 55 / (21 pi h^2) (integral of
# x (1+3x)^2 (1-x)^6 over [0, 1] is 11/210), so a Poisson gas of number density n has
# 1/N_eff = sum w^2 / (sum w)^2 = 55 / (21 pi h^2 n) at a node.
W2_INTEGRAL_H2 = 55.0 / (21.0 * math.pi)


def lucy_w0(h: float) -> float:
    return 5.0 / (math.pi * h * h)


def velocity_square_copy(src: Path, dst: Path) -> None:
    """Copy an extended-XYZ trajectory with its specific_energy column replaced by |v|^2/2
    (velocities from `velo`, or `vel` in files before the OVITO names), so that
    `isomorph fields` averages v^2/2 where it averages e."""
    out = []
    with open(src) as f:
        lines = f.read().splitlines()
    i = 0
    while i < len(lines):
        n = int(lines[i])
        hdr = lines[i + 1]
        props = hdr.split("Properties=")[1].split()[0].split(":")
        at, col = 0, {}
        for name, _kind, width in zip(props[0::3], props[1::3], props[2::3]):
            col[name] = at
            at += int(width)
        v0 = col["velo"] if "velo" in col else col["vel"]
        e0 = col["specific_energy"]
        out += [lines[i], hdr]
        for line in lines[i + 2:i + 2 + n]:
            tok = line.split()
            vx, vy, vz = float(tok[v0]), float(tok[v0 + 1]), float(tok[v0 + 2])
            tok[e0] = repr(0.5 * (vx * vx + vy * vy + vz * vz))
            out.append(" ".join(tok))
        i += n + 2
    dst.write_text("\n".join(out) + "\n")


def mesh_fields(traj: Path, frame: int, grid: tuple, h: float) -> dict:
    """The mesh fields of one frame (`isomorph.fields`, what `isomorph fields` writes): node
    arrays rho, vx, vy, e, x fastest (NaN where rho = 0)."""
    f = isomorph.fields(traj, frame=frame, grid=list(grid), h=h)
    return {k: np.asarray(f[k], dtype=float).ravel() for k in ("rho", "vx", "vy", "e")}


def entropy_terms(fe: dict, fv: dict, cell_area: float, e_shift: float = 0.0) -> dict:
    """S and its parts from the fields of a frame (fe: the trajectory; fv: its |v|^2/2 copy).
    e_shift is added to <e> (the MD twin's e plus its self term m w(0)/2 is SPAM's e)."""
    if not np.array_equal(fe["rho"], fv["rho"]):
        raise SystemExit("the |v|^2/2 copy gave other densities than its trajectory")
    occupied = fe["rho"] > 0
    n = fe["rho"][occupied]
    e = fe["e"][occupied] + e_shift
    half_v2 = fv["e"][occupied]
    half_u2 = 0.5 * (fe["vx"][occupied] ** 2 + fe["vy"][occupied] ** 2)
    T = e + half_v2 - half_u2
    N = float(np.sum(cell_area * n))
    cold = int(np.sum(T <= 0.0))
    with np.errstate(divide="ignore"):
        lnT = np.log(T) if cold == 0 else np.where(T > 0, np.log(np.maximum(T, 1e-300)), -np.inf)
    return {
        "N": N,
        "S": float(np.sum(cell_area * n * (lnT - np.log(n)))),
        "T_bar": float(np.sum(cell_area * n * T) / N),
        "mean_lnT": float(np.sum(cell_area * n * lnT) / N),
        "mean_lnn": float(np.sum(cell_area * n * np.log(n)) / N),
        "K_flow": float(np.sum(cell_area * n * half_u2)),
        "K": float(np.sum(cell_area * n * half_v2)),
        "E_internal": float(np.sum(cell_area * n * e)),
        "cold_nodes": cold,
    }


def mean_terms(frames: list) -> dict:
    keys = [k for k, v in frames[0].items() if isinstance(v, (int, float))]
    return {k: float(np.mean([f[k] for f in frames])) for k in keys}


def delta_s(t0: dict, t: dict) -> float:
    """Delta S/Nk between two frames, each S per the particle number of its own fields (the mesh
    sum of n dA, N to 1e-5 at node spacing 1): S/N = <ln T> - <ln n> exactly, and written so it is
    linear in the terms, so that Delta S/Nk of the plateau's mean terms is the mean of the frames'."""
    return (t["mean_lnT"] - t["mean_lnn"]) - (t0["mean_lnT"] - t0["mean_lnn"])


def budget(t0: dict, tf: dict, v0: float, vf: float) -> dict:
    """The exact decomposition of Delta S/Nk (module docstring), from the initial frame's terms
    and the plateau's mean terms."""
    dS = delta_s(t0, tf)
    energy = math.log(tf["T_bar"] / t0["T_bar"])
    jt_f, jt_0 = tf["mean_lnT"] - math.log(tf["T_bar"]), t0["mean_lnT"] - math.log(t0["T_bar"])
    jn_f, jn_0 = tf["mean_lnn"] - math.log(tf["N"] / vf), t0["mean_lnn"] - math.log(t0["N"] / v0)
    parts = {
        "ln4": math.log(4.0),
        "energy_seen_as_flow ln(T_bar_F/T_bar_0)": energy,
        "final_temperature_nonuniformity J_T,F": jt_f,
        "final_density_nonuniformity -J_n,F": -jn_f,
        "initial_temperature_nonuniformity -J_T,0": -jt_0,
        "initial_edge_smear +J_n,0": jn_0,
        # the fields' particle numbers differ from N (and from each other) by the mesh quadrature
        "mesh_quadrature ln(N_0/N_F)": math.log(t0["N"] / tf["N"]),
    }
    parts["sum"] = float(sum(parts.values()))
    parts["equals Delta S/Nk"] = dS
    return parts


def predictions(h: float, n_final: float, kinetic_over_energy: float, perimeter: float, n_particles: int,
                n0: float) -> dict:
    """What a gas with no correlations predicts for the final-state terms, and a straight edge
    for the initial smear (README.md)."""
    inv_neff = W2_INTEGRAL_H2 / (h * h * n_final)
    # Density at signed distance u inside a straight edge, n0 F(u/h), F the cumulative of the
    # kernel projected on the normal; the edge adds  perimeter * h * integral n ln(n/n0) du / N.
    u = np.linspace(-1.0, 1.0, 801)
    y = np.linspace(-1.0, 1.0, 1601)
    r = np.sqrt(u[:, None] ** 2 + y[None, :] ** 2)
    x = np.minimum(r, 1.0)
    w = np.where(r < 1.0, 5.0 / math.pi * (1 + 3 * x) * (1 - x) ** 3, 0.0)
    projected = np.trapezoid(w, y, axis=1)
    F = np.concatenate([[0.0], np.cumsum(0.5 * (projected[1:] + projected[:-1]) * np.diff(u))])
    edge = float(np.trapezoid(np.where(F > 0, F * np.log(np.maximum(F, 1e-300)), 0.0), u))
    return {
        "inverse_N_eff_poisson": inv_neff,
        "inverse_N_eff_note": "sum w^2/(sum w)^2 at a node of a Poisson gas, = integral w^2 / n = 55/(21 pi h^2 n): "
                              "the fraction of the thermal kinetic energy the mesh average <v> carries as 'flow'",
        "energy_seen_as_flow_poisson": math.log(1.0 - kinetic_over_energy * inv_neff),
        "final_density_nonuniformity_poisson": -0.5 * inv_neff,
        "edge_integral_c1": edge,
        "initial_edge_smear_straight_edges": perimeter * h * n0 * edge / n_particles,
    }


def plot(ent: dict, path: Path, quick: bool) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(16, 4.8))
    ax = axes[0]
    s = ent["series"]
    t = np.array(s["t"])
    ln4 = math.log(4.0)
    ax.plot(t, s["dS_spam"], "o-", ms=3, color="tab:orange", lw=1.5, label=f"SPAM fields, h_f = {ent['field_h']:g}")
    ax.plot(t, s["dS_md_with_self_term"], "k.", ms=3, label="MD fields, e + m w(0)/2 (same)")
    md_own = np.array([np.nan if v is None else v for v in s["dS_md_own_e"]])
    ax.plot(t, md_own, "x", ms=4, color="tab:blue", label="MD fields, own e (no self term)")
    ax.axhline(ln4, color="k", ls="--", lw=1, label="ideal gas: ln 4")
    pl = ent["plateau"]
    ax.axhline(pl["dS_spam"], color="tab:orange", lw=0.6)
    ax.set_xscale("symlog", linthresh=20)
    ax.set_xlim(0, t.max() * 1.05)
    ax.set_ylim(-0.05, 1.6)
    ax.set_xlabel("t (linear below 20, log above)")
    ax.set_ylabel(r"$\Delta S / Nk$ from the mesh fields")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7.5, loc="upper left")
    ax.set_title("entropy: isentropic fan, then mixing", fontsize=10)

    ax = axes[1]
    rows = ent["budget_by_field_h"]
    labels = ["energy seen\nas flow", "final T\nnonuniform", "final n\nnonuniform", "initial T\nnonuniform",
              "initial edge\nsmear"]
    keys = ["energy_seen_as_flow ln(T_bar_F/T_bar_0)", "final_temperature_nonuniformity J_T,F",
            "final_density_nonuniformity -J_n,F", "initial_temperature_nonuniformity -J_T,0",
            "initial_edge_smear +J_n,0"]
    width = 0.8 / len(rows)
    for j, row in enumerate(rows):
        vals = [row["budget"][k] for k in keys]
        ax.bar(np.arange(len(keys)) + (j - (len(rows) - 1) / 2) * width, vals, width,
               label=f"h_f = {row['field_h']:g}: Delta S/Nk = {row['budget']['sum']:.3f}")
    ax.axhline(0, color="k", lw=0.8)
    ax.set_xticks(np.arange(len(keys)), labels, fontsize=8)
    ax.set_ylabel("contribution to Delta S/Nk - ln 4")
    ax.grid(alpha=0.3, axis="y")
    ax.legend(fontsize=7.5, loc="lower left")
    ax.set_title("budget of the gap to ln 4 (SPAM fields)", fontsize=10)

    ax = axes[2]
    hs = np.array([r["field_h"] for r in rows])
    ds = np.array([r["budget"]["sum"] for r in rows])
    fin = np.array([r["budget"]["energy_seen_as_flow ln(T_bar_F/T_bar_0)"] + r["budget"]["final_temperature_nonuniformity J_T,F"]
                    + r["budget"]["final_density_nonuniformity -J_n,F"] for r in rows])
    ini = np.array([r["budget"]["initial_edge_smear +J_n,0"] + r["budget"]["initial_temperature_nonuniformity -J_T,0"]
                    for r in rows])
    ax.plot(hs, ds, "o-", color="tab:orange", label=r"$\Delta S/Nk$ (plateau)")
    ax.plot(hs, ln4 + fin, "s--", color="tab:green", label="ln 4 + final-state terms (fall as 1/h_f^2)")
    ax.plot(hs, ln4 + ini, "^--", color="tab:purple", label="ln 4 + initial-state terms (grow as h_f)")
    pred = np.array([r["predictions"]["initial_edge_smear_straight_edges"] for r in rows])
    ax.plot(hs, ln4 + pred, ":", color="tab:purple", label="straight-edge estimate of the smear")
    ax.axhline(ln4, color="k", ls="--", lw=1)
    ax.set_xlabel("smoothing length of the fields h_f (the run's h = 3)")
    ax.set_ylabel(r"$\Delta S/Nk$")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7.5, loc="lower right")
    ax.set_title("dependence on the fields' h", fontsize=10)
    fig.suptitle("Free expansion V0 -> 4 V0: ideal-gas entropy S/Nk = ln(VT) of the mesh fields, "
                 "kT/m = <e> + (<v^2> - <v>^2)/2" + ("  [--quick]" if quick else ""), fontsize=10.5)
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    fig.savefig(path, dpi=100)
    plt.close(fig)
