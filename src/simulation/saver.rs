//! Keeping a run's progress on disk while it goes: finished windows
//! appended to force.csv, snapshot frames to their file, and checkpoints,
//! written when a candidate comes (see the module notes of
//! [`crate::simulation`]) and enough wall-clock time has passed.

use super::checkpoint::{CHECKPOINT_FILE, Checkpoint, Cursor};
use crate::engine::Engine;
use crate::error::Result;
use crate::observe::Recorder;
use crate::observe::sampling::Samplers;
use crate::output::ForceCsv;
use crate::output::extxyz::{self, SnapshotFile};
use crate::scene::Scene;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// Least wall-clock time between two checkpoint writes by default.
pub const CHECKPOINT_EVERY: Duration = Duration::from_secs(120);

/// Where a run keeps its progress on disk while it goes: each finished
/// window appended to `dir/force.csv` (and flushed), and checkpoints in
/// `dir/checkpoint.bin`. (Kept apart from [`super::RunOptions`], which
/// callers build field by field.)
#[derive(Debug, Clone)]
pub struct Persistence {
    /// The run's output folder (must exist).
    pub dir: PathBuf,
    /// Least wall-clock time between two checkpoint writes; zero writes
    /// every candidate (for tests).
    pub checkpoint_every: Duration,
}

/// Least wall-clock time between two copies of the run's state kept in
/// memory for a stop (a copy of a long run's interval series is up to
/// 16 MB, so not at every window of a fast scene); the copy a stop writes
/// is at most this much older than the latest candidate.
const KEEP_EVERY: Duration = Duration::from_secs(1);

/// Keeps a run's progress on disk: appends finished windows to force.csv
/// and writes checkpoints (every candidate is snapshotted, see the module
/// notes; without persistence nothing else happens).
pub(super) struct Saver<'a> {
    scene_text: String,
    persist: Option<&'a Persistence>,
    csv: Option<ForceCsv>,
    /// The snapshot file, where the run writes snapshots and has a folder.
    pub(super) snapshots: Option<SnapshotFile>,
    /// A recent candidate not yet written.
    pending: Option<Checkpoint>,
    last_write: Instant,
    last_kept: Option<Instant>,
    prior_wall: f64,
    start: Instant,
    pub(super) written: u64,
    /// Where the run was resumed before, saved with each checkpoint.
    pub(super) resumed_at: Vec<f64>,
}

impl<'a> Saver<'a> {
    pub(super) fn new(
        scene: &'a Scene,
        persist: Option<&'a Persistence>,
        recorder: &Recorder,
        samplers: &Samplers,
        prior_wall: f64,
        start: Instant,
    ) -> Result<Self> {
        let csv = persist
            .map(|p| ForceCsv::create(&p.dir.join("force.csv"), scene, recorder))
            .transpose()?;
        // Frames after the checkpoint a run resumes from are cut off: they
        // are written again.
        let snapshots = match (persist, scene.snapshots) {
            (Some(p), Some(_)) => Some(SnapshotFile::open(
                &p.dir.join(extxyz::SNAPSHOT_FILE),
                samplers.snapshot_bytes,
            )?),
            _ => None,
        };
        Ok(Saver {
            scene_text: if persist.is_some() {
                scene.to_toml()
            } else {
                String::new()
            },
            persist,
            csv,
            snapshots,
            pending: None,
            last_write: start,
            last_kept: None,
            prior_wall,
            start,
            written: 0,
            resumed_at: Vec::new(),
        })
    }

    /// A checkpoint candidate: the engine is snapshotted; the state is
    /// written if the last write is old enough, else kept in memory for a
    /// stop if the last copy is (or if `last`, the run's final candidate).
    pub(super) fn candidate(
        &mut self,
        engine: &mut dyn Engine,
        cur: &Cursor,
        recorder: &Recorder,
        samplers: &Samplers,
        last: bool,
    ) -> Result<()> {
        let snapshot = engine.snapshot();
        let Some(p) = self.persist else {
            return Ok(());
        };
        let due = self.last_write.elapsed() >= p.checkpoint_every;
        if !(due || last || self.last_kept.is_none_or(|k| k.elapsed() >= KEEP_EVERY)) {
            return Ok(());
        }
        self.pending = Some(Checkpoint {
            scene: self.scene_text.clone(),
            cursor: cur.clone(),
            recorder: recorder.state(),
            samplers: samplers.state(),
            snapshot,
            wall_seconds: self.prior_wall + self.start.elapsed().as_secs_f64(),
            resumed_at: self.resumed_at.clone(),
        });
        self.last_kept = Some(Instant::now());
        if due {
            self.write()?;
        }
        Ok(())
    }

    fn write(&mut self) -> Result<()> {
        if let (Some(p), Some(c)) = (self.persist, self.pending.take()) {
            c.write(&p.dir.join(CHECKPOINT_FILE))?;
            self.last_write = Instant::now();
            self.written += 1;
        }
        Ok(())
    }

    pub(super) fn append_windows(&mut self, recorder: &Recorder) -> Result<()> {
        match &mut self.csv {
            Some(csv) => csv.append(recorder),
            None => Ok(()),
        }
    }

    /// At a stop or at the end: the latest candidate goes to disk.
    pub(super) fn finish(&mut self) -> Result<()> {
        self.write()
    }
}
