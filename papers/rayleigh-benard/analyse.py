"""Measurements on SPAM Rayleigh-Benard trajectories (extended XYZ from `isomorph run`).

    python analyse.py growth RUN_DIR            # roll-mode amplitude against time, fitted growth rate
    python analyse.py rowmode RUN_DIR [--rows R] # lattice row mode and particle-scale velocity noise
    python analyse.py nusselt RUN_DIR [--from T] # Nusselt numbers of the late frames
    python analyse.py profile RUN_DIR            # horizontally averaged T, rho, heat flux of the last frame

RUN_DIR holds params.json (from rb_scene.py), initial.xyz and out/trajectory.xyz.
"""

from __future__ import annotations

import argparse
import json
import math
import os

import numpy as np
from scipy.spatial import cKDTree

C_P = 2.0  # gamma = 2, R = 1


def frames(path: str):
    """Yield (header dict, columns dict) for each frame of an extended-XYZ file."""
    with open(path) as f:
        while True:
            line = f.readline()
            if not line:
                return
            n = int(line)
            header = f.readline()
            props = header.split("Properties=")[1].split()[0].split(":")
            data = np.loadtxt([f.readline() for _ in range(n)], usecols=range(1, 1 + sum(map(int, props[5::3]))))
            cols, offset = {}, 0
            for name, _, count in zip(props[3::3], props[4::3], props[5::3]):
                cols[name] = data[:, offset : offset + int(count)].squeeze()
                offset += int(count)
            if "velo" in cols:
                cols["vel"] = cols["velo"]
            meta = {"time": float(header.split("Time=")[1].split()[0])}
            yield meta, cols


def load(run: str):
    with open(os.path.join(run, "params.json")) as f:
        params = json.load(f)
    return params, list(frames(os.path.join(run, "out", "trajectory.xyz")))


def roll_amplitude(cols, params) -> float:
    """Amplitude of v_y on the one-roll-pair shape cos(pi x/L + phase) sin(pi y/L), phase-free:
    sqrt(a_c^2 + a_s^2) with a = sum v_y phi / sum phi^2."""
    L, W = params["L"], params["width"]
    x, y = cols["pos"][:, 0], cols["pos"][:, 1]
    vy = cols["vel"][:, 1]
    s = np.sin(math.pi * y / L)
    out = []
    for phi in (np.cos(2 * math.pi * x / W) * s, np.sin(2 * math.pi * x / W) * s):
        out.append(float(vy @ phi / (phi @ phi)))
    return math.hypot(*out)


def growth(run: str, skip: float = 0.25) -> dict:
    """The roll amplitude against time and its exponential growth rate, fitted over the frames
    after the first `skip` of the run (the decaying modes of the initial perturbation gone)."""
    params, fr = load(run)
    t = np.array([m["time"] for m, _ in fr])
    a = np.array([roll_amplitude(c, params) for _, c in fr])
    use = t >= t[0] + skip * (t[-1] - t[0])
    rate = float(np.polyfit(t[use], np.log(a[use]), 1)[0])
    # The linear-theory rate in the same (SPAM) units: sqrt(T_m)/L scaled.
    import linear_stability as ls

    case = ls.CompressibleCase.from_spam(height=params["L"], t_bottom=params["T_bottom"], t_top=params["T_top"],
                                         g=params["g"], eta=params["eta"], kappa=params["kappa"])
    theory = ls.compressible_growth_rate(case, math.pi, 32).real / params["L"]
    return {"run": run, "Ra_over_Ra_c": params["Ra_over_Ra_c"], "operator": params["operator"],
            "n": params["n_particles"], "t": t.tolist(), "amplitude": a.tolist(), "growth_rate": rate,
            "growth_rate_theory": theory, "growth_rate_in_diffusion_units": rate * params["diffusion_time"],
            "theory_in_diffusion_units": theory * params["diffusion_time"]}


def smoothed_velocity(cols, params, h: float = 3.0) -> np.ndarray:
    """Lucy-kernel average of the velocity at each particle over its neighbours (periodic in x,
    no wall images), sum m v w / sum m w."""
    W = params["width"]
    pos = cols["pos"][:, :2].copy()
    pos[:, 0] %= W
    tree = cKDTree(pos, boxsize=[W, 1e9])
    pairs = tree.query_pairs(h, output_type="ndarray")
    d = pos[pairs[:, 0]] - pos[pairs[:, 1]]
    d[:, 0] -= W * np.round(d[:, 0] / W)
    q = np.linalg.norm(d, axis=1) / h
    w = (1 + 3 * q) * (1 - q) ** 3
    v = cols["vel"][:, :2]
    num = v.copy()  # self term, w(0) = 1 in these units
    den = np.ones(len(v))
    for a, b in ((0, 1), (1, 0)):
        np.add.at(num, pairs[:, a], w[:, None] * v[pairs[:, b]])
        np.add.at(den, pairs[:, a], w)
    return num / den[:, None]


def rowmode(run: str, rows: int | None = None) -> dict:
    """For each frame: rms velocity, the particle-scale part of it (velocity minus its kernel
    average), the lattice row mode sum (-1)^row v/N of the starting lattice (rows in file order),
    and the rms displacement from the start."""
    params, fr = load(run)
    rows = rows or params["rows"]
    n = params["n_particles"]
    row = np.repeat(np.arange(rows), n // rows)
    sign = (-1.0) ** row
    x0 = fr[0][1]["pos"][:, :2]
    out = []
    for meta, c in fr:
        v = c["vel"][:, :2]
        fine = v - smoothed_velocity(c, params)
        d = c["pos"][:, :2] - x0
        d[:, 0] -= params["width"] * np.round(d[:, 0] / params["width"])
        out.append({
            "t": meta["time"],
            "v_rms": float(np.sqrt((v**2).sum(1).mean())),
            "v_fine_rms": float(np.sqrt((fine**2).sum(1).mean())),
            "row_mode_vx": float(sign @ v[:, 0] / n),
            "row_mode_vy": float(sign @ v[:, 1] / n),
            "roll_amplitude": roll_amplitude(c, params),
            "displacement_rms": float(np.sqrt((d**2).sum(1).mean())),
        })
    return {"run": run, "operator": params["operator"], "frames": out}


def nusselt_of_frame(cols, params) -> dict:
    """Nusselt numbers of one frame.

    * `enthalpy`: 1 + <rho v_y (c_p T + v^2/2)>_V L/(kappa Delta T), the volume average of the
      advected energy flux (particle sums: m_i v_y,i (c_p T_i + v_i^2/2) / V), plus the conduction
      flux averaged over the height, which is kappa Delta T/L whatever the profile. (The viscous
      flux -<tau.v>_y is left out; in the Dedalus runs it is measured separately.)
    * `wall_bottom`, `wall_top`: with one-pass conduction, the heat in at the bottom and out at
      the top as the engine exchanges it with the wall images (`wall_heat`); otherwise -dT/dy at
      each wall over Delta T/L, from a least-squares line of the particle temperatures within 3 of
      the wall."""
    L, W = params["L"], params["width"]
    dT = params["T_bottom"] - params["T_top"]
    y = cols["pos"][:, 1]
    v = cols["vel"][:, :2]
    T = cols["specific_energy"]  # gamma = 2: T = e
    m = cols["masses"]
    flux = float(np.sum(m * v[:, 1] * (C_P * T + 0.5 * (v**2).sum(1))) / (W * L))
    out = {"enthalpy": 1.0 + flux * L / (params["kappa"] * dT)}
    if params.get("conduction") == "one-pass":
        # The heat the walls' images exchange with the reals, exactly as the engine does.
        return out | wall_heat(cols, params)
    for name, sel, wall in (("wall_bottom", y < 3.0, 0.0), ("wall_top", y > L - 3.0, L)):
        slope = np.polyfit(y[sel] - wall, T[sel], 1)[0]
        out[name] = float(-slope * L / dT)
    return out


def image_temperature(rule: str, tw: float, t: np.ndarray) -> np.ndarray:
    """The temperature conduction gives an image of a particle at t across a wall at tw, as the
    engine's rule `model.walls.image_temperature` sets it (spam/src/continuum/walls.rs)."""
    if rule in ("linear", "split"):
        return 2.0 * tw - t
    if rule == "geometric":
        return tw * tw / t
    if rule == "positive":
        return np.where(t <= 1.5 * tw, 2.0 * tw - t, tw * tw / (4.0 * np.maximum(t - tw, 1e-300)))
    raise ValueError(f"image_temperature: linear, positive, geometric or split, got {rule!r}")


def wall_heat(cols, params) -> dict:
    """The heat each wall gives the fluid, exactly as the one-pass conduction of the engine
    exchanges it between the real particles and their wall images (THEORY.md 8.14, 9.4):
    sum over real i and image j of m_i 2 kappa m_j (w'(r)/r)(T_i - T_j)/(rho_i rho_j), the image
    at the mirror point with its source's mass and density and the rule's temperature.
    Returns Nu_bottom (heat in) and Nu_top (heat out) over kappa Delta T W/L."""
    if params.get("conduction") != "one-pass":
        raise ValueError("wall_heat: the exact wall flux is that of one-pass conduction")
    L, W, h, kappa = params["L"], params["width"], params["h"], params["kappa"]
    rule = params.get("image_temperature", "linear")
    x, y = cols["pos"][:, 0] % W, cols["pos"][:, 1]
    T, rho, m = cols["specific_energy"], cols["density"], cols["masses"]
    c2 = 5.0 / (math.pi * h * h)
    tree = cKDTree(np.column_stack([x, y + L]), boxsize=[W, 10.0 * L])
    out = {}
    for name, wall, tw in (("wall_bottom", 0.0, params["T_bottom"]), ("wall_top", L, params["T_top"])):
        src = np.nonzero(np.abs(y - wall) < h)[0]
        img_y = 2.0 * wall - y[src]
        img_t = image_temperature(rule, tw, T[src])
        img = cKDTree(np.column_stack([x[src], img_y + L]), boxsize=[W, 10.0 * L])
        pairs = img.sparse_distance_matrix(tree, h, output_type="coo_matrix")
        k, i, r = pairs.row, pairs.col, pairs.data
        j = src[k]
        w_over_r = -(12.0 * c2 / (h * h)) * (1.0 - r / h) ** 2
        rate = m[i] * 2.0 * kappa * m[j] * w_over_r * (T[i] - img_t[k]) / (rho[i] * rho[j])
        out[name] = float(rate.sum())
    scale = kappa * (params["T_bottom"] - params["T_top"]) * W / L
    return {"wall_bottom": out["wall_bottom"] / scale, "wall_top": -out["wall_top"] / scale}


def nusselt(run: str, start: float | None = None) -> dict:
    params, fr = load(run)
    t = np.array([m["time"] for m, _ in fr])
    start = t[len(t) // 2] if start is None else start
    rows = [nusselt_of_frame(c, params) | {"t": m["time"]} for m, c in fr]
    late = [r for r in rows if r["t"] >= start]
    mean = {k: float(np.mean([r[k] for r in late])) for k in ("enthalpy", "wall_bottom", "wall_top")}
    std = {k: float(np.std([r[k] for r in late])) for k in ("enthalpy", "wall_bottom", "wall_top")}
    return {"run": run, "Ra_over_Ra_c": params["Ra_over_Ra_c"], "n": params["n_particles"], "from": start,
            "mean": mean, "std": std, "frames": rows}


def profile(run: str, bins: int = 20) -> dict:
    params, fr = load(run)
    _, c = fr[-1]
    L = params["L"]
    y = c["pos"][:, 1]
    b = np.minimum((y / L * bins).astype(int), bins - 1)
    T, rho = c["specific_energy"], c["density"]
    out = []
    for k in range(bins):
        s = b == k
        out.append({"y": (k + 0.5) * L / bins, "n": int(s.sum()), "T": float(T[s].mean()), "rho": float(rho[s].mean()),
                    "T_linear": params["T_bottom"] - (params["T_bottom"] - params["T_top"]) * (k + 0.5) / bins})
    return {"run": run, "profile": out}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("what", choices=["growth", "rowmode", "nusselt", "profile"])
    p.add_argument("run")
    p.add_argument("--rows", type=int, default=None)
    p.add_argument("--from", dest="start", type=float, default=None)
    p.add_argument("--skip", type=float, default=0.25)
    a = p.parse_args()
    if a.what == "growth":
        r = growth(a.run, a.skip)
    elif a.what == "rowmode":
        r = rowmode(a.run, a.rows)
    elif a.what == "nusselt":
        r = nusselt(a.run, a.start)
    else:
        r = profile(a.run)
    print(json.dumps(r, indent=1))


if __name__ == "__main__":
    main()
