//! The centre-of-mass drift on the GPU: the bath's kicks make the total
//! momentum random-walk, and the GPU's ∫|P|² dt (which the temperature
//! excludes) is checked against the random walk and the event engine.

mod gpu_support;

use casimir::engine::Engine;
use casimir::engine::gpu::{GpuEngine, bench};
use casimir::observe::Tally;
use casimir::scene::Scene;
use gpu_support::*;

/// The Poisson bath's variance rate per grain and component on the GPU:
/// a Poisson(h/τ) number of kicks of variance Γτ per step, Γ on average
/// (docs/model.md: a kick adds P² = mΓτ per component).
fn gamma_eff(s: &Scene) -> f64 {
    let b = s.bath.unwrap();
    b.kick_variance() * (s.gpu.dt / b.tau) / s.gpu.dt
}

#[test]
fn drift_energy_follows_the_random_walk() {
    let Some(ctx) = device() else { return };
    // Kicks do not depend on the state and collisions conserve momentum, so
    // from P(0) = 0: ⟨|P(kh)|²⟩ = 2NΓ'kh exactly (Γ' = gamma_eff = Γ), and
    // the rectangle rule gives ⟨∫|P|² dt⟩ = NΓ'T(T + h). The time average
    // of |P|² over [0, T] of one 2D random walk has relative standard
    // deviation √(2/3) whatever T, so the test
    // pools 512 replicas over a short T (125 steps, ~370 kicks per replica):
    // standard error 3.6%, tolerance 12%.
    let r = 512;
    let s = driven(
        20.0,
        0.366,
        0.8,
        false,
        &[&format!("run.replicas={r}"), "gpu.dt=0.002"],
    );
    let (n, h, t) = (s.grains as f64, s.gpu.dt, 0.25);
    let mut e = GpuEngine::with_context(&s, ctx).unwrap();
    let mut ts = tallies(&s, &e);
    e.advance(t, &mut ts).unwrap();
    let expect = n * gamma_eff(&s) * t * (t + h);
    let ratios: Vec<f64> = ts
        .iter()
        .map(|x| x.momentum2_time_integral / expect)
        .collect();
    let mean = ratios.iter().sum::<f64>() / r as f64;
    let sd = (ratios.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (r - 1) as f64).sqrt();
    // Drift energy per grain averaged over the interval, ⟨|P|²⟩/(2N²).
    let measured = mean * expect / (2.0 * n * n * t);
    let predicted = expect / (2.0 * n * n * t);
    eprintln!(
        "drift energy per grain over [0, {t}]: {measured:.5e} (random walk {predicted:.5e}, \
         ratio {mean:.4} ± {:.4}); per-replica relative sd {sd:.3} (√(2/3) = 0.816)",
        sd / (r as f64).sqrt()
    );
    assert!((mean - 1.0).abs() < 0.12, "ratio {mean}");
    // The spread is the random walk's, not noise from rounding.
    assert!((sd / (2.0f64 / 3.0).sqrt() - 1.0).abs() < 0.2, "sd {sd}");
}

/// Pooled temperature (drift excluded), kinetic energy per grain (drift
/// included) and drift energy per grain, ⟨|P|²⟩/(2N²), over `t` in
/// intervals of `chunk`.
fn pooled(e: &mut dyn Engine, grains: usize, t: f64, chunk: f64) -> [f64; 3] {
    let mut total = Tally::default();
    for x in gpu_support::intervals(e, t, chunk).iter().flatten() {
        total.merge(x);
    }
    let n = grains as f64;
    [
        total.temperature(grains),
        total.kinetic_time_integral / (n * total.duration),
        total.momentum2_time_integral / (2.0 * n * n * total.duration),
    ]
}

#[test]
fn driven_gas_temperature_without_drift_removal_agrees_with_the_event_engine() {
    let Some(ctx) = device() else { return };
    // The scene of gpu_physics' driven-gas comparison (L = 20, n = 0.366,
    // α = 0.8, Γ = 1, τ = 0.1) with the drift left in: by t ≈ 50 the centre
    // of mass carries Γt/N ≈ 0.3 per grain, which both engines take out of
    // the temperature. Statistical errors are about 1%; tolerance 4%.
    let (gs, mut g, es, mut ev) = driven_pair(ctx, &[]);
    let og = pooled(&mut g, gs.grains, 80.0, 5.0);
    let oe = pooled(&mut ev, es.grains, 320.0, 5.0);
    // Random walk from t = 0, averaged over [10, 90] (GPU) or [10, 330].
    let walk = |t1: f64, t2: f64, gamma: f64| gamma * 0.5 * (t1 + t2) / gs.grains as f64;
    eprintln!(
        "[T, E/N, drift/N]: gpu {og:.4?} (walk {:.4}) event {oe:.4?} (walk {:.4}); \
         T gpu/event − 1 = {:+.4}",
        walk(10.0, 90.0, gamma_eff(&gs)),
        walk(10.0, 330.0, 1.0),
        og[0] / oe[0] - 1.0
    );
    assert!((og[0] / oe[0] - 1.0).abs() < 0.04, "temperature");
    // The drift is present (the kinetic energy alone would not agree) and
    // is what the temperature leaves out.
    assert!(og[2] > 0.02 * og[0], "drift {}", og[2]);
    assert!((og[1] - og[2] - og[0]).abs() < 1e-9 * og[1]);
}

#[test]
#[ignore = "a measurement, not a check"]
fn drift_cost_per_step() {
    if device().is_none() {
        return;
    }
    for (l, reps) in [(20.0, 1u32), (20.0, 16), (60.0, 1)] {
        let s = driven(
            l,
            0.366,
            0.8,
            false,
            &[
                &format!("run.replicas={reps}"),
                "gpu.dt=0.002",
                "gpu.steps_per_submit=256",
            ],
        );
        let r = bench(&s, 2000).unwrap();
        eprintln!(
            "L = {l}, {reps} replicas of {} grains: {:.1} µs per step",
            r.grains,
            1e6 * r.seconds / r.steps as f64
        );
    }
}
