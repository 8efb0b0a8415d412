//! Output of a run: `summary.json`, `force.csv` (one row per window),
//! `force_histogram.csv`, the resolved `scene.toml`, and figures
//! (`force_histogram.svg`, `force_series.svg`) when there are force windows.

pub mod compare;
pub mod figure;
pub mod summary;

pub use summary::Summary;

use crate::error::{Error, Result};
use crate::observe::histogram;
use crate::scene::Scene;
use crate::simulation::RunOutcome;
use std::path::{Path, PathBuf};

/// A fresh output folder under `runs/` named after the scene and seed.
pub fn default_dir(name: &str, seed: u64) -> PathBuf {
    let base = PathBuf::from("runs").join(format!("{name}-seed{seed}"));
    if !base.exists() {
        return base;
    }
    (2..)
        .map(|k| PathBuf::from("runs").join(format!("{name}-seed{seed}-{k}")))
        .find(|p| !p.exists())
        .expect("some suffix is free")
}

pub(crate) fn io<T>(path: &Path, r: std::io::Result<T>) -> Result<T> {
    r.map_err(|e| Error::io(path, e))
}

/// Writes every output file of a run into `dir` (created if needed).
pub fn write_run(dir: &Path, scene: &Scene, out: &RunOutcome, summary: &Summary) -> Result<()> {
    io(dir, std::fs::create_dir_all(dir))?;
    let p = dir.join("scene.toml");
    io(&p, std::fs::write(&p, scene.to_toml()))?;
    let p = dir.join("summary.json");
    let json = serde_json::to_string_pretty(summary).expect("a summary serialises");
    io(&p, std::fs::write(&p, json + "\n"))?;
    write_force_csv(&dir.join("force.csv"), scene, out)?;
    write_histogram_csv(&dir.join("force_histogram.csv"), out)?;
    write_force_figures(dir, out)?;
    Ok(())
}

/// The F12 histogram as a step line, and F12 against time, with the mean.
fn write_force_figures(dir: &Path, out: &RunOutcome) -> Result<()> {
    let samples = out.recorder.force_samples();
    if samples.len() < 2 {
        return Ok(());
    }
    let bins = histogram::histogram(&samples, histogram::default_bins(samples.len()));
    let steps: Vec<(f64, f64)> = bins
        .iter()
        .flat_map(|b| [(b.low, b.density), (b.high, b.density)])
        .collect();
    figure::line_plot(
        &dir.join("force_histogram.svg"),
        &format!("F12 over {} windows", samples.len()),
        "F12 (e0/d)",
        "probability density (d/e0)",
        &[figure::Series::new("F12", steps)],
        false,
        false,
    )?;
    let series: Vec<(f64, f64)> = out
        .recorder
        .windows
        .iter()
        .filter(|w| w.replica == 0 && w.force_x.is_finite())
        .map(|w| (w.t_end, w.force_x))
        .collect();
    let mean = samples.iter().sum::<f64>() / samples.len() as f64;
    let (t0, t1) = (
        series.first().map_or(0.0, |p| p.0),
        series.last().map_or(1.0, |p| p.0),
    );
    figure::line_plot(
        &dir.join("force_series.svg"),
        "F12 per window (replica 0)",
        "t (t0)",
        "F12 (e0/d)",
        &[
            figure::Series::new("F12", series),
            figure::Series::new(format!("mean {mean:+.4}"), vec![(t0, mean), (t1, mean)]),
        ],
        false,
        false,
    )
}

pub(crate) fn csv_err(path: &Path, e: csv::Error) -> Error {
    Error::io(path, std::io::Error::other(e.to_string()))
}

fn write_force_csv(path: &Path, scene: &Scene, out: &RunOutcome) -> Result<()> {
    let mut w = csv::Writer::from_path(path).map_err(|e| csv_err(path, e))?;
    let mut header: Vec<String> = [
        "replica",
        "window",
        "t_end_t0",
        "f12_x_e0_per_d",
        "f12_y_e0_per_d",
        "temperature_e0",
        "collisions",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for k in 0..scene.intruders.len() {
        header.push(format!("intruder{k}_fx_e0_per_d"));
        header.push(format!("intruder{k}_fy_e0_per_d"));
    }
    w.write_record(&header).map_err(|e| csv_err(path, e))?;
    for r in &out.recorder.windows {
        let mut row = vec![
            r.replica.to_string(),
            r.index.to_string(),
            r.t_end.to_string(),
            r.force_x.to_string(),
            r.force_y.to_string(),
            r.temperature.to_string(),
            r.collisions.to_string(),
        ];
        for f in &r.intruder_force {
            row.push(f[0].to_string());
            row.push(f[1].to_string());
        }
        w.write_record(&row).map_err(|e| csv_err(path, e))?;
    }
    w.flush().map_err(|e| Error::io(path, e))
}

fn write_histogram_csv(path: &Path, out: &RunOutcome) -> Result<()> {
    let samples = out.recorder.force_samples();
    let bins = histogram::histogram(&samples, histogram::default_bins(samples.len()));
    let mut w = csv::Writer::from_path(path).map_err(|e| csv_err(path, e))?;
    w.write_record([
        "f12_low_e0_per_d",
        "f12_high_e0_per_d",
        "count",
        "density_d_per_e0",
    ])
    .map_err(|e| csv_err(path, e))?;
    for b in bins {
        w.write_record([
            b.low.to_string(),
            b.high.to_string(),
            b.count.to_string(),
            b.density.to_string(),
        ])
        .map_err(|e| csv_err(path, e))?;
    }
    w.flush().map_err(|e| Error::io(path, e))
}
