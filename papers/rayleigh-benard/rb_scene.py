"""Write a SPAM Rayleigh-Benard scene (scene.json + initial.xyz) for /work/bin-baseline/isomorph.

The layer: a 2D ideal gas (gamma = 2, P = rho T = rho e, c_v = 1) between no-slip image walls at
y = 0 (T_b = T_m (1 + epsilon/2)) and y = L (T_t = T_m (1 - epsilon/2)), periodic in x over a width
2 L (aspect ratio 2: one pair of rolls at k L = pi), gravity g = G T_m/L downwards. With G = epsilon
(the default) the conduction state has a uniform density: P = rho T falls linearly with height at
exactly rho g, so a unit square lattice with T linear in y is the conduction state, and the image
walls (temperature 2 T_w - T, density of the source) continue it linearly across each wall.

Units: particle mass m = 1, lattice spacing 1 (rho_m = 1), T_m = 1, h = 3. The diffusivities follow
from Ra (c_p convention) and Pr = nu/D_T, D_T = kappa/(rho_m c_p), c_p = 2:
eta = rho_m nu, kappa = rho_m c_p D_T, nu D_T = g epsilon L^3/Ra.

Usage (writes DIR/scene.json and DIR/initial.xyz):
  python rb_scene.py DIR --rows 50 --ra-factor 1.2 --perturbation mode --steps 20000
"""

from __future__ import annotations

import argparse
import json
import math
import os

import numpy as np

import linear_stability as ls

T_MEAN = 1.0
RHO_MEAN = 1.0


def lattice_shape(rows: int, kind: str) -> tuple[int, float, float]:
    """(columns, x spacing, y spacing) of a lattice of `rows` rows at number density 1 filling a
    box twice as wide as high: square (spacing 1), or triangular (nearly equilateral: the column
    count is rounded, so the triangles are stretched by < 1%)."""
    if kind == "square":
        return 2 * rows, 1.0, 1.0
    columns = round(2 * rows * math.sqrt(3) / 2)
    ax = math.sqrt(2 * rows / columns)
    return columns, ax, 1.0 / ax


def layer(height: float, epsilon: float, gravity: float, prandtl: float, ra: float | None, ra_factor: float | None):
    """The CompressibleCase and its dimensional SPAM parameters for a layer of the given height."""
    base = ls.CompressibleCase(epsilon=epsilon, gravity=gravity, mu=1.0, kc=1.0).at_rayleigh(1e4)
    base = ls.CompressibleCase(epsilon=epsilon, gravity=gravity, mu=base.mu, kc=base.mu * base.c_p / prandtl)
    ra_c = ls.compressible_critical_rayleigh_at(base, math.pi, 32)
    if ra is None:
        ra = ra_factor * ra_c
    case = base.at_rayleigh(ra)
    rows = height
    scale = RHO_MEAN * rows * math.sqrt(T_MEAN)
    params = {
        "L": float(rows),
        "width": 2.0 * rows,
        "T_bottom": T_MEAN * (1 + 0.5 * epsilon),
        "T_top": T_MEAN * (1 - 0.5 * epsilon),
        "g": gravity * T_MEAN / rows,
        "eta": case.mu * scale,
        "kappa": case.kc * scale,
        "Ra": case.rayleigh,
        "Ra_cv": case.rayleigh_cv,
        "Ra_c_k_pi": ra_c,
        "Ra_over_Ra_c": case.rayleigh / ra_c,
        "Pr": case.prandtl,
        "epsilon": epsilon,
        "G": gravity,
        "adiabatic_over_imposed": case.adiabatic_ratio,
    }
    params["D_T"] = params["kappa"] / (RHO_MEAN * case.c_p)
    params["diffusion_time"] = rows**2 / params["D_T"]
    return case, params


def initial_state(rows: int, kind: str, case, params, perturbation: str, amplitude: float, seed: int, state=None):
    """Positions on the lattice (rows at y = (j + 1/2) a_y) and T linear, or those of `state`
    (x, y, T); velocities from the chosen perturbation, max |v_y| = amplitude."""
    L = params["L"]
    if state is None:
        columns, ax, ay = lattice_shape(rows, kind)
        ix, iy = np.meshgrid(np.arange(columns), np.arange(rows))
        ix, iy = ix.ravel(), iy.ravel()
        shift = 0.5 if kind == "square" else 0.25 + 0.5 * (iy % 2)
        x = (ix + shift) * ax
        y = (iy + 0.5) * ay
        t = params["T_bottom"] - (params["T_bottom"] - params["T_top"]) * y / L
    else:
        x, y, t = state
    vx = np.zeros_like(x)
    vy = np.zeros_like(x)
    k = math.pi / L
    if perturbation == "mode":
        _, z_nodes, fields = ls.compressible_mode(case, math.pi, 32)
        u = ls.interpolate(z_nodes, fields["u"], y / L)
        w = ls.interpolate(z_nodes, fields["w"], y / L)
        vx = -u * np.sin(k * x)
        vy = w * np.cos(k * x)
    elif perturbation.startswith("sin"):
        # Streamfunction psi = sin(pi y/L)^2 sin(n k x): divergence-free, zero on the walls with
        # zero normal derivative (no slip); n = 1 one pair of rolls, n = 2 two pairs.
        n = int(perturbation[3:] or 1)
        s = np.sin(math.pi * y / L)
        vx = 2 * s * np.cos(math.pi * y / L) * (math.pi / L) * np.sin(n * k * x)  # d psi/dy
        vy = -(s**2) * n * k * np.cos(n * k * x)  # -d psi/dx
    elif perturbation.startswith("dedalus:"):
        # Velocity and temperature of a Dedalus state (dedalus_ivp.py --fields), in units of
        # L, T_m and sqrt(T_m): a SPAM run started on the spectral solution.
        from scipy.interpolate import RegularGridInterpolator

        f = np.load(perturbation.split(":", 1)[1])
        xs, zs = f["x"][:, 0], f["z"][0, :]
        order = np.argsort(zs)
        xs_p = np.concatenate([xs, [xs[0] + 2.0]])
        points = np.column_stack([(x / L) % 2.0, np.clip(y / L, zs.min(), zs.max())])
        values = {}
        for name in ("u", "w", "T"):
            g = f[name][:, order]
            g = np.vstack([g, g[:1]])
            values[name] = RegularGridInterpolator((xs_p, zs[order]), g)(points)
        # Inside the first grid point from each wall the Chebyshev grid has no nodes: clip, then
        # let the walls take over.
        vx, vy = values["u"] * math.sqrt(T_MEAN), values["w"] * math.sqrt(T_MEAN)
        t = values["T"] * T_MEAN
        return x, y, vx, vy, t
    elif perturbation == "rowmode":
        # The lattice row mode v_x = A (-1)^row (rows in file order), which the two-pass
        # operator's velocity gradient does not see; v_y kept zero, so the amplitude is set on v_x.
        n_rows = rows
        row = np.repeat(np.arange(n_rows), len(x) // n_rows)
        vx = (-1.0) ** row * amplitude
        return x, y, vx, vy, t
    elif perturbation.startswith("tbump"):
        # A temperature wave T' = amplitude sin(n pi y/L) on the conduction profile, at rest
        # (tbump2: n = 2, no net heat): it decays by conduction toward the linear profile (the
        # conduction-state check).
        n = int(perturbation[5:] or 1)
        return x, y, vx, vy, t + amplitude * np.sin(n * math.pi * y / L)
    elif perturbation == "random":
        rng = np.random.default_rng(seed)
        vx = rng.normal(size=x.shape)
        vy = rng.normal(size=x.shape)
        vx -= vx.mean()
        vy -= vy.mean()
    elif perturbation != "none":
        raise SystemExit(f"--perturbation: mode, sin1, sin2, tbump, rowmode, dedalus:FILE, random or none, got {perturbation!r}")
    if perturbation != "none" and amplitude > 0:
        scale = amplitude / np.abs(vy).max()
        vx, vy = vx * scale, vy * scale
    return x, y, vx, vy, t


def read_state(path: str):
    """Positions and specific energies of the first frame of an extended-XYZ file (an
    `isomorph run` final.xyz): the settled conduction state to perturb."""
    with open(path) as f:
        n = int(f.readline())
        header = f.readline()
        props = header.split("Properties=")[1].split()[0].split(":")
        offset, columns = 0, {}
        for name, _, count in zip(props[::3], props[1::3], props[2::3]):
            columns[name] = offset
            offset += int(count)
        data = np.array([f.readline().split()[1:] for _ in range(n)], dtype=float)
    pos, e = columns["pos"] - 1, columns["specific_energy"] - 1
    return data[:, pos], data[:, pos + 1], data[:, e]


def write_xyz(path: str, params, x, y, vx, vy, t) -> None:
    n = len(x)
    header = (
        f'Lattice="{params["width"]!r} 0.0 0.0 0.0 {params["L"]!r} 0.0 0.0 0.0 1.0" Origin="0.0 0.0 0.0" '
        "Properties=species:S:1:pos:R:3:masses:R:1:vel:R:3:specific_energy:R:1 "
        'Time=0.0 Step=0 pbc="T F F"'
    )
    with open(path, "w") as f:
        f.write(f"{n}\n{header}\n")
        for i in range(n):
            # gamma = 2: e = T/(gamma - 1) = T.
            f.write(f"X {float(x[i])!r} {float(y[i])!r} 0.0 1.0 {float(vx[i])!r} {float(vy[i])!r} 0.0 {float(t[i])!r}\n")


def scene(name: str, params, operator: str, dt: float, steps: int, every: int, thermo_every: int, integrator: str,
          settle_steps: int = 0, damping: float = 10.0, h: float = 3.0, core: tuple | None = None,
          pressure: str = "symmetric", conduction: str = "two-pass", shifting: float | None = None,
          image_temperature: str = "linear"):
    """The scene; with settle_steps > 0, two stages: a drag of time `damping` (the lattice
    rearranges under pressure and gravity into a disordered conduction state), then free."""
    stages = {}
    if settle_steps:
        stages = {"stages": [
            {"name": "settle", "steps": settle_steps, "model": {"damping": {"time": damping}}},
            {"name": "free", "steps": steps},
        ]}
        steps += settle_steps
    model_extra = {"core": {"eps": core[0], "sigma": core[1]}} if core else {}
    if pressure != "symmetric":
        model_extra["pressure"] = {"form": pressure}
    if shifting:
        model_extra["shifting"] = {"diffusivity": shifting}
    return stages | {
        "name": name,
        "description": (
            f"Rayleigh-Benard: 2D ideal gas gamma = 2 between no-slip image walls, aspect ratio 2, "
            f"Ra = {params['Ra']:.6g} (c_p; {params['Ra_over_Ra_c']:.4g} x the linear-theory onset at k L = pi), "
            f"Pr = {params['Pr']:.4g}, Delta T/T = {params['epsilon']}, L g/T = {params['G']}"
        ),
        "dimension": 2,
        "initial_state": "initial.xyz",
        "box": {"lower": [0.0, 0.0], "lengths": [params["width"], params["L"]]},
        "boundaries": ["periodic", "reflecting"],
        "engine": "spam",
        "model": {
            "kind": "continuum",
            "h": h,
            "eos": {"kind": "ideal-gas", "gamma": 2.0},
            "viscosity": {"shear": params["eta"], "bulk": 0.0, "operator": operator},
            "conduction": {"kappa": params["kappa"], "operator": conduction},
            "gravity": [0.0, -params["g"]],
            "walls": {
                "axis": 1,
                "lower": {"velocity": [0.0, 0.0], "temperature": params["T_bottom"]},
                "upper": {"velocity": [0.0, 0.0], "temperature": params["T_top"]},
            } | ({} if image_temperature == "linear" else {"image_temperature": image_temperature}),
        } | model_extra,
        "integrator": integrator,
        "dt": dt,
        "steps": steps,
        "output": {
            "every": every,
            "thermo_every": thermo_every,
            "formats": ["extxyz"],
            "max_relative_energy_drift": 10.0,
        },
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("out")
    p.add_argument("--rows", type=int, default=50, help="lattice rows (square: L = rows, N = 2 L^2)")
    p.add_argument("--lattice", default="triangular", choices=["square", "triangular"])
    p.add_argument("--epsilon", type=float, default=0.5, help="Delta T/T_m")
    p.add_argument("--G", type=float, default=0.5, help="g L/T_m")
    p.add_argument("--pr", type=float, default=1.0, help="Prandtl number nu/D_T (c_p)")
    p.add_argument("--ra", type=float, default=None)
    p.add_argument("--ra-factor", type=float, default=1.0, help="Ra over the linear-theory onset at k L = pi")
    p.add_argument("--perturbation", default="mode")
    p.add_argument("--amplitude", type=float, default=1e-4)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--operator", default="two-pass", choices=["two-pass", "one-pass"])
    p.add_argument("--integrator", default="velocity-verlet")
    p.add_argument("--dt", type=float, default=0.4)
    p.add_argument("--steps", type=int, default=1000)
    p.add_argument("--every", type=int, default=0)
    p.add_argument("--thermo-every", type=int, default=50)
    p.add_argument("--settle-steps", type=int, default=0, help="a first, damped stage of this many steps")
    p.add_argument("--damping", type=float, default=10.0, help="the settle stage's drag time")
    p.add_argument("--h", type=float, default=3.0, help="Lucy kernel support")
    p.add_argument("--core", type=float, nargs=2, default=None, metavar=("EPS", "SIGMA"),
                   help="Hoover's core potential eps (1 - r^2/sigma^2)^4 against pairing")
    p.add_argument("--pressure", default="symmetric", choices=["symmetric", "difference"],
                   help="the pressure force: Hoover's symmetric form or the difference form (no lattice stiffness)")
    p.add_argument("--conduction", default="two-pass", choices=["two-pass", "one-pass"])
    p.add_argument("--shifting", type=float, default=None, help="particle shifting diffusivity")
    p.add_argument("--image-temperature", default="linear", choices=["linear", "positive", "geometric", "split"],
                   help="the walls' image temperature rule: 2 T_w - T, or positive beyond T = 3 T_w/2")
    p.add_argument("--from-state", default=None, help="positions and specific energies from this extxyz file")
    a = p.parse_args()
    _, _, ay = lattice_shape(a.rows, a.lattice)
    case, params = layer(a.rows * ay, a.epsilon, a.G, a.pr, a.ra, a.ra_factor)
    os.makedirs(a.out, exist_ok=True)
    state = read_state(a.from_state) if a.from_state else None
    x, y, vx, vy, t = initial_state(a.rows, a.lattice, case, params, a.perturbation, a.amplitude, a.seed, state)
    params.update({"lattice": a.lattice, "rows": a.rows, "n_particles": len(x)})
    write_xyz(os.path.join(a.out, "initial.xyz"), params, x, y, vx, vy, t)
    name = os.path.basename(os.path.normpath(a.out))
    with open(os.path.join(a.out, "scene.json"), "w") as f:
        json.dump(scene(name, params, a.operator, a.dt, a.steps, a.every, a.thermo_every, a.integrator, a.settle_steps, a.damping, a.h,
                   tuple(a.core) if a.core else None, a.pressure, a.conduction, a.shifting, a.image_temperature),
                  f, indent=2)
        f.write("\n")
    params.update({"perturbation": a.perturbation, "amplitude": a.amplitude, "operator": a.operator, "dt": a.dt,
                   "from_state": a.from_state, "settle_steps": a.settle_steps, "damping": a.damping,
                   "h": a.h, "core": a.core, "pressure": a.pressure, "conduction": a.conduction,
                   "shifting": a.shifting, "image_temperature": a.image_temperature})
    with open(os.path.join(a.out, "params.json"), "w") as f:
        json.dump(params, f, indent=2)
        f.write("\n")
    print(json.dumps(params))


if __name__ == "__main__":
    main()
