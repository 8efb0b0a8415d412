//! `casimir bench`: engine throughput on a scene from its random start, and
//! the scaling of cost and memory with the number of grains.

use super::run::SceneSource;
use crate::engine::event::EventEngine;
use crate::engine::{Engine, EventCounts};
use crate::error::{Error, Result};
use crate::observe::Tally;
use crate::scene::{self, Scene};
use clap::Args;
use std::time::Instant;

/// `casimir bench`.
#[derive(Args, Debug, Clone)]
pub struct BenchArgs {
    /// Engine to measure: event or gpu.
    #[arg(long, default_value = "event")]
    engine: String,
    /// Scene (default: the elastic-disks preset).
    #[command(flatten)]
    scene: SceneSource,
    /// Grain–grain collisions to time (event engine).
    #[arg(long, default_value_t = 5_000_000)]
    collisions: u64,
    /// Steps to time (GPU engine).
    #[arg(long, default_value_t = 200)]
    steps: u64,
    /// Also measure N = 10³ … 10⁶ grains at the scene's density.
    #[arg(long)]
    scaling: bool,
}

/// One measurement.
#[derive(Debug, Clone, Copy)]
pub struct BenchResult {
    /// Grains.
    pub grains: usize,
    /// Counters over the timed part.
    pub counts: EventCounts,
    /// Seconds.
    pub seconds: f64,
    /// Engine memory per grain (bytes).
    pub bytes_per_grain: f64,
}

impl BenchResult {
    /// Collisions per second.
    pub fn collisions_per_second(&self) -> f64 {
        self.counts.collisions as f64 / self.seconds
    }
    /// Events per second.
    pub fn events_per_second(&self) -> f64 {
        self.counts.total as f64 / self.seconds
    }
}

/// Times the event engine on `scene` for about `collisions` collisions.
pub fn bench_event(scene: &Scene, collisions: u64) -> Result<BenchResult> {
    crate::engine::memory::check(scene)?;
    let mut e = EventEngine::new(scene)?;
    let mut tallies = vec![Tally::start(scene.intruders.len(), 0.0)];
    // A short warm-up so the timed part starts from a running system.
    let t0 = scene.units.time;
    e.advance(0.1 * t0, &mut tallies)?;
    let before = e.counts();
    let start = Instant::now();
    let mut t = e.time();
    while e.counts().collisions - before.collisions < collisions {
        t += 0.5 * t0;
        e.advance(t, &mut tallies)?;
    }
    let seconds = start.elapsed().as_secs_f64();
    let after = e.counts();
    let counts = EventCounts {
        collisions: after.collisions - before.collisions,
        intruder_collisions: after.intruder_collisions - before.intruder_collisions,
        kicks: after.kicks - before.kicks,
        bookkeeping: after.bookkeeping - before.bookkeeping,
        stale: after.stale - before.stale,
        guarded: after.guarded - before.guarded,
        total: after.total - before.total,
    };
    Ok(BenchResult {
        grains: scene.grains,
        counts,
        seconds,
        bytes_per_grain: e.memory_bytes() as f64 / scene.grains as f64,
    })
}

fn print_result(label: &str, r: &BenchResult) {
    println!(
        "{label:<16} N = {:>8}  {:>6.3e} collisions/s  {:>6.3e} events/s  {:>7.1} ns/collision  {:>5.0} B/grain  ({} collisions in {:.2} s)",
        r.grains,
        r.collisions_per_second(),
        r.events_per_second(),
        1e9 / r.collisions_per_second(),
        r.bytes_per_grain,
        r.counts.collisions,
        r.seconds
    );
}

fn print_gpu(label: &str, r: &crate::engine::gpu::bench::GpuBenchResult) {
    println!(
        "{label:<16} N = {:>8} × {} replicas  {:>6.3e} grain-steps/s  {:>6.3e} collisions/s  ({} steps in {:.2} s)",
        r.grains,
        r.replicas,
        r.grain_steps_per_second(),
        r.collisions_per_second(),
        r.steps,
        r.seconds
    );
}

/// Runs the benchmark.
pub fn run(a: &BenchArgs) -> Result<()> {
    let gpu = match a.engine.as_str() {
        "event" => false,
        "gpu" => true,
        other => {
            return Err(Error::input(
                "--engine",
                format!("must be \"event\" or \"gpu\", got \"{other}\""),
            ));
        }
    };
    let mut sets = a.scene.set.clone();
    if gpu {
        sets.insert(0, "run.engine=gpu".into());
    }
    let source = SceneSource {
        file: a.scene.file.clone(),
        preset: a
            .scene
            .preset
            .clone()
            .or_else(|| a.scene.file.is_none().then(|| "elastic-disks".to_string())),
        set: sets,
    };
    let (scene, name) = source.load()?;
    if gpu {
        let r = crate::engine::gpu::bench(&scene, a.steps)?;
        println!(
            "GPU engine on {}; {} (dt = {} t0)",
            r.adapter,
            name,
            scene.gpu.dt / scene.units.time
        );
        print_gpu(&name, &r);
    } else {
        println!(
            "event engine, one core; {} ({} grains, n = {:.3} d⁻²)",
            name, scene.grains, scene.density
        );
        print_result(&name, &bench_event(&scene, a.collisions)?);
    }
    if a.scaling {
        for n in [1_000usize, 10_000, 100_000, 1_000_000] {
            let side = (n as f64 / scene.density).sqrt();
            let s = scaled(&scene, side)?;
            let label = format!("scaling N={n}");
            if gpu {
                print_gpu(&label, &crate::engine::gpu::bench(&s, a.steps)?);
            } else {
                print_result(&label, &bench_event(&s, a.collisions.max(5 * n as u64))?);
            }
        }
    }
    Ok(())
}

/// The scene in a square box of side `side` at the same density.
fn scaled(scene: &Scene, side: f64) -> Result<Scene> {
    let mut f = scene.resolved_file.clone();
    if let Some(b) = f.box_.as_mut() {
        b.lx = Some(side);
        b.ly = Some(side);
    }
    if let Some(g) = f.grains.as_mut() {
        g.count = None;
        g.density = Some(scene.density);
    }
    if f.intruders.is_some() {
        return Err(Error::input(
            "--scaling",
            "measures scenes without intruders (their positions do not scale)",
        ));
    }
    scene::resolve(&f)
}
