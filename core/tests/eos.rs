//! Equations of state: `de/drho = P/rho^2` by finite differences for every EOS, the closed
//! forms against each other, the tabulated EOS against the cubic fluid it was generated from,
//! the setfl EOS against the model it was written from, and bad input (non-monotonic,
//! non-finite, malformed tables with their line; densities outside the domain, `rho <= 0`).

use isomorph_core::CoreError;
use isomorph_core::eos::{AnyEos, CubicFluid, EquationOfState, LucyFluid, Polytrope, SetflEos, Tabulated, Tait};
use isomorph_core::setfl::Setfl;

fn cubic_table(rho0: f64, lo: f64, hi: f64, n: usize) -> String {
    let mut text = String::from("# rho  P  (P = rho^3 - rho0 rho^2)\n\n");
    for k in 0..n {
        let rho = lo + (hi - lo) * k as f64 / (n - 1) as f64;
        text.push_str(&format!("{rho:e} {:e}   # point {k}\n", rho * rho * (rho - rho0)));
    }
    text
}

/// A setfl file of the cubic fluid: F(rho_bar) = m (rho_bar + s - rho0)^2 / 2, s = f(0).
fn cubic_setfl(mass: f64, rho0: f64, s: f64) -> Setfl {
    let (nrho, nr) = (2001, 101);
    let drho = 3.0 / (nrho - 1) as f64;
    Setfl {
        comments: ["cubic".into(), String::new(), String::new()],
        element: "X".into(),
        atomic_number: 0,
        mass,
        lattice_constant: 0.0,
        lattice_type: "none".into(),
        drho,
        dr: 0.03,
        cutoff: 3.0,
        embedding: (0..nrho).map(|k| 0.5 * mass * (k as f64 * drho + s - rho0).powi(2)).collect(),
        density: (0..nr).map(|k| if k == 0 { s } else { s * (1.0 - k as f64 / 100.0) }).collect(),
        r_phi: vec![0.0; nr],
    }
}

fn all_eos() -> Vec<(AnyEos, f64, f64)> {
    let table = Tabulated::parse(&cubic_table(1.0, 0.7, 2.5, 1801), "cubic.dat").expect("table");
    let setfl = SetflEos::new(&cubic_setfl(0.7, 0.55, 0.12), "cubic.eam.alloy").expect("setfl");
    vec![
        (AnyEos::Lucy(LucyFluid), 0.05, 4.0),
        (AnyEos::Cubic(CubicFluid { rho0: 1.0 }), 0.05, 4.0),
        (AnyEos::Cubic(CubicFluid { rho0: 0.55 }), 0.05, 4.0),
        (AnyEos::Polytrope(Polytrope { k: 0.8, gamma: 1.4 }), 0.05, 4.0),
        (AnyEos::Polytrope(Polytrope { k: 1.3, gamma: 1.0 }), 0.05, 4.0),
        (AnyEos::Polytrope(Polytrope { k: 1.0, gamma: 2.0 }), 0.05, 4.0),
        (AnyEos::Tait(Tait { b: 0.4, rho0: 1.0, gamma: 7.0 }), 0.3, 1.6),
        (AnyEos::Tait(Tait { b: 0.4, rho0: 0.8, gamma: 1.0 }), 0.3, 1.6),
        (AnyEos::Tabulated(table), 0.71, 2.49),
        (AnyEos::Setfl(setfl), 0.15, 2.9),
    ]
}

#[test]
fn specific_energy_derivative_is_p_over_rho_squared() {
    for (eos, lo, hi) in all_eos() {
        eos.validate().expect("valid parameters");
        let mut worst = 0.0f64;
        for k in 0..200 {
            let rho = lo + (hi - lo) * (k as f64 + 0.37) / 200.0;
            let step = 1e-5 * rho;
            let fd = (eos.specific_energy(rho + step) - eos.specific_energy(rho - step)) / (2.0 * step);
            let exact = eos.pressure(rho) / (rho * rho);
            let scale = exact.abs().max(eos.pressure(hi) / (hi * hi)).max(1e-3);
            worst = worst.max((fd - exact).abs() / scale);
            // The three spellings of de/drho agree.
            assert!((eos.pressure_over_rho2(rho) - exact).abs() <= 1e-12 * scale, "{}", eos.describe());
            assert!((eos.specific_energy_derivative(rho) - exact).abs() <= 1e-12 * scale, "{}", eos.describe());
        }
        assert!(worst < 1e-8, "{}: de/drho vs P/rho^2 by finite differences {worst:e}", eos.describe());
    }
}

#[test]
fn closed_forms() {
    let c = CubicFluid { rho0: 0.55 };
    assert!((c.pressure(1.0) - 0.45).abs() < 1e-15);
    assert_eq!(c.specific_energy(0.55), 0.0);
    let p = Polytrope { k: 2.0, gamma: 3.0 };
    assert!((p.pressure(1.5) - 2.0 * 3.375).abs() < 1e-14);
    assert!((p.specific_energy(1.5) - 2.0 * 2.25 / 2.0).abs() < 1e-14);
    assert_eq!(Polytrope { k: 2.0, gamma: 1.0 }.specific_energy(1.0), 0.0);
    let t = Tait { b: 2.0, rho0: 1.0, gamma: 7.0 };
    assert_eq!(t.pressure(1.0), 0.0);
    // e = B[rho^(gamma-1)/(rho0^gamma (gamma-1)) + 1/rho] at rho = 2: 2 (64/6 + 0.5).
    assert!((t.specific_energy(2.0) - 2.0 * (64.0 / 6.0 + 0.5)).abs() < 1e-13);
    assert_eq!(LucyFluid.pressure_over_rho2(0.3), 0.5);
}

#[test]
fn tabulated_reproduces_the_cubic_fluid() {
    // Spacing 1e-3 on [0.7, 2.5], where P = rho^3 - rho^2 is monotonic (its minimum is at 2/3).
    let table = Tabulated::parse(&cubic_table(1.0, 0.7, 2.5, 1801), "cubic.dat").expect("table");
    let cubic = CubicFluid { rho0: 1.0 };
    let e0 = cubic.specific_energy(0.7);
    let (mut ep, mut ee) = (0.0f64, 0.0f64);
    for k in 0..=5000 {
        let rho = 0.7 + 1.8 * k as f64 / 5000.0;
        ep = ep.max((table.pressure(rho) - cubic.pressure(rho)).abs());
        ee = ee.max((table.specific_energy(rho) - (cubic.specific_energy(rho) - e0)).abs());
    }
    eprintln!("tabulated cubic fluid, h = 1e-3: max |dP| = {ep:.2e}, max |de| = {ee:.2e}");
    // P ranges over [-0.147, 9.4], e over [0, 1.1]: an O(h^3) interpolant.
    assert!(ep < 1e-8 && ee < 1e-9, "P error {ep:e}, e error {ee:e}");
    assert_eq!(table.domain(), (0.7, 2.5));
    assert_eq!(table.specific_energy(0.7), 0.0);
    // At the nodes the interpolant is the table.
    for (&r, &p) in table.densities().iter().zip(table.pressures()) {
        assert!((table.pressure(r) - p).abs() <= 1e-15 * p.abs().max(1.0));
    }
}

#[test]
fn tabulated_interpolant_is_monotone() {
    // A table with a flat stretch and a kink: the interpolant must not overshoot.
    let text = "1 0\n2 0\n3 0\n4 1\n5 5\n6 5.1\n7 20\n";
    let table = Tabulated::parse(text, "kinks.dat").expect("table");
    let mut previous = f64::NEG_INFINITY;
    for k in 0..=6000 {
        let rho = 1.0 + k as f64 / 1000.0;
        let p = table.pressure(rho);
        assert!(p >= previous - 1e-15, "P decreases at rho = {rho}");
        previous = p;
    }
    assert_eq!(table.pressure(2.5), 0.0);
}

fn parse_error(text: &str) -> (Option<usize>, String) {
    match Tabulated::parse(text, "bad.dat").expect_err("an error") {
        CoreError::Parse { line, message, path } => {
            assert_eq!(path, "bad.dat");
            (line, message)
        }
        // Not a parse error: a line no test expects, so the caller's assertion fails.
        other => (Some(usize::MAX), format!("expected a parse error, got {other}")),
    }
}

#[test]
fn bad_tables_are_errors_with_their_line() {
    let (line, m) = parse_error("# header\n1.0 0.0\n1.1 0.5\n1.2 0.4\n1.3 0.9\n");
    assert_eq!(line, Some(4));
    assert!(m.contains("non-monotonic") && m.contains("line 3"), "{m}");
    let (line, m) = parse_error("1.0 0.0\n1.1 nan\n");
    assert_eq!(line, Some(2));
    assert!(m.contains("finite"), "{m}");
    let (line, m) = parse_error("1.0 0.0\n\n1.1 inf\n");
    assert_eq!(line, Some(3));
    assert!(m.contains("finite"), "{m}");
    let (line, m) = parse_error("1.0 0.0\n1.1 abc\n");
    assert_eq!(line, Some(2));
    assert!(m.contains("number") && m.contains("abc"), "{m}");
    let (line, m) = parse_error("1.0 0.0\n1.0 0.5\n");
    assert_eq!(line, Some(2));
    assert!(m.contains("increase"), "{m}");
    let (line, m) = parse_error("0.0 0.0\n1.0 0.5\n");
    assert_eq!(line, Some(1));
    assert!(m.contains("> 0"), "{m}");
    let (line, m) = parse_error("1.0 0.0 3\n");
    assert_eq!(line, Some(1));
    assert!(m.contains("two columns"), "{m}");
    let (line, m) = parse_error("# only one point\n1.0 0.0\n");
    assert_eq!(line, None);
    assert!(m.contains("at least two"), "{m}");
    // The programmatic constructor names the point.
    let e = Tabulated::new(vec![1.0, 2.0, 3.0], vec![0.0, 1.0, 0.5], "v").expect_err("non-monotonic");
    assert!(e.to_string().contains("point 2"), "{e}");
    assert!(Tabulated::read("/nonexistent/p.dat").is_err());
}

#[test]
fn densities_outside_the_domain_are_errors_never_nan() {
    for (eos, lo, hi) in all_eos() {
        for rho in [0.0, -1.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert!(eos.check_density(rho).is_err(), "{} at {rho}", eos.describe());
            assert!(eos.checked_pressure(rho).is_err());
            assert!(eos.checked_specific_energy(rho).is_err());
        }
        let mid = 0.5 * (lo + hi);
        assert!(eos.checked_pressure(mid).expect("inside").is_finite());
        assert!(eos.checked_specific_energy(mid).expect("inside").is_finite());
    }
    let table = Tabulated::parse(&cubic_table(1.0, 0.7, 2.5, 11), "t").expect("table");
    for rho in [0.69, 2.51] {
        let e = table.checked_pressure(rho).expect_err("outside the table");
        assert!(e.to_string().contains("[0.7, 2.5]"), "{e}");
    }
    let setfl = SetflEos::new(&cubic_setfl(0.7, 0.55, 0.12), "s").expect("setfl");
    assert!(setfl.check_density(0.11).is_err() && setfl.check_density(3.2).is_err());
    assert!(setfl.check_density(0.12).is_ok() && setfl.check_density(3.12).is_ok());
}

#[test]
fn bad_parameters_are_errors_naming_the_field() {
    let bad: Vec<(Box<dyn EquationOfState>, &str)> = vec![
        (Box::new(CubicFluid { rho0: -1.0 }), "rho0"),
        (Box::new(CubicFluid { rho0: f64::NAN }), "rho0"),
        (Box::new(Polytrope { k: 0.0, gamma: 2.0 }), "model.eos.k"),
        (Box::new(Polytrope { k: 1.0, gamma: -1.0 }), "gamma"),
        (Box::new(Tait { b: 1.0, rho0: 0.0, gamma: 7.0 }), "rho0"),
        (Box::new(Tait { b: f64::INFINITY, rho0: 1.0, gamma: 7.0 }), "model.eos.b"),
    ];
    for (eos, field) in bad {
        let e = eos.validate().expect_err("invalid");
        assert!(e.to_string().contains(field), "{e}");
    }
}

#[test]
fn setfl_eos_is_the_converse_of_the_embedding() {
    // F = m (rho_bar + s - rho0)^2/2 is the cubic fluid's m e(rho) with rho = rho_bar + s.
    let (m, rho0, s) = (0.7, 0.55, 0.12);
    let eos = SetflEos::new(&cubic_setfl(m, rho0, s), "s").expect("setfl");
    let cubic = CubicFluid { rho0 };
    assert_eq!(eos.mass(), m);
    assert_eq!(eos.self_density(), s);
    for k in 0..100 {
        // Away from the two table nodes at each end, LAMMPS's spline is exact for quadratics.
        let rho = 0.2 + 2.8 * k as f64 / 100.0;
        assert!((eos.specific_energy(rho) - cubic.specific_energy(rho)).abs() < 1e-13);
        assert!((eos.pressure(rho) - cubic.pressure(rho)).abs() < 1e-12 * cubic.pressure(rho).abs().max(1.0));
    }
}

#[test]
fn tabulated_energy_is_the_exact_integral_of_its_interpolant() {
    // A coarse, unevenly spaced table: steps from 2% to 50% of rho, so both the series (short
    // steps) and the closed form (long steps) of the per-interval integral are used.
    let rho = [0.5, 0.51, 0.6, 0.8, 1.1, 1.5, 2.2, 3.0];
    let p: Vec<f64> = rho.iter().map(|r: &f64| 0.7 * r.powf(1.8) - 0.1).collect();
    let table = Tabulated::new(rho.to_vec(), p, "coarse").expect("table");
    // Composite Simpson of the interpolant's P/rho^2 from 0.5, interval by interval.
    let simpson = |a: f64, b: f64| {
        let n = 2000;
        let h = (b - a) / n as f64;
        let f = |s: f64| table.pressure(s) / (s * s);
        let mut sum = f(a) + f(b);
        for k in 1..n {
            sum += f(a + k as f64 * h) * if k % 2 == 1 { 4.0 } else { 2.0 };
        }
        sum * h / 3.0
    };
    let mut reference = 0.0;
    let mut worst = 0.0f64;
    for w in rho.windows(2) {
        for frac in [0.3, 0.77, 1.0] {
            let x = w[0] + frac * (w[1] - w[0]);
            let e = reference + simpson(w[0], x);
            worst = worst.max((table.specific_energy(x) - e).abs());
        }
        reference += simpson(w[0], w[1]);
    }
    eprintln!("tabulated e against Simpson's rule of its interpolant: {worst:.1e}");
    assert!(worst < 1e-12, "{worst:e}");
}
