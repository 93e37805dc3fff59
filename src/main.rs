//! The `isomorph` command line.

use clap::{Args, Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use isomorph::bench::{BenchResult, bench_model};
use isomorph::compare::{CompareOptions, compare_twins};
use isomorph::lyapunov::{LyapunovOptions, lyapunov, plot_lyapunov};
use isomorph::run::{RunControl, checkpoint_scene, resume_run, run_scene_with};
use isomorph::scenes;
use isomorph_core::scene::{EngineKind, Scene};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize};

/// A run stopped by a signal: its checkpoint is written; the exit status is 128 + the signal.
#[derive(Debug)]
struct Interrupted(i32);

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "interrupted by signal {}", self.0)
    }
}

impl std::error::Error for Interrupted {}

#[derive(Parser, Debug)]
#[command(
    name = "isomorph",
    version,
    about = "Smooth particles (SPAM) and molecular dynamics (MD) on one core: run them, and show that they move alike",
    long_about = "isomorph runs smooth-particle applied mechanics (SPAM, Lucy's kernel) and classical \
molecular dynamics (MD) with one shared kernel, neighbour search, integrators, boxes and file \
formats, so that their trajectory isomorphisms can be shown and measured.\n\n\
The Lucy fluid: SPAM with P = rho^2/2 moves exactly like MD with the pair potential \
phi = m^2 w(r); the two engines agree bit for bit, for any masses.\n\n\
Start with:\n  isomorph compare lucy            # both twins on the built-in scene\n  \
isomorph scene lucy > my.json     # the built-in scene as a file to edit\n  \
isomorph run my.json --out out/   # run any scene, trajectory in out/",
    after_help = "Units are reduced (k_B = 1). Scenes are JSON; `isomorph scene lucy` prints a complete example."
)]
struct Cli {
    /// Worker threads (default: all cores). Results are the same bits for any count.
    #[arg(long, global = true, value_name = "N")]
    threads: Option<usize>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run a scene file with its engine; write trajectory, final state and summary.
    #[command(long_about = "Run a scene file with the engine it names (md or spam).\n\n\
Writes into DIR: trajectory.xyz (extended XYZ, full precision, readable by ASE and OVITO) \
and/or trajectory.lammpstrj (LAMMPS text dump), final.xyz (restartable: use it as a scene's \
initial_state), and summary.json (energies, temperature, pressure over time, per stage). Files \
appear only when the run completes; a failed run leaves none half-written.\n\n\
A scene may be a list of `stages` run one after the other on one state, each the top-level \
scene with its own steps and, optionally, dt, integrator, boundaries and a merge patch on the \
model (null switches a term off), e.g. settle with a drag and periodic sides, then release:\n  \
\"stages\": [{\"name\": \"settle\", \"steps\": 4000, \"model\": {\"damping\": {\"time\": 10}}},\n             \
{\"name\": \"release\", \"steps\": 8000, \"boundaries\": [\"open\", \"reflecting\"]}]\n\
Every stage's engine is built (and checked) before the first step; the energy drift is checked \
in the stages that conserve energy.")]
    Run {
        /// The scene (JSON); not with --resume.
        #[arg(required_unless_present = "resume", conflicts_with = "resume")]
        scene: Option<PathBuf>,
        /// Output folder (created if missing).
        #[arg(long, value_name = "DIR", default_value = "out")]
        out: PathBuf,
        /// Continue the stopped run in DIR (stopped by Ctrl-C, SIGTERM or --stop-at) from its
        /// checkpoint, into DIR: the files come out byte for byte those of a run that never
        /// stopped.
        #[arg(long, value_name = "DIR", conflicts_with_all = ["out"])]
        resume: Option<PathBuf>,
        /// Stop once the run has taken STEP steps in all: write a checkpoint (DIR/checkpoint/)
        /// and a summary marked `interrupted`, as Ctrl-C does; continue with --resume DIR.
        #[arg(long, value_name = "STEP")]
        stop_at: Option<u64>,
        #[command(flatten)]
        overrides: Overrides,
        /// Print the summary as JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Run a scene's SPAM and MD twins side by side and report how alike they move.
    #[command(long_about = "Run the SPAM and MD twins of a scene from one identical initial state, \
with the same integrator, dt and pair order, and report: the difference of their accelerations \
at t = 0, for how many steps they stayed identical bit for bit, how fast and how far they \
drifted apart, and the energy offset the isomorphism predicts (E_SPAM - E_MD = sum m^2 w(0)/2 \
for the Lucy fluid, 0 for an embedded-atom twin).\n\n\
Twins:\n  lucy   SPAM with P = rho^2/2 against MD with phi = m^2 w(r) (bit for bit)\n  \
eam    SPAM with P = rho^3 - rho0 rho^2 against MD with Phi = sum (m/2)(rho_i - rho0)^2; also \
measures the MD twin's largest Lyapunov exponent, which the separation's growth should match\n\n\
Examples:\n  isomorph compare lucy\n  isomorph compare lucy --set mass=0.7\n  \
isomorph compare eam --set mass=0.7 --set model.embedding.eos.rho0=0.55\n  isomorph compare --eos tait --json")]
    Compare {
        /// Which twin, by its built-in scene: `lucy` or `eam` (default: the one a --scene file's
        /// model has, else `eam` with --eos).
        twin: Option<String>,
        /// Replace the equation of state: lucy, cubic, polytrope (P = rho^3/3), tait
        /// (B = 1/7, gamma = 7, rho0 = 1); tune with --set model.embedding.eos.KEY=VALUE (model.eos.KEY for a SPAM scene).
        #[arg(long, value_name = "NAME")]
        eos: Option<String>,
        /// A scene file replacing the built-in scene; its model says which twin it is (lucy:
        /// the Lucy fluid; eam: an embedded-atom or barotropic model), and a contradicting
        /// twin name is refused.
        #[arg(long, value_name = "FILE")]
        scene: Option<PathBuf>,
        #[command(flatten)]
        overrides: Overrides,
        /// Also measure the MD twin's largest Lyapunov exponent (always on for `eam`).
        #[arg(long)]
        lyapunov: bool,
        /// Print one JSON object instead of the text report.
        #[arg(long)]
        json: bool,
    },
    /// Measure the largest Lyapunov exponent of a scene (Benettin), with a PNG plot.
    #[command(
        long_about = "Measure the largest Lyapunov exponent of a scene with its own engine and integrator: a reference and a perturbed trajectory (phase-space distance d0), the separation measured and renormalised every K steps. The exponent is the mean growth rate after a transient, with the standard error of block means.

Writes DIR/lyapunov.json and DIR/lyapunov.png (accumulated log-separation against time, with the fitted slope).

Examples:
  isomorph lyapunov lucy --set steps=2000
  isomorph lyapunov my.json --every 10 --d0 1e-9"
    )]
    Lyapunov {
        /// A scene file, or the name of a built-in scene: `lucy` or `eam`.
        scene: String,
        /// Output folder.
        #[arg(long, value_name = "DIR", default_value = "out")]
        out: PathBuf,
        /// Steps between renormalisations.
        #[arg(long, default_value_t = 20)]
        every: u64,
        /// Size of the perturbation in phase space.
        #[arg(long, default_value_t = 1e-8)]
        d0: f64,
        #[command(flatten)]
        overrides: Overrides,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Write a runnable LAMMPS deck (data file, input script, potential file) for a scene's MD side.
    #[command(
        name = "export-lammps",
        long_about = "Write a complete LAMMPS deck for an MD scene, or for the MD twin of a SPAM scene: atoms.data (exact positions, velocities and masses), in.isomorph (units lj, dimension 2 with fix enforce2d where 2D, fix nve, the scene's dt, sorting off, %20.15g dumps) and the potential file (a pair_style table file in r^2). Run it with `lmp -in in.isomorph` or `mpirun -np K lmp -in in.isomorph`; scenes with no MD twin are refused with the reason."
    )]
    ExportLammps {
        /// A scene file, or the name of a built-in scene: `lucy` or `eam`.
        scene: String,
        /// Output folder.
        #[arg(long, value_name = "DIR", default_value = "lammps")]
        out: PathBuf,
        #[command(flatten)]
        overrides: Overrides,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Print a built-in scene as JSON, to start a scene file from.
    Scene {
        /// The built-in scene's name: `lucy` or `eam`.
        name: String,
    },
    /// Smooth-particle fields of one trajectory frame on a mesh: CSV, and a PNG map in 2D.
    #[command(
        long_about = "Average one frame of an extended-XYZ trajectory onto a regular mesh with Lucy's weight function (rho_R = sum m w, f_R = sum f m w / rho_R for the velocity components and the specific energy), write DIR/fields_K.csv (node coordinates, then rho, vx, vy, e) and, in 2D, DIR/fields_K_FIELD.png (a map of one field with a colour bar).\n\n\
Examples:\n  isomorph fields out/trajectory.xyz --frame -1\n  isomorph fields out/trajectory.xyz --frame 3 --grid 64,32 --field e --out maps/"
    )]
    Fields {
        /// The trajectory (extended XYZ, as `isomorph run` writes it).
        trajectory: PathBuf,
        /// Frame index: 0 is the first, -1 the last.
        #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
        frame: i64,
        /// Nodes per axis, e.g. 64,32 (default: one per unit length).
        #[arg(long, value_delimiter = ',')]
        grid: Option<Vec<usize>>,
        /// Smoothing length of the averages.
        #[arg(long, default_value_t = 3.0)]
        h: f64,
        /// The field to map: rho, vx, vy, e.
        #[arg(long, default_value = "rho")]
        field: String,
        /// Dimension of the trajectory (default: the file's, from its `boundaries` header
        /// field, else 2); one that contradicts the file is refused.
        #[arg(long)]
        dimension: Option<usize>,
        /// Output folder (default: the trajectory's folder).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Run built-in verification problems against their analytic answers.
    #[command(
        long_about = "Run built-in verification problems and compare each with its analytic answer: measured, expected, relative_error, passed. Sound speeds (ideal gas, barotropic), the decay of a shear wave and of a temperature profile, a hydrostatic column, Mach 2 colliding streams against Rankine-Hugoniot (artificial viscosity), Couette flow and steady conduction between image walls; `--list` gives each with its tolerance.\n\n\
Examples:\n  isomorph validate --list\n  isomorph validate all\n  isomorph validate shear-wave --resolution 96 --json\n\n\
Exits with an error if any problem fails its tolerance."
    )]
    Validate {
        /// A problem's name, or `all`.
        name: Option<String>,
        /// List the problems.
        #[arg(long)]
        list: bool,
        /// Wavelength in lattice cells (default: each problem's own, 48).
        #[arg(long, value_name = "L")]
        resolution: Option<usize>,
        /// Print JSON (one object, or an array for `all`).
        #[arg(long)]
        json: bool,
    },
    /// Measure atom-steps per second of the engines (2D, triangular lattice at density 1, h = 3).
    #[command(long_about = "Measure atom-steps per second of the MD and SPAM engines on the built-in \
scenes at the conditions LAMMPS is timed at (2D triangular lattice at number density 1, h = 3, \
skin 0.3, dt = 0.01, kT = 0.01, velocity Verlet), after a warm-up, on thread pools of the given sizes.\n\n\
Models: lucy (MD pair potential / SPAM P = rho^2/2) and eam (MD embedded-atom / SPAM \
P = rho^3 - rho^2). `--list full` times the full list (each pair under both particles, twice the pair work; the default half list stores each pair once).\n\n\
Continuum models (SPAM only; the eam scene's fluid carrying heat, c_v = 1): continuum (no \
viscosity, no conduction: what is off costs nothing, so it should time like `eam` SPAM), \
continuum-viscous (eta = 0.1, eta_V = 0.05), continuum-conducting (kappa = 0.1), continuum-full \
(both).\n\n\
Memory: `list B/N` is the neighbour list's heap per particle (its capacities); `peak B/N` the \
process's peak resident set during that benchmark alone, per particle (Linux; it includes the \
program's fixed few MB, so compare it at large N, or take the difference of two N).\n\n\
Examples:\n  isomorph bench --model lucy,eam --n 20000 --bench-threads 1,2\n  \
isomorph bench --engine spam --model eam,continuum,continuum-viscous,continuum-conducting,continuum-full --n 20000 --bench-threads 1")]
    Bench {
        /// Engines to time.
        #[arg(long, value_delimiter = ',', default_value = "md,spam")]
        engine: Vec<String>,
        /// Models to time: lucy, eam, continuum, continuum-viscous, continuum-conducting,
        /// continuum-full (the continuum models run on the spam engine only).
        #[arg(long, value_delimiter = ',', default_value = "lucy")]
        model: Vec<String>,
        /// Particle counts.
        #[arg(long = "n", value_delimiter = ',', default_value = "5000,20000,80000")]
        counts: Vec<usize>,
        /// Thread counts.
        #[arg(long = "bench-threads", value_delimiter = ',', default_value = "1,2")]
        bench_threads: Vec<usize>,
        /// Timed steps per measurement.
        #[arg(long, default_value_t = 200)]
        steps: u64,
        /// Neighbour list: half (the default path: each pair once) or full (each pair twice).
        #[arg(long, default_value = "half")]
        list: String,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Speed against accuracy, and stability, over the product of axes varied on a scene.
    #[command(long_about = isomorph::study::cli::LONG_ABOUT)]
    Study(isomorph::study::cli::StudyArgs),
}

#[derive(Args, Debug)]
struct Overrides {
    /// Override a scene field: KEY=VALUE, KEY a dotted path (model.h, output.every) or one
    /// of n, h, skin, list, every; also mass, dt, steps, temperature, seed, integrator; a
    /// stage's field by its index (stages.0.steps, stages.1.model.damping). VALUE is JSON (a
    /// string needs no quotes). Repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
}

fn progress_bar(steps: u64) -> ProgressBar {
    let bar = ProgressBar::new(steps);
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} steps ({per_sec}, eta {eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if let Some(n) = cli.threads {
        if n == 0 {
            eprintln!("error: invalid `--threads`: expected at least 1, got 0");
            return ExitCode::from(2);
        }
        if let Err(e) = rayon::ThreadPoolBuilder::new().num_threads(n).build_global() {
            eprintln!("error: could not start {n} threads: {e}");
            return ExitCode::FAILURE;
        }
    }
    // The command runs on a worker of the pool, so that each parallel loop starts on the
    // thread that reaches it. Called from the main thread, every loop is handed to the pool
    // and waited for (a sleep and a wake each, several per step): at N = 1000 that was 60% of
    // a run's time, and 2.8x slower than `bench`, which already ran inside its pool.
    let outcome = rayon::scope(|_| {
        execute(cli.command).map_err(|e| match e.downcast_ref::<Interrupted>() {
            Some(Interrupted(signal)) => Failure::Interrupted(*signal),
            None => Failure::Error(e.to_string()),
        })
    });
    match outcome {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Interrupted(signal)) => ExitCode::from(u8::try_from(128 + signal).unwrap_or(u8::MAX)),
        Err(Failure::Error(message)) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}

/// How a command failed, in a form that can leave the pool's worker thread.
enum Failure {
    /// Stopped by this signal number.
    Interrupted(i32),
    /// Any other error, as its message.
    Error(String),
}

fn execute(command: Command) -> Result<(), Box<dyn std::error::Error>> {
    match command {
        Command::Run { scene, out, resume, stop_at, overrides, json } => {
            let signal = Arc::new(AtomicUsize::new(0));
            for number in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
                // A second signal ends the program at once, as it would have without us.
                let pending = Arc::new(AtomicBool::new(false));
                signal_hook::flag::register_conditional_shutdown(number, 128 + number, Arc::clone(&pending))?;
                signal_hook::flag::register(number, pending)?;
                signal_hook::flag::register_usize(number, Arc::clone(&signal), number as usize)?;
            }
            let control = RunControl { signal: Some(signal), stop_at };
            let summary = match (&scene, &resume) {
                (_, Some(dir)) => {
                    if !overrides.set.is_empty() {
                        return Err("--set with --resume: a resumed run continues the scene it was started with".into());
                    }
                    let (scene, step) = checkpoint_scene(dir)?;
                    let bar = progress_bar(scene.steps);
                    bar.set_position(step);
                    let summary = resume_run(dir, &control, &mut |k| bar.set_position(k));
                    bar.finish_and_clear();
                    summary?
                }
                (Some(path), None) => {
                    let scene = Scene::read(path)?.with_overrides(&overrides.set)?;
                    if let Some(notice) = scene.velocity_notice() {
                        eprintln!("notice: {notice}");
                    }
                    let bar = progress_bar(scene.steps);
                    let summary = run_scene_with(&scene, &out, &control, &mut |k| bar.set_position(k));
                    bar.finish_and_clear();
                    summary?
                }
                (None, None) => return Err("name a scene file, or --resume DIR".into()),
            };
            if let Some(stop) = &summary.interrupted {
                if json {
                    println!("{}", serde_json::to_string_pretty(&summary)?);
                }
                eprintln!(
                    "stopped ({}) at step {}: checkpoint in {}; continue with `{}`",
                    stop.reason, stop.step, stop.checkpoint, stop.resume
                );
                if stop.signal != 0 {
                    return Err(Box::new(Interrupted(stop.signal)));
                }
                return Ok(());
            }
            if json {
                println!("{}", serde_json::to_string_pretty(&summary)?);
            } else {
                let first = summary.thermo.first().copied().unwrap_or_default();
                let last = summary.thermo.last().copied().unwrap_or_default();
                if summary.stages.len() > 1 {
                    println!(
                        "{} particles, {}D, {} steps in {} stages",
                        summary.n_particles,
                        summary.dimension,
                        summary.steps,
                        summary.stages.len()
                    );
                    for stage in &summary.stages {
                        let (a, b) = (
                            stage.thermo.first().copied().unwrap_or_default(),
                            stage.thermo.last().copied().unwrap_or_default(),
                        );
                        let drift = if stage.conserves_energy {
                            format!("largest relative drift {:.2e}", stage.max_relative_energy_drift)
                        } else {
                            "not conserved: damped".into()
                        };
                        println!(
                            "  {}: {} steps of dt = {} with {}, boundaries {}; {}",
                            stage.name,
                            stage.steps,
                            stage.dt,
                            stage.integrator,
                            stage.boundaries.join(" "),
                            stage.engine
                        );
                        println!("    total energy {:.12} -> {:.12} ({drift})", a.total, b.total);
                    }
                } else {
                    println!(
                        "{} ({} particles, {}D), {} steps of dt = {} with {}",
                        summary.engine,
                        summary.n_particles,
                        summary.dimension,
                        summary.steps,
                        summary.dt,
                        summary.integrator
                    );
                }
                let whole = if summary.stages.len() > 1 { "  whole run: " } else { "  " };
                println!(
                    "{whole}total energy {:.12} -> {:.12} (largest relative drift {:.2e})",
                    first.total, last.total, summary.max_relative_energy_drift
                );
                println!(
                    "  temperature {:.6} -> {:.6}, pressure {:.6} -> {:.6}",
                    first.temperature, last.temperature, first.pressure, last.pressure
                );
                println!("  {:.3} s, {:.3e} atom-steps/s", summary.seconds, summary.atom_steps_per_second);
                if let Some(terms) = summary.time_seconds.to_text() {
                    println!("  {terms}");
                }
                for stage in &summary.stages {
                    for w in &stage.warnings {
                        eprintln!("warning: {}: {w}", stage.name);
                    }
                }
                for f in &summary.files {
                    println!("  wrote {f}");
                }
            }
        }
        Command::Compare { twin, eos, scene, overrides, lyapunov, json } => {
            if let Some(t) = &twin
                && !matches!(t.as_str(), "lucy" | "eam")
            {
                return Err(format!("invalid twin: expected lucy or eam, got {t:?}").into());
            }
            let file_scene = scene.as_ref().map(Scene::read).transpose()?;
            // A scene file's model says which twin it is.
            let file_twin = match file_scene.as_ref().map(|s| &s.model) {
                Some(isomorph_core::model::Model::Lucy(_)) => Some("lucy"),
                Some(isomorph_core::model::Model::Eam(_) | isomorph_core::model::Model::Barotropic(_)) => Some("eam"),
                // A continuum model has no MD twin: compare says so, naming what it needs.
                Some(isomorph_core::model::Model::Continuum(_)) | None => None,
            };
            let twin = match (&twin, file_twin, &eos) {
                (Some(t), Some(f), _) if t != f => {
                    return Err(format!(
                        "invalid twin: {t} contradicts the --scene file, whose model makes it the {f} twin (leave the name out, or name {f})"
                    )
                    .into());
                }
                (Some(t), _, _) => t.clone(),
                (None, Some(f), _) => f.to_string(),
                (None, None, Some(_)) => "eam".to_string(),
                (None, None, None) if file_scene.is_some() => {
                    return Err("invalid `--scene`: expected a scene with an MD twin (a lucy, eam or barotropic model), got a continuum model".into());
                }
                (None, None, None) => {
                    return Err(
                        "name a twin (`lucy` or `eam`), a --scene file, or an equation of state with --eos".into()
                    );
                }
            };
            let mut base = match file_scene {
                Some(s) => s,
                None => scenes::builtin(&twin)?,
            };
            if let Some(name) = &eos {
                let path = if matches!(base.model, isomorph_core::model::Model::Eam(_)) {
                    "model.embedding.eos"
                } else {
                    "model.eos"
                };
                base = base.with_overrides(&[format!("{path}={}", scenes::eos_json(name)?)])?;
            }
            let scene = base.with_overrides(&overrides.set)?;
            let options = CompareOptions { lyapunov: lyapunov || twin == "eam" };
            let bar = progress_bar(scene.steps);
            if json {
                bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
            }
            let report = compare_twins(&scene, &options, &mut |k| bar.set_position(k));
            bar.finish_and_clear();
            let report = report?;
            if json {
                println!("{}", serde_json::to_string_pretty(&report)?);
            } else {
                print!("{}", report.to_text());
            }
        }
        Command::Lyapunov { scene, out, every, d0, overrides, json } => {
            let path = PathBuf::from(&scene);
            let base = if path.exists() { Scene::read(&path)? } else { scenes::builtin(&scene)? };
            let scene = base.with_overrides(&overrides.set)?;
            let options = LyapunovOptions { initial_separation: d0, renormalise_every: every, ..Default::default() };
            let bar = progress_bar(scene.steps);
            let report = lyapunov(&scene, &options, &mut |k| bar.set_position(k));
            bar.finish_and_clear();
            let report = report?;
            std::fs::create_dir_all(&out)?;
            let png = out.join("lyapunov.png");
            let title = format!("Largest Lyapunov exponent: {}", scene.name.as_deref().unwrap_or("scene"));
            plot_lyapunov(&report, &png, &title)?;
            let json_path = out.join("lyapunov.json");
            isomorph_core::io::write_file_atomically(&json_path, &serde_json::to_string_pretty(&report)?)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&report)?);
            } else {
                println!(
                    "largest Lyapunov exponent {:.5} +- {:.5} per unit time ({} intervals of {} after the transient, d0 = {:e})",
                    report.lyapunov_exponent,
                    report.uncertainty,
                    report.intervals,
                    report.interval_time,
                    report.initial_separation
                );
                println!("  wrote {}\n  wrote {}", json_path.display(), png.display());
            }
        }
        Command::ExportLammps { scene, out, overrides, json } => {
            let path = PathBuf::from(&scene);
            let base = if path.exists() { Scene::read(&path)? } else { scenes::builtin(&scene)? };
            let scene = base.with_overrides(&overrides.set)?;
            let report = isomorph::lammps::export_lammps(&scene, &out)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&report)?);
            } else {
                println!(
                    "LAMMPS deck for {} particles ({} atom types), pair_style {}, table interpolation error <= {:.1e}",
                    report.n_particles, report.atom_types, report.pair_style, report.interpolation_error_bound
                );
                for n in &report.notes {
                    println!("  note: {n}");
                }
                for f in &report.files {
                    println!("  wrote {f}");
                }
                println!("  run it: cd {} && lmp -in in.isomorph", out.display());
            }
        }
        Command::Scene { name } => {
            let scene = scenes::builtin(&name)?;
            println!("{}", serde_json::to_string_pretty(&scene.to_value())?);
        }
        Command::Fields { trajectory, frame, grid, h, field, dimension, out, json } => {
            let dimension = isomorph::fields::trajectory_dimension(&trajectory, dimension)?;
            let out = out.unwrap_or_else(|| trajectory.parent().map(PathBuf::from).unwrap_or_default());
            let options = isomorph::fields::FieldsOptions { frame, dimension, h, grid, field };
            let report = isomorph::fields::fields_command(&trajectory, &out, &options)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&report)?);
            } else {
                println!(
                    "fields of frame {} of {} on a {:?} mesh: {}; {} in [{:.6}, {:.6}]",
                    report.frame,
                    report.frames,
                    report.grid,
                    report.fields.join(", "),
                    options.field,
                    report.range.0,
                    report.range.1
                );
                for f in &report.files {
                    println!("  wrote {f}");
                }
            }
        }
        Command::Validate { name, list, resolution, json } => {
            use isomorph::verification::{PROBLEMS, problem, run_problem};
            if list {
                for p in PROBLEMS {
                    println!("{:<17} (tolerance {:.0}%) {}", p.name, 100.0 * p.tolerance, p.description);
                }
                return Ok(());
            }
            let name = name.ok_or("name a problem, `all`, or --list")?;
            let problems: Vec<_> = if name == "all" { PROBLEMS.iter().collect() } else { vec![problem(&name)?] };
            let mut results = Vec::new();
            for p in problems {
                let v = run_problem(p, resolution)?;
                if !json {
                    println!("{}", v.to_text());
                }
                results.push(v);
            }
            if json {
                let text = if name == "all" {
                    serde_json::to_string_pretty(&results)?
                } else {
                    serde_json::to_string_pretty(&results[0])?
                };
                println!("{text}");
            }
            let failed: Vec<&str> = results.iter().filter(|v| !v.passed).map(|v| v.name.as_str()).collect();
            if !failed.is_empty() {
                return Err(
                    format!("{} problem(s) outside their tolerance: {}", failed.len(), failed.join(", ")).into()
                );
            }
        }
        Command::Bench { engine, model, counts, bench_threads, steps, list, json } => {
            let mut results: Vec<BenchResult> = Vec::new();
            if !json {
                println!(
                    "{:>20} {:>6} {:>8} {:>8} {:>8} {:>14} {:>8} {:>9} {:>12} {:>12}",
                    "model",
                    "engine",
                    "N",
                    "threads",
                    "steps",
                    "atom-steps/s",
                    "builds",
                    "entries/N",
                    "list B/N",
                    "peak B/N"
                );
            }
            for e in &engine {
                let kind = match e.as_str() {
                    "md" => EngineKind::Md,
                    "spam" => EngineKind::Spam,
                    other => return Err(format!("invalid `--engine`: expected md or spam, got {other:?}").into()),
                };
                for m in &model {
                    if kind == EngineKind::Md && isomorph::bench::CONTINUUM_MODELS.contains(&m.as_str()) {
                        // Viscosity and heat flow have no MD twin.
                        continue;
                    }
                    for &n in &counts {
                        for &t in &bench_threads {
                            let r = bench_model(kind, m, n, t, steps, &list)?;
                            if !json {
                                println!(
                                    "{:>20} {:>6} {:>8} {:>8} {:>8} {:>14.4e} {:>8} {:>9.2} {:>12.1} {:>12}",
                                    r.model,
                                    r.engine,
                                    r.n_particles,
                                    r.threads,
                                    r.steps,
                                    r.atom_steps_per_second,
                                    r.neighbour_builds,
                                    r.entries_per_particle,
                                    r.list_bytes_per_particle,
                                    r.peak_resident_bytes_per_particle.map_or("-".into(), |b| format!("{b:.1}"))
                                );
                            }
                            results.push(r);
                        }
                    }
                }
            }
            if json {
                println!("{}", serde_json::to_string_pretty(&results)?);
            }
        }
        Command::Study(args) => isomorph::study::cli::execute(args)?,
    }
    Ok(())
}
