//! Configurations whose answer is known exactly, on both engines: a grain
//! bouncing between the two intruders fixes the sign of F12 and the
//! bookkeeping of each intruder's momentum; a head-on inelastic pair fixes
//! the dissipated energy and ∫E dt through a contact.

mod common;

use casimir::engine::gpu::GpuEngine;
use casimir::engine::{Engine, ReplicaState, Snapshot, event::EventEngine};
use casimir::observe::Tally;
use casimir::physics::Vec2;
use casimir::scene::Scene;
use casimir::simulation::{self, RunOptions};

/// Puts the grains of `s` at `pos` with velocities `vel` (no kicks pending).
fn place(e: &mut dyn Engine, pos: &[Vec2], vel: &[Vec2]) {
    let n = pos.len();
    let snap = Snapshot {
        engine: e.name().into(),
        time: 0.0,
        counts: Default::default(),
        replicas: vec![ReplicaState {
            positions: pos.to_vec(),
            velocities: vel.to_vec(),
            kick_counts: vec![0; if e.name() == "event" { n } else { 0 }],
            next_kick: vec![f64::INFINITY; if e.name() == "event" { n } else { 0 }],
            step: 0,
            stream_ids: if e.name() == "event" {
                (0..n as u32).collect()
            } else {
                Vec::new()
            },
        }],
    };
    e.restore(&snap).unwrap();
}

/// Both engines for `s` (the GPU's only where an adapter is present).
fn engines(s: &Scene) -> Vec<Box<dyn Engine>> {
    let mut v: Vec<Box<dyn Engine>> = vec![Box::new(EventEngine::new(s).unwrap())];
    if let Some(ctx) = common::gpu::device() {
        let g = common::scene_text(&s.to_toml(), &["run.engine=\"gpu\"", "gpu.dt=0.002"]);
        v.push(Box::new(GpuEngine::with_context(&g, ctx).unwrap()));
    }
    v
}

/// One grain on the line of centres of two D = 8 intruders at x = 10 and
/// 30 (L = 40, R = 20), moving at +1 d/t0 from x = 20, elastic: it reaches
/// intruder 2's contact distance 4.5 d at t = 5.5 and gives it +2 m d/t0,
/// then intruder 1 at t = 16.5 and gives it −2. In windows of 22 t0 each
/// intruder is hit once per window: intruder 2 feels +2/22 e0/d, intruder 1
/// −2/22, and F12 = (P2x − P1x)/(2τ) = +4/44 (positive: pushed apart), with
/// no y component. Exact in the event engine (to 10⁻¹²) and to f32 rounding
/// on the GPU (10⁻⁵).
#[test]
fn grain_bouncing_between_intruders_gives_the_exact_repulsive_force() {
    let s = common::scene_text(
        r#"
version = 1
[box]
size = 40.0
[grains]
count = 1
[collisions]
restitution = 1.0
[initial]
temperature = 1.0
[intruders]
diameter = 8.0
separation = 20.0
[run]
duration = 88.0
window = 22.0
"#,
        &[],
    );
    assert_eq!((s.intruders[0].x, s.intruders[1].x), (10.0, 30.0));
    for mut e in engines(&s) {
        let tol = if e.name() == "event" { 1e-12 } else { 1e-5 };
        place(e.as_mut(), &[Vec2::new(20.0, 20.0)], &[Vec2::new(1.0, 0.0)]);
        let out = simulation::run(&s, e.as_mut(), &RunOptions::default()).unwrap();
        let w = &out.recorder.windows;
        assert_eq!(w.len(), 4, "{}", e.name());
        for r in w {
            let close = |a: f64, b: f64| (a - b).abs() < tol;
            assert!(
                close(r.force_x, 4.0 / 44.0),
                "{}: F12 {}",
                e.name(),
                r.force_x
            );
            assert!(close(r.force_y, 0.0), "{}: F12 y {}", e.name(), r.force_y);
            assert!(close(r.intruder_force[1][0], 2.0 / 22.0), "{}", e.name());
            assert!(close(r.intruder_force[0][0], -2.0 / 22.0), "{}", e.name());
        }
        assert_eq!(out.counts.intruder_collisions, 8, "{}", e.name());
    }
}

/// Two grains head-on at ±1 d/t0 with 1.001 d between their surfaces,
/// α = 0.5: they touch at t = 0.5005 (a quarter into the GPU's 251st step of
/// 0.002), the relative speed 2 becomes 1, the energy 1 e0 becomes
/// 0.25 e0, and over [0, 1] ∫E dt = 0.5005·1 + 0.4995·0.25 = 0.625375 e0 t0.
/// The GPU's ∫E dt must count the energy before the contact within its step
/// (the end-of-step energy alone would be 0.75·0.0005 low). Event engine to
/// 10⁻⁹; GPU to 10⁻⁴: its f32 positions, advanced step by step, are off by
/// up to 250 roundings of ulp(4)/2 = 2.4·10⁻⁷ d at the contact, which moves
/// it by up to 3·10⁻⁵ t0.
#[test]
fn head_on_inelastic_pair_dissipates_and_integrates_energy_exactly() {
    let s = common::scene_text(
        r#"
version = 1
[box]
size = 10.0
[grains]
count = 2
[collisions]
restitution = 0.5
collapse_speed = 1e-6
[initial]
temperature = 1.0
[run]
duration = 1.0
"#,
        &[],
    );
    for mut e in engines(&s) {
        place(
            e.as_mut(),
            &[Vec2::new(3.9995, 5.0), Vec2::new(6.0005, 5.0)],
            &[Vec2::new(1.0, 0.0), Vec2::new(-1.0, 0.0)],
        );
        let mut t = vec![Tally::start(0, 1.0)];
        e.advance(1.0, &mut t).unwrap();
        let name = e.name();
        let tol = if name == "event" { 1e-9 } else { 1e-4 };
        assert_eq!(t[0].collisions, 1, "{name}");
        assert!(
            (t[0].energy_dissipated - 0.75).abs() < 1e-6,
            "{name}: {t:?}"
        );
        assert!((t[0].kinetic_end - 0.25).abs() < 1e-6, "{name}: {t:?}");
        assert!(
            (t[0].kinetic_time_integral - 0.625375).abs() < tol,
            "{name}: ∫E dt = {}",
            t[0].kinetic_time_integral
        );
    }
}
