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

use super::{MANIFEST_FILE, Manifest, point_dir, read_manifest};
use crate::error::{Error, Result};
use crate::output::figure::{Series, line_plot, line_plot_legend_left};
use crate::output::{self, csv_err};
use crate::scene::{self, Scene};
use crate::simulation::{CHECKPOINT_FILE, DONE_FILE};
use crate::theory::force::{Geometry, KernelModel, PressureKernel, sign_change_density_with};
use crate::theory::hydro::Hydrodynamics;
use crate::theory::ksum::{Cutoff, PressureModel, Regularisation, Spectrum};
use crate::theory::meanfield::HomogeneousState;
use std::collections::HashMap;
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

/// The theory's F·D/T0 at a point's (n, α, Γ, L, D, R).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TheoryForce {
    /// Full kernel, elastic equation of state.
    pub full: f64,
    /// k⁻² part, elastic.
    pub k2: f64,
    /// Full kernel, Enskog pressure.
    pub full_enskog: f64,
    /// k⁻² part, Enskog.
    pub k2_enskog: f64,
}

/// What a finished point measured (reported units).
#[derive(Debug, Clone, PartialEq)]
pub struct Measured {
    /// Engine.
    pub engine: String,
    /// Box (d).
    pub lx: f64,
    /// Box height (d).
    pub ly: f64,
    /// Density over the free area (d⁻²).
    pub density: f64,
    /// Restitution.
    pub restitution: f64,
    /// Bath Γ (e0/t0) if driven.
    pub gamma: Option<f64>,
    /// Centre separation R of a pair of intruders (d).
    pub separation: Option<f64>,
    /// Their diameter D (d).
    pub diameter: Option<f64>,
    /// F (e0/d): mean, standard error, standard deviation, windows, and
    /// whether the error reached its plateau.
    pub force: Option<(f64, f64, f64, u64, bool)>,
    /// Mean-field T0 (e0).
    pub temperature_mean_field: Option<f64>,
    /// T (e0) and its error.
    pub temperature: (f64, f64),
    /// Drift energy (e0).
    pub drift_energy: f64,
    /// ν (1/t0).
    pub collision_frequency: f64,
    /// p (e0/d²).
    pub pressure: f64,
    /// Measured time (t0).
    pub duration: f64,
    /// Wall-clock seconds.
    pub wall_seconds: f64,
    /// The theory beside it.
    pub theory: Option<TheoryForce>,
}

impl Measured {
    /// F·D/T0 and its error (needs T0 and D).
    pub fn reduced_t0(&self) -> Option<(f64, f64)> {
        let (f, e, ..) = self.force?;
        let s = self.diameter? / self.temperature_mean_field?;
        Some((f * s, e * s))
    }

    /// F·D/T with the measured T, and its error (that of F; T's relative
    /// error is a thousand times smaller).
    pub fn reduced_t(&self) -> Option<(f64, f64)> {
        let (f, e, ..) = self.force?;
        let s = self.diameter? / self.temperature.0;
        Some((f * s, e * s))
    }
}

/// One row of the merged table.
#[derive(Debug, Clone, PartialEq)]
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

/// The fit T/T0 = A + B ln(L/d).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogFit {
    /// A and its error.
    pub a: (f64, f64),
    /// B and its error.
    pub b: (f64, f64),
    /// χ² per degree of freedom.
    pub chi2_per_dof: f64,
    /// Points fitted.
    pub points: usize,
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

fn num(v: &serde_json::Value, path: &[&str]) -> Option<f64> {
    path.iter().try_fold(v, |v, k| v.get(k))?.as_f64()
}

/// The theory's forces for a scene with a symmetric pair of intruders in
/// a square driven box, cached per state.
struct TheoryCache {
    models: HashMap<[u64; 3], Option<[KernelModel; 2]>>,
}

impl TheoryCache {
    fn new() -> Self {
        TheoryCache {
            models: HashMap::new(),
        }
    }

    fn models(&mut self, n: f64, alpha: f64, gamma: f64) -> Option<[KernelModel; 2]> {
        *self
            .models
            .entry([n.to_bits(), alpha.to_bits(), gamma.to_bits()])
            .or_insert_with(|| {
                let state = HomogeneousState::try_driven(n, alpha, gamma).ok()?;
                let h = Hydrodynamics::new(state);
                let m = PressureModel::new(h, Cutoff::for_state(&h)).ok()?;
                Some([
                    KernelModel::new(m, PressureKernel::Elastic).ok()?,
                    KernelModel::new(m, PressureKernel::Enskog).ok()?,
                ])
            })
    }

    /// F·D/T0 of `kernel` (0 elastic, 1 Enskog) and `part`.
    #[allow(clippy::too_many_arguments)]
    fn force(
        &mut self,
        n: f64,
        alpha: f64,
        gamma: f64,
        l: f64,
        d: f64,
        r: f64,
        kernel: usize,
        part: Spectrum,
    ) -> Option<f64> {
        let m = self.models(n, alpha, gamma)?;
        let g = Geometry::new(l, d).ok()?;
        m[kernel]
            .reduced_force(&g, r, part, Regularisation::SubtractLargeK)
            .ok()
    }

    fn point(&mut self, m: &Measured) -> Option<TheoryForce> {
        let (r, d, gamma) = (m.separation?, m.diameter?, m.gamma?);
        if m.lx != m.ly || m.restitution >= 1.0 {
            return None;
        }
        let (n, a, l) = (m.density, m.restitution, m.lx);
        let mut f = |k, p| self.force(n, a, gamma, l, d, r, k, p);
        Some(TheoryForce {
            full: f(0, Spectrum::Full)?,
            k2: f(0, Spectrum::InverseSquare)?,
            full_enskog: f(1, Spectrum::Full)?,
            k2_enskog: f(1, Spectrum::InverseSquare)?,
        })
    }
}

/// The separation and diameter of a symmetric pair on a horizontal line.
fn pair(scene: &Scene) -> Option<(f64, f64)> {
    let [a, b] = scene.intruders.as_slice() else {
        return None;
    };
    (a.y == b.y && a.diameter == b.diameter).then(|| {
        (
            crate::physics::lattice::min_image_x(b.x - a.x, scene.lx).abs(),
            a.diameter,
        )
    })
}

/// Reads a finished point's folder.
fn measured(folder: &Path, theory: &mut TheoryCache) -> Result<Measured> {
    let path = folder.join("summary.json");
    let text = output::io(&path, std::fs::read_to_string(&path))?;
    let v: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| Error::Runtime(format!("{}: {e}", path.display())))?;
    let scene = scene::load(&folder.join("scene.toml"), &[])?;
    let need = |p: &[&str]| {
        num(&v, p).ok_or_else(|| {
            Error::Runtime(format!("{}: no number at {}", path.display(), p.join(".")))
        })
    };
    let force = v.get("force").filter(|f| !f.is_null()).map(|f| {
        (
            num(f, &["mean"]).unwrap_or(f64::NAN),
            num(f, &["stderr"]).unwrap_or(f64::NAN),
            num(f, &["std"]).unwrap_or(f64::NAN),
            f.get("windows").and_then(|w| w.as_u64()).unwrap_or(0),
            f.get("stderr_reliable")
                .and_then(|w| w.as_bool())
                .unwrap_or(false),
        )
    });
    let (separation, diameter) = pair(&scene).unzip();
    let mut m = Measured {
        engine: v["engine"].as_str().unwrap_or("").to_string(),
        lx: scene.lx,
        ly: scene.ly,
        density: scene.density,
        restitution: scene.restitution,
        gamma: scene.bath.map(|b| b.gamma),
        separation,
        diameter,
        force,
        temperature_mean_field: num(&v, &["temperature_mean_field"]),
        temperature: (need(&["temperature"])?, need(&["temperature_stderr"])?),
        drift_energy: need(&["drift_energy"])?,
        collision_frequency: need(&["collision_frequency"])?,
        pressure: need(&["pressure"])?,
        duration: need(&["duration"])?,
        wall_seconds: need(&["wall_seconds"])?,
        theory: None,
    };
    m.theory = theory.point(&m);
    Ok(m)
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

fn opt(x: Option<f64>) -> String {
    x.map_or(String::new(), |v| v.to_string())
}

/// The merged table as CSV bytes.
fn table(manifest: &Manifest, rows: &[Row], path: &Path) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header: Vec<String> = vec!["index".into(), "point".into()];
    header.extend(manifest.varied.iter().cloned());
    header.extend(
        [
            "status",
            "engine",
            "lx_d",
            "ly_d",
            "density_per_d2",
            "restitution",
            "separation_d",
            "diameter_d",
            "f_d_over_t0",
            "f_d_over_t0_stderr",
            "f_stderr_reliable",
            "theory_f_d_over_t0_full",
            "theory_f_d_over_t0_k2",
            "theory_f_d_over_t0_full_enskog",
            "theory_f_d_over_t0_k2_enskog",
            "f_e0_per_d",
            "f_stderr_e0_per_d",
            "sigma_f_e0_per_d",
            "f_d_over_t",
            "f_d_over_t_stderr",
            "temperature_e0",
            "temperature_stderr_e0",
            "temperature_mean_field_e0",
            "drift_energy_e0",
            "collision_frequency_per_t0",
            "pressure_e0_per_d2",
            "windows",
            "duration_t0",
            "wall_seconds",
        ]
        .iter()
        .map(|s| s.to_string()),
    );
    w.write_record(&header).map_err(|e| csv_err(path, e))?;
    for r in rows {
        let mut rec = vec![r.index.to_string(), r.name.clone()];
        rec.extend(r.values.iter().cloned());
        rec.push(r.status.word().into());
        match &r.measured {
            None => rec.extend(std::iter::repeat_n(String::new(), header.len() - rec.len())),
            Some(m) => {
                let t = m.theory;
                let (f0, e0) = m.reduced_t0().unzip();
                let (ft, et) = m.reduced_t().unzip();
                rec.extend([
                    m.engine.clone(),
                    m.lx.to_string(),
                    m.ly.to_string(),
                    m.density.to_string(),
                    m.restitution.to_string(),
                    opt(m.separation),
                    opt(m.diameter),
                    opt(f0),
                    opt(e0),
                    m.force.map_or(String::new(), |f| f.4.to_string()),
                    opt(t.map(|t| t.full)),
                    opt(t.map(|t| t.k2)),
                    opt(t.map(|t| t.full_enskog)),
                    opt(t.map(|t| t.k2_enskog)),
                    opt(m.force.map(|f| f.0)),
                    opt(m.force.map(|f| f.1)),
                    opt(m.force.map(|f| f.2)),
                    opt(ft),
                    opt(et),
                    m.temperature.0.to_string(),
                    m.temperature.1.to_string(),
                    opt(m.temperature_mean_field),
                    m.drift_energy.to_string(),
                    m.collision_frequency.to_string(),
                    m.pressure.to_string(),
                    m.force.map_or(String::new(), |f| f.3.to_string()),
                    m.duration.to_string(),
                    m.wall_seconds.to_string(),
                ]);
            }
        }
        w.write_record(&rec).map_err(|e| csv_err(path, e))?;
    }
    w.into_inner()
        .map_err(|e| Error::io(path, std::io::Error::other(e.to_string())))
}

/// Weighted least squares y = A + B x with errors σ (unweighted, errors
/// from the residuals, where some σ is not positive); needs 3 points.
pub fn fit_line(points: &[(f64, f64, f64)]) -> Option<LogFit> {
    if points.len() < 3 {
        return None;
    }
    let weighted = points.iter().all(|p| p.2 > 0.0 && p.2.is_finite());
    let w = |p: &(f64, f64, f64)| if weighted { 1.0 / (p.2 * p.2) } else { 1.0 };
    let (mut s, mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for p in points {
        let wi = w(p);
        s += wi;
        sx += wi * p.0;
        sy += wi * p.1;
        sxx += wi * p.0 * p.0;
        sxy += wi * p.0 * p.1;
    }
    let det = s * sxx - sx * sx;
    if det <= 0.0 {
        return None;
    }
    let b = (s * sxy - sx * sy) / det;
    let a = (sxx * sy - sx * sxy) / det;
    let dof = (points.len() - 2) as f64;
    let chi2: f64 = points
        .iter()
        .map(|p| w(p) * (p.1 - a - b * p.0).powi(2))
        .sum();
    // Without weights the residual variance sets the scale.
    let scale = if weighted { 1.0 } else { chi2 / dof };
    Some(LogFit {
        a: (a, (scale * sxx / det).sqrt()),
        b: (b, (scale * s / det).sqrt()),
        chi2_per_dof: if weighted { chi2 / dof } else { f64::NAN },
        points: points.len(),
    })
}

/// Distinct values (to 10⁻⁹ relative), sorted.
fn distinct(mut x: Vec<f64>) -> Vec<f64> {
    x.sort_by(f64::total_cmp);
    x.dedup_by(|a, b| (*a - *b).abs() <= 1e-9 * b.abs().max(1.0));
    x
}

/// Groups `items` by a key, keeping the order of first appearance.
fn groups<T, K: PartialEq>(items: Vec<T>, key: impl Fn(&T) -> K) -> Vec<(K, Vec<T>)> {
    let mut out: Vec<(K, Vec<T>)> = Vec::new();
    for it in items {
        let k = key(&it);
        match out.iter_mut().find(|g| g.0 == k) {
            Some(g) => g.1.push(it),
            None => out.push((k, vec![it])),
        }
    }
    out
}

/// A vertical line at `x` over [lo, hi] (it also makes the y range hold
/// every error bar, which the plot's range does not count).
fn vline(label: String, x: f64, lo: f64, hi: f64) -> Series {
    Series::new(label, vec![(x, lo), (x, hi)]).plain()
}

/// The y extent of measured points with their errors and of curves.
fn extent(points: &[(f64, f64, f64)], curves: &[&Series]) -> (f64, f64) {
    let ys = points
        .iter()
        .flat_map(|p| [p.1 - p.2, p.1 + p.2])
        .chain(curves.iter().flat_map(|s| s.points.iter().map(|p| p.1)))
        .filter(|y| y.is_finite());
    ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
        (a.min(y), b.max(y))
    })
}

fn force_vs_separation(rows: &[&Measured], path: &Path) -> Result<bool> {
    let pts: Vec<&Measured> = rows
        .iter()
        .copied()
        .filter(|m| m.separation.is_some() && m.reduced_t0().is_some())
        .collect();
    let gs = groups(pts, |m| {
        (
            m.lx.to_bits(),
            (m.density * 1e3).round() as i64,
            m.restitution.to_bits(),
        )
    });
    if !gs
        .iter()
        .any(|g| distinct(g.1.iter().filter_map(|m| m.separation).collect()).len() >= 2)
    {
        return Ok(false);
    }
    let several_n = distinct(gs.iter().map(|g| g.1[0].density).collect()).len() > 1;
    let mut theory = TheoryCache::new();
    let mut series = Vec::new();
    let mut all_pts = Vec::new();
    let mut lines = Vec::new();
    for (_, g) in &gs {
        let m0 = g[0];
        let label = if several_n {
            format!("L = {} d, n = {:.3}", m0.lx, m0.density)
        } else {
            format!("L = {} d", m0.lx)
        };
        let mut p: Vec<(f64, f64, f64)> = g
            .iter()
            .map(|m| {
                let (f, e) = m.reduced_t0().expect("filtered");
                (m.separation.expect("filtered"), f, e)
            })
            .collect();
        p.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (r0, r1) = (p[0].0, p[p.len() - 1].0);
        series.push(
            Series::new(
                format!("measured, {label}"),
                p.iter().map(|q| (q.0, q.1)).collect(),
            )
            .with_errors(p.iter().map(|q| q.2).collect())
            .markers(),
        );
        if let (Some(gamma), Some(d), true) = (m0.gamma, m0.diameter, m0.lx == m0.ly) {
            for (part, what) in [
                (Spectrum::Full, "theory, full S(k)"),
                (Spectrum::InverseSquare, "theory, k⁻² part"),
            ] {
                let curve: Vec<(f64, f64)> = (0..=48)
                    .map(|i| r0 + (r1 - r0) * i as f64 / 48.0)
                    .filter_map(|r| {
                        theory
                            .force(m0.density, m0.restitution, gamma, m0.lx, d, r, 0, part)
                            .map(|f| (r, f))
                    })
                    .collect();
                if curve.len() > 1 {
                    series.push(Series::new(format!("{what}, {label}"), curve).plain());
                }
            }
        }
        if r1 >= 0.5 * m0.lx - 1e-9 && r0 <= 0.5 * m0.lx {
            lines.push((
                format!("R = L/2 = {} d: F = 0 by symmetry", 0.5 * m0.lx),
                0.5 * m0.lx,
            ));
        }
        all_pts.extend(p);
    }
    // The symmetry lines go first, so that the points are drawn over them.
    let (lo, hi) = extent(&all_pts, &series.iter().collect::<Vec<_>>());
    let mut series: Vec<Series> = lines
        .into_iter()
        .map(|(label, x)| vline(label, x, lo, hi))
        .chain(series)
        .collect();
    series.shrink_to_fit();
    let n0 = gs[0].1[0];
    line_plot(
        path,
        &format!(
            "F·D/T0 against separation (n = {:.3} d⁻², α = {}, D = {} d)",
            n0.density,
            n0.restitution,
            n0.diameter.unwrap_or(f64::NAN)
        ),
        "R (d)",
        "F D / T0",
        &series,
        false,
        false,
    )?;
    Ok(true)
}

fn force_vs_density(rows: &[&Measured], path: &Path) -> Result<bool> {
    let pts: Vec<&Measured> = rows
        .iter()
        .copied()
        .filter(|m| m.separation.is_some() && m.reduced_t0().is_some())
        .collect();
    let gs = groups(pts, |m| {
        (
            m.lx.to_bits(),
            m.separation.map(f64::to_bits),
            m.restitution.to_bits(),
        )
    });
    if !gs
        .iter()
        .any(|g| distinct(g.1.iter().map(|m| m.density).collect()).len() >= 2)
    {
        return Ok(false);
    }
    let mut theory = TheoryCache::new();
    let mut series = Vec::new();
    let mut all_pts = Vec::new();
    let mut alpha_gamma = None;
    let (mut nmin, mut nmax) = (f64::INFINITY, f64::NEG_INFINITY);
    for (_, g) in &gs {
        let m0 = g[0];
        let r = m0.separation.expect("filtered");
        let label = format!("L = {} d, R = {} d", m0.lx, r);
        let mut p: Vec<(f64, f64, f64)> = g
            .iter()
            .map(|m| {
                let (f, e) = m.reduced_t0().expect("filtered");
                (m.density, f, e)
            })
            .collect();
        p.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (n0, n1) = (p[0].0, p[p.len() - 1].0);
        nmin = nmin.min(n0);
        nmax = nmax.max(n1);
        series.push(
            Series::new(
                format!("measured, {label}"),
                p.iter().map(|q| (q.0, q.1)).collect(),
            )
            .with_errors(p.iter().map(|q| q.2).collect())
            .markers(),
        );
        if let (Some(gamma), Some(d), true) = (m0.gamma, m0.diameter, m0.lx == m0.ly) {
            alpha_gamma = Some((m0.restitution, gamma));
            for (k, part, what) in [
                (0, Spectrum::Full, "theory full, elastic kernel"),
                (1, Spectrum::Full, "theory full, Enskog kernel"),
                (0, Spectrum::InverseSquare, "theory k⁻², elastic kernel"),
                (1, Spectrum::InverseSquare, "theory k⁻², Enskog kernel"),
            ] {
                let curve: Vec<(f64, f64)> = (0..=40)
                    .map(|i| n0 + (n1 - n0) * i as f64 / 40.0)
                    .filter_map(|n| {
                        theory
                            .force(n, m0.restitution, gamma, m0.lx, d, r, k, part)
                            .map(|f| (n, f))
                    })
                    .collect();
                if curve.len() > 1 {
                    series.push(Series::new(format!("{what}, {label}"), curve).plain());
                }
            }
        }
        all_pts.extend(p);
    }
    let (lo, hi) = extent(&all_pts, &series.iter().collect::<Vec<_>>());
    series.push(Series::new("F = 0", vec![(nmin, 0.0), (nmax, 0.0)]).plain());
    if let Some((alpha, gamma)) = alpha_gamma {
        for k in PressureKernel::ALL {
            let n = sign_change_density_with(k, alpha, gamma).filter(|n| (nmin..=nmax).contains(n));
            if let Some(n) = n {
                series.push(vline(
                    format!(
                        "C = 0 at n = {n:.4} d⁻² ({} kernel)",
                        if k == PressureKernel::Elastic {
                            "elastic"
                        } else {
                            "Enskog"
                        }
                    ),
                    n,
                    lo,
                    hi,
                ));
            }
        }
    }
    line_plot_legend_left(
        path,
        "F·D/T0 against density, with the theory of both kernels",
        "n (d⁻²)",
        "F D / T0",
        &series,
        false,
        false,
    )?;
    Ok(true)
}

fn temperature_vs_box(rows: &[&Measured], path: &Path) -> Result<(bool, Option<LogFit>)> {
    let pts: Vec<&Measured> = rows
        .iter()
        .copied()
        .filter(|m| m.lx == m.ly && m.temperature_mean_field.is_some())
        .collect();
    let gs = groups(pts, |m| {
        (
            (m.density * 1e2).round() as i64,
            m.restitution.to_bits(),
            m.separation.is_some(),
        )
    });
    let Some((_, g)) = gs
        .into_iter()
        .max_by_key(|g| distinct(g.1.iter().map(|m| m.lx).collect()).len())
    else {
        return Ok((false, None));
    };
    if distinct(g.iter().map(|m| m.lx).collect()).len() < 2 {
        return Ok((false, None));
    }
    let mut p: Vec<(f64, f64, f64, f64)> = g
        .iter()
        .map(|m| {
            (
                m.lx,
                m.temperature.0,
                m.temperature.1,
                m.temperature_mean_field.expect("filtered"),
            )
        })
        .collect();
    p.sort_by(|a, b| a.0.total_cmp(&b.0));
    let fit = fit_line(
        &p.iter()
            .map(|q| (q.0.ln(), q.1 / q.3, q.2 / q.3))
            .collect::<Vec<_>>(),
    );
    let t0 = p.iter().map(|q| q.3).sum::<f64>() / p.len() as f64;
    // Against ln L, where the fit is a straight line (a log axis would
    // label only the powers of ten).
    let (x0, x1) = (p[0].0.ln(), p[p.len() - 1].0.ln());
    let mut series = vec![
        Series::new("measured T", p.iter().map(|q| (q.0.ln(), q.1)).collect())
            .with_errors(p.iter().map(|q| q.2).collect())
            .markers(),
        Series::new(
            format!("mean-field T0 = {t0:.4} e0"),
            vec![(x0, t0), (x1, t0)],
        )
        .plain(),
    ];
    let title = match &fit {
        Some(f) => {
            series.push(
                Series::new(
                    format!(
                        "fit T/T0 = A + B ln L: A = {:.4} ± {:.4}, B = {:.5} ± {:.5}",
                        f.a.0, f.a.1, f.b.0, f.b.1
                    ),
                    [x0, x1]
                        .iter()
                        .map(|&x| (x, t0 * (f.a.0 + f.b.0 * x)))
                        .collect(),
                )
                .plain(),
            );
            format!(
                "Temperature against box size (n = {:.3} d⁻², χ²/dof = {:.2})",
                g[0].density, f.chi2_per_dof
            )
        }
        None => format!("Temperature against box size (n = {:.3} d⁻²)", g[0].density),
    };
    let sizes: Vec<String> = p.iter().map(|q| format!("{}", q.0)).collect();
    line_plot_legend_left(
        path,
        &title,
        &format!("ln(L/d), L = {} d", sizes.join(", ")),
        "T (e0)",
        &series,
        false,
        false,
    )?;
    Ok((true, fit))
}

fn histogram_figure(folder: &Path, name: &str, path: &Path) -> Result<bool> {
    let file = folder.join("force_histogram.csv");
    let Ok(mut r) = csv::Reader::from_path(&file) else {
        return Ok(false);
    };
    let mut steps = Vec::new();
    let mut count = 0u64;
    for rec in r.records() {
        let rec = rec.map_err(|e| csv_err(&file, e))?;
        let f = |i: usize| rec.get(i).and_then(|s| s.parse::<f64>().ok());
        if let (Some(lo), Some(hi), Some(c), Some(d)) = (f(0), f(1), f(2), f(3)) {
            steps.push((lo, d));
            steps.push((hi, d));
            count += c as u64;
        }
    }
    if steps.len() < 2 {
        return Ok(false);
    }
    line_plot(
        path,
        &format!("F12 over {count} windows, point {name}"),
        "F12 (e0/d)",
        "probability density (d/e0)",
        &[Series::new("F12", steps)],
        false,
        false,
    )?;
    Ok(true)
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
    let bytes = table(&manifest, &rows, &csv)?;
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
                    .is_some_and(|m| m.force.is_some_and(|f| f.3 >= 2))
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
                m.temperature.0, m.temperature.1, m.wall_seconds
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
