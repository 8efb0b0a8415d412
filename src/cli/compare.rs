//! `casimir validate` and `casimir accuracy`: the engines compared on a
//! scene, once or over a sweep of the GPU time step.

use super::run::{SceneSource, stop_on_ctrl_c};
use crate::compare::report as out;
use crate::compare::{self, Verdict, accuracy};
use crate::engine::gpu::GpuContext;
use crate::error::{Error, Result};
use crate::output::Progress;
use crate::parallel;
use crate::scene::BathMode;
use crate::simulation::RunOptions;
use clap::Args;
use std::path::PathBuf;

/// `casimir validate`.
#[derive(Args, Debug, Clone)]
pub struct ValidateArgs {
    #[command(flatten)]
    scene: SceneSource,
    /// GPU time step (t0); default: the scene's gpu.dt.
    #[arg(long, value_name = "DT", allow_negative_numbers = true)]
    dt: Option<f64>,
    /// Event engine seeds (default: as many as GPU replicas, so both have
    /// the same simulated grain-time and comparable errors).
    #[arg(long, value_name = "N")]
    event_seeds: Option<u32>,
    /// Override a scene key for the GPU run only, e.g. to see what a change
    /// does to the comparison (repeatable).
    #[arg(long = "gpu-set", value_name = "KEY=VALUE")]
    gpu_set: Vec<String>,
    /// Output folder (default: runs/validate-NAME-seedS).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// No progress bars.
    #[arg(long)]
    quiet: bool,
    /// Threads for the event engine's seeds (default: every core this
    /// process may use; under Slurm, SLURM_CPUS_PER_TASK).
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
}

/// `casimir accuracy`.
#[derive(Args, Debug, Clone)]
pub struct AccuracyArgs {
    #[command(flatten)]
    scene: SceneSource,
    /// Which engine's setting to sweep: gpu (its time step, against the
    /// event engine) or event (its bath kick interval τ_bath, against the
    /// smallest in --tau).
    #[arg(long, default_value = "gpu")]
    engine: String,
    /// Time steps (t0), comma-separated; default: the largest accepted and
    /// its halves down to 1/16 of it.
    #[arg(
        long,
        value_name = "LIST",
        value_delimiter = ',',
        allow_negative_numbers = true
    )]
    dt: Option<Vec<f64>>,
    /// Bath kick intervals τ_bath (t0) for --engine event, comma-separated,
    /// at the scene's Γ; default: 0.3, 0.1, 0.03, 0.01.
    #[arg(
        long,
        value_name = "LIST",
        value_delimiter = ',',
        allow_negative_numbers = true
    )]
    tau: Option<Vec<f64>>,
    /// Bath modes, comma-separated (poisson, white); default: both.
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    bath_mode: Option<Vec<String>>,
    /// Event engine seeds (default: as many as GPU replicas).
    #[arg(long, value_name = "N")]
    event_seeds: Option<u32>,
    /// Output folder (default: runs/accuracy-NAME).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// No progress bars (one line per finished run is still printed).
    #[arg(long)]
    quiet: bool,
    /// Threads for the event engine's seeds (default: every core this
    /// process may use; under Slurm, SLURM_CPUS_PER_TASK).
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
}

fn seeds(flag: Option<u32>, replicas: u32) -> Result<u32> {
    match flag {
        Some(0) => Err(Error::input("--event-seeds", "must be >= 1")),
        Some(n) => Ok(n),
        None => Ok(replicas.max(1)),
    }
}

fn check_dt(dt: f64) -> Result<()> {
    if dt.is_finite() && dt > 0.0 {
        Ok(())
    } else {
        Err(Error::input(
            "--dt",
            format!("must be a positive number of t0, got {dt}"),
        ))
    }
}

/// Runs `casimir validate`.
pub fn validate(a: &ValidateArgs) -> Result<()> {
    let (scene, name) = a.scene.load()?;
    if let Some(dt) = a.dt {
        check_dt(dt)?;
    }
    let gpu_scene = compare::check(&scene, a.dt, &a.gpu_set)?;
    let seeds = seeds(a.event_seeds, gpu_scene.replicas)?;
    let ctx = GpuContext::new()?;
    // One display for the GPU run and every event seed.
    let planned = scene.planned_t0() * (1 + seeds) as f64;
    let opts = RunOptions {
        progress: (!a.quiet).then(|| Progress::new(planned)),
        threads: Some(parallel::threads_flag(a.threads, "--threads")?),
        stop: Some(stop_on_ctrl_c()),
    };
    let (gpu_scene, gpu) = compare::run_gpu(&scene, &ctx, a.dt, None, &a.gpu_set, &opts)?;
    let event = compare::run_event(&scene, seeds, &opts)?;
    if let Some(p) = &opts.progress {
        p.finish();
    }
    let c = compare::compare(&gpu_scene, &event, &gpu);
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| crate::output::default_dir(&format!("validate-{name}"), scene.seed));
    out::write_validation(&dir, &c)?;
    println!("{}", out::validation_table(&c));
    println!("outputs in {}", dir.display());
    let names = |v: Verdict| {
        c.observables
            .iter()
            .filter(|l| l.verdict == v)
            .map(|l| l.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    };
    match c.verdict {
        Verdict::Agree => Ok(()),
        Verdict::Disagree => Err(Error::Disagreement(format!(
            "the engines disagree on {}",
            names(Verdict::Disagree)
        ))),
        Verdict::Undecided => Err(Error::Undecided(format!(
            "the engines cannot be told apart or together on {}: the difference exceeds \
             errors that reached no plateau (run longer, or use more replicas and seeds)",
            names(Verdict::Undecided)
        ))),
    }
}

/// Runs `casimir accuracy`.
pub fn accuracy(a: &AccuracyArgs) -> Result<()> {
    let (scene, name) = a.scene.load()?;
    match a.engine.as_str() {
        "gpu" => {}
        "event" => return accuracy_event(a, &scene, &name),
        other => {
            return Err(Error::input(
                "--engine",
                format!("must be \"gpu\" or \"event\", got \"{other}\""),
            ));
        }
    }
    if a.tau.is_some() {
        return Err(Error::input(
            "--tau",
            "sweeps the event engine's τ_bath: use it with --engine event",
        ));
    }
    let dts = match &a.dt {
        Some(list) => {
            for &d in list {
                check_dt(d)?;
            }
            list.clone()
        }
        None => accuracy::default_dts(&scene)?,
    };
    for &d in &dts {
        compare::check(&scene, Some(d), &[])?;
    }
    let modes = match &a.bath_mode {
        None if scene.bath.is_some() => vec![BathMode::Poisson, BathMode::White],
        None => vec![BathMode::Poisson],
        Some(list) => list
            .iter()
            .map(|m| match m.as_str() {
                "poisson" => Ok(BathMode::Poisson),
                "white" => Ok(BathMode::White),
                other => Err(Error::input(
                    "--bath-mode",
                    format!("unknown bath mode `{other}`; known: poisson, white"),
                )),
            })
            .collect::<Result<Vec<_>>>()?,
    };
    let seeds = seeds(a.event_seeds, scene.replicas)?;
    let ctx = GpuContext::new()?;
    // One display for the event seeds and every GPU run.
    let planned = scene.planned_t0() * (seeds as usize + dts.len() * modes.len()) as f64;
    let progress = (!a.quiet).then(|| Progress::new(planned));
    let opts = RunOptions {
        progress: progress.clone(),
        threads: Some(parallel::threads_flag(a.threads, "--threads")?),
        stop: Some(stop_on_ctrl_c()),
    };
    let sw = accuracy::sweep(&scene, &ctx, &dts, &modes, seeds, &opts, |line| {
        progress.clone().unwrap_or_default().println(line);
    });
    if let Some(p) = &progress {
        p.finish();
    }
    let sw = sw?;
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| crate::output::default_dir(&format!("accuracy-{name}"), scene.seed));
    out::write_accuracy(&dir, &sw)?;
    println!("{}", out::accuracy_table(&sw));
    println!("outputs in {}", dir.display());
    Ok(())
}

/// `casimir accuracy --engine event`: the τ_bath sweep.
fn accuracy_event(a: &AccuracyArgs, scene: &crate::scene::Scene, name: &str) -> Result<()> {
    for (flag, given) in [
        ("--dt", a.dt.is_some()),
        ("--bath-mode", a.bath_mode.is_some()),
    ] {
        if given {
            return Err(Error::input(
                flag,
                "sets the GPU sweep: leave it out with --engine event",
            ));
        }
    }
    let taus = a.tau.clone().unwrap_or(accuracy::DEFAULT_TAUS.to_vec());
    for &t in &taus {
        if !(t.is_finite() && t > 0.0) {
            return Err(Error::input(
                "--tau",
                format!("must be positive numbers of t0, got {t}"),
            ));
        }
        // Each τ_bath must make a valid scene (the kick count limit, say).
        compare::variant(scene, &[format!("bath.tau={t}")]).map_err(|e| match e {
            Error::Input(i) => Error::input("--tau", format!("{t}: {}", i)),
            other => other,
        })?;
    }
    let seeds = seeds(a.event_seeds, scene.replicas)?;
    let planned = scene.planned_t0() * (seeds as usize * taus.len()) as f64;
    let progress = (!a.quiet).then(|| Progress::new(planned));
    let opts = RunOptions {
        progress: progress.clone(),
        threads: Some(parallel::threads_flag(a.threads, "--threads")?),
        stop: Some(stop_on_ctrl_c()),
    };
    let sw = accuracy::sweep_tau(scene, &taus, seeds, &opts, |line| {
        progress.clone().unwrap_or_default().println(line);
    });
    if let Some(p) = &progress {
        p.finish();
    }
    let sw = sw?;
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| crate::output::default_dir(&format!("accuracy-tau-{name}"), scene.seed));
    out::write_accuracy(&dir, &sw)?;
    println!("{}", out::accuracy_table(&sw));
    println!("outputs in {}", dir.display());
    Ok(())
}
