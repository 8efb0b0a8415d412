//! Whole GPU runs: equilibrium hard disks against the Henderson equation of
//! state, energy conservation, determinism, replicas, snapshots, exact
//! interval ends, the dt limit, and the driven gas against the event engine.

mod common;

use casimir::engine::Engine;
use casimir::engine::gpu::{GpuEngine, max_dt};
use casimir::observe::Recorder;
use casimir::scene::Scene;
use common::gpu::*;
use std::time::Instant;

/// Runs `e` from its current time for `t` in intervals of `chunk`, recording
/// every interval.
fn measure(s: &Scene, e: &mut dyn Engine, t: f64, chunk: f64) -> Recorder {
    let mut rec = Recorder::new(s);
    let t0 = e.time();
    let n = (t / chunk).round() as u64;
    for k in 1..=n {
        let mut ts = tallies(s, e);
        e.advance(t0 + k as f64 * chunk, &mut ts).unwrap();
        for (r, tally) in ts.iter().enumerate() {
            rec.record(r as u32, tally, false);
        }
    }
    rec
}

/// Henderson: p/(nT) = 1 + 2φχ, χ = (1 − 7φ/16)/(1 − φ)² (docs/model.md).
fn henderson(n: f64) -> f64 {
    let phi = std::f64::consts::PI * n / 4.0;
    1.0 + 2.0 * phi * (1.0 - 7.0 * phi / 16.0) / (1.0 - phi).powi(2)
}

#[test]
fn elastic_gas_matches_henderson_pressure_and_conserves_energy() {
    let Some(ctx) = device() else { return };
    // 4 replicas of 329 grains at n = 0.366, dt = 0.002: about 6·10⁴
    // collisions in the measurement, so the statistical error of p/(nT) is
    // well under 1%. Henderson's formula is within 0.5% of simulated hard
    // disks at φ = 0.29; the tolerance of 3% adds the GPU engine's
    // time-step allowance for p at dt = 0.002 (docs/gpu-engine.md, under 1%)
    // and a margin for the short run's unconverged errors.
    let s = elastic(30.0, 0.366, &["run.replicas=4", "gpu.dt=0.002"]);
    let mut e = GpuEngine::with_context(&s, ctx).unwrap();
    let start = Instant::now();
    let ke0: f64 = e.kinetic_energy().iter().sum();
    let mut warm = tallies(&s, &e);
    e.advance(5.0, &mut warm).unwrap();
    let rec = measure(&s, &mut e, 40.0, 5.0);
    let obs = rec.observables();
    let ke1: f64 = e.kinetic_energy().iter().sum();
    let expect = henderson(s.density);
    let drift = (ke1 - ke0).abs() / ke0;
    eprintln!(
        "p/(nT) = {:.4} (Henderson {:.4}), energy drift {:.2e} over 22500 steps, \
         {} collisions, energy residual {:.2e}, {:.1} s",
        obs.reduced_pressure,
        expect,
        drift,
        rec.total().collisions,
        obs.energy_balance_relative,
        start.elapsed().as_secs_f64()
    );
    assert!((obs.reduced_pressure / expect - 1.0).abs() < 0.03);
    // f32 state: each collision conserves energy to ~10⁻⁷ relative and
    // contacts are resolved in time order (measured drift 6·10⁻⁶); a contact
    // left for the next step conserves energy too. Tolerance 10⁻⁴.
    assert!(drift < 1e-4, "energy drift {drift}");
}

#[test]
fn same_seed_gives_same_bits() {
    let Some(ctx) = device() else { return };
    let s = driven(16.0, 0.6, 0.7, true, &["run.replicas=2"]);
    let run = || {
        let mut e = engine(&ctx, &s);
        let mut ts = tallies(&s, &e);
        e.advance(1.0, &mut ts).unwrap();
        (e.read_grains(), ts)
    };
    let (a, ta) = run();
    let (b, tb) = run();
    assert!(
        a.iter()
            .zip(&b)
            .all(|(x, y)| x.map(f32::to_bits) == y.map(f32::to_bits))
    );
    assert_eq!(ta, tb);
}

#[test]
fn replica_zero_of_many_is_the_single_replica_run() {
    let Some(ctx) = device() else { return };
    let one = driven(16.0, 0.6, 0.7, true, &[]);
    let three = driven(16.0, 0.6, 0.7, true, &["run.replicas=3"]);
    let mut e1 = engine(&ctx, &one);
    let mut e3 = engine(&ctx, &three);
    let mut t1 = tallies(&one, &e1);
    let mut t3 = tallies(&three, &e3);
    e1.advance(0.7, &mut t1).unwrap();
    e3.advance(0.7, &mut t3).unwrap();
    let g1 = e1.read_grains();
    let g3 = e3.read_grains();
    assert!(
        g1.iter()
            .zip(&g3[..g1.len()])
            .all(|(x, y)| x.map(f32::to_bits) == y.map(f32::to_bits))
    );
    assert_eq!(t1[0], t3[0]);
    assert_ne!(t3[0], t3[1], "replicas are independent");
}

#[test]
fn snapshot_restore_continues_identically() {
    let Some(ctx) = device() else { return };
    let s = driven(16.0, 0.6, 0.7, true, &["run.replicas=2"]);
    let mut a = engine(&ctx, &s);
    let mut ts = tallies(&s, &a);
    a.advance(0.5, &mut ts).unwrap();
    let snap = a.snapshot();
    let json = serde_json::to_string(&snap).unwrap();
    let mut b = engine(&ctx, &s);
    b.restore(&serde_json::from_str(&json).unwrap()).unwrap();
    let (mut ta, mut tb) = (tallies(&s, &a), tallies(&s, &b));
    a.advance(1.0, &mut ta).unwrap();
    b.advance(1.0, &mut tb).unwrap();
    assert_eq!(ta, tb);
    assert_eq!(a.snapshot(), b.snapshot());
}

#[test]
fn advance_reaches_until_exactly_with_a_shorter_last_step() {
    let Some(ctx) = device() else { return };
    let s = elastic(12.0, 0.4, &["gpu.dt=0.002"]);
    let mut e = engine(&ctx, &s);
    let mut ts = tallies(&s, &e);
    // 0.0123 = 6 whole steps and a step of 0.0003; then 0.1 = whole steps
    // from 0.0123 plus another short one.
    e.advance(0.0123, &mut ts).unwrap();
    assert_eq!(e.time(), 0.0123);
    assert_eq!(e.steps(), 7);
    e.advance(0.1, &mut ts).unwrap();
    assert_eq!(e.time(), 0.1);
    assert_eq!(e.steps(), 7 + 44);
    assert!((ts[0].duration - 0.1).abs() < 1e-15);
    // ∫E dt = E·t for an elastic gas (E constant to rounding).
    let e_mean = ts[0].kinetic_time_integral / 0.1;
    assert!((e_mean / ts[0].kinetic_start - 1.0).abs() < 1e-4);
}

#[test]
fn dt_beyond_the_limit_is_refused_with_the_allowed_range() {
    // No GPU needed: the check runs before the device is opened.
    let s = elastic(12.0, 0.4, &["gpu.dt=0.05"]);
    let err = GpuEngine::new(&s).err().expect("dt = 0.05 is refused");
    let msg = err.to_string();
    assert!(
        msg.starts_with("gpu.dt:") && msg.contains("allowed range"),
        "{msg}"
    );
    assert_eq!(err.exit_code(), 2);
    let ok = elastic(12.0, 0.4, &[&format!("gpu.dt={}", max_dt(&s))]);
    GpuEngine::check(&ok).unwrap();
}

/// Pooled per-grain observables of a run from its tallies: temperature,
/// collision frequency, injection rate, p/(nT) and the energy residual
/// relative to the energy injected.
fn pooled(e: &mut dyn Engine, grains: usize, t: f64, chunk: f64) -> [f64; 5] {
    let (mut dur, mut ke, mut coll, mut inj, mut vir, mut res) = (0.0, 0.0, 0u64, 0.0, 0.0, 0.0);
    for x in common::gpu::intervals(e, t, chunk).iter().flatten() {
        dur += x.duration;
        ke += x.kinetic_time_integral;
        coll += x.collisions;
        inj += x.energy_injected;
        vir += x.virial;
        res += x.energy_residual();
    }
    let n = grains as f64;
    [
        ke / (n * dur),
        2.0 * coll as f64 / (n * dur),
        inj / (n * dur),
        1.0 + vir / (2.0 * ke),
        res / inj,
    ]
}

#[test]
fn driven_gas_agrees_with_the_event_engine() {
    let Some(ctx) = device() else { return };
    // A small driven box (L = 20, n = 0.366, α = 0.8, Γ = 1, τ = 0.1, drift
    // removed so the centre of mass does not random-walk) on both engines.
    // Statistical errors are about 1%; tolerance 4%.
    let (gs, mut g, es, mut ev) = driven_pair(ctx, &["bath.remove_drift=true"]);
    let og = pooled(&mut g, gs.grains, 80.0, 5.0);
    let oe = pooled(&mut ev, es.grains, 320.0, 5.0);
    eprintln!("[T, ν, injection, p/(nT), residual]: gpu {og:.4?} event {oe:.4?}");
    for k in 0..4 {
        assert!((og[k] / oe[k] - 1.0).abs() < 0.04, "quantity {k}");
    }
    // Energy balance: the residual is f32 rounding only (measured ~10⁻⁵).
    assert!(og[4].abs() < 1e-3, "energy residual {}", og[4]);
}
