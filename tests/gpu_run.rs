//! A whole `casimir run` of the elastic-disks preset on the GPU engine:
//! same outputs as the event engine, Henderson's pressure, energy conserved.

mod common;

use casimir::theory::eos;
use std::process::Command;

/// elastic-disks (L = 80, N = 2342, α = 1), 10 t0 at dt = 0.002 t0 on the
/// GPU: p/(nT) within 3% of Henderson's 1 + 2φχ = 1.990 (Henderson's own
/// accuracy, 0.5%, the GPU's time-step allowance for p at this dt, under
/// 1%, and the statistical error of 10 t0, ~0.5%, twice), the kinetic energy
/// conserved to 10⁻⁴ relative (f32 state: the engine's measured drift is
/// ~10⁻⁶), and every output file of the event engine written.
#[test]
fn gpu_run_of_elastic_disks_gives_henderson_pressure() {
    if common::gpu::device().is_none() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("gpu");
    let status = Command::new(env!("CARGO_BIN_EXE_casimir"))
        .args(["run", "--preset", "elastic-disks", "--quiet"])
        .args(["--set", "run.engine=gpu", "--set", "run.duration=10"])
        .args(["--set", "run.equilibration=1", "--out"])
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success());
    for f in [
        "summary.json",
        "force.csv",
        "force_histogram.csv",
        "scene.toml",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(v["engine"], "gpu");
    let phi = eos::area_fraction(v["density"].as_f64().unwrap());
    let henderson = 1.0 + 2.0 * phi * eos::contact_value(phi);
    let p = v["pressure_reduced"].as_f64().unwrap();
    assert!(
        (p / henderson - 1.0).abs() < 0.03,
        "p/(nT) = {p} vs {henderson}"
    );
    let balance = v["energy"]["balance_relative"].as_f64().unwrap();
    assert!(balance.abs() < 1e-4, "energy drift {balance}");
    assert!((v["temperature"].as_f64().unwrap() - 1.0).abs() < 1e-3);
}
