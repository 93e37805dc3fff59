//! A study's specification (`SPEC.json`): a base scene, the axes varied over it, what each
//! run does and measures, and the charts drawn from the results. Unknown fields are errors.
//!
//! ```json
//! {
//!   "name": "integrators-lucy",
//!   "scene": "lucy",
//!   "set": ["n=400", "temperature=0.05"],
//!   "axes": [
//!     {"key": "integrator", "values": ["velocity-verlet", "leapfrog", "rk4"]},
//!     {"key": "dt", "values": [0.025, 0.05, 0.1]}
//!   ],
//!   "duration": 10,
//!   "reference": {"set": ["dt=0.005", "integrator=rk4"]},
//!   "charts": [{"kind": "error-cost", "file": "error_cost.png", "y": "reference_error", "curves": ["integrator"]}]
//! }
//! ```

use super::probe::{ProbeSpec, SeedSpec};
use crate::scenes;
use isomorph_core::scene::Scene;
use isomorph_core::{CoreError, Result};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// The whole specification.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudySpec {
    /// A short name for reports and chart titles.
    pub name: String,
    /// What the study asks.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// The base scene: a built-in scene's name (`lucy`, `eam`), a scene file (relative to the
    /// spec), or a scene object.
    pub scene: Value,
    /// Overrides of the base scene, `KEY=VALUE` as `--set` takes them, applied before the axes.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub set: Vec<String>,
    /// The axes; the study runs their product.
    #[serde(default)]
    pub axes: Vec<Axis>,
    /// Physical time each run covers: `steps = round(duration/dt)` (after the axes).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration: Option<f64>,
    /// What each run does.
    #[serde(default)]
    pub experiment: Experiment,
    /// What each run measures besides cost, energy and stability.
    #[serde(default)]
    pub measures: Measures,
    /// A reference run for each run: the run's scene with these overrides (a smaller `dt`, a
    /// larger `N`); runs with the same reference scene share one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference: Option<Reference>,
    /// Find, for each combination of the axes, the largest stable value of one key by bisection.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bisect: Option<Bisect>,
    /// Apply the run loop's time-step policy (refuse a `dt` above an engine's limit). Off to
    /// explore beyond the limits.
    #[serde(default = "yes")]
    pub time_step_policy: bool,
    /// The relative energy drift that makes a run unstable (default: the scene's
    /// `output.max_relative_energy_drift`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_relative_energy_drift: Option<f64>,
    /// Steps between energy samples (default: the scene's `output.thermo_every`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sample_every: Option<u64>,
    /// The charts.
    #[serde(default)]
    pub charts: Vec<ChartSpec>,
}

fn yes() -> bool {
    true
}

/// One axis: a scene path and its values, or (without `key`) a list of override sets.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axis {
    /// A `--set` path (`dt`, `integrator`, `model.h`, `lattice.cells.0`, `stages.1.steps`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub key: Option<String>,
    /// The axis's name in results and charts (default: `key`); required without `key`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// The values. Without `key`, each is an object of `path: value` overrides applied
    /// together, with an optional `"label"` entry naming it.
    pub values: Vec<Value>,
}

impl Axis {
    /// The axis's name.
    pub fn name(&self) -> &str {
        self.name.as_deref().or(self.key.as_deref()).unwrap_or("axis")
    }
}

/// What each run does.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Experiment {
    /// Run the scene, optionally seeding perturbations and following one (a probe).
    Run {
        /// Perturbations added to the initial state.
        #[serde(default)]
        seed: Vec<SeedSpec>,
        /// One perturbation followed through the run, with a fitted rate.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        probe: Option<ProbeSpec>,
    },
    /// Run `steps` forward, reverse the velocities, run `steps` back, and measure how far
    /// from the start the state returned (bit for bit or not).
    Reversal,
    /// Run the scene's SPAM and MD twins together (`isomorph compare`): their separation,
    /// its growth rate, the horizon of agreement to 1e-8, and the Lyapunov exponent.
    Twins {
        /// Also measure the MD twin's largest Lyapunov exponent.
        #[serde(default)]
        lyapunov: bool,
    },
}

impl Default for Experiment {
    fn default() -> Self {
        Experiment::Run { seed: Vec::new(), probe: None }
    }
}

/// Extra measurements of each run.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Measures {
    /// The fastest oscillation frequency `omega_max` of the initial state, from the engine's
    /// own Hessian (Lanczos on `da/dx`), and the growth rate of its most unstable mode; and the
    /// linear bound `c/omega_max` of the run's integrator (`c` = 2, or 2.83 for RK4).
    #[serde(default)]
    pub spectrum: bool,
    /// The fastest decay rate `lambda_max` of the velocity-dependent rates (Lanczos on
    /// `da/dv`), and the bound `z/lambda_max` of the run's integrator (`z` = 1, or 2.79 for RK4).
    #[serde(default)]
    pub decay_spectrum: bool,
    /// The lattice-sum linear theory of THEORY.md 16.1 on the initial (perfect) lattice:
    /// `omega_max` and the growth rate `sqrt(-min omega^2)` over the box's wave vectors.
    #[serde(default)]
    pub lattice: bool,
    /// The fraction of particles whose nearest neighbour is closer than `distance` spacings.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pairing: Option<Pairing>,
    /// The largest Lyapunov exponent of the run's scene (Benettin), with its own steps.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lyapunov: Option<LyapunovMeasure>,
}

/// How pairs are counted.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pairing {
    /// The nearest-neighbour distance, in lattice spacings `(V/N)^(1/D)`, below which a
    /// particle is paired.
    pub distance: f64,
    /// The fraction of the run after which samples are averaged (default 0.5).
    #[serde(default = "half")]
    pub after: f64,
    /// Samples over the averaged part (default 10).
    #[serde(default = "ten")]
    pub samples: u64,
}

fn half() -> f64 {
    0.5
}
fn ten() -> u64 {
    10
}

/// A Lyapunov measurement of each run's scene.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LyapunovMeasure {
    /// Steps of the measurement.
    pub steps: u64,
    /// Steps between renormalisations (default 20).
    #[serde(default = "twenty")]
    pub every: u64,
}

fn twenty() -> u64 {
    20
}

/// The reference of each run.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reference {
    /// `KEY=VALUE` overrides turning a run's scene into its reference.
    pub set: Vec<String>,
}

/// A bisection for the largest stable value of `key`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bisect {
    /// The key (usually `dt`).
    pub key: String,
    /// A value expected to be stable.
    pub low: f64,
    /// A value expected to be unstable.
    pub high: f64,
    /// Bisection steps (geometric midpoints) after the two ends; the bracket shrinks by
    /// `2^-iterations` in `ln(high/low)`.
    #[serde(default = "eight")]
    pub iterations: u32,
}

fn eight() -> u32 {
    8
}

/// A chart drawn from the results.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ChartSpec {
    /// Error against cost on log-log axes, one curve per method, the Pareto front marked.
    ErrorCost {
        /// PNG file name in the output folder.
        file: String,
        /// Title (default: the study's name).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        title: Option<String>,
        /// The cost (default `particle_evaluations_per_time`).
        #[serde(default = "default_cost")]
        x: String,
        /// The error.
        y: String,
        /// Axis names whose values make a curve's label (one curve per method).
        #[serde(default)]
        curves: Vec<String>,
    },
    /// A parameter plane coloured by outcome, with predicted limits drawn over it.
    StabilityMap {
        /// PNG file name.
        file: String,
        /// Title.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        title: Option<String>,
        /// The horizontal axis: an axis name or a metric.
        x: String,
        /// The vertical axis (default: the bisection key).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        y: Option<String>,
        /// Axis names that split the runs into panels (one per integrator, say).
        #[serde(default)]
        panels: Vec<String>,
        /// Metrics drawn as lines over the plane (`sound_limit`, `oscillation_bound`, ...).
        #[serde(default)]
        predicted: Vec<String>,
        /// Logarithmic horizontal axis.
        #[serde(default)]
        log_x: bool,
    },
    /// Any metric against any axis or metric, one curve per method, with fitted slopes.
    Line {
        /// PNG file name.
        file: String,
        /// Title.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        title: Option<String>,
        /// Horizontal: an axis name or a metric.
        x: String,
        /// Vertical: one or more metrics (each a curve per method).
        y: Vec<String>,
        /// Axis names whose values make a curve's label.
        #[serde(default)]
        curves: Vec<String>,
        /// Logarithmic axes.
        #[serde(default)]
        log_x: bool,
        /// Logarithmic vertical axis.
        #[serde(default)]
        log_y: bool,
        /// Fit `ln y` (log-log: `ln y` against `ln x`, a power; else against `x`, a rate) over
        /// points whose `y` lies in this window; the slopes go to results.json.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        fit: Option<[f64; 2]>,
    },
}

fn default_cost() -> String {
    "particle_evaluations_per_time".into()
}

impl ChartSpec {
    /// The PNG's file name.
    pub fn file(&self) -> &str {
        match self {
            ChartSpec::ErrorCost { file, .. } | ChartSpec::StabilityMap { file, .. } | ChartSpec::Line { file, .. } => {
                file
            }
        }
    }
}

/// A study ready to run: the spec, the base scene, and where relative files are.
#[derive(Clone, Debug)]
pub struct Study {
    /// The spec.
    pub spec: StudySpec,
    /// The base scene, with the spec's `set` applied.
    pub base: Scene,
}

/// One point of the product of the axes: the overrides that make its scene, and its labels.
#[derive(Clone, Debug)]
pub struct Point {
    /// `(axis name, value)` for each axis, in order.
    pub values: Vec<(String, Value)>,
    /// The `KEY=VALUE` overrides of this point (axes in order; `steps` last if `duration`).
    pub overrides: Vec<String>,
}

impl Study {
    /// Parses a spec from JSON text; `dir` is where its relative paths start, `name` is for errors.
    pub fn from_json(text: &str, dir: &Path, name: &str) -> Result<Self> {
        let value: Value =
            serde_json::from_str(text).map_err(|e| CoreError::parse(name, Some(e.line()), e.to_string()))?;
        let spec: StudySpec =
            serde_json::from_value(value).map_err(|e| CoreError::parse(name, None, format!("a study spec: {e}")))?;
        Self::new(spec, dir)
    }

    /// Reads a spec file.
    pub fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| CoreError::io(path.display().to_string(), e))?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Self::from_json(&text, &dir, &path.display().to_string())
    }

    /// Checks `spec` and loads its base scene.
    pub fn new(spec: StudySpec, dir: &Path) -> Result<Self> {
        let base = load_scene(&spec.scene, dir)?.with_overrides(&spec.set).map_err(|e| e.within("set"))?;
        base.require_single_stage("study")?;
        let study = Self { spec, base };
        study.validate()?;
        Ok(study)
    }

    fn validate(&self) -> Result<()> {
        let spec = &self.spec;
        if spec.name.trim().is_empty() {
            return Err(CoreError::invalid("name", "a study name, got an empty string"));
        }
        for (k, axis) in spec.axes.iter().enumerate() {
            let field = format!("axes[{k}]");
            if axis.values.is_empty() {
                return Err(CoreError::invalid(format!("{field}.values"), "at least one value, got none"));
            }
            if axis.key.is_none() {
                if axis.name.is_none() {
                    return Err(CoreError::invalid(format!("{field}.name"), "a name for an axis without a key"));
                }
                if let Some((j, v)) = axis.values.iter().enumerate().find(|(_, v)| !v.is_object()) {
                    return Err(CoreError::invalid(
                        format!("{field}.values[{j}]"),
                        format!("an object of `path: value` overrides (the axis has no `key`), got {v}"),
                    ));
                }
            }
            if spec.axes[..k].iter().any(|other| other.name() == axis.name()) {
                return Err(CoreError::invalid(
                    format!("{field}.name"),
                    format!("a name no other axis has, got {:?} twice", axis.name()),
                ));
            }
        }
        if let Some(d) = spec.duration
            && !(d.is_finite() && d > 0.0)
        {
            return Err(CoreError::invalid("duration", format!("a physical time > 0, got {d}")));
        }
        if let Some(b) = &spec.bisect {
            if !(b.low.is_finite() && b.low > 0.0 && b.high.is_finite() && b.high > b.low) {
                return Err(CoreError::invalid(
                    "bisect",
                    format!("0 < low < high, both finite, got low {} and high {}", b.low, b.high),
                ));
            }
            if b.iterations > 40 {
                return Err(CoreError::invalid("bisect.iterations", format!("at most 40, got {}", b.iterations)));
            }
        }
        if let Some(d) = spec.max_relative_energy_drift
            && d.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater)
        {
            return Err(CoreError::invalid("max_relative_energy_drift", format!("a fraction > 0, got {d}")));
        }
        if spec.sample_every == Some(0) {
            return Err(CoreError::invalid("sample_every", "at least 1 step, got 0"));
        }
        if let Some(p) = &spec.measures.pairing
            && !(p.distance > 0.0 && (0.0..1.0).contains(&p.after) && p.samples > 0)
        {
            return Err(CoreError::invalid(
                "measures.pairing",
                format!(
                    "distance > 0, after in [0, 1), samples >= 1; got distance {}, after {}, samples {}",
                    p.distance, p.after, p.samples
                ),
            ));
        }
        if let Experiment::Run { seed, probe } = &spec.experiment {
            for (k, s) in seed.iter().enumerate() {
                s.validate().map_err(|e| e.within(&format!("experiment.seed[{k}]")))?;
            }
            if let Some(p) = probe {
                p.validate().map_err(|e| e.within("experiment.probe"))?;
            }
        }
        let mut files = Vec::new();
        for (k, chart) in spec.charts.iter().enumerate() {
            let file = chart.file();
            if !file.ends_with(".png") || file.contains('/') || file.contains('\\') {
                return Err(CoreError::invalid(
                    format!("charts[{k}].file"),
                    format!("a file name ending in .png (no folders), got {file:?}"),
                ));
            }
            if files.contains(&file) {
                return Err(CoreError::invalid(
                    format!("charts[{k}].file"),
                    format!("a name no other chart has, got {file:?}"),
                ));
            }
            files.push(file);
        }
        // Every point must make a valid scene; checking them all here means a typo in the
        // last value is an error before the first run, not a failed run at the end.
        for point in self.points()? {
            self.scene_of(&point).map_err(|e| e.within(&format!("axes ({})", point.label())))?;
        }
        Ok(())
    }

    /// The product of the axes, first axis outermost.
    pub fn points(&self) -> Result<Vec<Point>> {
        let mut points = vec![Point { values: Vec::new(), overrides: Vec::new() }];
        for axis in &self.spec.axes {
            let mut next = Vec::with_capacity(points.len() * axis.values.len());
            for point in &points {
                for value in &axis.values {
                    let mut p = point.clone();
                    match &axis.key {
                        Some(key) => {
                            p.overrides.push(format!("{key}={value}"));
                            p.values.push((axis.name().to_string(), value.clone()));
                        }
                        None => {
                            let mut label = Value::Null;
                            if let Some(map) = value.as_object() {
                                for (k, v) in map {
                                    if k == "label" {
                                        label = v.clone();
                                    } else {
                                        p.overrides.push(format!("{k}={v}"));
                                    }
                                }
                            }
                            if label.is_null() {
                                label = value.clone();
                            }
                            p.values.push((axis.name().to_string(), label));
                        }
                    }
                    next.push(p);
                }
            }
            points = next;
        }
        Ok(points)
    }

    /// The scene of `point`: the base with its overrides, then `steps` from `duration`.
    pub fn scene_of(&self, point: &Point) -> Result<Scene> {
        let scene = self.base.with_overrides(&point.overrides)?;
        self.with_duration(scene)
    }

    /// `scene` with `steps = round(duration/dt)` if the spec has a duration.
    pub fn with_duration(&self, scene: Scene) -> Result<Scene> {
        match self.spec.duration {
            Some(d) => {
                let steps = (d / scene.dt).round().max(1.0);
                scene.with_overrides(&[format!("steps={steps}")])
            }
            None => Ok(scene),
        }
    }

    /// The reference scene of `scene`, if the spec names one.
    pub fn reference_of(&self, scene: &Scene) -> Result<Option<Scene>> {
        match &self.spec.reference {
            Some(r) => {
                let reference = scene.with_overrides(&r.set).map_err(|e| e.within("reference.set"))?;
                Ok(Some(self.with_duration(reference)?))
            }
            None => Ok(None),
        }
    }
}

impl Point {
    /// `name=value, ...` for messages.
    pub fn label(&self) -> String {
        let parts: Vec<String> = self.values.iter().map(|(k, v)| format!("{k}={}", value_text(v))).collect();
        if parts.is_empty() { "base scene".into() } else { parts.join(", ") }
    }
}

/// A value as text: strings without quotes, numbers in their shortest form.
pub fn value_text(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// The base scene a spec names.
fn load_scene(source: &Value, dir: &Path) -> Result<Scene> {
    match source {
        Value::String(name) => {
            let path: PathBuf = dir.join(name);
            if path.is_file() {
                Scene::read(&path)
            } else if scenes::NAMES.contains(&name.as_str()) {
                scenes::builtin(name)
            } else {
                Err(CoreError::invalid(
                    "scene",
                    format!(
                        "a scene file (relative to the spec, {}) or a built-in scene ({}), got {name:?}",
                        dir.display(),
                        scenes::NAMES.join(", ")
                    ),
                ))
            }
        }
        Value::Object(_) => {
            let mut scene = Scene::from_value(source.clone(), "the study's scene")?;
            scene.base_dir = dir.to_path_buf();
            Ok(scene)
        }
        other => Err(CoreError::invalid("scene", format!("a scene name, file or object, got {other}"))),
    }
}
