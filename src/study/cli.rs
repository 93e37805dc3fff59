//! The `isomorph study` command: a spec file, or a sweep of a scene given on the command line.

use super::output::write_results;
use super::spec::{Axis, Bisect, ChartSpec, Reference, Study, StudySpec};
use super::{Progress, StudyOptions, run_study};
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use isomorph_core::{CoreError, Result};
use serde_json::Value;
use std::path::PathBuf;

/// Arguments of `isomorph study`.
#[derive(Args, Debug)]
pub struct StudyArgs {
    /// The study spec (JSON: base scene, axes, experiment, measures, reference, bisection,
    /// charts). Without one, `--scene` and `--vary` make a sweep.
    pub spec: Option<PathBuf>,
    /// A scene to sweep (a file or a built-in name: lucy, eam) instead of a spec's.
    #[arg(long, value_name = "SCENE")]
    pub scene: Option<String>,
    /// An axis, KEY=V1,V2,... with KEY any --set path and each value JSON (strings need no
    /// quotes; a JSON list `KEY=[...]` for values with commas). Repeatable: the study runs the
    /// product of its axes.
    #[arg(long = "vary", value_name = "KEY=V1,V2,...")]
    pub vary: Vec<String>,
    /// Override a field of the base scene, as `isomorph run --set` does. Repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Physical time of each run: steps = duration/dt.
    #[arg(long, value_name = "T")]
    pub duration: Option<f64>,
    /// Compare each run with its scene under this override (a smaller dt, a larger N), run
    /// once per distinct reference. Repeatable.
    #[arg(long = "reference", value_name = "KEY=VALUE")]
    pub reference: Vec<String>,
    /// Find the largest stable value of KEY between LOW and HIGH by bisection, for each point
    /// of the axes: KEY=LOW..HIGH.
    #[arg(long, value_name = "KEY=LOW..HIGH")]
    pub bisect: Option<String>,
    /// Runs at a time (default: the thread count). Results are the same for any value; only
    /// wall-clock timings change (use 1 to time runs alone).
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Output folder: results.csv, results.json, groups.csv (bisections), the charts.
    #[arg(long, value_name = "DIR", default_value = "study")]
    pub out: PathBuf,
    /// Print results.json instead of the summary.
    #[arg(long)]
    pub json: bool,
}

/// The long help of the command.
pub const LONG_ABOUT: &str = "Run a study: the product of axes varied over a base scene, each run measured for cost (wall \
seconds, rate evaluations, atom-steps/s, per unit of physical time), accuracy (energy drift, a probe's error against \
its analytic or lattice prediction, the error against a reference run, the twins' separation) and stability (completed, \
or unstable at step k with the reason). Runs go in parallel; every number but the wall-clock ones is the same for any \
thread count. A run that fails is a data point with its reason.\n\n\
Writes DIR/results.csv, DIR/results.json (with the charts' fitted slopes and the Pareto fronts), DIR/groups.csv \
(bisections) and the spec's PNG charts: error against cost (log-log, one curve per method, Pareto front), stability \
maps (outcomes over a parameter plane, predicted limits drawn over it), and line charts.\n\n\
Examples:\n  isomorph study papers/studies/integrators/lucy.json --out out/integrators\n  \
isomorph study --scene lucy --set n=400 --vary integrator=velocity-verlet,rk4 --vary dt=0.02,0.05,0.1 \\\n      \
--duration 5 --reference dt=0.005 --reference integrator=rk4 --out sweep/\n  \
isomorph study --scene lucy --set n=400 --vary temperature=0.001,0.01,0.1 --vary integrator=velocity-verlet,rk4 \\\n      \
--bisect dt=0.1..8 --duration 50 --out map/";

fn parse_axis(item: &str) -> Result<Axis> {
    let (key, raw) =
        item.split_once('=').ok_or_else(|| CoreError::invalid("--vary", format!("KEY=V1,V2,..., got {item:?}")))?;
    let raw = raw.trim();
    let values: Vec<Value> = if raw.starts_with('[') {
        match serde_json::from_str::<Value>(raw) {
            Ok(Value::Array(list)) => list,
            _ => return Err(CoreError::invalid(format!("--vary {key}"), format!("a JSON list, got {raw:?}"))),
        }
    } else {
        raw.split(',')
            .map(|v| serde_json::from_str(v.trim()).unwrap_or_else(|_| Value::String(v.trim().to_string())))
            .collect()
    };
    Ok(Axis { key: Some(key.trim().to_string()), name: None, values })
}

fn parse_bisect(item: &str) -> Result<Bisect> {
    let bad = || CoreError::invalid("--bisect", format!("KEY=LOW..HIGH, got {item:?}"));
    let (key, range) = item.split_once('=').ok_or_else(bad)?;
    let (low, high) = range.split_once("..").ok_or_else(bad)?;
    let low: f64 = low.trim().parse().map_err(|_| bad())?;
    let high: f64 = high.trim().parse().map_err(|_| bad())?;
    Ok(Bisect { key: key.trim().to_string(), low, high, iterations: 8 })
}

/// The study the arguments describe.
pub fn study_of(args: &StudyArgs) -> Result<Study> {
    let (mut spec, dir) = match &args.spec {
        Some(path) => {
            let text = std::fs::read_to_string(path).map_err(|e| CoreError::io(path.display().to_string(), e))?;
            let spec: StudySpec = serde_json::from_str(&text)
                .map_err(|e| CoreError::parse(path.display().to_string(), Some(e.line()), e.to_string()))?;
            (spec, path.parent().map(PathBuf::from).unwrap_or_default())
        }
        None => {
            let scene = args.scene.clone().ok_or_else(|| {
                CoreError::invalid("study", "a spec file, or a scene to sweep with --scene and --vary")
            })?;
            let spec = StudySpec {
                name: format!("sweep of {scene}"),
                description: String::new(),
                scene: Value::String(scene),
                set: Vec::new(),
                axes: Vec::new(),
                duration: None,
                experiment: Default::default(),
                measures: Default::default(),
                reference: None,
                bisect: None,
                time_step_policy: true,
                max_relative_energy_drift: None,
                sample_every: None,
                charts: Vec::new(),
            };
            (spec, std::env::current_dir().unwrap_or_default())
        }
    };
    if args.spec.is_some()
        && let Some(scene) = &args.scene
    {
        spec.scene = Value::String(scene.clone());
    }
    spec.set.extend(args.set.iter().cloned());
    for item in &args.vary {
        spec.axes.push(parse_axis(item)?);
    }
    if args.duration.is_some() {
        spec.duration = args.duration;
    }
    if !args.reference.is_empty() {
        spec.reference = Some(Reference { set: args.reference.clone() });
    }
    if let Some(b) = &args.bisect {
        spec.bisect = Some(parse_bisect(b)?);
        spec.time_step_policy = false;
    }
    if spec.charts.is_empty() {
        spec.charts = default_charts(&spec);
    }
    Study::new(spec, &dir)
}

/// Charts for a sweep without any: a stability map for a bisection, else error (against the
/// reference, or the energy drift) against cost with one curve per axis other than `dt`.
fn default_charts(spec: &StudySpec) -> Vec<ChartSpec> {
    let names: Vec<String> = spec.axes.iter().map(|a| a.name().to_string()).collect();
    if let Some(b) = &spec.bisect {
        let x = names.first().cloned().unwrap_or_else(|| "n_particles".into());
        return vec![ChartSpec::StabilityMap {
            file: "stability.png".into(),
            title: None,
            x,
            y: Some(b.key.clone()),
            panels: names.iter().skip(1).cloned().collect(),
            predicted: vec!["sound_limit".into()],
            log_x: true,
        }];
    }
    let curves: Vec<String> = names.iter().filter(|n| n.as_str() != "dt").cloned().collect();
    let y = if spec.reference.is_some() { "reference_error" } else { "energy_drift" };
    vec![ChartSpec::ErrorCost {
        file: "error_cost.png".into(),
        title: None,
        x: "particle_evaluations_per_time".into(),
        y: y.into(),
        curves,
    }]
}

/// Runs the command.
pub fn execute(args: StudyArgs) -> std::result::Result<(), Box<dyn std::error::Error>> {
    let study = study_of(&args)?;
    let jobs = args.jobs.unwrap_or_else(|| StudyOptions::default().jobs);
    if jobs == 0 {
        return Err("invalid `--jobs`: expected at least 1, got 0".into());
    }
    let bar = ProgressBar::new(0);
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} runs {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    if args.json {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    }
    let on_progress = |p: Progress| {
        bar.set_length(p.total as u64);
        bar.set_position(p.done as u64);
        bar.set_message(p.message);
    };
    let results = run_study(&study, &StudyOptions { jobs }, &on_progress);
    bar.finish_and_clear();
    let mut results = results?;
    let files = write_results(&mut results, &args.out)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&results)?);
        return Ok(());
    }
    println!(
        "study {}: {} runs ({} did not complete){}, {:.1} s",
        results.name,
        results.runs.len(),
        results.failed_runs,
        if results.references.is_empty() {
            String::new()
        } else {
            format!(", {} reference runs", results.references.len())
        },
        results.seconds
    );
    for run in results.runs.iter().filter(|r| !r.outcome.is_stable()) {
        let label: Vec<String> =
            run.values.iter().map(|(k, v)| format!("{k}={}", super::spec::value_text(v))).collect();
        let why = match &run.outcome {
            super::Outcome::Unstable { step, reason, .. } => format!("unstable at step {step}: {reason}"),
            super::Outcome::Failed { reason } => format!("failed: {reason}"),
            super::Outcome::Completed => String::new(),
        };
        println!("  run {} ({}): {why}", run.index, label.join(", "));
    }
    for g in &results.groups {
        let label: Vec<String> = g.values.iter().map(|(k, v)| format!("{k}={}", super::spec::value_text(v))).collect();
        println!(
            "  {}: largest stable {} = {}, smallest unstable {}",
            label.join(", "),
            g.key,
            g.largest_stable.map_or("none (low was unstable)".into(), |v| format!("{v:.4}")),
            g.smallest_unstable.map_or("none (high was stable)".into(), |v| format!("{v:.4}"))
        );
    }
    for chart in &results.charts {
        if let Some(why) = &chart.skipped {
            println!("  {}: not drawn: {why}", chart.file);
        }
        for c in &chart.curves {
            if let Some(slope) = c.slope {
                println!("  {}: {} ({}): slope {slope:.3} over {} points", chart.file, c.label, c.y, c.fitted);
            }
        }
        if !chart.pareto.is_empty() {
            println!("  {}: Pareto front runs {:?}", chart.file, chart.pareto);
        }
    }
    for f in files {
        println!("  wrote {f}");
    }
    Ok(())
}
