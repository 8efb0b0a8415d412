//! Replicas of the event engine on worker threads (`run.replicas`): the
//! results do not depend on the thread count (the reference is the same
//! scene on one thread, compared bit for bit), replica 0 is the run of the
//! scene's seed and the others are independent of it, replicas pool as on
//! the GPU engine, and a run of replicas stopped and resumed is the
//! uninterrupted one.

mod common;

use casimir::engine;
use casimir::output::RunOutcome;
use casimir::scene::Scene;
use casimir::simulation::{self, RunOptions};
use common::folders::{assert_same, dirs, run_in};
use std::path::Path;
use std::process::{Command, Stdio};

/// paper-l60 in a 30 d box (about 300 grains, R = 12 d), 6 windows of 2 t0
/// after 2 t0: about 0.05 s a replica.
fn small(replicas: u32) -> Scene {
    common::preset(
        "paper-l60",
        &[
            "box.size=30",
            "intruders.separation=12",
            "run.equilibration=2",
            "run.window=2",
            "run.duration=12",
            &format!("run.replicas={replicas}"),
        ],
    )
}

fn run_on(scene: &Scene, threads: usize) -> RunOutcome {
    let mut e = engine::build(scene, threads).unwrap();
    let opts = RunOptions {
        ..Default::default()
    };
    simulation::run(scene, e.as_mut(), &opts).unwrap()
}

/// Five replicas on 1, 2, 3 and 8 threads (more threads than cores and
/// than replicas included): every window record, every observable and the
/// event counts are the same bit for bit.
#[test]
fn event_replicas_do_not_depend_on_the_thread_count() {
    let scene = small(5);
    let one = run_on(&scene, 1);
    assert_eq!(one.recorder.windows.len(), 5 * 6);
    for threads in [2, 3, 8] {
        let many = run_on(&scene, threads);
        assert_eq!(
            many.recorder.windows, one.recorder.windows,
            "{threads} threads"
        );
        assert_eq!(many.recorder.observables(), one.recorder.observables());
        assert_eq!(
            many.recorder.velocity_kurtosis,
            one.recorder.velocity_kurtosis
        );
        assert_eq!(many.counts, one.counts);
    }
}

/// Replica 0 of a run of three is the single run of the scene's seed, window
/// for window; replicas 1 and 2 are other trajectories (their own initial
/// states and kicks), so their windows differ from replica 0's and from
/// each other's; the counts are the sum of the replicas'.
#[test]
fn replica_zero_is_the_seeds_run_and_the_others_are_independent() {
    let three = run_on(&small(3), 2);
    let single = run_on(&small(1), 1);
    let of = |r: u32| -> Vec<_> {
        three
            .recorder
            .windows
            .iter()
            .filter(|w| w.replica == r)
            .cloned()
            .collect()
    };
    assert_eq!(of(0), single.recorder.windows);
    let f = |r: u32| of(r).iter().map(|w| w.force_x).collect::<Vec<_>>();
    assert!(f(1) != f(0) && f(2) != f(0) && f(1) != f(2));
    assert!(three.counts.collisions > 2 * single.counts.collisions);
    assert!(three.counts.collisions < 4 * single.counts.collisions);
}

/// With 16 replicas of 3 windows, too short for a block plateau of their
/// own, the error of the mean force is the spread of the replica means
/// (the rule the GPU engine's replicas follow), recomputed here from the
/// windows independently: sd(means)/√16, to rounding.
#[test]
fn sixteen_replicas_take_the_error_from_the_spread_of_their_means() {
    let scene = common::preset(
        "paper-l60",
        &[
            "box.size=30",
            "intruders.separation=12",
            "run.window=2",
            "run.duration=6",
            "run.replicas=16",
        ],
    );
    let out = run_on(&scene, 2);
    let means: Vec<f64> = (0..16)
        .map(|r| {
            let f: Vec<f64> = out
                .recorder
                .windows
                .iter()
                .filter(|w| w.replica == r)
                .map(|w| w.force_x)
                .collect();
            assert_eq!(f.len(), 3);
            f.iter().sum::<f64>() / 3.0
        })
        .collect();
    let m = means.iter().sum::<f64>() / 16.0;
    let sd = (means.iter().map(|x| (x - m).powi(2)).sum::<f64>() / 15.0).sqrt();
    let force = out.recorder.observables().force.unwrap();
    assert!((force.mean - m).abs() < 1e-12);
    assert!(
        (force.stderr / (sd / 4.0) - 1.0).abs() < 1e-9,
        "{} against {}",
        force.stderr,
        sd / 4.0
    );
    assert!(force.plateau);
}

/// A run of three replicas stopped (as by Ctrl-C) in its third window and
/// resumed ends with the outputs of the uninterrupted run, bit for bit.
#[test]
fn stopped_run_of_replicas_resumes_bit_identically() {
    let scene = common::preset(
        "paper-l60",
        &[
            "box.size=30",
            "intruders.separation=12",
            "run.equilibration=2",
            "run.window=2",
            "run.duration=40",
            "run.replicas=3",
        ],
    );
    let (_tmp, a, b) = dirs();
    let whole = run_in(&scene, &a, false, None);
    assert!(whole.complete);
    let stopped = run_in(&scene, &b, false, Some(2));
    assert!(!stopped.complete, "the run finished before it was stopped");
    let resumed = run_in(&scene, &b, true, None);
    assert!(resumed.complete);
    assert_same(&a, &b, &["force.csv", "force_histogram.csv", "scene.toml"]);
}

fn cli_run(dir: &Path, threads: &str) {
    let status = Command::new(env!("CARGO_BIN_EXE_casimir"))
        .args(["run", "--preset", "paper-l60", "--quiet"])
        .args(["--set", "box.size=30", "--set", "intruders.separation=12"])
        .args(["--set", "run.window=2", "--set", "run.duration=10"])
        .args(["--set", "run.replicas=4", "--threads", threads])
        .arg("--out")
        .arg(dir)
        .stdout(Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
}

/// `casimir run --threads 1` and `--threads 2` write the same files, bit
/// for bit (summary.json without its wall-clock fields).
#[test]
fn run_with_one_or_two_threads_writes_the_same_files() {
    let (_tmp, a, b) = dirs();
    cli_run(&a, "1");
    cli_run(&b, "2");
    assert_same(&a, &b, &["force.csv", "force_histogram.csv", "scene.toml"]);
}
