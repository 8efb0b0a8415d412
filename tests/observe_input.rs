//! Bad input to the sampling keys (`run.snapshots`, `[observe]`) and to
//! `casimir render`: each exits with status 2, one line naming the key or
//! flag, and writes nothing; `--resume` refuses a changed sampling key.

use std::path::Path;
use std::process::Command;

fn casimir(args: &[&str]) -> (i32, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_casimir"))
        .args(args)
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn assert_refused(args: &[&str], key: &str, out: &Path) {
    let (code, err) = casimir(args);
    assert_eq!(code, 2, "{args:?}: exit {code}, stderr {err}");
    assert!(err.contains(key), "{args:?}: `{key}` not named in: {err}");
    assert_eq!(
        err.trim().lines().count(),
        1,
        "{args:?}: not one line: {err}"
    );
    assert!(!out.exists(), "{args:?}: output written");
}

/// paper-l60 with `--set kv` is refused naming `key`, writing nothing.
fn set(kv: &str, key: &str) {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let o = out.to_str().unwrap();
    assert_refused(
        &[
            "run",
            "--preset",
            "paper-l60",
            "--set",
            kv,
            "--out",
            o,
            "--quiet",
        ],
        key,
        &out,
    );
}

#[test]
fn bad_sampling_keys_are_refused_naming_the_key() {
    let every = "run.snapshots.every";
    for v in ["0", "-1", "nan", "inf", "1e6"] {
        set(&format!("{every}={v}"), every);
    }
    // 10020 t0 of paper-l60 in 300 windows of 34 intervals: 10200
    // snapshots at every interval of 1283 particles fit in 100 GB; a box
    // of 10⁶ grains each 1 t0 does not.
    let (code, err) = casimir(&[
        "scene",
        "--preset",
        "driven-bulk",
        "--set",
        "box.size=1700",
        "--set",
        "run.snapshots.every=1",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains(every) && err.contains("at least"), "{err}");
    set("run.snapshots.colour=3", "run.snapshots");
    // A period shorter than the run's intervals (paper-l60's windows of
    // 33.4 t0 are 34 intervals of 0.98235 t0, at whose ends samples are
    // taken) is refused with the shortest allowed value, for snapshots and
    // structure factors alike, instead of being taken as every interval.
    for key in [every, "observe.structure.every"] {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("out");
        let mut args = vec!["run", "--preset", "paper-l60", "--quiet"];
        let kv = format!("{key}=1e-9");
        args.extend(["--set", &kv, "--out", out.to_str().unwrap()]);
        if key.starts_with("observe") {
            args.extend(["--set", "observe.structure.kmax=1"]);
        }
        assert_refused(&args, key, &out);
        let (_, err) = casimir(&args);
        assert!(err.contains("at least 0.98235"), "{err}");
    }
    set("run.snapshots=3", "run.snapshots");

    for v in [
        "[0, 4]",
        "[4]",
        "[4, 4, 4]",
        "[4097, 1]",
        "[2000, 2000]",
        "[-1, 5]",
        "5",
    ] {
        set(&format!("observe.grid={v}"), "observe.grid");
    }
    set("observe.grid=[1.5, 2]", "observe.grid");
    for v in ["0", "-3", "3601", "1.5", "[4]"] {
        set(&format!("observe.wall_profile={v}"), "observe.wall_profile");
    }
    // A wall profile needs a wall, and the GPU engine does not bin its
    // contacts by angle.
    for (preset, engine) in [("elastic-disks", "event"), ("paper-l60", "gpu")] {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("out");
        let engine = format!("run.engine={engine}");
        assert_refused(
            &[
                "run",
                "--preset",
                preset,
                "--set",
                "observe.wall_profile=36",
                "--set",
                &engine,
                "--out",
                out.to_str().unwrap(),
                "--quiet",
            ],
            "observe.wall_profile",
            &out,
        );
    }
    for v in ["0", "-3", "3601", "1.5", "[4]"] {
        set(&format!("observe.plane_stress={v}"), "observe.plane_stress");
    }
    // The GPU engine does not tally momentum through planes.
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    assert_refused(
        &[
            "run",
            "--preset",
            "paper-l60",
            "--set",
            "observe.plane_stress=12",
            "--set",
            "run.engine=gpu",
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ],
        "observe.plane_stress",
        &out,
    );
    set("observe.colour=1", "observe");

    let s = "observe.structure";
    for v in ["0", "-1", "nan", "1e6"] {
        set(&format!("{s}.every={v}"), &format!("{s}.every"));
    }
    // The smallest |k| of a 60 d box is 2π/60 = 0.1047 d⁻¹.
    for v in ["0.1", "0", "nan", "inf", "30"] {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("out");
        let o = out.to_str().unwrap();
        assert_refused(
            &[
                "run",
                "--preset",
                "paper-l60",
                "--set",
                &format!("{s}.every=1"),
                "--set",
                &format!("{s}.kmax={v}"),
                "--out",
                o,
                "--quiet",
            ],
            &format!("{s}.kmax"),
            &out,
        );
    }
    // Each of the two keys is required.
    set(&format!("{s}.kmax=1"), &format!("{s}.every"));
    set(&format!("{s}.every=1"), &format!("{s}.kmax"));
}

/// The smallest accepted kmax is the box's smallest wavenumber, and the
/// largest is set by the mode count, about kmax² L²/(8π) ≤ 20000.
#[test]
fn structure_kmax_limits_are_the_box_modes() {
    let ok = |v: &str| {
        let (code, err) = casimir(&[
            "scene",
            "--preset",
            "paper-l60",
            "--set",
            "observe.structure.every=1",
            "--set",
            &format!("observe.structure.kmax={v}"),
        ]);
        (code, err)
    };
    assert_eq!(ok("0.10472").0, 0);
    assert_eq!(ok("0.1047").0, 2);
    // √(8π · 20000/3600) = 11.8 d⁻¹.
    assert_eq!(ok("11").0, 0);
    let (code, err) = ok("12.5");
    assert_eq!(code, 2);
    assert!(err.contains("11.8"), "{err}");
}

#[test]
fn resume_refuses_a_changed_sampling_key() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("a");
    let d = dir.to_str().unwrap();
    let (code, err) = casimir(&[
        "run",
        "--preset",
        "paper-l60",
        "--set",
        "run.duration=2",
        "--set",
        "run.window=1",
        "--set",
        "run.equilibration=0",
        "--set",
        "observe.grid=[10,10]",
        "--out",
        d,
        "--quiet",
    ]);
    assert_eq!(code, 0, "{err}");
    for (kv, key) in [
        ("observe.grid=[12,10]", "observe.grid"),
        ("run.snapshots.every=1", "run.snapshots"),
        ("observe.structure.every=1", "observe.structure"),
    ] {
        let before = std::fs::read(dir.join("fields.csv")).unwrap();
        let extra = if kv.starts_with("observe.structure") {
            vec!["--set", "observe.structure.kmax=1"]
        } else {
            vec![]
        };
        let mut args = vec!["run", "--resume", d, "--quiet", "--set", kv];
        args.extend(extra);
        let (code, err) = casimir(&args);
        assert_eq!(code, 2, "{kv}: {err}");
        assert!(err.contains(key), "{kv}: {err}");
        assert_eq!(std::fs::read(dir.join("fields.csv")).unwrap(), before);
    }
}

#[test]
fn bad_render_flags_are_refused_naming_the_flag() {
    let tmp = tempfile::tempdir().unwrap();
    let snap = tmp.path().join("s.extxyz");
    std::fs::write(
        &snap,
        "1\nLattice=\"10.0 0.0 0.0 0.0 10.0 0.0 0.0 0.0 1.0\" \
         Properties=species:S:1:pos:R:3:velo:R:3:radius:R:1:kind:S:1 Time=1.0 pbc=\"T T F\"\n\
         Ar 1.0 2.0 0.0 0.5 0.0 0.0 0.5 grain\n",
    )
    .unwrap();
    let s = snap.to_str().unwrap();
    let out = tmp.path().join("x.png");
    let o = out.to_str().unwrap();
    assert_refused(&["render", s, "--frame", "1", "--out", o], "--frame", &out);
    assert_refused(&["render", s, "--frame", "-2", "--out", o], "--frame", &out);
    assert_refused(&["render", s, "--vmax", "0", "--out", o], "--vmax", &out);
    assert_refused(&["render", s, "--size", "3", "--out", o], "--size", &out);
    let jpg = tmp.path().join("x.jpg");
    assert_refused(
        &["render", s, "--out", jpg.to_str().unwrap()],
        "--out",
        &jpg,
    );
    let missing = tmp.path().join("none.extxyz");
    assert_refused(
        &["render", missing.to_str().unwrap(), "--out", o],
        "none.extxyz",
        &out,
    );
    let bad = tmp.path().join("bad.extxyz");
    std::fs::write(
        &bad,
        "3\nLattice=\"1 0 0 0 1 0 0 0 1\" Properties=pos:R:3\n",
    )
    .unwrap();
    assert_refused(
        &["render", bad.to_str().unwrap(), "--out", o],
        "bad.extxyz",
        &out,
    );
    // The last frame (−1) of a one-frame file is frame 0.
    let (code, err) = casimir(&["render", s, "--frame", "-1", "--out", o]);
    assert_eq!(code, 0, "{err}");
    assert!(out.exists());
}

/// A run whose outputs would not fit the free space of its folder is
/// refused before it starts, naming the bytes it needs and those free:
/// paper-l60 with a snapshot at every interval writes about 2.2·10⁹ bytes
/// (10 200 frames of 1 283 particles, 170 bytes each), more than the 10⁹
/// that CASIMIR_MAX_DISK allows here.
#[test]
fn a_run_that_would_fill_the_disk_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_casimir"))
        .args(["run", "--preset", "paper-l60", "--quiet"])
        .args(["--set", "run.snapshots.every=0.98236"])
        .arg("--out")
        .arg(&out)
        .env("CASIMIR_MAX_DISK", "1000000000")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.starts_with("error: --out: the run would write about 2.2"),
        "{err}"
    );
    assert!(err.contains("1.000e9 bytes free"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(!out.exists(), "output written");
}

/// The disk estimate against the files of a real run: paper-l60 shortened
/// to 20 windows with a snapshot every window writes its snapshot file,
/// force.csv and checkpoint within the estimate, and the estimate is not
/// more than a few MB of summary and figures above 2.5 times what was
/// written (a bound that is not wildly loose).
#[test]
fn disk_estimate_bounds_what_a_run_writes() {
    let sets: Vec<casimir::scene::Override> = [
        "run.duration=40",
        "run.equilibration=0",
        "run.window=2",
        "run.snapshots.every=2",
    ]
    .iter()
    .map(|s| s.parse().unwrap())
    .collect();
    let scene = casimir::scene::preset("paper-l60", &sets).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let opts = casimir::simulation::RunOptions::default();
    casimir::simulation::run_in_folder(&scene, tmp.path(), &opts, std::time::Duration::ZERO, false)
        .unwrap();
    let size = |f: &str| std::fs::metadata(tmp.path().join(f)).unwrap().len() as f64;
    let written = size("snapshots.extxyz") + size("force.csv") + size("checkpoint.bin");
    let need = casimir::output::disk::needed(&scene);
    assert!(written < need, "{written} written, {need} estimated");
    assert!(need < 4.0e6 + 2.5 * written, "{need} against {written}");
}
