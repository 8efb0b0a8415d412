//! Output of a run: `summary.json`, `force.csv` (one row per window),
//! `force_histogram.csv`, the resolved `scene.toml`, figures
//! (`force_histogram.svg`, `force_running_mean.svg`, each with a PNG copy)
//! when there are force windows, and what the configuration samplers
//! measured ([`sampled`]: `fields.csv`, `structure.csv`, their figures;
//! the snapshots are written while the run goes, [`extxyz`]).

pub mod disk;
pub mod extxyz;
pub mod figure;
pub mod outcome;
pub mod plane;
pub mod progress;
pub mod render;
pub mod sampled;
pub mod summary;
pub mod wall;

pub use outcome::RunOutcome;
pub use progress::Progress;
pub use sampled::SAMPLED_OUTPUTS;
pub use summary::Summary;

use crate::error::{Error, Result};
use crate::observe::{Recorder, WindowRecord, histogram};
use crate::scene::Scene;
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

/// Writes every output file of a run into `dir` (created if needed), each
/// atomically.
pub fn write_run(dir: &Path, scene: &Scene, out: &RunOutcome, summary: &Summary) -> Result<()> {
    io(dir, std::fs::create_dir_all(dir))?;
    write_atomic(&dir.join("scene.toml"), scene.to_toml().as_bytes())?;
    let json = serde_json::to_string_pretty(summary).expect("a summary serialises");
    write_atomic(&dir.join("summary.json"), (json + "\n").as_bytes())?;
    write_force_csv(&dir.join("force.csv"), scene, out)?;
    write_histogram_csv(&dir.join("force_histogram.csv"), out)?;
    write_force_figures(dir, scene, out, summary)?;
    let temperature = out.recorder.observables().temperature;
    if let Some(f) = &out.samplers.fields {
        sampled::write_fields(dir, f)?;
    }
    if let Some(s) = &out.samplers.structure {
        sampled::write_structure(dir, scene, s, temperature)?;
    }
    let (profile, halves) = (out.recorder.wall_profile(), out.recorder.wall_halves());
    wall::write_wall_profile(dir, &profile)?;
    wall::write_wall_halves(dir, &halves)?;
    wall::write_wall_figure(dir, &profile, &halves)?;
    let plane_force = out.recorder.plane_force();
    let splits_pair = crate::observe::plane::splits_pair(&scene.intruders, scene.lx);
    plane::write_plane_stress(
        dir,
        &out.recorder.plane_profile(),
        plane_force.as_ref(),
        splits_pair,
    )?;
    Ok(())
}

/// The F12 histogram in F·D/T0 with its mean, σ_F and the Gaussian of
/// the same mean and σ (as Fig. 2 of Cattuto et al. 2006), and the running
/// mean of F12 against time with its block-averaged error band. F·D/T0
/// uses the reduction of `summary.json` (the mean-field T0, or the
/// measured T where the scene has none; `force.reduced_by`).
fn write_force_figures(
    dir: &Path,
    scene: &Scene,
    out: &RunOutcome,
    summary: &Summary,
) -> Result<()> {
    let samples = out.recorder.force_samples();
    let Some(force) = summary.force.as_ref() else {
        return Ok(());
    };
    if samples.len() < 2 {
        return Ok(());
    }
    let d = scene.intruders.first().map_or(f64::NAN, |i| i.diameter);
    // e0/d → F·D/T (T in e0).
    let reduce = force.mean_reduced / force.mean;
    let reduce = if reduce.is_finite() {
        reduce
    } else {
        d / summary
            .temperature_mean_field
            .unwrap_or(summary.temperature)
    };
    let by = &force.reduced_by;
    let unit = format!("F12·D/{by}");
    let reduced: Vec<f64> = samples.iter().map(|f| f * reduce).collect();
    let (mean, sigma, err) = (force.mean_reduced, force.std_reduced, force.stderr_reduced);
    let bins = histogram::histogram(&reduced, histogram::default_bins(reduced.len()));
    let steps: Vec<(f64, f64)> = bins
        .iter()
        .flat_map(|b| [(b.low, b.density), (b.high, b.density)])
        .collect();
    let peak = bins.iter().map(|b| b.density).fold(0.0, f64::max);
    let (lo, hi) = (
        bins.first().map_or(mean - 4.0 * sigma, |b| b.low),
        bins.last().map_or(mean + 4.0 * sigma, |b| b.high),
    );
    let gauss: Vec<(f64, f64)> = (0..=200)
        .map(|i| {
            let x = lo + (hi - lo) * i as f64 / 200.0;
            let z = (x - mean) / sigma;
            (
                x,
                (-0.5 * z * z).exp() / (sigma * std::f64::consts::TAU.sqrt()),
            )
        })
        .collect();
    let top = peak.max(1.0 / (sigma * std::f64::consts::TAU.sqrt())) * 1.05;
    figure::Plot::new(
        &format!(
            "F12 over {} windows of {:.4} t0",
            samples.len(),
            scene.window.unwrap_or(0.0) / scene.units.time
        ),
        &format!("{unit} (D = {d} d)"),
        &format!("probability density (per unit of {unit})"),
    )
    .draw(
        &dir.join("force_histogram.svg"),
        &[
            figure::Series::new("histogram", steps).plain(),
            figure::Series::new("Gaussian, same mean and σ_F", gauss).plain(),
            figure::Series::new(
                format!("mean {mean:+.4} ± {err:.4}"),
                vec![(mean, 0.0), (mean, top)],
            )
            .plain(),
            figure::Series::new(
                format!("mean ± σ_F, σ_F = {sigma:.4}"),
                vec![(mean - sigma, 0.0), (mean - sigma, top)],
            )
            .dashed(),
            figure::Series::new("", vec![(mean + sigma, 0.0), (mean + sigma, top)])
                .dashed()
                .colour(3),
        ],
    )?;
    running_mean_figure(dir, out, reduce, &unit)
}

/// The running mean of F12 over the windows so far (all replicas pooled),
/// with ± its block-averaged standard error as a band, at up to 400 times.
fn running_mean_figure(dir: &Path, out: &RunOutcome, reduce: f64, unit: &str) -> Result<()> {
    let series = out.recorder.force_series();
    let n = series.iter().map(|s| s.len()).max().unwrap_or(0);
    let times: Vec<f64> = out
        .recorder
        .windows
        .iter()
        .filter(|w| w.replica == 0)
        .map(|w| w.t_end)
        .collect();
    if n < 2 || times.len() < n {
        return Ok(());
    }
    let points = n.min(400);
    let mut mean = Vec::with_capacity(points);
    let mut band = Vec::with_capacity(points);
    for j in 1..=points {
        let m = (j * n).div_ceil(points).max(1);
        let prefix: Vec<Vec<f64>> = series
            .iter()
            .map(|s| s[..m.min(s.len())].to_vec())
            .collect();
        let st = crate::observe::pooled_stats(&prefix);
        let (x, y, e) = (times[m - 1], st.mean * reduce, st.stderr * reduce);
        mean.push((x, y));
        band.push((y - e, y + e));
    }
    let last = mean.last().copied().unwrap_or((0.0, 0.0));
    let e_last = band.last().map_or(0.0, |b| 0.5 * (b.1 - b.0));
    let t0 = mean.first().map_or(0.0, |p| p.0);
    let reps = series.len();
    figure::Plot::new(
        &format!(
            "Running mean of F12: {n} windows{}",
            if reps > 1 {
                format!(" × {reps} replicas")
            } else {
                String::new()
            }
        ),
        "t (t0)",
        &format!("running mean of {unit}"),
    )
    .draw(
        &dir.join("force_running_mean.svg"),
        &[
            figure::Series::new(
                format!(
                    "running mean ± block-averaged error; now {:+.4} ± {e_last:.4}",
                    last.1
                ),
                mean,
            )
            .with_band(band)
            .plain(),
            figure::Series::new("zero", vec![(t0, 0.0), (last.0, 0.0)])
                .dashed()
                .colour(8),
        ],
    )
}

pub(crate) fn csv_err(path: &Path, e: csv::Error) -> Error {
    Error::io(path, std::io::Error::other(e.to_string()))
}

/// The bytes a CSV writer into memory holds, for `path` (named in the
/// error if the last flush fails).
pub(crate) fn csv_bytes(path: &Path, w: csv::Writer<Vec<u8>>) -> Result<Vec<u8>> {
    w.into_inner()
        .map_err(|e| Error::io(path, std::io::Error::other(e.to_string())))
}

/// The header of `force.csv`.
fn force_header(scene: &Scene) -> Vec<String> {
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
    header
}

/// One row of `force.csv`.
fn force_row(r: &WindowRecord) -> Vec<String> {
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
    row
}

/// `force.csv` as bytes: the header and a row per window recorded so far.
fn force_csv_bytes(path: &Path, scene: &Scene, recorder: &Recorder) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(force_header(scene))
        .map_err(|e| csv_err(path, e))?;
    for r in &recorder.windows {
        w.write_record(force_row(r)).map_err(|e| csv_err(path, e))?;
    }
    csv_bytes(path, w)
}

fn write_force_csv(path: &Path, scene: &Scene, out: &RunOutcome) -> Result<()> {
    write_atomic(path, &force_csv_bytes(path, scene, &out.recorder)?)
}

/// `force.csv` kept up to date while a run goes: created with the windows
/// recorded so far (none, or those of the checkpoint a run resumes from),
/// then each finished window appended and flushed, so a killed run leaves
/// every window it finished on disk. The rows are those [`write_run`]
/// writes at the end.
#[derive(Debug)]
pub struct ForceCsv {
    path: PathBuf,
    writer: csv::Writer<std::fs::File>,
    written: usize,
}

impl ForceCsv {
    /// Writes `path` afresh (atomically) with the windows `recorder` holds
    /// and opens it for appending.
    pub fn create(path: &Path, scene: &Scene, recorder: &Recorder) -> Result<Self> {
        write_atomic(path, &force_csv_bytes(path, scene, recorder)?)?;
        let file = io(path, std::fs::OpenOptions::new().append(true).open(path))?;
        Ok(ForceCsv {
            path: path.to_path_buf(),
            writer: csv::WriterBuilder::new().from_writer(file),
            written: recorder.windows.len(),
        })
    }

    /// Appends the windows `recorder` finished since the last call, and
    /// flushes them to the file.
    pub fn append(&mut self, recorder: &Recorder) -> Result<()> {
        for r in &recorder.windows[self.written.min(recorder.windows.len())..] {
            self.writer
                .write_record(force_row(r))
                .map_err(|e| csv_err(&self.path, e))?;
        }
        self.written = recorder.windows.len();
        self.writer.flush().map_err(|e| Error::io(&self.path, e))
    }
}

/// Writes `bytes` to `path` atomically: a temporary file in the same
/// folder, flushed to disk, then renamed over `path`, so a reader (or a
/// run killed while writing) sees the old file or the new one, never a
/// part.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    use std::io::Write;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    // Unique among processes (shards on several machines may share a
    // folder, so the process id alone is not enough).
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    let tmp = path.with_file_name(format!(".{name}.{}-{nanos}.tmp", std::process::id()));
    let write = || -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    };
    write().map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, e)
    })
}

fn write_histogram_csv(path: &Path, out: &RunOutcome) -> Result<()> {
    let samples = out.recorder.force_samples();
    let bins = histogram::histogram(&samples, histogram::default_bins(samples.len()));
    let mut w = csv::Writer::from_writer(Vec::new());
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
    write_atomic(path, &csv_bytes(path, w)?)
}
