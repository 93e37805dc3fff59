//! `isomorph study`: speed against accuracy, and stability where methods fail, measured over
//! the product of axes varied on a base scene (issue 13).
//!
//! A study ([`spec`]) is a base scene, axes (any `--set` path, or sets of overrides varied
//! together), what each run does ([`spec::Experiment`]: a run with seeded perturbations and a
//! probe, a reversal, the SPAM/MD twins) and what it measures besides its cost, energy and
//! stability. Every run is built through the registry and stepped by the one run loop
//! ([`execute`]); runs go in parallel (`jobs` at a time, each using the shared thread pool for
//! its pair loops), and every number but the wall-clock ones is the same for any thread count.
//! A run that blows up or is refused is a result with its reason; the study goes on.
//!
//! Each run is measured for
//! - cost: wall seconds, rate evaluations (deterministic), atom-steps/s, and per unit of
//!   physical time (`particle_evaluations_per_time`, the charts' default cost);
//! - accuracy: energy drift, a probe's error against its analytic or lattice prediction, the
//!   error against a reference run (a smaller `dt`, a larger `N`), the twins' separation;
//! - stability: completed, or unstable at step `k` with the reason, and warnings.
//!
//! With `bisect`, each point of the axes becomes a bisection for the largest stable value of
//! a key (`dt`). Results go to `results.csv`, `results.json` and the PNG charts ([`charts`]).

pub mod charts;
pub mod counted;
pub mod execute;
pub mod lattice;
pub mod output;
pub mod probe;
pub mod spec;
pub mod spectrum;
pub mod tensile;
mod terms;

pub mod cli;

pub use execute::{Outcome, RunRecord};
pub use spec::{Study, StudySpec};
pub use terms::{TermTime, TermTimes, ineffective_terms};

use execute::execute;
use isomorph_core::Result;
use serde::Serialize;
use spec::Point;
use std::collections::BTreeMap;
use std::sync::Mutex;

/// How to run a study.
#[derive(Clone, Copy, Debug)]
pub struct StudyOptions {
    /// Runs at a time.
    pub jobs: usize,
}

impl Default for StudyOptions {
    fn default() -> Self {
        Self { jobs: rayon::current_num_threads().max(1) }
    }
}

/// A bisection's findings for one point of the axes.
#[derive(Clone, Debug, Serialize)]
pub struct Group {
    /// The group's index.
    pub group: usize,
    /// `axis name -> value`.
    pub values: BTreeMap<String, serde_json::Value>,
    /// The key bisected.
    pub key: String,
    /// The largest value found stable (`None`: even `low` was unstable).
    pub largest_stable: Option<f64>,
    /// The smallest value found unstable (`None`: even `high` was stable).
    pub smallest_unstable: Option<f64>,
    /// Why the smallest unstable value failed.
    pub reason: Option<String>,
    /// The trials, by run index.
    pub trials: Vec<usize>,
    /// The metrics of the first trial (the predictions at the initial state, which do not
    /// depend on the bisected value unless it is part of them).
    pub metrics: BTreeMap<String, f64>,
}

/// What a study produced.
#[derive(Clone, Debug, Serialize)]
pub struct StudyResults {
    /// The study's name.
    pub name: String,
    /// Its description.
    pub description: String,
    /// The spec it ran.
    pub spec: StudySpec,
    /// Every run, in the order of the axes' product (bisection trials in order).
    pub runs: Vec<RunRecord>,
    /// The reference runs.
    pub references: Vec<RunRecord>,
    /// The bisections, one per point of the axes.
    pub groups: Vec<Group>,
    /// What each chart found: fitted slopes, the Pareto front.
    pub charts: Vec<charts::ChartResult>,
    /// Runs that did not complete.
    pub failed_runs: usize,
    /// Wall-clock seconds of the study.
    pub seconds: f64,
}

/// What the progress callback is told after each run.
#[derive(Clone, Debug)]
pub struct Progress {
    /// Runs finished.
    pub done: usize,
    /// Runs planned (a bisection's trials counted at their most).
    pub total: usize,
    /// The run just finished, as `name=value, ...: outcome`.
    pub message: String,
}

/// Applies `f` to every item, `jobs` at a time on worker threads, results in input order.
fn parallel_map<T: Send, R: Send>(items: Vec<T>, jobs: usize, f: impl Fn(T) -> R + Sync) -> Vec<R> {
    let count = items.len();
    let queue = Mutex::new(items.into_iter().enumerate().collect::<std::collections::VecDeque<_>>());
    let results: Mutex<Vec<Option<R>>> = Mutex::new((0..count).map(|_| None).collect());
    std::thread::scope(|scope| {
        for _ in 0..jobs.clamp(1, count.max(1)) {
            scope.spawn(|| {
                loop {
                    let next = queue.lock().map(|mut q| q.pop_front()).unwrap_or(None);
                    let Some((index, item)) = next else { break };
                    let result = f(item);
                    if let Ok(mut r) = results.lock() {
                        r[index] = Some(result);
                    }
                }
            });
        }
    });
    results.into_inner().unwrap_or_default().into_iter().flatten().collect()
}

fn values_map(point: &Point) -> BTreeMap<String, serde_json::Value> {
    point.values.iter().cloned().collect()
}

/// Runs `study`.
pub fn run_study(study: &Study, options: &StudyOptions, progress: &(dyn Fn(Progress) + Sync)) -> Result<StudyResults> {
    let clock = std::time::Instant::now();
    let points = study.points()?;
    let bisect = study.spec.bisect.clone();
    let done = Mutex::new(0usize);
    let report = |total: usize, message: String| {
        let mut d = done.lock().map(|g| *g).unwrap_or(0);
        d += 1;
        if let Ok(mut g) = done.lock() {
            *g = d;
        }
        progress(Progress { done: d, total, message });
    };
    let label = |point: &Point, outcome: &Outcome| format!("{}: {}", point.label(), outcome.status());
    let mut references = Vec::new();
    let mut runs = Vec::new();
    let mut groups = Vec::new();
    match bisect {
        None => {
            let scenes: Vec<_> = points.iter().map(|p| study.scene_of(p)).collect::<Result<_>>()?;
            // The distinct reference scenes, each run once.
            let mut keys: Vec<String> = Vec::new();
            let mut reference_scenes = Vec::new();
            let mut reference_of = Vec::with_capacity(scenes.len());
            for scene in &scenes {
                match study.reference_of(scene)? {
                    Some(r) => {
                        let key = serde_json::to_string(&r.to_value()).unwrap_or_default();
                        let k = match keys.iter().position(|x| *x == key) {
                            Some(k) => k,
                            None => {
                                keys.push(key);
                                reference_scenes.push(r);
                                keys.len() - 1
                            }
                        };
                        reference_of.push(Some(k));
                    }
                    None => reference_of.push(None),
                }
            }
            let total = reference_scenes.len() + scenes.len();
            let reference_runs = parallel_map(reference_scenes.iter().collect(), options.jobs, |scene| {
                let executed = execute(study, scene, None);
                report(total, format!("reference: {}", executed.outcome.status()));
                executed
            });
            let work: Vec<(usize, &Point)> = points.iter().enumerate().collect();
            let executed = parallel_map(work, options.jobs, |(i, point)| {
                let reference = reference_of[i].map(|k| &reference_runs[k]);
                let mut e =
                    execute(study, &scenes[i], reference.filter(|r| r.outcome.is_stable()).map(|r| &r.reference));
                if let Some(r) = reference.filter(|r| !r.outcome.is_stable()) {
                    e.warnings.push(format!(
                        "its reference run did not complete ({}), so no reference error",
                        r.outcome.status()
                    ));
                }
                report(total, label(point, &e.outcome));
                e
            });
            for (k, e) in reference_runs.into_iter().enumerate() {
                references.push(RunRecord {
                    index: k,
                    group: None,
                    reference: true,
                    values: BTreeMap::new(),
                    overrides: study.spec.reference.as_ref().map(|r| r.set.clone()).unwrap_or_default(),
                    outcome: e.outcome,
                    warnings: e.warnings,
                    metrics: e.metrics,
                    terms: e.terms,
                });
            }
            for (i, (point, e)) in points.iter().zip(executed).enumerate() {
                runs.push(RunRecord {
                    index: i,
                    group: None,
                    reference: false,
                    values: values_map(point),
                    overrides: point.overrides.clone(),
                    outcome: e.outcome,
                    warnings: e.warnings,
                    metrics: e.metrics,
                    terms: e.terms,
                });
            }
        }
        Some(b) => {
            let total = points.len() * (b.iterations as usize + 2);
            let work: Vec<(usize, &Point)> = points.iter().enumerate().collect();
            let found = parallel_map(work, options.jobs, |(g, point)| -> Result<(Group, Vec<RunRecord>)> {
                let mut trials: Vec<RunRecord> = Vec::new();
                let mut trial = |value: f64| -> Result<bool> {
                    let mut p = point.clone();
                    p.overrides.push(format!("{}={}", b.key, serde_json::Value::from(value)));
                    p.values.push((b.key.clone(), serde_json::Value::from(value)));
                    let scene = study.scene_of(&p)?;
                    let e = execute(study, &scene, None);
                    report(total, label(&p, &e.outcome));
                    let stable = e.outcome.is_stable();
                    trials.push(RunRecord {
                        index: 0,
                        group: Some(g),
                        reference: false,
                        values: values_map(&p),
                        overrides: p.overrides.clone(),
                        outcome: e.outcome,
                        warnings: e.warnings,
                        metrics: e.metrics,
                        terms: e.terms,
                    });
                    Ok(stable)
                };
                let (mut lo, mut hi) = (b.low, b.high);
                let (largest, smallest) = if !trial(lo)? {
                    (None, Some(lo))
                } else if trial(hi)? {
                    (Some(hi), None)
                } else {
                    for _ in 0..b.iterations {
                        let mid = (lo * hi).sqrt();
                        if trial(mid)? {
                            lo = mid;
                        } else {
                            hi = mid;
                        }
                    }
                    (Some(lo), Some(hi))
                };
                let reason = smallest.and_then(|s| {
                    trials.iter().find(|t| trial_value(t, &b.key) == Some(s)).map(|t| match &t.outcome {
                        Outcome::Unstable { reason, step, .. } => format!("unstable at step {step}: {reason}"),
                        Outcome::Failed { reason } => reason.clone(),
                        Outcome::Completed => String::new(),
                    })
                });
                let metrics = trials.first().map(|t| t.metrics.clone()).unwrap_or_default();
                let group = Group {
                    group: g,
                    values: values_map(point),
                    key: b.key.clone(),
                    largest_stable: largest,
                    smallest_unstable: smallest,
                    reason,
                    trials: Vec::new(),
                    metrics,
                };
                Ok((group, trials))
            });
            for item in found {
                let (mut group, trials) = item?;
                for mut t in trials {
                    t.index = runs.len();
                    group.trials.push(t.index);
                    runs.push(t);
                }
                groups.push(group);
            }
        }
    }
    let failed_runs = runs.iter().filter(|r| !r.outcome.is_stable()).count();
    let mut results = StudyResults {
        name: study.spec.name.clone(),
        description: study.spec.description.clone(),
        spec: study.spec.clone(),
        runs,
        references,
        groups,
        charts: Vec::new(),
        failed_runs,
        seconds: 0.0,
    };
    results.seconds = clock.elapsed().as_secs_f64();
    Ok(results)
}

fn trial_value(run: &RunRecord, key: &str) -> Option<f64> {
    run.values.get(key).and_then(serde_json::Value::as_f64)
}
