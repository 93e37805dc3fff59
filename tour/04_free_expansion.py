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
# # 4. Free expansion: irreversibility from reversible equations
#
# A block of Lucy fluid at rest fills a quarter of a periodic box and expands into the empty
# rest. The equations of motion are time reversible: reversing every velocity retraces the
# trajectory. Yet nobody has seen a gas gather itself back into a corner. We measure the
# coarse-grained (mesh) entropy of the particle positions: with the box cut into $k \times k$
# cells of area $\Delta A$ and $p_c$ the fraction of the particles in cell $c$,
#
# $$ S_k = -\sum_c p_c \ln \frac{p_c}{\Delta A}, $$
#
# which is $\ln A$ for particles spread evenly over an area $A$: the block filling a quarter
# of the box has $S = \ln(A/4)$, a uniform gas $\ln A$, so the expansion should gain
# $\Delta S \approx \ln 4 = 1.386$ (per particle, in units of $k_B$), less the deficit
# $(k^2 - 1)/(2N)$ that the random occupation of the cells leaves in equilibrium. Then we
# reverse the velocities and watch what brings the gas back, and what does not.

# %%
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import isomorph

ROOT = Path.cwd()
while not (ROOT / "papers").is_dir():
    ROOT = ROOT.parent
a = np.sqrt(2 / np.sqrt(3))  # the triangular lattice spacing at number density 1
cells = 20
scene = isomorph.Scene.read(ROOT / "papers" / "free-expansion" / "scene.json").with_overrides(
    {"lattice.cells": [cells, cells], "box.lengths": [2 * cells * a, cells * a * np.sqrt(3)], "output.thermo_every": 20})
print(scene.description[:200], "...")
sim = isomorph.Simulation(scene)
print(sim)
L = np.array(sim.box["lengths"])
MESHES = (4, 8)


def entropy(r, k):
    counts, _, _ = np.histogram2d(r[:, 0], r[:, 1], bins=k, range=[[0, L[0]], [0, L[1]]])
    p = counts[counts > 0] / len(r)
    return float(-np.sum(p * np.log(p / (L.prod() / k**2))))


def entropies(sim):
    r = sim.wrapped_positions()
    return [entropy(r, k) for k in MESHES]


s0 = np.array(entropies(sim))
print(f"S(0) = {s0.round(4)} on {MESHES} meshes;  ln(A/4) = {np.log(L.prod() / 4):.4f}   ln A = {np.log(L.prod()):.4f}")

# %%
def density_map(sim):
    return sim.fields(h=3.0, grid=[32, 28])["rho"]  # the engine's smooth-particle density on a mesh


snapshots = {0: (sim.wrapped_positions(), density_map(sim))}
times, S = [0.0], [s0]
for k in range(30):
    sim.step(50)
    times.append(sim.time)
    S.append(entropies(sim))
    if sim.step_count in (200, 600, 1500):
        snapshots[sim.step_count] = (sim.wrapped_positions(), density_map(sim))
times, S = np.array(times), np.array(S)
fig, axes = plt.subplots(1, 4, figsize=(14, 3.4), constrained_layout=True)
for ax, (step, (r, rho)) in zip(axes, snapshots.items()):
    im = ax.imshow(rho, origin="lower", extent=(0, L[0], 0, L[1]), vmin=0, vmax=1.3, cmap="Blues")
    ax.plot(r[:, 0], r[:, 1], "k.", ms=1)
    ax.set(title=f"t = {step * sim.dt:g}", xlabel="x", ylabel="y")
fig.colorbar(im, ax=axes[-1], label="mesh density")
plt.show()

# %% [markdown]
# The entropy climbs from $\ln(A/4)$ towards $\ln A$ within $t \approx 40$ and then stays
# there, fluctuating a little: a finer mesh sees more of the random occupation and ends lower.

# %%
fig, ax = plt.subplots(figsize=(7, 3.8))
for j, k in enumerate(MESHES):
    ax.plot(times, S[:, j] - s0[j], "o-", ms=3, label=fr"$S(t) - S(0)$, {k} x {k} cells")
    ax.axhline(np.log(4) - (k**2 - 1) / (2 * sim.n), color=f"C{j}", ls=":", lw=1,
               label=fr"$\ln 4 - ({k}^2-1)/2N$")
ax.axhline(np.log(4), color="k", ls="--", label=r"$\ln 4$")
ax.set(xlabel="time (h/c0)", ylabel=r"$\Delta S$ per particle ($k_B$ = 1)", title=f"free expansion, N = {sim.n}")
ax.legend(fontsize=8)
plt.show()
gain = S[-10:].mean(0) - s0
expected = np.log(4) - (np.array(MESHES) ** 2 - 1) / (2 * sim.n)
for k, g, e in zip(MESHES, gain, expected):
    print(f"{k} x {k} cells: entropy gained (mean of the last 10 samples) {g:.3f}; ln 4 - (k^2-1)/2N = {e:.3f}")

# %% [markdown]
# ## Running it backwards
#
# Now reverse the velocities after $n$ steps and take $n$ more. In exact arithmetic the gas
# would come back to the corner. In floating point, each step rounds; velocity Verlet is
# reversible only up to that round-off, and the expansion is chaotic: round-off errors grow
# like $e^{\lambda t}$. Short excursions come back; long ones do not.

# %%
def round_trip(steps):
    s = isomorph.Simulation(scene)
    start = s.positions
    s.step(steps)
    s.velocities = -s.velocities
    s.step(steps)
    d = s.positions - start
    d -= L * np.round(d / L)  # nearest image: the engine wraps positions into the box at list rebuilds
    error = float(np.max(np.abs(d)))
    return error, entropies(s)[0] - s0[0], s


trips = [200, 1000, 2000, 3200]
results = [round_trip(n) for n in trips]
errors = np.array([r[0] for r in results])
back_entropy = np.array([r[1] for r in results])
for n, (e, ds, _) in zip(trips, results):
    print(f"out {n:5d} steps and back: largest position error {e:.2e}, entropy left {ds:+.3f}")

# %% [markdown]
# ## The bit-reversible integrator
#
# Levesque and Verlet (1993) made the leapfrog exactly reversible by doing it in integers:
# positions and velocities live on a grid ($2^{-40}$ box lengths here), the accelerations are
# rounded onto it, and integer addition never rounds. The map is then a bijection whose
# inverse is itself with the velocities negated, so reversing them must bring back the start
# *bit for bit*, however chaotic the flow (`integrator: "reversible-leapfrog"`,
# `core/src/integrator/reversible.rs`; the study `papers/studies/reversible/` runs it to
# $10^4 + 10^4$ steps). The integers are made at the first step, which rounds the lattice onto
# the grid, so the start we return to is the state after that step.

# %%
reversible = scene.set("integrator", "reversible-leapfrog")


def exact_round_trip(steps):
    s = isomorph.Simulation(reversible)
    s.step(1)  # the positions on the integer grid
    start_r, start_v, start_s = s.positions, s.velocities, entropies(s)[0]
    s.step(steps)
    s.velocities = -s.velocities
    s.step(steps)
    d = s.positions - start_r
    d -= L * np.round(d / L)
    same_bits = bool(np.array_equal(s.positions, start_r) and np.array_equal(s.velocities, -start_v))
    return float(np.max(np.abs(d))), same_bits, entropies(s)[0] - start_s


exact = [exact_round_trip(n) for n in trips]
exact_errors = np.array([e[0] for e in exact])
for n, (e, same, ds) in zip(trips, exact):
    print(f"reversible leapfrog, out {n:5d} steps and back: largest position error {e:.1e}, "
          f"every bit of positions and velocities back: {same}, entropy left {ds:+.3f}")

fig, (a, b) = plt.subplots(1, 2, figsize=(11, 3.8))
FLOOR = 1e-17  # where an exact zero is drawn on the log axis
a.semilogy(np.array(trips) * sim.dt, np.maximum(errors, FLOOR), "o-", label="velocity Verlet (floating point)")
a.semilogy(np.array(trips) * sim.dt, np.maximum(exact_errors, FLOOR), "s--",
           label=f"reversible leapfrog (integers): exactly 0, drawn at {FLOOR:g}")
a.set(xlabel="time out before the reversal (h/c0)", ylabel="max |r(back) - r(start)| (lattice units)",
      title="return error after n steps out and n back")
a.legend(fontsize=8)
r_last = results[-1][2].wrapped_positions()
b.plot(r_last[:, 0], r_last[:, 1], "k.", ms=2)
b.set(xlim=(0, L[0]), ylim=(0, L[1]), xlabel="x", ylabel="y", aspect="equal",
      title=f"velocity Verlet: {trips[-1]} steps out and {trips[-1]} back")
plt.tight_layout()
plt.show()

# %% [markdown]
# ## What to take from this
#
# The equations are reversible and the integrator nearly so, but the entropy rises to about
# $\ln 4$ and stays: almost every microstate of the expanded gas leads forward to more
# expanded gas, and the rare ones that lead back into the corner must be hit with a precision
# that chaos (round-off growing exponentially) destroys: here an excursion of 2000 steps
# still comes back, one of 3200 steps (t = 160) no longer does. An integrator that never
# rounds (the integer leapfrog) brings every excursion back bit for bit: the failure to
# return is the amplification of round-off, not something in the equations.
# Irreversibility is a statement about coarse-grained states and unstable trajectories, not
# about the equations.

# %%
assert np.all(np.abs(s0 - np.log(L.prod() / 4)) < 0.01), (s0, np.log(L.prod() / 4))
assert np.all(np.abs(gain - expected) < 0.06), (gain, expected)
assert errors[0] < 1e-8 and abs(back_entropy[0]) < 1e-3, (errors[0], back_entropy[0])
assert errors[-1] > 1.0 and back_entropy[-1] > 0.5 * np.log(4), (errors, back_entropy)
assert np.all(np.diff(np.log10(np.maximum(errors, 1e-17)))[1:] > -1), errors
assert all(same for _, same, _ in exact) and np.all(exact_errors == 0.0), exact
assert np.all(np.abs([ds for _, _, ds in exact]) < 1e-12), exact
