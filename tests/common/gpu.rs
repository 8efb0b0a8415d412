//! Helpers shared by the GPU tests (`common::gpu`): small scenes and the
//! device-or-skip rule.

use casimir::engine::Engine;
use casimir::engine::event::EventEngine;
use casimir::engine::gpu::{GpuContext, GpuEngine, test_device};
use casimir::observe::Tally;
use casimir::scene::Scene;

/// A scene from TOML text with `--set`-style overrides.
pub use super::scene_text as scene;

/// An elastic gas without bath in an L × L box at density n.
pub fn elastic(l: f64, n: f64, sets: &[&str]) -> Scene {
    let text = format!(
        "version = 1\n[box]\nsize = {l}\n[grains]\ndensity = {n}\n[collisions]\nrestitution = 1.0\n\
         [initial]\ntemperature = 1.0\n[run]\nduration = 10.0\nseed = 3\nengine = \"gpu\"\n"
    );
    scene(&text, sets)
}

/// A driven inelastic gas (Γ = 1, τ = 0.1) with optional intruders.
pub fn driven(l: f64, n: f64, alpha: f64, intruders: bool, sets: &[&str]) -> Scene {
    let intruders_section = if intruders {
        "[intruders]\ndiameter = 4.0\nseparation = 5.0\n"
    } else {
        ""
    };
    let text = format!(
        "version = 1\n[box]\nsize = {l}\n[grains]\ndensity = {n}\n[collisions]\nrestitution = {alpha}\n\
         [bath]\ngamma = 1.0\ntau = 0.1\n{intruders_section}[run]\nduration = 10.0\nseed = 5\nengine = \"gpu\"\n"
    );
    scene(&text, sets)
}

/// An engine for `scene` on the test device, or `None` to skip.
pub fn engine(ctx: &GpuContext, scene: &Scene) -> GpuEngine {
    GpuEngine::with_context(scene, ctx.clone()).unwrap()
}

/// The device, or `None` (the test then returns early).
pub fn device() -> Option<GpuContext> {
    test_device()
}

/// Advances `e` by `t` in intervals of `chunk`, returning each interval's
/// tallies (one per replica), for tests that pool them their own way.
pub fn intervals(e: &mut dyn Engine, t: f64, chunk: f64) -> Vec<Vec<Tally>> {
    let t0 = e.time();
    (1..=(t / chunk).round() as u64)
        .map(|k| {
            let mut ts: Vec<Tally> = e
                .kinetic_energy()
                .iter()
                .map(|&x| Tally::start(0, x))
                .collect();
            e.advance(t0 + k as f64 * chunk, &mut ts).unwrap();
            ts
        })
        .collect()
}

/// Empty tallies for each replica of `e`, starting at its kinetic energies.
pub fn tallies(s: &Scene, e: &dyn Engine) -> Vec<Tally> {
    e.kinetic_energy()
        .iter()
        .map(|&k| Tally::start(s.intruders.len(), k))
        .collect()
}

/// The small driven box (L = 20, n = 0.366, α = 0.8) on both engines, the
/// GPU with 4 replicas at dt = 0.002, both advanced to t = 10: the common
/// start of the GPU-against-event comparisons. `sets` apply to both.
pub fn driven_pair(ctx: GpuContext, sets: &[&str]) -> (Scene, GpuEngine, Scene, EventEngine) {
    let mut gsets = sets.to_vec();
    gsets.extend(["run.replicas=4", "gpu.dt=0.002"]);
    let mut esets = sets.to_vec();
    esets.push("run.engine=\"event\"");
    let gs = driven(20.0, 0.366, 0.8, false, &gsets);
    let es = driven(20.0, 0.366, 0.8, false, &esets);
    let mut g = GpuEngine::with_context(&gs, ctx).unwrap();
    let mut ev = EventEngine::new(&es).unwrap();
    let mut w = tallies(&gs, &g);
    g.advance(10.0, &mut w).unwrap();
    let mut w = tallies(&es, &ev);
    ev.advance(10.0, &mut w).unwrap();
    (gs, g, es, ev)
}
