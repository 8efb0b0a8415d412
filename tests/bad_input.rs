//! Bad input: every wrong file, key, type or value exits with status 2, a
//! one-line message naming the key, and no output folder.

use std::process::Command;

fn casimir(args: &[&str], out: &std::path::Path, env: &[(&str, &str)]) -> (i32, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_casimir"))
        .args(args)
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .envs(env.iter().copied())
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn assert_rejected(args: &[&str], key: &str) {
    assert_rejected_with(args, key, &[]);
}

/// As [`assert_rejected`], with environment variables set for the run.
fn assert_rejected_with(args: &[&str], key: &str, env: &[(&str, &str)]) {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let (code, err) = casimir(args, &out, env);
    assert_eq!(code, 2, "{args:?}: exit {code}, stderr {err}");
    assert!(err.contains(key), "{args:?}: `{key}` not named in: {err}");
    assert_eq!(
        err.trim().lines().count(),
        1,
        "{args:?}: not one line: {err}"
    );
    assert!(!out.exists(), "{args:?}: output written");
}

fn set(kv: &str, key: &str) {
    assert_rejected(&["run", "--preset", "paper-l60", "--set", kv], key);
}

#[test]
fn bad_values_are_rejected_naming_the_key() {
    set("grains.density=-0.1", "grains.density");
    set("grains.density=1.2", "grains.density");
    set("collisions.restitution=0", "collisions.restitution");
    set("collisions.restitution=1.01", "collisions.restitution");
    set("bath.tau=0", "bath.tau");
    set("bath.tau=-1", "bath.tau");
    set("bath.gamma=0", "bath.gamma");
    set("intruders.separation=6", "intruders.separation");
    set("intruders.diameter=0", "intruders.diameter");
    set("intruders.diameter=59.5", "intruders.diameter");
    set("run.window=1e6", "run.window");
    set("run.window=0", "run.window");
    set("run.duration=-5", "run.duration");
    set("run.engine=quantum", "run.engine");
    set("box.size=0", "box.size");
    set("version=2", "version");
}

#[test]
fn unknown_keys_and_wrong_types_are_rejected_naming_the_key() {
    set("grains.colour=3", "grains.colour");
    set("grains.density=dense", "grains.density");
    set("run.seed=-1", "run.seed");
    set("bath=3", "bath");
}

#[test]
fn bad_files_and_presets_are_rejected() {
    assert_rejected(&["run", "--preset", "paper-l61"], "--preset");
    assert_rejected(
        &["run", "/nonexistent/scene.toml"],
        "/nonexistent/scene.toml",
    );
    let tmp = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &str| {
        let p = tmp.path().join(name);
        std::fs::write(&p, text).unwrap();
        p.display().to_string()
    };
    let syntax = write("syntax.toml", "version = 1\n[box\n");
    assert_rejected(&["run", &syntax], "syntax.toml");
    let outside = write(
        "outside.toml",
        "version = 1\n[box]\nsize = 30.0\n[grains]\ndensity = 0.3\n[collisions]\nrestitution = 0.9\n\
         [intruders]\nlist = [{ x = 40.0, y = 5.0, diameter = 4.0 }]\n[run]\nduration = 10.0\n",
    );
    assert_rejected(&["run", &outside], "intruders.list[0].x");
    let overlapping = write(
        "overlap.toml",
        "version = 1\n[box]\nsize = 30.0\n[grains]\ndensity = 0.3\n[collisions]\nrestitution = 0.9\n\
         [intruders]\nlist = [{ x = 10.0, y = 5.0, diameter = 4.0 }, { x = 13.0, y = 5.0, diameter = 4.0 }]\n\
         [run]\nduration = 10.0\n",
    );
    assert_rejected(&["run", &overlapping], "intruders.list");
    let unversioned = write("nov.toml", "[box]\nsize = 30.0\n");
    assert_rejected(&["run", &unversioned], "version");
}

/// `nan`, `inf` and `-inf` (TOML literals, in a file or with `--set`) for
/// every numeric key of the schema.
#[test]
fn non_finite_numbers_are_rejected_naming_the_key() {
    let keys = [
        "box.size",
        "box.lx",
        "box.ly",
        "grains.density",
        "grains.count",
        "collisions.restitution",
        "collisions.collapse_speed",
        "bath.gamma",
        "bath.tau",
        "intruders.diameter",
        "intruders.separation",
        "initial.temperature",
        "run.duration",
        "run.equilibration",
        "run.window",
        "run.seed",
        "run.replicas",
        "gpu.dt",
        "gpu.steps_per_command_buffer",
    ];
    for key in keys {
        for v in ["nan", "inf", "-inf"] {
            set(&format!("{key}={v}"), key);
        }
    }
    for (k, entry) in [
        (".x", "{ x = nan, y = 10.0, diameter = 2.0 }"),
        (".y", "{ x = 10.0, y = inf, diameter = 2.0 }"),
        (".diameter", "{ x = 10.0, y = 10.0, diameter = -inf }"),
    ] {
        assert_rejected(
            &[
                "run",
                "--preset",
                "driven-bulk",
                "--set",
                &format!("intruders.list=[{entry}]"),
            ],
            &format!("intruders.list[0]{k}"),
        );
    }
    // The same literals written in a scene file.
    let tmp = tempfile::tempdir().unwrap();
    for (key, line) in [
        ("box.size", "[box]\nsize = inf"),
        (
            "grains.density",
            "[box]\nsize = 30.0\n[grains]\ndensity = nan",
        ),
        (
            "run.duration",
            "[box]\nsize = 30.0\n[grains]\ndensity = 0.3\n[run]\nduration = -inf",
        ),
    ] {
        let p = tmp.path().join("nan.toml");
        let text = format!(
            "version = 1\n{line}\n{}",
            if key == "run.duration" {
                "[collisions]\nrestitution = 0.9\n"
            } else {
                "[collisions]\nrestitution = 0.9\n[run]\nduration = 10.0\n"
            }
        );
        std::fs::write(&p, text).unwrap();
        assert_rejected(&["run", &p.display().to_string()], key);
    }
}

/// Scenes too large for the engines' 32-bit indices or for the machine's
/// memory are refused before anything large is allocated (they used to
/// abort in the allocator, exit status 134).
#[test]
fn scenes_too_large_are_rejected_naming_the_key() {
    let big = |sets: &[&str], key: &str, env: &[(&str, &str)]| {
        let mut args = vec!["run", "--preset", "elastic-disks"];
        for s in sets {
            args.extend(["--set", s]);
        }
        assert_rejected_with(&args, key, env);
    };
    // 3.7·10¹³ grains: more than 32-bit grain indices allow.
    big(&["box.size=1e7"], "box.size", &[]);
    set("box.size=1e7", "box.size");
    big(
        &["box.size=1e6", "grains.count=5000000000"],
        "grains.count",
        &[],
    );
    // 10¹⁰ cells of 1 d: more than 32-bit cell indices allow.
    big(&["box.size=1e5"], "box.size", &[]);
    big(&["box.size=1e5", "grains.count=1000"], "box.size", &[]);
    // 1.3·10⁹ grains, about 330 GB: more than MemAvailable (capped at
    // 100 GB so that a larger machine does not start it).
    big(
        &["box.size=6e4"],
        "box.size",
        &[("CASIMIR_MAX_MEMORY", "100000000000")],
    );
    // The same with the memory capped (CASIMIR_MAX_MEMORY, bytes): what
    // a scene may use is the lower of that and MemAvailable.
    let cap = [("CASIMIR_MAX_MEMORY", "100000000")];
    big(&["box.size=1000"], "box.size", &cap);
    big(
        &["box.size=1000", "grains.count=300000"],
        "grains.count",
        &cap,
    );
    let cap = [("CASIMIR_MAX_MEMORY", "1000000000")];
    let gpu = ["run.engine=gpu", "gpu.dt=0.001"];
    let replicas = |n: &str, env: &[(&str, &str)]| {
        let r = format!("run.replicas={n}");
        let mut args = vec!["run", "--preset", "paper-l60"];
        for s in gpu.iter().copied().chain([r.as_str()]) {
            args.extend(["--set", s]);
        }
        assert_rejected_with(&args, "run.replicas", env);
    };
    replicas("60000", &cap);
    replicas("4000000000", &[]);
    // 9·10⁶ force windows' records, about 3 GB.
    assert_rejected_with(
        &["run", "--preset", "paper-l60", "--set", "run.window=0.0011"],
        "run.window",
        &cap,
    );
    assert_rejected_with(
        &["run", "--preset", "paper-l60"],
        "CASIMIR_MAX_MEMORY",
        &[("CASIMIR_MAX_MEMORY", "lots")],
    );
}

/// Windows too short or too many, runs too long for the clock, and baths
/// kicking too often, used to run for hours or forever.
#[test]
fn runs_that_would_not_end_are_rejected_naming_the_key() {
    // 10¹³ windows, each 3·10⁻⁹ of a collision time.
    set("run.window=1e-9", "run.window");
    // Below 10⁻³ of the mean collision time (0.33 t0) in a short run.
    assert_rejected(
        &[
            "run",
            "--preset",
            "paper-l60",
            "--set",
            "run.duration=1",
            "--set",
            "run.window=1e-4",
        ],
        "run.window",
    );
    // 1.3·10¹⁶ expected kicks (1281 grains × 10120 t0 / 10⁻⁹ t0), more
    // than the 10¹⁵ a run may draw.
    set("bath.tau=1e-9", "bath.tau");
    set("run.duration=1e300", "run.duration");
    set("run.duration=5e9", "run.duration");
    set("run.equilibration=1e300", "run.equilibration");
    assert_rejected(
        &[
            "run",
            "--preset",
            "paper-l60",
            "--set",
            "run.equilibration=3e9",
            "--set",
            "run.duration=3e9",
        ],
        "run.duration",
    );
}

/// A preset printed by `casimir scene` is a valid scene file.
#[test]
fn printed_preset_runs_as_a_scene_file() {
    let o = Command::new(env!("CARGO_BIN_EXE_casimir"))
        .args(["scene", "--preset", "paper-l80"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    let s = casimir::scene::parse(&text, "printed", &[]).unwrap();
    assert_eq!((s.lx, s.ly, s.intruders.len()), (80.0, 80.0, 2));
    // N = round(n (L² − 2 π D²/4)): the density is over the area outside
    // the intruders (docs/model.md).
    let free = 80.0f64 * 80.0 - 2.0 * std::f64::consts::PI * 16.0;
    assert_eq!(s.grains, (0.366 * free).round() as usize);
}
