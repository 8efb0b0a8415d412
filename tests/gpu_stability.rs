//! Hard cases at the largest accepted dt for 10⁴ steps: dense and strongly
//! inelastic, grains 10× faster than thermal, crowded intruder surfaces.
//! Checked: every number finite, no overlap deeper than [`OVERLAP_TOL`],
//! energy balance within [`BALANCE_TOL`], no speed-limit refusal.

mod common;

use casimir::engine::Engine;
use casimir::engine::gpu::{GpuEngine, layout::Grain, max_dt};
use casimir::observe::Tally;
use casimir::scene::Scene;
use common::gpu::*;

/// Deepest overlap allowed (d). A contact the two rounds of a step leave
/// unresolved (a grain's third contact in one step) is made at the start of
/// the next step, after the pair has moved on for at most one step: its
/// depth is at most the relative displacement in a step, which the dt limit
/// keeps near 2·RMS_STEP = 0.025 d for thermal grains.
const OVERLAP_TOL: f64 = 0.05;
/// Energy residual relative to the energy injected (or to the kinetic
/// energy without bath): f32 rounding of ~10⁶ contacts.
const BALANCE_TOL: f64 = 1e-3;

fn overlaps(s: &Scene, g: &[Grain]) -> f64 {
    let n = s.grains;
    let mut worst = 0.0f64;
    for rep in g.chunks(n) {
        for (i, a) in rep.iter().enumerate() {
            for b in &rep[i + 1..] {
                let dx = casimir::physics::lattice::min_image_x((a[0] - b[0]) as f64, s.lx);
                let dy = casimir::physics::lattice::min_image_x((a[1] - b[1]) as f64, s.ly);
                worst = worst.max(1.0 - (dx * dx + dy * dy).sqrt());
            }
            for w in &s.intruders {
                let dx = casimir::physics::lattice::min_image_x(a[0] as f64 - w.x, s.lx);
                let dy = casimir::physics::lattice::min_image_x(a[1] as f64 - w.y, s.ly);
                worst = worst.max(0.5 * (w.diameter + 1.0) - (dx * dx + dy * dy).sqrt());
            }
        }
    }
    worst
}

/// Runs 10⁴ steps in 10 intervals and checks the invariants.
fn hard_run(name: &str, s: &Scene, e: &mut GpuEngine) {
    let dt = s.gpu.dt;
    let (mut worst, mut res, mut scale, mut coll) = (0.0f64, 0.0, 0.0, 0u64);
    for k in 1..=10 {
        let mut ts: Vec<Tally> = e
            .kinetic_energy()
            .iter()
            .map(|&x| Tally::start(s.intruders.len(), x))
            .collect();
        e.advance(e.time() + 1000.0 * dt, &mut ts)
            .unwrap_or_else(|err| panic!("{name}: interval {k}: {err}"));
        let g = e.read_grains();
        assert!(g.iter().flatten().all(|x| x.is_finite()), "{name}: finite");
        worst = worst.max(overlaps(s, &g));
        for t in &ts {
            assert!(t.kinetic_end.is_finite() && t.virial.is_finite());
            res += t.energy_residual();
            scale += if t.energy_injected > 0.0 {
                t.energy_injected
            } else {
                t.kinetic_start / 10.0
            };
            coll += t.collisions + t.intruder_collisions;
        }
    }
    let rel = res.abs() / scale;
    eprintln!(
        "{name}: dt {dt:.5}, {coll} contacts, deepest overlap {worst:.2e} d, energy residual {rel:.2e}"
    );
    assert!(worst < OVERLAP_TOL, "{name}: overlap {worst}");
    assert!(rel < BALANCE_TOL, "{name}: energy residual {rel}");
}

/// The scene with dt set to the largest accepted value.
fn at_max_dt(s: Scene) -> Scene {
    let dt = max_dt(&s) / s.units.time;
    let text = s.to_toml();
    scene(&text, &[&format!("gpu.dt={dt}")])
}

#[test]
fn dense_strongly_inelastic_gas_stays_finite_and_apart() {
    let Some(ctx) = device() else { return };
    for mode in ["white", "poisson"] {
        let s = at_max_dt(driven(
            12.0,
            0.8,
            0.5,
            false,
            &["run.replicas=2", &format!("gpu.bath_mode=\"{mode}\"")],
        ));
        let mut e = GpuEngine::with_context(&s, ctx.clone()).unwrap();
        hard_run(&format!("n = 0.8, α = 0.5, {mode}"), &s, &mut e);
    }
}

#[test]
fn grains_ten_times_faster_than_thermal_are_handled() {
    let Some(ctx) = device() else { return };
    // Elastic gas; every tenth grain gets 10× the rms speed √(2T).
    let s = at_max_dt(elastic(14.0, 0.5, &[]));
    let mut e = GpuEngine::with_context(&s, ctx).unwrap();
    let mut snap = e.snapshot();
    for r in &mut snap.replicas {
        for v in r.velocities.iter_mut().step_by(10) {
            let norm = (v.x * v.x + v.y * v.y).sqrt().max(1e-9);
            let target = 10.0 * (2.0 * s.initial_temperature).sqrt();
            *v = casimir::physics::Vec2::new(v.x / norm * target, v.y / norm * target);
        }
    }
    e.restore(&snap).unwrap();
    hard_run("10× fast grains", &s, &mut e);
}

#[test]
fn crowded_intruder_surfaces_stay_finite_and_apart() {
    let Some(ctx) = device() else { return };
    // Four intruders of D = 3 on a square with 0.6 d gaps (too narrow for a
    // grain), dense and inelastic.
    let mut text = String::from(
        "version = 1\n[box]\nsize = 14.0\n[grains]\ndensity = 0.7\n[collisions]\nrestitution = 0.5\n\
         [bath]\ngamma = 1.0\ntau = 0.1\n[run]\nduration = 1.0\nseed = 9\nengine = \"gpu\"\nreplicas = 2\n",
    );
    for (x, y) in [(5.4, 5.4), (8.6, 5.4), (5.4, 8.6), (8.6, 8.6)] {
        text.push_str(&format!(
            "[[intruders.list]]\nx = {x}\ny = {y}\ndiameter = 2.6\n"
        ));
    }
    let s = at_max_dt(scene(&text, &[]));
    let mut e = GpuEngine::with_context(&s, ctx).unwrap();
    hard_run("crowded intruders", &s, &mut e);
}
