"""Fast checks of linear_stability.py against Chandrasekhar's rigid-rigid numbers and against
the Boussinesq limit of the compressible problem (about 5 s)."""

import math

import pytest

import linear_stability as ls


def test_boussinesq_rigid_rigid_minimum_is_chandrasekhars():
    k_c, ra_c = ls.minimise_over_k(ls.boussinesq_critical_rayleigh_at)
    assert ra_c == pytest.approx(1707.76, abs=0.01)
    assert k_c == pytest.approx(3.117, abs=0.001)


def test_boussinesq_neutral_curve_at_k_pi_is_just_above_the_minimum_and_converged():
    values = [ls.boussinesq_critical_rayleigh_at(math.pi, n) for n in (20, 30, 40)]
    assert values[0] == pytest.approx(values[-1], rel=1e-8)
    assert 1707.76 < values[-1] < 1708.5
    # Away from the minimum the neutral curve rises on both sides.
    assert ls.boussinesq_critical_rayleigh_at(2.0) > 1.25 * values[-1]
    assert ls.boussinesq_critical_rayleigh_at(5.0) > 1.4 * values[-1]


def test_compressible_problem_tends_to_boussinesq_when_the_layer_is_thin():
    # Delta T/T = 1e-3 and a negligible adiabatic gradient: Ra_c(k = pi) -> 1707.92.
    case = ls.CompressibleCase(epsilon=1e-3, gravity=1e-6, mu=1.0, kc=2.0)
    ra = ls.compressible_critical_rayleigh_at(case, math.pi, 24)
    assert ra == pytest.approx(ls.boussinesq_critical_rayleigh_at(math.pi), rel=2e-3)


def test_compressible_onset_follows_the_superadiabatic_gradient_for_a_thin_layer():
    # Small epsilon, adiabatic gradient g/c_p half the imposed one: the buoyancy is driven by
    # the excess over the adiabat only, so Ra_c doubles (Schwarzschild; Spiegel & Veronis 1960).
    case = ls.CompressibleCase(epsilon=1e-3, gravity=1e-3, mu=1.0, kc=2.0)
    ra = ls.compressible_critical_rayleigh_at(case, math.pi, 24)
    assert ra == pytest.approx(2.0 * ls.boussinesq_critical_rayleigh_at(math.pi), rel=2e-3)


def test_compressible_growth_rate_is_real_at_onset_and_changes_sign():
    case = ls.CompressibleCase(epsilon=0.5, gravity=0.5, mu=1.0, kc=2.0)
    ra = ls.compressible_critical_rayleigh_at(case, math.pi, 24)
    below = ls.compressible_growth_rate(case.at_rayleigh(0.9 * ra), math.pi, 24)
    above = ls.compressible_growth_rate(case.at_rayleigh(1.1 * ra), math.pi, 24)
    assert below.real < 0 < above.real
    assert abs(above.imag) < 1e-9 and abs(below.imag) < 1e-9


def test_lattice_stiffness_zero_is_the_fluid_and_a_stiff_lattice_does_not_convect():
    from dataclasses import replace

    case = ls.CompressibleCase(epsilon=0.5, gravity=0.5, mu=1.0, kc=2.0)
    ra = ls.compressible_critical_rayleigh_at(case, math.pi, 24)
    fluid = ls.compressible_growth_rate(case.at_rayleigh(4 * ra), math.pi, 24)
    assert fluid.real > 0.1
    # A shear modulus of 0.1% of P makes the onset oscillatory and slower; 1.4% (the SPAM lattice
    # at h = 3, NOTES.md) stabilises the layer at 4 Ra_c.
    soft = ls.compressible_growth_rate(replace(case, lattice_stiffness=0.001).at_rayleigh(4 * ra), math.pi, 24)
    stiff = ls.compressible_growth_rate(replace(case, lattice_stiffness=0.014).at_rayleigh(4 * ra), math.pi, 24)
    assert 0 < soft.real < fluid.real and abs(soft.imag) > 0.01
    assert stiff.real < 0
