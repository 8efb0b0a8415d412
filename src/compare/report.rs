//! Outputs of the engine comparisons: `validate.json` and `validate.csv`
//! (one line per observable), `accuracy.json`, `accuracy.csv` and the
//! error-against-cost figure `accuracy.svg`; and their printed tables.

use super::accuracy::{ABSOLUTE, Knob, OBSERVABLES, Sweep};
use super::{Comparison, Verdict};
use crate::error::Result;
use crate::output::figure::{self, Series};
use crate::output::{csv_err, io};
use std::fmt::Write as _;
use std::path::Path;

fn opt(x: Option<f64>) -> String {
    x.map_or(String::new(), |v| v.to_string())
}

/// Writes `validate.json` and `validate.csv` into `dir`.
pub fn write_validation(dir: &Path, c: &Comparison) -> Result<()> {
    io(dir, std::fs::create_dir_all(dir))?;
    let p = dir.join("validate.json");
    let json = serde_json::to_string_pretty(c).expect("a comparison serialises");
    io(&p, std::fs::write(&p, json + "\n"))?;
    let p = dir.join("validate.csv");
    let mut w = csv::Writer::from_path(&p).map_err(|e| csv_err(&p, e))?;
    w.write_record([
        "name",
        "unit",
        "event",
        "event_stderr",
        "gpu",
        "gpu_stderr",
        "allowance",
        "statistic",
        "p_value",
        "errors_reliable",
        "verdict",
        "agree",
    ])
    .map_err(|e| csv_err(&p, e))?;
    for l in &c.observables {
        w.write_record([
            l.name.clone(),
            l.unit.to_string(),
            opt(l.event),
            opt(l.event_stderr),
            opt(l.gpu),
            opt(l.gpu_stderr),
            l.allowance.to_string(),
            opt(l.statistic),
            opt(l.p_value),
            l.errors_reliable.to_string(),
            format!("{:?}", l.verdict).to_lowercase(),
            l.agree.to_string(),
        ])
        .map_err(|e| csv_err(&p, e))?;
    }
    w.flush().map_err(|e| crate::error::Error::io(&p, e))
}

/// The comparison as a table for the terminal.
pub fn validation_table(c: &Comparison) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "GPU: dt = {} t0, {} bath, {} replicas on {} ({}); event: {} seeds; {:.1} t0 measured each",
        c.gpu.dt,
        c.gpu.bath_mode,
        c.gpu.replicas,
        c.gpu.adapter,
        c.gpu.backend,
        c.event.seeds,
        c.duration
    );
    let _ = writeln!(
        s,
        "{:<22} {:>26} {:>26} {:>8} {:>10}  agree",
        "observable", "event ± stderr", "gpu ± stderr", "z", "allowance"
    );
    for l in &c.observables {
        let pair = |v: Option<f64>, e: Option<f64>| match (v, e) {
            (Some(v), Some(e)) => format!("{v:.6} ± {e:.6}"),
            _ => String::new(),
        };
        let (ev, gp) = match (l.statistic, l.p_value) {
            (Some(d), Some(p)) => (format!("KS D = {d:.4}"), format!("p = {p:.3}")),
            _ => (pair(l.event, l.event_stderr), pair(l.gpu, l.gpu_stderr)),
        };
        let _ = writeln!(
            s,
            "{:<22} {:>26} {:>26} {:>8.2} {:>10.3e}  {}{}",
            l.name,
            ev,
            gp,
            l.z(),
            l.allowance,
            match l.verdict {
                Verdict::Agree => "yes",
                Verdict::Disagree => "NO",
                Verdict::Undecided => "undecided",
            },
            if l.errors_reliable {
                ""
            } else {
                " (error without plateau)"
            }
        );
    }
    let _ = writeln!(
        s,
        "cost: gpu {:.3e}, event {:.3e} s per grain per t0 (event: one core)",
        c.gpu.seconds_per_grain_t0, c.event.seconds_per_grain_t0
    );
    let _ = write!(
        s,
        "{}",
        match c.verdict {
            Verdict::Agree => "the engines agree",
            Verdict::Disagree => "the engines DISAGREE",
            Verdict::Undecided => "undecided: some errors reached no plateau",
        }
    );
    s
}

/// Writes `accuracy.json`, `accuracy.csv` and `accuracy.svg` into `dir`.
pub fn write_accuracy(dir: &Path, sw: &Sweep) -> Result<()> {
    io(dir, std::fs::create_dir_all(dir))?;
    let p = dir.join("accuracy.json");
    let json = serde_json::to_string_pretty(sw).expect("a sweep serialises");
    io(&p, std::fs::write(&p, json + "\n"))?;
    let p = dir.join("accuracy.csv");
    let mut w = csv::Writer::from_path(&p).map_err(|e| csv_err(&p, e))?;
    w.write_record([
        "engine",
        "bath_mode",
        "dt",
        "bath_tau",
        "observable",
        "relative_error",
        "relative_error_stderr",
        "error",
        "error_stderr",
        "value",
        "value_stderr",
        "reference",
        "reference_stderr",
        "gpu_seconds_per_grain_t0",
        "event_seconds_per_grain_t0",
        "adapter",
        "backend",
    ])
    .map_err(|e| csv_err(&p, e))?;
    for x in &sw.points {
        w.write_record([
            x.engine.to_string(),
            x.bath_mode.to_string(),
            opt(x.dt),
            opt(x.bath_tau),
            x.observable.to_string(),
            x.relative_error.to_string(),
            x.relative_error_stderr.to_string(),
            x.error.to_string(),
            x.error_stderr.to_string(),
            x.value.to_string(),
            x.value_stderr.to_string(),
            x.reference.to_string(),
            x.reference_stderr.to_string(),
            opt(x.gpu_seconds_per_grain_t0),
            x.event_seconds_per_grain_t0.to_string(),
            sw.adapter.clone().unwrap_or_default(),
            sw.backend.clone().unwrap_or_default(),
        ])
        .map_err(|e| csv_err(&p, e))?;
    }
    w.flush().map_err(|e| crate::error::Error::io(&p, e))?;
    accuracy_figure(&dir.join("accuracy.svg"), sw)
}

/// |relative error| against cost, log-log, one curve per observable and
/// bath mode (the absolutely judged ones are in the CSV only), and the
/// reference at its cost and its own statistical error of T.
fn accuracy_figure(path: &Path, sw: &Sweep) -> Result<()> {
    let mut series = Vec::new();
    let modes: Vec<&str> = {
        let mut m: Vec<&str> = sw.points.iter().map(|p| p.bath_mode).collect();
        m.dedup();
        m
    };
    for mode in &modes {
        for o in OBSERVABLES.iter().filter(|o| !ABSOLUTE.contains(o)) {
            let pts: Vec<_> = sw
                .points
                .iter()
                .filter(|p| p.bath_mode == *mode && p.observable == *o)
                .collect();
            if pts.is_empty() {
                continue;
            }
            let label = match sw.knob {
                Knob::Dt => format!("{o} ({mode})"),
                Knob::BathTau => o.to_string(),
            };
            series.push(
                Series::new(
                    label,
                    pts.iter()
                        .map(|p| (p.cost(), p.relative_error.abs()))
                        .collect(),
                )
                .with_errors(pts.iter().map(|p| p.relative_error_stderr).collect()),
            );
        }
    }
    let (title, reference, against) = match sw.knob {
        Knob::Dt => (
            format!(
                "GPU error against cost on {} ({})",
                sw.adapter.as_deref().unwrap_or("?"),
                sw.backend.as_deref().unwrap_or("?")
            ),
            "event engine (exact; its statistical error of T)".to_string(),
            "|relative error| against the event engine",
        ),
        Knob::BathTau => {
            let smallest = sw.values.iter().copied().fold(f64::INFINITY, f64::min);
            (
                "event engine: error of the bath's kick interval against cost".to_string(),
                format!("τ_bath = {smallest} t0 (the reference; its statistical error of T)"),
                "|relative error| against the smallest τ_bath",
            )
        }
    };
    if let Some(t) = sw.points.iter().find(|p| p.observable == "temperature") {
        series.push(
            Series::new(
                reference,
                vec![(
                    sw.event_seconds_per_grain_t0,
                    t.reference_stderr / t.reference,
                )],
            )
            .markers(),
        );
    }
    figure::Plot::new(&title, "compute seconds per grain per t0", against)
        .log(true, true)
        .legend(figure::Legend::UpperLeft)
        .draw(path, &series)
}

/// The sweep as tables for the terminal.
pub fn accuracy_table(sw: &Sweep) -> String {
    let mut s = String::new();
    let knob = sw.knob.name();
    match (sw.knob, &sw.adapter, &sw.backend, sw.gpu_replicas) {
        (Knob::Dt, Some(a), Some(b), Some(r)) => {
            let _ = writeln!(
                s,
                "GPU on {a} ({b}), {r} replicas; event engine {} seeds; {:.1} t0 measured each",
                sw.event_seeds, sw.duration
            );
        }
        _ => {
            let _ = writeln!(
                s,
                "event engine, {} seeds per τ_bath; {:.1} t0 measured each; errors against τ_bath = {} t0",
                sw.event_seeds,
                sw.duration,
                sw.values.iter().copied().fold(f64::INFINITY, f64::min)
            );
        }
    }
    let _ = writeln!(
        s,
        "{:<8} {:>10} {:<20} {:>12} {:>10} {:>14}",
        "bath",
        format!("{knob} (t0)"),
        "observable",
        "error",
        "± stderr",
        "s/grain/t0"
    );
    for p in &sw.points {
        let (e, se, unit) = if ABSOLUTE.contains(&p.observable) {
            (p.error, p.error_stderr, " (abs.)")
        } else {
            (
                100.0 * p.relative_error,
                100.0 * p.relative_error_stderr,
                " %",
            )
        };
        let _ = writeln!(
            s,
            "{:<8} {:>10.6} {:<20} {:>+12.4} {:>10.4}{unit:<7} {:>14.3e}",
            p.bath_mode,
            p.knob(),
            p.observable,
            e,
            se,
            p.cost()
        );
    }
    let _ = writeln!(
        s,
        "reference: {:.3e} s per grain per t0 (event engine, one core)",
        sw.event_seconds_per_grain_t0
    );
    let _ = writeln!(s, "fits of the error to c·{knob}^p:");
    for f in &sw.fits {
        let order = match (f.order, f.order_stderr) {
            (Some(p), Some(e)) => format!("p = {p:.2} ± {e:.2}"),
            _ => "order not resolved (c of the linear fit)".into(),
        };
        let _ = writeln!(
            s,
            "  {:<8} {:<20} c = {:+.4e} ± {:.1e}, {order}, χ²/dof = {:.2}",
            f.bath_mode, f.observable, f.coefficient, f.coefficient_stderr, f.chi2_per_dof
        );
    }
    for r in &sw.recommended {
        let what = format!(
            "{} bath, {} within {}%",
            r.bath_mode,
            r.observable.replace('+', " and "),
            100.0 * r.target
        );
        let _ = match (r.value, r.speedup) {
            (Some(v), Some(x)) => writeln!(
                s,
                "{what}: {knob} = {v:.6} t0 ({}), {:.3e} s per grain per t0, {x:.3}× the reference's speed",
                r.basis,
                r.seconds_per_grain_t0.unwrap_or(f64::NAN)
            ),
            _ => writeln!(s, "{what}: {}", r.basis),
        };
    }
    s
}
