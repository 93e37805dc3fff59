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
# # 6. A continuum problem from the student's side: the collapsing water column
#
# The scene of `papers/water-column` (Martin & Moyce 1952): a square block of liquid
# ($P = \rho^3 - \rho^2$, SPAM) settles under gravity between two gates, then the gates are
# removed and the block collapses to both sides. Its centre line plays the wall of the
# experiment; $a$ is the half-width. Here we run a small column, **change one parameter, the
# gravity $g$**, and see what changes and what does not.

# %%
import math
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import isomorph

ROOT = Path.cwd()
while not (ROOT / "papers").is_dir():
    ROOT = ROOT.parent
scene = isomorph.Scene.read(ROOT / "papers" / "water-column" / "scene.json")
print(scene.description[:300], "...")
L = 16  # the column is L x L lattice spacings: N = 256
a = L / 2


def column(g, t_release):
    """Runs the column with gravity g; the release stage lasts t_release."""
    every = 20
    settled = scene.with_overrides({
        "lattice.cells": [L, L], "box.lengths": [float(L), 2.0 * L], "model.gravity": [0.0, -g],
        "stages.0.steps": 640, "stages.0.model.damping.time": 0.32 * L,
        "stages.1.steps": every * math.ceil(t_release / 0.05 / every),
        "output.every": every, "output.thermo_every": every})
    out = Path(f"column_g{g:g}")
    summary = isomorph.run(settled, out)
    t_settle = 640 * settled["stages.0.dt"]
    T, Z = [], []
    for frame in isomorph.read_extxyz(out / "trajectory.xyz"):
        if frame["time"] < t_settle - 1e-9:
            continue
        x = frame["positions"][:, 0][frame["density"] > 0.3]  # connected particles only
        xs = np.sort(x)
        front = 0.5 * ((xs[-3:].mean() - a) + (a - xs[:3].mean()))  # both sides, 3 outermost
        T.append(frame["time"] - t_settle)
        Z.append(front / a)
    return np.array(T), np.array(Z), summary, frame


g0 = 0.02 / L
runs = {}
for g in (g0, 4 * g0):
    t_unit = math.sqrt(a / (2 * g))  # M&M's time unit: T = t sqrt(2 g / a)
    runs[g] = column(g, 3.0 * t_unit)
    print(f"g = {g:.5f}: {runs[g][2]['steps']} steps, final energy drift "
          f"{runs[g][2]['stages'][-1]['max_relative_energy_drift']:.1e}")

# %%
fig, axes = plt.subplots(1, 3, figsize=(15, 4), constrained_layout=True)
for g, (T, Z, _, last) in runs.items():
    axes[0].plot(T, Z, label=f"g = {g:.5f}")
    axes[1].plot(T * math.sqrt(2 * g / a), Z, label=f"g = {g:.5f}")
axes[0].set(xlabel="time t (h/c0 units)", ylabel="surge front Z = x / a", title="front against time")
axes[1].set(xlabel=r"$T = t\,\sqrt{2g/a}$", ylabel="surge front Z = x / a", title="against Martin & Moyce's time")
for ax in axes[:2]:
    ax.legend(fontsize=8)
r = runs[4 * g0][3]
im = axes[2].scatter(*r["positions"].T, c=r["density"], s=6, cmap="viridis")
axes[2].set(xlabel="x", ylabel="y", aspect="equal", title=f"g = {4 * g0:.5f} at the end")
fig.colorbar(im, ax=axes[2], label="density")
plt.show()

# %% [markdown]
# In seconds of simulated time the stronger gravity collapses the column faster; measured in
# $T = t\sqrt{2g/a}$ the two fronts nearly coincide. That is Froude scaling: with no viscosity
# and a nearly incompressible liquid the only time scale is $\sqrt{a/g}$. What remains of a
# difference is the liquid's compressibility ($g$ times the height over $c^2$, 2 % and 8 %),
# which the experiment's water does not have.

# %%
T1, Z1 = runs[g0][:2]
T4, Z4 = runs[4 * g0][:2]
scaled1, scaled4 = T1 * math.sqrt(2 * g0 / a), T4 * math.sqrt(8 * g0 / a)
common = np.linspace(0.2, 2.8, 14)
z1, z4 = np.interp(common, scaled1, Z1), np.interp(common, scaled4, Z4)
unscaled = np.interp(common * math.sqrt(a / (2 * g0)), T4, Z4)  # the strong-gravity run at the weak one's times
print("Z at T = 2.0:", float(np.interp(2.0, scaled1, Z1)), float(np.interp(2.0, scaled4, Z4)))
print(f"largest |Z difference| in scaled time {np.max(np.abs(z1 - z4)):.3f}; in unscaled time {np.max(np.abs(z1 - unscaled)):.3f}")

# %% [markdown]
# ## What to take from this
#
# Change one parameter and ask which dimensionless group it enters: gravity changes the time
# scale $\sqrt{a/g}$ and (weakly) the compressibility $gH/c^2$, and nothing else, so the fronts
# collapse onto one curve in $T$. A particle method solves the continuum equations, and the
# continuum's scaling laws are the first check of it.

# %%
assert z1[-1] > 1.8 and z4[-1] > 1.8, (z1[-1], z4[-1])  # the front has travelled (Z starts at 1)
assert np.all(np.diff(Z1[Z1 > 1.05]) > -0.05), "the front advances"
assert np.max(np.abs(z1 - z4)) < 0.25, np.max(np.abs(z1 - z4))
assert np.max(np.abs(z1 - unscaled)) > 2 * np.max(np.abs(z1 - z4))
