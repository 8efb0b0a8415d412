//! `casimir merge`: a scan's finished points as one CSV (one row per point
//! in scan order, unfinished points included with their status and empty
//! results, so none is silently dropped) and figures beside it:
//!
//! - `force_vs_separation.svg`: F·D/T0 against R with error bars, a series
//!   per box, with the theory's full and k⁻² forces (elastic kernel) and
//!   the line R = L/2 where F vanishes by symmetry;
//! - `force_vs_density.svg`: F·D/T0 against n with the theory (full and
//!   k⁻²) of both kernels and the densities where their C changes sign;
//! - `temperature_vs_box.svg`: T against ln L with the mean-field T0 and the
//!   weighted least-squares fit T/T0 = A + B ln(L/d) (errors of A and B
//!   from the points' standard errors; χ²/dof says whether those describe
//!   the scatter);
//! - `force_histogram_point-N.svg`: the F12 histogram of one point.
//!
//! Each figure is drawn when the scan varies what it plots.

mod figures;
mod read;
mod table;

pub use figures::{LogFit, fit_line};
pub use read::{Measured, TheoryForce};

use super::{MANIFEST_FILE, Manifest, point_dir, read_manifest};
use crate::error::{Error, Result};
use crate::output;
use crate::simulation::{CHECKPOINT_FILE, DONE_FILE};
use figures::{force_vs_density, force_vs_separation, histogram_figure, temperature_vs_box};
use read::{TheoryCache, measured};
use std::path::{Path, PathBuf};

/// Where a point stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Finished (`done` marker).
    Done,
    /// Started but not finished: stopped, killed or still running.
    Unfinished,
    /// No output yet.
    NotStarted,
}

impl Status {
    /// The CSV's word.
    pub fn word(self) -> &'static str {
        match self {
            Status::Done => "done",
            Status::Unfinished => "unfinished",
            Status::NotStarted => "not started",
        }
    }
}

/// One row of the merged table.
#[derive(Debug, Clone)]
pub struct Row {
    /// Scan position.
    pub index: usize,
    /// Folder name.
    pub name: String,
    /// The varied keys' values, as text, in the scan's key order.
    pub values: Vec<String>,
    /// Where the point stands.
    pub status: Status,
    /// What it measured, if finished.
    pub measured: Option<Measured>,
}

/// What a merge produced.
#[derive(Debug, Clone)]
pub struct MergeReport {
    /// Every point, in scan order.
    pub rows: Vec<Row>,
    /// The CSV written.
    pub csv: PathBuf,
    /// The figures written.
    pub figures: Vec<PathBuf>,
    /// The T(L) fit, where the scan varies L.
    pub fit: Option<LogFit>,
}

/// Collects the points of the scan in `dir`.
pub fn collect(dir: &Path) -> Result<(Manifest, Vec<Row>)> {
    let manifest = read_manifest(dir)?;
    let mut theory = TheoryCache::new();
    let mut rows = Vec::with_capacity(manifest.points.len());
    for p in &manifest.points {
        let folder = point_dir(dir, &p.name);
        let status = if folder.join(DONE_FILE).is_file() {
            Status::Done
        } else if folder.join(CHECKPOINT_FILE).is_file() || folder.join("summary.json").is_file() {
            Status::Unfinished
        } else {
            Status::NotStarted
        };
        let measured = match status {
            Status::Done => Some(measured(&folder, &mut theory)?),
            _ => None,
        };
        let values = manifest
            .varied
            .iter()
            .map(|k| match p.values.get(k) {
                Some(serde_json::Value::String(s)) => s.clone(),
                Some(serde_json::Value::Number(x)) => match (x.as_i64(), x.as_f64()) {
                    (Some(i), _) => i.to_string(),
                    (None, Some(f)) => format!("{f}"),
                    _ => x.to_string(),
                },
                Some(v) => v.to_string(),
                None => String::new(),
            })
            .collect();
        rows.push(Row {
            index: p.index,
            name: p.name.clone(),
            values,
            status,
            measured,
        });
    }
    Ok((manifest, rows))
}

/// Merges the scan in `dir` into `out` (default `DIR/merged.csv`) and the
/// figures beside it; `histogram` picks the point whose F12 histogram is
/// drawn (default: the first finished point with force windows).
pub fn merge(dir: &Path, out: Option<&Path>, histogram: Option<usize>) -> Result<MergeReport> {
    let (manifest, rows) = collect(dir)?;
    if let Some(h) = histogram.filter(|&h| h >= rows.len()) {
        return Err(Error::input(
            "--histogram",
            format!("must be a point index below {}, got {h}", rows.len()),
        ));
    }
    let csv = out.map_or_else(|| dir.join("merged.csv"), Path::to_path_buf);
    let figdir = csv.parent().unwrap_or(Path::new("")).to_path_buf();
    let bytes = table::table(&manifest, &rows, &csv)?;
    if !figdir.as_os_str().is_empty() {
        output::io(&figdir, std::fs::create_dir_all(&figdir))?;
    }
    output::write_atomic(&csv, &bytes)?;
    let done: Vec<&Measured> = rows.iter().filter_map(|r| r.measured.as_ref()).collect();
    let mut figures = Vec::new();
    let p = figdir.join("force_vs_separation.svg");
    if force_vs_separation(&done, &p)? {
        figures.push(p);
    }
    let p = figdir.join("force_vs_density.svg");
    if force_vs_density(&done, &p)? {
        figures.push(p);
    }
    let p = figdir.join("temperature_vs_box.svg");
    let (drawn, fit) = temperature_vs_box(&done, &p)?;
    if drawn {
        figures.push(p);
    }
    let pick = histogram.or_else(|| {
        rows.iter()
            .find(|r| {
                r.measured
                    .as_ref()
                    .is_some_and(|m| m.force().is_some_and(|f| f.windows >= 2))
            })
            .map(|r| r.index)
    });
    if let Some(i) = pick {
        let r = &rows[i];
        let p = figdir.join(format!("force_histogram_point-{i}.svg"));
        if r.status == Status::Done && histogram_figure(&point_dir(dir, &r.name), &r.name, &p)? {
            figures.push(p);
        }
    }
    Ok(MergeReport {
        rows,
        csv,
        figures,
        fit,
    })
}

/// The merge as text: a line per point, the unfinished ones listed, the
/// fit.
pub fn report_text(manifest_varied: &[String], r: &MergeReport) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    for row in &r.rows {
        let values: Vec<String> = manifest_varied
            .iter()
            .zip(&row.values)
            .map(|(k, v)| format!("{k} = {v}"))
            .collect();
        let _ = write!(
            s,
            "{:>4}  {:<40}  {:<11}",
            row.index,
            values.join(", "),
            row.status.word()
        );
        if let Some(m) = &row.measured {
            if let Some((f, e)) = m.reduced_t0() {
                let _ = write!(s, "  F·D/T0 = {f:+.4} ± {e:.4}");
                if let Some(t) = m.theory {
                    let _ = write!(s, " (theory {:+.4} full, {:+.4} k⁻²)", t.full, t.k2);
                }
            }
            let _ = write!(
                s,
                "  T = {:.5} ± {:.5} e0  {:.0} s",
                m.temperature().0,
                m.temperature().1,
                m.summary.wall_seconds
            );
        }
        s.push('\n');
    }
    let unfinished: Vec<&str> = r
        .rows
        .iter()
        .filter(|x| x.status != Status::Done)
        .map(|x| x.name.as_str())
        .collect();
    if unfinished.is_empty() {
        let _ = writeln!(s, "all {} points finished", r.rows.len());
    } else {
        let _ = writeln!(
            s,
            "{} of {} points unfinished (not in the figures): {}",
            unfinished.len(),
            r.rows.len(),
            unfinished.join(", ")
        );
    }
    if let Some(f) = r.fit {
        let _ = writeln!(
            s,
            "T/T0 = A + B ln(L/d): A = {:.5} ± {:.5}, B = {:.6} ± {:.6} ({} points, χ²/dof = {:.2})",
            f.a.0, f.a.1, f.b.0, f.b.1, f.points, f.chi2_per_dof
        );
    }
    let _ = writeln!(s, "table: {}", r.csv.display());
    for f in &r.figures {
        let _ = writeln!(s, "figure: {}", f.display());
    }
    s
}

/// Whether `dir` is a scan folder (it has the point list).
pub fn is_scan_dir(dir: &Path) -> bool {
    dir.join(MANIFEST_FILE).is_file()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points on y = 1 + 0.5 x with equal errors: the fit gives A and B
    /// back, χ² = 0, and errors of a straight-line fit, σ_B² = σ²/Σ(x − x̄)².
    #[test]
    fn log_fit_recovers_a_line() {
        let p: Vec<(f64, f64, f64)> = (0..5)
            .map(|i| (i as f64, 1.0 + 0.5 * i as f64, 0.1))
            .collect();
        let f = fit_line(&p).unwrap();
        assert!((f.a.0 - 1.0).abs() < 1e-12 && (f.b.0 - 0.5).abs() < 1e-12);
        assert!(f.chi2_per_dof < 1e-20);
        assert!((f.b.1 - (0.01f64 / 10.0).sqrt()).abs() < 1e-12, "{}", f.b.1);
    }
}
