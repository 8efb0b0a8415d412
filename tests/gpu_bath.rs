//! The GPU engine's bath against the model: Poisson mode injects Γ per
//! grain and unit time whatever dt/τ (the number of kicks in a step is
//! Poisson distributed), and white mode is the τ → 0 limit of the event
//! engine's Poisson bath.

mod common;

use casimir::engine::Engine;
use casimir::engine::gpu::GpuEngine;
use common::gpu::*;

/// Injection rate per grain (e0/t0) over `t` after the start.
fn injection(e: &mut GpuEngine, grains: usize, t: f64) -> f64 {
    let ts = intervals(e, t, t);
    let inj: f64 = ts.iter().flatten().map(|x| x.energy_injected).sum();
    inj / (grains as f64 * ts[0].len() as f64 * t)
}

/// At dt = τ (λ = 1 kick per grain and step on average) a scheme with at
/// most one kick a step would inject Γ(1 − e^{−1}) = 0.63 Γ; the Poisson
/// count injects Γ (docs/model.md: P²/m = Γτ per kick, 1/τ kicks per unit
/// time). Over 4 replicas × 50 grains × 20 t0 the injection's standard
/// error is √((Γ²τ + TΓ)/(N R t)) ≈ 0.02 Γ (variance of ½Δv² and of v·Δv per
/// kick); tolerance 5 standard errors, 0.1 Γ.
#[test]
fn poisson_bath_injects_gamma_even_with_a_kick_per_step() {
    let Some(ctx) = device() else { return };
    let s = driven(
        12.0,
        0.366,
        0.8,
        false,
        &["run.replicas=4", "gpu.dt=0.002", "bath.tau=0.002"],
    );
    let mut e = GpuEngine::with_context(&s, ctx).unwrap();
    let rate = injection(&mut e, s.grains, 20.0);
    let kicks = e.counts().kicks as f64;
    let expect_kicks = 4.0 * s.grains as f64 * 20.0 / 0.002;
    eprintln!(
        "injection {rate:.4} e0/t0 per grain (Γ = 1), {kicks} kicks (expected {expect_kicks})"
    );
    assert!((rate - 1.0).abs() < 0.1, "injection {rate}");
    assert!((kicks / expect_kicks - 1.0).abs() < 5.0 / expect_kicks.sqrt());
}
