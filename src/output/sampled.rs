//! Outputs of the configuration samplers: `fields.csv` and its heat maps
//! (`fields_density.png`, `fields_temperature.png`, `fields_ux.png`,
//! `fields_uy.png`), and `structure.csv` with the log-log figure of the
//! measured structure factors beside `casimir theory structure`
//! (`structure.svg`/`.png`) and, for a driven scene, k² S(k) against the
//! theory's S⁰ prefactors (`structure_k2.svg`/`.png`).

use std::path::Path;

use super::figure::{self, HeatMap, Series};
use super::{csv_bytes, csv_err, write_atomic};
use crate::error::Result;
use crate::observe::fields::{FieldCell, FieldMaps};
use crate::observe::structure::{StructureSampler, StructureShell};
use crate::scene::Scene;
use crate::theory::hydro::{Hydrodynamics, StructureFactors};
use crate::theory::meanfield::HomogeneousState;

/// The files a run's samplers may write (removed when a run starts afresh
/// in a folder, so none of an older run's is taken for the new one's).
pub const SAMPLED_OUTPUTS: [&str; 11] = [
    super::extxyz::SNAPSHOT_FILE,
    "fields.csv",
    "fields_density.png",
    "fields_temperature.png",
    "fields_ux.png",
    "fields_uy.png",
    "structure.csv",
    "structure.svg",
    "structure.png",
    "structure_k2.svg",
    "structure_k2.png",
];

/// `fields.csv` (one row per cell) and the four heat maps.
pub fn write_fields(dir: &Path, maps: &FieldMaps) -> Result<()> {
    let cells = maps.results();
    let path = dir.join("fields.csv");
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "ix",
        "iy",
        "x_d",
        "y_d",
        "free_fraction",
        "grains_mean",
        "density_per_d2",
        "temperature_e0",
        "ux_sqrt_e0_per_m",
        "uy_sqrt_e0_per_m",
        "pxx_kinetic_e0_per_d2",
        "pyy_kinetic_e0_per_d2",
        "pxy_kinetic_e0_per_d2",
    ])
    .map_err(|e| csv_err(&path, e))?;
    for c in &cells {
        w.write_record([
            c.ix.to_string(),
            c.iy.to_string(),
            c.x.to_string(),
            c.y.to_string(),
            c.free_fraction.to_string(),
            c.grains.to_string(),
            c.density.to_string(),
            c.temperature.to_string(),
            c.ux.to_string(),
            c.uy.to_string(),
            c.pxx.to_string(),
            c.pyy.to_string(),
            c.pxy.to_string(),
        ])
        .map_err(|e| csv_err(&path, e))?;
    }
    write_atomic(&path, &csv_bytes(&path, w)?)?;
    if maps.samples() == 0 {
        return Ok(());
    }
    let circles: Vec<(f64, f64, f64)> = maps
        .intruders()
        .iter()
        .map(|i| (i.x, i.y, 0.5 * i.diameter))
        .collect();
    let samples = maps.samples();
    let [nx, ny] = maps.grid();
    let field = |f: fn(&FieldCell) -> f64| -> Vec<f64> { cells.iter().map(f).collect() };
    // The density as its excess over the mean density of the open area,
    // n_mean = Σ N_c / Σ A_c f_c, on a diverging map over ±4 median absolute
    // deviations of the cells (about 6 noise standard deviations): the
    // contact layers saturate, and the weaker layers beyond them, denser
    // and thinner than n_mean by a few per cent, stay visible.
    let cell_area = maps.size()[0] * maps.size()[1] / (nx * ny) as f64;
    let kept = |c: &FieldCell| c.free_fraction >= 0.05 && c.density.is_finite();
    let open: f64 = cells
        .iter()
        .filter(|c| kept(c))
        .map(|c| c.free_fraction)
        .sum();
    let grains: f64 = cells.iter().filter(|c| kept(c)).map(|c| c.grains).sum();
    let mean = grains / (open * cell_area);
    let excess: Vec<f64> = cells
        .iter()
        .map(|c| {
            if kept(c) {
                c.density / mean - 1.0
            } else {
                f64::NAN
            }
        })
        .collect();
    let spread = 4.0 * median_absolute_deviation(&excess);
    let density_label = format!("n/n_mean − 1, n_mean = {mean:.4} d⁻²");
    let maps_to_draw: [Map; 4] = [
        (
            "fields_density.png",
            "number density against its mean".into(),
            &density_label,
            excess,
            Some(spread.max(0.01)),
        ),
        (
            "fields_temperature.png",
            "temperature".into(),
            "T (e0)",
            field(|c| c.temperature),
            None,
        ),
        (
            "fields_ux.png",
            "flow velocity x".into(),
            "u_x (√(e0/m))",
            field(|c| c.ux),
            Some(0.0),
        ),
        (
            "fields_uy.png",
            "flow velocity y".into(),
            "u_y (√(e0/m))",
            field(|c| c.uy),
            Some(0.0),
        ),
    ];
    // A diverging map (Some(half-width), 0: from the values) is symmetric
    // about zero.
    for (file, what, label, values, diverging) in &maps_to_draw {
        let (lo, hi) = robust_range(values);
        let range = match diverging {
            Some(m) if *m > 0.0 => (-m, *m),
            Some(_) => {
                let m = lo.abs().max(hi.abs());
                (-m, m)
            }
            None => (lo, hi),
        };
        let title = format!("{what}, {nx} × {ny} cells, {samples} samples");
        figure::heat_map(
            &dir.join(file),
            &HeatMap {
                title: &title,
                label,
                values,
                grid: [nx, ny],
                size: maps.size(),
                range,
                stops: if diverging.is_some() {
                    &figure::RED_BLUE
                } else {
                    &figure::VIRIDIS
                },
                circles: &circles,
            },
        )?;
    }
    Ok(())
}

/// A heat map to draw: file, title, colour-bar label, cell values, and
/// `Some(half-width)` for a diverging map symmetric about 0 (0: from the
/// values), `None` for viridis over the values' range.
type Map<'a> = (&'a str, String, &'a str, Vec<f64>, Option<f64>);

/// The median of |x − median(x)| over the finite values (0 if none).
fn median_absolute_deviation(values: &[f64]) -> f64 {
    let median = |mut v: Vec<f64>| -> f64 {
        if v.is_empty() {
            return 0.0;
        }
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let finite: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    let m = median(finite.clone());
    median(finite.iter().map(|x| (x - m).abs()).collect())
}

/// The 0.5% and 99.5% quantiles of the finite values (the colour range: a
/// few extreme cells, as at the edge of an intruder, do not wash out the
/// rest).
fn robust_range(values: &[f64]) -> (f64, f64) {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return (0.0, 1.0);
    }
    v.sort_by(f64::total_cmp);
    let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
    (at(0.005), at(0.995))
}

/// The theory of the scene's homogeneous state, in reported units (e0 with
/// Γ = 1 for a driven scene; the measured T for the elastic gas), if it has
/// one: a driven inelastic gas, or the elastic gas without a bath.
pub fn theory_for(scene: &Scene, measured_temperature: f64) -> Option<Hydrodynamics> {
    let state = match scene.bath {
        Some(_) if scene.restitution < 1.0 => {
            HomogeneousState::driven(scene.density, scene.restitution, 1.0)
        }
        None if scene.restitution == 1.0 && measured_temperature > 0.0 => {
            HomogeneousState::equilibrium(scene.density, measured_temperature)
        }
        _ => return None,
    };
    (scene.density < crate::theory::eos::CLOSE_PACKING_DENSITY).then(|| Hydrodynamics::new(state))
}

fn values(s: &StructureFactors) -> [f64; 5] {
    [s.nn, s.n_temp, s.temp_temp, s.long, s.trans]
}

/// Largest k (d⁻¹) of the k² S(k)/S⁰ figure.
const KMAX_K2: f64 = 1.0;

/// Column names of `structure.csv` by quantity (with their units).
const COLUMNS: [&str; 5] = [
    "S_nn_per_d2",
    "S_nT_e0",
    "S_TT_e0sq_d2",
    "S_ll_e0_d2_per_m",
    "S_tt_e0_d2_per_m",
];

/// `structure.csv` and its figures.
pub fn write_structure(
    dir: &Path,
    scene: &Scene,
    sampler: &StructureSampler,
    measured_temperature: f64,
) -> Result<()> {
    let shells = sampler.results();
    let theory = theory_for(scene, measured_temperature);
    let path = dir.join("structure.csv");
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header = vec!["k_per_d".to_string(), "modes".into(), "samples".into()];
    for c in COLUMNS {
        let (name, unit) = c.split_at(4);
        header.push(c.to_string());
        header.push(format!("{name}_stderr{unit}"));
    }
    header.push("stderr_reliable".into());
    if theory.is_some() {
        for c in COLUMNS {
            let (name, unit) = c.split_at(4);
            header.push(format!("{name}_theory{unit}"));
        }
    }
    w.write_record(&header).map_err(|e| csv_err(&path, e))?;
    for s in &shells {
        let mut row = vec![
            s.k.to_string(),
            s.modes.to_string(),
            sampler.samples().to_string(),
        ];
        for v in &s.values {
            row.push(v.mean.to_string());
            row.push(v.stderr.to_string());
        }
        row.push(s.values.iter().all(|v| v.plateau).to_string());
        if let Some(h) = &theory {
            match h.structure(s.k) {
                Some(t) => row.extend(values(&t).iter().map(|v| v.to_string())),
                None => row.extend(std::iter::repeat_n("NaN".to_string(), 5)),
            }
        }
        w.write_record(&row).map_err(|e| csv_err(&path, e))?;
    }
    write_atomic(&path, &csv_bytes(&path, w)?)?;
    if sampler.samples() >= 2 && !shells.is_empty() {
        structure_figure(dir, scene, &shells, theory.as_ref(), sampler.samples())?;
    }
    Ok(())
}

fn structure_figure(
    dir: &Path,
    scene: &Scene,
    shells: &[StructureShell],
    theory: Option<&Hydrodynamics>,
    samples: u64,
) -> Result<()> {
    let kmin = shells.first().map_or(0.1, |s| s.k);
    let kmax = shells.last().map_or(1.0, |s| s.k);
    let grid: Vec<f64> = (0..=120)
        .map(|i| kmin / 1.1 * ((kmax * 1.1) / (kmin / 1.1)).powf(i as f64 / 120.0))
        .collect();
    let curves: Option<Vec<(f64, [f64; 5])>> = theory.map(|h| {
        grid.iter()
            .filter_map(|&k| h.structure(k).map(|s| (k, values(&s))))
            .collect()
    });
    // S_nT is negative in the driven theory (S⁰_nT = −(a/b) S⁰_nn): its
    // opposite is drawn; for the elastic gas (0 in theory), its magnitude.
    let flip = curves
        .as_ref()
        .and_then(|c| c.first())
        .is_some_and(|(_, v)| v[1] < 0.0);
    let names = [
        "S_nn (d⁻²)",
        if flip { "−S_nT (e0)" } else { "|S_nT| (e0)" },
        "S_TT (e0² d²)",
        "S_ll (e0 d²/m)",
        "S_tt (e0 d²/m)",
    ];
    let sign = |q: usize, v: f64| {
        if q != 1 {
            v
        } else if flip {
            -v
        } else {
            v.abs()
        }
    };
    let mut series = Vec::new();
    for q in 0..5 {
        let points: Vec<(f64, f64)> = shells
            .iter()
            .map(|s| (s.k, sign(q, s.values[q].mean)))
            .collect();
        let err: Vec<f64> = shells.iter().map(|s| s.values[q].stderr).collect();
        series.push(
            Series::new(format!("{} measured", names[q]), points)
                .with_errors(err)
                .markers()
                .colour(q),
        );
        if let Some(c) = &curves {
            let pts: Vec<(f64, f64)> = c.iter().map(|(k, v)| (*k, sign(q, v[q]))).collect();
            if pts.iter().any(|p| p.1 > 0.0) {
                series.push(Series::new("", pts).plain().colour(q));
            }
        }
    }
    if let Some(h) = theory {
        let what = if h.state.is_driven() {
            "lines: casimir theory structure"
        } else {
            "lines: theory, elastic limit"
        };
        series.push(Series::new(what, Vec::new()).plain().colour(8));
    }
    let title = format!(
        "S_AB(k): L = {} × {} d, n = {:.4} d⁻², α = {}, {samples} samples",
        scene.lx, scene.ly, scene.density, scene.restitution
    );
    figure::Plot::new(&title, "k (d⁻¹)", "S_AB(k) (units in the legend)")
        .log(true, true)
        .legend(figure::Legend::LowerLeft)
        .draw(&dir.join("structure.svg"), &series)?;
    let Some(h) = theory.filter(|h| h.state.is_driven()) else {
        return Ok(());
    };
    // k² S(k)/S⁰ at small k (up to 1 d⁻¹, where the k⁻² parts dominate
    // the smallest shells): 1 as k → 0 in the theory, whose curve rises
    // above it as the local, k-independent part k² S(∞) takes over.
    let s0 = h.prefactors();
    let small = KMAX_K2.min(kmax);
    let mut k2 = Vec::new();
    for (q, name, pre, unit) in [
        (4usize, "k² S_tt/S⁰_tt", s0.trans, "e0/m"),
        (0usize, "k² S_nn/S⁰_nn", s0.nn, "d⁻⁴"),
    ] {
        let near: Vec<&StructureShell> = shells.iter().filter(|s| s.k <= small).collect();
        let points: Vec<(f64, f64)> = near
            .iter()
            .map(|s| (s.k, s.k * s.k * s.values[q].mean / pre))
            .collect();
        let err: Vec<f64> = near
            .iter()
            .map(|s| s.k * s.k * s.values[q].stderr / pre)
            .collect();
        let colour = if q == 4 { 0 } else { 1 };
        k2.push(
            Series::new(format!("{name} measured (S⁰ = {pre:.4} {unit})"), points)
                .with_errors(err)
                .markers()
                .colour(colour),
        );
        if let Some(c) = &curves {
            k2.push(
                Series::new(
                    format!("{name} theory"),
                    c.iter()
                        .filter(|(k, _)| *k <= small * 1.1)
                        .map(|(k, v)| (*k, k * k * v[q] / pre))
                        .collect(),
                )
                .plain()
                .colour(colour),
            );
        }
    }
    k2.push(
        Series::new(
            "1: the k⁻² law",
            vec![(kmin / 1.1, 1.0), (small * 1.1, 1.0)],
        )
        .dashed()
        .colour(8),
    );
    figure::Plot::new(
        &format!(
            "k² S(k) over the theory's S⁰: L = {} d, n = {:.4} d⁻², α = {}",
            scene.lx, scene.density, scene.restitution
        ),
        "k (d⁻¹)",
        "k² S(k) / S⁰",
    )
    .log(true, true)
    .legend(figure::Legend::UpperLeft)
    .draw(&dir.join("structure_k2.svg"), &k2)
}
