//! The driven inelastic gas: steady state near mean field, energy balance.

mod common;

use casimir::theory::meanfield::HomogeneousState;

/// driven-bulk (n = 0.366, α = 0.8, Γ = 1): the mean-field balance
/// Γ = ζ(T0) T0 gives T0 = 1.84 e0 (Cattuto et al. 2006); fluctuations and
/// velocity correlations move the measured value, so the issue allows 40%
/// either side. The temperature must also be steady: the second half of
/// the run within 5% of the first (window-to-window scatter is ~3%).
#[test]
fn driven_bulk_reaches_a_steady_temperature_near_mean_field() {
    let scene = common::preset(
        "driven-bulk",
        &["run.duration=1002", "run.equilibration=50"],
    );
    let reference = HomogeneousState::driven(0.366, 0.8, 1.0).temperature;
    assert!((reference - 1.84).abs() < 0.005);
    // T0 at the scene's actual density (N is rounded to an integer).
    let t0 = HomogeneousState::driven(scene.density, 0.8, 1.0).temperature;
    let out = common::run(&scene);
    let o = out.recorder.observables();
    assert!(
        (o.temperature / t0 - 1.0).abs() < 0.4,
        "T = {} vs T0 = {t0}",
        o.temperature
    );
    let w = &out.recorder.windows;
    assert_eq!(w.len(), 30);
    let half = |s: &[casimir::observe::WindowRecord]| {
        s.iter().map(|r| r.temperature).sum::<f64>() / s.len() as f64
    };
    let (a, b) = (half(&w[..15]), half(&w[15..]));
    assert!(
        (a / b - 1.0).abs() < 0.05,
        "first half {a}, second half {b}"
    );
    // In the steady state the bath injects Γ = 1 e0/t0 per grain on average
    // (docs/model.md); over 1000 t0 the Poisson noise of the kicks is < 1%.
    assert!(
        (o.injection_rate - 1.0).abs() < 0.02,
        "injection {}",
        o.injection_rate
    );
}

/// Energy balance: ΔE_kin = injected − dissipated, to 10⁻⁶ relative over a
/// driven inelastic run with intruders (the engine accounts every contact
/// and kick exactly; only rounding remains).
#[test]
fn energy_balance_closes_in_a_driven_inelastic_run() {
    let scene = common::preset("paper-l60", &["run.duration=334", "run.equilibration=0"]);
    let out = common::run(&scene);
    let t = out.recorder.total();
    assert!(t.energy_injected > 0.0 && t.energy_dissipated > 0.0);
    let rel = t.energy_residual() / t.energy_injected;
    assert!(rel.abs() < 1e-6, "relative residual {rel}");
    // And window by window.
    assert!(out.recorder.observables().energy_balance_relative.abs() < 1e-6);
}
