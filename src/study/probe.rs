//! Perturbations seeded into a run's initial state, and the probe that follows one through
//! the run: a lattice mode's amplitude by projection (or an rms), sampled as the run goes, and
//! a rate fitted to it (decay, growth, frequency, or the growth of an oscillation's envelope).

use isomorph_core::geometry::SimulationBox;
use isomorph_core::rng::Rng;
use isomorph_core::state::ParticleState;
use isomorph_core::{CoreError, Result, Vector};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Which per-particle quantity a seed or probe is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Field {
    /// The velocity.
    Velocity,
    /// The displacement from the initial position.
    Displacement,
    /// The specific energy.
    Energy,
}

/// A spatial pattern over the particles' initial positions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub enum Pattern {
    /// `sin(2 pi sum_a n_a (x_a - lower_a)/L_a)`: wave numbers per axis, in box wavelengths.
    Wave(Vec<f64>),
    /// `(-1)^row`, rows counted along this axis: the lattice's row mode.
    Row(usize),
    /// `(x_a - lower_a)/L_a` along this axis: a linear profile (a shear flow's start).
    Linear(usize),
    /// Seeded uniform values in `[-1, 1]` with zero mean (a probe: the rms of the field).
    Random,
}

impl Pattern {
    fn validate<const D: usize>(&self) -> Result<()> {
        match self {
            Pattern::Wave(n) if n.len() != D || n.iter().all(|&x| x == 0.0) || n.iter().any(|x| !x.is_finite()) => {
                Err(CoreError::invalid("pattern.wave", format!("{D} finite wave numbers, not all zero, got {n:?}")))
            }
            Pattern::Row(a) | Pattern::Linear(a) if *a >= D => {
                Err(CoreError::invalid("pattern", format!("an axis below {D}, got {a}")))
            }
            _ => Ok(()),
        }
    }

    /// The pattern's wave vector, where it has one.
    pub fn wave_vector<const D: usize>(
        &self,
        bx: &SimulationBox<D>,
        rows: impl Fn(usize) -> usize,
    ) -> Option<Vector<D>> {
        match self {
            Pattern::Wave(n) => Some(Vector::<D>::from_fn(|a, _| 2.0 * PI * n[a] / bx.lengths()[a])),
            Pattern::Row(axis) => {
                Some(Vector::<D>::from_fn(|a, _| if a == *axis { PI * rows(a) as f64 / bx.lengths()[a] } else { 0.0 }))
            }
            _ => None,
        }
    }

    /// The pattern's value at each of `positions`.
    pub fn values<const D: usize>(&self, positions: &[Vector<D>], bx: &SimulationBox<D>, seed: u64) -> Vec<f64> {
        let lower = bx.lower();
        let lengths = bx.lengths();
        match self {
            Pattern::Wave(n) => positions
                .iter()
                .map(|x| (2.0 * PI * (0..D).map(|a| n[a] * (x[a] - lower[a]) / lengths[a]).sum::<f64>()).sin())
                .collect(),
            Pattern::Row(axis) => {
                let rows = distinct_rows(positions, *axis);
                positions
                    .iter()
                    .map(|x| {
                        let row = rows.partition_point(|&c| c < x[*axis] - ROW_TOLERANCE);
                        if row % 2 == 0 { 1.0 } else { -1.0 }
                    })
                    .collect()
            }
            Pattern::Linear(axis) => positions.iter().map(|x| (x[*axis] - lower[*axis]) / lengths[*axis]).collect(),
            Pattern::Random => {
                let mut rng = Rng::new(seed);
                let mut values: Vec<f64> = positions.iter().map(|_| 2.0 * rng.uniform() - 1.0).collect();
                let mean = values.iter().sum::<f64>() / values.len().max(1) as f64;
                values.iter_mut().for_each(|v| *v -= mean);
                values
            }
        }
    }
}

/// Coordinates closer than this belong to one row.
const ROW_TOLERANCE: f64 = 1e-6;

/// The distinct coordinates of `positions` along `axis`, ascending: a lattice's rows.
fn distinct_rows<const D: usize>(positions: &[Vector<D>], axis: usize) -> Vec<f64> {
    let mut coords: Vec<f64> = positions.iter().map(|x| x[axis]).collect();
    coords.sort_by(f64::total_cmp);
    let mut rows: Vec<f64> = Vec::new();
    for c in coords {
        if rows.last().is_none_or(|&last| c - last > ROW_TOLERANCE) {
            rows.push(c);
        }
    }
    rows
}

/// The number of distinct rows of `positions` along `axis` (a lattice's rows).
pub fn row_count<const D: usize>(positions: &[Vector<D>], axis: usize) -> usize {
    distinct_rows(positions, axis).len()
}

/// A perturbation added to the initial state: `amplitude * pattern` in one component of a field.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeedSpec {
    /// The field perturbed.
    pub field: Field,
    /// The component (velocity, displacement); every component for a random pattern without one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub component: Option<usize>,
    /// The pattern.
    pub pattern: Pattern,
    /// Its amplitude.
    pub amplitude: f64,
    /// Seed of a random pattern (default 1).
    #[serde(default = "one")]
    pub seed: u64,
}

fn one() -> u64 {
    1
}

impl SeedSpec {
    /// Checks what does not depend on the dimension.
    pub fn validate(&self) -> Result<()> {
        if !self.amplitude.is_finite() {
            return Err(CoreError::invalid("amplitude", format!("a finite amplitude, got {}", self.amplitude)));
        }
        if self.field == Field::Energy && self.component.is_some() {
            return Err(CoreError::invalid("component", "none for the specific energy (a scalar)"));
        }
        Ok(())
    }

    /// Adds the perturbation to `state` (whose positions are `initial`); positions stay in the box.
    pub fn apply<const D: usize>(
        &self,
        state: &mut ParticleState<D>,
        initial: &[Vector<D>],
        bx: &SimulationBox<D>,
    ) -> Result<()> {
        self.pattern.validate::<D>()?;
        if let Some(c) = self.component
            && c >= D
        {
            return Err(CoreError::invalid("component", format!("an axis below {D}, got {c}")));
        }
        let components: Vec<usize> = match self.component {
            Some(c) => vec![c],
            None if self.pattern == Pattern::Random => (0..D).collect(),
            None => vec![0],
        };
        for (k, &c) in components.iter().enumerate() {
            let values = self.pattern.values(initial, bx, self.seed.wrapping_add(k as u64 * 7919));
            for (i, s) in values.iter().enumerate() {
                let d = self.amplitude * s;
                match self.field {
                    Field::Velocity => state.velocities[i][c] += d,
                    Field::Displacement => state.positions[i][c] += d,
                    Field::Energy => {
                        if k == 0 {
                            state.specific_energy[i] += d;
                        }
                    }
                }
            }
        }
        if self.field == Field::Displacement {
            for x in &mut state.positions {
                bx.wrap(x);
            }
        }
        Ok(())
    }
}

/// What is fitted to a probe's amplitude.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Fit {
    /// `-d ln a/dt`: a decaying mode.
    Decay,
    /// `d ln a/dt`: a growing one (an instability), over the amplitude window.
    Growth,
    /// The frequency of a standing wave from its zero crossings; the rate is `omega/|k|`, its speed.
    Frequency,
    /// The growth rate of an oscillation's envelope (`ln` of its peaks), and its frequency.
    Envelope,
}

/// A prediction a probe's rate is compared with.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Expected {
    /// A number.
    Value(f64),
    /// A named prediction: `shear-decay` (`nu k^2`), `sound-speed` (`c`), `lattice-growth`
    /// (`sqrt(-min omega^2)` of THEORY.md 16.1), `lattice-mode-growth` (`sqrt(max(0, -omega^2))`
    /// of the probe's own mode, its wave vector and component), `lattice-decay` (the viscous operator's rate
    /// on the probe's lattice mode), `heat-sound-growth` (`((gamma-1)/(4 gamma)) omega (omega dt)^3`,
    /// velocity Verlet's anti-damping of heat-carrying sound, THEORY.md 10.1).
    Named(String),
}

/// The probe.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProbeSpec {
    /// The field followed.
    pub field: Field,
    /// The component (default 0; with a random pattern, none means the rms over all).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub component: Option<usize>,
    /// The pattern projected on (`random`: the rms of the field's change instead).
    pub pattern: Pattern,
    /// Remove the least-squares line of the field along the pattern's axis before
    /// projecting (a shear profile's own projection on the row mode).
    #[serde(default)]
    pub detrend: bool,
    /// What is fitted.
    pub fit: Fit,
    /// Fit only samples whose amplitude lies in `[lo, hi]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window: Option<[f64; 2]>,
    /// The prediction.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub expected: Option<Expected>,
    /// Stop the run once the amplitude exceeds this (an instability that has grown enough).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stop_above: Option<f64>,
}

impl ProbeSpec {
    /// Checks what does not depend on the dimension.
    pub fn validate(&self) -> Result<()> {
        if let Some([lo, hi]) = self.window
            && !(lo >= 0.0 && hi > lo)
        {
            return Err(CoreError::invalid("window", format!("0 <= lo < hi, got [{lo}, {hi}]")));
        }
        if let Some(Expected::Named(name)) = &self.expected
            && !EXPECTED_NAMES.contains(&name.as_str())
        {
            return Err(CoreError::invalid(
                "expected",
                format!("a number or one of {}, got {name:?}", EXPECTED_NAMES.join(", ")),
            ));
        }
        if matches!(self.fit, Fit::Frequency | Fit::Envelope) && self.pattern == Pattern::Random {
            return Err(CoreError::invalid(
                "fit",
                "a wave or row pattern for a frequency (a random pattern has no wave vector)",
            ));
        }
        Ok(())
    }
}

/// The named predictions.
pub const EXPECTED_NAMES: &[&str] =
    &["shear-decay", "sound-speed", "lattice-growth", "lattice-mode-growth", "lattice-decay", "heat-sound-growth"];

/// A probe attached to a run: its pattern values over the initial positions and the samples.
#[derive(Clone, Debug)]
pub struct Probe<const D: usize> {
    spec: ProbeSpec,
    initial: Vec<Vector<D>>,
    pattern: Vec<f64>,
    norm: f64,
    wave_number: Option<f64>,
    /// `(t, amplitude)` samples.
    pub samples: Vec<(f64, f64)>,
}

impl<const D: usize> Probe<D> {
    /// A probe of `spec` for a run starting from positions `initial` (before any seeded
    /// displacement) in `bx`.
    pub fn new(spec: &ProbeSpec, initial: &[Vector<D>], bx: &SimulationBox<D>) -> Result<Self> {
        spec.pattern.validate::<D>()?;
        if let Some(c) = spec.component
            && c >= D
        {
            return Err(CoreError::invalid("experiment.probe.component", format!("an axis below {D}, got {c}")));
        }
        let pattern = spec.pattern.values(initial, bx, 1);
        let norm = pattern.iter().map(|s| s * s).sum::<f64>();
        let wave_number = spec.pattern.wave_vector(bx, |a| row_count(initial, a)).map(|k| k.norm());
        Ok(Self { spec: spec.clone(), initial: initial.to_vec(), pattern, norm, wave_number, samples: Vec::new() })
    }

    /// `|k|` of the probe's pattern, where it has one.
    pub fn wave_number(&self) -> Option<f64> {
        self.wave_number
    }

    /// The probe's spec.
    pub fn spec(&self) -> &ProbeSpec {
        &self.spec
    }

    fn field(&self, state: &ParticleState<D>, bx: &SimulationBox<D>, i: usize, c: usize) -> f64 {
        match self.spec.field {
            Field::Velocity => state.velocities[i][c],
            Field::Displacement => bx.displacement(&state.positions[i], &self.initial[i])[c],
            Field::Energy => state.specific_energy[i],
        }
    }

    /// The amplitude of `state`.
    pub fn amplitude(&self, state: &ParticleState<D>, bx: &SimulationBox<D>) -> f64 {
        let n = state.len();
        if self.spec.pattern == Pattern::Random {
            let components: Vec<usize> = match self.spec.component {
                Some(c) => vec![c],
                None if self.spec.field == Field::Energy => vec![0],
                None => (0..D).collect(),
            };
            let mut sum = 0.0;
            for i in 0..n {
                for &c in &components {
                    let f = self.field(state, bx, i, c);
                    sum += f * f;
                }
            }
            return (sum / n as f64).sqrt();
        }
        let c = self.spec.component.unwrap_or(0);
        let mut values: Vec<f64> = (0..n).map(|i| self.field(state, bx, i, c)).collect();
        if self.spec.detrend {
            let axis = match self.spec.pattern {
                Pattern::Row(a) | Pattern::Linear(a) => a,
                _ => 0,
            };
            let xs: Vec<f64> = self.initial.iter().map(|x| x[axis]).collect();
            let (slope, intercept) = line_fit(&xs, &values);
            for (f, x) in values.iter_mut().zip(&xs) {
                *f -= intercept + slope * x;
            }
        }
        values.iter().zip(&self.pattern).map(|(f, s)| f * s).sum::<f64>() / self.norm
    }

    /// Records a sample of `state`.
    pub fn sample(&mut self, state: &ParticleState<D>, bx: &SimulationBox<D>) -> f64 {
        let a = self.amplitude(state, bx);
        self.samples.push((state.time, a));
        a
    }

    /// The fitted rate, and for a frequency or envelope fit the angular frequency.
    pub fn fit(&self) -> Result<(f64, Option<f64>)> {
        let in_window = |a: f64| self.spec.window.is_none_or(|[lo, hi]| a.abs() >= lo && a.abs() <= hi);
        match self.spec.fit {
            Fit::Decay | Fit::Growth => {
                let points: Vec<(f64, f64)> = self
                    .samples
                    .iter()
                    .filter(|(_, a)| a.is_finite() && *a != 0.0 && in_window(*a))
                    .map(|(t, a)| (*t, a.abs().ln()))
                    .collect();
                if self.spec.fit == Fit::Decay
                    && self.spec.window.is_none()
                    && self.samples.windows(2).any(|w| w[0].1 * w[1].1 < 0.0)
                {
                    return Err(CoreError::invalid(
                        "probe",
                        "a mode that keeps its sign while it decays (this one changed sign: it oscillates; fit its envelope)",
                    ));
                }
                if points.len() < 3 {
                    return Err(CoreError::invalid(
                        "probe",
                        format!("at least 3 samples in the fit window, got {} of {}", points.len(), self.samples.len()),
                    ));
                }
                let (ts, ls): (Vec<f64>, Vec<f64>) = points.into_iter().unzip();
                let (slope, _) = line_fit(&ts, &ls);
                Ok((if self.spec.fit == Fit::Decay { -slope } else { slope }, None))
            }
            Fit::Frequency => {
                let omega = self.angular_frequency()?;
                let k = self.wave_number.ok_or_else(|| CoreError::invalid("probe", "a pattern with a wave vector"))?;
                Ok((omega / k, Some(omega)))
            }
            Fit::Envelope => {
                let omega = self.angular_frequency()?;
                let s = &self.samples;
                let peaks: Vec<(f64, f64)> = (1..s.len().saturating_sub(1))
                    .filter(|&k| s[k].1.abs() >= s[k - 1].1.abs() && s[k].1.abs() > s[k + 1].1.abs())
                    .filter(|&k| in_window(s[k].1))
                    .map(|k| (s[k].0, s[k].1.abs().ln()))
                    .collect();
                if peaks.len() < 3 {
                    return Err(CoreError::invalid(
                        "probe",
                        format!("at least 3 peaks of the oscillation, got {}", peaks.len()),
                    ));
                }
                let (ts, ls): (Vec<f64>, Vec<f64>) = peaks.into_iter().unzip();
                Ok((line_fit(&ts, &ls).0, Some(omega)))
            }
        }
    }

    /// `omega` from the zero crossings of the amplitude: `t_n = t_0 + n pi/omega`.
    fn angular_frequency(&self) -> Result<f64> {
        let mut crossings = Vec::new();
        for w in self.samples.windows(2) {
            let ((t0, a0), (t1, a1)) = (w[0], w[1]);
            if a0 != 0.0 && a0.signum() != a1.signum() {
                crossings.push(t0 + (t1 - t0) * a0 / (a0 - a1));
            }
        }
        if crossings.len() < 2 {
            return Err(CoreError::invalid(
                "probe",
                format!("at least two zero crossings of the wave for its frequency, saw {}", crossings.len()),
            ));
        }
        let ns: Vec<f64> = (0..crossings.len()).map(|k| k as f64).collect();
        let (half_period, _) = line_fit(&ns, &crossings);
        Ok(PI / half_period)
    }
}

/// Least-squares `(slope, intercept)` of `y` against `x`.
pub fn line_fit(x: &[f64], y: &[f64]) -> (f64, f64) {
    let n = x.len().min(y.len()) as f64;
    if n < 1.0 {
        return (f64::NAN, f64::NAN);
    }
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        sxy += (a - mx) * (b - my);
        sxx += (a - mx) * (a - mx);
    }
    let slope = if sxx > 0.0 { sxy / sxx } else { f64::NAN };
    (slope, my - slope * mx)
}
