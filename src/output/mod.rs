//! Output of a run: `summary.json`, `force.csv` (one row per window),
//! `force_histogram.csv`, the resolved `scene.toml`, and figures
//! (`force_histogram.svg`, `force_series.svg`) when there are force windows.

pub mod compare;
pub mod figure;
pub mod summary;

pub use summary::Summary;

use crate::error::{Error, Result};
use crate::observe::{Recorder, WindowRecord, histogram};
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

/// Writes every output file of a run into `dir` (created if needed), each
/// atomically.
pub fn write_run(dir: &Path, scene: &Scene, out: &RunOutcome, summary: &Summary) -> Result<()> {
    io(dir, std::fs::create_dir_all(dir))?;
    write_atomic(&dir.join("scene.toml"), scene.to_toml().as_bytes())?;
    let json = serde_json::to_string_pretty(summary).expect("a summary serialises");
    write_atomic(&dir.join("summary.json"), (json + "\n").as_bytes())?;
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
    w.into_inner()
        .map_err(|e| Error::io(path, std::io::Error::other(e.to_string())))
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
    let bytes = w
        .into_inner()
        .map_err(|e| Error::io(path, std::io::Error::other(e.to_string())))?;
    write_atomic(path, &bytes)
}
