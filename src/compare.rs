//! `isomorph compare`: run a scene's SPAM and MD twins from one identical initial state with
//! the same integrator and `dt`, and measure how far apart they are.

use crate::engines::build_engine;
use isomorph_core::integrator::Integrator;
use isomorph_core::kernel::{Lucy, WeightFunction};
use isomorph_core::observables::kinetic_energy;
use isomorph_core::scene::{EngineKind, Scene};
use isomorph_core::state::ParticleState;
use isomorph_core::{CoreError, Result};
use isomorph_md::model::MdModel;
use serde::Serialize;

/// The comparison's findings; `--json` prints this.
#[derive(Clone, Debug, Serialize)]
pub struct CompareReport {
    /// Scene name.
    pub scene: Option<String>,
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
    /// The offset the isomorphism predicts: `sum_i m_i^2 w(0)/2` (`N m^2 w(0)/2`).
    pub energy_offset_expected: f64,
    /// `|offset - expected| / expected`.
    pub energy_offset_relative_error: f64,
    /// Largest `|E_md(t) - E_md(0)| / |E_md(0)|` over the thermodynamic samples.
    pub md_relative_energy_drift: f64,
    /// Same for SPAM.
    pub spam_relative_energy_drift: f64,
    /// `[t, max_i |r_spam - r_md|]` at each thermodynamic sample.
    pub separation: Vec<[f64; 2]>,
    /// Wall-clock seconds.
    pub seconds: f64,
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
        out.push_str(&format!("  masses: {:?}\n", self.masses));
        match self.first_difference_step {
            None => out.push_str(&format!(
                "  trajectories: identical bit for bit after every one of the {} steps\n",
                self.steps
            )),
            Some(k) => out.push_str(&format!(
                "  trajectories: identical bit for bit for the first {} steps; they first differ after step {k} (t = {}),\n    and drift apart to a largest position difference of {:.3e} (velocity {:.3e})\n",
                self.identical_steps,
                k as f64 * self.dt,
                self.max_position_difference,
                self.max_velocity_difference
            )),
        }
        out.push_str(&format!(
            "  energy: E_MD = {:.12}, E_SPAM = {:.12}\n  offset E_SPAM - E_MD = {:.12}, predicted sum m^2 w(0)/2 = {:.12} (relative error {:.2e})\n",
            self.energy_md, self.energy_spam, self.energy_offset, self.energy_offset_expected, self.energy_offset_relative_error
        ));
        out.push_str(&format!(
            "  relative energy drift: MD {:.2e}, SPAM {:.2e}\n  time: {:.2} s\n",
            self.md_relative_energy_drift, self.spam_relative_energy_drift, self.seconds
        ));
        out
    }
}

/// Runs the Lucy twins of `scene` (its `engine` field is ignored: both run).
pub fn compare_lucy(scene: &Scene, progress: &mut dyn FnMut(u64)) -> Result<CompareReport> {
    crate::with_dimension!(scene.dimension, compare_lucy_d(scene, progress))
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

fn compare_lucy_d<const D: usize>(scene: &Scene, progress: &mut dyn FnMut(u64)) -> Result<CompareReport> {
    let h = match MdModel::from_value(&scene.model)? {
        MdModel::Lucy { h } => h,
    };
    let w0 = Lucy::new(D, h)?.value(0.0);
    let (initial, bx) = scene.initial_state::<D>()?;
    let mut md_state = initial.clone();
    let mut spam_state = initial;
    let mut md = build_engine::<D>(scene, EngineKind::Md, &bx)?;
    let mut spam = build_engine::<D>(scene, EngineKind::Spam, &bx)?;
    let mut md_int = Integrator::<D>::new(scene.integrator);
    let mut spam_int = Integrator::<D>::new(scene.integrator);

    let energy = |int: &mut Integrator<D>, e: &mut crate::engines::Engine<D>, s: &mut ParticleState<D>| -> Result<f64> {
        let eval = int.evaluate(e.dynamics.as_mut(), s)?;
        Ok(kinetic_energy(s) + eval.potential_energy)
    };
    let md_e0 = energy(&mut md_int, &mut md, &mut md_state)?;
    let spam_e0 = energy(&mut spam_int, &mut spam, &mut spam_state)?;
    let mut report = CompareReport {
        scene: scene.name.clone(),
        steps: scene.steps,
        n_particles: md_state.len(),
        dimension: D,
        dt: scene.dt,
        integrator: scene.integrator.name().into(),
        masses: distinct(&md_state.masses),
        identical_steps: 0,
        first_difference_step: None,
        max_position_difference: 0.0,
        max_velocity_difference: 0.0,
        energy_md: md_e0,
        energy_spam: spam_e0,
        energy_offset: spam_e0 - md_e0,
        energy_offset_expected: 0.5 * w0 * md_state.masses.iter().map(|m| m * m).sum::<f64>(),
        energy_offset_relative_error: 0.0,
        md_relative_energy_drift: 0.0,
        spam_relative_energy_drift: 0.0,
        separation: vec![[0.0, 0.0]],
        seconds: 0.0,
    };
    let start = std::time::Instant::now();
    for k in 1..=scene.steps {
        md_int.step(md.dynamics.as_mut(), &mut md_state, scene.dt)?;
        spam_int.step(spam.dynamics.as_mut(), &mut spam_state, scene.dt)?;
        let (same, dx, dv) = max_difference(&md_state, &spam_state, &bx);
        if same && report.first_difference_step.is_none() {
            report.identical_steps = k;
        } else if !same && report.first_difference_step.is_none() {
            report.first_difference_step = Some(k);
        }
        report.max_position_difference = report.max_position_difference.max(dx);
        report.max_velocity_difference = report.max_velocity_difference.max(dv);
        if k % scene.output.thermo_every == 0 || k == scene.steps {
            let e_md = energy(&mut md_int, &mut md, &mut md_state)?;
            let e_spam = energy(&mut spam_int, &mut spam, &mut spam_state)?;
            if !(e_md.is_finite() && e_spam.is_finite()) {
                return Err(CoreError::Unstable {
                    step: k,
                    time: md_state.time,
                    reason: format!("energy not finite (MD {e_md}, SPAM {e_spam}); reduce dt (now {})", scene.dt),
                });
            }
            report.md_relative_energy_drift = report.md_relative_energy_drift.max(((e_md - md_e0) / md_e0).abs());
            report.spam_relative_energy_drift =
                report.spam_relative_energy_drift.max(((e_spam - spam_e0) / spam_e0).abs());
            if report.md_relative_energy_drift > scene.output.max_relative_energy_drift {
                return Err(CoreError::Unstable {
                    step: k,
                    time: md_state.time,
                    reason: format!(
                        "the MD total energy drifted by {:.3e} of its initial value (limit {}); reduce dt (now {})",
                        report.md_relative_energy_drift, scene.output.max_relative_energy_drift, scene.dt
                    ),
                });
            }
            report.energy_md = e_md;
            report.energy_spam = e_spam;
            report.separation.push([md_state.time, dx]);
        }
        progress(k);
    }
    report.seconds = start.elapsed().as_secs_f64();
    report.energy_offset = report.energy_spam - report.energy_md;
    report.energy_offset_relative_error =
        ((report.energy_offset - report.energy_offset_expected) / report.energy_offset_expected).abs();
    Ok(report)
}

fn distinct(masses: &[f64]) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    for &m in masses {
        if !out.contains(&m) {
            out.push(m);
        }
    }
    out
}
