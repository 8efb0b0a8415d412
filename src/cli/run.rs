//! `casimir run` and `casimir scene`.

use crate::error::{Error, Result};
use crate::output::{self, Summary};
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
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// No progress bar and no summary on stdout.
    #[arg(long)]
    quiet: bool,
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
    let (scene, name) = a.scene.load()?;
    // The engine is built (and can refuse the scene) before anything is written.
    let mut engine = crate::engine::build(&scene)?;
    let opts = RunOptions {
        progress: !a.quiet,
        stop: Some(stop_on_ctrl_c()),
        ..Default::default()
    };
    let outcome = simulation::run(&scene, engine.as_mut(), &opts)?;
    let summary = Summary::new(&scene, &outcome);
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| output::default_dir(&name, scene.seed));
    output::write_run(&dir, &scene, &outcome, &summary)?;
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
