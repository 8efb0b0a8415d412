//! `casimir accuracy`, `merge` and `bench` as scripts use them: bad input
//! exits with status 2 and one line naming the flag or key, and writes
//! nothing; good input writes its files with the columns other tools read.

mod common;

use std::path::Path;
use std::process::{Command, Output};

fn casimir(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_casimir"))
        .args(args)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .output()
        .unwrap()
}

/// Asserts exit 2 with one line naming `key`, and nothing at `out`.
fn refused(args: &[&str], key: &str, out: &Path) {
    let o = casimir(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert!(err.contains(key), "{args:?}: `{key}` not named: {err}");
    assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
    assert!(!out.exists(), "{args:?}: {} written", out.display());
}

/// The header of the CSV file at `path`, asserted to hold every one of
/// `columns`.
fn header_with(path: &Path, columns: &[&str]) -> Vec<String> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let h: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    for c in columns {
        assert!(h.iter().any(|x| x == c), "{c} missing from {h:?}");
    }
    h
}

/// The JSON file at `path`.
fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// A small driven box with two intruders (L = 16 d, D = 3 d, 70 grains),
/// 10 windows of 1 t0 after 2 t0: a second a run on one core.
const SMALL: &[&str] = &[
    "--preset",
    "paper-l60",
    "--set",
    "box.size=16",
    "--set",
    "intruders.diameter=3",
    "--set",
    "intruders.separation=6",
    "--set",
    "run.equilibration=2",
    "--set",
    "run.window=1",
    "--set",
    "run.duration=10",
];

#[test]
fn accuracy_refuses_bad_flags_naming_them() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let o = out.to_str().unwrap();
    for (extra, key) in [
        (&["--engine", "cpu"][..], "--engine"),
        (&["--engine", "event", "--tau", "-1"][..], "--tau"),
        (&["--engine", "event", "--tau", "0.1"][..], "--tau"),
        (&["--engine", "event", "--tau", "0.1,nan"][..], "--tau"),
        (&["--engine", "event", "--dt", "0.001"][..], "--dt"),
        (
            &["--engine", "event", "--bath-mode", "white"][..],
            "--bath-mode",
        ),
        (
            &["--engine", "event", "--event-seeds", "0"][..],
            "--event-seeds",
        ),
        (&["--engine", "event", "--threads", "0"][..], "--threads"),
        (&["--tau", "0.1,0.03"][..], "--tau"),
        (
            &["--engine", "event", "--set", "run.colour=2"][..],
            "run.colour",
        ),
    ] {
        let args: Vec<&str> = ["accuracy"]
            .iter()
            .copied()
            .chain(SMALL.iter().copied())
            .chain(extra.iter().copied())
            .chain(["--out", o, "--quiet"])
            .collect();
        refused(&args, key, &out);
    }
    // A scene without a bath has no τ_bath to sweep.
    refused(
        &[
            "accuracy",
            "--engine",
            "event",
            "--preset",
            "elastic-disks",
            "--out",
            o,
            "--quiet",
        ],
        "--tau",
        &out,
    );
}

/// `casimir accuracy --engine event` writes accuracy.csv with the sweep's
/// columns (one row per τ_bath other than the reference and observable,
/// the mean force among them), accuracy.json with the knob and the
/// recommendations, and the figure.
#[test]
fn event_accuracy_writes_the_tau_sweep() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("acc");
    let mut args = vec!["accuracy", "--engine", "event"];
    args.extend(SMALL);
    args.extend([
        "--tau",
        "0.3,0.1,0.03",
        "--event-seeds",
        "2",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    let o = casimir(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let h = header_with(
        &out.join("accuracy.csv"),
        &[
            "engine",
            "bath_tau",
            "observable",
            "relative_error",
            "relative_error_stderr",
            "event_seconds_per_grain_t0",
        ],
    );
    let mut r = csv::Reader::from_path(out.join("accuracy.csv")).unwrap();
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    let col = |n: &str| h.iter().position(|x| x == n).unwrap();
    let taus: std::collections::BTreeSet<String> = rows
        .iter()
        .map(|x| x[col("bath_tau")].to_string())
        .collect();
    assert_eq!(taus.into_iter().collect::<Vec<_>>(), ["0.1", "0.3"]);
    assert!(rows.iter().all(|x| &x[col("engine")] == "event"));
    for obs in [
        "temperature",
        "force_mean",
        "force_std",
        "velocity_kurtosis",
    ] {
        assert!(rows.iter().any(|x| &x[col("observable")] == obs), "{obs}");
    }
    let v: serde_json::Value = json(&out.join("accuracy.json"));
    assert_eq!(v["knob"], "bath_tau");
    assert!(
        v["recommended"]
            .as_array()
            .unwrap()
            .iter()
            .any(|r| r["observable"] == "temperature+force_mean")
    );
    assert!(out.join("accuracy.svg").is_file());
}

/// `casimir accuracy` (the GPU's dt) writes the same columns, the GPU
/// engine's rows with their dt. Skipped without an adapter.
#[test]
fn gpu_accuracy_writes_the_dt_sweep() {
    if common::gpu::device().is_none() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("acc");
    let mut args = vec!["accuracy"];
    args.extend(SMALL);
    args.extend([
        "--set",
        "run.duration=4",
        "--set",
        "run.replicas=2",
        "--dt",
        "0.004,0.002",
        "--bath-mode",
        "poisson",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    let o = casimir(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    header_with(
        &out.join("accuracy.csv"),
        &[
            "engine",
            "bath_mode",
            "dt",
            "observable",
            "relative_error",
            "gpu_seconds_per_grain_t0",
            "event_seconds_per_grain_t0",
            "adapter",
        ],
    );
    let v: serde_json::Value = json(&out.join("accuracy.json"));
    assert_eq!(v["knob"], "dt");
    assert_eq!(v["values"], serde_json::json!([0.004, 0.002]));
}

/// `casimir merge` on a folder that is not a scan, or with a histogram
/// index the scan does not have, is bad input naming the folder or flag.
#[test]
fn merge_refuses_what_is_not_a_scan_naming_it() {
    let tmp = tempfile::tempdir().unwrap();
    let nothing = tmp.path().join("nothing");
    let o = casimir(&["merge", nothing.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("nothing"), "{err}");
    assert!(!nothing.exists());
    // A scan of one point, then a histogram of point 7.
    let scan = tmp.path().join("scan.toml");
    std::fs::write(
        &scan,
        "version = 1\npreset = \"paper-l60\"\n[set]\n\"box.size\" = 16.0\n\
         \"intruders.diameter\" = 3.0\n\"run.window\" = 1.0\n\"run.duration\" = 4.0\n\
         [vary]\n\"intruders.separation\" = [6.0]\n",
    )
    .unwrap();
    let dir = tmp.path().join("s");
    let o = casimir(&[
        "scan",
        scan.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let table = tmp.path().join("t.csv");
    refused(
        &[
            "merge",
            dir.to_str().unwrap(),
            "--histogram",
            "7",
            "--out",
            table.to_str().unwrap(),
        ],
        "--histogram",
        &table,
    );
    let o = casimir(&["merge", dir.to_str().unwrap(), "--quiet"]);
    assert!(o.status.success());
    header_with(
        &dir.join("merged.csv"),
        &[
            "intruders.separation",
            "status",
            "f_d_over_t0",
            "temperature_e0",
            "wall_seconds",
        ],
    );
}

/// `casimir bench`: bad flags exit 2 naming them; the replica benchmark
/// prints both wall times and their ratio, and the event benchmark its
/// collisions per second.
#[test]
fn bench_refuses_bad_flags_and_prints_its_measures() {
    let none = Path::new("/nonexistent-casimir-out");
    for (args, key) in [
        (&["bench", "--engine", "cpu"][..], "--engine"),
        (&["bench", "--replicas", "0"][..], "--replicas"),
        (
            &["bench", "--replicas", "2", "--duration", "-1"][..],
            "--duration",
        ),
        (
            &["bench", "--replicas", "2", "--set", "run.engine=gpu"][..],
            "--replicas",
        ),
        (
            &["bench", "--set", "grains.density=2"][..],
            "grains.density",
        ),
    ] {
        refused(args, key, none);
    }
    let o = casimir(&["bench", "--replicas", "2", "--duration", "2"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        text.contains("1 replica on 1 thread") && text.contains("wall-time ratio"),
        "{text}"
    );
    let o = casimir(&["bench", "--collisions", "20000"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success());
    assert!(
        text.contains("collisions/s") && text.contains("elastic-disks"),
        "{text}"
    );
}
