//! A run in its output folder, as `casimir run` makes it: the folder kept
//! up to date while the run goes, every output written at the end, and the
//! `done` marker of a finished run.

use super::RunOptions;
use super::checkpoint::{CHECKPOINT_FILE, Checkpoint};
use super::run::run_with;
use super::saver::Persistence;
use crate::engine;
use crate::error::{Error, Result};
use crate::output::{self, RunOutcome, Summary};
use crate::parallel;
use crate::scene::Scene;
use std::path::Path;
use std::time::Duration;

/// File name of the marker a completed run leaves in its folder.
pub const DONE_FILE: &str = "done";

/// Runs `scene` with its outputs in `dir`, kept up to date while it goes
/// (each window appended to `force.csv`, checkpoints in
/// [`CHECKPOINT_FILE`]), then writes every output and, if the run reached
/// its duration, the [`DONE_FILE`] marker. With `resume`, continues from the
/// folder's checkpoint where there is one (a run killed before its first
/// checkpoint starts again); otherwise starts afresh, removing an old
/// checkpoint. The engine is built, a checkpoint checked against the scene
/// and the outputs against the free disk space, before anything is written.
pub fn run_in_folder(
    scene: &Scene,
    dir: &Path,
    opts: &RunOptions,
    checkpoint_every: Duration,
    resume: bool,
) -> Result<(RunOutcome, Summary)> {
    let threads = opts.threads.unwrap_or_else(parallel::default_threads);
    let mut engine = engine::build(scene, threads)?;
    let checkpoint = if resume {
        Checkpoint::read(&dir.join(CHECKPOINT_FILE))?
    } else {
        None
    };
    if let Some(c) = &checkpoint {
        c.check_resumes(scene)?;
    }
    // What a resumed run's folder holds already is not written again.
    let written = if checkpoint.is_some() {
        bytes_in(dir)
    } else {
        0.0
    };
    output::disk::check(scene, dir, written)?;
    clear(dir, resume)?;
    output::write_atomic(&dir.join("scene.toml"), scene.to_toml().as_bytes())?;
    let persist = Persistence {
        dir: dir.to_path_buf(),
        checkpoint_every,
    };
    let outcome = run_with(scene, engine.as_mut(), opts, Some(&persist), checkpoint)?;
    let summary = Summary::new(scene, &outcome);
    output::write_run(dir, scene, &outcome, &summary)?;
    if outcome.complete {
        let text = format!(
            "complete: {} t0 measured, {} windows\n",
            summary.duration,
            summary.force.as_ref().map_or(0, |f| f.windows)
        );
        output::write_atomic(&dir.join(DONE_FILE), text.as_bytes())?;
    }
    Ok((outcome, summary))
}

/// Bytes of the files in `dir` (0 where it cannot be read).
fn bytes_in(dir: &Path) -> f64 {
    std::fs::read_dir(dir).map_or(0.0, |files| {
        files
            .flatten()
            .filter_map(|f| f.metadata().ok())
            .map(|m| m.len() as f64)
            .sum()
    })
}

/// Creates `dir` and removes what an older run left that could be taken
/// for this one's: always the done marker (until this run is done), and
/// for a fresh run the checkpoint, the summary and the sampled outputs.
fn clear(dir: &Path, resume: bool) -> Result<()> {
    output::io(dir, std::fs::create_dir_all(dir))?;
    let mut stale: Vec<&str> = vec![DONE_FILE];
    if !resume {
        stale.extend([CHECKPOINT_FILE, "summary.json"]);
        stale.extend(output::SAMPLED_OUTPUTS);
        stale.extend(output::wall::WALL_OUTPUTS);
        stale.extend(output::plane::PLANE_OUTPUTS);
    }
    for stale in stale {
        let p = dir.join(stale);
        match std::fs::remove_file(&p) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(Error::io(&p, e)),
            _ => {}
        }
    }
    Ok(())
}
