//! Built-in verification problems with analytic answers (`isomorph validate`).
//!
//! Each problem is a small periodic 2D strip of a lattice at number density 1 (Lucy kernel,
//! h = 3), one wavelength of `L` lattice cells long (the *resolution*) and 8 cells wide,
//! built from scene JSON through the engine registry, so the scene path is what is tested.
//! The initial perturbation is one Fourier mode of the lattice, so the discrete dynamics
//! keeps it a single mode; its amplitude is measured by projection on the mode. RK4.
//!
//! | problem | lattice | measured | expected |
//! |---|---|---|---|
//! | `sound-ideal-gas` | triangular | speed of a standing wave, ideal gas `gamma = 2`, `e = 1` (continuum engine: the energy equation makes it adiabatic) | `sqrt(gamma P/rho)` |
//! | `sound-barotropic` | square | speed of a standing wave, barotropic SPAM engine, `P = rho^3 - rho^2` | `sqrt(dP/drho)` at the mean density |
//! | `shear-wave` | square | decay rate of `v_x = A sin(k y)`, `eta = 1` | `nu k^2`, `nu = eta/rho` |
//! | `heat-conduction` | square | decay rate of `T = 1 + A sin(k x)` at rest, `kappa = c_v = 1` | `kappa k^2/(rho c_v)` |
//! | `couette` | square | fitted velocity difference across a channel between image walls (lower at rest, upper at `u`), steady, one-pass viscous operator | `u` |
//! | `steady-conduction` | square | fitted temperature difference across a channel between image walls at 1.1 and 0.9, steady, at rest | `-0.2` |
//! | `colliding-streams` | 1D, evenly spaced | shock speed, post-shock pressure and density of two ideal-gas streams (`gamma = 2`, `rho = e = 1`) meeting at `+-u`, `u = 1.5` (Mach 2 shocks), Monaghan artificial viscosity `alpha = 1`, `beta = 2` | Rankine-Hugoniot: `W = (gamma+1) u/4 + sqrt(((gamma+1) u/4)^2 + c^2)` relative to the inflow, shock speed `W - u`, `rho_2 = rho W/(W - u)`, `P_2 = P + rho W u`; the problem's number is the largest relative error of the three |
//! | `hydrostatic` | square | density gradient of the interior (beyond h + 1 from the walls) of a column of `L` rows settled with damping under `g = 0.002` between reflecting floor and ceiling | `drho/dy = -rho g/(dP/drho)` at the interior's mean density |
//!
//! The smooth-particle gradient of a mode is its continuum gradient times the kernel's
//! Fourier transform `W(k) ~ 1 - (kh)^2 <x^2>/4` (`<x^2> = 10/56` for Lucy in 2D), once for
//! a wave speed, twice for a diffusive rate; so errors fall as `(h/L)^2`.
//!
//! **Lattice choice** (an error that does not fall with `L`): the lattice sums that
//! replace the continuum integrals differ from them at fixed h/spacing. With h = 3,
//! `-sum_j w'(r_j) x_j^2 / r_j` (continuum 1) is 1.0008 on the square lattice but 0.9836 on
//! the triangular one, which scales gradients by it (a diffusive rate by its square: -3.3%);
//! and with a background pressure `P > 0` the square lattice's
//! `sum_j (d^2 w/dx^2)(r_j) x_j^2` (continuum 2) is 1.70, against 2.0098 on the triangular
//! lattice, which softens a sound wave by ~8% and gives the lattice a shear stiffness
//! proportional to `P` (a shear wave in the ideal gas at `P = 1` then decays non-exponentially).
//! So the problems with `P ~ 0` (the cubic fluid at density ~1, and the heat-carrying cubic
//! fluid for shear and conduction) run on the square lattice, the ideal-gas sound wave on the
//! triangular one.
//!
//! **Couette flow and the viscous operator.** The linear profile between image walls is an
//! exact steady state of both viscous operators (the images continue it linearly, the
//! lattice sums of a uniform gradient cancel), so there is no truncation error to fall with
//! `L`; what matters is whether the flow stays near it. With Hoover's two-pass operator
//! (velocity gradient by the SPH gradient, then the stress in the symmetric motion
//! equation) it does not: the row mode `v_x = (-1)^row` has an SPH gradient of exactly zero
//! on a lattice, so nothing damps it, and in the shear flow (rows sliding past each other)
//! it grows. Started *on* the linear profile at L = 24, the row mode of the deviation grows
//! from 2e-5 u to 1.3e-2 u in 6 slowest-mode times `L^2/(pi^2 nu)` and to 0.15 u in 20, and
//! the rows leave their lattice lines by up to 0.2 spacing; from rest, the fitted difference
//! after 6 such times is -4.4%, -3.2%, -3.8%, +0.1% low at L = 16, 24, 32, 48 with a zig-zag
//! of +-20% of `u` near the moving wall at every L, and it wanders by percents with run
//! length (at L = 24: -4.5%, -3.2%, -4.5%, +0.2%, +1.6% after 1, 6, 10, 20, 40 such times).
//! The same walls with the one-pass operator (Morris et al. 1997: one pair sum along `v_ij`
//! with weight `w'/r`, viscous heat shared pairwise so energy is still conserved), which
//! damps the lattice-scale modes fastest, hold the profile within 0.5% of u row by row (0.05%
//! when started on the linear profile, with the rows on their lattice lines to 0.002 spacing)
//! and the fitted difference within 0.15% at L = 16, 24, 32, 48 for runs of 2 to 20 such
//! times. So
//! `couette` runs the one-pass operator (`"operator": "one-pass"`); the two-pass operator
//! stays the engine's default, for the isomorphisms, which need Hoover's form. The shear
//! wave, a single long-wavelength mode, is fine with either.

mod channel;
mod shocks;
mod waves;

pub use shocks::{CollidingStreams, colliding_streams_run};
pub use waves::measure_sound_speed;

use channel::{couette, hydrostatic, steady_conduction};
use isomorph_core::{CoreError, Result};
use serde::Serialize;
use shocks::colliding_streams;
use waves::{heat_conduction, shear_wave, sound_barotropic, sound_ideal_gas};

/// One problem's outcome.
#[derive(Clone, Debug, Serialize)]
pub struct Validation {
    /// The problem's name.
    pub name: String,
    /// What was measured against what.
    pub description: String,
    /// The measured value.
    pub measured: f64,
    /// The analytic value.
    pub expected: f64,
    /// `|measured - expected| / |expected|`.
    pub relative_error: f64,
    /// The largest relative error that passes.
    pub tolerance: f64,
    /// Whether `relative_error <= tolerance`.
    pub passed: bool,
    /// Wavelength in particle spacings.
    pub resolution: usize,
    /// Particles.
    pub n_particles: usize,
    /// Wall-clock seconds.
    pub seconds: f64,
}

/// A built-in problem.
#[derive(Clone, Copy, Debug)]
pub struct Problem {
    /// Its name.
    pub name: &'static str,
    /// One line about it.
    pub description: &'static str,
    /// The relative error it must stay within.
    pub tolerance: f64,
    /// The resolution it runs at by default (wavelength in spacings).
    pub default_resolution: usize,
    run: fn(usize) -> Result<(f64, f64, usize)>,
}

/// Every built-in problem.
pub const PROBLEMS: &[Problem] = &[
    Problem {
        name: "sound-ideal-gas",
        description: "sound speed of a small standing wave in the 2D ideal gas (gamma = 2, e = 1), continuum engine, against sqrt(gamma P/rho)",
        tolerance: 0.02,
        default_resolution: 48,
        run: sound_ideal_gas,
    },
    Problem {
        name: "sound-barotropic",
        description: "sound speed of a small standing wave, barotropic SPAM engine with P = rho^3 - rho^2, against sqrt(dP/drho) at the mean density",
        tolerance: 0.02,
        default_resolution: 48,
        run: sound_barotropic,
    },
    Problem {
        name: "shear-wave",
        description: "decay rate of a sinusoidal shear wave v_x = A sin(k y), eta = 1 (heat-carrying P = rho^3 - rho^2 fluid), against nu k^2",
        tolerance: 0.05,
        default_resolution: 48,
        run: shear_wave,
    },
    Problem {
        name: "heat-conduction",
        description: "decay rate of a sinusoidal temperature profile at rest, kappa = 1, c_v = 1, against kappa k^2/(rho c_v)",
        tolerance: 0.05,
        default_resolution: 48,
        run: heat_conduction,
    },
    Problem {
        name: "hydrostatic",
        description: "density gradient of a column at rest under gravity g = 0.002 between reflecting floor and ceiling (P = rho^3 - rho^2 with heat), interior rows, against dP/dy = -rho g",
        tolerance: 0.05,
        default_resolution: 32,
        run: hydrostatic,
    },
    Problem {
        name: "colliding-streams",
        description: "two 1D ideal-gas streams (gamma = 2, rho = e = 1) colliding at +-1.5 (Mach 2 shocks) with Monaghan artificial viscosity (alpha = 1, beta = 2): the largest relative error of the shock speed, post-shock pressure and post-shock density (away from the wall-heated centre) against Rankine-Hugoniot; measured is 1 + that error, expected 1",
        tolerance: 0.03,
        default_resolution: 48,
        run: colliding_streams,
    },
    Problem {
        name: "couette",
        description: "plane Couette flow between image-particle walls (lower at rest, upper at u = 0.01), eta = 1, one-pass viscous operator: the steady profile's fitted velocity difference between the walls against u",
        tolerance: 0.02,
        default_resolution: 24,
        run: couette,
    },
    Problem {
        name: "steady-conduction",
        description: "steady conduction between image-particle walls at T = 1.1 and 0.9, kappa = c_v = 1, at rest: the linear profile's fitted temperature difference between the walls against 0.2",
        tolerance: 0.02,
        default_resolution: 32,
        run: steady_conduction,
    },
];

/// The problem called `name`.
pub fn problem(name: &str) -> Result<&'static Problem> {
    PROBLEMS.iter().find(|p| p.name == name).ok_or_else(|| {
        let names: Vec<&str> = PROBLEMS.iter().map(|p| p.name).collect();
        CoreError::invalid("validate", format!("one of all, {}; got {name:?}", names.join(", ")))
    })
}

/// Runs `problem` at `resolution` (its default if `None`).
pub fn run_problem(problem: &Problem, resolution: Option<usize>) -> Result<Validation> {
    let resolution = resolution.unwrap_or(problem.default_resolution);
    if resolution < 8 {
        return Err(CoreError::invalid(
            "--resolution",
            format!("a wavelength of at least 8 spacings, got {resolution}"),
        ));
    }
    let start = std::time::Instant::now();
    let (measured, expected, n_particles) = (problem.run)(resolution)?;
    let relative_error = ((measured - expected) / expected).abs();
    Ok(Validation {
        name: problem.name.into(),
        description: problem.description.into(),
        measured,
        expected,
        relative_error,
        tolerance: problem.tolerance,
        passed: relative_error <= problem.tolerance,
        resolution,
        n_particles,
        seconds: start.elapsed().as_secs_f64(),
    })
}

impl Validation {
    /// One line of text.
    pub fn to_text(&self) -> String {
        format!(
            "{:<17} measured {:.6}  expected {:.6}  relative_error {:.2e}  (tolerance {:.0}%, L = {}, {} particles, {:.1} s)  {}",
            self.name,
            self.measured,
            self.expected,
            self.relative_error,
            100.0 * self.tolerance,
            self.resolution,
            self.n_particles,
            self.seconds,
            if self.passed { "PASS" } else { "FAIL" }
        )
    }
}

/// The strip's width in lattice cells.
const WIDTH: usize = 8;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_found() -> Result<()> {
        for p in PROBLEMS {
            assert_eq!(problem(p.name)?.name, p.name);
        }
        assert!(problem("nope").is_err());
        Ok(())
    }
}
