//! `casimir run` and `casimir scene`.

use crate::error::{Error, Result};
use crate::output::{self, Progress};
use crate::parallel;
use crate::scene::{self, Override, PRESET_NAMES, Scene};
use crate::simulation::{self, RunOptions};
use clap::Args;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// Where a scene comes from.
#[derive(Args, Debug, Clone)]
pub struct SceneSource {
    /// Scene file (TOML, `version = 1`).
    #[arg(value_name = "SCENE.toml", conflicts_with = "preset")]
    pub file: Option<PathBuf>,
    /// A built-in scene: paper-l60, paper-l80, driven-bulk, elastic-disks.
    #[arg(long, value_name = "NAME")]
    pub preset: Option<String>,
    /// Override a scene key, e.g. `--set grains.density=0.5` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

impl SceneSource {
    /// Loads and validates the scene, returning it with a short name.
    pub fn load(&self) -> Result<(Scene, String)> {
        let overrides = self
            .set
            .iter()
            .map(|s| s.parse::<Override>())
            .collect::<Result<Vec<_>>>()?;
        match (&self.file, &self.preset) {
            (Some(f), None) => {
                let name = f
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_else(|| "scene".into());
                Ok((scene::load(f, &overrides)?, name))
            }
            (None, Some(p)) => Ok((scene::preset(p, &overrides)?, p.clone())),
            _ => Err(Error::input(
                "SCENE",
                format!(
                    "give a scene file or --preset NAME ({})",
                    PRESET_NAMES.join(", ")
                ),
            )),
        }
    }
}

/// `casimir run`.
#[derive(Args, Debug, Clone)]
pub struct RunArgs {
    #[command(flatten)]
    scene: SceneSource,
    /// Output folder (default: a new folder under runs/).
    #[arg(long, value_name = "DIR", conflicts_with = "resume")]
    out: Option<PathBuf>,
    /// Continue the stopped or killed run in DIR from its checkpoint, with
    /// DIR's scene.toml; `--set run.duration=LONGER` extends a finished run.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["file", "preset"])]
    resume: Option<PathBuf>,
    /// Least wall-clock time between two checkpoints (s).
    #[arg(long, value_name = "SECONDS", default_value_t = simulation::CHECKPOINT_EVERY.as_secs_f64())]
    checkpoint_every: f64,
    /// No progress bar and no summary on stdout.
    #[arg(long)]
    quiet: bool,
    /// Threads for the event engine's replicas (default: every core this
    /// process may use; under Slurm, SLURM_CPUS_PER_TASK). The results do
    /// not depend on it.
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
}

/// The `--checkpoint-every` flag as a duration (bad input if not ≥ 0).
pub fn checkpoint_interval(seconds: f64) -> Result<std::time::Duration> {
    std::time::Duration::try_from_secs_f64(seconds).map_err(|_| {
        Error::input(
            "--checkpoint-every",
            format!("must be a number of seconds ≥ 0, got {seconds}"),
        )
    })
}

/// The scene of the run in `dir` (its scene.toml) with `--set` overrides.
pub fn resumed_scene(dir: &std::path::Path, set: &[String]) -> Result<Scene> {
    let overrides = set
        .iter()
        .map(|s| s.parse::<Override>())
        .collect::<Result<Vec<_>>>()?;
    let file = dir.join("scene.toml");
    if !file.is_file() {
        return Err(Error::input(
            "--resume",
            format!("{} has no scene.toml: not a run folder", dir.display()),
        ));
    }
    scene::load(&file, &overrides)
}

/// `casimir scene`.
#[derive(Args, Debug, Clone)]
pub struct SceneArgs {
    #[command(flatten)]
    scene: SceneSource,
    /// List the built-in scenes.
    #[arg(long)]
    list: bool,
}

/// Runs a scene and writes its outputs.
pub fn run(a: &RunArgs) -> Result<()> {
    let every = checkpoint_interval(a.checkpoint_every)?;
    let (scene, dir, resume) = match &a.resume {
        Some(dir) => (resumed_scene(dir, &a.scene.set)?, dir.clone(), true),
        None => {
            let (scene, name) = a.scene.load()?;
            let dir = a
                .out
                .clone()
                .unwrap_or_else(|| output::default_dir(&name, scene.seed));
            (scene, dir, false)
        }
    };
    if !a.quiet {
        for line in &scene.advice {
            eprintln!("note: {line}");
        }
    }
    let opts = RunOptions {
        progress: (!a.quiet).then(|| Progress::new(scene.planned_t0())),
        threads: Some(parallel::threads_flag(a.threads, "--threads")?),
        stop: Some(stop_on_ctrl_c()),
    };
    // The engine is built (and can refuse the scene), and a checkpoint is
    // checked against it, before anything is written.
    let result = simulation::run_in_folder(&scene, &dir, &opts, every, resume);
    if let Some(p) = &opts.progress {
        p.finish();
    }
    let (outcome, summary) = result?;
    if !outcome.complete && !a.quiet {
        eprintln!(
            "stopped: continue with `casimir run --resume {}`",
            dir.display()
        );
    }
    if !a.quiet {
        println!("{}", summary.human());
        println!("outputs in {}", dir.display());
    }
    Ok(())
}

/// A flag that the first Ctrl-C sets (the run stops at the next interval
/// boundary and writes what it measured); a second Ctrl-C exits at once.
pub fn stop_on_ctrl_c() -> Arc<AtomicBool> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let _ = ctrlc::set_handler(move || {
        if flag.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
        eprintln!("\nstopping: writing what was measured so far (Ctrl-C again to abort)");
    });
    stop
}

/// Prints a preset's text, or a scene resolved with every default.
pub fn scene(a: &SceneArgs) -> Result<()> {
    if a.list {
        for p in PRESET_NAMES {
            println!("{p}");
        }
        return Ok(());
    }
    match (
        &a.scene.preset,
        a.scene.file.is_none() && a.scene.set.is_empty(),
    ) {
        (Some(p), true) => {
            let text = scene::preset_text(p).ok_or_else(|| {
                Error::input(
                    "--preset",
                    format!("unknown preset `{p}`; known: {}", PRESET_NAMES.join(", ")),
                )
            })?;
            print!("{text}");
        }
        _ => {
            let (s, _) = a.scene.load()?;
            print!("{}", s.to_toml());
        }
    }
    Ok(())
}
