//! A scan's folder: the point list `scan.json`, a folder per point, and
//! what each holds against the point's scene.

use super::file::value_json;
use super::{Point, SCAN_VERSION, Scan, Shard};
use crate::error::{Error, InputError, Result};
use crate::simulation::{CHECKPOINT_FILE, Checkpoint, DONE_FILE};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// File name of the point list a scan writes into its folder.
pub const MANIFEST_FILE: &str = "scan.json";

/// The point list a scan writes as `scan.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Format version.
    pub version: u32,
    /// The scan's name.
    pub name: String,
    /// The varied keys, in order.
    pub varied: Vec<String>,
    /// The points in scan order.
    pub points: Vec<ManifestPoint>,
}

/// One point of [`Manifest`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ManifestPoint {
    /// Position in the scan.
    pub index: usize,
    /// Folder under `points/`.
    pub name: String,
    /// The varied keys' values (key → value).
    pub values: serde_json::Map<String, serde_json::Value>,
}

impl Scan {
    /// The point list.
    pub fn manifest(&self) -> Manifest {
        Manifest {
            version: SCAN_VERSION,
            name: self.name.clone(),
            varied: self.varied.clone(),
            points: self
                .points
                .iter()
                .map(|p| ManifestPoint {
                    index: p.index,
                    name: p.name.clone(),
                    values: p
                        .values
                        .iter()
                        .map(|(k, v)| (k.clone(), value_json(v)))
                        .collect(),
                })
                .collect(),
        }
    }
}

/// Reads `DIR/scan.json` (bad input naming the folder if it is not a scan's).
pub fn read_manifest(dir: &Path) -> Result<Manifest> {
    let path = dir.join(MANIFEST_FILE);
    let text = std::fs::read_to_string(&path).map_err(|e| {
        Error::input(
            dir.display().to_string(),
            format!("not a scan folder ({MANIFEST_FILE}: {e})"),
        )
    })?;
    serde_json::from_str(&text).map_err(|e| {
        Error::input(
            path.display().to_string(),
            format!("not a scan point list: {e}"),
        )
    })
}

/// The folder of a point.
pub fn point_dir(dir: &Path, name: &str) -> PathBuf {
    dir.join("points").join(name)
}

/// What a point's folder holds against the point's scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PointState {
    /// Finished with this scene: skipped.
    Done,
    /// Finished with a shorter run.duration: extended.
    Extend,
    /// Stopped or killed: resumed from its checkpoint.
    Resume,
    /// Not started (or killed before its first checkpoint).
    Fresh,
}

impl PointState {
    /// A word for the progress lines.
    pub fn word(self) -> &'static str {
        match self {
            PointState::Done => "done",
            PointState::Extend => "extending",
            PointState::Resume => "resuming",
            PointState::Fresh => "starting",
        }
    }
}

/// The state of `point` in `dir`: a finished folder whose scene is this
/// point's is done; a checkpoint must fit the scene (only run.duration may
/// differ, and not below what was measured), else bad input naming the
/// key and the point.
pub fn point_state(dir: &Path, point: &Point) -> Result<PointState> {
    let folder = point_dir(dir, &point.name);
    let text = point.scene.to_toml();
    let done = folder.join(DONE_FILE).is_file();
    if done && std::fs::read_to_string(folder.join("scene.toml")).is_ok_and(|t| t == text) {
        return Ok(PointState::Done);
    }
    match Checkpoint::read(&folder.join(CHECKPOINT_FILE))? {
        Some(c) => {
            c.check_resumes(&point.scene).map_err(|e| match e {
                Error::Input(InputError { key, message }) => Error::input(
                    key,
                    format!(
                        "{message} (scan point {} in {})",
                        point.index,
                        folder.display()
                    ),
                ),
                other => other,
            })?;
            Ok(if done {
                PointState::Extend
            } else {
                PointState::Resume
            })
        }
        None => Ok(PointState::Fresh),
    }
}

/// Checks that `dir` can hold `scan` (no other scan's point list) and every
/// point of `shard` its folder; returns each owned point's state. Writes
/// nothing.
pub fn prepare(scan: &Scan, dir: &Path, shard: Shard) -> Result<Vec<(usize, PointState)>> {
    if dir.join(MANIFEST_FILE).exists() {
        let old = read_manifest(dir)?;
        let new = scan.manifest();
        if old.points != new.points || old.varied != new.varied {
            return Err(Error::input(
                "--out",
                format!(
                    "{} holds another scan ({}, {} points): use another folder",
                    dir.display(),
                    old.name,
                    old.points.len()
                ),
            ));
        }
    } else if dir.exists() && !holds_only_scan_leftovers(dir) {
        return Err(Error::input(
            "--out",
            format!(
                "{} exists and is not a scan folder: use a new or empty folder",
                dir.display()
            ),
        ));
    }
    scan.points
        .iter()
        .filter(|p| shard.owns(p.index))
        .map(|p| Ok((p.index, point_state(dir, p)?)))
        .collect()
}

/// Whether `dir` is empty but for what a scan starting in it at the same
/// moment (another shard) may have written already: `points/` and
/// temporary files.
fn holds_only_scan_leftovers(dir: &Path) -> bool {
    std::fs::read_dir(dir).is_ok_and(|d| {
        d.flatten().all(|e| {
            let n = e.file_name().to_string_lossy().into_owned();
            n == "points" || n.starts_with('.')
        })
    })
}
