//! Bad input: every wrong file, key, type or value exits with status 2, a
//! one-line message naming the key, and no output folder.

use std::process::Command;

fn casimir(args: &[&str], out: &std::path::Path) -> (i32, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_casimir"))
        .args(args)
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn assert_rejected(args: &[&str], key: &str) {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let (code, err) = casimir(args, &out);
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
    // N = round(n (L² − 2 π D²/4)) (the definition).
    let free = 80.0f64 * 80.0 - 2.0 * std::f64::consts::PI * 16.0;
    assert_eq!(s.grains, (0.366 * free).round() as usize);
}
