//! `wall_profile.csv`: the intruders' wall stress by contact angle
//! (`observe.wall_profile`, `observe::wall`), one row per intruder and bin;
//! and, with two intruders or more, `wall_halves.csv`: each intruder's push
//! away from its nearest neighbour from the half of its wall facing it, the
//! far half, and both.

use std::path::Path;

use super::figure::{Plot, Series};
use super::{csv_bytes, csv_err, write_atomic};
use crate::error::Result;
use crate::observe::SeriesStats;
use crate::observe::wall::{WallBin, WallHalves};

/// The files a run with a wall profile writes.
pub const WALL_OUTPUTS: [&str; 4] = [
    "wall_profile.csv",
    "wall_halves.csv",
    "wall_profile.svg",
    "wall_profile.png",
];

/// `wall_profile.svg` (+ `.png`): each intruder's stress against the angle
/// from the direction of its nearest neighbour (ψ = 0 faces the gap; from
/// +x with one intruder), with block-averaged error bars.
pub fn write_wall_figure(dir: &Path, profile: &[WallBin], halves: &[WallHalves]) -> Result<()> {
    let intruders = profile.iter().map(|b| b.intruder + 1).max().unwrap_or(0);
    if intruders == 0 || profile.iter().all(|b| b.stress.count == 0) {
        return Ok(());
    }
    let series: Vec<Series> = (0..intruders)
        .map(|k| {
            let toward = halves.get(k).map_or(0.0, |h| h.toward);
            let mut pts: Vec<(f64, f64, f64)> = profile
                .iter()
                .filter(|b| b.intruder == k)
                .map(|b| {
                    let psi = (0.5 * (b.theta_from + b.theta_to) - toward + 180.0)
                        .rem_euclid(360.0)
                        - 180.0;
                    (psi, b.stress.mean, b.stress.stderr)
                })
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            Series::new(
                format!("intruder {k}"),
                pts.iter().map(|p| (p.0, p.1)).collect(),
            )
            .with_errors(pts.iter().map(|p| p.2).collect())
            .colour(k)
        })
        .collect();
    let x_label = if halves.is_empty() {
        "θ from +x (degrees)"
    } else {
        "ψ: angle from the direction of the nearest intruder (degrees)"
    };
    Plot::new("Wall stress by contact angle", x_label, "σ (e0/d²)")
        .draw(&dir.join(WALL_OUTPUTS[2]), &series)
}

/// Writes the profile into `dir` (nothing when it is empty).
pub fn write_wall_profile(dir: &Path, profile: &[WallBin]) -> Result<()> {
    if profile.is_empty() {
        return Ok(());
    }
    let path = dir.join(WALL_OUTPUTS[0]);
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "intruder",
        "bin",
        "theta_from_deg",
        "theta_to_deg",
        "stress_e0_per_d2",
        "stress_stderr_e0_per_d2",
        "stderr_reliable",
        "windows",
    ])
    .map_err(|e| csv_err(&path, e))?;
    for b in profile {
        w.write_record([
            b.intruder.to_string(),
            b.bin.to_string(),
            b.theta_from.to_string(),
            b.theta_to.to_string(),
            b.stress.mean.to_string(),
            b.stress.stderr.to_string(),
            b.stress.plateau.to_string(),
            b.stress.count.to_string(),
        ])
        .map_err(|e| csv_err(&path, e))?;
    }
    write_atomic(&path, &csv_bytes(&path, w)?)
}

/// Writes the halves into `dir` (nothing when there are none).
pub fn write_wall_halves(dir: &Path, halves: &[WallHalves]) -> Result<()> {
    if halves.is_empty() {
        return Ok(());
    }
    let path = dir.join(WALL_OUTPUTS[1]);
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "intruder",
        "toward_deg",
        "half",
        "push_e0_per_d",
        "push_stderr_e0_per_d",
        "stderr_reliable",
        "windows",
    ])
    .map_err(|e| csv_err(&path, e))?;
    for h in halves {
        let rows: [(&str, SeriesStats); 3] = [("near", h.near), ("far", h.far), ("both", h.total)];
        for (half, s) in rows {
            w.write_record([
                h.intruder.to_string(),
                h.toward.to_string(),
                half.to_string(),
                s.mean.to_string(),
                s.stderr.to_string(),
                s.plateau.to_string(),
                s.count.to_string(),
            ])
            .map_err(|e| csv_err(&path, e))?;
        }
    }
    write_atomic(&path, &csv_bytes(&path, w)?)
}
