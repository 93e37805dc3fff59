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
# # 1. The Lucy twin: one trajectory, two theories
#
# Smooth-particle applied mechanics (SPAM) treats a fluid as a continuum: each particle carries
# a density $\rho_i = \sum_j m_j w(r_{ij})$ (the Lucy weight function $w$, range $h$) and moves
# under the pressure gradient
# $\ddot r_i = -\sum_j m_j \left(P_i/\rho_i^2 + P_j/\rho_j^2\right) \nabla_i w(r_{ij})$.
# With the equation of state $P = \rho^2/2$ the bracket is $1/2 + 1/2 = 1$ whatever the
# densities are, and the SPAM equation of motion becomes molecular dynamics with the pair
# potential $\phi(r) = m^2 w(r)$. The two engines of isomorph compute these two different
# things (a density sum and an equation of state, or a pair force) and we check that they
# produce **the same numbers, bit for bit**.

# %%
import matplotlib.pyplot as plt
import numpy as np

import isomorph

scene = isomorph.Scene.builtin("lucy").with_overrides({"n": 400, "temperature": 0.2})
print(scene)
md = isomorph.Simulation(scene, engine="md")
spam = isomorph.Simulation(scene, engine="spam")
print(md.description)
print(spam.description)

# %% [markdown]
# Step both in chunks of 20 steps and compare the raw bits of every position and velocity
# after each chunk (`view(np.uint64)` compares the IEEE-754 representations, so `-0.0` and
# `0.0`, or two NaNs, would count as different).

# %%
def same_bits(a, b):
    return bool(np.array_equal(a.view(np.uint64), b.view(np.uint64)))


chunks, identical = 10, []
for _ in range(chunks):
    md.step(20)
    spam.step(20)
    identical.append(same_bits(md.positions, spam.positions) and same_bits(md.velocities, spam.velocities))
print(f"after each of {chunks} chunks of 20 steps, positions and velocities identical: {identical}")

fig, ax = plt.subplots(figsize=(5.5, 5))
ax.scatter(*spam.wrapped_positions().T, s=40, c=spam.density, cmap="viridis", label="SPAM (colour: density)")
ax.scatter(*md.wrapped_positions().T, s=4, c="k", label="MD")
ax.set(xlabel="x (lattice units)", ylabel="y (lattice units)", title=f"t = {md.time:g}: MD dots on SPAM discs")
ax.set_aspect("equal")
ax.legend(loc="upper right", fontsize=8)
plt.show()

# %% [markdown]
# ## The energy offset
#
# The trajectories are the same, the energies are not: SPAM's internal energy
# $\sum_i m_i P_i/\rho_i$ counts each particle's own contribution $m_i w(0)$ to its density,
# which a pair potential has no place for. With $P = \rho^2/2$ the offset is
# $E_{SPAM} - E_{MD} = \sum_i m_i^2 w(0)/2$, a constant.

# %%
h_md, h_spam = md.thermo_history(), spam.thermo_history()
w0 = float(isomorph.lucy_kernel(0.0, h=scene["model.h"], dimension=2)[0])
expected_offset = float(np.sum(md.masses**2)) * w0 / 2
offset = h_spam["total"] - h_md["total"]

fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.8))
a.plot(h_md["time"], h_md["total"], label="MD: kinetic + pair potential")
a.plot(h_spam["time"], h_spam["total"] - expected_offset, "--", label=r"SPAM: kinetic + internal $-\ \sum m^2 w(0)/2$")
a.set(xlabel="time (units of h/c0)", ylabel="total energy", title="the two energies, offset removed")
a.legend(fontsize=8)
b.plot(h_md["time"], offset / expected_offset - 1, "o-")
b.set(xlabel="time (units of h/c0)", ylabel=r"$(E_{SPAM}-E_{MD})\,/\,(\sum m^2 w(0)/2) - 1$", title="the offset is constant")
plt.tight_layout()
plt.show()
print(f"offset {offset[-1]:.12g}, predicted {expected_offset:.12g}")

# %% [markdown]
# The command `isomorph compare lucy` does the same as a report; the package returns what
# `--json` prints.

# %%
report = isomorph.compare("lucy", scene=scene.set("steps", 200))
print({k: report[k] for k in ("identical_steps", "steps", "energy_offset", "energy_offset_expected",
                              "force_max_relative_difference_t0")})

# %% [markdown]
# ## Why is the bracket exactly 1/2 in floating point?
#
# The SPAM engine really computes $P_i = 0.5\,\rho_i\,\rho_i$ and then $P_i/(\rho_i\rho_i)$;
# it does not know the answer is $1/2$. In IEEE-754 arithmetic multiplying by $0.5$ only
# changes the exponent (exact, barring underflow), so $P = \tfrac12\,\mathrm{fl}(\rho\rho)$
# exactly, and the division is the correctly rounded value of the exact quotient $1/2$, which
# is representable: the result is exactly $0.5$ for every density. A coefficient that is not
# a power of two, $P = \rho^2/3$, is rounded twice, and the quotient often lands one unit in
# the last place away from $\mathrm{fl}(1/3)$: such a twin would part from its MD partner in
# the first step.

# %%
def bracket(rho, coefficient):
    # what the SPAM engine computes: P = coefficient * rho * rho (as core/src/eos writes it), then P / (rho * rho)
    return (coefficient * rho * rho) / (rho * rho)


rho = spam.density
half = bracket(rho, 0.5)
third = bracket(rho, 1 / 3)
print(f"P/rho^2 with P = rho^2/2: {np.count_nonzero(half != 0.5)} of {rho.size} differ from 0.5")
print(f"P/rho^2 with P = rho^2/3: {np.count_nonzero(third != 1 / 3)} of {rho.size} differ from 1/3")
rng = np.random.default_rng(1)
many = rng.uniform(0.1, 10, 100_000)
misses_half = np.count_nonzero(bracket(many, 0.5) != 0.5)
misses_third = np.count_nonzero(bracket(many, 1 / 3) != 1 / 3)
print(f"{many.size} random densities: {misses_half} misses for 1/2, {misses_third} for 1/3")

# %% [markdown]
# ## What to take from this
#
# The continuum equations of SPAM with $P = \rho^2/2$ *are* molecular dynamics with
# $\phi = m^2 w$: not approximately, but to the last bit, because the one place the two
# computations could differ (the bracket $P/\rho^2$) is exact in floating point for a factor
# $1/2$. The energies differ only by the constant self-energy $\sum m^2 w(0)/2$, which is
# bookkeeping: it never produces a force.

# %%
assert all(identical), identical
assert report["identical_steps"] == report["steps"] == 200 and report["first_difference_step"] is None
assert np.allclose(offset, expected_offset, rtol=1e-12, atol=0)
assert np.count_nonzero(half != 0.5) == 0 and misses_half == 0
assert misses_third > 1000, misses_third
