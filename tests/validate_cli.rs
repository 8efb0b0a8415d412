//! `casimir validate` as scripts use it: exit status 0 when the engines
//! agree, 3 when they do not, 2 for bad input; `validate.json` carries the
//! fields other tools read.

mod common;

use std::path::Path;
use std::process::Command;

/// A small driven box (L = 8, n = 0.366, α = 0.8: 23 grains), 16 GPU
/// replicas against 16 event seeds for 8 t0: each copy is too short for its
/// own block errors to reach a plateau, so the errors come from the spread
/// of the 16 copies, which makes them trustworthy (and the verdict decided).
fn small() -> String {
    common::scenes::driven(
        8.0,
        "[run]\nduration = 8.0\nequilibration = 4.0\nseed = 2\nengine = \"gpu\"\nreplicas = 16\n",
    )
}

/// The line of validate.json that compares observable `name`.
fn line<'a>(v: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    v["observables"]
        .as_array()
        .unwrap()
        .iter()
        .find(|l| l["name"] == name)
        .unwrap()
}

fn validate(dir: &Path, extra: &[&str]) -> (i32, serde_json::Value) {
    let scene = dir.join("small.toml");
    std::fs::write(&scene, small()).unwrap();
    let out = dir.join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_casimir"))
        .arg("validate")
        .arg(&scene)
        .args(extra)
        .arg("--out")
        .arg(&out)
        .arg("--quiet")
        .output()
        .unwrap();
    let code = o.status.code().unwrap_or(-1);
    let text = std::fs::read_to_string(out.join("validate.json")).unwrap_or_else(|e| {
        panic!(
            "no validate.json ({e}); exit {code}, stderr {}",
            String::from_utf8_lossy(&o.stderr)
        )
    });
    (code, serde_json::from_str(&text).unwrap())
}

/// The same scene on both engines agrees (exit 0), and the GPU run with α
/// changed from 0.8 to 0.5 does not (exit 3): the temperature falls by
/// about a third (mean field T0 ∝ (1 − α²)^(−2/3): 1.84 → 1.14 e0), tens of
/// standard errors.
#[test]
fn validate_exits_zero_on_agreement_and_three_on_a_scene_changed_for_one_engine() {
    if common::gpu::device().is_none() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let (code, v) = validate(tmp.path(), &[]);
    assert_eq!(code, 0, "{v:#}");
    assert_eq!(v["agree"], true);
    assert_eq!(v["gpu"]["bath_mode"], "poisson");
    assert!(v["gpu"]["dt"].as_f64().unwrap() > 0.0);
    assert!(v["gpu"]["adapter"].is_string());
    let names: Vec<&str> = v["observables"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l["name"].as_str().unwrap())
        .collect();
    for n in [
        "temperature",
        "drift_energy",
        "collision_frequency",
        "pressure",
        "velocity_kurtosis",
    ] {
        assert!(names.contains(&n), "{n} missing from {names:?}");
    }
    for l in v["observables"].as_array().unwrap() {
        for k in [
            "event",
            "event_stderr",
            "gpu",
            "gpu_stderr",
            "allowance",
            "agree",
        ] {
            assert!(l.get(k).is_some(), "{} lacks {k}", l["name"]);
        }
    }

    let tmp = tempfile::tempdir().unwrap();
    let (code, v) = validate(tmp.path(), &["--gpu-set", "collisions.restitution=0.5"]);
    assert_eq!(code, 3, "{v:#}");
    assert_eq!(v["agree"], false);
    let t = line(&v, "temperature");
    assert_eq!(t["agree"], false);
    assert!(t["gpu"].as_f64().unwrap() < 0.8 * t["event"].as_f64().unwrap());
}

/// Where the errors are lower bounds the verdict is undecided, exit 4: two
/// GPU replicas against two event seeds of 8 intervals each (too few for a
/// block plateau, and too few copies for the spread of their means), the
/// GPU run at α = 0.5, so T differs by a third: the lines say `undecided`
/// rather than `disagree`, and validate.json says why.
#[test]
fn validate_exits_four_when_the_errors_cannot_decide() {
    if common::gpu::device().is_none() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let (code, v) = validate(
        tmp.path(),
        &[
            "--set",
            "run.replicas=2",
            "--event-seeds",
            "2",
            "--gpu-set",
            "collisions.restitution=0.5",
        ],
    );
    assert_eq!(code, 4, "{v:#}");
    assert_eq!(v["verdict"], "undecided");
    let t = line(&v, "temperature");
    assert_eq!(t["verdict"], "undecided", "{t:#}");
    assert_eq!(t["errors_reliable"], false);
}

/// Bad input to validate: exit 2 naming the flag, nothing written.
#[test]
fn validate_refuses_bad_flags_naming_them() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    for (args, key) in [
        (vec!["--dt=-1"], "--dt"),
        (vec!["--dt", "0.5"], "gpu.dt"),
        (vec!["--event-seeds", "0"], "--event-seeds"),
        (vec!["--gpu-set", "grains.colour=3"], "grains.colour"),
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_casimir"))
            .args(["validate", "--preset", "paper-l60"])
            .args(&args)
            .arg("--out")
            .arg(&out)
            .arg("--quiet")
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(key), "{args:?}: {err}");
        assert!(!out.exists());
    }
}

/// `--gpu-set` (and every variant of a scene) applies its overrides to the
/// scene as given, so the defaults derived from a changed key follow it:
/// paper-l60 with grains.density = 0.2 gets the GPU time step and the
/// initial temperature (its mean-field T0) of a scene written with that
/// density, not paper-l60's (0.00326 t0 and 1.84 e0, which at n = 0.2 would
/// be a step above the hotter gas's limit).
#[test]
fn a_variant_derives_its_defaults_from_the_changed_keys() {
    let base = common::preset("paper-l60", &[]);
    let v = casimir::compare::variant(&base, &["grains.density=0.2".into()]).unwrap();
    let direct = common::preset("paper-l60", &["grains.density=0.2"]);
    assert_eq!(v.to_toml(), direct.to_toml());
    assert_eq!(v.gpu.dt, direct.gpu.dt);
    assert_eq!(v.initial_temperature, direct.initial_temperature);
    assert!(v.gpu.dt < base.gpu.dt, "{} vs {}", v.gpu.dt, base.gpu.dt);
    assert!(v.initial_temperature > base.initial_temperature);
}
