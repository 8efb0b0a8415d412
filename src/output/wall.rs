//! `wall_profile.csv`: the intruders' wall stress by contact angle
//! (`observe.wall_profile`, `observe::wall`), one row per intruder and bin;
//! and, with two intruders or more, `wall_halves.csv`: each intruder's push
//! away from its nearest neighbour from the half of its wall facing it, the
//! far half, and both.

use std::path::Path;

use super::{csv_err, write_atomic};
use crate::error::{Error, Result};
use crate::observe::SeriesStats;
use crate::observe::wall::{WallBin, WallHalves};

/// The files a run with a wall profile writes.
pub const WALL_OUTPUTS: [&str; 2] = ["wall_profile.csv", "wall_halves.csv"];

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
    finish(&path, w)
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
    finish(&path, w)
}

fn finish(path: &Path, w: csv::Writer<Vec<u8>>) -> Result<()> {
    let bytes = w
        .into_inner()
        .map_err(|e| Error::io(path, std::io::Error::other(e.to_string())))?;
    write_atomic(path, &bytes)
}
