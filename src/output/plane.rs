//! `plane_stress.csv`: P_xx through the midline x = L/2 and the edge x = 0
//! by height, kinetic, collisional and both (`observe.plane_stress`,
//! `observe::plane`); `plane_force.csv`: F12 as the planes carry it,
//! ∫ [P_xx(L/2) − P_xx(0)] dy, by part; and a figure of the profiles.

use std::path::Path;

use super::figure::{Plot, Series};
use super::{csv_bytes, csv_err, write_atomic};
use crate::error::Result;
use crate::observe::SeriesStats;
use crate::observe::plane::{PlaneBin, PlaneForce};

/// The files a run with a plane stress writes.
pub const PLANE_OUTPUTS: [&str; 4] = [
    "plane_stress.csv",
    "plane_force.csv",
    "plane_stress.svg",
    "plane_stress.png",
];

/// Writes the profile and the figure into `dir`, and the force where the
/// planes' difference is F12 (`observe::plane::splits_pair`; nothing
/// without plane bins).
pub fn write_plane_stress(
    dir: &Path,
    profile: &[PlaneBin],
    force: Option<&PlaneForce>,
    splits_pair: bool,
) -> Result<()> {
    let Some(force) = force else {
        return Ok(());
    };
    let path = dir.join(PLANE_OUTPUTS[0]);
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header = vec!["plane", "bin", "y_from_d", "y_to_d"];
    for part in ["kinetic", "collisional", "total"] {
        header.extend(match part {
            "kinetic" => ["kinetic_e0_per_d2", "kinetic_stderr_e0_per_d2"],
            "collisional" => ["collisional_e0_per_d2", "collisional_stderr_e0_per_d2"],
            _ => ["total_e0_per_d2", "total_stderr_e0_per_d2"],
        });
    }
    header.extend(["stderr_reliable", "windows"]);
    w.write_record(&header).map_err(|e| csv_err(&path, e))?;
    for b in profile {
        let mut row = vec![
            b.plane.to_string(),
            b.bin.to_string(),
            b.y_from.to_string(),
            b.y_to.to_string(),
        ];
        for s in [b.kinetic, b.collisional, b.total] {
            row.extend([s.mean.to_string(), s.stderr.to_string()]);
        }
        row.extend([b.total.plateau.to_string(), b.total.count.to_string()]);
        w.write_record(&row).map_err(|e| csv_err(&path, e))?;
    }
    write_atomic(&path, &csv_bytes(&path, w)?)?;
    if !splits_pair {
        return write_plane_figure(dir, profile);
    }

    let path = dir.join(PLANE_OUTPUTS[1]);
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "part",
        "force_e0_per_d",
        "force_stderr_e0_per_d",
        "stderr_reliable",
        "windows",
    ])
    .map_err(|e| csv_err(&path, e))?;
    let rows: [(&str, SeriesStats); 3] = [
        ("kinetic", force.kinetic),
        ("collisional", force.collisional),
        ("total", force.total),
    ];
    for (part, s) in rows {
        w.write_record([
            part.to_string(),
            s.mean.to_string(),
            s.stderr.to_string(),
            s.plateau.to_string(),
            s.count.to_string(),
        ])
        .map_err(|e| csv_err(&path, e))?;
    }
    write_atomic(&path, &csv_bytes(&path, w)?)?;
    write_plane_figure(dir, profile)
}

/// `plane_stress.svg` (+ `.png`): the midline's kinetic, collisional and
/// total P_xx and the edge's total against the height, with block-averaged
/// error bars.
fn write_plane_figure(dir: &Path, profile: &[PlaneBin]) -> Result<()> {
    if profile.iter().all(|b| b.total.count == 0) {
        return Ok(());
    }
    let curve = |plane: &str, label: &str, pick: fn(&PlaneBin) -> SeriesStats, colour: usize| {
        let bins: Vec<&PlaneBin> = profile.iter().filter(|b| b.plane == plane).collect();
        Series::new(
            label.to_string(),
            bins.iter()
                .map(|b| (0.5 * (b.y_from + b.y_to), pick(b).mean))
                .collect(),
        )
        .with_errors(bins.iter().map(|b| pick(b).stderr).collect())
        .colour(colour)
    };
    let series = [
        curve("midline", "midline, total", |b| b.total, 0),
        curve("midline", "midline, kinetic", |b| b.kinetic, 1),
        curve("midline", "midline, collisional", |b| b.collisional, 2),
        curve("edge", "edge, total", |b| b.total, 3),
    ];
    Plot::new("Normal stress through the planes", "y (d)", "P_xx (e0/d²)")
        .draw(&dir.join(PLANE_OUTPUTS[2]), &series)
}
