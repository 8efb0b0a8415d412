//! Helpers shared by the GPU tests (included with `mod gpu_support;`): small
//! scenes and the device-or-skip rule.
#![allow(dead_code)]

use casimir::engine::Engine;
use casimir::engine::gpu::{GpuContext, GpuEngine, test_device};
use casimir::observe::Tally;
use casimir::scene::{self, Override, Scene};

/// A scene from TOML text with `--set`-style overrides.
pub fn scene(text: &str, sets: &[&str]) -> Scene {
    let overrides: Vec<Override> = sets.iter().map(|s| s.parse().unwrap()).collect();
    scene::parse(text, "test", &overrides).unwrap()
}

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
    let walls = if intruders {
        "[intruders]\ndiameter = 4.0\nseparation = 5.0\n"
    } else {
        ""
    };
    let text = format!(
        "version = 1\n[box]\nsize = {l}\n[grains]\ndensity = {n}\n[collisions]\nrestitution = {alpha}\n\
         [bath]\ngamma = 1.0\ntau = 0.1\n{walls}[run]\nduration = 10.0\nseed = 5\nengine = \"gpu\"\n"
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
