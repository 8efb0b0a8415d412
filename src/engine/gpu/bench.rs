//! Throughput of the GPU engine: grain-steps and collisions per second of
//! wall-clock time on a scene from its random start, with what the cost
//! model ([`super::cost`]) says the steps moved.

use super::GpuEngine;
use super::cost::{self, Config, Load};
use crate::engine::Engine;
use crate::error::Result;
use crate::observe::Tally;
use crate::scene::Scene;
use std::time::Instant;

/// One GPU measurement.
#[derive(Debug, Clone)]
pub struct GpuBenchResult {
    /// Grains per replica.
    pub grains: usize,
    /// Replicas.
    pub replicas: u32,
    /// Steps timed.
    pub steps: u64,
    /// Grain–grain collisions in the timed part (all replicas).
    pub collisions: u64,
    /// Wall-clock seconds of the timed part.
    pub seconds: f64,
    /// The adapter.
    pub adapter: String,
    /// Dispatches per step the engine recorded in the timed part.
    pub dispatches_per_step: f64,
    /// Bytes per grain-step the cost model gives for the timed part's
    /// contacts.
    pub model_bytes: f64,
}

impl GpuBenchResult {
    /// Grain-steps (all replicas) per second.
    pub fn grain_steps_per_second(&self) -> f64 {
        self.grains as f64 * self.replicas as f64 * self.steps as f64 / self.seconds
    }

    /// Collisions per second.
    pub fn collisions_per_second(&self) -> f64 {
        self.collisions as f64 / self.seconds
    }

    /// Wall-clock seconds per step.
    pub fn seconds_per_step(&self) -> f64 {
        self.seconds / self.steps as f64
    }

    /// The memory traffic the cost model says the steps moved, per second.
    pub fn model_bandwidth(&self) -> f64 {
        self.grain_steps_per_second() * self.model_bytes
    }
}

/// Times `steps` steps of the GPU engine on `scene` after a short warm-up
/// (pipeline compilation and first submissions are not timed). The steps
/// run as one interval, so the only readback is at its end.
pub fn bench(scene: &Scene, steps: u64) -> Result<GpuBenchResult> {
    crate::engine::memory::check(scene)?;
    let mut e = GpuEngine::new(scene)?;
    let nint = scene.intruders.len();
    let k = scene.replicas as usize;
    let mut tallies: Vec<Tally> = (0..k).map(|_| Tally::start(nint, 0.0)).collect();
    let dt = scene.gpu.dt;
    let warm = (steps / 10).clamp(1, 100);
    e.advance(warm as f64 * dt, &mut tallies)?;
    let before = e.counts();
    let t_start = e.time();
    e.reset_record();
    let start = Instant::now();
    e.advance(t_start + steps as f64 * dt, &mut tallies)?;
    let seconds = start.elapsed().as_secs_f64();
    let after = e.counts();
    let record = e.record();
    let config = Config::of(scene);
    let grain_steps = (scene.grains as u64 * k as u64 * steps) as f64;
    // Each collision moves two grains, each intruder contact one.
    let contacts = (2 * (after.collisions - before.collisions)
        + (after.intruder_collisions - before.intruder_collisions)) as f64
        / grain_steps;
    let model = cost::step_cost(&config, &Load::at(&config, contacts), record.steps.max(1));
    Ok(GpuBenchResult {
        grains: scene.grains,
        replicas: scene.replicas,
        steps,
        collisions: after.collisions - before.collisions,
        seconds,
        adapter: e.context().describe(),
        dispatches_per_step: record.total() as f64 / record.steps.max(1) as f64,
        model_bytes: model.bytes,
    })
}
