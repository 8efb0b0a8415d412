//! The merge's figures, each drawn when the scan varies what it plots:
//! F·D/T0 against R and against n with the theory, T against ln L with its
//! fit, and one point's F12 histogram.

use super::read::{Measured, TheoryCache};
use crate::error::Result;
use crate::output::csv_err;
use crate::output::figure::{Legend, Plot, Series};
use crate::theory::force::{PressureKernel, sign_change_density_with};
use crate::theory::ksum::Spectrum;
use std::path::Path;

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

/// The rows with a separation and a measured F·D/T0.
fn with_force<'a>(rows: &[&'a Measured]) -> Vec<&'a Measured> {
    rows.iter()
        .copied()
        .filter(|m| m.separation.is_some() && m.reduced_t0().is_some())
        .collect()
}

/// A group's (x, F·D/T0, error), sorted by x.
fn force_points(g: &[&Measured], x: impl Fn(&Measured) -> f64) -> Vec<(f64, f64, f64)> {
    let mut p: Vec<(f64, f64, f64)> = g
        .iter()
        .filter_map(|m| m.reduced_t0().map(|(f, e)| (x(m), f, e)))
        .collect();
    p.sort_by(|a, b| a.0.total_cmp(&b.0));
    p
}

/// Measured points with their error bars.
fn measured(label: String, p: &[(f64, f64, f64)]) -> Series {
    Series::new(label, p.iter().map(|q| (q.0, q.1)).collect())
        .with_errors(p.iter().map(|q| q.2).collect())
        .markers()
}

/// A theory curve at `steps` + 1 points over [a, b], where it exists.
fn curve(
    label: String,
    (a, b): (f64, f64),
    steps: usize,
    mut f: impl FnMut(f64) -> Option<f64>,
) -> Option<Series> {
    let points: Vec<(f64, f64)> = (0..=steps)
        .map(|i| a + (b - a) * i as f64 / steps as f64)
        .filter_map(|x| f(x).map(|y| (x, y)))
        .collect();
    (points.len() > 1).then(|| Series::new(label, points).plain())
}

/// Whether some group has at least two distinct values of `x`.
fn varies(gs: &[(impl Sized, Vec<&Measured>)], x: impl Fn(&Measured) -> f64) -> bool {
    gs.iter()
        .any(|g| distinct(g.1.iter().map(|m| x(m)).collect()).len() >= 2)
}

pub(super) fn force_vs_separation(rows: &[&Measured], path: &Path) -> Result<bool> {
    let separation = |m: &Measured| m.separation.expect("with_force");
    let gs = groups(with_force(rows), |m| {
        let n = (m.density() * 1e3).round() as i64;
        (m.lx().to_bits(), n, m.restitution().to_bits())
    });
    if !varies(&gs, separation) {
        return Ok(false);
    }
    let several_n = distinct(gs.iter().map(|g| g.1[0].density()).collect()).len() > 1;
    let mut theory = TheoryCache::new();
    let (mut series, mut all_pts, mut lines) = (Vec::new(), Vec::new(), Vec::new());
    for (_, g) in &gs {
        let m0 = g[0];
        let label = match several_n {
            true => format!("L = {} d, n = {:.3}", m0.lx(), m0.density()),
            false => format!("L = {} d", m0.lx()),
        };
        let p = force_points(g, separation);
        let range = (p[0].0, p[p.len() - 1].0);
        series.push(measured(format!("measured, {label}"), &p));
        if let (Some(gamma), Some(d), true) = (m0.gamma, m0.diameter, m0.lx() == m0.ly()) {
            let (n, alpha, l) = (m0.density(), m0.restitution(), m0.lx());
            for (part, what) in [
                (Spectrum::Full, "theory, full S(k)"),
                (Spectrum::InverseSquare, "theory, k⁻² part"),
            ] {
                series.extend(curve(format!("{what}, {label}"), range, 48, |r| {
                    theory.force(n, alpha, gamma, l, d, r, 0, part)
                }));
            }
        }
        let half = 0.5 * m0.lx();
        if range.1 >= half - 1e-9 && range.0 <= half {
            lines.push((format!("R = L/2 = {half} d: F = 0 by symmetry"), half));
        }
        all_pts.extend(p);
    }
    // The symmetry lines go first, so that the points are drawn over them.
    let (lo, hi) = extent(&all_pts, &series.iter().collect::<Vec<_>>());
    let lines = lines.into_iter().map(|(label, x)| vline(label, x, lo, hi));
    let series: Vec<Series> = lines.chain(series).collect();
    let n0 = gs[0].1[0];
    let title = format!(
        "F·D/T0 against separation (n = {:.3} d⁻², α = {}, D = {} d)",
        n0.density(),
        n0.restitution(),
        n0.diameter.unwrap_or(f64::NAN)
    );
    Plot::new(&title, "R (d)", "F D / T0").draw(path, &series)?;
    Ok(true)
}

pub(super) fn force_vs_density(rows: &[&Measured], path: &Path) -> Result<bool> {
    let gs = groups(with_force(rows), |m| {
        let r = m.separation.map(f64::to_bits);
        (m.lx().to_bits(), r, m.restitution().to_bits())
    });
    if !varies(&gs, Measured::density) {
        return Ok(false);
    }
    let mut theory = TheoryCache::new();
    let (mut series, mut all_pts, mut alpha_gamma) = (Vec::new(), Vec::new(), None);
    for (_, g) in &gs {
        let m0 = g[0];
        let r = m0.separation.expect("with_force");
        let label = format!("L = {} d, R = {} d", m0.lx(), r);
        let p = force_points(g, Measured::density);
        let range = (p[0].0, p[p.len() - 1].0);
        series.push(measured(format!("measured, {label}"), &p));
        if let (Some(gamma), Some(d), true) = (m0.gamma, m0.diameter, m0.lx() == m0.ly()) {
            let (alpha, l) = (m0.restitution(), m0.lx());
            alpha_gamma = Some((alpha, gamma));
            for (k, part, what) in [
                (0, Spectrum::Full, "theory full, elastic kernel"),
                (1, Spectrum::Full, "theory full, Enskog kernel"),
                (0, Spectrum::InverseSquare, "theory k⁻², elastic kernel"),
                (1, Spectrum::InverseSquare, "theory k⁻², Enskog kernel"),
            ] {
                series.extend(curve(format!("{what}, {label}"), range, 40, |n| {
                    theory.force(n, alpha, gamma, l, d, r, k, part)
                }));
            }
        }
        all_pts.extend(p);
    }
    let (lo, hi) = extent(&all_pts, &series.iter().collect::<Vec<_>>());
    let nmin = all_pts.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
    let nmax = all_pts
        .iter()
        .map(|p| p.0)
        .fold(f64::NEG_INFINITY, f64::max);
    series.push(Series::new("F = 0", vec![(nmin, 0.0), (nmax, 0.0)]).plain());
    let kernels = alpha_gamma.map(|ag| PressureKernel::ALL.map(|k| (k, ag)));
    for (k, (alpha, gamma)) in kernels.into_iter().flatten() {
        let n = sign_change_density_with(k, alpha, gamma).filter(|n| (nmin..=nmax).contains(n));
        if let Some(n) = n {
            let name = match k {
                PressureKernel::Elastic => "elastic",
                PressureKernel::Enskog => "Enskog",
            };
            series.push(vline(
                format!("C = 0 at n = {n:.4} d⁻² ({name} kernel)"),
                n,
                lo,
                hi,
            ));
        }
    }
    Plot::new(
        "F·D/T0 against density, with the theory of both kernels",
        "n (d⁻²)",
        "F D / T0",
    )
    .legend(Legend::UpperLeft)
    .draw(path, &series)?;
    Ok(true)
}

/// The largest group of square-box points (same n, α and intruders or not)
/// whose sizes vary, if one has two sizes.
fn box_size_group<'a>(rows: &[&'a Measured]) -> Option<Vec<&'a Measured>> {
    let pts: Vec<&Measured> = rows
        .iter()
        .copied()
        .filter(|m| m.lx() == m.ly() && m.temperature_mean_field().is_some())
        .collect();
    let gs = groups(pts, |m| {
        let n = (m.density() * 1e2).round() as i64;
        (n, m.restitution().to_bits(), m.separation.is_some())
    });
    let sizes = |g: &[&Measured]| distinct(g.iter().map(|m| m.lx()).collect()).len();
    let (_, g) = gs.into_iter().max_by_key(|g| sizes(&g.1))?;
    (sizes(&g) >= 2).then_some(g)
}

pub(super) fn temperature_vs_box(
    rows: &[&Measured],
    path: &Path,
) -> Result<(bool, Option<LogFit>)> {
    let Some(g) = box_size_group(rows) else {
        return Ok((false, None));
    };
    let mut p: Vec<(f64, f64, f64, f64)> = g
        .iter()
        .map(|m| {
            (
                m.lx(),
                m.temperature().0,
                m.temperature().1,
                m.temperature_mean_field().expect("filtered"),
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
                g[0].density(),
                f.chi2_per_dof
            )
        }
        None => format!(
            "Temperature against box size (n = {:.3} d⁻²)",
            g[0].density()
        ),
    };
    let sizes: Vec<String> = p.iter().map(|q| format!("{}", q.0)).collect();
    Plot::new(
        &title,
        &format!("ln(L/d), L = {} d", sizes.join(", ")),
        "T (e0)",
    )
    .legend(Legend::UpperLeft)
    .draw(path, &series)?;
    Ok((true, fit))
}

pub(super) fn histogram_figure(folder: &Path, name: &str, path: &Path) -> Result<bool> {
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
    Plot::new(
        &format!("F12 over {count} windows, point {name}"),
        "F12 (e0/d)",
        "probability density (d/e0)",
    )
    .draw(path, &[Series::new("F12", steps)])?;
    Ok(true)
}
