//! Cross-validation of the engines: one scene run on the exact event engine
//! (several seeds) and on the GPU engine (replicas), every shared
//! observable compared with its standard errors and the GPU engine's stated
//! bias allowance ([`crate::engine::gpu::bias`]); and the sweep of the GPU
//! time step that measures what accuracy costs ([`accuracy`]).

pub mod accuracy;
pub mod report;

use crate::engine;
use crate::engine::gpu::bias::{self, Observable};
use crate::engine::gpu::{GpuContext, GpuEngine};
use crate::error::{Error, Result};
use crate::observe::{Recorder, ks, pooled_stats};
use crate::parallel;
use crate::scene::{BathMode, EngineKind, Override, Scene};
use crate::simulation::{self, RunOptions};
use serde::Serialize;

/// Standard errors of the difference within which two values agree (beyond
/// the bias allowance). With about ten compared observables, 3σ keeps the
/// chance that an agreeing pair of runs is called different near 3%.
pub const AGREE_SIGMAS: f64 = 3.0;

/// Smallest KS p-value at which the two F12 distributions are taken to be
/// the same.
pub const KS_MIN_P: f64 = 1e-3;

/// The scene as given with overrides applied, resolved again (so every
/// check runs, and defaults derived from a changed key follow it:
/// [`Scene::with`]).
pub fn variant(scene: &Scene, sets: &[String]) -> Result<Scene> {
    let overrides = sets
        .iter()
        .map(|s| s.parse::<Override>())
        .collect::<Result<Vec<_>>>()?;
    scene.with(&overrides)
}

/// One engine's runs of a scene, pooled.
#[derive(Debug, Clone)]
pub struct EngineRun {
    /// Which engine.
    pub engine: EngineKind,
    /// The observables of all copies (GPU replicas or event seeds) as
    /// replicas of one run.
    pub recorder: Recorder,
    /// Compute seconds: the GPU run's wall time, or the sum of the event
    /// runs' wall times (each on one core).
    pub seconds: f64,
    /// Grains per copy.
    pub grains: usize,
    /// Copies (replicas or seeds).
    pub copies: u32,
    /// Simulated time per copy, equilibration included (t0).
    pub simulated_t0: f64,
    /// The adapter (GPU) as name and backend.
    pub adapter: Option<(String, String)>,
    /// Whether every copy reached its planned duration.
    pub complete: bool,
}

impl EngineRun {
    /// Compute seconds per grain per t0 of simulated time.
    pub fn seconds_per_grain_t0(&self) -> f64 {
        self.seconds / (self.grains as f64 * self.copies as f64 * self.simulated_t0)
    }
}

fn simulated_t0(s: &Scene) -> f64 {
    (s.equilibration + s.duration) / s.units.time
}

/// The overrides that turn `scene` into its GPU run: the engine, the time
/// step `dt` (t0) and bath mode `mode` where given, then `extra` (keys
/// changed for the GPU run only).
fn gpu_sets(dt: Option<f64>, mode: Option<BathMode>, extra: &[String]) -> Vec<String> {
    let mut sets = vec!["run.engine=\"gpu\"".to_string()];
    if let Some(dt) = dt {
        sets.push(format!("gpu.dt={dt}"));
    }
    if let Some(m) = mode {
        sets.push(format!("gpu.bath_mode=\"{}\"", m.name()));
    }
    sets.extend(extra.iter().cloned());
    sets
}

/// Runs `scene` on the GPU engine (its `run.replicas` copies) on `ctx`,
/// with time step `dt` (t0) and bath mode `mode` where given, and the
/// overrides `extra` applied to the GPU run only.
pub fn run_gpu(
    scene: &Scene,
    ctx: &GpuContext,
    dt: Option<f64>,
    mode: Option<BathMode>,
    extra: &[String],
    opts: &RunOptions,
) -> Result<(Scene, EngineRun)> {
    let s = variant(scene, &gpu_sets(dt, mode, extra))?;
    let mut e = GpuEngine::with_context(&s, ctx.clone())?;
    let out = simulation::run(&s, &mut e, opts)?;
    let run = EngineRun {
        engine: EngineKind::Gpu,
        recorder: out.recorder,
        seconds: out.wall_seconds,
        grains: s.grains,
        copies: s.replicas,
        simulated_t0: simulated_t0(&s),
        adapter: Some((ctx.info.name.clone(), format!("{:?}", ctx.info.backend))),
        complete: out.complete,
    };
    Ok((s, run))
}

/// Runs `scene` on the event engine with `seeds` consecutive seeds from the
/// scene's, one run per thread on up to `opts.threads` threads (each run
/// on one); the results are pooled in seed order, so they do not depend on
/// the thread count.
pub fn run_event(scene: &Scene, seeds: u32, opts: &RunOptions) -> Result<EngineRun> {
    let base = variant(
        scene,
        &["run.engine=\"event\"".into(), "run.replicas=1".into()],
    )?;
    let scenes = (0..seeds.max(1) as u64)
        .map(|k| variant(&base, &[format!("run.seed={}", base.seed + k)]))
        .collect::<Result<Vec<_>>>()?;
    let threads = opts.threads.unwrap_or_else(parallel::default_threads);
    let one = RunOptions {
        threads: Some(1),
        ..opts.clone()
    };
    let outs = parallel::map(threads, scenes.len(), |k| {
        let s = &scenes[k];
        engine::build(s, 1).and_then(|mut e| simulation::run(s, e.as_mut(), &one))
    })
    .into_iter()
    .collect::<Result<Vec<_>>>()?;
    let complete = outs.iter().all(|o| o.complete);
    let seconds = outs.iter().map(|o| o.wall_seconds).sum();
    Ok(EngineRun {
        engine: EngineKind::Event,
        recorder: Recorder::pool(outs.into_iter().map(|o| o.recorder).collect()),
        seconds,
        grains: base.grains,
        copies: scenes.len() as u32,
        simulated_t0: simulated_t0(&base),
        adapter: None,
        complete,
    })
}

/// One compared observable (reported units).
#[derive(Debug, Clone, Serialize)]
pub struct Line {
    /// `temperature`, `drift_energy`, `collision_frequency`, `pressure`,
    /// `energy_balance`, `force_mean`, `force_std`, `force_y_mean`,
    /// `intruderK_force_x`, `force_histogram_ks`, `velocity_kurtosis`.
    pub name: String,
    /// Unit of the values.
    pub unit: &'static str,
    /// Event engine value (null for the KS line).
    pub event: Option<f64>,
    /// Its standard error.
    pub event_stderr: Option<f64>,
    /// GPU engine value (null for the KS line).
    pub gpu: Option<f64>,
    /// Its standard error.
    pub gpu_stderr: Option<f64>,
    /// The GPU engine's bias allowance at this dt, in the values' unit (for
    /// the KS line: the smallest accepted p-value).
    pub allowance: f64,
    /// KS statistic (KS line only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub statistic: Option<f64>,
    /// KS p-value (KS line only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub p_value: Option<f64>,
    /// Whether both errors reached their block-averaging plateau.
    pub errors_reliable: bool,
    /// `agree`; `disagree`; or `undecided`: the difference exceeds errors
    /// that reached no plateau (so are lower bounds), which shows neither.
    pub verdict: Verdict,
    /// Whether the two agree (`verdict` is `agree`).
    pub agree: bool,
}

/// The outcome of a comparison.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    /// Within the combined errors plus the allowance.
    Agree,
    /// Outside them, with errors that reached their plateau.
    Disagree,
    /// Outside them, but the errors are lower bounds.
    Undecided,
}

impl Verdict {
    fn of(within: bool, reliable: bool) -> Self {
        match (within, reliable) {
            (true, _) => Verdict::Agree,
            (false, true) => Verdict::Disagree,
            (false, false) => Verdict::Undecided,
        }
    }

    /// The worst of a set of verdicts (disagree over undecided over agree).
    pub fn worst(vs: impl IntoIterator<Item = Verdict>) -> Verdict {
        vs.into_iter().fold(Verdict::Agree, |a, b| match (a, b) {
            (Verdict::Disagree, _) | (_, Verdict::Disagree) => Verdict::Disagree,
            (Verdict::Undecided, _) | (_, Verdict::Undecided) => Verdict::Undecided,
            _ => Verdict::Agree,
        })
    }
}

impl Line {
    fn values(
        name: &str,
        unit: &'static str,
        e: (f64, f64),
        g: (f64, f64),
        allowance: f64,
        reliable: bool,
    ) -> Self {
        let combined = (e.1 * e.1 + g.1 * g.1).sqrt();
        let within =
            combined.is_finite() && (g.0 - e.0).abs() <= AGREE_SIGMAS * combined + allowance;
        let verdict = Verdict::of(within, reliable && combined.is_finite());
        Line {
            name: name.into(),
            unit,
            event: Some(e.0),
            event_stderr: Some(e.1),
            gpu: Some(g.0),
            gpu_stderr: Some(g.1),
            allowance,
            statistic: None,
            p_value: None,
            errors_reliable: reliable,
            verdict,
            agree: verdict == Verdict::Agree,
        }
    }

    /// Difference GPU − event in units of the combined error (NaN for KS).
    pub fn z(&self) -> f64 {
        match (self.event, self.event_stderr, self.gpu, self.gpu_stderr) {
            (Some(e), Some(se), Some(g), Some(sg)) => (g - e) / (se * se + sg * sg).sqrt(),
            _ => f64::NAN,
        }
    }
}

/// The GPU side of a comparison.
#[derive(Debug, Clone, Serialize)]
pub struct GpuSide {
    /// Time step (t0).
    pub dt: f64,
    /// `poisson` or `white`.
    pub bath_mode: &'static str,
    /// Adapter name.
    pub adapter: String,
    /// Backend (Vulkan, Metal, …).
    pub backend: String,
    /// Replicas.
    pub replicas: u32,
    /// Compute seconds per grain per t0.
    pub seconds_per_grain_t0: f64,
}

/// The event side of a comparison.
#[derive(Debug, Clone, Serialize)]
pub struct EventSide {
    /// Seeds run.
    pub seeds: u32,
    /// Compute seconds (one core) per grain per t0.
    pub seconds_per_grain_t0: f64,
}

/// `validate.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    /// Format version.
    pub version: u32,
    /// Whether every line agrees.
    pub agree: bool,
    /// The worst line's verdict.
    pub verdict: Verdict,
    /// Standard errors allowed beyond the allowance.
    pub sigmas: f64,
    /// Measured time per copy (t0).
    pub duration: f64,
    /// The GPU run.
    pub gpu: GpuSide,
    /// The event runs.
    pub event: EventSide,
    /// The compared observables.
    pub observables: Vec<Line>,
}

/// The standard deviation of the pooled F12 samples and its standard error,
/// from the block-averaged mean of the squared deviations (correlation and
/// non-Gaussian tails included): se(σ) = se(σ²)/(2σ).
pub fn std_with_error(series: &[Vec<f64>]) -> (f64, f64) {
    let all: Vec<f64> = series.iter().flatten().copied().collect();
    let n = all.len() as f64;
    let mean = all.iter().sum::<f64>() / n;
    let sq: Vec<Vec<f64>> = series
        .iter()
        .map(|x| {
            x.iter()
                .map(|f| (f - mean).powi(2) * n / (n - 1.0))
                .collect()
        })
        .collect();
    let v = pooled_stats(&sq);
    let sigma = v.mean.sqrt();
    (sigma, v.stderr / (2.0 * sigma))
}

/// Compares an event run and a GPU run; `scene` is the GPU run's (its time
/// step and bath mode set the allowances).
pub fn compare(scene: &Scene, event: &EngineRun, gpu: &EngineRun) -> Comparison {
    let oe = event.recorder.observables();
    let og = gpu.recorder.observables();
    let allow = |o: Observable| bias::allowance(scene, o);
    let reliable = |f: &str| oe.stderr.reliable(f) && og.stderr.reliable(f);
    let mut lines = vec![Line::values(
        "temperature",
        "e0",
        (oe.temperature, oe.stderr.temperature),
        (og.temperature, og.stderr.temperature),
        allow(Observable::Temperature) * oe.temperature.abs(),
        reliable("temperature"),
    )];
    if scene.bath.is_some() {
        lines.push(Line::values(
            "drift_energy",
            "e0",
            (oe.drift_energy, oe.stderr.drift_energy),
            (og.drift_energy, og.stderr.drift_energy),
            allow(Observable::Temperature) * oe.drift_energy.abs(),
            reliable("drift_energy"),
        ));
    }
    lines.push(Line::values(
        "collision_frequency",
        "1/t0",
        (oe.collision_frequency, oe.stderr.collision_frequency),
        (og.collision_frequency, og.stderr.collision_frequency),
        allow(Observable::CollisionFrequency) * oe.collision_frequency.abs(),
        reliable("collision_frequency"),
    ));
    lines.push(Line::values(
        "pressure",
        "e0/d^2",
        (oe.pressure, oe.stderr.pressure),
        (og.pressure, og.stderr.pressure),
        allow(Observable::Pressure) * oe.pressure.abs(),
        reliable("pressure"),
    ));
    lines.push(Line::values(
        "energy_balance",
        "relative",
        (
            oe.energy_balance_relative,
            oe.stderr.energy_balance_relative,
        ),
        (
            og.energy_balance_relative,
            og.stderr.energy_balance_relative,
        ),
        allow(Observable::EnergyBalance),
        reliable("energy_balance_relative"),
    ));
    if let (Some(fe), Some(fg)) = (oe.force, og.force) {
        let rel = fe.plateau && fg.plateau;
        lines.push(Line::values(
            "force_mean",
            "e0/d",
            (fe.mean, fe.stderr),
            (fg.mean, fg.stderr),
            allow(Observable::Pressure) * fe.mean.abs(),
            rel,
        ));
        let se = std_with_error(&event.recorder.force_series());
        let sg = std_with_error(&gpu.recorder.force_series());
        lines.push(Line::values(
            "force_std",
            "e0/d",
            se,
            sg,
            allow(Observable::ForceStd) * se.0,
            rel,
        ));
        if let (Some(ye), Some(yg)) = (oe.force_y, og.force_y) {
            // Zero by symmetry in both engines: no allowance.
            lines.push(Line::values(
                "force_y_mean",
                "e0/d",
                (ye.mean, ye.stderr),
                (yg.mean, yg.stderr),
                0.0,
                ye.plateau && yg.plateau,
            ));
        }
        for (k, (ie, ig)) in oe.intruder_force.iter().zip(&og.intruder_force).enumerate() {
            lines.push(Line::values(
                &format!("intruder{}_force_x", k + 1),
                "e0/d",
                (ie[0].mean, ie[0].stderr),
                (ig[0].mean, ig[0].stderr),
                allow(Observable::Pressure) * ie[0].mean.abs(),
                ie[0].plateau && ig[0].plateau,
            ));
        }
        let (a, b) = (event.recorder.force_samples(), gpu.recorder.force_samples());
        let eff = |s: &crate::observe::SeriesStats| (s.std / s.stderr).powi(2).min(s.count as f64);
        let t = ks::two_sample(&a, &b, eff(&fe), eff(&fg));
        lines.push(Line {
            name: "force_histogram_ks".into(),
            unit: "1",
            event: None,
            event_stderr: None,
            gpu: None,
            gpu_stderr: None,
            allowance: KS_MIN_P,
            statistic: Some(t.statistic),
            p_value: Some(t.p_value),
            errors_reliable: rel,
            verdict: Verdict::of(t.p_value >= KS_MIN_P, rel),
            agree: t.p_value >= KS_MIN_P,
        });
    }
    if let (Some(ke), Some(kg)) = (oe.velocity_kurtosis, og.velocity_kurtosis) {
        lines.push(Line::values(
            "velocity_kurtosis",
            "1",
            (ke.mean, ke.stderr),
            (kg.mean, kg.stderr),
            allow(Observable::VelocityKurtosis),
            ke.plateau && kg.plateau,
        ));
    }
    let (name, backend) = gpu.adapter.clone().unwrap_or_default();
    Comparison {
        version: 1,
        agree: lines.iter().all(|l| l.agree),
        verdict: Verdict::worst(lines.iter().map(|l| l.verdict)),
        sigmas: AGREE_SIGMAS,
        duration: oe.duration,
        gpu: GpuSide {
            dt: scene.gpu.dt / scene.units.time,
            bath_mode: scene.gpu.bath_mode.name(),
            adapter: name,
            backend,
            replicas: gpu.copies,
            seconds_per_grain_t0: gpu.seconds_per_grain_t0(),
        },
        event: EventSide {
            seeds: event.copies,
            seconds_per_grain_t0: event.seconds_per_grain_t0(),
        },
        observables: lines,
    }
}

/// Checks that a scene can be compared: the GPU engine must accept its GPU
/// run (time step `dt`, t0, where given; `extra` overrides for the GPU
/// only), which is returned.
pub fn check(scene: &Scene, dt: Option<f64>, extra: &[String]) -> Result<Scene> {
    let s = variant(scene, &gpu_sets(dt, None, extra))?;
    engine::check(&s)?;
    if s.duration <= 0.0 {
        return Err(Error::input(
            "run.duration",
            "must be > 0 to compare engines",
        ));
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Differences within the errors agree whatever the errors' quality;
    /// beyond them they disagree only with errors that reached a plateau
    /// (lower-bound errors cannot show a difference), and the worst line
    /// decides the run.
    #[test]
    fn verdicts_follow_the_reliability_of_the_errors() {
        let l = |e: f64, g: f64, se: f64, rel: bool| {
            Line::values("x", "1", (e, se), (g, se), 0.0, rel).verdict
        };
        assert_eq!(l(1.0, 1.01, 0.01, true), Verdict::Agree);
        assert_eq!(l(1.0, 1.01, 0.01, false), Verdict::Agree);
        assert_eq!(l(1.0, 1.5, 0.01, true), Verdict::Disagree);
        assert_eq!(l(1.0, 1.5, 0.01, false), Verdict::Undecided);
        assert_eq!(l(1.0, 1.0, f64::NAN, true), Verdict::Undecided);
        use Verdict::*;
        assert_eq!(Verdict::worst([Agree, Undecided, Agree]), Undecided);
        assert_eq!(Verdict::worst([Undecided, Disagree]), Disagree);
        assert_eq!(Verdict::worst([]), Agree);
    }
}
