"""Dedalus 3 eigenvalue problems: the outside check of linear_stability.py.

The same two problems as linear_stability.py, posed in Dedalus's own tau formulation (first-order
reduction, taus lifted to the first-derivative basis, ChebyshevT in z) rather than our collocation:

* Boussinesq rigid-rigid rolls, in Dedalus's free-fall units (kappa = (Ra Pr)^-1/2,
  nu = (Ra/Pr)^-1/2): the growth rate s(Ra) at k, whose zero crossing is Ra_c(k).
* The compressible ideal gas of linear_stability.py (P = rho T, e = c_v T, constant eta, kappa,
  2D traceless stress, gravity; conduction base state T0 linear, rho0 hydrostatic), in the units
  of that module (L, T_m, rho_m, sqrt(T_m)).

    PY=$(bash setup_dedalus.sh | tail -n 1); OMP_NUM_THREADS=1 $PY dedalus_evp.py [--json]

prints Ra_c at k = pi and at the minimum for both, with linear_stability.py's values beside them.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import time

import numpy as np
import scipy.optimize

import dedalus.public as d3

import linear_stability as ls

logging.getLogger("dedalus").setLevel(logging.WARNING)
logging.getLogger("subsystems").setLevel(logging.WARNING)
logging.getLogger("solvers").setLevel(logging.WARNING)


def _largest_finite(values: np.ndarray, limit: float = 1e5) -> complex:
    values = values[np.isfinite(values) & (np.abs(values) < limit)]
    return complex(values[np.argmax(values.real)])


def boussinesq_growth_rate(rayleigh: float, k: float, nz: int = 32, prandtl: float = 1.0) -> complex:
    """Largest growth rate (units of the free-fall time) of rigid-rigid Boussinesq rolls."""
    coord = d3.Coordinate("z")
    dist = d3.Distributor(coord, dtype=np.complex128)
    zb = d3.ChebyshevT(coord, size=nz, bounds=(0, 1))
    s = dist.Field(name="s")
    names = ("p", "b", "u", "w")
    p, b, u, w = (dist.Field(name=n, bases=zb) for n in names)
    taus = {n: dist.Field(name=n) for n in ("tp", "tb1", "tb2", "tu1", "tu2", "tw1", "tw2")}
    lift = lambda a: d3.Lift(a, zb.derivative_basis(1), -1)  # noqa: E731
    dz = lambda a: d3.Differentiate(a, coord)  # noqa: E731
    kappa = (rayleigh * prandtl) ** -0.5
    nu = (rayleigh / prandtl) ** -0.5
    ns = {"s": s, "p": p, "b": b, "u": u, "w": w, "k": k, "kappa": kappa, "nu": nu, "lift": lift, "dz": dz, **taus}
    ns["bz"] = dz(b) + lift(taus["tb1"])
    ns["uz"] = dz(u) + lift(taus["tu1"])
    ns["wz"] = dz(w) + lift(taus["tw1"])
    problem = d3.EVP([p, b, u, w, *taus.values()], eigenvalue=s, namespace=ns)
    problem.add_equation("1j*k*u + wz + tp = 0")
    problem.add_equation("s*b - kappa*(dz(bz) - k**2*b) + lift(tb2) - w = 0")
    problem.add_equation("s*u - nu*(dz(uz) - k**2*u) + 1j*k*p + lift(tu2) = 0")
    problem.add_equation("s*w - nu*(dz(wz) - k**2*w) + dz(p) - b + lift(tw2) = 0")
    for side in ("z=0", "z=1"):
        for f in ("b", "u", "w"):
            problem.add_equation(f"{f}({side}) = 0")
    problem.add_equation("integ(p) = 0")
    solver = problem.build_solver()
    solver.solve_dense(solver.subproblems[0])
    return _largest_finite(solver.eigenvalues)


def compressible_growth_rate(case: ls.CompressibleCase, k: float, nz: int = 32) -> complex:
    """Largest growth rate (units sqrt(T_m)/L) of the compressible problem of linear_stability.py,
    posed here in (P, u, w, T) rather than (rho, u, w, T): with P = rho T, continuity and the
    energy equation give  DP/Dt = -gamma P div v + (gamma - 1) kappa lap T  (c_v = 1/(gamma - 1)),
    and the buoyancy is -g rho = -g (P - rho0 T)/T0. (In (rho, u, w, T) this tau formulation has
    spurious eigenvalues; see NOTES.md.)"""
    coord = d3.Coordinate("z")
    dist = d3.Distributor(coord, dtype=np.complex128)
    zb = d3.ChebyshevT(coord, size=nz, bounds=(0, 1))
    z = dist.local_grid(zb)
    s = dist.Field(name="s")
    P, u, w, T = (dist.Field(name=n, bases=zb) for n in ("P", "u", "w", "T"))
    taus = {n: dist.Field(name=n) for n in ("tu1", "tu2", "tw1", "tw2", "tT1", "tT2")}
    # Base state, set on Dedalus's grid from its closed form (hydrostatic: dP0/dz = -g rho0) and
    # normalised to mean density 1 by Dedalus's own integral. (Each NCC is its own field:
    # fields returned by evaluate() can share their output buffer with a later evaluation.)
    t_b = 1.0 + 0.5 * case.epsilon
    t0 = t_b - case.epsilon * z
    if case.epsilon > 0:
        shape = (t0 / t_b) ** (case.gravity / case.epsilon - 1.0)
    else:
        shape = np.exp(-case.gravity * z) + 0.0 * z
    unit = dist.Field(name="unit", bases=zb)
    unit["g"] = shape
    shape = shape / d3.Integrate(unit, coord).evaluate()["g"].ravel()[0].real
    dz = lambda a: d3.Differentiate(a, coord)  # noqa: E731

    def ncc(name, values):
        field = dist.Field(name=name, bases=zb)
        field["g"] = values
        return field

    T0, invT0, rho0, P0 = ncc("T0", t0), ncc("invT0", 1.0 / t0), ncc("rho0", shape), ncc("P0", shape * t0)
    dP0 = ncc("dP0", -case.gravity * shape)
    rho0_over_T0 = ncc("rho0_over_T0", shape / t0)
    rho0_dT0 = ncc("cv_rho0_dT0", -case.c_v * case.epsilon * shape)
    lift = lambda a: d3.Lift(a, zb.derivative_basis(1), -1)  # noqa: E731
    ns = {
        "dP0": dP0, "rho0_over_T0": rho0_over_T0, "cv_rho0_dT0": rho0_dT0,
        "s": s, "P": P, "u": u, "w": w, "T": T, "rho0": rho0, "P0": P0, "invT0": invT0, "k": k,
        "mu": case.mu, "mub": case.mu_bulk, "kc": case.kc, "g": case.gravity, "cv": case.c_v, "gamma": case.gamma,
        "lift": lift, "dz": dz, **taus,
    }
    ns["uz"] = dz(u) + lift(taus["tu1"])
    ns["wz"] = dz(w) + lift(taus["tw1"])
    ns["Tz"] = dz(T) + lift(taus["tT1"])
    ns["div"] = 1j * k * u + ns["wz"]
    ns["lapT"] = dz(ns["Tz"]) - k**2 * T
    problem = d3.EVP([P, u, w, T, *taus.values()], eigenvalue=s, namespace=ns)
    problem.add_equation("s*P + dP0*w + gamma*P0*div - (gamma - 1)*kc*lapT = 0")
    bulk_u, bulk_w = (" - mub*1j*k*div", " - mub*dz(div)") if case.mu_bulk else ("", "")
    problem.add_equation(f"s*(rho0*u) + 1j*k*P - mu*(dz(uz) - k**2*u){bulk_u} + lift(tu2) = 0")
    problem.add_equation(
        f"s*(rho0*w) + dz(P) + g*(invT0*P) - g*(rho0_over_T0*T) - mu*(dz(wz) - k**2*w){bulk_w} + lift(tw2) = 0"
    )
    problem.add_equation("cv*s*(rho0*T) + cv_rho0_dT0*w + P0*div - kc*lapT + lift(tT2) = 0")
    for side in ("z=0", "z=1"):
        for f in ("u", "w", "T"):
            problem.add_equation(f"{f}({side}) = 0")
    solver = problem.build_solver()
    solver.solve_dense(solver.subproblems[0])
    return _largest_finite(solver.eigenvalues)


def boussinesq_critical_at(k: float, nz: int = 32) -> float:
    return math.exp(scipy.optimize.brentq(lambda lr: boussinesq_growth_rate(math.exp(lr), k, nz).real,
                                          math.log(1000), math.log(5000), xtol=1e-9))


def compressible_critical_at(case: ls.CompressibleCase, k: float, nz: int = 32) -> float:
    def rate(lr: float) -> float:
        return compressible_growth_rate(case.at_rayleigh(math.exp(lr)), k, nz).real

    return math.exp(scipy.optimize.brentq(rate, math.log(500), math.log(2e4), xtol=1e-9))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--nz", type=int, default=32)
    parser.add_argument("--epsilon", type=float, default=0.5)
    parser.add_argument("--G", type=float, default=0.5)
    parser.add_argument("--pr", type=float, default=1.0)
    args = parser.parse_args()
    start = time.time()
    report: dict = {"dedalus": d3.__name__ and __import__("dedalus").__version__, "nz": args.nz}
    kb = scipy.optimize.minimize_scalar(lambda k: boussinesq_critical_at(k, args.nz), bracket=(2.8, 3.1, 3.4),
                                        tol=1e-6)
    report["boussinesq"] = {
        "dedalus": {"k_c": float(kb.x), "Ra_c": float(kb.fun), "Ra_at_k_pi": boussinesq_critical_at(math.pi, args.nz)},
        "ours": {"Ra_at_k_pi": ls.boussinesq_critical_rayleigh_at(math.pi)},
    }
    case = ls.CompressibleCase(epsilon=args.epsilon, gravity=args.G, mu=0.01, kc=0.02 / args.pr)
    kc = scipy.optimize.minimize_scalar(lambda k: compressible_critical_at(case, k, args.nz), bracket=(2.8, 3.1, 3.4),
                                        tol=1e-6)
    ours_pi = ls.compressible_critical_rayleigh_at(case, math.pi, 32)
    ded_pi = compressible_critical_at(case, math.pi, args.nz)
    report["compressible"] = {
        "epsilon": args.epsilon, "G": args.G, "Pr": case.prandtl, "gamma": case.gamma,
        "dedalus": {"k_c": float(kc.x), "Ra_c": float(kc.fun), "Ra_at_k_pi": ded_pi},
        "ours": {"Ra_at_k_pi": ours_pi},
        "relative_difference_at_k_pi": ded_pi / ours_pi - 1.0,
    }
    # The growth rate at 1.2 Ra_c, both codes.
    above = case.at_rayleigh(1.2 * ours_pi)
    report["compressible"]["growth_rate_at_1.2_Ra_c"] = {
        "dedalus": compressible_growth_rate(above, math.pi, args.nz).real,
        "ours": ls.compressible_growth_rate(above, math.pi, 32).real,
    }
    report["seconds"] = time.time() - start
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
