//! What a run writes to its folder, estimated from the scene before it
//! starts, against the free space of the folder's file system: a run whose
//! outputs would not fit is bad input (exit status 2, the bytes needed and
//! free named) instead of a disk filled hours later.
//!
//! The estimate counts what grows with the scene: the snapshot file (a
//! frame per sampling period, [`crate::scene::SNAPSHOT_LINE_BYTES`] a
//! particle), force.csv (a row per window and replica), the checkpoint
//! twice (it is written beside the old one, then renamed: the grains'
//! state, the interval series and the window records with their wall
//! stress bins), the field, structure and wall-profile tables, and a few
//! MB of summary and figures.

use crate::error::{Error, Result};
use crate::scene::{SNAPSHOT_LINE_BYTES, Scene, schedule};
use std::path::Path;

/// Environment variable capping the bytes a run may write (for tests, and
/// for sharing a disk).
pub const MAX_DISK_VAR: &str = "CASIMIR_MAX_DISK";

/// Summary, scene, histogram and figures.
const FIXED_BYTES: f64 = 4.0e6;

/// Bytes of a force.csv row: about 22 characters for each of 7 columns and
/// 2 per intruder.
const fn csv_row(intruders: usize) -> f64 {
    22.0 * (7 + 2 * intruders) as f64
}

/// Bytes of one replica's state in a checkpoint (positions, velocities,
/// kick counters and times, stream ids).
const STATE_PER_GRAIN: f64 = 16.0 + 16.0 + 8.0 + 8.0 + 4.0;

/// Bytes of one interval's sums in the error series, per replica.
const INTERVAL_BYTES: f64 = 120.0;

/// The bytes a run of `scene` writes at most (see the module notes).
pub fn needed(scene: &Scene) -> f64 {
    let t0 = scene.units.time;
    let (duration, window) = (scene.duration / t0, scene.window.map(|w| w / t0));
    let replicas = scene.replicas as f64;
    let intervals = schedule::interval_count(duration, window, 1.0) as f64;
    let windows = schedule::window_count(duration, window) as f64;
    let particles = (scene.grains + scene.intruders.len()) as f64;
    let snapshots = scene.snapshots.map_or(0.0, |every| {
        let frames = (scene.duration / every).floor().min(intervals);
        frames * (particles * SNAPSHOT_LINE_BYTES + 400.0)
    });
    let rows = windows * replicas * csv_row(scene.intruders.len());
    // Each window record keeps its wall stress and plane stress bins (four
    // blocks of the plane's), and their tables a row of about 120
    // characters per bin.
    let binned = scene.observe.wall_profile.unwrap_or(0) as f64 * scene.intruders.len() as f64
        + 4.0 * scene.observe.plane_stress.unwrap_or(0) as f64;
    let checkpoint = replicas
        * (scene.grains as f64 * STATE_PER_GRAIN
            + intervals * INTERVAL_BYTES
            + windows * (64.0 + 16.0 * scene.intruders.len() as f64 + 8.0 * binned));
    let fields = scene
        .observe
        .grid
        .map_or(0.0, |[nx, ny]| (nx * ny) as f64 * 200.0);
    FIXED_BYTES + snapshots + rows + 2.0 * checkpoint + 2.0 * fields + 120.0 * binned
}

/// Free bytes of the file system holding `dir` (or its nearest existing
/// ancestor), capped by [`MAX_DISK_VAR`]; `None` where neither is known.
pub fn free(dir: &Path) -> Result<Option<f64>> {
    let cap = match std::env::var(MAX_DISK_VAR) {
        Ok(v) => Some(v.trim().parse::<u64>().map_err(|_| {
            Error::input(
                MAX_DISK_VAR,
                format!("must be a number of bytes (an integer >= 0), got `{v}`"),
            )
        })? as f64),
        Err(_) => None,
    };
    let existing = dir
        .ancestors()
        .find(|p| p.exists())
        .unwrap_or(Path::new("."));
    Ok(match (available(existing), cap) {
        (Some(a), Some(c)) => Some(a.min(c)),
        (a, c) => a.or(c),
    })
}

/// Refuses `scene` when its outputs would not fit into `dir`; a resumed
/// run counts only what it has still to write (`written`: the bytes of
/// the folder's files already there).
pub fn check(scene: &Scene, dir: &Path, written: f64) -> Result<()> {
    let need = (needed(scene) - written).max(0.0);
    match free(dir)? {
        Some(free) if need > free => Err(Error::input(
            "--out",
            format!(
                "the run would write about {:.3e} bytes into {}, more than the {:.3e} bytes free \
                 there{}: choose another folder, or write fewer snapshots (run.snapshots.every) \
                 or windows",
                need,
                dir.display(),
                free,
                if std::env::var(MAX_DISK_VAR).is_ok() {
                    format!(" (or allowed by {MAX_DISK_VAR})")
                } else {
                    String::new()
                }
            ),
        )),
        _ => Ok(()),
    }
}

/// Bytes free to an unprivileged user on the file system of `path`.
#[cfg(target_os = "linux")]
fn available(path: &Path) -> Option<f64> {
    use std::os::unix::ffi::OsStrExt;
    let c = std::ffi::CString::new(path.as_os_str().as_bytes()).ok()?;
    let mut s: libc::statvfs = unsafe { std::mem::zeroed() };
    // SAFETY: `c` is a valid NUL-terminated path and `s` a writable struct
    // of the type statvfs fills.
    let rc = unsafe { libc::statvfs(c.as_ptr(), &mut s) };
    (rc == 0).then_some(s.f_bavail as f64 * s.f_frsize as f64)
}

#[cfg(not(target_os = "linux"))]
fn available(_: &Path) -> Option<f64> {
    None
}
