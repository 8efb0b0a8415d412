//! Ctrl-C: a run stopped by SIGINT still writes everything it measured,
//! marked incomplete, on either engine and in any phase; a second Ctrl-C
//! aborts at once with status 130 and writes nothing.

#![cfg(unix)]

mod common;

use std::path::Path;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// Starts `casimir run ARGS --quiet --out OUT`.
fn start(args: &[&str], out: &Path) -> Child {
    Command::new(env!("CARGO_BIN_EXE_casimir"))
        .arg("run")
        .args(args)
        .args(["--quiet", "--out"])
        .arg(out)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

fn sigint(child: &Child) {
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
}

/// Waits at most `limit` for `child`; kills it and fails if it runs on.
fn wait_within(child: &mut Child, limit: Duration) -> ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("did not stop within {limit:?} of the signal");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

/// Runs `args`, sends SIGINT after `after`, and returns the summary of
/// what the run wrote, after checking that it stopped promptly (20 s,
/// against a planned run of minutes), exited 0 and wrote every file.
fn interrupted(args: &[&str], after: Duration) -> serde_json::Value {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let mut child = start(args, &out);
    std::thread::sleep(after);
    sigint(&child);
    let status = wait_within(&mut child, Duration::from_secs(20));
    assert!(status.success(), "exit {status:?}");
    for f in [
        "summary.json",
        "force.csv",
        "force_histogram.csv",
        "scene.toml",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let v = summary(&out);
    assert_eq!(v["complete"], false);
    assert!(v["duration"].as_f64().unwrap() < v["duration_planned"].as_f64().unwrap());
    // force.csv: a header and one row per completed window.
    let rows = std::fs::read_to_string(out.join("force.csv"))
        .unwrap()
        .lines()
        .count()
        - 1;
    let windows = v["force"]["windows"].as_u64().unwrap_or(0);
    assert_eq!(rows as u64, windows, "force.csv rows");
    v
}

/// paper-l60 (event engine) with 10 t0 of equilibration and windows of
/// 5 t0, stopped after 2.5 s: at about 250 t0/s alone (and 10 times slower
/// on a loaded machine) past equilibration and some windows. What was
/// measured is in the summary: a positive duration, windows and their force.
#[test]
fn interrupted_run_writes_partial_results_marked_incomplete() {
    let args = [
        "--preset",
        "paper-l60",
        "--set",
        "run.equilibration=10",
        "--set",
        "run.window=5",
    ];
    let v = interrupted(&args, Duration::from_millis(2500));
    let measured = v["duration"].as_f64().unwrap();
    let windows = v["force"]["windows"].as_u64().unwrap();
    eprintln!("measured {measured} t0, {windows} windows");
    assert!(measured > 0.0, "nothing measured");
    assert!(windows > 0, "no window");
    assert!(v["force"]["mean"].as_f64().unwrap().is_finite());
    assert!(v["temperature"].as_f64().unwrap() > 0.0);
}

/// The same on the GPU engine (a small driven box with intruders, L = 20,
/// windows of 1 t0, about 0.2 s each on lavapipe after about 1 s of
/// set-up), stopped after 4 s.
#[test]
fn interrupted_gpu_run_writes_partial_results_marked_incomplete() {
    if common::gpu::device().is_none() {
        return;
    }
    let args = [
        "--preset",
        "paper-l60",
        "--set",
        "box.size=20",
        "--set",
        "intruders.diameter=4",
        "--set",
        "intruders.separation=8",
        "--set",
        "run.engine=gpu",
        "--set",
        "run.equilibration=0",
        "--set",
        "run.window=1",
    ];
    let v = interrupted(&args, Duration::from_secs(4));
    assert_eq!(v["engine"], "gpu");
    let measured = v["duration"].as_f64().unwrap();
    let windows = v["force"]["windows"].as_u64().unwrap();
    eprintln!("GPU: measured {measured} t0, {windows} windows");
    assert!(measured > 0.0 && windows > 0, "nothing measured");
}

/// Stopped during equilibration (paper-l60 with 10⁵ t0 of it, stopped
/// after 1 s): the run ends at the next interval boundary with nothing
/// measured, which the summary says (duration 0, no force windows) while
/// the event counts show the equilibration that ran.
#[test]
fn interrupt_during_equilibration_stops_with_nothing_measured() {
    let v = interrupted(
        &["--preset", "paper-l60", "--set", "run.equilibration=1e5"],
        Duration::from_secs(1),
    );
    assert_eq!(v["duration"].as_f64().unwrap(), 0.0);
    assert!(v["force"].is_null(), "force {}", v["force"]);
    // Nothing was measured, so no average is reported (null, not 0).
    for k in ["temperature", "collision_frequency", "pressure"] {
        assert!(v[k].is_null(), "{k} {}", v[k]);
    }
    assert!(v["events"]["collisions"].as_u64().unwrap() > 0);
}

/// A second Ctrl-C exits at once with status 130 (the shell's code for
/// SIGINT) and writes nothing. The scene (3·10⁵ elastic grains at
/// n = 0.8) takes about 2 s per 1 t0 interval, so the first signal's stop
/// at the next interval end is far away when the second comes 50 ms later;
/// should the run still reach it in between (a chance of a few in a
/// hundred), the test tries again, up to three times.
#[test]
fn second_interrupt_exits_at_once_with_status_130() {
    let args = [
        "--preset",
        "elastic-disks",
        "--set",
        "box.size=612",
        "--set",
        "grains.density=0.8",
        "--set",
        "run.equilibration=0",
        "--set",
        "run.duration=1000",
    ];
    for attempt in 1..=3 {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("out");
        let mut child = start(&args, &out);
        // Past scene resolution and the engine's set-up (about 0.3 s), when
        // the handler is installed.
        std::thread::sleep(Duration::from_millis(1500));
        sigint(&child);
        std::thread::sleep(Duration::from_millis(50));
        sigint(&child);
        let start = Instant::now();
        let status = wait_within(&mut child, Duration::from_secs(20));
        if status.code() == Some(0) && attempt < 3 {
            eprintln!("attempt {attempt}: the run stopped before the second signal");
            continue;
        }
        assert_eq!(status.code(), Some(130), "exit {status:?}");
        assert!(
            start.elapsed() < Duration::from_secs(1),
            "took {:?} after the second signal",
            start.elapsed()
        );
        assert!(!out.join("summary.json").exists(), "wrote a summary");
        return;
    }
}
