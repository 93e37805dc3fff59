//! Lucy's weight function against quadrature, finite differences and the numbers of
//! THEORY.md 1.1-1.2. Nothing here reuses the kernel's own formulas: the expected
//! values come from numerical integration, difference quotients or hand-derived constants.

use approx::assert_relative_eq;
use isomorph_core::kernel::{Lucy, WeightFunction};
use proptest::prelude::*;
use std::f64::consts::PI;

fn kernel(dimension: usize, h: f64) -> Lucy {
    Lucy::new(dimension, h).expect("valid kernel parameters")
}

/// Composite Gauss-Legendre quadrature (5 points per panel) of `f` over `[a, b]`. The
/// integrands here are polynomials of degree <= 6 on `[0, h]`, which 5-point Gauss
/// integrates exactly, so the result is exact up to rounding.
fn integrate(f: impl Fn(f64) -> f64, a: f64, b: f64, panels: usize) -> f64 {
    let nodes = [
        (0.0, 128.0 / 225.0),
        (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
        (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
        (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
        (0.906_179_845_938_664, 0.236_926_885_056_189_1),
    ];
    let width = (b - a) / panels as f64;
    let mut total = 0.0;
    for p in 0..panels {
        let mid = a + (p as f64 + 0.5) * width;
        for (x, wt) in nodes {
            total += wt * f(mid + 0.5 * width * x);
        }
    }
    0.5 * width * total
}

/// Composite Simpson rule, an independent second quadrature.
fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, intervals: usize) -> f64 {
    let n = intervals + intervals % 2;
    let step = (b - a) / n as f64;
    let mut total = f(a) + f(b);
    for k in 1..n {
        let c = if k % 2 == 1 { 4.0 } else { 2.0 };
        total += c * f(a + k as f64 * step);
    }
    total * step / 3.0
}

/// A quadrature rule: the integral of a function over `[0, h]`.
type Rule<'a> = &'a dyn Fn(&dyn Fn(f64) -> f64, f64) -> f64;

/// The integral of `w` over the `D`-ball of radius `h`, by radial quadrature.
fn ball_integral(w: &Lucy, dimension: usize, rule: Rule) -> f64 {
    let h = w.h();
    match dimension {
        1 => 2.0 * rule(&|r| w.value(r), h),
        2 => 2.0 * PI * rule(&|r| r * w.value(r), h),
        _ => 4.0 * PI * rule(&|r| r * r * w.value(r), h),
    }
}

#[test]
fn normalised_to_one_in_every_dimension() {
    for dimension in 1..=3 {
        for h in [0.7, 1.0, 3.0, 4.5] {
            let w = kernel(dimension, h);
            let gauss = ball_integral(&w, dimension, &|f, h| integrate(f, 0.0, h, 64));
            let simp = ball_integral(&w, dimension, &|f, h| simpson(f, 0.0, h, 4000));
            assert!((gauss - 1.0).abs() < 1e-12, "{dimension}D h = {h}: Gauss integral {gauss}");
            assert!((simp - 1.0).abs() < 1e-10, "{dimension}D h = {h}: Simpson integral {simp}");
        }
    }
}

#[test]
fn integral_beyond_support_is_zero() {
    // Quadrature over [h, 2h] of anything built from w must vanish: no tail.
    for dimension in 1..=3 {
        let w = kernel(dimension, 3.0);
        let tail = integrate(|r| w.value(r).abs() + w.derivative(r).abs() + w.second_derivative(r).abs(), 3.0, 6.0, 50);
        assert_eq!(tail, 0.0, "{dimension}D");
    }
}

#[test]
fn first_derivative_matches_central_differences() {
    for dimension in 1..=3 {
        for h in [1.0, 3.0] {
            let w = kernel(dimension, h);
            let eps = 1e-5 * h;
            let scale = w.value(0.0) / h;
            for k in 1..200 {
                let r = h * k as f64 / 200.0;
                if (r - h).abs() < 2.0 * eps {
                    continue;
                }
                let fd = (w.value(r + eps) - w.value(r - eps)) / (2.0 * eps);
                let exact = w.derivative(r);
                assert!((fd - exact).abs() < 1e-8 * scale, "{dimension}D h = {h} r = {r}: w' = {exact}, FD {fd}");
            }
        }
    }
}

#[test]
fn second_derivative_matches_central_differences() {
    for dimension in 1..=3 {
        for h in [1.0, 3.0] {
            let w = kernel(dimension, h);
            let eps = 1e-5 * h;
            let scale = w.value(0.0) / (h * h);
            for k in 1..200 {
                let r = h * k as f64 / 200.0;
                if (r - h).abs() < 2.0 * eps {
                    continue;
                }
                let fd = (w.derivative(r + eps) - w.derivative(r - eps)) / (2.0 * eps);
                let exact = w.second_derivative(r);
                assert!((fd - exact).abs() < 1e-8 * scale, "{dimension}D h = {h} r = {r}: w'' = {exact}, FD {fd}");
            }
        }
    }
}

#[test]
fn second_derivative_at_origin_matches_difference_of_values() {
    // w(r) = C (1 - 6x^2 + 8x^3 - 3x^4): 2 (w(e) - w(0)) / e^2 = w''(0) + O(e) (the x^3 term),
    // so one Richardson step removes the linear error.
    for dimension in 1..=3 {
        let w = kernel(dimension, 3.0);
        let quotient = |e: f64| 2.0 * (w.value(e) - w.value(0.0)) / (e * e);
        let e = 1e-3;
        let fd = 2.0 * quotient(e / 2.0) - quotient(e);
        assert_relative_eq!(fd, w.second_derivative(0.0), max_relative = 1e-6);
    }
}

#[test]
fn inflection_point_is_at_a_third_of_h() {
    for dimension in 1..=3 {
        for h in [1.0, 3.0] {
            let w = kernel(dimension, h);
            let scale = w.value(0.0) / (h * h);
            assert!(w.second_derivative(h / 3.0).abs() < 1e-14 * scale, "{dimension}D h = {h}");
            // w'' < 0 inside h/3, > 0 between h/3 and h.
            for k in 1..100 {
                let r = h * k as f64 / 100.0;
                let s = w.second_derivative(r);
                if r < h / 3.0 - 1e-9 {
                    assert!(s < 0.0, "{dimension}D h = {h}: w''({r}) = {s} should be < 0");
                } else if r > h / 3.0 + 1e-9 {
                    assert!(s > 0.0, "{dimension}D h = {h}: w''({r}) = {s} should be > 0");
                }
            }
            // The steepest descent (largest |w'|) sits at the inflection point, found by a scan.
            let (r_max, _) = (1..30_000)
                .map(|k| h * k as f64 / 30_000.0)
                .map(|r| (r, w.derivative(r).abs()))
                .fold((0.0, 0.0), |best, x| if x.1 > best.1 { x } else { best });
            assert!((r_max - h / 3.0).abs() < 2e-4 * h, "{dimension}D h = {h}: |w'| peaks at {r_max}");
        }
    }
}

#[test]
fn self_terms_match_physics_reference() {
    // THEORY.md 1.2, all at h = 3.
    assert!((kernel(1, 3.0).value(0.0) - 0.4167).abs() < 5e-5);
    assert!((kernel(2, 3.0).value(0.0) - 0.17684).abs() < 5e-6);
    assert!((kernel(3, 3.0).value(0.0) - 0.07737).abs() < 5e-6);
    // And the closed forms C_1 = 5/(4h), C_2 = 5/(pi h^2), C_3 = 105/(16 pi h^3).
    for h in [0.5, 2.0, 3.0] {
        assert_relative_eq!(kernel(1, h).value(0.0), 5.0 / (4.0 * h), max_relative = 1e-15);
        assert_relative_eq!(kernel(2, h).value(0.0), 5.0 / (PI * h * h), max_relative = 1e-15);
        assert_relative_eq!(kernel(3, h).value(0.0), 105.0 / (16.0 * PI * h * h * h), max_relative = 1e-15);
    }
}

#[test]
fn largest_slope_matches_physics_reference() {
    // THEORY.md 1.2: |w'|max = 80/(9 pi h^3) = 0.1048 in 2D at h = 3, found here by scanning.
    let w = kernel(2, 3.0);
    let max = (0..=30_000).map(|k| w.derivative(3.0 * k as f64 / 30_000.0).abs()).fold(0.0, f64::max);
    assert!((max - 0.1048).abs() < 5e-5, "max |w'| = {max}");
    assert_relative_eq!(max, 80.0 / (9.0 * PI * 27.0), max_relative = 1e-8);
}

#[test]
fn matches_lammps_2d_lucy_kernel() {
    // THEORY.md 1.2: LAMMPS sph_kernel_lucy_2d, written out independently.
    let h = 2.5;
    let w = kernel(2, h);
    for k in 0..50 {
        let r = h * k as f64 / 50.0;
        let lammps_w = -1.591_549_430_918_953 * (r - h).powi(3) * (3.0 * r + h) / h.powi(6);
        let lammps_dw = -19.098_593_171_027_42 * r * (r - h).powi(2) / h.powi(6);
        assert_relative_eq!(w.value(r), lammps_w, max_relative = 1e-13, epsilon = 1e-16);
        assert_relative_eq!(w.derivative(r), lammps_dw, max_relative = 1e-13, epsilon = 1e-16);
    }
}

#[test]
fn zero_at_and_beyond_support() {
    for dimension in 1..=3 {
        for h in [1.0, 3.0] {
            let w = kernel(dimension, h);
            assert_eq!(w.h(), h);
            for r in [h, h * (1.0 + 1e-15), h * 1.001, 1.5 * h, 10.0 * h, 1e100] {
                assert_eq!(w.value(r), 0.0, "{dimension}D w({r})");
                assert_eq!(w.derivative(r), 0.0, "{dimension}D w'({r})");
                assert_eq!(w.second_derivative(r), 0.0, "{dimension}D w''({r})");
                assert_eq!(w.value_r2(r * r), 0.0, "{dimension}D value_r2({r}^2)");
                assert_eq!(w.derivative_over_r_r2(r * r), 0.0, "{dimension}D derivative_over_r_r2({r}^2)");
            }
            // Continuity at h: all three vanish as r -> h from inside.
            let r = h * (1.0 - 1e-6);
            assert!(w.value(r) < 1e-16 * w.value(0.0));
            assert!(w.derivative(r).abs() < 1e-10 * w.value(0.0) / h);
            assert!(w.second_derivative(r).abs() < 1e-4 * w.value(0.0) / (h * h));
            // Strictly positive and decreasing inside.
            for k in 0..100 {
                let r = h * k as f64 / 100.0;
                assert!(w.value(r) > 0.0);
                assert!(w.value(r + h / 100.0) < w.value(r));
            }
        }
    }
}

#[test]
fn rejects_bad_parameters() {
    for h in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(Lucy::new(2, h).is_err(), "h = {h}");
    }
    assert!(Lucy::new(0, 1.0).is_err());
    assert!(Lucy::new(4, 1.0).is_err());
}

proptest! {
    #[test]
    fn derivative_over_r_times_r_is_derivative(dimension in 1usize..=3, h in 0.1f64..10.0, x in 0.0f64..1.2) {
        let w = kernel(dimension, h);
        let r = x * h;
        let via_r2 = w.derivative_over_r_r2(r * r) * r;
        let d = w.derivative(r);
        prop_assert!((via_r2 - d).abs() <= 1e-14 * d.abs().max(1e-300), "r = {r}: {via_r2} vs {d}");
        // value_r2 is the value at the square root.
        let v = w.value(r);
        prop_assert!((w.value_r2(r * r) - v).abs() <= 1e-15 * v.abs());
        // The closed form of THEORY.md 1.2: w' = -(12 C_D/h) x (1-x)^2 inside.
        let c = w.value(0.0);
        let expected = if x < 1.0 { -(12.0 * c / h) * x * (1.0 - x).powi(2) } else { 0.0 };
        prop_assert!((d - expected).abs() <= 1e-13 * c / h, "w'({r}) = {d}, closed form {expected}");
    }

    #[test]
    fn derivative_matches_difference_quotient_anywhere(dimension in 1usize..=3, h in 0.2f64..8.0, x in 0.01f64..0.99) {
        let w = kernel(dimension, h);
        let r = x * h;
        let eps = 1e-6 * h;
        let fd = (w.value(r + eps) - w.value(r - eps)) / (2.0 * eps);
        prop_assert!((fd - w.derivative(r)).abs() < 1e-7 * w.value(0.0) / h);
    }
}
