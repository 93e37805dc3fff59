//! `isomorph compare`: run a scene's SPAM and MD twins from one identical initial state with
//! the same integrator and `dt`, and measure how far apart they are.
//!
//! One scene drives both engines: each engine reads the scene's model as its own or as the
//! twin the registry gives ([`crate::registry`]), so `lucy` runs SPAM with `P = rho^2/2`
//! against MD with `phi = m^2 w`, and `barotropic` runs SPAM with any `P(rho)` against the
//! embedded-atom MD fluid with `F = m e(rho)`.

use crate::lyapunov::{LyapunovOptions, lyapunov};
use crate::registry::{build_engine, distinct_masses, energy_offset, spam_model};
use isomorph_core::Result;
use isomorph_core::model::{EosSpec, Model};
use isomorph_core::observables::Thermo;
use isomorph_core::run::{Flow, LoopConfig, Observer, Simulation, StepInfo, run_loop};
use isomorph_core::scene::{EngineKind, Scene};
use isomorph_core::state::ParticleState;
use serde::Serialize;

/// The comparison's findings; `--json` prints this.
#[derive(Clone, Debug, Serialize)]
pub struct CompareReport {
    /// Scene name.
    pub scene: Option<String>,
    /// The two engines.
    pub engines: [String; 2],
    /// Steps run.
    pub steps: u64,
    /// Particles.
    pub n_particles: usize,
    /// Dimension.
    pub dimension: usize,
    /// Time step.
    pub dt: f64,
    /// Integrator.
    pub integrator: String,
    /// Distinct particle masses.
    pub masses: Vec<f64>,
    /// Steps, counted from the start, after which both engines' positions and velocities
    /// were equal bit for bit.
    pub identical_steps: u64,
    /// The first step after which they differed, if any.
    pub first_difference_step: Option<u64>,
    /// `max_i |a_spam,i - a_md,i| / max_i |a_md,i|` at t = 0.
    pub force_max_relative_difference_t0: f64,
    /// Largest minimum-image distance between the twins' positions over the run.
    pub max_position_difference: f64,
    /// Largest velocity difference over the run.
    pub max_velocity_difference: f64,
    /// Final total energy of the MD twin (kinetic + potential).
    pub energy_md: f64,
    /// Final total energy of the SPAM twin (kinetic + internal).
    pub energy_spam: f64,
    /// `energy_spam - energy_md`, final.
    pub energy_offset: f64,
    /// The offset the mapping predicts: `sum_i m_i^2 w(0)/2` for the Lucy pair twin, 0 for
    /// an embedded-atom twin.
    pub energy_offset_expected: f64,
    /// `|offset - expected|` over the energy scale (`|expected|`, or `|E_MD|` when the
    /// expected offset is 0).
    pub energy_offset_relative_error: f64,
    /// The MD twin's largest relative energy drift over the thermodynamic samples (the run
    /// loop's definition, [`isomorph_core::run::relative_energy_drift`]).
    pub md_relative_energy_drift: f64,
    /// Same for SPAM.
    pub spam_relative_energy_drift: f64,
    /// `[t, max_i |r_spam - r_md|]` at each thermodynamic sample.
    pub separation: Vec<[f64; 2]>,
    /// Exponential growth rate of the separation, fitted (least squares on its log) over
    /// the samples where it lies between 1e-12 and 1e-4 spacings; `null` when the twins
    /// never separate or the window has fewer than 3 samples.
    pub separation_growth_rate: Option<f64>,
    /// Largest time at which positions still agreed to 1e-8.
    pub agreement_time_1e_8: f64,
    /// The largest Lyapunov exponent of the MD twin, measured independently (Benettin).
    pub lyapunov_exponent: Option<f64>,
    /// Its standard error.
    pub lyapunov_uncertainty: Option<f64>,
    /// How the MD twin's energy is normalised, in words.
    pub normalisation: String,
    /// Wall-clock seconds.
    pub seconds: f64,
}

/// Says which normalisation of the embedded-atom energy the twins use (THEORY.md 6.5).
fn normalisation(model: &Model, masses: &[f64]) -> String {
    match model {
        Model::Lucy(_) => {
            "pair potential phi = m_i m_j w(r); E_SPAM - E_MD = sum_i m_i^2 w(0)/2 (the self term)".into()
        }
        Model::Barotropic(b) => match &b.eos {
            EosSpec::Cubic { rho0 } => {
                let products: Vec<String> =
                    distinct_masses(masses).iter().map(|m| format!("{:.6}", m * rho0 * rho0)).collect();
                format!(
                    "F_i = m_i e(rho), so Phi = sum_i (m_i/2)(rho_i - rho0)^2; the seed's form sum_i (1/2)(rho_i/rho0 - 1)^2 equals it only when m rho0^2 = 1 (here m rho0^2 = {})",
                    products.join(", ")
                )
            }
            _ => "F_i = m_i e(rho) with e = integral of P/rho^2 (its constant as the EOS defines it); Phi = sum_i F_i(rho_i)".into(),
        },
        other => format!("no MD twin for `{}`", other.kind_name()),
    }
}

impl CompareReport {
    /// A short readable report.
    pub fn to_text(&self) -> String {
        let mut out = String::new();
        let name = self.scene.as_deref().unwrap_or("scene");
        out.push_str(&format!(
            "isomorph compare {name}: SPAM and MD twins, {} particles in {}D, {} steps of dt = {} ({})\n",
            self.n_particles, self.dimension, self.steps, self.dt, self.integrator
        ));
        out.push_str(&format!("  SPAM: {}\n  MD:   {}\n", self.engines[0], self.engines[1]));
        out.push_str(&format!("  masses: {:?}\n  energy normalisation: {}\n", self.masses, self.normalisation));
        out.push_str(&format!(
            "  accelerations at t = 0 differ by {:.2e} of the largest\n",
            self.force_max_relative_difference_t0
        ));
        match self.first_difference_step {
            None => out.push_str(&format!(
                "  trajectories: identical bit for bit after every one of the {} steps\n",
                self.steps
            )),
            Some(k) => out.push_str(&format!(
                "  trajectories: identical bit for bit for the first {} steps; they first differ after step {k} (t = {}),\n    and drift apart to a largest position difference of {:.3e} (velocity {:.3e}); positions agree to 1e-8 until t = {}\n",
                self.identical_steps,
                k as f64 * self.dt,
                self.max_position_difference,
                self.max_velocity_difference,
                self.agreement_time_1e_8
            )),
        }
        match (self.separation_growth_rate, self.lyapunov_exponent, self.lyapunov_uncertainty) {
            (Some(rate), Some(l), Some(u)) => out.push_str(&format!(
                "  separation grows as exp({rate:.4} t); the MD twin's largest Lyapunov exponent is {l:.4} +- {u:.4} (ratio {:.3})\n",
                rate / l
            )),
            (Some(rate), _, _) => out.push_str(&format!("  separation grows as exp({rate:.4} t)\n")),
            (None, Some(l), Some(u)) => out.push_str(&format!(
                "  the MD twin's largest Lyapunov exponent is {l:.4} +- {u:.4} (the twins' separation stayed too small to fit a growth rate)\n"
            )),
            _ => {}
        }
        out.push_str(&format!(
            "  energy: E_MD = {:.12}, E_SPAM = {:.12}\n  offset E_SPAM - E_MD = {:.12}, predicted {:.12} (relative error {:.2e})\n",
            self.energy_md, self.energy_spam, self.energy_offset, self.energy_offset_expected, self.energy_offset_relative_error
        ));
        out.push_str(&format!(
            "  relative energy drift: MD {:.2e}, SPAM {:.2e}\n  time: {:.2} s\n",
            self.md_relative_energy_drift, self.spam_relative_energy_drift, self.seconds
        ));
        out
    }
}

/// What to measure besides the twins themselves.
#[derive(Clone, Debug, Default)]
pub struct CompareOptions {
    /// Also measure the MD twin's largest Lyapunov exponent.
    pub lyapunov: bool,
}

/// Runs the SPAM and MD twins of `scene` (its `engine` field is ignored: both run).
pub fn compare_twins(scene: &Scene, options: &CompareOptions, progress: &mut dyn FnMut(u64)) -> Result<CompareReport> {
    scene.require_single_stage("compare")?;
    crate::with_dimension!(scene.dimension, compare_d(scene, options, progress))
}

/// The Lucy comparison: [`compare_twins`] without the Lyapunov measurement.
pub fn compare_lucy(scene: &Scene, progress: &mut dyn FnMut(u64)) -> Result<CompareReport> {
    compare_twins(scene, &CompareOptions::default(), progress)
}

fn max_difference<const D: usize>(
    a: &ParticleState<D>,
    b: &ParticleState<D>,
    bx: &isomorph_core::geometry::SimulationBox<D>,
) -> (bool, f64, f64) {
    let identical = a.positions == b.positions && a.velocities == b.velocities;
    if identical {
        return (true, 0.0, 0.0);
    }
    let dx = a.positions.iter().zip(&b.positions).map(|(x, y)| bx.displacement(x, y).norm()).fold(0.0, f64::max);
    let dv = a.velocities.iter().zip(&b.velocities).map(|(x, y)| (x - y).norm()).fold(0.0, f64::max);
    (false, dx, dv)
}

/// Least-squares slope of `ln(separation)` against time over the window where the
/// separation lies in `[lo, hi]`.
pub fn growth_rate(separation: &[[f64; 2]], lo: f64, hi: f64) -> Option<f64> {
    let points: Vec<(f64, f64)> =
        separation.iter().filter(|p| p[1] >= lo && p[1] <= hi).map(|p| (p[0], p[1].ln())).collect();
    if points.len() < 3 {
        return None;
    }
    let n = points.len() as f64;
    let mt = points.iter().map(|p| p.0).sum::<f64>() / n;
    let my = points.iter().map(|p| p.1).sum::<f64>() / n;
    let stt: f64 = points.iter().map(|p| (p.0 - mt).powi(2)).sum();
    let sty: f64 = points.iter().map(|p| (p.0 - mt) * (p.1 - my)).sum();
    (stt > 0.0).then(|| sty / stt)
}

/// Follows the twins step by step: the accelerations at t = 0, for how many steps they stay
/// identical bit for bit, and how far apart they drift.
struct TwinObserver {
    report: CompareReport,
    agreeing: bool,
}

impl<const D: usize> Observer<D> for TwinObserver {
    fn begin(&mut self, sims: &mut [Simulation<D>], first: &[Thermo]) -> Result<()> {
        let (md, spam) = (&sims[0], &sims[1]);
        self.report.force_max_relative_difference_t0 = match (md.accelerations(), spam.accelerations()) {
            (Some(a), Some(b)) => {
                let scale = a.iter().map(|x| x.norm()).fold(0.0, f64::max);
                let diff = a.iter().zip(b).map(|(x, y)| (x - y).norm()).fold(0.0, f64::max);
                if scale > 0.0 { diff / scale } else { diff }
            }
            _ => f64::NAN,
        };
        self.report.energy_md = first[0].total;
        self.report.energy_spam = first[1].total;
        Ok(())
    }

    fn after_step(&mut self, sims: &mut [Simulation<D>], info: &StepInfo<'_>) -> Result<Flow> {
        let (md, spam) = (&sims[0], &sims[1]);
        let (same, dx, dv) = max_difference(&md.state, &spam.state, &md.bx);
        let report = &mut self.report;
        if same && report.first_difference_step.is_none() {
            report.identical_steps = info.k;
        } else if !same && report.first_difference_step.is_none() {
            report.first_difference_step = Some(info.k);
        }
        if self.agreeing && dx <= 1e-8 {
            report.agreement_time_1e_8 = md.state.time;
        } else {
            self.agreeing = false;
        }
        report.max_position_difference = report.max_position_difference.max(dx);
        report.max_velocity_difference = report.max_velocity_difference.max(dv);
        if let Some(samples) = info.samples {
            report.energy_md = samples[0].total;
            report.energy_spam = samples[1].total;
            report.separation.push([md.state.time, dx]);
        }
        Ok(Flow::Continue)
    }
}

fn compare_d<const D: usize>(
    scene: &Scene,
    options: &CompareOptions,
    progress: &mut dyn FnMut(u64),
) -> Result<CompareReport> {
    let model = spam_model(&scene.model)?;
    let (initial, bx) = scene.initial_state::<D>()?;
    let md = build_engine::<D>(scene, EngineKind::Md, &bx)?;
    let spam = build_engine::<D>(scene, EngineKind::Spam, &bx)?;
    let expected = energy_offset(&scene.model, &initial.masses, D)?;
    let masses = initial.masses.clone();
    let n_particles = initial.len();
    let report = CompareReport {
        scene: scene.name.clone(),
        engines: [spam.description.clone(), md.description.clone()],
        steps: scene.steps,
        n_particles,
        dimension: D,
        dt: scene.dt,
        integrator: scene.integrator.name().into(),
        masses: distinct_masses(&masses),
        identical_steps: 0,
        first_difference_step: None,
        force_max_relative_difference_t0: f64::NAN,
        max_position_difference: 0.0,
        max_velocity_difference: 0.0,
        energy_md: 0.0,
        energy_spam: 0.0,
        energy_offset: 0.0,
        energy_offset_expected: expected,
        energy_offset_relative_error: 0.0,
        md_relative_energy_drift: 0.0,
        spam_relative_energy_drift: 0.0,
        separation: vec![[0.0, 0.0]],
        separation_growth_rate: None,
        agreement_time_1e_8: 0.0,
        lyapunov_exponent: None,
        lyapunov_uncertainty: None,
        normalisation: normalisation(&model, &masses),
        seconds: 0.0,
    };
    let mut sims = [
        Simulation::new(md, scene.integrator, initial.clone(), bx.clone()),
        Simulation::new(spam, scene.integrator, initial, bx.clone()),
    ];
    let config = LoopConfig {
        dt: scene.dt,
        steps: scene.steps,
        thermo_every: Some(scene.output.thermo_every),
        max_relative_energy_drift: Some(scene.output.max_relative_energy_drift),
        check_time_step: true,
        sample_last: true,
    };
    let mut twins = TwinObserver { report, agreeing: true };
    let looped = run_loop(&mut sims, &config, &mut [&mut twins], progress)?;
    let mut report = twins.report;
    report.seconds = looped.seconds;
    report.md_relative_energy_drift = looped.max_relative_energy_drift[0];
    report.spam_relative_energy_drift = looped.max_relative_energy_drift[1];
    report.energy_offset = report.energy_spam - report.energy_md;
    let offset_scale = if expected != 0.0 { expected.abs() } else { report.energy_md.abs().max(f64::MIN_POSITIVE) };
    report.energy_offset_relative_error = (report.energy_offset - expected).abs() / offset_scale;
    let spacing = (bx.volume() / n_particles as f64).powf(1.0 / D as f64);
    report.separation_growth_rate = growth_rate(&report.separation, 1e-12 * spacing, 1e-4 * spacing);
    if options.lyapunov {
        let mut md_scene = scene.clone();
        md_scene.engine = EngineKind::Md;
        let ly = lyapunov(&md_scene, &LyapunovOptions::default(), &mut |_| {})?;
        report.lyapunov_exponent = Some(ly.lyapunov_exponent);
        report.lyapunov_uncertainty = Some(ly.uncertainty);
    }
    Ok(report)
}
