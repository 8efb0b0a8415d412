//! `wall_profile.csv`: the intruders' wall stress by contact angle
//! (`observe.wall_profile`, `observe::wall`), one row per intruder and bin.

use std::path::Path;

use super::{csv_err, write_atomic};
use crate::error::{Error, Result};
use crate::observe::wall::WallBin;

/// The file a run with a wall profile writes.
pub const WALL_PROFILE_FILE: &str = "wall_profile.csv";

/// Writes the profile into `dir` (nothing when it is empty).
pub fn write_wall_profile(dir: &Path, profile: &[WallBin]) -> Result<()> {
    if profile.is_empty() {
        return Ok(());
    }
    let path = dir.join(WALL_PROFILE_FILE);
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
    let bytes = w
        .into_inner()
        .map_err(|e| Error::io(&path, std::io::Error::other(e.to_string())))?;
    write_atomic(&path, &bytes)
}
