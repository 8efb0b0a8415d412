//! Drives an engine through a scene: equilibration, then measurement in
//! force windows, feeding the [`Recorder`]. Interval boundaries depend only
//! on the scene, never on wall-clock time, so a seed gives the same run
//! whatever the progress display or the machine. A stop request (Ctrl-C)
//! is honoured at the next boundary and the run returns what it measured.
//!
//! Checkpoints. The run is cut into segments: the force windows (then the
//! remainder of the run, if the duration is not a whole number of windows),
//! or, without windows, the whole measurement; equilibration is one more
//! segment before them. The end of every segment, and every
//! [`CANDIDATE_CHUNKS`]-th interval inside a segment, is a checkpoint
//! candidate, except inside and at the end of the remainder of a windowed
//! run (so that a run extended by `run.duration` continues the window
//! schedule of the longer run exactly). At every candidate the engine's
//! state is taken ([`Engine::snapshot`]), whether or not it is saved: the
//! event engine's snapshot resynchronises its grains, which changes the
//! rounding of the continuing trajectory, so every run of a scene takes the
//! same snapshots at the same simulated times and a run resumed from any of
//! them is bit for bit the uninterrupted one. Wall-clock time only decides
//! which candidates are written to disk ([`Persistence::checkpoint_every`]);
//! at a stop the latest candidate kept in memory (at most a second of wall
//! time older than the latest) is written, and at the end the last one.

mod checkpoint;
mod folder;
mod run;
mod saver;

pub use checkpoint::{CHECKPOINT_FILE, Checkpoint, Cursor, PROGRAM_VERSION};
pub use folder::{DONE_FILE, run_in_folder};
pub use run::{run, run_with};
pub use saver::{CHECKPOINT_EVERY, Persistence};

use crate::output::Progress;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

/// Intervals (of at most [`crate::scene::schedule::INTERVAL_T0`]) between
/// two checkpoint candidates inside a long segment: a run without windows,
/// or with windows longer than 64 t0, or a long equilibration, is
/// checkpointed at least every 64 t0 of simulated time. Each candidate
/// costs one engine snapshot (the event engine re-sorts its grains and
/// predicts every event again, about 0.1% of what 64 t0 of the paper
/// scenes cost).
pub const CANDIDATE_CHUNKS: u64 = 64;

/// How to run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Where to report progress (a display of this run's, or one shared by
    /// the runs of a scan); `None` shows nothing.
    pub progress: Option<Progress>,
    /// Threads the engine may use for its replicas (`None`: every core,
    /// [`crate::parallel::default_threads`]); results do not depend on it.
    pub threads: Option<usize>,
    /// Set to true to stop at the next interval boundary.
    pub stop: Option<Arc<AtomicBool>>,
}
