# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 3. A molecular-dynamics trajectory seen as a continuum
#
# Continuum fields are averages over particles. With a weight function $w$ of range $h$
# (Lucy's), the mesh value at a point $r$ of the density, the velocity and the temperature are
#
# $$\rho(r) = \sum_j m_j w(|r - r_j|),\qquad
#   \rho u(r) = \sum_j m_j v_j w(|r - r_j|),\qquad
#   D\,\rho\,kT(r) = \sum_j m_j |v_j - u(r)|^2 w(|r - r_j|)$$
#
# (with $k = 1$, $D = 2$ dimensions). They are smooth where $h$ covers many particles and
# noisy where it covers few. We take an MD state of the Lucy fluid with a shear flow
# superposed and look at the fields for several $h$.

# %%
import matplotlib.pyplot as plt
import numpy as np

import isomorph

scene = isomorph.Scene.builtin("lucy").with_overrides({"n": 900, "temperature": 0.1})
sim = isomorph.Simulation(scene)
L = np.array(sim.box["lengths"])
x = sim.positions
u0 = 0.3
shear = np.zeros_like(x)
shear[:, 0] = u0 * np.sin(2 * np.pi * x[:, 1] / L[1])  # a shear wave u_x(y) on top of the thermal motion
sim.velocities = sim.velocities + shear
sim.step(40)
print(sim, "\nbox", L)

# %% [markdown]
# `Simulation.fields(h)` computes $\rho$, $u$ and $e$ on a mesh as `isomorph fields` does. The
# temperature needs the velocities relative to the local flow, so we compute it here from the
# particles with the package's kernel (`isomorph.lucy_kernel`) and check our density against
# the engine's.

# %%
def mesh_fields(sim, h, nodes=24):
    r = sim.wrapped_positions()
    v, m = sim.velocities, sim.masses
    gx = (np.arange(nodes) + 0.5) * L[0] / nodes
    gy = (np.arange(nodes) + 0.5) * L[1] / nodes
    X, Y = np.meshgrid(gx, gy)  # [y][x]
    dx = X.ravel()[:, None] - r[None, :, 0]
    dy = Y.ravel()[:, None] - r[None, :, 1]
    dx -= L[0] * np.round(dx / L[0])  # periodic: nearest image
    dy -= L[1] * np.round(dy / L[1])
    w, _ = isomorph.lucy_kernel(np.hypot(dx, dy), h=h, dimension=2)
    mw = w * m
    rho = mw.sum(1)
    u = (mw @ v) / rho[:, None]
    peculiar = (v[None, :, :] - u[:, None, :]) ** 2
    kT = (mw * peculiar.sum(2)).sum(1) / (2 * rho)
    # u was estimated from the same particles, which takes a share 1/N_eff of the thermal
    # motion with it: the weighted-variance correction, N_eff = (sum w)^2 / sum w^2
    n_eff = rho**2 / (mw**2).sum(1)
    shape = (nodes, nodes)
    return {"x": gx, "y": gy, "rho": rho.reshape(shape), "ux": u[:, 0].reshape(shape),
            "uy": u[:, 1].reshape(shape), "kT": (kT / (1 - 1 / n_eff)).reshape(shape),
            "kT_raw": kT.reshape(shape), "n_eff": n_eff.reshape(shape)}


engine = sim.fields(h=3.0, grid=[24, 24])
ours = mesh_fields(sim, 3.0)
print("largest difference from the engine's density:", np.max(np.abs(ours["rho"] - engine["rho"])))

# %%
hs = [1.5, 2.0, 3.0, 6.0]
fields = {h: mesh_fields(sim, h) for h in hs}
fig, axes = plt.subplots(3, len(hs), figsize=(3.2 * len(hs), 8.4), constrained_layout=True)
rows_spec = [("rho", "density (mass / area)", (0.6, 1.4)), ("ux", "u_x (velocity)", (-0.45, 0.45)),
             ("kT", "kT (energy, k = 1)", (0.0, 0.2))]
for row, (name, label, lim) in enumerate(rows_spec):
    for col, h in enumerate(hs):
        ax = axes[row, col]
        im = ax.imshow(fields[h][name], origin="lower", extent=(0, L[0], 0, L[1]), vmin=lim[0], vmax=lim[1],
                       cmap="coolwarm" if name == "ux" else "viridis")
        ax.set_title(f"{name}, h = {h}", fontsize=9)
        ax.set(xlabel="x (lattice units)", ylabel="y")
    fig.colorbar(im, ax=axes[row, :], shrink=0.9, label=label)
fig.suptitle("mesh averages of one MD state against the averaging length h")
plt.show()

# %% [markdown]
# How smooth are they? The density of the fluid is uniform on average (1), so the spread of the
# mesh density is noise; the velocity should follow the imposed shear wave $u_0\sin(2\pi y/L_y)$
# (decayed a little over 40 steps); a wide $h$ flattens it. The temperature is the subtle one:
# the local flow $u$ is estimated from the same $N_{eff} = (\sum w)^2/\sum w^2$ particles, so
# the raw mesh $kT$ is low by a factor $1 - 1/N_{eff}$ (the weighted-variance correction, used in
# the maps above). The particles' own thermal $kT$ is their kinetic temperature minus the shear
# wave's share $A^2/4$.

# %%
rows = []
for h in hs:
    f = fields[h]
    profile = f["ux"].mean(1)  # average over x: u_x(y)
    amplitude = 2 * np.mean(profile * np.sin(2 * np.pi * f["y"] / L[1]))
    rows.append((h, f["rho"].std(), amplitude, f["kT"].mean(), f["kT_raw"].mean(), f["n_eff"].mean()))
    print(f"h = {h:3}: N_eff {f['n_eff'].mean():5.1f}, density spread {f['rho'].std():.4f}, shear amplitude "
          f"{amplitude:.3f}, mean kT raw {f['kT_raw'].mean():.4f}, corrected {f['kT'].mean():.4f}")
rows = np.array(rows)
thermal_kT = sim.thermo["temperature"] - rows[2, 2] ** 2 / 4
print(f"the particles: kinetic temperature {sim.thermo['temperature']:.4f}, minus the shear wave's share: {thermal_kT:.4f}")
fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.6))
a.loglog(rows[:, 0], rows[:, 1], "o-", label="spread of the mesh density")
a.loglog(rows[:, 0], rows[1, 1] * (rows[1, 0] / rows[:, 0]), "--", label=r"$\propto 1/h$ (particles in range $\propto h^2$)")
a.set(xlabel="h (lattice units)", ylabel="std of rho", title="noise falls as h grows")
a.legend(fontsize=8)
for h in hs:
    b.plot(fields[h]["y"], fields[h]["ux"].mean(1), label=f"h = {h}")
b.plot(fields[3.0]["y"], u0 * np.sin(2 * np.pi * fields[3.0]["y"] / L[1]), "k:", label="imposed at t = 0")
b.set(xlabel="y", ylabel=r"$\langle u_x \rangle_x$", title="the shear wave, averaged along x")
b.legend(fontsize=8)
plt.tight_layout()
plt.show()

# %% [markdown]
# ## What to take from this
#
# The fields of continuum mechanics are not in the particles: they are made by averaging, and
# the averaging length $h$ is a choice. Too small an $h$ gives noise (a few particles in range;
# the temperature even loses meaning), too large a one smears real structure; between them the
# MD state looks like a smooth continuum with a density near 1, a shear wave and, once the
# finite-sample bias is corrected, the particles' thermal temperature.

# %%
assert np.max(np.abs(ours["rho"] - engine["rho"])) < 1e-12, "our density is the engine's"
spread = rows[:, 1]
assert np.all(np.diff(spread) < 0), spread
assert 0.15 < rows[2, 2] < 0.32, rows[2, 2]  # the shear wave survives at h = 3
assert rows[0, 4] < 0.85 * rows[0, 3], "a small h biases the raw temperature low"
assert abs(rows[2, 3] - thermal_kT) < 0.1 * thermal_kT, (rows[2, 3], thermal_kT)
