//! Reproducibility: a seed fixes the run, and a snapshot continues it exactly.

mod common;

use casimir::observe::Tally;
use std::process::Command;

fn summary_without_wall_fields(dir: &std::path::Path) -> serde_json::Value {
    common::folders::summary(dir)
}

/// Runs the shortened paper-l60 scene with `seed` into `dir`.
fn run_paper(dir: &std::path::Path, seed: u64) {
    let status = Command::new(env!("CARGO_BIN_EXE_casimir"))
        .args([
            "run",
            "--preset",
            "paper-l60",
            "--quiet",
            "--set",
            "run.duration=100.2",
        ])
        .args([
            "--set",
            "run.equilibration=5",
            "--set",
            &format!("run.seed={seed}"),
        ])
        .arg("--out")
        .arg(dir)
        .status()
        .unwrap();
    assert!(status.success());
}

/// Same seed, same scene: summary.json identical but for wall-clock fields.
#[test]
fn same_seed_gives_bit_identical_summary() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b, c) = (
        tmp.path().join("a"),
        tmp.path().join("b"),
        tmp.path().join("c"),
    );
    run_paper(&a, 1);
    run_paper(&b, 1);
    let (sa, sb) = (
        summary_without_wall_fields(&a),
        summary_without_wall_fields(&b),
    );
    assert_eq!(sa, sb);
    assert_eq!(
        std::fs::read(a.join("force.csv")).unwrap(),
        std::fs::read(b.join("force.csv")).unwrap()
    );
    // A different seed gives a different run.
    run_paper(&c, 2);
    assert_ne!(
        summary_without_wall_fields(&c)["temperature"],
        sa["temperature"]
    );
}

/// The resolved `scene.toml` a run writes, run again, repeats the run.
#[test]
fn resolved_scene_file_repeats_the_run() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    run_paper(&a, 4);
    let status = Command::new(env!("CARGO_BIN_EXE_casimir"))
        .args(["run", "--quiet", "--out"])
        .arg(&b)
        .arg(a.join("scene.toml"))
        .status()
        .unwrap();
    assert!(status.success());
    assert_eq!(
        summary_without_wall_fields(&a),
        summary_without_wall_fields(&b)
    );
}

/// A snapshot (through JSON) restored into a fresh engine continues the
/// run bit for bit.
#[test]
fn restored_snapshot_continues_bit_identically() {
    let scene = common::preset("paper-l60", &[]);
    let mut a = common::engine(&scene);
    let mut ta = vec![Tally::start(2, 0.0)];
    a.advance(10.0, &mut ta).unwrap();
    let snap = a.snapshot();
    let json = serde_json::to_string(&snap).unwrap();
    a.advance(20.0, &mut ta).unwrap();

    let mut b = common::engine(&scene);
    b.restore(&serde_json::from_str(&json).unwrap()).unwrap();
    let mut tb = vec![Tally::start(2, 0.0)];
    b.advance(20.0, &mut tb).unwrap();
    let (sa, sb) = (a.snapshot(), b.snapshot());
    assert_eq!(sa.replicas, sb.replicas);
    assert_eq!(sa.time.to_bits(), sb.time.to_bits());
}
