//! Runs that survive anything: a run stopped (Ctrl-C), killed (SIGKILL in
//! the middle of a window) or finished and extended continues from its
//! checkpoint to exactly the outputs of the same run made in one go. The
//! reference is always the uninterrupted run of the same scene, and the
//! comparison is bit for bit (`summary.json` without its wall-clock
//! fields, `force.csv`, `force_histogram.csv`): the engines are
//! deterministic for a seed and the checkpoints sit at interval
//! boundaries that depend only on the scene, so no tolerance is needed.

mod common;
mod gpu_support;

use casimir::simulation::{self, CHECKPOINT_FILE, Checkpoint, DONE_FILE, RunOptions};
use common::folders::{assert_same, csv_rows, dirs, run_in};
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Asserts that two run folders hold the same results, bit for bit.
fn assert_same_outputs(a: &Path, b: &Path) {
    assert_same(a, b, &["force.csv", "force_histogram.csv", "scene.toml"]);
}

/// paper-l60 with 5 t0 of equilibration and 12 windows of 4 t0 (about
/// 0.3 s on one core), stopped in its third window: the stopped run is
/// incomplete and has a checkpoint; resumed, it ends with the outputs of
/// the uninterrupted run. The uninterrupted run through `simulation::run`,
/// which writes nothing, measures the same as the one that checkpoints at
/// every candidate: saving does not perturb the trajectory.
#[test]
fn resumed_run_is_bit_identical_to_uninterrupted() {
    let scene = common::preset(
        "paper-l60",
        &["run.equilibration=5", "run.window=4", "run.duration=48"],
    );
    let (_tmp, a, b) = dirs();
    let whole = run_in(&scene, &a, false, None);
    assert!(whole.complete && whole.checkpoints_written > 0);
    let plain = common::run(&scene);
    assert_eq!(plain.recorder.observables(), whole.recorder.observables());
    assert_eq!(plain.recorder.windows, whole.recorder.windows);

    let stopped = run_in(&scene, &b, false, Some(2));
    assert!(!stopped.complete, "the run finished before it was stopped");
    assert!(!b.join(DONE_FILE).exists());
    let ck = Checkpoint::read(&b.join(CHECKPOINT_FILE)).unwrap().unwrap();
    eprintln!(
        "stopped at {} t0 measured, checkpoint at {} t0",
        stopped.recorder.observables().duration,
        ck.measured_t0(&scene)
    );
    let resumed = run_in(&scene, &b, true, None);
    assert!(resumed.complete && b.join(DONE_FILE).exists());
    assert_same_outputs(&a, &b);
}

/// The binary, killed with SIGKILL in the middle of a window: paper-l60
/// with windows of 10 t0 (about 0.1 s each), killed once a checkpoint
/// exists and force.csv holds at least two windows (appended while the
/// run went); `casimir run --resume` then gives the uninterrupted run's
/// outputs.
#[cfg(unix)]
#[test]
fn killed_run_resumes_bit_identically() {
    let (_tmp, a, b) = dirs();
    let args = |dir: &Path| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_casimir"));
        c.args(["run", "--preset", "paper-l60", "--quiet"])
            .args(["--set", "run.equilibration=5", "--set", "run.window=10"])
            .args(["--set", "run.duration=100", "--checkpoint-every", "0"])
            .arg("--out")
            .arg(dir)
            .stdout(Stdio::null());
        c
    };
    assert!(args(&a).status().unwrap().success());
    let mut child = args(&b).spawn().unwrap();
    let start = Instant::now();
    loop {
        if b.join(CHECKPOINT_FILE).exists() && csv_rows(&b) >= 2 {
            break;
        }
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before it was killed"
        );
        assert!(start.elapsed() < Duration::from_secs(60), "no checkpoint");
        std::thread::sleep(Duration::from_millis(2));
    }
    // In the middle of the next window.
    std::thread::sleep(Duration::from_millis(30));
    child.kill().unwrap();
    let status = child.wait().unwrap();
    assert!(!status.success(), "{status:?}");
    assert!(!b.join("summary.json").exists(), "killed after the end");
    let rows = csv_rows(&b);
    let ck = Checkpoint::read(&b.join(CHECKPOINT_FILE)).unwrap().unwrap();
    eprintln!(
        "killed with {rows} windows in force.csv, checkpoint after {}",
        ck.recorder.windows.len()
    );
    assert!(rows >= ck.recorder.windows.len());
    let status = Command::new(env!("CARGO_BIN_EXE_casimir"))
        .args(["run", "--quiet", "--resume"])
        .arg(&b)
        .stdout(Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    assert_same_outputs(&a, &b);
}

/// A finished run extended with a longer run.duration equals the longer
/// run made in one go: paper-l60 with windows of 2 t0, first 21 t0 (10
/// windows and a remainder of 1 t0, which the extension measures again as
/// part of window 11), then extended to 40 t0.
#[test]
fn extended_run_equals_the_longer_run() {
    let sets = ["run.equilibration=3", "run.window=2"];
    let scene = |d: &str| {
        let mut s = sets.to_vec();
        s.push(d);
        common::preset("paper-l60", &s)
    };
    let (_tmp, a, b) = dirs();
    run_in(&scene("run.duration=40"), &a, false, None);
    let short = run_in(&scene("run.duration=21"), &b, false, None);
    assert!(short.complete && b.join(DONE_FILE).exists());
    assert_eq!(short.recorder.windows.len(), 10);
    let longer = casimir::cli::run::resumed_scene(&b, &["run.duration=40".into()]).unwrap();
    let extended = run_in(&longer, &b, true, None);
    assert_eq!(extended.recorder.windows.len(), 20);
    assert_same_outputs(&a, &b);
}

/// A run without force windows (driven bulk, L = 16, 200 t0) is
/// checkpointed inside its single measurement segment, every 64 intervals:
/// stopped after the first of those, resumed, it equals the uninterrupted
/// run.
#[test]
fn resumed_run_without_windows_is_bit_identical() {
    let text = "version = 1\n[box]\nsize = 16.0\n[grains]\ndensity = 0.366\n\
                [collisions]\nrestitution = 0.8\n[bath]\ngamma = 1.0\ntau = 0.1\n\
                [run]\nduration = 200.0\nequilibration = 2.0\nseed = 3\n";
    let scene = common::scene_text(text, &[]);
    let (_tmp, a, b) = dirs();
    run_in(&scene, &a, false, None);
    // The first candidate is the end of equilibration; wait for the next.
    let flag = Arc::new(AtomicBool::new(false));
    let opts = RunOptions {
        stop: Some(flag.clone()),
        ..Default::default()
    };
    let watch = {
        let (b, flag) = (b.clone(), flag.clone());
        std::thread::spawn(move || {
            let start = Instant::now();
            while start.elapsed() < Duration::from_secs(60) {
                let measured = Checkpoint::read(&b.join(CHECKPOINT_FILE))
                    .ok()
                    .flatten()
                    .is_some_and(|c| c.cursor.measuring && c.cursor.chunk > 0);
                if measured {
                    flag.store(true, Ordering::Relaxed);
                    return;
                }
                std::thread::sleep(Duration::from_millis(1));
            }
        })
    };
    let (stopped, _) = simulation::run_in_folder(&scene, &b, &opts, Duration::ZERO, false).unwrap();
    watch.join().unwrap();
    let ck = Checkpoint::read(&b.join(CHECKPOINT_FILE)).unwrap().unwrap();
    assert!(!stopped.complete, "finished before the stop");
    assert_eq!(ck.cursor.chunk % simulation::CANDIDATE_CHUNKS, 0);
    assert!(ck.cursor.chunk > 0, "checkpoint not inside the segment");
    run_in(&scene, &b, true, None);
    assert_same_outputs(&a, &b);
}

/// The GPU engine (two replicas of a small driven box with intruders,
/// L = 20, five windows of 0.5 t0, about 1 s on lavapipe): stopped after
/// two windows (four rows) and resumed, it
/// equals the uninterrupted run. Skipped without an adapter.
#[test]
fn resumed_gpu_run_is_bit_identical_to_uninterrupted() {
    if gpu_support::device().is_none() {
        return;
    }
    let scene = common::preset(
        "paper-l60",
        &[
            "box.size=20",
            "intruders.diameter=4",
            "intruders.separation=8",
            "run.engine=gpu",
            "run.replicas=2",
            "run.equilibration=0.5",
            "run.window=0.5",
            "run.duration=2.5",
        ],
    );
    let (_tmp, a, b) = dirs();
    run_in(&scene, &a, false, None);
    let stopped = run_in(&scene, &b, false, Some(4));
    assert!(!stopped.complete, "finished before the stop");
    run_in(&scene, &b, true, None);
    assert_same_outputs(&a, &b);
}

/// `--resume` with another scene is bad input: exit 2, one line naming
/// the key, and the folder untouched; run.duration below what was
/// measured is refused the same way.
#[test]
fn resume_refuses_a_changed_scene_naming_the_key() {
    let (_tmp, a, _) = dirs();
    let scene = common::preset(
        "paper-l60",
        &["run.equilibration=1", "run.window=2", "run.duration=10"],
    );
    run_in(&scene, &a, false, None);
    let before: Vec<(String, Vec<u8>)> = listing(&a);
    for (set, key) in [
        ("run.seed=9", "run.seed"),
        ("collisions.restitution=0.7", "collisions.restitution"),
        ("run.duration=4", "run.duration"),
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_casimir"))
            .args(["run", "--quiet", "--set", set, "--resume"])
            .arg(&a)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{set}: {err}");
        assert!(err.contains(key), "{set}: `{key}` not named: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert_eq!(listing(&a), before, "{set}: the folder changed");
    }
    // A damaged checkpoint is refused naming the file.
    let p = a.join(CHECKPOINT_FILE);
    let mut bytes = std::fs::read(&p).unwrap();
    let last = bytes.len() - 1;
    bytes[last] ^= 1;
    std::fs::write(&p, bytes).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_casimir"))
        .args(["run", "--quiet", "--resume"])
        .arg(&a)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains(CHECKPOINT_FILE), "{err}");
}

/// Every file of a folder with its contents.
fn listing(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

/// A finished run without windows extended by run.duration measures the
/// longer duration (the rest is one more segment after the old end; with
/// no window schedule to follow it is not the longer run's trajectory, so
/// the reference here is the planned time and the interval count).
#[test]
fn extending_a_run_without_windows_measures_the_longer_duration() {
    let text = "version = 1\n[box]\nsize = 16.0\n[grains]\ndensity = 0.366\n\
                [collisions]\nrestitution = 0.8\n[bath]\ngamma = 1.0\ntau = 0.1\n\
                [run]\nduration = 70.0\nseed = 4\n";
    let (_tmp, a, _) = dirs();
    let short = run_in(&common::scene_text(text, &[]), &a, false, None);
    assert!(short.complete);
    let longer = casimir::cli::run::resumed_scene(&a, &["run.duration=150".into()]).unwrap();
    let out = run_in(&longer, &a, true, None);
    assert!(out.complete);
    let o = out.recorder.observables();
    assert!((o.duration - 150.0).abs() < 1e-9, "{}", o.duration);
    // 70 intervals of 1 t0, then 80 more.
    let intervals: usize = out.recorder.intervals.map(|s| s.duration)[0].len();
    assert_eq!(intervals, 150);
}
