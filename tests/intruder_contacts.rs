//! The grain–intruder (wall) contact path alone: one grain among
//! intruders, so that no grain–grain contact can happen, on the event
//! engine. (tests/exact_contacts.rs checks a single bounce sequence on both
//! engines; these check long runs of wall contacts against kinetic theory
//! and exact bookkeeping.)

mod common;

use casimir::engine::event::EventEngine;
use casimir::engine::{Engine, ReplicaState, Snapshot};
use casimir::observe::Tally;
use casimir::physics::Vec2;
use casimir::scene::Scene;

/// Triangular-lattice spacing of the intruders (d) and their contact
/// radius σ = (D + d)/2 (d).
const A: f64 = 8.0;
const SIGMA: f64 = 3.6;

/// One grain in an A × √3A periodic box with two intruders of contact
/// radius σ at (2, 3) and (2 + A/2, 3 + √3A/2): a triangular lattice of
/// discs, each with six neighbours A apart, the channels between them
/// 2(A/2 − σ) = 0.8 d wide. `extra` adds sections.
fn scene(restitution: f64, extra: &str) -> Scene {
    let ly = 3f64.sqrt() * A;
    let d = 2.0 * SIGMA - 1.0;
    common::scene_text(
        &format!(
            "version = 1\n[box]\nlx = {A}\nly = {ly}\n[grains]\ncount = 1\n[collisions]\n\
             restitution = {restitution}\ncollapse_speed = 0.0\n[initial]\ntemperature = 1.0\n\
             [[intruders.list]]\nx = 2.0\ny = 3.0\ndiameter = {d}\n\
             [[intruders.list]]\nx = {}\ny = {}\ndiameter = {d}\n{extra}[run]\nduration = 1.0\n",
            2.0 + 0.5 * A,
            3.0 + 0.5 * ly
        ),
        &[],
    )
}

/// Where the grain starts: between two intruders of the same row.
const START: Vec2 = Vec2 { x: 6.0, y: 3.0 };

/// The engine with its one grain at `pos` moving at `vel`, its first kick
/// (with a bath) at t = 0.05.
fn engine_with(s: &Scene, pos: Vec2, vel: Vec2) -> EventEngine {
    let mut e = EventEngine::new(s).unwrap();
    let snap = Snapshot {
        engine: "event".into(),
        time: 0.0,
        counts: Default::default(),
        replicas: vec![ReplicaState {
            positions: vec![pos],
            velocities: vec![vel],
            kick_counts: vec![0],
            next_kick: vec![if s.bath.is_some() {
                0.05
            } else {
                f64::INFINITY
            }],
            step: 0,
            stream_ids: vec![0],
        }],
    };
    e.restore(&snap).unwrap();
    e
}

/// Advances `e` to `t` in intervals of `chunk`, returning the pooled tally
/// and the grain's velocity at the end.
fn run(e: &mut EventEngine, t: f64, chunk: f64) -> (Tally, Vec2) {
    let mut total = Tally::start(2, e.kinetic_energy()[0]);
    let mut now = 0.0;
    while now < t {
        now = (now + chunk).min(t);
        let mut ts = vec![Tally::start(2, e.kinetic_energy()[0])];
        e.advance(now, &mut ts).unwrap();
        total.merge(&ts[0]);
    }
    (total, EventEngine::velocities(e)[0])
}

/// An elastic grain among fixed discs is a Sinai billiard, which is
/// ergodic, and its mean free path is Santaló's π|Q|/|∂Q| (Chernov and
/// Markarian, Chaotic Billiards, AMS 2006, §2.12; the free flight between
/// two wall contacts averaged over the invariant measure): here the area
/// open to the grain's centre is |Q| = √3A² − 2πσ² and the contact circles'
/// length |∂Q| = 4πσ, so the grain hits the intruders |∂Q|v/(π|Q|) =
/// 0.4895 times per unit time at speed v = 1. With σ/A = 0.45 > √3/4 the
/// horizon is finite (every straight line meets a disc), so free paths are
/// short-tailed and the count obeys the central limit theorem. Over 10⁵
/// t0 in each of four directions (4.9·10⁴ contacts each; measured
/// 0.997–0.999 of the prediction, statistical error about 0.2% each):
/// their mean within 1%. Energy is conserved exactly, nothing is
/// dissipated, and the momentum the intruders received is exactly what
/// the grain lost.
#[test]
fn single_elastic_grain_hits_the_intruders_at_santalo_rate() {
    let s = scene(1.0, "");
    let pi = std::f64::consts::PI;
    let q = 3f64.sqrt() * A * A - 2.0 * pi * SIGMA * SIGMA;
    let rate = 4.0 * pi * SIGMA / (pi * q);
    assert!((rate - 0.4895).abs() < 1e-4, "{rate}");
    let t = 1e5;
    let mut counts = Vec::new();
    for k in 0..4 {
        let a = 0.3 + 1.37 * k as f64;
        let v0 = Vec2::new(a.cos(), a.sin());
        let mut e = engine_with(&s, START, v0);
        let (tally, v1) = run(&mut e, t, 1000.0);
        assert_eq!(tally.energy_dissipated, 0.0);
        assert!(
            (tally.kinetic_end - 0.5).abs() < 1e-12,
            "{}",
            tally.kinetic_end
        );
        let p: Vec2 = tally
            .intruder_momentum
            .iter()
            .fold(Vec2::ZERO, |a, m| a + Vec2::new(m[0], m[1]));
        let lost = v0 - v1;
        assert!(
            (p.x - lost.x).abs() < 1e-9 && (p.y - lost.y).abs() < 1e-9,
            "intruders got {p:?}, the grain lost {lost:?}"
        );
        counts.push(tally.intruder_collisions as f64 / (rate * t));
    }
    eprintln!("wall contacts / Santaló's prediction: {counts:.4?}");
    let mean = counts.iter().sum::<f64>() / 4.0;
    assert!((mean - 1.0).abs() < 0.01, "{counts:?}");
}

/// Inelastic walls (α = 0.7), no bath: every contact takes (1 − α²) m v_n²/2
/// from the grain (docs/model.md), which the engine books; the kinetic
/// energy lost must equal the dissipation booked (to 10⁻¹²) and the
/// momentum lost must be the intruders' (to 10⁻¹²), while the grain slows
/// down (its normal speed shrinks by α at each contact). Then with the bath
/// (Γ = 1, τ = 0.1) over 10⁴ t0: kicks inject and walls dissipate, and the
/// energy balances to 10⁻⁹ of the injection.
#[test]
fn single_inelastic_grain_loses_to_the_intruders_what_the_contact_rule_says() {
    let s = scene(0.7, "");
    let v0 = Vec2::new(0.8, 0.6);
    let mut e = engine_with(&s, START, v0);
    let (t, v1) = run(&mut e, 500.0, 10.0);
    assert!(
        t.intruder_collisions >= 5,
        "{} contacts",
        t.intruder_collisions
    );
    let lost = 0.5 - t.kinetic_end;
    assert!(lost > 0.1, "lost {lost}");
    assert!(
        (lost - t.energy_dissipated).abs() < 1e-12,
        "lost {lost}, booked {}",
        t.energy_dissipated
    );
    let p = t
        .intruder_momentum
        .iter()
        .fold(Vec2::ZERO, |a, m| a + Vec2::new(m[0], m[1]));
    let dp = v0 - v1;
    assert!((p.x - dp.x).abs() < 1e-12 && (p.y - dp.y).abs() < 1e-12);

    let s = scene(0.7, "[bath]\ngamma = 1.0\ntau = 0.1\n");
    let mut e = engine_with(&s, START, v0);
    let (t, _) = run(&mut e, 1e4, 100.0);
    assert!(t.kicks > 50_000 && t.intruder_collisions > 100);
    let rel = t.energy_residual() / t.energy_injected;
    eprintln!(
        "kicked grain: {} kicks, {} wall contacts, residual {rel:.2e}",
        t.kicks, t.intruder_collisions
    );
    assert!(rel.abs() < 1e-9, "relative residual {rel}");
}

/// `intruders.restitution` sets the wall contacts apart from the grains':
/// one grain (so no grain–grain contact) with grains at α = 0.7 and
/// elastic walls keeps its energy exactly over 500 t0 of wall contacts;
/// with elastic grains and walls at 0.7 it loses what is booked, as the
/// inelastic test above. The key is refused out of (0, 1] and without
/// intruders, naming it, and the GPU engine, whose contacts share one
/// restitution, refuses a different one before opening an adapter.
#[test]
fn intruder_restitution_acts_on_wall_contacts_alone() {
    let with = |alpha: f64, wall: &str| {
        let s = scene(alpha, "");
        let text = s.to_toml();
        common::scene_text(&text, &[&format!("intruders.restitution={wall}")])
    };
    let v0 = Vec2::new(0.8, 0.6);
    let s = with(0.7, "1.0");
    assert_eq!((s.restitution, s.intruder_restitution), (0.7, 1.0));
    let mut e = engine_with(&s, START, v0);
    let (t, _) = run(&mut e, 500.0, 10.0);
    assert!(
        t.intruder_collisions >= 5,
        "{} contacts",
        t.intruder_collisions
    );
    assert_eq!(t.energy_dissipated, 0.0);
    assert!((t.kinetic_end - 0.5).abs() < 1e-12, "{}", t.kinetic_end);

    let s = with(1.0, "0.7");
    let mut e = engine_with(&s, START, v0);
    let (t, _) = run(&mut e, 500.0, 10.0);
    let lost = 0.5 - t.kinetic_end;
    assert!(lost > 0.1, "lost {lost}");
    assert!((lost - t.energy_dissipated).abs() < 1e-12);

    for bad in ["0", "1.5", "nan"] {
        let text = scene(0.7, "").to_toml();
        let e = casimir::scene::parse(
            &text,
            "test",
            &common::overrides(&[&format!("intruders.restitution={bad}")]),
        )
        .unwrap_err();
        assert!(e.to_string().contains("intruders.restitution"), "{e}");
    }
    let bare = "version = 1\n[box]\nsize = 10.0\n[grains]\ncount = 10\n[collisions]\nrestitution = 0.8\n\
                [intruders]\nrestitution = 1.0\n[run]\nduration = 1.0\n";
    let e = casimir::scene::parse(bare, "test", &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("intruders"), "{e}");
    let e = casimir::engine::gpu::GpuEngine::check(&with(0.7, "1.0"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("intruders.restitution"), "{e}");
}
