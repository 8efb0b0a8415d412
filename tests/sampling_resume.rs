//! The configuration samplers and runs that survive anything: a run with
//! snapshots, field maps and structure factors, stopped (Ctrl-C) or killed
//! (SIGKILL) and resumed, or finished and extended, ends with the outputs
//! of the same run made in one go, bit for bit (`snapshots.extxyz`,
//! `fields.csv`, `structure.csv`, `summary.json` without its wall-clock
//! fields, `force.csv`). Sampling reads configurations without disturbing
//! the trajectory, and a scene without sampling keys reads none.

mod common;

use casimir::engine::{Engine, EventCounts, Snapshot};
use casimir::observe::Tally;
use casimir::physics::Vec2;
use casimir::simulation::{self, CHECKPOINT_FILE, Checkpoint, RunOptions};
use common::folders::{assert_same, csv_rows, dirs, run_in, summary};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The sampling keys of these tests: a snapshot every 4 t0, 12 × 12 field
/// cells, structure factors every 1 t0 up to k = 1 d⁻¹, and a wall stress
/// profile of 36 bins and a plane stress of 10 (both tallied, not sampled,
/// but kept in the same checkpoint).
const SAMPLING: [&str; 6] = [
    "run.snapshots.every=4",
    "observe.grid=[12,12]",
    "observe.structure.every=1",
    "observe.structure.kmax=1",
    "observe.wall_profile=36",
    "observe.plane_stress=10",
];

fn with_sampling(sets: &[&str]) -> Vec<String> {
    sets.iter()
        .copied()
        .chain(SAMPLING)
        .map(String::from)
        .collect()
}

/// Asserts that two run folders hold the same results, bit for bit (the
/// wall profile and the plane stress where the runs have them).
fn assert_same_outputs(a: &Path, b: &Path) {
    let mut files = vec![
        "force.csv",
        "scene.toml",
        "snapshots.extxyz",
        "fields.csv",
        "structure.csv",
    ];
    if a.join("wall_profile.csv").exists() {
        files.push("wall_profile.csv");
    }
    if a.join("plane_stress.csv").exists() {
        files.extend(["plane_stress.csv", "plane_force.csv"]);
    }
    assert_same(a, b, &files);
}

fn preset(sets: &[String]) -> casimir::scene::Scene {
    let s: Vec<&str> = sets.iter().map(String::as_str).collect();
    common::preset("paper-l60", &s)
}

/// paper-l60 with 5 t0 of equilibration and 12 windows of 4 t0 (about
/// 0.5 s on one core), stopped in its third window and resumed: every
/// output equals the uninterrupted run's. Snapshots written after the
/// checkpoint the run resumes from are cut off and written again.
#[test]
fn stopped_and_resumed_run_samples_as_the_uninterrupted_one() {
    let scene = preset(&with_sampling(&[
        "run.equilibration=5",
        "run.window=4",
        "run.duration=48",
    ]));
    let (_tmp, a, b) = dirs();
    let whole = run_in(&scene, &a, false, None);
    assert_eq!(whole.samplers.snapshot_frames, 12);
    let stopped = run_in(&scene, &b, false, Some(2));
    assert!(!stopped.complete, "the run finished before it was stopped");
    let ck = Checkpoint::read(&b.join(CHECKPOINT_FILE)).unwrap().unwrap();
    eprintln!(
        "stopped with {} frames, checkpoint at {} frames",
        stopped.samplers.snapshot_frames, ck.samplers.snapshot_frames
    );
    assert!(ck.samplers.snapshot_frames <= stopped.samplers.snapshot_frames);
    let resumed = run_in(&scene, &b, true, None);
    assert!(resumed.complete);
    assert_same_outputs(&a, &b);
}

/// The binary, killed with SIGKILL in the middle of a window of 20 t0
/// (checkpoints at window ends), once it has written snapshots (every
/// 2 t0) past its checkpoint, then `casimir run --resume`: the outputs of
/// the uninterrupted run (the frames after the checkpoint cut off and
/// written again; `snapshot_file_is_cut_back_to_the_checkpoint` checks the
/// cut itself).
#[cfg(unix)]
#[test]
fn killed_run_resumes_with_the_same_samples() {
    let (_tmp, a, b) = dirs();
    let args = |dir: &Path| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_casimir"));
        c.args(["run", "--preset", "paper-l60", "--quiet"])
            .args(["--set", "run.equilibration=5", "--set", "run.window=20"])
            .args(["--set", "run.duration=200", "--checkpoint-every", "0"])
            .args([
                "--set",
                "run.snapshots.every=2",
                "--set",
                "observe.grid=[6,6]",
            ])
            .args([
                "--set",
                "observe.structure.every=2",
                "--set",
                "observe.structure.kmax=0.8",
                "--set",
                "observe.wall_profile=24",
                "--set",
                "observe.plane_stress=12",
            ])
            .arg("--out")
            .arg(dir)
            .stdout(Stdio::null());
        c
    };
    assert!(args(&a).status().unwrap().success());
    let mut child = args(&b).spawn().unwrap();
    let start = Instant::now();
    let past_checkpoint = || {
        let Ok(Some(ck)) = Checkpoint::read(&b.join(CHECKPOINT_FILE)) else {
            return false;
        };
        let len = std::fs::metadata(b.join("snapshots.extxyz")).map_or(0, |m| m.len());
        csv_rows(&b) >= 2 && len > ck.samplers.snapshot_bytes
    };
    while !past_checkpoint() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before it was killed"
        );
        assert!(start.elapsed() < Duration::from_secs(60), "no checkpoint");
        std::thread::sleep(Duration::from_millis(1));
    }
    child.kill().unwrap();
    assert!(!child.wait().unwrap().success());
    let ck = Checkpoint::read(&b.join(CHECKPOINT_FILE)).unwrap().unwrap();
    let len = std::fs::metadata(b.join("snapshots.extxyz")).unwrap().len();
    eprintln!(
        "killed with {len} bytes of snapshots, the checkpoint counts {}",
        ck.samplers.snapshot_bytes
    );
    assert!(len >= ck.samplers.snapshot_bytes);
    let status = Command::new(env!("CARGO_BIN_EXE_casimir"))
        .args(["run", "--quiet", "--resume"])
        .arg(&b)
        .stdout(Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    assert_same_outputs(&a, &b);
}

/// A finished run with samplers, extended by run.duration, equals the
/// longer run made in one go (windows of 2 t0; 21 t0, then 40 t0).
#[test]
fn extended_run_samples_as_the_longer_run() {
    let scene = |d: &str| preset(&with_sampling(&["run.equilibration=3", "run.window=2", d]));
    let (_tmp, a, b) = dirs();
    run_in(&scene("run.duration=40"), &a, false, None);
    run_in(&scene("run.duration=21"), &b, false, None);
    let longer = casimir::cli::run::resumed_scene(&b, &["run.duration=40".into()]).unwrap();
    run_in(&longer, &b, true, None);
    assert_same_outputs(&a, &b);
}

/// The GPU engine (two replicas, L = 20 with intruders, five windows of
/// 0.5 t0): stopped after two windows and resumed, the same samples.
/// Skipped without an adapter.
#[test]
fn resumed_gpu_run_samples_as_the_uninterrupted_one() {
    if common::gpu::device().is_none() {
        return;
    }
    let scene = preset(&[
        "box.size=20".into(),
        "intruders.diameter=4".into(),
        "intruders.separation=8".into(),
        "run.engine=gpu".into(),
        "run.replicas=2".into(),
        "run.equilibration=0.5".into(),
        "run.window=0.5".into(),
        "run.duration=2.5".into(),
        "run.snapshots.every=0.5".into(),
        "observe.grid=[5,5]".into(),
        "observe.structure.every=0.5".into(),
        "observe.structure.kmax=1.5".into(),
    ]);
    let (_tmp, a, b) = dirs();
    run_in(&scene, &a, false, None);
    let stopped = run_in(&scene, &b, false, Some(4));
    assert!(!stopped.complete, "finished before the stop");
    run_in(&scene, &b, true, None);
    assert_same_outputs(&a, &b);
}

/// An engine that counts the configurations read from it: velocity and
/// position reads.
struct Counting {
    inner: Box<dyn Engine>,
    reads: [usize; 2],
}

impl Engine for Counting {
    fn name(&self) -> &'static str {
        self.inner.name()
    }
    fn time(&self) -> f64 {
        self.inner.time()
    }
    fn advance(&mut self, until: f64, tallies: &mut [Tally]) -> casimir::error::Result<()> {
        self.inner.advance(until, tallies)
    }
    fn kinetic_energy(&self) -> Vec<f64> {
        self.inner.kinetic_energy()
    }
    fn velocities(&mut self) -> Vec<Vec<Vec2>> {
        self.reads[0] += 1;
        self.inner.velocities()
    }
    fn positions(&mut self) -> Vec<Vec<Vec2>> {
        self.reads[1] += 1;
        self.inner.positions()
    }
    fn counts(&self) -> EventCounts {
        self.inner.counts()
    }
    fn snapshot(&mut self) -> Snapshot {
        self.inner.snapshot()
    }
    fn restore(&mut self, s: &Snapshot) -> casimir::error::Result<()> {
        self.inner.restore(s)
    }
}

/// Without sampling keys and with `observe.velocity_shape = false` nothing
/// is read from the engine, no sampled file is written and summary.json
/// has neither `sampled` nor the velocity shape; with the default velocity
/// shape, the velocities are read once per measured interval (30 of 1 t0)
/// and the positions never; with sampling keys, the run's windows and
/// observables are those of the run without (reading a configuration does
/// not disturb the trajectory), bit for bit.
#[test]
fn sampling_costs_nothing_when_absent_and_disturbs_nothing() {
    let base = ["run.equilibration=2", "run.window=3", "run.duration=30"];
    let bare = [&base[..], &["observe.velocity_shape=false"]].concat();
    let plain = preset(&bare.iter().map(|s| s.to_string()).collect::<Vec<_>>());
    let shaped = preset(&base.map(String::from));
    let sampled = preset(&with_sampling(&base));
    let run = |scene: &casimir::scene::Scene| {
        let mut e = Counting {
            inner: common::engine(scene),
            reads: [0, 0],
        };
        let out = simulation::run(scene, &mut e, &RunOptions::default()).unwrap();
        (out, e.reads)
    };
    let (p, reads_plain) = run(&plain);
    let (v, reads_shaped) = run(&shaped);
    let (s, reads_sampled) = run(&sampled);
    assert_eq!(
        reads_plain,
        [0, 0],
        "a run without sampling keys or velocity shape read configurations"
    );
    assert_eq!(
        reads_shaped,
        [30, 0],
        "the velocity shape reads once an interval"
    );
    assert!(reads_sampled[1] > 0);
    assert!(!p.samplers.active());
    for other in [&v, &s] {
        // The same windows, but for the wall profile's and the plane
        // stress's bins that only the sampled run tallies.
        let mut windows = other.recorder.windows.clone();
        windows.iter_mut().for_each(|w| {
            w.wall_stress.clear();
            w.plane_stress.clear();
        });
        assert_eq!(p.recorder.windows, windows);
        assert_eq!(p.counts, other.counts);
    }
    assert!(s.recorder.windows.iter().all(|w| w.wall_stress.len() == 72));
    assert!(
        s.recorder
            .windows
            .iter()
            .all(|w| w.plane_stress.len() == 40)
    );
    assert_eq!(v.recorder.observables(), s.recorder.observables());
    assert!(p.recorder.observables().velocity_kurtosis.is_none());

    let tmp = tempfile::tempdir().unwrap();
    run_in(&plain, tmp.path(), false, None);
    for f in casimir::output::SAMPLED_OUTPUTS {
        assert!(
            !tmp.path().join(f).exists(),
            "{f} written without sampling keys"
        );
    }
    let written = summary(tmp.path());
    assert!(written.get("sampled").is_none());
    assert!(written["velocity_kurtosis"].is_null() && written["a2"].is_null());
    let toml = std::fs::read_to_string(tmp.path().join("scene.toml")).unwrap();
    assert!(
        !toml.contains("snapshots") && !toml.contains("grid") && !toml.contains("structure"),
        "{toml}"
    );
}

/// The snapshot file of a resumed run is cut back to the length its
/// checkpoint counts, and continues from there; a file shorter than that
/// is refused naming it.
#[test]
fn snapshot_file_is_cut_back_to_the_checkpoint() {
    use casimir::output::extxyz::SnapshotFile;
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("snapshots.extxyz");
    std::fs::write(&p, "frame one\nframe two, after the checkpoint\n").unwrap();
    let mut f = SnapshotFile::open(&p, 10).unwrap();
    assert_eq!(f.append("frame two again\n").unwrap(), 26);
    drop(f);
    assert_eq!(
        std::fs::read_to_string(&p).unwrap(),
        "frame one\nframe two again\n"
    );
    let e = SnapshotFile::open(&p, 1000).unwrap_err();
    assert!(e.to_string().contains("snapshots.extxyz"), "{e}");
    // A fresh run (nothing kept) starts the file empty.
    SnapshotFile::open(&p, 0).unwrap();
    assert_eq!(std::fs::metadata(&p).unwrap().len(), 0);
}
