//! Run folders for the resume tests: running a scene in a folder as
//! `casimir run` does (optionally stopped part-way), and comparing two
//! folders' outputs bit for bit.

use casimir::output::RunOutcome;
use casimir::scene::Scene;
use casimir::simulation::{self, CHECKPOINT_FILE, RunOptions};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// The fields of `summary.json` that may differ between a run made in one
/// go and the same run interrupted and resumed: the wall-clock fields and
/// the record of this process's part.
pub const PROCESS_FIELDS: [&str; 5] = [
    "wall_seconds",
    "collisions_per_second",
    "events_per_second",
    "resumed_at",
    "events_this_process",
];

/// `summary.json` as written.
pub fn summary_json(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// `summary.json` without the [`PROCESS_FIELDS`].
pub fn summary(dir: &Path) -> serde_json::Value {
    let mut v = summary_json(dir);
    for k in PROCESS_FIELDS {
        v.as_object_mut().unwrap().remove(k).expect("field present");
    }
    v
}

/// Asserts that two run folders hold the same `summary.json` (wall-clock
/// fields aside) and the same `files`, bit for bit.
pub fn assert_same(a: &Path, b: &Path, files: &[&str]) {
    assert_eq!(summary(a), summary(b), "summary.json differs");
    for f in files {
        let (x, y) = (
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
        );
        assert!(x == y, "{f} differs ({} vs {} bytes)", x.len(), y.len());
    }
}

/// Data rows in a folder's force.csv (0 if absent).
pub fn csv_rows(dir: &Path) -> usize {
    std::fs::read_to_string(dir.join("force.csv"))
        .map(|t| t.lines().count().saturating_sub(1))
        .unwrap_or(0)
}

/// A temporary folder and two run folders `a` and `b` inside it.
pub fn dirs() -> (tempfile::TempDir, PathBuf, PathBuf) {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    (tmp, a, b)
}

/// Runs `scene` in `dir` through the library, as `casimir run` does,
/// checkpointing at every candidate; with `stop_after`, the run is stopped
/// (as by Ctrl-C) once a checkpoint is on disk and force.csv holds that
/// many windows.
pub fn run_in(scene: &Scene, dir: &Path, resume: bool, stop_after: Option<usize>) -> RunOutcome {
    let flag = Arc::new(AtomicBool::new(false));
    let opts = RunOptions {
        stop: Some(flag.clone()),
        ..Default::default()
    };
    let done = Arc::new(AtomicBool::new(false));
    let watcher = stop_after.map(|rows| {
        let (dir, flag, done) = (dir.to_path_buf(), flag.clone(), done.clone());
        std::thread::spawn(move || {
            while !done.load(Ordering::Relaxed) {
                if dir.join(CHECKPOINT_FILE).exists() && csv_rows(&dir) >= rows {
                    // Into the next window (of a few ms).
                    std::thread::sleep(Duration::from_millis(3));
                    flag.store(true, Ordering::Relaxed);
                    return;
                }
                std::thread::sleep(Duration::from_millis(1));
            }
        })
    });
    let (out, _) = simulation::run_in_folder(scene, dir, &opts, Duration::ZERO, resume).unwrap();
    done.store(true, Ordering::Relaxed);
    if let Some(w) = watcher {
        w.join().unwrap();
    }
    out
}
