"""Linear stability of the conduction state between rigid isothermal plates (Chebyshev collocation).

Two problems, both 2D rolls with horizontal wavenumber k, both with no-slip isothermal walls at
z = 0 (hot) and z = L (cold):

* Boussinesq (Chandrasekhar 1961, ch. II): marginal states (exchange of stabilities) solve

      (D^2 - k^2)^2 W = Ra k^2 Theta,   (D^2 - k^2) Theta = -W,   W = DW = Theta = 0 at the walls,

  a generalised eigenvalue problem for Ra at each k (lengths in units of L). Its minimum over k
  is Ra_c = 1707.76 at k L = 3.117.

* Fully compressible ideal gas with the SPAM engine's constitutive laws (README "Continuum
  SPAM"): P = R rho T with R = k/m = 1, e = c_v T with c_v = 1/(gamma - 1) (gamma = 2: c_v = 1,
  c_p = 2), constant dynamic viscosity eta and bulk viscosity eta_V with the 2D stress
  tau = eta (grad v + grad v^T - I div v) + eta_V I div v (so div tau = eta lap v + eta_V grad div v),
  constant conductivity kappa, gravity -g z. Base state: T0 = T_b - (Delta T) z/L (exact
  conduction profile for constant kappa), hydrostatic P0 = rho0 T0, dP0/dz = -rho0 g, scaled so
  the mean density over the layer is rho_m. Perturbations exp(i k x + s t) of (rho, u, w, T)
  satisfy (u = i u_hat makes the system real)

      s rho  = -rho0 (-k u_hat + Dw) - w D rho0
      rho0 s u_hat = -k P + eta (D^2 - k^2) u_hat + eta_V k (-k u_hat + Dw)
      rho0 s w = -D P + eta (D^2 - k^2) w + eta_V D(-k u_hat + Dw) - g rho
      rho0 c_v (s T + w DT0) = -P0 (-k u_hat + Dw) + kappa (D^2 - k^2) T,    P = rho0 T + T0 rho

  with u_hat = w = T = 0 at both walls (no condition on rho). Viscous heating is quadratic in the
  perturbation about a fluid at rest, so it drops out. This is a generalised eigenvalue problem
  A x = s B x; the growth rate is the largest real part of its finite eigenvalues.

Units for the compressible problem: lengths L, temperatures T_m = (T_b + T_t)/2, densities rho_m,
speeds sqrt(R T_m), times L/sqrt(R T_m). Dimensionless groups (`CompressibleCase`):

    epsilon = Delta T / T_m,  G = g L/(R T_m),  mu = eta/(rho_m L sqrt(R T_m)),  kc = kappa/(R rho_m L sqrt(R T_m))

and the usual Rayleigh and Prandtl numbers with nu = eta/rho_m, D_T = kappa/(rho_m c_p),
alpha = 1/T_m:  Ra = g alpha Delta T L^3/(nu D_T) = G epsilon c_p/(mu kc),  Pr = nu/D_T = mu c_p/kc.
(With c_v in D_T instead, Ra_v = Ra c_v/c_p = Ra/gamma; the Boussinesq limit of the compressible
equations is the c_p one, which `test_linear_stability.py` checks.)

Optionally (`CompressibleCase.lattice_stiffness`), the momentum equation gets the stress of a shear
modulus G_s = lattice_stiffness * P0(z) acting on the displacement xi (s xi = v, xi = 0 at the walls):
a Kelvin-Voigt model of a SPAM particle lattice under pressure, which is elastic (NOTES.md 4.2).

Run it for the numbers of NOTES.md:  python linear_stability.py [--json]
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import asdict, dataclass, replace

import numpy as np
import scipy.linalg
import scipy.optimize


# ---------------------------------------------------------------------------------------------
# Chebyshev collocation on [0, 1]


def chebyshev(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Lobatto points z_j = (1 - cos(pi j/n))/2 on [0, 1] (z_0 = 0) and the first-derivative
    matrix there (Trefethen, Spectral Methods in MATLAB, cheb.m, mapped by z = (1 - x)/2)."""
    j = np.arange(n + 1)
    x = np.cos(np.pi * j / n)
    c = np.where((j == 0) | (j == n), 2.0, 1.0) * (-1.0) ** j
    dx = x[:, None] - x[None, :]
    d = np.outer(c, 1.0 / c) / (dx + np.eye(n + 1))
    d -= np.diag(d.sum(axis=1))
    return (1.0 - x) / 2.0, -2.0 * d


def clenshaw_curtis_weights(n: int) -> np.ndarray:
    """Quadrature weights on the points of `chebyshev(n)` for integrals over [0, 1]."""
    theta = np.pi * np.arange(n + 1) / n
    w = np.zeros(n + 1)
    v = np.ones(n - 1)
    if n % 2 == 0:
        w[0] = w[n] = 1.0 / (n * n - 1)
        for k in range(1, n // 2):
            v -= 2.0 * np.cos(2 * k * theta[1:-1]) / (4 * k * k - 1)
        v -= np.cos(n * theta[1:-1]) / (n * n - 1)
    else:
        w[0] = w[n] = 1.0 / (n * n)
        for k in range(1, (n - 1) // 2 + 1):
            v -= 2.0 * np.cos(2 * k * theta[1:-1]) / (4 * k * k - 1)
    w[1:-1] = 2.0 * v / n
    return w / 2.0  # [-1, 1] -> [0, 1]


# ---------------------------------------------------------------------------------------------
# Boussinesq


def boussinesq_critical_rayleigh_at(k: float, n: int = 40) -> float:
    """The smallest marginal Rayleigh number of rigid-rigid Boussinesq rolls of wavenumber k
    (in units of 1/L). Unknowns (W, Theta) on the n + 1 points; W's equation is fourth order, so
    its rows at the two ends and next to them carry W = 0 and DW = 0."""
    _, d = chebyshev(n)
    m = n + 1
    eye = np.eye(m)
    lap = d @ d - k * k * eye
    a = np.zeros((2 * m, 2 * m))
    b = np.zeros((2 * m, 2 * m))
    a[:m, :m] = lap @ lap
    b[:m, m:] = k * k * eye
    a[m:, m:] = lap
    a[m:, :m] = eye
    # Boundary rows: W = 0 and DW = 0 at both ends (replacing the rows at j = 0, 1, n-1, n);
    # Theta = 0 at both ends.
    for row, bc in ((0, eye[0]), (1, d[0]), (m - 2, d[-1]), (m - 1, eye[-1])):
        a[row] = 0.0
        b[row] = 0.0
        a[row, :m] = bc
    for row, bc in ((m, eye[0]), (2 * m - 1, eye[-1])):
        a[row] = 0.0
        b[row] = 0.0
        a[row, m:] = bc
    values = scipy.linalg.eigvals(a, b)
    values = values[np.isfinite(values)]
    real = values[(np.abs(values.imag) < 1e-6 * np.abs(values)) & (values.real > 0)].real
    return float(real.min())


def minimise_over_k(ra_of_k, bracket=(2.0, 3.117, 4.5)) -> tuple[float, float]:
    """(k_c, Ra_c): the minimum of a neutral curve Ra(k)."""
    result = scipy.optimize.minimize_scalar(ra_of_k, bracket=bracket, tol=1e-10)
    return float(result.x), float(result.fun)


# ---------------------------------------------------------------------------------------------
# Compressible ideal gas


@dataclass(frozen=True)
class CompressibleCase:
    """A layer in the units of the module docstring."""

    epsilon: float  # Delta T / T_m
    gravity: float  # G = g L/(R T_m)
    mu: float  # eta/(rho_m L sqrt(R T_m))
    kc: float  # kappa/(R rho_m L sqrt(R T_m))
    gamma: float = 2.0
    mu_bulk: float = 0.0
    # A lattice shear modulus G_s = lattice_stiffness * P0(z) (units rho_m T_m), which a SPAM
    # particle lattice under pressure has (NOTES.md: a shear wave in the ideal gas oscillates):
    # the stress G_s (grad xi + grad xi^T - I div xi) of the displacement xi, s xi = v.
    lattice_stiffness: float = 0.0

    @property
    def c_v(self) -> float:
        return 1.0 / (self.gamma - 1.0)

    @property
    def c_p(self) -> float:
        return self.gamma / (self.gamma - 1.0)

    @property
    def rayleigh(self) -> float:
        """Ra = g alpha Delta T L^3/(nu D_T), D_T = kappa/(rho_m c_p), nu = eta/rho_m, alpha = 1/T_m."""
        return self.gravity * self.epsilon * self.c_p / (self.mu * self.kc)

    @property
    def rayleigh_cv(self) -> float:
        """The same with D_T = kappa/(rho_m c_v)."""
        return self.rayleigh * self.c_v / self.c_p

    @property
    def prandtl(self) -> float:
        return self.mu * self.c_p / self.kc

    @property
    def adiabatic_ratio(self) -> float:
        """The adiabatic gradient g/c_p over the imposed gradient Delta T/L."""
        return self.gravity / (self.c_p * self.epsilon)

    def at_rayleigh(self, ra: float) -> "CompressibleCase":
        """The same epsilon, G, gamma, Pr (and eta_V/eta) at Rayleigh number ra: the diffusivities
        scale together as 1/sqrt(Ra)."""
        pr = self.prandtl
        mu = math.sqrt(self.gravity * self.epsilon * pr / ra)
        return replace(self, mu=mu, kc=mu * self.c_p / pr, mu_bulk=self.mu_bulk * mu / self.mu)

    @classmethod
    def from_spam(
        cls, *, height, t_bottom, t_top, g, eta, kappa, rho_mean=1.0, gamma=2.0, eta_bulk=0.0
    ) -> "CompressibleCase":
        """From the dimensional parameters of a SPAM scene (R = 1)."""
        t_m = 0.5 * (t_bottom + t_top)
        scale = rho_mean * height * math.sqrt(t_m)
        return cls(
            epsilon=(t_bottom - t_top) / t_m,
            gravity=g * height / t_m,
            mu=eta / scale,
            kc=kappa / scale,
            gamma=gamma,
            mu_bulk=eta_bulk / scale,
        )


def base_state(case: CompressibleCase, z: np.ndarray, weights: np.ndarray):
    """T0, rho0, P0 and their z derivatives at the points z, mean density 1. With
    T0 = T_b - epsilon z, hydrostatic balance gives P0 ~ T0^(G/epsilon), rho0 ~ T0^(G/epsilon - 1)."""
    t_b = 1.0 + 0.5 * case.epsilon
    t0 = t_b - case.epsilon * z
    dt0 = -case.epsilon * np.ones_like(z)
    if case.epsilon > 0.0:
        shape = (t0 / t_b) ** (case.gravity / case.epsilon - 1.0)
        dshape = -(case.gravity - case.epsilon) * shape / t0
    else:
        shape = np.exp(-case.gravity * z)
        dshape = -case.gravity * shape
    norm = float(weights @ shape)
    rho0, drho0 = shape / norm, dshape / norm
    return t0, dt0, rho0, drho0, rho0 * t0


def compressible_matrices(case: CompressibleCase, k: float, n: int):
    """A and B of A x = s B x for x = (rho, u_hat, w, T) on the n + 1 points, and with a lattice
    stiffness also the displacements (xi_hat, xi_w), s xi = v, zero at the walls."""
    z, d = chebyshev(n)
    t0, dt0, rho0, drho0, p0 = base_state(case, z, clenshaw_curtis_weights(n))
    m = n + 1
    eye = np.eye(m)
    d2 = d @ d
    lap = d2 - k * k * eye
    diag = np.diag
    mu, mub, kc, g, cv = case.mu, case.mu_bulk, case.kc, case.gravity, case.c_v
    elastic = case.lattice_stiffness > 0.0
    fields = 6 if elastic else 4
    R, U, W, T, XU, XW = (slice(i * m, (i + 1) * m) for i in range(6))
    a = np.zeros((fields * m, fields * m))
    b = np.zeros((fields * m, fields * m))
    # Continuity.
    b[R, R] = eye
    a[R, U] = k * diag(rho0)
    a[R, W] = -diag(rho0) @ d - diag(drho0)
    # Pressure perturbation P = rho0 T + T0 rho; its z derivative.
    p_rho, p_t = diag(t0), diag(rho0)
    dp_rho = diag(dt0) + diag(t0) @ d
    dp_t = diag(drho0) + diag(rho0) @ d
    # x momentum (for u_hat).
    b[U, U] = diag(rho0)
    a[U, R] = -k * p_rho
    a[U, T] = -k * p_t
    a[U, U] = mu * lap - mub * k * k * eye
    a[U, W] = mub * k * d
    # z momentum.
    b[W, W] = diag(rho0)
    a[W, R] = -dp_rho - g * eye
    a[W, T] = -dp_t
    a[W, W] = mu * lap + mub * d2
    a[W, U] = -mub * k * d
    # Energy.
    b[T, T] = cv * diag(rho0)
    a[T, W] = -cv * diag(rho0 * dt0) - diag(p0) @ d
    a[T, U] = k * diag(p0)
    a[T, T] = kc * lap
    if elastic:
        # div of G (grad xi + grad xi^T - I div xi), G = G(z): for (xi_hat, xi_w) as for (u_hat, w),
        # x: G (D^2 - k^2) xi_hat + G' (D xi_hat + k xi_w);  z: G (D^2 - k^2) xi_w + G' (D xi_w + k xi_hat).
        gs = case.lattice_stiffness * p0
        dgs = case.lattice_stiffness * (drho0 * t0 + rho0 * dt0)
        b[XU, XU] = eye
        a[XU, U] = eye
        b[XW, XW] = eye
        a[XW, W] = eye
        a[U, XU] = diag(gs) @ lap + diag(dgs) @ d
        a[U, XW] = k * diag(dgs)
        a[W, XW] = diag(gs) @ lap + diag(dgs) @ d
        a[W, XU] = k * diag(dgs)
    # No slip, fixed temperature: u_hat = w = T = 0 at z = 0 and z = 1 (and xi = 0 there).
    for block in (U, W, T, XU, XW)[:fields - 1]:
        for j in (0, m - 1):
            row = block.start + j
            a[row] = 0.0
            b[row] = 0.0
            a[row, block.start + j] = 1.0
    return a, b


def compressible_spectrum(case: CompressibleCase, k: float, n: int = 48) -> np.ndarray:
    """The finite eigenvalues s (growth rates, units sqrt(R T_m)/L), largest real part first."""
    a, b = compressible_matrices(case, k, n)
    values = scipy.linalg.eigvals(a, b)
    keep = np.isfinite(values) & (np.abs(values) < 1e6)
    if case.lattice_stiffness > 0.0:
        # With displacements, every static deformation is an s = 0 mode (continuity then fixes
        # rho only up to a function of z); they are not motions of the fluid.
        keep &= np.abs(values) > 1e-9
    values = values[keep]
    return values[np.argsort(-values.real)]


def compressible_growth_rate(case: CompressibleCase, k: float, n: int = 48) -> complex:
    """The eigenvalue with the largest real part."""
    return complex(compressible_spectrum(case, k, n)[0])


def compressible_mode(case: CompressibleCase, k: float, n: int = 48):
    """The fastest-growing mode: (s, z, fields) with fields = {"rho", "u", "w", "T"} on the
    Chebyshev points z, scaled to max |w| = 1 and made real. The physical perturbation is
    rho cos(kx), -u sin(kx), w cos(kx), T cos(kx) (u = i u_hat)."""
    a, b = compressible_matrices(case, k, n)
    values, vectors = scipy.linalg.eig(a, b)
    ok = np.isfinite(values) & (np.abs(values) < 1e6)
    index = np.flatnonzero(ok)[np.argmax(values[ok].real)]
    vector = vectors[:, index]
    m = n + 1
    w = vector[2 * m : 3 * m]
    vector = vector / w[np.argmax(np.abs(w))]
    z, _ = chebyshev(n)
    fields = {name: vector[i * m : (i + 1) * m].real for i, name in enumerate(("rho", "u", "w", "T"))}
    return complex(values[index]), z, fields


def interpolate(z_nodes: np.ndarray, values: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Barycentric interpolation from the Chebyshev points of `chebyshev` to z in [0, 1]."""
    n = len(z_nodes) - 1
    weights = (-1.0) ** np.arange(n + 1) * np.where((np.arange(n + 1) == 0) | (np.arange(n + 1) == n), 0.5, 1.0)
    diff = z[:, None] - z_nodes[None, :]
    exact = np.isclose(diff, 0.0, atol=1e-14)
    diff[exact] = 1.0
    terms = weights / diff
    result = (terms @ values) / terms.sum(axis=1)
    rows, cols = np.nonzero(exact)
    result[rows] = values[cols]
    return result


def compressible_critical_rayleigh_at(case: CompressibleCase, k: float, n: int = 48) -> float:
    """The Rayleigh number at which the growth rate of wavenumber k crosses zero, at the case's
    epsilon, G, gamma and Pr (the diffusivities varied together)."""

    def rate(log_ra: float) -> float:
        return compressible_growth_rate(case.at_rayleigh(math.exp(log_ra)), k, n).real

    lo, hi = math.log(300.0), math.log(3.0e5)
    if rate(hi) <= 0.0:
        return math.inf  # stable at every Ra tried (e.g. a subadiabatic layer)
    return math.exp(scipy.optimize.brentq(rate, lo, hi, xtol=1e-10))


def compressible_critical(case: CompressibleCase, n: int = 48) -> tuple[float, float]:
    """(k_c, Ra_c) of the case's neutral curve."""
    return minimise_over_k(lambda k: compressible_critical_rayleigh_at(case, k, n))


# ---------------------------------------------------------------------------------------------
# The cases of NOTES.md


def describe(case: CompressibleCase) -> dict:
    return {
        **asdict(case),
        "Ra_cp": case.rayleigh,
        "Ra_cv": case.rayleigh_cv,
        "Pr_cp": case.prandtl,
        "Pr_cv": case.prandtl * case.c_v / case.c_p,
        "Delta_T_over_T": case.epsilon,
        "L_g_over_T": case.gravity,
        "adiabatic_gradient_over_imposed": case.adiabatic_ratio,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--n", type=int, default=48, help="Chebyshev degree of the compressible problem")
    parser.add_argument("--spam", type=str, default=None, help="a JSON object of from_spam keywords")
    args = parser.parse_args()
    report: dict = {}
    kc, rac = minimise_over_k(boussinesq_critical_rayleigh_at)
    report["boussinesq"] = {"k_c": kc, "Ra_c": rac, "Ra_at_k_pi": boussinesq_critical_rayleigh_at(math.pi)}
    if args.spam:
        case = CompressibleCase.from_spam(**json.loads(args.spam))
        k_c, ra_c = compressible_critical(case, args.n)
        ra_pi = compressible_critical_rayleigh_at(case, math.pi, args.n)
        report["compressible"] = {
            "case": describe(case),
            "k_c": k_c,
            "Ra_c": ra_c,
            "Ra_c_at_k_pi": ra_pi,
            "Ra_cv_at_k_pi": ra_pi * case.c_v / case.c_p,
            "shift_from_boussinesq_at_k_pi": ra_pi / report["boussinesq"]["Ra_at_k_pi"] - 1.0,
        }
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        for key, value in report.items():
            print(key, json.dumps(value, indent=2))


if __name__ == "__main__":
    main()
