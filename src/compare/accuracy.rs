//! What accuracy costs: the GPU engine's time step swept against one event
//! engine reference. For each bath mode and dt, the relative error of the
//! temperature, collision frequency, pressure, σ_F (with windows and two
//! intruders) and the velocity kurtosis, with error bars from both runs,
//! and each engine's cost in compute seconds per grain per t0; then, per
//! observable, a fit of the error to c·dt^p, and the largest dt that keeps
//! the temperature within 1% and 0.1%.

use super::{EngineRun, run_event, run_gpu, std_with_error, variant};
use crate::engine::gpu::{GpuContext, max_dt};
use crate::error::Result;
use crate::observe::Observables;
use crate::scene::{BathMode, Scene};
use crate::simulation::RunOptions;
use serde::Serialize;

/// Observables the sweep measures, in output order.
pub const OBSERVABLES: [&str; 5] = [
    "temperature",
    "collision_frequency",
    "pressure",
    "force_std",
    "velocity_kurtosis",
];

/// Targets of the temperature error for which a dt is recommended.
pub const TARGETS: [f64; 2] = [0.01, 0.001];

/// The default sweep: the largest accepted dt (t0) and its halves down to
/// 1/16 of it.
pub fn default_dts(scene: &Scene) -> Result<Vec<f64>> {
    let gpu = variant(scene, &["run.engine=\"gpu\"".into()])?;
    let top = max_dt(&gpu) / gpu.units.time;
    Ok((0..5).map(|k| top / f64::powi(2.0, k)).collect())
}

/// Observables whose error is judged absolutely (their value is near zero,
/// so a relative error means little): the fits use `error` for them.
pub const ABSOLUTE: [&str; 1] = ["velocity_kurtosis"];

/// One (bath mode, dt, observable) of the sweep (reported units).
#[derive(Debug, Clone, Serialize)]
pub struct Point {
    /// `poisson` or `white`.
    pub bath_mode: &'static str,
    /// Time step (t0).
    pub dt: f64,
    /// Observable name.
    pub observable: &'static str,
    /// GPU value.
    pub gpu: f64,
    /// Its standard error.
    pub gpu_stderr: f64,
    /// Event engine value.
    pub event: f64,
    /// Its standard error.
    pub event_stderr: f64,
    /// gpu − event (the observable's unit).
    pub error: f64,
    /// Its standard error from both runs.
    pub error_stderr: f64,
    /// (gpu − event)/|event|.
    pub relative_error: f64,
    /// Its standard error from both runs.
    pub relative_error_stderr: f64,
    /// GPU compute seconds per grain per t0.
    pub gpu_seconds_per_grain_t0: f64,
    /// Event engine compute seconds (one core) per grain per t0.
    pub event_seconds_per_grain_t0: f64,
}

/// The fit relative_error = c·dt^p (`error` for the [`ABSOLUTE`]
/// observables) of one observable in one bath mode.
#[derive(Debug, Clone, Serialize)]
pub struct Fit {
    /// Bath mode.
    pub bath_mode: &'static str,
    /// Observable.
    pub observable: &'static str,
    /// c (the error at dt = 1 t0) at the best p; where the order is not
    /// resolved, c of the linear fit (p = 1), a bound on a first-order bias.
    pub coefficient: f64,
    /// Its standard error.
    pub coefficient_stderr: f64,
    /// The order p; null where the error is not resolved (|c| < 2 se(c)) or
    /// does not shrink with dt (`converges` false).
    pub order: Option<f64>,
    /// Half-width of the p range with χ² ≤ χ²_min + 1 (null likewise).
    pub order_stderr: Option<f64>,
    /// χ² per degree of freedom at the best fit.
    pub chi2_per_dof: f64,
    /// False where the resolved error does not shrink with dt (the best p is
    /// the lowest tried, [`MIN_ORDER`]): a difference of the model (white
    /// noise against a bath of finite τ, say), not of the time step.
    pub converges: bool,
}

/// Lowest order the fit tries; a best fit there means no convergence.
pub const MIN_ORDER: f64 = 0.2;

/// The largest dt that keeps the temperature error within a target.
#[derive(Debug, Clone, Serialize)]
pub struct Recommendation {
    /// Bath mode.
    pub bath_mode: &'static str,
    /// Target relative error of T.
    pub target: f64,
    /// The dt (t0), or null when the sweep cannot tell (error bars wider
    /// than the target at every dt, or the bias larger than the target even
    /// at the smallest dt).
    pub dt: Option<f64>,
    /// How the dt was found.
    pub basis: &'static str,
    /// GPU compute seconds per grain per t0 at that dt (cost ∝ 1/dt from the
    /// nearest measured point).
    pub gpu_seconds_per_grain_t0: Option<f64>,
    /// Event cost over GPU cost at that dt: the GPU speed-up at equal
    /// accuracy (the event engine is exact, and both have the same
    /// statistical error per simulated grain-time).
    pub speedup: Option<f64>,
}

/// A whole sweep (`accuracy.json`).
#[derive(Debug, Clone, Serialize)]
pub struct Sweep {
    /// Format version.
    pub version: u32,
    /// The adapter the GPU runs used.
    pub adapter: String,
    /// Its backend.
    pub backend: String,
    /// Event engine seeds and GPU replicas.
    pub event_seeds: u32,
    /// GPU replicas.
    pub gpu_replicas: u32,
    /// Measured time per copy (t0).
    pub duration: f64,
    /// Event engine cost (compute seconds per grain per t0, one core).
    pub event_seconds_per_grain_t0: f64,
    /// Every point.
    pub points: Vec<Point>,
    /// The fits.
    pub fits: Vec<Fit>,
    /// Recommended time steps.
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
        "velocity_kurtosis" => o.velocity_kurtosis.map(|k| (k.mean, k.stderr)),
        _ => None,
    }
}

/// Runs the sweep: the event reference with `seeds` seeds, then the GPU at
/// each dt (t0) in each bath mode, all on `ctx`; `report` is told of each
/// finished GPU run.
pub fn sweep(
    scene: &Scene,
    ctx: &GpuContext,
    dts: &[f64],
    modes: &[BathMode],
    seeds: u32,
    opts: &RunOptions,
    mut report: impl FnMut(&str),
) -> Result<Sweep> {
    let mut opts = opts.clone();
    opts.sample_velocities = true;
    let event = run_event(scene, seeds, &opts)?;
    let oe = event.recorder.observables();
    let ev_cost = event.seconds_per_grain_t0();
    report(&format!(
        "event engine: {} seeds, T = {:.5} ± {:.5} e0, {:.3e} s per grain per t0",
        event.copies, oe.temperature, oe.stderr.temperature, ev_cost
    ));
    let mut points = Vec::new();
    let mut complete = event.complete;
    let mut replicas = scene.replicas;
    'modes: for &mode in modes {
        for &dt in dts {
            if opts
                .stop
                .as_ref()
                .is_some_and(|s| s.load(std::sync::atomic::Ordering::Relaxed))
            {
                complete = false;
                break 'modes;
            }
            let (_, gpu) = run_gpu(scene, ctx, Some(dt), Some(mode), &[], &opts)?;
            replicas = gpu.copies;
            complete &= gpu.complete;
            let og = gpu.recorder.observables();
            let cost = gpu.seconds_per_grain_t0();
            for name in OBSERVABLES {
                let (Some(g), Some(e)) = (value(name, &og, &gpu), value(name, &oe, &event)) else {
                    continue;
                };
                let rel = (g.0 - e.0) / e.0.abs();
                let rel_se = ((g.1 / e.0).powi(2) + (g.0 * e.1 / (e.0 * e.0)).powi(2)).sqrt();
                points.push(Point {
                    bath_mode: mode.name(),
                    dt,
                    observable: name,
                    gpu: g.0,
                    gpu_stderr: g.1,
                    event: e.0,
                    event_stderr: e.1,
                    error: g.0 - e.0,
                    error_stderr: (g.1 * g.1 + e.1 * e.1).sqrt(),
                    relative_error: rel,
                    relative_error_stderr: rel_se,
                    gpu_seconds_per_grain_t0: cost,
                    event_seconds_per_grain_t0: ev_cost,
                });
            }
            report(&format!(
                "{} dt = {dt:.6} t0: T = {:.5} ± {:.5} e0 ({:+.3}%), {:.3e} s per grain per t0",
                mode.name(),
                og.temperature,
                og.stderr.temperature,
                100.0 * (og.temperature / oe.temperature - 1.0),
                cost
            ));
        }
    }
    let fits: Vec<Fit> = modes
        .iter()
        .flat_map(|m| OBSERVABLES.iter().map(move |o| (m.name(), *o)))
        .filter_map(|(m, o)| {
            let pts: Vec<&Point> = points
                .iter()
                .filter(|p| p.bath_mode == m && p.observable == o)
                .collect();
            fit(&pts).map(|f| Fit {
                bath_mode: m,
                observable: o,
                ..f
            })
        })
        .collect();
    let recommended = modes
        .iter()
        .flat_map(|m| TARGETS.iter().map(move |t| (m.name(), *t)))
        .map(|(m, target)| recommend(m, target, &points, &fits, dts, ev_cost))
        .collect();
    Ok(Sweep {
        version: 1,
        adapter: ctx.info.name.clone(),
        backend: format!("{:?}", ctx.info.backend),
        event_seeds: event.copies,
        gpu_replicas: replicas,
        duration: oe.duration,
        event_seconds_per_grain_t0: ev_cost,
        points,
        fits,
        recommended,
        complete,
    })
}

/// Weighted least squares of err = c·dt^p over p on a grid (c linear for
/// each p); `None` with fewer than two points.
pub fn fit(points: &[&Point]) -> Option<Fit> {
    let absolute = points
        .first()
        .is_some_and(|p| ABSOLUTE.contains(&p.observable));
    let pts: Vec<(f64, f64, f64)> = points
        .iter()
        .map(|p| {
            if absolute {
                (p.dt, p.error, p.error_stderr)
            } else {
                (p.dt, p.relative_error, p.relative_error_stderr)
            }
        })
        .filter(|p| p.2 > 0.0 && p.1.is_finite())
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let at = |p: f64| {
        let (mut sxy, mut sxx) = (0.0, 0.0);
        for &(dt, e, s) in &pts {
            let x = dt.powf(p);
            sxy += x * e / (s * s);
            sxx += x * x / (s * s);
        }
        let c = sxy / sxx;
        let chi2: f64 = pts
            .iter()
            .map(|&(dt, e, s)| ((e - c * dt.powf(p)) / s).powi(2))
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

fn recommend(
    mode: &'static str,
    target: f64,
    points: &[Point],
    fits: &[Fit],
    dts: &[f64],
    ev_cost: f64,
) -> Recommendation {
    let pts: Vec<&Point> = points
        .iter()
        .filter(|p| p.bath_mode == mode && p.observable == "temperature")
        .collect();
    let top = dts.iter().copied().fold(0.0, f64::max);
    let f = fits
        .iter()
        .find(|f| f.bath_mode == mode && f.observable == "temperature");
    let smallest = dts.iter().copied().fold(f64::INFINITY, f64::min);
    let (dt, basis) = match f.and_then(|f| f.order.map(|p| (f.coefficient, p))) {
        Some((c, p)) => {
            let d = (target / c.abs()).powf(1.0 / p).min(top);
            if d < 0.5 * smallest {
                (
                    None,
                    "the fit puts it below the swept dt: sweep smaller steps",
                )
            } else {
                (Some(d), "fit c·dt^p")
            }
        }
        None if f.is_some_and(|f| !f.converges) => {
            let worst = pts
                .iter()
                .map(|p| p.relative_error.abs() + 2.0 * p.relative_error_stderr)
                .fold(0.0, f64::max);
            if worst <= target {
                (
                    Some(top),
                    "the error does not shrink with dt but stays within the target",
                )
            } else {
                (
                    None,
                    "the error does not shrink with dt: a difference of the model, not of the time step",
                )
            }
        }
        None => {
            // Unresolved bias: the largest dt whose error bound is within
            // the target, if any.
            let ok = pts
                .iter()
                .filter(|p| p.relative_error.abs() + 2.0 * p.relative_error_stderr <= target)
                .map(|p| p.dt)
                .fold(f64::NAN, f64::max);
            if ok.is_nan() {
                (None, "error bars wider than the target: run longer")
            } else {
                (Some(ok), "largest dt with |error| + 2σ within the target")
            }
        }
    };
    let cost = dt.and_then(|d| {
        pts.iter()
            .min_by(|a, b| (a.dt / d).ln().abs().total_cmp(&(b.dt / d).ln().abs()))
            .map(|p| p.gpu_seconds_per_grain_t0 * p.dt / d)
    });
    Recommendation {
        bath_mode: mode,
        target,
        dt,
        basis,
        gpu_seconds_per_grain_t0: cost,
        speedup: cost.map(|c| ev_cost / c),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(dt: f64, e: f64, s: f64) -> Point {
        Point {
            bath_mode: "poisson",
            dt,
            observable: "temperature",
            gpu: 0.0,
            gpu_stderr: 0.0,
            event: 1.0,
            event_stderr: 0.0,
            error: e,
            error_stderr: s,
            relative_error: e,
            relative_error_stderr: s,
            gpu_seconds_per_grain_t0: 1.0 / dt,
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
        let f = fit(&refs).unwrap();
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
        assert!(fit(&refs).unwrap().order.is_none());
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
            ..fit(&refs).unwrap()
        };
        assert!(!f.converges && f.order.is_none());
        let r = recommend("poisson", 0.001, &pts, &[f], &dts, 1.0);
        assert!(r.dt.is_none(), "{r:?}");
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
            ..fit(&refs).unwrap()
        };
        let r = recommend("poisson", 0.01, &pts, &[f], &dts, 1.0);
        assert!((r.dt.unwrap() / 0.025 - 1.0).abs() < 0.02, "{:?}", r.dt);
        assert!((r.gpu_seconds_per_grain_t0.unwrap() / 40.0 - 1.0).abs() < 0.02);
    }
}
