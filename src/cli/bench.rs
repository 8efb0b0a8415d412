//! `casimir bench`: engine throughput on a scene from its random start, the
//! scaling of cost and memory with the number of grains, and the cost of
//! each effect a scene may call for (`--effects`).

use super::run::SceneSource;
use crate::engine::event::EventEngine;
use crate::engine::gpu::bench::GpuBenchResult;
use crate::engine::gpu::cost;
use crate::engine::{self, Engine, EventCounts};
use crate::error::{Error, Result};
use crate::observe::Tally;
use crate::scene::{self, Override, Scene};
use crate::simulation::{self, RunOptions};
use clap::Args;
use std::time::Instant;

/// `casimir bench`.
#[derive(Args, Debug, Clone)]
pub struct BenchArgs {
    /// Engine to measure: event or gpu (with --effects also both, the
    /// default there).
    #[arg(long)]
    engine: Option<String>,
    /// Scene (default: the elastic-disks preset).
    #[command(flatten)]
    scene: SceneSource,
    /// Grain–grain collisions to time (event engine).
    #[arg(long, default_value_t = 5_000_000)]
    collisions: u64,
    /// Steps to time (GPU engine).
    #[arg(long, default_value_t = 200)]
    steps: u64,
    /// Also measure N = 10³ … 10⁶ grains at the scene's density (or the
    /// sizes of --sizes).
    #[arg(long)]
    scaling: bool,
    /// Grain counts for --scaling, comma-separated (e.g. 1e4,1e5,1e6,1e7).
    #[arg(long, value_delimiter = ',', value_name = "N,...")]
    sizes: Vec<f64>,
    /// Memory bandwidth (bytes/s) against which the GPU engine's modelled
    /// traffic is reported (default: an H100 SXM's).
    #[arg(long, default_value_t = cost::H100_BANDWIDTH)]
    bandwidth: f64,
    /// The cost per grain per t0 of each effect, on and off (bath, α < 1,
    /// intruders, force windows, drift removal) at n = 0.366 d⁻², L = 60 d
    /// (`--set` applies to every scene, e.g. run.replicas for the GPU).
    #[arg(long)]
    effects: bool,
    /// Measured time per effect scene (t0 of the bath; default 40 for the
    /// event engine, 4 for the GPU engine).
    #[arg(long, allow_negative_numbers = true)]
    duration: Option<f64>,
    /// The event engine's replicas on threads: the wall time of R replicas
    /// on R threads against one replica on one, the same simulated time
    /// each (R = this, e.g. 2; `--duration` t0 of the scene, default 40).
    #[arg(long, value_name = "R")]
    replicas: Option<u32>,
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
    let counts = e.counts().since(&before);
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

fn print_gpu(label: &str, r: &GpuBenchResult, bandwidth: f64) {
    println!(
        "{label:<16} N = {:>8} × {} replicas  {:>6.3e} grain-steps/s  {:>6.3e} collisions/s  {:>8.1} µs/step  {:.2} dispatches/step  model {:.0} B/grain-step: {:.3e} B/s = {:.2}% of {:.3e}  ({} steps in {:.2} s)",
        r.grains,
        r.replicas,
        r.grain_steps_per_second(),
        r.collisions_per_second(),
        1e6 * r.seconds_per_step(),
        r.dispatches_per_step,
        r.model_bytes,
        r.model_bandwidth(),
        100.0 * r.model_bandwidth() / bandwidth,
        bandwidth,
        r.steps,
        r.seconds
    );
}

/// `casimir bench --replicas R`: the wall time of R replicas of the scene
/// on R threads over that of one on one thread, each run the same
/// simulated time from the same start (after a warm-up of 1 t0). Perfect
/// scaling is 1; what exceeds it is what the threads share (memory
/// bandwidth and the last-level cache at large N, and the machine's other
/// work).
fn replicas(a: &BenchArgs, scene: &Scene, name: &str, count: u32) -> Result<()> {
    if count == 0 {
        return Err(Error::input("--replicas", "must be at least 1"));
    }
    let t0 = scene.units.time;
    let span = a.duration.unwrap_or(40.0);
    if !(span.is_finite() && span > 0.0) {
        return Err(Error::input(
            "--duration",
            format!("must be > 0 t0, got {span}"),
        ));
    }
    let time = |r: u32| -> Result<(f64, u64)> {
        let s = crate::compare::variant(scene, &[format!("run.replicas={r}")])?;
        let mut e = engine::build(&s, r as usize)?;
        let nint = s.intruders.len();
        let mut tallies: Vec<Tally> = (0..r).map(|_| Tally::start(nint, 0.0)).collect();
        e.advance(t0, &mut tallies)?;
        let before = e.counts();
        let start = Instant::now();
        // Intervals of 1 t0, as a run advances.
        for k in 1..=span.ceil() as u64 {
            e.advance((1.0 + (k as f64).min(span)) * t0, &mut tallies)?;
        }
        Ok((
            start.elapsed().as_secs_f64(),
            e.counts().since(&before).collisions,
        ))
    };
    println!(
        "event engine replicas on threads; {name} ({} grains a replica, {span} t0 each)",
        scene.grains
    );
    let (one, c1) = time(1)?;
    let (many, cr) = time(count)?;
    println!(
        "1 replica on 1 thread: {one:.3} s ({:.3e} collisions/s); {count} replicas on {count} threads: {many:.3} s ({:.3e} collisions/s); wall-time ratio {:.3}",
        c1 as f64 / one,
        cr as f64 / many,
        many / one
    );
    Ok(())
}

/// Runs the benchmark.
pub fn run(a: &BenchArgs) -> Result<()> {
    if a.effects {
        return effects(a);
    }
    if let Some(r) = a.replicas {
        let source = SceneSource {
            preset: a
                .scene
                .preset
                .clone()
                .or_else(|| a.scene.file.is_none().then(|| "paper-l60".to_string())),
            ..a.scene.clone()
        };
        let (scene, name) = source.load()?;
        if scene.engine != scene::EngineKind::Event {
            return Err(Error::input(
                "--replicas",
                "times the event engine's threads: the GPU engine runs its replicas in one dispatch",
            ));
        }
        return replicas(a, &scene, &name, r);
    }
    let gpu = match a.engine.as_deref().unwrap_or("event") {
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
        print_gpu(&name, &r, a.bandwidth);
    } else {
        println!(
            "event engine, one core; {} ({} grains, n = {:.3} d⁻²)",
            name, scene.grains, scene.density
        );
        print_result(&name, &bench_event(&scene, a.collisions)?);
    }
    if a.scaling || !a.sizes.is_empty() {
        let sizes: Vec<usize> = if a.sizes.is_empty() {
            vec![1_000, 10_000, 100_000, 1_000_000]
        } else {
            a.sizes.iter().map(|&n| n.round() as usize).collect()
        };
        for n in sizes {
            let side = (n as f64 / scene.density).sqrt();
            let s = scaled(&scene, side)?;
            let label = format!("scaling N={n}");
            if gpu {
                // At least ~10⁸ grain-steps for small N, fewer for large.
                let steps = a.steps.max((1e8 / n as f64) as u64).min(20 * a.steps);
                print_gpu(&label, &crate::engine::gpu::bench(&s, steps)?, a.bandwidth);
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

/// The temperature of the driven gas at n = 0.366 d⁻², α = 0.8 (e0; 1.97
/// measured, docs/gpu-engine.md): the bath-free scenes start there.
const EFFECT_TEMPERATURE: f64 = 1.94;

/// The scenes of `--effects`: (label, what it adds, TOML). Time is in t0 of
/// the bath (Γ = 1); the bath-free scenes, whose t0 is set by their
/// temperature, are given the same durations and dt in internal time.
fn effect_scenes(duration: f64, engine: &str) -> Vec<(&'static str, String)> {
    let dt = 0.002;
    let window = 0.5;
    let head = "version = 1\n[box]\nsize = 60.0\n[grains]\ndensity = 0.366\n";
    let bath = "[bath]\ngamma = 1.0\ntau = 0.1\n";
    let intruders = "[intruders]\ndiameter = 8.0\nseparation = 20.0\n";
    let run = |d: f64, window: Option<f64>, dt: f64| {
        let w = window.map_or(String::new(), |w| format!("window = {w}\n"));
        format!(
            "[run]\nduration = {d}\nequilibration = 0.0\n{w}seed = 1\nengine = \"{engine}\"\n[gpu]\ndt = {dt}\n"
        )
    };
    // Internal time per t0 of a bath-free scene at temperature T: 1/√T.
    let t0 = 1.0 / EFFECT_TEMPERATURE.sqrt();
    let cold = format!("[initial]\ntemperature = {EFFECT_TEMPERATURE}\n");
    let alpha = |a: f64| format!("[collisions]\nrestitution = {a}\n");
    vec![
        (
            "nothing: α = 1, no bath",
            format!(
                "{head}{}{cold}{}",
                alpha(1.0),
                run(duration / t0, None, dt / t0)
            ),
        ),
        (
            "bath, α = 1",
            format!(
                "{head}{}{bath}{cold}{}",
                alpha(1.0),
                run(duration, None, dt)
            ),
        ),
        (
            "bath, α = 0.8 (the base)",
            format!("{head}{}{bath}{}", alpha(0.8), run(duration, None, dt)),
        ),
        (
            "base, white bath",
            format!(
                "{head}{}{bath}{}bath_mode = \"white\"\n",
                alpha(0.8),
                run(duration, None, dt)
            ),
        ),
        (
            "base + 2 intruders",
            format!(
                "{head}{}{bath}{intruders}{}",
                alpha(0.8),
                run(duration, None, dt)
            ),
        ),
        (
            "base + 2 intruders + windows",
            format!(
                "{head}{}{bath}{intruders}{}",
                alpha(0.8),
                run(duration, Some(window), dt)
            ),
        ),
        (
            "base + drift removal",
            format!(
                "{head}{}{bath}remove_drift = true\n{}",
                alpha(0.8),
                run(duration, None, dt)
            ),
        ),
        (
            "all (paper-l60 + drift removal)",
            format!(
                "{head}{}{bath}remove_drift = true\n{intruders}{}",
                alpha(0.8),
                run(duration, Some(window), dt)
            ),
        ),
    ]
}

/// One effect scene run on one engine: cost per grain per unit of internal
/// time (t0 of the bath) and collisions per grain per unit time.
struct EffectCost {
    seconds_per_grain_time: f64,
    collisions_per_grain_time: f64,
    /// Seconds per collision (event engine) or per grain-step (GPU engine):
    /// the cost of the engine's unit of work, whatever the temperature.
    seconds_per_unit: f64,
}

fn effect_cost(scene: &Scene) -> Result<EffectCost> {
    let mut e = engine::build(scene, crate::parallel::default_threads())?;
    // Warm-up, not timed: 0.5 t0 of the bath (pipelines compiled, the
    // lattice start melted a little).
    let nint = scene.intruders.len();
    let mut scratch: Vec<Tally> = (0..e.replicas()).map(|_| Tally::start(nint, 0.0)).collect();
    e.advance(0.5, &mut scratch)?;
    let (t_start, c_start) = (e.time(), e.counts());
    let start = Instant::now();
    let out = simulation::run(scene, e.as_mut(), &RunOptions::default())?;
    let seconds = start.elapsed().as_secs_f64();
    let span = e.time() - t_start;
    let grains = scene.grains as f64 * scene.replicas as f64;
    let c = out.counts;
    Ok(EffectCost {
        seconds_per_grain_time: seconds / (grains * span),
        collisions_per_grain_time: 2.0 * (c.collisions - c_start.collisions) as f64
            / (grains * span),
        seconds_per_unit: seconds
            / match scene.engine {
                scene::EngineKind::Gpu => (c.total - c_start.total) as f64,
                scene::EngineKind::Event => (c.collisions - c_start.collisions) as f64,
            },
    })
}

/// `casimir bench --effects`.
fn effects(a: &BenchArgs) -> Result<()> {
    let engines: Vec<&str> = match a.engine.as_deref().unwrap_or("both") {
        "both" => vec!["event", "gpu"],
        e @ ("event" | "gpu") => vec![e],
        other => {
            return Err(Error::input(
                "--engine",
                format!("must be \"event\", \"gpu\" or \"both\", got \"{other}\""),
            ));
        }
    };
    let overrides = a
        .scene
        .set
        .iter()
        .map(|s| s.parse::<Override>())
        .collect::<Result<Vec<_>>>()?;
    println!(
        "cost per grain per t0 (t0 of the bath, Γ = 1; the bath-free scene at T = {EFFECT_TEMPERATURE} e0), n = 0.366 d⁻², L = 60 d"
    );
    println!(
        "| scene | engine | s per grain per t0 | collisions per grain per t0 | ns per collision (event) or grain-step (GPU) |"
    );
    println!("| --- | --- | --- | --- | --- |");
    for engine in engines {
        let gpu = engine == "gpu";
        let duration = a.duration.unwrap_or(if gpu { 4.0 } else { 40.0 });
        for (label, text) in effect_scenes(duration, engine) {
            if !gpu && label.contains("white") {
                continue;
            }
            let scene = scene::parse(&text, label, &overrides)?;
            let c = effect_cost(&scene)?;
            println!(
                "| {label} | {engine} | {:.2e} | {:.2} | {:.0} |",
                c.seconds_per_grain_time,
                c.collisions_per_grain_time,
                1e9 * c.seconds_per_unit
            );
        }
    }
    Ok(())
}
