//! Runs that survive anything: a run stopped (Ctrl-C), killed (SIGKILL in
//! the middle of a window) or finished and extended continues from its
//! checkpoint to exactly the outputs of the same run made in one go. The
//! reference is always the uninterrupted run of the same scene, and the
//! comparison is bit for bit (`summary.json` without its wall-clock
//! fields, `force.csv`, `force_histogram.csv`): the engines are
//! deterministic for a seed and the checkpoints sit at interval
//! boundaries that depend only on the scene, so no tolerance is needed.

mod common;

use casimir::simulation::{self, CHECKPOINT_FILE, Checkpoint, DONE_FILE, RunOptions};
use common::folders::{assert_same, csv_rows, dirs, run_in, summary_json};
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

/// Runs `casimir run` with `sets` into `dir`, killed with SIGKILL once a
/// checkpoint exists and force.csv holds at least `rows` rows, `wait` into
/// the next window; then `casimir run --resume` finishes it. Returns the
/// checkpoint's simulated time (t0 since the start) that the resumed
/// process continued from.
#[cfg(unix)]
fn kill_and_resume(dir: &Path, sets: &[&str], rows: usize, wait: Duration) -> f64 {
    let mut child = casimir_run(dir, sets).spawn().unwrap();
    let start = Instant::now();
    loop {
        if dir.join(CHECKPOINT_FILE).exists() && csv_rows(dir) >= rows {
            break;
        }
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before it was killed"
        );
        assert!(start.elapsed() < Duration::from_secs(120), "no checkpoint");
        std::thread::sleep(Duration::from_millis(2));
    }
    std::thread::sleep(wait);
    child.kill().unwrap();
    let status = child.wait().unwrap();
    assert!(!status.success(), "{status:?}");
    assert!(!dir.join("summary.json").exists(), "killed after the end");
    let ck = Checkpoint::read(&dir.join(CHECKPOINT_FILE))
        .unwrap()
        .unwrap();
    assert!(csv_rows(dir) >= ck.recorder.windows.len());
    let scene = casimir::cli::run::resumed_scene(dir, &[]).unwrap();
    let at = (ck.cursor.t - ck.cursor.begin) / scene.units.time;
    eprintln!(
        "killed with {} rows in force.csv, checkpoint at {at} t0 after {} rows",
        csv_rows(dir),
        ck.recorder.windows.len()
    );
    let status = Command::new(env!("CARGO_BIN_EXE_casimir"))
        .args(["run", "--quiet", "--resume"])
        .arg(dir)
        .stdout(Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    at
}

/// `casimir run` with `sets` (after `--preset paper-l60 --quiet`) into
/// `dir`, checkpointing at every candidate.
fn casimir_run(dir: &Path, sets: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_casimir"));
    c.args([
        "run",
        "--preset",
        "paper-l60",
        "--quiet",
        "--checkpoint-every",
        "0",
    ]);
    for s in sets {
        c.args(["--set", s]);
    }
    c.arg("--out").arg(dir).stdout(Stdio::null());
    c
}

/// Asserts that the run in `resumed` was continued, once, from `at` t0 (not
/// started again), computing fewer events in its last process than the
/// uninterrupted run in `whole` did in all, and that both hold the same
/// results bit for bit.
fn assert_resumed_from(whole: &Path, resumed: &Path, at: f64) {
    let (w, r) = (summary_json(whole), summary_json(resumed));
    assert_eq!(w["resumed_at"], serde_json::json!([]));
    assert_eq!(w["events_this_process"], w["events"]["total"]);
    let from = r["resumed_at"].as_array().unwrap();
    assert_eq!(from.len(), 1, "{from:?}");
    assert!(at > 0.0);
    assert_eq!(from[0].as_f64().unwrap(), at, "resumed from elsewhere");
    let (mine, all) = (
        r["events_this_process"].as_u64().unwrap(),
        w["events"]["total"].as_u64().unwrap(),
    );
    assert!(
        mine < all,
        "the resumed process computed {mine} of {all} events"
    );
    assert_eq!(r["events"]["total"].as_u64().unwrap(), all);
    assert_same_outputs(whole, resumed);
}

/// The binary, killed with SIGKILL in the middle of a window: paper-l60
/// with windows of 10 t0 (about 0.1 s each), killed once a checkpoint
/// exists and force.csv holds at least two windows (appended while the
/// run went); `casimir run --resume` continues from the checkpoint (where
/// summary.json says it did, with fewer events than the whole run) to the
/// uninterrupted run's outputs. A resume that started again from t = 0
/// would write the same files but fail here.
#[cfg(unix)]
#[test]
fn killed_run_resumes_bit_identically() {
    let (_tmp, a, b) = dirs();
    let sets = ["run.equilibration=5", "run.window=10", "run.duration=100"];
    assert!(casimir_run(&a, &sets).status().unwrap().success());
    let at = kill_and_resume(&b, &sets, 2, Duration::from_millis(30));
    assert_resumed_from(&a, &b, at);
}

/// The same on the GPU engine: two replicas of a small driven box with
/// intruders (L = 20, 40 windows of 0.5 t0, a few seconds on lavapipe),
/// killed after four rows; and a finished GPU run extended with
/// `--resume --set run.duration=` equals the longer run made at once.
/// Skipped without an adapter.
#[cfg(unix)]
#[test]
fn killed_gpu_run_resumes_and_an_extended_one_equals_the_longer_run() {
    if common::gpu::device().is_none() {
        return;
    }
    let sets = [
        "box.size=20",
        "intruders.diameter=4",
        "intruders.separation=8",
        "run.engine=gpu",
        "run.replicas=2",
        "run.equilibration=0.5",
        "run.window=0.5",
        "run.duration=20",
    ];
    let (_tmp, a, b) = dirs();
    assert!(casimir_run(&a, &sets).status().unwrap().success());
    let at = kill_and_resume(&b, &sets, 4, Duration::from_millis(20));
    assert_resumed_from(&a, &b, at);

    let (_tmp2, c, _) = dirs();
    let mut short = sets.to_vec();
    short[7] = "run.duration=10";
    assert!(casimir_run(&c, &short).status().unwrap().success());
    let status = Command::new(env!("CARGO_BIN_EXE_casimir"))
        .args(["run", "--quiet", "--set", "run.duration=20", "--resume"])
        .arg(&c)
        .stdout(Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    assert_same_outputs(&a, &c);
}

/// A checkpoint written by another version of casimir is refused: exit 2
/// and one line naming both versions (the file's version string is
/// rewritten in place, so everything else about it is sound).
#[test]
fn checkpoint_of_another_version_is_refused_naming_both() {
    let (_tmp, a, _) = dirs();
    let scene = common::preset(
        "paper-l60",
        &["run.equilibration=1", "run.window=2", "run.duration=6"],
    );
    run_in(&scene, &a, false, None);
    let p = a.join(CHECKPOINT_FILE);
    let mut bytes = std::fs::read(&p).unwrap();
    let ours = simulation::PROGRAM_VERSION.as_bytes();
    let at = bytes
        .windows(ours.len())
        .position(|w| w == ours)
        .expect("the version is in the header");
    let other: Vec<u8> = ours
        .iter()
        .map(|&b| if b == b'.' { b'.' } else { b'9' })
        .collect();
    bytes[at..at + ours.len()].copy_from_slice(&other);
    std::fs::write(&p, bytes).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_casimir"))
        .args(["run", "--quiet", "--set", "run.duration=8", "--resume"])
        .arg(&a)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    let other = String::from_utf8(other).unwrap();
    assert!(
        err.contains(&other) && err.contains(simulation::PROGRAM_VERSION),
        "{err}"
    );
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
    if common::gpu::device().is_none() {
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
