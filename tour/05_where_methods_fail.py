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
# # 5. Where the methods fail
#
# Two ways a particle simulation goes wrong that every student meets:
#
# 1. **The time step.** Velocity Verlet is second order: the energy error falls as $dt^2$ while
#    $dt$ is small against the fastest vibration period; past a limit the error explodes.
# 2. **The tensile instability** of SPAM (Swegle, Hicks & Attaway 1995): under tension
#    ($P < 0$) the kernel's curvature at the nearest-neighbour distance gives an effective
#    negative modulus, and particles clump in pairs and strings within a few sound times. The
#    same fluid under compression rearranges (a square lattice is not a 2D fluid's stable
#    arrangement) but its particles keep their distance.

# %%
import matplotlib.pyplot as plt
import numpy as np

import isomorph

base = isomorph.Scene.builtin("lucy").with_overrides({"n": 256, "temperature": 0.3, "output.thermo_every": 5,
                                                      "output.max_relative_energy_drift": 0.05})
dts = [0.025, 0.05, 0.1, 0.2, 0.4, 0.8, 1.2, 1.6]
drift, blew_up = [], []
for dt in dts:
    sim = isomorph.Simulation(base.set("dt", dt))
    t_end, failed = 80.0, None
    try:
        while sim.time < t_end - 1e-9:
            sim.step(max(1, round(4 / dt)))
    except isomorph.errors.UnstableError as e:
        failed = e
    drift.append(sim.max_relative_energy_drift)
    blew_up.append(failed is not None)
    print(f"dt = {dt:5}: largest relative energy drift {sim.max_relative_energy_drift:.2e}"
          + (f"  -> stopped: {str(failed)[:90]}..." if failed else ""))
drift = np.array(drift)

fig, ax = plt.subplots(figsize=(6.5, 4))
ok = ~np.array(blew_up)
ax.loglog(np.array(dts)[ok], drift[ok], "o-", label="run completed (t = 80)")
ax.loglog(np.array(dts)[~ok], drift[~ok], "rx", ms=10, label="stopped: drift above 5 %")
ax.loglog(dts[:4], drift[1] * (np.array(dts[:4]) / dts[1]) ** 2, "k--", label=r"$\propto dt^2$")
ax.set(xlabel="time step dt (h/c0 units, h = 3)", ylabel="max relative energy drift",
       title=f"Lucy fluid, N = {sim.n}, kT = 0.3: velocity Verlet")
ax.legend(fontsize=8)
plt.show()

# %% [markdown]
# ## Tension: pairing
#
# The barotropic SPAM fluid $P = \rho^2(\rho - \rho_0)$ on a square lattice at number
# density 1 (with a small thermal jitter to seed perturbations) is under tension if
# $\rho_0 > \rho$ and under compression if $\rho_0 < \rho$. We measure the fraction of particles
# whose nearest neighbour has come closer than 0.6 lattice spacings.

# %%
def nearest_distances(r, box):
    d = r[:, None, :] - r[None, :, :]
    d -= box * np.round(d / box)
    dist = np.hypot(d[..., 0], d[..., 1])
    np.fill_diagonal(dist, np.inf)
    return dist.min(1)


def paired_fraction(r, box, limit=0.6):
    return float(np.mean(nearest_distances(r, box) < limit))


def fluid(rho0):
    return isomorph.Scene.from_dict({
        "name": f"cubic fluid rho0 = {rho0}", "dimension": 2, "engine": "spam",
        "lattice": {"kind": "square", "cells": [20, 20], "number_density": 1.0},
        "boundaries": ["periodic", "periodic"], "mass": 1.0, "temperature": 1e-4, "seed": 7,
        "model": {"kind": "barotropic", "h": 3.0, "eos": {"kind": "cubic", "rho0": rho0}},
        "integrator": "velocity-verlet", "dt": 0.05, "steps": 1,
        "output": {"thermo_every": 50, "max_relative_energy_drift": 0.5}})


cases = {"tension (rho0 = 1.3)": 1.3, "compression (rho0 = 0.7)": 0.7}
history, final, nearest = {}, {}, {}
for label, rho0 in cases.items():
    sim = isomorph.Simulation(fluid(rho0))
    box = np.array(sim.box["lengths"])
    print(label, "pressure at the start", sim.thermo["pressure"])
    fractions = [(0.0, paired_fraction(sim.wrapped_positions(), box))]
    for _ in range(12):
        sim.step(50)
        fractions.append((sim.time, paired_fraction(sim.wrapped_positions(), box)))
    history[label] = np.array(fractions)
    final[label] = sim.wrapped_positions()
    nearest[label] = nearest_distances(final[label], box)

fig, axes = plt.subplots(1, 4, figsize=(17, 4), constrained_layout=True)
for label, f in history.items():
    axes[0].plot(f[:, 0], f[:, 1], "o-", label=label)
    axes[1].hist(nearest[label], bins=np.linspace(0, 1.2, 25), alpha=0.6, label=label)
axes[0].set(xlabel="time (h/c0 units)", ylabel="fraction with a neighbour closer than 0.6 a",
            title="pairing under tension")
axes[0].legend(fontsize=8)
axes[1].set(xlabel="nearest-neighbour distance (lattice spacings a)", ylabel="particles",
            title=f"at t = {history[label][-1, 0]:g}")
axes[1].legend(fontsize=8)
for ax, (label, r) in zip(axes[2:], final.items()):
    ax.plot(r[:, 0], r[:, 1], "k.", ms=3)
    ax.set(title=f"{label}, t = {history[label][-1, 0]:g}", xlabel="x", ylabel="y", aspect="equal")
plt.show()

# %% [markdown]
# ## What to take from this
#
# A simulation can fail without an error message. A too large time step announces itself (the
# energy drifts as $dt^2$, then explodes, and the run loop stops it), but the tensile
# instability produces a perfectly stable-looking run of the wrong physics: under tension the
# SPAM particles pair up, because the Lucy kernel's curvature at the neighbour distance turns
# tension into attraction. Always check what the particles do, not only the energy.

# %%
assert drift[1] < 1e-3 and drift[0] < drift[1] < drift[2], drift
assert 2.5 < drift[2] / drift[1] < 6, drift[2] / drift[1]  # second order: x4 per doubling of dt
assert blew_up[-1] and not any(blew_up[:3]), blew_up
tension, compression = history["tension (rho0 = 1.3)"], history["compression (rho0 = 0.7)"]
assert tension[0, 1] == 0 and compression[0, 1] == 0
assert tension[-1, 1] > 0.6, tension[-1, 1]
assert compression[-1, 1] < 0.25, compression[-1, 1]
median_tension, median_compression = np.median(nearest["tension (rho0 = 1.3)"]), np.median(nearest["compression (rho0 = 0.7)"])
assert median_tension < 0.65 * median_compression, (median_tension, median_compression)
