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
# # 2. The embedded-atom twin: the same trajectory, until round-off grows
#
# Any barotropic SPAM fluid has an MD twin: the embedded-atom (EAM) potential
# $\Phi = \sum_i F_i(\rho_i)$ with $\rho_i = \sum_j m_j w(r_{ij})$ and the embedding
# $F_i = m_i\,e(\rho_i)$, where $e(\rho)$ is the specific energy of the equation of state
# ($de/d\rho = P/\rho^2$). Here $P = \rho^3 - \rho_0\rho^2$. The forces are the same
# mathematical expression, so the trajectories are the same; but the two engines sum the
# same terms in a different order, so they differ in the last bit of a few forces. In a
# chaotic system such a difference does not stay small: it grows like $e^{\lambda t}$, with
# $\lambda$ the largest Lyapunov exponent.

# %%
import matplotlib.pyplot as plt
import numpy as np

import isomorph

report = isomorph.compare("eam", set={"n": 256, "steps": 4000})
print(report["engines"][0])
print(report["engines"][1])
print({k: report[k] for k in ("n_particles", "identical_steps", "force_max_relative_difference_t0",
                              "separation_growth_rate", "lyapunov_exponent", "lyapunov_uncertainty",
                              "agreement_time_1e_8", "energy_offset")})

# %% [markdown]
# `separation` is the largest distance between a particle of the SPAM twin and the same
# particle of the MD twin at each sample. The Lyapunov exponent was measured independently on
# the MD twin alone (Benettin's method: a copy displaced by $10^{-8}$, renormalised every 20
# steps).

# %%
sep = np.array(report["separation"])
t, d = sep[:, 0], sep[:, 1]
lam = report["lyapunov_exponent"]
grow = (d > 1e-12) & (d < 1e-4)
t0 = t[grow][0]
fig, ax = plt.subplots(figsize=(7, 4.2))
ax.semilogy(t[d > 0], d[d > 0], ".", ms=3, label="max |r_SPAM - r_MD| (lattice units)")
ax.semilogy(t, d[grow][0] * np.exp(lam * (t - t0)), "--",
            label=fr"$e^{{\lambda t}}$, $\lambda$ = {lam:.3f} (Benettin, MD alone)")
ax.axhline(1e-8, color="grey", lw=0.8)
ax.text(t[-1], 1.5e-8, "1e-8", ha="right", fontsize=8)
ax.set(xlabel="time (units of h/c0)", ylabel="separation of the twins", ylim=(1e-16, 30),
       title=f"EAM twin, N = {report['n_particles']}: round-off grows at the Lyapunov rate")
ax.legend(fontsize=8)
plt.show()

# %% [markdown]
# The separation starts at one unit in the last place ($\sim 10^{-15}$), grows with the fitted
# rate below, and saturates at the size of the system when the twins have become two
# unrelated, equally valid, trajectories of the same fluid.

# %%
rate = report["separation_growth_rate"]
print(f"separation grows at {rate:.3f} per unit time; Lyapunov exponent {lam:.3f} +- {report['lyapunov_uncertainty']:.3f}")
print(f"twins agree to 1e-8 until t = {report['agreement_time_1e_8']:.0f}, "
      f"{report['agreement_time_1e_8'] * lam:.1f} Lyapunov times")
print(f"the energies stay equal to the integrator's accuracy: offset {report['energy_offset']:.2e} "
      f"of {report['energy_md']:.3f}, "
      f"drifts {report['md_relative_energy_drift']:.1e} (MD) and {report['spam_relative_energy_drift']:.1e} (SPAM)")

# %% [markdown]
# ## What to take from this
#
# The EAM twin is the same dynamics as SPAM, but "the same" in floating point only lasts
# while a one-ulp difference stays invisible: it grows by $e$ every $1/\lambda$ time units,
# so the twins agree for about $\ln(10^{-8}/10^{-16})/\lambda \approx 18/\lambda$ and then
# part. Predicting one trajectory beyond a few tens of Lyapunov times is impossible in
# principle; what both twins still agree on are the averages (energy, pressure, fields).

# %%
assert report["force_max_relative_difference_t0"] < 1e-14
assert report["identical_steps"] < report["steps"], "the EAM twins differ in round-off"
assert rate is not None and abs(rate - lam) < 0.2 * lam, (rate, lam)
assert 0.05 < lam < 0.5, lam
assert d[-1] > 1e-3, "the separation has grown to a visible size"
assert abs(report["energy_offset"]) < 1e-4 * abs(report["energy_md"]), "no offset: F = m e(rho) counts the self term"
