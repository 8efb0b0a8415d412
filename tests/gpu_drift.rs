//! The centre-of-mass drift on the GPU: the bath's kicks make the total
//! momentum random-walk, and the GPU's ∫|P|² dt (which the temperature
//! excludes) is checked against the random walk and the event engine.

mod common;

use casimir::engine::Engine;
use casimir::engine::gpu::{GpuEngine, bench};
use casimir::observe::Tally;
use casimir::scene::Scene;
use common::gpu::*;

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
/// intervals of `chunk`, from the engine's tallies.
fn pooled(e: &mut dyn Engine, grains: usize, t: f64, chunk: f64) -> [f64; 3] {
    let mut total = Tally::default();
    for x in common::gpu::intervals(e, t, chunk).iter().flatten() {
        total.merge(x);
    }
    tally_means(&total, grains)
}

/// [T, E/N, drift/N] of a pooled tally.
fn tally_means(total: &Tally, grains: usize) -> [f64; 3] {
    let n = grains as f64;
    [
        total.temperature(grains),
        total.kinetic_time_integral / (n * total.duration),
        total.momentum2_time_integral / (2.0 * n * n * total.duration),
    ]
}

/// As [`pooled`], from the tallies ([0]) and, independently of them and of
/// `Tally::temperature`, from the grain velocities read at the end of every
/// interval ([1]): Σ m(v − V)²/2N, Σ m v²/2N and m|V|²/2 averaged over the
/// samples of all replicas.
fn pooled_and_sampled(e: &mut dyn Engine, grains: usize, t: f64, chunk: f64) -> [[f64; 3]; 2] {
    let t0 = e.time();
    let mut total = Tally::default();
    let (mut sums, mut samples) = ([0.0; 3], 0.0);
    for k in 1..=(t / chunk).round() as u64 {
        let mut ts: Vec<Tally> = e
            .kinetic_energy()
            .iter()
            .map(|&x| Tally::start(0, x))
            .collect();
        e.advance(t0 + k as f64 * chunk, &mut ts).unwrap();
        for x in &ts {
            total.merge(x);
        }
        for v in e.velocities() {
            let n = v.len() as f64;
            let (mut px, mut py, mut ke) = (0.0, 0.0, 0.0);
            for u in &v {
                px += u.x;
                py += u.y;
                ke += 0.5 * (u.x * u.x + u.y * u.y);
            }
            let (vx, vy) = (px / n, py / n);
            let cm: f64 = v
                .iter()
                .map(|u| 0.5 * ((u.x - vx).powi(2) + (u.y - vy).powi(2)))
                .sum();
            sums[0] += cm / n;
            sums[1] += ke / n;
            sums[2] += 0.5 * (vx * vx + vy * vy);
            samples += 1.0;
        }
    }
    [tally_means(&total, grains), sums.map(|x| x / samples)]
}

#[test]
fn driven_gas_temperature_without_drift_removal_agrees_with_the_event_engine() {
    let Some(ctx) = device() else { return };
    // The scene of gpu_physics' driven-gas comparison (L = 20, n = 0.366,
    // α = 0.8, Γ = 1, τ = 0.1) with the drift left in: by t ≈ 50 the centre
    // of mass carries Γt/N ≈ 0.3 per grain, which both engines take out of
    // the temperature. Statistical errors are about 1%; tolerance 4%.
    let (gs, mut g, es, mut ev) = driven_pair(ctx, &[]);
    let [og, sampled] = pooled_and_sampled(&mut g, gs.grains, 80.0, 1.0);
    let oe = pooled(&mut ev, es.grains, 320.0, 5.0);
    // Random walk from t = 0, averaged over [10, 90] (GPU) or [10, 330].
    let walk = |t1: f64, t2: f64, gamma: f64| gamma * 0.5 * (t1 + t2) / gs.grains as f64;
    eprintln!(
        "[T, E/N, drift/N]: gpu {og:.4?} (walk {:.4}), sampled {sampled:.4?}; event {oe:.4?} \
         (walk {:.4}); T gpu/event − 1 = {:+.4}",
        walk(10.0, 90.0, gamma_eff(&gs)),
        walk(10.0, 330.0, 1.0),
        og[0] / oe[0] - 1.0
    );
    assert!((og[0] / oe[0] - 1.0).abs() < 0.04, "temperature");
    // The drift is present, and it is what the temperature leaves out:
    // against the velocities sampled at the 80 interval ends of 4 replicas
    // (the same trajectories, so only the sampling differs: T fluctuates by
    // ~10% between samples, 1/√320 of that is 0.6%; the right-end samples of
    // the growing |P|² overstate its mean by chunk/(2t̄) ≈ 1%), the tallies'
    // centre-of-mass temperature agrees within 3% and their drift energy
    // within 5%, while the lab-frame kinetic energy per grain exceeds the
    // temperature by the drift, far more than 3%.
    assert!(sampled[2] > 0.05 * sampled[0], "drift {}", sampled[2]);
    assert!(
        (og[0] / sampled[0] - 1.0).abs() < 0.03,
        "T: tally {} vs sampled {}",
        og[0],
        sampled[0]
    );
    assert!(
        (og[2] / sampled[2] - 1.0).abs() < 0.05,
        "drift: tally {} vs sampled {}",
        og[2],
        sampled[2]
    );
    assert!(
        og[1] / sampled[0] - 1.0 > 0.05,
        "E/N {} vs T {}",
        og[1],
        sampled[0]
    );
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
                "gpu.steps_per_command_buffer=256",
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
