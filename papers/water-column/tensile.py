"""Tensile regions of the collapsing column (talk slide 4.3: where P < 0), from the smooth-particle
fields on a mesh; used by reproduce.py, explained in README.md.

The pressure is the liquid's own, P_i = rho_i^3 - rho_i^2 (cubic EOS, rho0 = 1) at each particle's
SPAM density, the pressure of its motion equation. `isomorph fields` averages the specific-energy
column, so the mesh pressure <P>_R = sum_J P_J m_J w(R - x_J) / rho_R is that command on a copy of
the frame whose specific_energy column holds P_i. The liquid is the mesh nodes with
rho_R >= RHO_LIQUID (a node on a flat free surface of the settled liquid has rho_R ~ 0.5); its
interior is the liquid nodes whose whole disc of radius h is liquid (the liquid eroded by h), so
that the free-surface layer and the tension inside the liquid are counted apart.
"""
from __future__ import annotations

from pathlib import Path

import isomorph
import numpy as np

RHO_LIQUID = 0.5


def frame_times(path: Path) -> list:
    """The Time= of every frame of an extended-XYZ file, without parsing the particles."""
    times = []
    with open(path) as f:
        while True:
            line = f.readline()
            if not line:
                return times
            n = int(line)
            times.append(float(f.readline().split("Time=")[1].split()[0]))
            for _ in range(n):
                f.readline()


def pressure_copy(src: Path, dst: Path, keep: list) -> None:
    """Copy the frames `keep` (indices, in file order) of `src` into `dst`, with specific_energy
    replaced by P_i = rho_i^3 - rho_i^2."""
    keep = set(keep)
    with open(src) as f, open(dst, "w") as g:
        k = 0
        while True:
            line = f.readline()
            if not line:
                break
            n = int(line)
            hdr = f.readline()
            rows = [f.readline() for _ in range(n)]
            if k in keep:
                props = hdr.split("Properties=")[1].split()[0].split(":")
                at, col = 0, {}
                for name, _kind, width in zip(props[0::3], props[1::3], props[2::3]):
                    col[name] = at
                    at += int(width)
                g.write(line)
                g.write(hdr)
                for row in rows:
                    tok = row.split()
                    rho = float(tok[col["density"]])
                    tok[col["specific_energy"]] = repr(rho * rho * rho - rho * rho)
                    g.write(" ".join(tok) + "\n")
            k += 1


def mesh_pressure(path: Path, frame: int, h: float) -> dict:
    """The mesh fields of one frame of a pressure copy (`isomorph.fields`, what `isomorph fields`
    writes): node arrays (ny, nx) of x, y, rho, P."""
    f = isomorph.fields(path, frame=frame, h=h, field="e")
    x, y = np.meshgrid(*f["coordinates"])
    return {"x": x, "y": y, "rho": np.asarray(f["rho"], dtype=float), "P": np.asarray(f["e"], dtype=float)}


def interior(liquid: np.ndarray, radius_nodes: float) -> np.ndarray:
    """Liquid nodes whose disc of `radius_nodes` (in node spacings) is all liquid."""
    r = int(np.floor(radius_nodes))
    ny, nx = liquid.shape
    padded = np.zeros((ny + 2 * r, nx + 2 * r), bool)
    padded[r:r + ny, r:r + nx] = liquid
    out = liquid.copy()
    for di in range(-r, r + 1):
        for dj in range(-r, r + 1):
            if di * di + dj * dj <= radius_nodes * radius_nodes:
                out &= padded[r + di:r + di + ny, r + dj:r + dj + nx]
    return out


def measures(f: dict, h: float) -> dict:
    liquid = f["rho"] >= RHO_LIQUID
    spacing = float(np.mean(np.diff(f["x"][0]))) if f["x"].shape[1] > 1 else 1.0
    inner = interior(liquid, h / spacing)
    P = f["P"]
    return {
        "liquid_nodes": int(liquid.sum()),
        "tensile_fraction": float(np.mean(P[liquid] < 0)) if liquid.any() else None,
        "interior_nodes": int(inner.sum()),
        "interior_tensile_fraction": float(np.mean(P[inner] < 0)) if inner.any() else None,
        "min_P": float(P[liquid].min()) if liquid.any() else None,
        "max_P": float(P[liquid].max()) if liquid.any() else None,
        "min_P_interior": float(P[inner].min()) if inner.any() else None,
    }


def plot_maps(maps: dict, series: dict, path: Path, title: str) -> None:
    """maps: {variant: [(T, fields, a), ...]}; series: {label: (T list, fraction list, interior list)}."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import TwoSlopeNorm

    variants = list(maps)
    nmap = max(len(v) for v in maps.values())
    fig = plt.figure(figsize=(3.0 * nmap + 4.2, 2.9 * len(variants) + 0.7))
    gs = fig.add_gridspec(len(variants), nmap + 3, width_ratios=[1.0] * nmap + [0.05, 0.3, 1.15], wspace=0.28, hspace=0.42,
                          left=0.04, right=0.985, top=0.88, bottom=0.1)
    liquid_P = np.concatenate([f["P"][f["rho"] >= RHO_LIQUID] for v in maps.values() for _T, f, _a in v])
    pmax = float(np.percentile(np.abs(liquid_P), 98))
    norm = TwoSlopeNorm(vmin=-pmax, vcenter=0.0, vmax=pmax)
    im = None
    for i, var in enumerate(variants):
        for j, (T, f, a) in enumerate(maps[var]):
            ax = fig.add_subplot(gs[i, j])
            P = np.where(f["rho"] >= RHO_LIQUID, f["P"], np.nan)
            dx = f["x"][0, 1] - f["x"][0, 0]
            dy = f["y"][1, 0] - f["y"][0, 0]
            x0, x1 = f["x"][0, 0] - 0.5 * dx, f["x"][0, -1] + 0.5 * dx
            y0, y1 = f["y"][0, 0] - 0.5 * dy, f["y"][-1, 0] + 0.5 * dy
            centre = 0.5 * (x0 + x1)
            im = ax.imshow(P, origin="lower", cmap="RdBu_r", norm=norm, interpolation="nearest",
                           extent=((x0 - centre) / a, (x1 - centre) / a, y0 / a, y1 / a))
            ax.contour((f["x"] - centre) / a, f["y"] / a, np.nan_to_num(P, nan=1.0), levels=[0.0], colors="k",
                       linewidths=0.35)
            liquid_x = (f["x"][f["rho"] >= RHO_LIQUID] - centre) / a
            half = max(1.5, float(np.abs(liquid_x).max()) + 0.3) if liquid_x.size else 1.5
            ax.set_xlim(-half, half)
            ax.set_ylim(0, 2.2)
            ax.set_aspect("auto")
            ax.set_title(f"{var}: T = {round(T, 1) + 0.0:.1f}", fontsize=9)
            if j == 0:
                ax.set_ylabel("y / a", fontsize=8)
            ax.set_xlabel("(x - centre) / a", fontsize=8)
            ax.tick_params(labelsize=7)
        ax = fig.add_subplot(gs[i, -1])
        for label, (T, frac, inner) in series.items():
            if not label.startswith(var + " "):
                continue
            ln, = ax.plot(T, frac, "-", lw=1.4, label=label[len(var) + 1:] + ": liquid")
            ax.plot(T, [np.nan if v is None else v for v in inner], ":", color=ln.get_color(), lw=1.4,
                    label=label[len(var) + 1:] + ": interior (eroded by h)")
        ax.set_ylim(0, 1)
        ax.set_xlabel("T", fontsize=8)
        ax.set_ylabel("fraction with P < 0", fontsize=8)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6.5, loc="upper left")
        ax.tick_params(labelsize=7)
        ax.set_title(f"{var}: tensile fraction of the liquid", fontsize=9)
    cax = fig.add_subplot(gs[:, nmap])
    cb = fig.colorbar(im, cax=cax, extend="both")
    cb.set_label("<P> (blue: tension P < 0; red: compression)", fontsize=8)
    cb.ax.tick_params(labelsize=7)
    fig.suptitle(title, fontsize=10)
    fig.savefig(path, dpi=100)
    plt.close(fig)
