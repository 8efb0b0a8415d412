//! `casimir validate` and `casimir accuracy`: the engines compared on a
//! scene, once or over a sweep of the GPU time step.

use super::run::{SceneSource, stop_on_ctrl_c};
use crate::compare::{self, Verdict, accuracy};
use crate::engine::gpu::GpuContext;
use crate::error::{Error, Result};
use crate::output::compare as out;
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
    #[arg(long, value_name = "DT")]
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
}

/// `casimir accuracy`.
#[derive(Args, Debug, Clone)]
pub struct AccuracyArgs {
    #[command(flatten)]
    scene: SceneSource,
    /// Time steps (t0), comma-separated; default: the largest accepted and
    /// its halves down to 1/16 of it.
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    dt: Option<Vec<f64>>,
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
    let opts = RunOptions {
        progress: !a.quiet,
        stop: Some(stop_on_ctrl_c()),
        sample_velocities: true,
    };
    let (gpu_scene, gpu) = compare::run_gpu(&scene, &ctx, a.dt, None, &a.gpu_set, &opts)?;
    let event = compare::run_event(&scene, seeds, &opts)?;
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
    let opts = RunOptions {
        progress: !a.quiet,
        stop: Some(stop_on_ctrl_c()),
        sample_velocities: true,
    };
    let sw = accuracy::sweep(&scene, &ctx, &dts, &modes, seeds, &opts, |line| {
        eprintln!("{line}");
    })?;
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| crate::output::default_dir(&format!("accuracy-{name}"), scene.seed));
    out::write_accuracy(&dir, &sw)?;
    println!("{}", out::accuracy_table(&sw));
    println!("outputs in {}", dir.display());
    Ok(())
}
