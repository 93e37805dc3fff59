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
#
# The time-step points come from the study command (`isomorph.study`, the library behind
# `isomorph study`): a sweep of dt, and the bisection for the largest stable dt of the study
# in `papers/studies/stability/` (its README states what it found; `papers/studies/integrators/`
# measures the orders of the integrators the same way).

# %%
import csv
import json
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import isomorph

ROOT = Path.cwd()
while not (ROOT / "papers").is_dir():
    ROOT = ROOT.parent
STUDIES = ROOT / "papers" / "studies"

base = isomorph.Scene.builtin("lucy").with_overrides({"n": 256, "temperature": 0.3, "output.thermo_every": 5,
                                                      "output.max_relative_energy_drift": 0.05})
dts = [0.025, 0.05, 0.1, 0.2, 0.4, 0.8, 1.2, 1.6]
sweep = isomorph.study(scene=base, vary={"dt": dts}, duration=80, jobs=1)
drift = np.array([r["metrics"].get("energy_drift", np.nan) for r in sweep["runs"]])
blew_up = [r["outcome"]["status"] != "completed" for r in sweep["runs"]]
for dt, r in zip(dts, sweep["runs"]):
    print(f"dt = {dt:5}: " + (f"largest relative energy drift {r['metrics']['energy_drift']:.2e}"
                              if r["outcome"]["status"] == "completed"
                              else f"stopped at step {r['outcome']['step']}: {r['outcome']['reason'][:80]}..."))

fig, ax = plt.subplots(figsize=(6.5, 4))
ok = ~np.array(blew_up)
ax.loglog(np.array(dts)[ok], drift[ok], "o-", label="run completed (t = 80)")
ax.loglog(np.array(dts)[~ok], np.full((~ok).sum(), 0.05), "rx", ms=10, label="stopped: drift above 5 %")
ax.loglog(dts[:4], drift[1] * (np.array(dts[:4]) / dts[1]) ** 2, "k--", label=r"$\propto dt^2$")
ax.set(xlabel="time step dt (h/c0 units, h = 3)", ylabel="max relative energy drift",
       title=f"Lucy fluid, N = {sweep['runs'][0]['metrics']['n_particles']:.0f}, kT = 0.3: velocity Verlet")
ax.legend(fontsize=8)
plt.show()

# %% [markdown]
# ## How large a time step?
#
# The study `papers/studies/stability/lucy.json` bisects, for each integrator and temperature,
# the largest dt at which a 100-particle Lucy fluid covers t = 20 with its energy within 1 %,
# and sets it against two predictions: the run loop's sound rule $0.25\,h/c$ and the
# integrator's linear bound $2/\omega_{max}$ ($2.83/\omega_{max}$ for RK4), with
# $\omega_{max}$ the fastest frequency of the lattice (from the engine's own Hessian). We run
# it again here for velocity Verlet and RK4 and check that we find the numbers the study keeps.

# %%
spec = json.loads((STUDIES / "stability" / "lucy.json").read_text())
spec["name"] += "-tour"
spec["axes"][0]["values"] = ["velocity-verlet", "rk4"]
Path("stability.json").write_text(json.dumps(spec, indent=1))
stability = isomorph.study("stability.json", jobs=1)
kept = {(g["integrator"], float(g["temperature"])): float(g["largest_stable"])
        for g in csv.DictReader(open(STUDIES / "stability" / "lucy" / "groups.csv"))}
limits = {}
for g in stability["groups"]:
    key = (g["values"]["integrator"], g["values"]["temperature"])
    limits[key] = (g["largest_stable"], g["metrics"]["sound_limit"], g["metrics"]["oscillation_bound"])
    print(f"{key[0]:16} kT = {key[1]:5}: largest stable dt {g['largest_stable']:.3f} (the study kept {kept[key]:.3f}); "
          f"0.25 h/c = {g['metrics']['sound_limit']:.3f}, linear bound {g['metrics']['oscillation_bound']:.3f}")

temperatures = sorted({k[1] for k in limits})
fig, ax = plt.subplots(figsize=(6.5, 4))
for j, name in enumerate(["velocity-verlet", "rk4"]):
    ax.loglog(temperatures, [limits[(name, T)][0] for T in temperatures], "o-", color=f"C{j}",
              label=f"{name}: largest stable dt")
    ax.axhline(limits[(name, temperatures[0])][2], color=f"C{j}", ls=":",
               label=f"{name}: linear bound {'2.83' if name == 'rk4' else '2'}/$\\omega_{{max}}$")
ax.loglog(temperatures, [limits[("velocity-verlet", T)][1] for T in temperatures], "k--", label="0.25 h/c (the run loop's rule)")
ax.set(xlabel="kT (initial)", ylabel="time step dt (h/c0 units)", title="Lucy fluid, N = 100: where the time step fails")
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
assert all(limits[k][0] == kept[k] for k in limits), {k: (limits[k][0], kept[k]) for k in limits}  # the study's numbers
vv = [limits[("velocity-verlet", T)] for T in temperatures]
assert 0.8 < vv[0][0] / vv[0][2] < 0.9, vv[0]  # cold: the lattice bound predicts the limit
assert all(a[0] > b[0] for a, b in zip(vv, vv[1:])), vv  # hotter fluids need smaller steps
assert all(stable > sound for stable, sound, _ in vv), vv  # the sound rule is safe
assert drift[1] < 1e-3 and drift[0] < drift[1] < drift[2], drift
assert 2.5 < drift[2] / drift[1] < 6, drift[2] / drift[1]  # second order: x4 per doubling of dt
assert blew_up[-1] and not any(blew_up[:3]), blew_up
tension, compression = history["tension (rho0 = 1.3)"], history["compression (rho0 = 0.7)"]
assert tension[0, 1] == 0 and compression[0, 1] == 0
assert tension[-1, 1] > 0.6, tension[-1, 1]
assert compression[-1, 1] < 0.25, compression[-1, 1]
median_tension, median_compression = np.median(nearest["tension (rho0 = 1.3)"]), np.median(nearest["compression (rho0 = 0.7)"])
assert median_tension < 0.65 * median_compression, (median_tension, median_compression)
