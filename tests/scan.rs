//! Scans: the points of a scan file run as shards, reruns and extensions
//! give exactly the merged table of the scan run once, unsharded (the
//! independent reference; runs are deterministic for a seed, so the
//! comparison is exact, wall-clock columns aside); bad scan files are bad
//! input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// A small, fast scan: two intruders (D = 4 d) in a 24 d box (202 grains),
/// three separations × two seeds, 10 windows of 2 t0 each (about 0.05 s a
/// point).
const SCAN: &str = r#"version = 1
preset = "paper-l60"
[set]
"box.size" = 24.0
"intruders.diameter" = 4.0
"run.equilibration" = 2.0
"run.window" = 2.0
"run.duration" = 20.0
[vary]
"intruders.separation" = [6.0, 9.0, 12.0]
"run.seed" = [1, 2]
"#;

fn casimir(args: &[&str], env: &[(&str, &str)]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_casimir"))
        .args(args)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .envs(env.iter().copied())
        .output()
        .unwrap()
}

fn ok(args: &[&str]) -> String {
    let o = casimir(args, &[]);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn p(x: &Path) -> &str {
    x.to_str().unwrap()
}

/// The merged table without the wall-clock column.
fn merged(dir: &Path) -> Vec<Vec<String>> {
    ok(&["merge", "--quiet", p(dir)]);
    let mut r = csv::Reader::from_path(dir.join("merged.csv")).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let wall = header.iter().position(|h| h == "wall_seconds").unwrap();
    let mut rows = vec![header];
    for rec in r.records() {
        rows.push(
            rec.unwrap()
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != wall)
                .map(|(_, s)| s.to_string())
                .collect(),
        );
    }
    rows
}

fn setup() -> (tempfile::TempDir, PathBuf) {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("scan.toml");
    std::fs::write(&file, SCAN).unwrap();
    (tmp, file)
}

/// Three shards, run one after the other into one folder, give the
/// unsharded scan's merged table; after two of them the merge lists the
/// third shard's points as not started instead of dropping them.
#[test]
fn sharded_scan_merges_to_the_unsharded_scan() {
    let (tmp, file) = setup();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    ok(&["scan", p(&file), "--out", p(&a), "--quiet"]);
    let whole = merged(&a);
    assert_eq!(whole.len(), 7, "header and six points");
    assert!(whole[1..].iter().all(|r| r[4] == "done"), "{whole:?}");
    for i in 0..2 {
        let shard = format!("{i}/3");
        ok(&[
            "scan",
            p(&file),
            "--out",
            p(&b),
            "--shard",
            &shard,
            "--quiet",
        ]);
    }
    let text = ok(&["merge", p(&b)]);
    assert!(
        text.contains("2 of 6 points unfinished") && text.contains("002-") && text.contains("005-"),
        "{text}"
    );
    let partial = merged(&b);
    assert_eq!(partial.len(), 7, "unfinished points dropped");
    assert_eq!(partial[3][4], "not started");
    ok(&[
        "scan",
        p(&file),
        "--out",
        p(&b),
        "--shard",
        "2/3",
        "--quiet",
    ]);
    assert_eq!(merged(&b), whole);
    // The separations, forces and theory are there, with units in the names.
    let h = &whole[0];
    for col in [
        "intruders.separation",
        "run.seed",
        "f_d_over_t0",
        "f_d_over_t0_stderr",
        "theory_f_d_over_t0_full",
        "sigma_f_e0_per_d",
        "temperature_e0",
        "drift_energy_e0",
        "collision_frequency_per_t0",
        "pressure_e0_per_d2",
        "windows",
    ] {
        assert!(h.iter().any(|x| x == col), "no column {col}: {h:?}");
    }
    assert!(a.join("force_vs_separation.svg").exists());
    assert!(a.join("force_histogram_point-0.svg").exists());
}

/// Under Slurm the job array's variables pick the shard (task 4 of an
/// array 3–5 is shard 1 of 3), and --shard overrides them.
#[test]
fn slurm_array_variables_pick_the_shard() {
    let (_tmp, file) = setup();
    let env = [
        ("SLURM_ARRAY_TASK_ID", "4"),
        ("SLURM_ARRAY_TASK_COUNT", "3"),
        ("SLURM_ARRAY_TASK_MIN", "3"),
    ];
    let list = |extra: &[&str]| {
        let mut args = vec!["scan", p(&file), "--list"];
        args.extend_from_slice(extra);
        let o = Command::new(env!("CARGO_BIN_EXE_casimir"))
            .args(&args)
            .envs(env)
            .output()
            .unwrap();
        assert!(o.status.success());
        String::from_utf8_lossy(&o.stdout)
            .lines()
            .map(|l| l.split_whitespace().next().unwrap().to_string())
            .collect::<Vec<_>>()
    };
    assert_eq!(list(&[]), ["1", "4"]);
    assert_eq!(list(&["--shard", "0/2"]), ["0", "2", "4"]);
}

/// Rerunning a finished scan runs nothing; rerunning it with a longer
/// run.duration extends every point, to the table of the longer scan run
/// directly.
#[test]
fn rerun_skips_finished_points_and_extends_longer_ones() {
    let (tmp, file) = setup();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    ok(&["scan", p(&file), "--out", p(&b), "--quiet"]);
    let stamp =
        std::fs::metadata(b.join("points/000-intruders.separation=6-run.seed=1/summary.json"))
            .unwrap()
            .modified()
            .unwrap();
    let o = casimir(&["scan", p(&file), "--out", p(&b)], &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("6 already finished, 0 finished now"), "{err}");
    let again =
        std::fs::metadata(b.join("points/000-intruders.separation=6-run.seed=1/summary.json"))
            .unwrap()
            .modified()
            .unwrap();
    assert_eq!(stamp, again);
    let longer = ["--set", "run.duration=30"];
    let mut args = vec!["scan", p(&file), "--quiet", "--out"];
    ok(&[&args[..], &[p(&a)], &longer[..]].concat());
    args.push(p(&b));
    ok(&[&args[..], &longer[..]].concat());
    assert_eq!(merged(&b), merged(&a));
}

/// A scan stopped by Ctrl-C in the middle of a point and run again gives
/// the table of the scan run in one go. The points here are ten times
/// longer (200 t0, about 0.3 s each), so the signal lands inside one.
#[cfg(unix)]
#[test]
fn interrupted_scan_resumes_to_the_uninterrupted_table() {
    let (tmp, file) = setup();
    let text = SCAN.replace("\"run.duration\" = 20.0", "\"run.duration\" = 200.0");
    std::fs::write(&file, text).unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    let base = [
        "scan",
        p(&file),
        "--quiet",
        "--checkpoint-every",
        "0",
        "--out",
    ];
    ok(&[&base[..], &[p(&a)]].concat());
    let mut child = Command::new(env!("CARGO_BIN_EXE_casimir"))
        .args(base)
        .arg(&b)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    let first = b.join("points/000-intruders.separation=6-run.seed=1/done");
    while !first.exists() {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no point finished"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    std::thread::sleep(Duration::from_millis(100));
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    assert!(child.wait().unwrap().success());
    let partial = merged(&b);
    let unfinished = partial[1..].iter().filter(|r| r[4] != "done").count();
    eprintln!("stopped with {unfinished} points unfinished");
    assert!(unfinished > 0, "the signal came after the scan's end");
    ok(&[&base[..], &[p(&b)]].concat());
    assert_eq!(merged(&b), merged(&a));
}

/// A scan run two points at a time (`--jobs 2`) gives the merged table of
/// the scan run a point at a time, wall-clock columns aside; so does a scan
/// of points with two replicas each, run on two threads either as two
/// points at a time or as one point's two replicas at a time.
#[test]
fn scan_with_two_jobs_merges_to_the_table_of_one_job() {
    let (tmp, file) = setup();
    let run = |dir: &Path, jobs: &str| {
        ok(&[
            "scan",
            p(&file),
            "--out",
            p(dir),
            "--quiet",
            "--threads",
            "2",
            "--jobs",
            jobs,
        ])
    };
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    run(&a, "1");
    run(&b, "2");
    assert_eq!(merged(&b), merged(&a));
    std::fs::write(
        &file,
        SCAN.replace("[vary]", "\"run.replicas\" = 2\n[vary]"),
    )
    .unwrap();
    let (c, d) = (tmp.path().join("c"), tmp.path().join("d"));
    run(&c, "1");
    run(&d, "2");
    let (one, two) = (merged(&c), merged(&d));
    assert_eq!(two, one);
    assert_ne!(one, merged(&a), "the replicas changed nothing");
}

/// A scan whose points were run by 0.1 still merges, to the same table:
/// their summaries lack the fields added since (shear relaxation time,
/// velocity shape, resumptions, this process's events) and their resolved
/// scenes name `gpu.steps_per_command_buffer` by its old name.
#[test]
fn a_scan_run_by_0_1_merges_to_the_same_table() {
    let (tmp, file) = setup();
    let dir = tmp.path().join("s");
    ok(&["scan", p(&file), "--out", p(&dir), "--quiet"]);
    let now = merged(&dir);
    let added = [
        "shear_relaxation_time",
        "velocity_kurtosis",
        "a2",
        "a2_local",
        "resumed_at",
        "events_this_process",
    ];
    for point in std::fs::read_dir(dir.join("points")).unwrap() {
        let point = point.unwrap().path();
        let path = point.join("summary.json");
        let mut v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        for key in added {
            v.as_object_mut().unwrap().remove(key);
        }
        std::fs::write(&path, serde_json::to_string_pretty(&v).unwrap()).unwrap();
        let scene = point.join("scene.toml");
        let text = std::fs::read_to_string(&scene).unwrap();
        assert!(text.contains("steps_per_command_buffer"), "{text}");
        std::fs::write(
            &scene,
            text.replace("steps_per_command_buffer", "steps_per_submit"),
        )
        .unwrap();
    }
    assert_eq!(merged(&dir), now);
}

/// A point of one window has no error for its force (summary.json writes
/// the NaN as null): it merges, with an empty error cell, rather than
/// failing the merge of the whole scan.
#[test]
fn a_point_of_one_window_merges_with_no_error() {
    let (tmp, file) = setup();
    let one = SCAN.replace("\"run.duration\" = 20.0", "\"run.duration\" = 2.0");
    std::fs::write(&file, one).unwrap();
    let dir = tmp.path().join("s");
    ok(&["scan", p(&file), "--out", p(&dir), "--quiet"]);
    let rows = merged(&dir);
    let col = |name: &str| rows[0].iter().position(|h| h == name).unwrap();
    let (f, e, w) = (
        col("f_d_over_t0"),
        col("f_d_over_t0_stderr"),
        col("windows"),
    );
    for row in &rows[1..] {
        assert_eq!(row[w], "1", "{row:?}");
        assert!(row[f].parse::<f64>().unwrap().is_finite(), "{row:?}");
        assert!(row[e].is_empty() || row[e] == "NaN", "{row:?}");
    }
}

/// Bad scan files and flags: exit status 2, one line naming the key, and
/// no scan folder.
#[test]
fn bad_scan_files_exit_2_naming_the_key_and_write_nothing() {
    let cases: &[(&str, &str)] = &[
        ("version = 1\npreset = \"paper-l60\"\nfoo = 1\n", "foo"),
        ("preset = \"paper-l60\"\n", "version"),
        ("version = 3\npreset = \"paper-l60\"\n", "version"),
        ("version = 1\n", "preset"),
        ("version = 1\npreset = \"paper-l99\"\n", "preset"),
        ("version = 1\nscene = \"missing.toml\"\n", "scene"),
        (
            "version = 1\npreset = \"paper-l60\"\n[vary]\n\"run.seed\" = 1\n",
            "vary.run.seed",
        ),
        (
            "version = 1\npreset = \"paper-l60\"\n[vary]\n\"run.seed\" = []\n",
            "vary.run.seed",
        ),
        (
            "version = 1\npreset = \"paper-l60\"\n[set]\n\"run.seed\" = 1\n[vary]\n\"run.seed\" = [2]\n",
            "vary.run.seed",
        ),
        (
            "version = 1\npreset = \"paper-l60\"\n[vary]\n\"intruders.separation\" = [20.0, 70.0]\n",
            "intruders.separation",
        ),
        (
            "version = 1\npreset = \"paper-l60\"\n[vary]\n\"grains.dnsity\" = [0.3]\n",
            "grains.dnsity",
        ),
        (
            "version = 1\npreset = \"paper-l60\"\n[set]\n\"collisions.restitution\" = 1.5\n",
            "collisions.restitution",
        ),
        ("version = 1\npreset = [\n", "scan.toml"),
    ];
    for (text, key) in cases {
        let (tmp, file) = setup();
        std::fs::write(&file, text).unwrap();
        let out = tmp.path().join("out");
        let o = casimir(&["scan", p(&file), "--out", p(&out)], &[]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{text}: {err}");
        assert!(err.contains(key), "{text}: `{key}` not named: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{text}: {err}");
        assert!(!out.exists(), "{text}: wrote {}", out.display());
    }
    let (tmp, file) = setup();
    let out = tmp.path().join("out");
    for (args, key) in [
        (vec!["--shard", "3/3"], "--shard"),
        (vec!["--set", "run.seed=4"], "--set"),
    ] {
        let mut a = vec!["scan", p(&file), "--out", p(&out)];
        a.extend(args);
        let o = casimir(&a, &[]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{a:?}: {err}");
        assert!(err.contains(key), "{err}");
        assert!(!out.exists());
    }
    let o = casimir(&["scan", "--builtin", "nope", "--out", p(&out)], &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--builtin"));
    // A folder of another scan is refused, naming --out.
    ok(&[
        "scan",
        p(&file),
        "--out",
        p(&out),
        "--quiet",
        "--set",
        "run.duration=2",
    ]);
    std::fs::write(&file, SCAN.replace("[1, 2]", "[1, 3]")).unwrap();
    let o = casimir(&["scan", p(&file), "--out", p(&out)], &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--out"));
}

/// The built-in scans list their points: paper-force 44 + 43 separations
/// (L = 60 and 80, R from D + 0.5 to L/2), size-scan 11 boxes,
/// density-scan 12 densities.
#[test]
fn builtin_scans_list_their_points() {
    for (name, n, last) in [
        ("paper-force", 87, "086-box.size=80-intruders.separation=40"),
        ("size-scan", 11, "010-box.size=640"),
        ("density-scan", 12, "011-grains.density=0.85"),
    ] {
        let text = ok(&["scan", "--builtin", name, "--list"]);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), n, "{name}");
        assert!(lines[n - 1].contains(last), "{}", lines[n - 1]);
    }
}
