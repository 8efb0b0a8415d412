//! What accuracy costs, for either engine's one knob. The GPU engine's time
//! step is swept against one event-engine reference; the event engine's
//! bath kick interval τ_bath (its only approximation: the model's bath is
//! white noise, and the engine kicks at Poisson times of mean τ_bath) is
//! swept against its smallest value. For each setting, the relative error
//! of the temperature, collision frequency, pressure, σ_F and the mean
//! force (with windows and two intruders) and the velocity kurtosis (as a
//! difference), with error bars from both runs, and each run's cost in
//! compute seconds per grain per t0; then, per observable, a fit of the
//! error to c·(x^p − x_ref^p) (x the knob, x_ref the reference's: 0 for the
//! exact event engine), and the largest setting that keeps the temperature
//! (and, for τ_bath, the mean force) within 1% and 0.1%.

use super::{EngineRun, run_event, run_gpu, std_with_error, variant};
use crate::engine::gpu::{GpuContext, max_dt};
use crate::error::{Error, Result};
use crate::observe::Observables;
use crate::scene::{BathMode, Scene};
use crate::simulation::RunOptions;
use serde::Serialize;

/// Observables the sweeps measure, in output order.
pub const OBSERVABLES: [&str; 6] = [
    "temperature",
    "collision_frequency",
    "pressure",
    "force_std",
    "force_mean",
    "velocity_kurtosis",
];

/// Targets of the relative error for which a setting is recommended.
pub const TARGETS: [f64; 2] = [0.01, 0.001];

/// The default GPU sweep: the largest accepted dt (t0) and its halves down
/// to 1/16 of it.
pub fn default_dts(scene: &Scene) -> Result<Vec<f64>> {
    let gpu = variant(scene, &["run.engine=\"gpu\"".into()])?;
    let top = max_dt(&gpu) / gpu.units.time;
    Ok((0..5).map(|k| top / f64::powi(2.0, k)).collect())
}

/// The default τ_bath sweep (t0): from three times the presets' 0.1 t0
/// down to a tenth of it, where the kicks cost about ten times the
/// collisions on paper-l60.
pub const DEFAULT_TAUS: [f64; 4] = [0.3, 0.1, 0.03, 0.01];

/// Observables whose error is judged absolutely (their value is near zero,
/// so a relative error means little): the fits use `error` for them.
pub const ABSOLUTE: [&str; 2] = ["velocity_kurtosis", "force_mean"];

/// The setting a sweep varies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Knob {
    /// The GPU engine's time step (t0), against the event engine.
    Dt,
    /// The event engine's mean time between a grain's kicks (t0), against
    /// its smallest value in the sweep.
    BathTau,
}

impl Knob {
    /// The name of its column.
    pub fn name(self) -> &'static str {
        match self {
            Knob::Dt => "dt",
            Knob::BathTau => "bath_tau",
        }
    }

    /// The engine whose setting it is.
    pub fn engine(self) -> &'static str {
        match self {
            Knob::Dt => "gpu",
            Knob::BathTau => "event",
        }
    }
}

/// One (bath mode, setting, observable) of a sweep (reported units).
#[derive(Debug, Clone, Serialize)]
pub struct Point {
    /// The engine of the swept run: `gpu` or `event`.
    pub engine: &'static str,
    /// `poisson` or `white` (the event engine's kicks are Poisson's).
    pub bath_mode: &'static str,
    /// GPU time step (t0); null for the event engine.
    pub dt: Option<f64>,
    /// Mean time between a grain's kicks (t0); null without a bath.
    pub bath_tau: Option<f64>,
    /// Observable name.
    pub observable: &'static str,
    /// The swept run's value.
    pub value: f64,
    /// Its standard error.
    pub value_stderr: f64,
    /// The reference's value (the event engine; for a τ_bath sweep, at the
    /// smallest τ_bath).
    pub reference: f64,
    /// Its standard error.
    pub reference_stderr: f64,
    /// value − reference (the observable's unit).
    pub error: f64,
    /// Its standard error from both runs.
    pub error_stderr: f64,
    /// (value − reference)/|reference|.
    pub relative_error: f64,
    /// Its standard error from both runs.
    pub relative_error_stderr: f64,
    /// GPU compute seconds per grain per t0 (GPU sweep).
    pub gpu_seconds_per_grain_t0: Option<f64>,
    /// Event engine compute seconds (one core) per grain per t0: the
    /// reference's in a GPU sweep, this setting's in a τ_bath sweep.
    pub event_seconds_per_grain_t0: f64,
}

impl Point {
    /// The swept setting's value (dt or τ_bath, t0).
    pub fn knob(&self) -> f64 {
        self.dt.or(self.bath_tau).unwrap_or(f64::NAN)
    }

    /// The swept run's cost (compute seconds per grain per t0).
    pub fn cost(&self) -> f64 {
        self.gpu_seconds_per_grain_t0
            .unwrap_or(self.event_seconds_per_grain_t0)
    }

    /// The error the fits and the targets use: relative, or absolute for
    /// the [`ABSOLUTE`] observables.
    fn judged(&self) -> (f64, f64) {
        if ABSOLUTE.contains(&self.observable) {
            (self.error, self.error_stderr)
        } else {
            (self.relative_error, self.relative_error_stderr)
        }
    }
}

/// The fit error = c·(x^p − x_ref^p) (relative, or absolute for the
/// [`ABSOLUTE`] observables) of one observable in one bath mode.
#[derive(Debug, Clone, Serialize)]
pub struct Fit {
    /// Bath mode.
    pub bath_mode: &'static str,
    /// Observable.
    pub observable: &'static str,
    /// c at the best p; where the order is not resolved, c of the linear
    /// fit (p = 1), a bound on a first-order bias.
    pub coefficient: f64,
    /// Its standard error.
    pub coefficient_stderr: f64,
    /// The order p; null where the error is not resolved (|c| < 2 se(c)) or
    /// does not shrink with the knob (`converges` false).
    pub order: Option<f64>,
    /// Half-width of the p range with χ² ≤ χ²_min + 1 (null likewise).
    pub order_stderr: Option<f64>,
    /// χ² per degree of freedom at the best fit.
    pub chi2_per_dof: f64,
    /// False where the resolved error does not shrink with the knob (the
    /// best p is the lowest tried, [`MIN_ORDER`]): a difference of the
    /// model (white noise against a bath of finite τ, say), not of the
    /// setting.
    pub converges: bool,
}

/// Lowest order the fit tries; a best fit there means no convergence.
pub const MIN_ORDER: f64 = 0.2;

/// The largest setting that keeps an error within a target.
#[derive(Debug, Clone, Serialize)]
pub struct Recommendation {
    /// Bath mode.
    pub bath_mode: &'static str,
    /// The observables held to the target (`temperature`, `force_mean`,
    /// or both, joined by `+`).
    pub observable: String,
    /// Target relative error (absolute for the [`ABSOLUTE`] observables,
    /// relative to the reference's value).
    pub target: f64,
    /// The setting (t0: dt or τ_bath), or null when the sweep cannot tell
    /// (error bars wider than the target at every setting, or the bias
    /// larger than the target even at the smallest).
    pub value: Option<f64>,
    /// How it was found.
    pub basis: String,
    /// Compute seconds per grain per t0 there (the GPU's ∝ 1/dt from the
    /// nearest measured point; the event engine's from a fit a + b/τ_bath
    /// to the measured points: collisions plus kicks).
    pub seconds_per_grain_t0: Option<f64>,
    /// The reference's cost over the cost there: for the GPU, its speed-up
    /// over the event engine at equal accuracy; for τ_bath, the saving over
    /// the smallest τ_bath.
    pub speedup: Option<f64>,
}

/// A whole sweep (`accuracy.json`).
#[derive(Debug, Clone, Serialize)]
pub struct Sweep {
    /// Format version.
    pub version: u32,
    /// What was swept.
    pub knob: Knob,
    /// The swept values (t0).
    pub values: Vec<f64>,
    /// The adapter the GPU runs used (GPU sweep).
    pub adapter: Option<String>,
    /// Its backend.
    pub backend: Option<String>,
    /// Event engine seeds of the reference (and of each τ_bath).
    pub event_seeds: u32,
    /// GPU replicas (GPU sweep).
    pub gpu_replicas: Option<u32>,
    /// Measured time per copy (t0).
    pub duration: f64,
    /// The reference's cost (compute seconds per grain per t0, one core).
    pub event_seconds_per_grain_t0: f64,
    /// Every point.
    pub points: Vec<Point>,
    /// The fits.
    pub fits: Vec<Fit>,
    /// Recommended settings.
    pub recommended: Vec<Recommendation>,
    /// Whether every run reached its planned duration.
    pub complete: bool,
}

/// Value and standard error of an observable (reported units).
fn value(name: &str, o: &Observables, run: &EngineRun) -> Option<(f64, f64)> {
    match name {
        "temperature" => Some((o.temperature, o.stderr.temperature)),
        "collision_frequency" => Some((o.collision_frequency, o.stderr.collision_frequency)),
        "pressure" => Some((o.pressure, o.stderr.pressure)),
        "force_std" => o
            .force
            .map(|_| std_with_error(&run.recorder.force_series())),
        "force_mean" => o.force.map(|f| (f.mean, f.stderr)),
        "velocity_kurtosis" => o.velocity_kurtosis.map(|k| (k.mean, k.stderr)),
        _ => None,
    }
}

/// The points of one swept run against the reference.
fn compare_runs(
    knob: Knob,
    mode: &'static str,
    setting: (Option<f64>, Option<f64>),
    run: &EngineRun,
    reference: &EngineRun,
) -> Vec<Point> {
    let (o, oe) = (run.recorder.observables(), reference.recorder.observables());
    let cost = run.seconds_per_grain_t0();
    OBSERVABLES
        .iter()
        .filter_map(|&name| {
            let (g, e) = (value(name, &o, run)?, value(name, &oe, reference)?);
            let rel = (g.0 - e.0) / e.0.abs();
            let rel_se = ((g.1 / e.0).powi(2) + (g.0 * e.1 / (e.0 * e.0)).powi(2)).sqrt();
            Some(Point {
                engine: knob.engine(),
                bath_mode: mode,
                dt: setting.0,
                bath_tau: setting.1,
                observable: name,
                value: g.0,
                value_stderr: g.1,
                reference: e.0,
                reference_stderr: e.1,
                error: g.0 - e.0,
                error_stderr: (g.1 * g.1 + e.1 * e.1).sqrt(),
                relative_error: rel,
                relative_error_stderr: rel_se,
                gpu_seconds_per_grain_t0: (knob == Knob::Dt).then_some(cost),
                event_seconds_per_grain_t0: if knob == Knob::Dt {
                    reference.seconds_per_grain_t0()
                } else {
                    cost
                },
            })
        })
        .collect()
}

fn stopped(opts: &RunOptions) -> bool {
    opts.stop
        .as_ref()
        .is_some_and(|s| s.load(std::sync::atomic::Ordering::Relaxed))
}

/// Runs the GPU sweep: the event reference with `seeds` seeds, then the GPU
/// at each dt (t0) in each bath mode, all on `ctx`; `report` is told of
/// each finished run.
pub fn sweep(
    scene: &Scene,
    ctx: &GpuContext,
    dts: &[f64],
    modes: &[BathMode],
    seeds: u32,
    opts: &RunOptions,
    mut report: impl FnMut(&str),
) -> Result<Sweep> {
    let event = run_event(scene, seeds, opts)?;
    let oe = event.recorder.observables();
    let ev_cost = event.seconds_per_grain_t0();
    report(&format!(
        "event engine: {} seeds, T = {:.5} ± {:.5} e0, {:.3e} s per grain per t0",
        event.copies, oe.temperature, oe.stderr.temperature, ev_cost
    ));
    let tau = scene.bath.map(|b| b.tau / scene.units.time);
    let mut points = Vec::new();
    let mut complete = event.complete;
    let mut replicas = scene.replicas;
    'modes: for &mode in modes {
        for &dt in dts {
            if stopped(opts) {
                complete = false;
                break 'modes;
            }
            let (_, gpu) = run_gpu(scene, ctx, Some(dt), Some(mode), &[], opts)?;
            replicas = gpu.copies;
            complete &= gpu.complete;
            let og = gpu.recorder.observables();
            report(&format!(
                "{} dt = {dt:.6} t0: T = {:.5} ± {:.5} e0 ({:+.3}%), {:.3e} s per grain per t0",
                mode.name(),
                og.temperature,
                og.stderr.temperature,
                100.0 * (og.temperature / oe.temperature - 1.0),
                gpu.seconds_per_grain_t0()
            ));
            points.extend(compare_runs(
                Knob::Dt,
                mode.name(),
                (Some(dt), tau),
                &gpu,
                &event,
            ));
        }
    }
    let names: Vec<&'static str> = modes.iter().map(|m| m.name()).collect();
    let fits = fits(&names, &points, 0.0);
    let recommended = names
        .iter()
        .flat_map(|&m| TARGETS.iter().map(move |&t| (m, t)))
        .map(|(m, target)| recommend(m, "temperature", target, &points, &fits, dts, ev_cost))
        .collect();
    Ok(Sweep {
        version: 2,
        knob: Knob::Dt,
        values: dts.to_vec(),
        adapter: Some(ctx.info.name.clone()),
        backend: Some(format!("{:?}", ctx.info.backend)),
        event_seeds: event.copies,
        gpu_replicas: Some(replicas),
        duration: oe.duration,
        event_seconds_per_grain_t0: ev_cost,
        points,
        fits,
        recommended,
        complete,
    })
}

/// Runs the τ_bath sweep of the event engine: `seeds` seeds at each τ_bath
/// (t0) at the scene's Γ, the smallest τ_bath the reference; `report` is
/// told of each finished τ_bath.
pub fn sweep_tau(
    scene: &Scene,
    taus: &[f64],
    seeds: u32,
    opts: &RunOptions,
    mut report: impl FnMut(&str),
) -> Result<Sweep> {
    if scene.bath.is_none() {
        return Err(Error::input(
            "--tau",
            "the scene has no bath: there is no τ_bath to sweep",
        ));
    }
    if taus.len() < 2 {
        return Err(Error::input(
            "--tau",
            format!(
                "needs at least two values (the smallest is the reference), got {}",
                taus.len()
            ),
        ));
    }
    // The reference first, so that every other τ is compared as it ends.
    let mut order: Vec<f64> = taus.to_vec();
    order.sort_by(f64::total_cmp);
    let reference_tau = order[0];
    let mut runs: Vec<(f64, EngineRun)> = Vec::new();
    let mut complete = true;
    for &tau in &order {
        if stopped(opts) {
            complete = false;
            break;
        }
        let s = variant(scene, &[format!("bath.tau={tau}")])?;
        let run = run_event(&s, seeds, opts)?;
        let o = run.recorder.observables();
        complete &= run.complete;
        report(&format!(
            "τ_bath = {tau} t0: T = {:.5} ± {:.5} e0, {:.3e} s per grain per t0",
            o.temperature,
            o.stderr.temperature,
            run.seconds_per_grain_t0()
        ));
        runs.push((tau, run));
    }
    let Some((_, reference)) = runs.first() else {
        return Err(Error::Runtime(
            "the sweep was stopped before its reference finished".into(),
        ));
    };
    let ev_cost = reference.seconds_per_grain_t0();
    // The points in the order the user listed the τ_bath.
    let mut points = Vec::new();
    for &tau in taus {
        if let Some((_, run)) = runs.iter().find(|r| r.0 == tau && tau != reference_tau) {
            points.extend(compare_runs(
                Knob::BathTau,
                BathMode::Poisson.name(),
                (None, Some(tau)),
                run,
                reference,
            ));
        }
    }
    let mode = BathMode::Poisson.name();
    let fits = fits(&[mode], &points, reference_tau);
    let mut recommended = Vec::new();
    for &target in &TARGETS {
        let t = recommend(mode, "temperature", target, &points, &fits, taus, ev_cost);
        if points.iter().any(|p| p.observable == "force_mean") {
            let f = recommend(mode, "force_mean", target, &points, &fits, taus, ev_cost);
            recommended.push(both(&t, &f, &points, ev_cost));
            recommended.push(t);
            recommended.push(f);
        } else {
            recommended.push(t);
        }
    }
    Ok(Sweep {
        version: 2,
        knob: Knob::BathTau,
        values: taus.to_vec(),
        adapter: None,
        backend: None,
        event_seeds: reference.copies,
        gpu_replicas: None,
        duration: reference.recorder.observables().duration,
        event_seconds_per_grain_t0: ev_cost,
        points,
        fits,
        recommended,
        complete,
    })
}

/// The fits of every observable in every bath mode; `reference` is the
/// reference's knob (0 for the exact engine).
fn fits(modes: &[&'static str], points: &[Point], reference: f64) -> Vec<Fit> {
    modes
        .iter()
        .flat_map(|&m| OBSERVABLES.iter().map(move |&o| (m, o)))
        .filter_map(|(m, o)| {
            let pts: Vec<&Point> = points
                .iter()
                .filter(|p| p.bath_mode == m && p.observable == o)
                .collect();
            fit(&pts, reference).map(|f| Fit {
                bath_mode: m,
                observable: o,
                ..f
            })
        })
        .collect()
}

/// The recommendation that holds two observables to a target: the smaller
/// of their settings, where both have one.
fn both(a: &Recommendation, b: &Recommendation, points: &[Point], ref_cost: f64) -> Recommendation {
    let (value, basis) = match (a.value, b.value) {
        (Some(x), Some(y)) => (Some(x.min(y)), format!("{}; {}", a.basis, b.basis)),
        (None, _) => (None, format!("{}: {}", a.observable, a.basis)),
        (_, None) => (None, format!("{}: {}", b.observable, b.basis)),
    };
    let cost = value.map(|v| cost_at(&settings(points, a.bath_mode), v));
    Recommendation {
        bath_mode: a.bath_mode,
        observable: format!("{}+{}", a.observable, b.observable),
        target: a.target,
        value,
        basis,
        seconds_per_grain_t0: cost,
        speedup: cost.map(|c| ref_cost / c),
    }
}

/// The temperature points of one bath mode: one per swept setting, with
/// its cost.
fn settings<'a>(points: &'a [Point], mode: &str) -> Vec<&'a Point> {
    points
        .iter()
        .filter(|p| p.bath_mode == mode && p.observable == "temperature")
        .collect()
}

/// The cost at setting `x` from the measured `settings`: ∝ 1/dt from the
/// nearest one for the GPU (its steps); a + b/τ_bath fitted to them for
/// the event engine (collisions plus kicks).
fn cost_at(settings: &[&Point], x: f64) -> f64 {
    let pts: Vec<(f64, f64)> = settings.iter().map(|p| (p.knob(), p.cost())).collect();
    if settings.first().is_some_and(|p| p.engine == "event") && pts.len() >= 2 {
        // Least squares of cost = a + b·(1/τ).
        let n = pts.len() as f64;
        let (sx, sy) = pts
            .iter()
            .fold((0.0, 0.0), |s, p| (s.0 + 1.0 / p.0, s.1 + p.1));
        let (mx, my) = (sx / n, sy / n);
        let (sxy, sxx) = pts.iter().fold((0.0, 0.0), |s, p| {
            (
                s.0 + (1.0 / p.0 - mx) * (p.1 - my),
                s.1 + (1.0 / p.0 - mx).powi(2),
            )
        });
        return my + sxy / sxx * (1.0 / x - mx);
    }
    pts.iter()
        .min_by(|a, b| (a.0 / x).ln().abs().total_cmp(&(b.0 / x).ln().abs()))
        .map_or(f64::NAN, |p| p.1 * p.0 / x)
}

/// Weighted least squares of err = c·(x^p − x_ref^p) over p on a grid (c
/// linear for each p), x the knob and x_ref = `reference` the
/// reference's; `None` with fewer than two points.
pub fn fit(points: &[&Point], reference: f64) -> Option<Fit> {
    let pts: Vec<(f64, f64, f64)> = points
        .iter()
        .map(|p| {
            let (e, s) = p.judged();
            (p.knob(), e, s)
        })
        .filter(|p| p.2 > 0.0 && p.1.is_finite())
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let at = |p: f64| {
        let (mut sxy, mut sxx) = (0.0, 0.0);
        for &(k, e, s) in &pts {
            let x = k.powf(p) - reference.powf(p);
            sxy += x * e / (s * s);
            sxx += x * x / (s * s);
        }
        let c = sxy / sxx;
        let chi2: f64 = pts
            .iter()
            .map(|&(k, e, s)| ((e - c * (k.powf(p) - reference.powf(p))) / s).powi(2))
            .sum();
        (c, 1.0 / sxx.sqrt(), chi2)
    };
    let grid: Vec<f64> = ((MIN_ORDER * 100.0) as u32..=400)
        .map(|k| k as f64 / 100.0)
        .collect();
    let scored: Vec<(f64, (f64, f64, f64))> = grid.iter().map(|&p| (p, at(p))).collect();
    let (p, (c, c_se, chi2)) = *scored
        .iter()
        .min_by(|a, b| a.1.2.total_cmp(&b.1.2))
        .expect("a non-empty grid");
    let inside: Vec<f64> = scored
        .iter()
        .filter(|s| s.1.2 <= chi2 + 1.0)
        .map(|s| s.0)
        .collect();
    let lo = inside.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = inside.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let converges = p > MIN_ORDER + 1e-9;
    let resolved = c.abs() >= 2.0 * c_se && converges;
    let dof = (pts.len() as f64 - 2.0).max(1.0);
    let (c, c_se) = if resolved {
        (c, c_se)
    } else {
        let (c1, se1, _) = at(1.0);
        (c1, se1)
    };
    Some(Fit {
        bath_mode: "",
        observable: "",
        coefficient: c,
        coefficient_stderr: c_se,
        order: resolved.then_some(p),
        order_stderr: resolved.then_some(0.5 * (hi - lo)),
        chi2_per_dof: chi2 / dof,
        converges: converges || c.abs() < 2.0 * c_se,
    })
}

/// The largest setting that keeps `observable`'s error within `target`:
/// inverted from the fit where its order is resolved, else the largest
/// swept setting whose |error| + 2σ is within it.
fn recommend(
    mode: &'static str,
    observable: &'static str,
    target: f64,
    points: &[Point],
    fits: &[Fit],
    knobs: &[f64],
    ref_cost: f64,
) -> Recommendation {
    let pts: Vec<&Point> = points
        .iter()
        .filter(|p| p.bath_mode == mode && p.observable == observable)
        .collect();
    // The absolutely judged observables are held to the target relative to
    // the reference's own value.
    let scale = if ABSOLUTE.contains(&observable) {
        pts.first().map_or(f64::NAN, |p| p.reference.abs())
    } else {
        1.0
    };
    let bound = |p: &&Point| {
        let (e, s) = p.judged();
        (e.abs() + 2.0 * s) / scale
    };
    let top = knobs.iter().copied().fold(0.0, f64::max);
    let smallest = knobs.iter().copied().fold(f64::INFINITY, f64::min);
    let f = fits
        .iter()
        .find(|f| f.bath_mode == mode && f.observable == observable);
    let (value, basis) = match f.and_then(|f| f.order.map(|p| (f.coefficient, p))) {
        Some((c, p)) => {
            // c·x^p is the error against x → 0 (the exact engine; for
            // τ_bath, the white-noise limit), which the setting keeps within
            // the target.
            let d = (target * scale / c.abs()).powf(1.0 / p).min(top);
            if d < 0.5 * smallest {
                (
                    None,
                    "the fit puts it below the swept values: sweep smaller ones",
                )
            } else {
                (Some(d), "fit c·x^p")
            }
        }
        None if f.is_some_and(|f| !f.converges) => {
            let worst = pts.iter().map(bound).fold(0.0, f64::max);
            if worst <= target {
                (
                    Some(top),
                    "the error does not shrink with the setting but stays within the target",
                )
            } else {
                (
                    None,
                    "the error does not shrink with the setting: a difference of the model",
                )
            }
        }
        None => {
            // Unresolved bias: the largest setting whose error bound is
            // within the target, if any.
            let ok = pts
                .iter()
                .filter(|p| bound(p) <= target)
                .map(|p| p.knob())
                .fold(f64::NAN, f64::max);
            if ok.is_nan() {
                (None, "error bars wider than the target: run longer")
            } else {
                (
                    Some(ok),
                    "largest setting with |error| + 2σ within the target",
                )
            }
        }
    };
    let cost = value.map(|v| cost_at(&settings(points, mode), v));
    Recommendation {
        bath_mode: mode,
        observable: observable.to_string(),
        target,
        value,
        basis: basis.to_string(),
        seconds_per_grain_t0: cost,
        speedup: cost.map(|c| ref_cost / c),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(dt: f64, e: f64, s: f64) -> Point {
        Point {
            engine: "gpu",
            bath_mode: "poisson",
            dt: Some(dt),
            bath_tau: Some(0.1),
            observable: "temperature",
            value: 0.0,
            value_stderr: 0.0,
            reference: 1.0,
            reference_stderr: 0.0,
            error: e,
            error_stderr: s,
            relative_error: e,
            relative_error_stderr: s,
            gpu_seconds_per_grain_t0: Some(1.0 / dt),
            event_seconds_per_grain_t0: 1.0,
        }
    }

    /// Exact data err = 3·dt²: the fit returns p = 2 and c = 3.
    #[test]
    fn fit_recovers_an_exact_power_law() {
        let pts: Vec<Point> = [0.1, 0.05, 0.025, 0.0125]
            .iter()
            .map(|&d| point(d, 3.0 * d * d, 1e-6))
            .collect();
        let refs: Vec<&Point> = pts.iter().collect();
        let f = fit(&refs, 0.0).unwrap();
        assert!((f.order.unwrap() - 2.0).abs() < 0.011);
        assert!((f.coefficient / 3.0 - 1.0).abs() < 0.05);
    }

    /// Pure noise around zero: no order is claimed.
    #[test]
    fn fit_of_unresolved_errors_claims_no_order() {
        let pts: Vec<Point> = [(0.1, 0.001), (0.05, -0.002), (0.025, 0.0015)]
            .iter()
            .map(|&(d, e)| point(d, e, 0.01))
            .collect();
        let refs: Vec<&Point> = pts.iter().collect();
        assert!(fit(&refs, 0.0).unwrap().order.is_none());
    }

    /// A resolved error that stays at +1% at every dt (white noise against a
    /// bath of finite τ) is not a time-step error: no order, no dt claimed
    /// for a 0.1% target.
    #[test]
    fn constant_offset_does_not_converge_and_gets_no_dt() {
        let dts = [0.1, 0.05, 0.025, 0.0125];
        let pts: Vec<Point> = dts.iter().map(|&d| point(d, 0.01, 0.001)).collect();
        let refs: Vec<&Point> = pts.iter().collect();
        let f = Fit {
            bath_mode: "poisson",
            observable: "temperature",
            ..fit(&refs, 0.0).unwrap()
        };
        assert!(!f.converges && f.order.is_none());
        let r = recommend("poisson", "temperature", 0.001, &pts, &[f], &dts, 1.0);
        assert!(r.value.is_none(), "{r:?}");
    }

    /// With err = 0.04·dt/dt_max at dt_max = 0.1, 1% needs dt = 0.025, and
    /// the cost there is 4 times the cost at 0.1.
    #[test]
    fn recommended_dt_inverts_the_fit() {
        let dts = [0.1, 0.05, 0.025];
        let pts: Vec<Point> = dts.iter().map(|&d| point(d, 0.4 * d, 1e-5)).collect();
        let refs: Vec<&Point> = pts.iter().collect();
        let f = Fit {
            bath_mode: "poisson",
            observable: "temperature",
            ..fit(&refs, 0.0).unwrap()
        };
        let r = recommend("poisson", "temperature", 0.01, &pts, &[f], &dts, 1.0);
        assert!(
            (r.value.unwrap() / 0.025 - 1.0).abs() < 0.02,
            "{:?}",
            r.value
        );
        assert!((r.seconds_per_grain_t0.unwrap() / 40.0 - 1.0).abs() < 0.02);
    }
}
