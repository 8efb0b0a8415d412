//! What the GPU engine cannot run is refused, naming the key: scenes it
//! cannot hold (exit status 2 before anything is written, as any bad
//! input), and an interval in which a grain outran the step (a runtime
//! error from `advance`: contacts may have been missed).

mod common;

use casimir::engine::Engine;
use casimir::engine::gpu::{GpuEngine, SKIN};
use casimir::error::Error;
use casimir::physics::Vec2;
use std::process::Command;

/// `casimir run --preset PRESET --set SETS... --set run.engine=gpu` must
/// exit 2 with one line naming `key`, write nothing, and the same scene
/// must be valid as such (the refusal is the GPU engine's).
fn refused_on_gpu(preset: &str, sets: &[&str], key: &str) {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_casimir"));
    cmd.args(["run", "--preset", preset, "--quiet", "--out"])
        .arg(&out);
    for s in sets.iter().chain(&["run.engine=gpu"]) {
        cmd.args(["--set", s]);
    }
    let o = cmd.output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    let err: Vec<&str> = err
        .lines()
        .filter(|l| !l.contains("XDG_RUNTIME_DIR"))
        .collect();
    assert_eq!(o.status.code(), Some(2), "{sets:?}: {err:?}");
    assert_eq!(err.len(), 1, "{sets:?}: not one line: {err:?}");
    assert!(
        err[0].contains(key),
        "{sets:?}: `{key}` not named: {}",
        err[0]
    );
    assert!(err[0].contains("GPU engine"), "{sets:?}: {}", err[0]);
    assert!(!out.exists(), "{sets:?}: output written");
    let overrides: Vec<casimir::scene::Override> =
        sets.iter().map(|s| s.parse().unwrap()).collect();
    casimir::scene::preset(preset, &overrides).expect("the scene itself is valid");
}

/// More intruders than its fixed table holds (8), a box narrower than
/// three cells of 1 + 2·SKIN = 1.5 d, and more replicas than a dispatch's
/// 65 535 workgroups along z (the grains of a replica fold into two
/// dimensions, up to 2³¹ in all).
#[test]
fn gpu_refuses_scenes_it_cannot_hold_naming_the_key() {
    let nine: Vec<String> = (0..9)
        .map(|k| format!("{{ x = {}.0, y = 10.0, diameter = 2.0 }}", 3 + 5 * k))
        .collect();
    let list = format!("intruders.list=[{}]", nine.join(", "));
    refused_on_gpu("driven-bulk", &["box.size=50", &list], "intruders");
    refused_on_gpu("elastic-disks", &["box.size=4"], "box.lx");
    refused_on_gpu(
        "elastic-disks",
        &["box.size=6", "run.replicas=70000", "run.engine=gpu"],
        "run.replicas",
    );
}

/// A grain faster than SKIN/dt could cross a partner in one step unseen:
/// the interval is refused with a runtime error naming gpu.dt. One grain
/// of an elastic gas (dt = 0.002 t0, limit 125 d/t0) is given 1.2 times
/// the limit; the same state at 0.8 times it advances.
#[test]
fn gpu_refuses_an_interval_in_which_a_grain_outruns_the_step() {
    let Some(ctx) = common::gpu::device() else {
        return;
    };
    let s = common::gpu::elastic(14.0, 0.3, &["gpu.dt=0.002"]);
    let limit = SKIN / s.gpu.dt;
    for (factor, ok) in [(0.8, true), (1.2, false)] {
        let mut e = GpuEngine::with_context(&s, ctx.clone()).unwrap();
        let mut snap = e.snapshot();
        snap.replicas[0].velocities[0] = Vec2::new(factor * limit, 0.0);
        e.restore(&snap).unwrap();
        let mut ts = common::gpu::tallies(&s, &e);
        // A few steps: the grain is found too fast in the first.
        match e.advance(10.0 * s.gpu.dt, &mut ts) {
            Ok(()) => assert!(ok, "{factor} × the limit was accepted"),
            Err(Error::Runtime(m)) => {
                assert!(!ok, "{factor} × the limit was refused: {m}");
                assert!(m.contains("gpu.dt") && m.contains("exceeded"), "{m}");
            }
            Err(other) => panic!("not a runtime error: {other}"),
        }
    }
}
