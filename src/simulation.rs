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

use crate::engine::{self, Engine, EventCounts, Snapshot};
use crate::error::{Error, Result};
use crate::observe::sampling::{Due, Samplers, SamplersState};
use crate::observe::{Recorder, RecorderState, Tally};
use crate::output::extxyz::{self, SnapshotFile};
use crate::output::{self, ForceCsv, Progress, Summary};
use crate::parallel;
use crate::scene::{Scene, schedule};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Intervals (of at most [`schedule::INTERVAL_T0`]) between two checkpoint candidates
/// inside a long segment: a run without windows, or with windows longer
/// than 64 t0, or a long equilibration, is checkpointed at least every
/// 64 t0 of simulated time. Each candidate costs one engine snapshot (the
/// event engine re-sorts its grains and predicts every event again, which
/// is about what 64 t0 of the paper scenes spend in 0.1% of their time).
pub const CANDIDATE_CHUNKS: u64 = 64;

/// Least wall-clock time between two checkpoint writes by default.
pub const CHECKPOINT_EVERY: Duration = Duration::from_secs(120);

/// File name of a run's checkpoint inside its output folder.
pub const CHECKPOINT_FILE: &str = "checkpoint.bin";

/// File name of the marker a completed run leaves in its folder.
pub const DONE_FILE: &str = "done";

/// How to run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Where to report progress (a display of this run's, or one shared by
    /// the runs of a scan); `None` shows nothing.
    pub progress: Option<Progress>,
    /// Threads the engine may use for its replicas (`None`: every core,
    /// [`parallel::default_threads`]); results do not depend on it.
    pub threads: Option<usize>,
    /// Set to true to stop at the next interval boundary.
    pub stop: Option<Arc<AtomicBool>>,
}

/// Where a run keeps its progress on disk while it goes: each finished
/// window appended to `dir/force.csv` (and flushed), and checkpoints in
/// `dir/checkpoint.bin`. (Kept apart from [`RunOptions`], which callers
/// build field by field.)
#[derive(Debug, Clone)]
pub struct Persistence {
    /// The run's output folder (must exist).
    pub dir: PathBuf,
    /// Least wall-clock time between two checkpoint writes; zero writes
    /// every candidate (for tests).
    pub checkpoint_every: Duration,
}

/// What a run produced.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// The measured observables.
    pub recorder: Recorder,
    /// The configuration samplers (field maps, structure factors,
    /// snapshot counts) the scene asked for.
    pub samplers: Samplers,
    /// The engine's counters over the whole run, equilibration included.
    pub counts: EventCounts,
    /// Wall-clock seconds of the whole run (over every session of a
    /// resumed run).
    pub wall_seconds: f64,
    /// Whether the run reached its planned duration.
    pub complete: bool,
    /// Checkpoints written to disk by this session.
    pub checkpoints_written: u64,
    /// Simulated times since the run's start (t0, equilibration included)
    /// at which it was continued from a checkpoint, oldest first; empty
    /// for a run made in one go.
    pub resumed_at: Vec<f64>,
    /// What the engine did in this process (since the run started or was
    /// resumed).
    pub counts_this_process: EventCounts,
}

/// Where the run loop stands, saved with each checkpoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cursor {
    /// Engine time at the start of the run (internal units).
    pub begin: f64,
    /// Time reached (internal units).
    pub t: f64,
    /// Whether equilibration is over.
    pub measuring: bool,
    /// Equilibration intervals done.
    pub equilibration_chunks: u64,
    /// Index of the current measurement segment (window k, then the rest).
    pub segment: u64,
    /// Where the current segment started (internal units).
    pub segment_start: f64,
    /// Where the current segment was planned to end (internal units).
    pub segment_end: f64,
    /// Intervals the current segment is cut into; 0 before it starts.
    pub segment_chunks: u64,
    /// Intervals of the current segment done.
    pub chunk: u64,
    /// The current segment's tallies so far, one per replica.
    pub tallies: Vec<Tally>,
}

impl Cursor {
    fn start(begin: f64) -> Self {
        Cursor {
            begin,
            t: begin,
            measuring: false,
            equilibration_chunks: 0,
            segment: 0,
            segment_start: begin,
            segment_end: begin,
            segment_chunks: 0,
            chunk: 0,
            tallies: Vec::new(),
        }
    }
}

/// Everything needed to continue a run exactly: the scene it belongs to,
/// the loop's position, the recorder's sums and the engine's state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// The resolved scene (TOML) of the run that wrote it.
    pub scene: String,
    /// Where the loop stood.
    pub cursor: Cursor,
    /// What the recorder had accumulated.
    pub recorder: RecorderState,
    /// What the configuration samplers had accumulated.
    pub samplers: SamplersState,
    /// The engine's state.
    pub snapshot: Snapshot,
    /// Wall-clock seconds spent up to this point.
    pub wall_seconds: f64,
    /// Where the run was resumed before (see [`RunOutcome::resumed_at`]).
    pub resumed_at: Vec<f64>,
}

/// First bytes of a checkpoint file.
const CHECKPOINT_MAGIC: &[u8; 20] = b"casimir checkpoint\n\0";
/// Format version of the checkpoint file. Format 3 names the program
/// version that wrote it, and only that version reads it: the engines'
/// state and rounding may change between versions, so a resumed run would
/// no longer be the uninterrupted one.
const CHECKPOINT_VERSION: u32 = 3;
/// The program version written into checkpoints and required of them.
pub const PROGRAM_VERSION: &str = env!("CARGO_PKG_VERSION");

impl Checkpoint {
    /// Measured time reached (t0 of the scene).
    pub fn measured_t0(&self, scene: &Scene) -> f64 {
        let eq_end = self.cursor.begin + scene.equilibration;
        ((self.cursor.t - eq_end) / scene.units.time).max(0.0)
    }

    /// Writes the checkpoint to `path` atomically (a temporary file beside
    /// it, synced, then renamed over it).
    pub fn write(&self, path: &Path) -> Result<()> {
        let payload = binary::to_vec(self)
            .map_err(|e| Error::Runtime(format!("cannot encode a checkpoint: {e}")))?;
        let mut bytes = Vec::with_capacity(payload.len() + 64);
        bytes.extend_from_slice(CHECKPOINT_MAGIC);
        bytes.extend_from_slice(&CHECKPOINT_VERSION.to_le_bytes());
        bytes.extend_from_slice(&(PROGRAM_VERSION.len() as u32).to_le_bytes());
        bytes.extend_from_slice(PROGRAM_VERSION.as_bytes());
        bytes.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        bytes.extend_from_slice(&binary::fnv1a(&payload).to_le_bytes());
        bytes.extend_from_slice(&payload);
        output::write_atomic(path, &bytes)
    }

    /// Reads a checkpoint; `None` if there is no file. A file that is not a
    /// whole checkpoint of this format is bad input naming the file.
    pub fn read(path: &Path) -> Result<Option<Checkpoint>> {
        let bytes = match std::fs::read(path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(Error::io(path, e)),
        };
        let bad = |why: &str| Error::input(path.display().to_string(), why.to_string());
        let head = CHECKPOINT_MAGIC.len();
        if bytes.len() < head + 8 || &bytes[..head] != CHECKPOINT_MAGIC {
            return Err(bad("not a casimir checkpoint"));
        }
        let word = |at: usize, n: usize| {
            let mut b = [0u8; 8];
            b[..n].copy_from_slice(&bytes[at..at + n]);
            u64::from_le_bytes(b)
        };
        let version = word(head, 4) as u32;
        if version != CHECKPOINT_VERSION {
            return Err(bad(&format!(
                "checkpoint format {version} (an older casimir); this is casimir \
                 {PROGRAM_VERSION}, which reads format {CHECKPOINT_VERSION}: rerun the point \
                 with the version that wrote it, or start it again"
            )));
        }
        let vlen = word(head + 4, 4) as usize;
        let at = head + 8 + vlen;
        if bytes.len() < at + 16 {
            return Err(bad("checkpoint is truncated or damaged"));
        }
        let writer = String::from_utf8_lossy(&bytes[head + 8..at]);
        if writer != PROGRAM_VERSION {
            return Err(bad(&format!(
                "written by casimir {writer}; this is casimir {PROGRAM_VERSION}, which reads \
                 only its own checkpoints: resume with casimir {writer}, or start the run again"
            )));
        }
        let len = word(at, 8) as usize;
        let hash = word(at + 8, 8);
        let payload = &bytes[at + 16..];
        if payload.len() != len || binary::fnv1a(payload) != hash {
            return Err(bad("checkpoint is truncated or damaged"));
        }
        binary::from_slice(payload)
            .map(Some)
            .map_err(|e| bad(&format!("cannot decode the checkpoint: {e}")))
    }

    /// Checks that this checkpoint can continue `scene`: the same scene but
    /// for `run.duration`, which may grow (an extension) but not fall below
    /// the time already measured. The error names the first differing key.
    pub fn check_resumes(&self, scene: &Scene) -> Result<()> {
        let parse = |text: &str| -> toml::Table { text.parse().unwrap_or_default() };
        let (mut was, mut now) = (parse(&self.scene), parse(&scene.to_toml()));
        for t in [&mut was, &mut now] {
            if let Some(toml::Value::Table(run)) = t.get_mut("run") {
                run.remove("duration");
            }
        }
        if let Some((key, a, b)) = first_difference(&was, &now, "") {
            return Err(Error::input(
                key,
                format!(
                    "is {b} but the run being resumed has {a}; only run.duration may change \
                     (start a new run in another folder instead)"
                ),
            ));
        }
        let done = self.measured_t0(scene);
        let planned = scene.duration / scene.units.time;
        if planned < done * (1.0 - 1e-12) {
            return Err(Error::input(
                "run.duration",
                format!(
                    "must be at least the {done} t0 the run has already measured to resume it, \
                     got {planned}"
                ),
            ));
        }
        Ok(())
    }
}

/// The first key (dotted) where two tables differ, with both values.
fn first_difference(
    a: &toml::Table,
    b: &toml::Table,
    prefix: &str,
) -> Option<(String, String, String)> {
    let keys: std::collections::BTreeSet<&String> = a.keys().chain(b.keys()).collect();
    let show = |v: Option<&toml::Value>| v.map_or("nothing".to_string(), |v| v.to_string());
    for k in keys {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match (a.get(k), b.get(k)) {
            (Some(toml::Value::Table(x)), Some(toml::Value::Table(y))) => {
                if let Some(d) = first_difference(x, y, &key) {
                    return Some(d);
                }
            }
            (x, y) if x != y => return Some((key, show(x), show(y))),
            _ => {}
        }
    }
    None
}

/// Runs `scene` on `engine` from its current state.
pub fn run(scene: &Scene, engine: &mut dyn Engine, opts: &RunOptions) -> Result<RunOutcome> {
    run_with(scene, engine, opts, None, None)
}

/// Runs `scene` on `engine`, from its current state or from `resume` (a
/// checkpoint of this scene, which the engine is restored to), keeping
/// the progress on disk where `persist` says.
pub fn run_with(
    scene: &Scene,
    engine: &mut dyn Engine,
    opts: &RunOptions,
    persist: Option<&Persistence>,
    resume: Option<Checkpoint>,
) -> Result<RunOutcome> {
    let start = Instant::now();
    let nint = scene.intruders.len();
    let t0 = scene.units.time;
    let stopped = || {
        opts.stop
            .as_ref()
            .is_some_and(|s| s.load(Ordering::Relaxed))
    };
    let (mut recorder, mut samplers, mut cur, prior_wall, resumed_at) = match resume {
        Some(c) => {
            c.check_resumes(scene)?;
            let samplers = Samplers::restored(scene, c.samplers)?;
            engine.restore(&c.snapshot)?;
            let mut resumed_at = c.resumed_at;
            resumed_at.push((c.cursor.t - c.cursor.begin) / t0);
            (
                Recorder::restored(scene, c.recorder),
                samplers,
                c.cursor,
                c.wall_seconds,
                resumed_at,
            )
        }
        None => (
            Recorder::new(scene),
            Samplers::new(scene),
            Cursor::start(engine.time()),
            0.0,
            Vec::new(),
        ),
    };
    let counts_at_start = engine.counts();
    let begin = cur.begin;
    let mut bar = Meter::new(opts.progress.clone(), engine, (cur.t - begin) / t0);
    let mut saver = Saver::new(scene, persist, &recorder, &samplers, prior_wall, start)?;
    saver.resumed_at = resumed_at.clone();

    // Equilibration: advanced in chunks, measured by nobody.
    let eq_end = begin + scene.equilibration;
    if !cur.measuring && cur.t >= eq_end {
        cur.measuring = true;
    }
    while !cur.measuring && !stopped() {
        cur.t = (cur.t + schedule::INTERVAL_T0 * t0).min(eq_end);
        let mut scratch: Vec<Tally> = (0..engine.replicas())
            .map(|_| Tally::start(nint, 0.0))
            .collect();
        engine.advance(cur.t, &mut scratch)?;
        cur.equilibration_chunks += 1;
        bar.update(engine, (cur.t - begin) / t0);
        let over = cur.t >= eq_end;
        if over {
            cur.measuring = true;
        }
        if over || cur.equilibration_chunks % CANDIDATE_CHUNKS == 0 {
            saver.candidate(engine, &cur, &recorder, &samplers, false)?;
        }
    }

    // Measurement: windows of τ (or the whole run), each in chunks.
    let end = eq_end + scene.duration;
    let window = scene.window.unwrap_or(scene.duration);
    let windows = schedule::window_count(scene.duration, Some(window));
    while cur.measuring && !stopped() && cur.t < end {
        let k = cur.segment;
        let w_end = if k < windows {
            eq_end + (k + 1) as f64 * window
        } else {
            end
        };
        let is_window = scene.window.is_some() && k < windows;
        // The remainder of a windowed run is not checkpointed (see the
        // module notes).
        let candidates = scene.window.is_none() || is_window;
        let plan = |cur: &mut Cursor| {
            cur.segment_chunks = schedule::intervals_in(w_end - cur.t, t0);
            cur.segment_start = cur.t;
            cur.segment_end = w_end;
            cur.chunk = 0;
        };
        if cur.segment_chunks == 0 {
            cur.tallies = engine
                .kinetic_energy()
                .iter()
                .map(|&e| Tally::start(nint, e))
                .collect();
            plan(&mut cur);
        } else if cur.segment_end != w_end {
            // Resumed inside a segment that a new run.duration lengthens
            // (a run without windows): the rest of it is cut afresh.
            plan(&mut cur);
        }
        let (subs, w_start) = (cur.segment_chunks, cur.segment_start);
        while cur.chunk < subs {
            let s = cur.chunk + 1;
            let from = cur.t;
            cur.t = if s == subs {
                w_end
            } else {
                w_start + (w_end - w_start) * s as f64 / subs as f64
            };
            // Each interval is tallied on its own (for the errors of the run
            // averages) and added to its window.
            let mut chunk: Vec<Tally> = cur
                .tallies
                .iter()
                .map(|w| Tally::start(nint, w.kinetic_end))
                .collect();
            engine.advance(cur.t, &mut chunk)?;
            for (r, (w, c)) in cur.tallies.iter_mut().zip(&chunk).enumerate() {
                recorder.sample(r as u32, c);
                w.merge(c);
            }
            // The velocities are read once for whoever needs them: the
            // velocity shape at every interval end, the samplers when due.
            let mut due = samplers.due(from - eq_end, cur.t - eq_end);
            due.snapshot &= saver.snapshots.is_some();
            let sampling = samplers.active() && due.any();
            let velocities = if scene.observe.velocity_shape || sampling {
                engine.velocities()
            } else {
                Vec::new()
            };
            if scene.observe.velocity_shape {
                for (r, v) in velocities.iter().enumerate() {
                    recorder.sample_velocities(r as u32, v);
                }
            }
            if sampling {
                sample_configuration(
                    scene,
                    engine,
                    &velocities,
                    &mut samplers,
                    &mut saver,
                    &due,
                    cur.t - eq_end,
                )?;
            }
            cur.chunk = s;
            bar.update(engine, (cur.t - begin) / t0);
            if s < subs {
                if candidates && s % CANDIDATE_CHUNKS == 0 {
                    saver.candidate(engine, &cur, &recorder, &samplers, false)?;
                }
                if stopped() {
                    break;
                }
            }
        }
        let whole = cur.chunk >= subs;
        for (r, tally) in cur.tallies.iter().enumerate() {
            recorder.record(r as u32, tally, is_window && whole);
        }
        if !whole {
            break;
        }
        saver.append_windows(&recorder)?;
        cur.segment += 1;
        cur.segment_chunks = 0;
        cur.chunk = 0;
        cur.tallies.clear();
        if candidates {
            // The last candidate of the run is always kept for the end.
            let last = cur.t >= end || (scene.window.is_some() && cur.segment == windows);
            saver.candidate(engine, &cur, &recorder, &samplers, last)?;
        }
        if cur.segment > windows {
            break;
        }
    }
    let complete = cur.t >= end;
    saver.finish()?;
    Ok(RunOutcome {
        recorder,
        samplers,
        counts: engine.counts(),
        wall_seconds: prior_wall + start.elapsed().as_secs_f64(),
        complete,
        checkpoints_written: saver.written,
        resumed_at,
        counts_this_process: engine.counts().since(&counts_at_start),
    })
}

/// Reads the positions once and gives them, with the interval end's
/// `velocities`, to the samplers that are due (`time`: measured time,
/// internal units): a snapshot frame of replica 0 appended to the run's
/// file, the field maps, the structure factors.
fn sample_configuration(
    scene: &Scene,
    engine: &mut dyn Engine,
    velocities: &[Vec<crate::physics::Vec2>],
    samplers: &mut Samplers,
    saver: &mut Saver,
    due: &Due,
    time: f64,
) -> Result<()> {
    let positions = engine.positions();
    if due.snapshot {
        if let (Some(file), Some(p), Some(v)) =
            (&mut saver.snapshots, positions.first(), velocities.first())
        {
            let frame = extxyz::Frame::of(scene, time / scene.units.time, p, v);
            let text = frame.to_text(&[
                ("frame", samplers.snapshot_frames.to_string()),
                ("replica", "0".to_string()),
                ("engine", engine.name().to_string()),
            ]);
            samplers.snapshot_bytes = file.append(&text)?;
            samplers.snapshot_frames += 1;
        }
    }
    samplers.sample(due, &positions, velocities);
    Ok(())
}

/// Least wall-clock time between two copies of the run's state kept in
/// memory for a stop (a copy of a long run's interval series is up to
/// 16 MB, so not at every window of a fast scene); the copy a stop writes
/// is at most this much older than the latest candidate.
const KEEP_EVERY: Duration = Duration::from_secs(1);

/// Keeps a run's progress on disk: appends finished windows to force.csv
/// and writes checkpoints (every candidate is snapshotted, see the module
/// notes; without persistence nothing else happens).
struct Saver<'a> {
    scene_text: String,
    persist: Option<&'a Persistence>,
    csv: Option<ForceCsv>,
    /// The snapshot file, where the run writes snapshots and has a folder.
    snapshots: Option<SnapshotFile>,
    /// A recent candidate not yet written.
    pending: Option<Checkpoint>,
    last_write: Instant,
    last_kept: Option<Instant>,
    prior_wall: f64,
    start: Instant,
    written: u64,
    /// Where the run was resumed before, saved with each checkpoint.
    resumed_at: Vec<f64>,
}

impl<'a> Saver<'a> {
    fn new(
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
    fn candidate(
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

    fn append_windows(&mut self, recorder: &Recorder) -> Result<()> {
        match &mut self.csv {
            Some(csv) => csv.append(recorder),
            None => Ok(()),
        }
    }

    /// At a stop or at the end: the latest candidate goes to disk.
    fn finish(&mut self) -> Result<()> {
        self.write()
    }
}

/// Runs `scene` with its outputs in `dir`, kept up to date while it goes
/// (each window appended to `force.csv`, checkpoints in
/// [`CHECKPOINT_FILE`]), then writes every output and, if the run reached
/// its duration, the [`DONE_FILE`] marker. With `resume`, continues from the
/// folder's checkpoint where there is one (a run killed before its first
/// checkpoint starts again); otherwise starts afresh, removing an old
/// checkpoint. The engine is built, and a checkpoint checked against the
/// scene, before anything is written.
pub fn run_in_folder(
    scene: &Scene,
    dir: &Path,
    opts: &RunOptions,
    checkpoint_every: Duration,
    resume: bool,
) -> Result<(RunOutcome, Summary)> {
    let threads = opts.threads.unwrap_or_else(parallel::default_threads);
    let mut engine = engine::build(scene, threads)?;
    let ckpt_path = dir.join(CHECKPOINT_FILE);
    let checkpoint = if resume {
        Checkpoint::read(&ckpt_path)?
    } else {
        None
    };
    if let Some(c) = &checkpoint {
        c.check_resumes(scene)?;
    }
    // What a resumed run's folder holds already is not written again.
    let written: f64 = match (&checkpoint, std::fs::read_dir(dir)) {
        (Some(_), Ok(files)) => files
            .flatten()
            .filter_map(|f| f.metadata().ok())
            .map(|m| m.len() as f64)
            .sum(),
        _ => 0.0,
    };
    output::disk::check(scene, dir, written)?;
    output::io(dir, std::fs::create_dir_all(dir))?;
    // A fresh run leaves nothing of an older one that could be taken for
    // its own (a summary, a checkpoint); any run removes the done marker
    // until it is done.
    let mut stale: Vec<&str> = vec![DONE_FILE];
    if !resume {
        stale.extend([CHECKPOINT_FILE, "summary.json"]);
        stale.extend(output::SAMPLED_OUTPUTS);
    }
    for stale in stale {
        let p = dir.join(stale);
        match std::fs::remove_file(&p) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(Error::io(&p, e)),
            _ => {}
        }
    }
    output::write_atomic(&dir.join("scene.toml"), scene.to_toml().as_bytes())?;
    let persist = Persistence {
        dir: dir.to_path_buf(),
        checkpoint_every,
    };
    let outcome = run_with(scene, engine.as_mut(), opts, Some(&persist), checkpoint)?;
    let summary = Summary::new(scene, &outcome);
    output::write_run(dir, scene, &outcome, &summary)?;
    if outcome.complete {
        let text = format!(
            "complete: {} t0 measured, {} windows\n",
            summary.duration,
            summary.force.as_ref().map_or(0, |f| f.windows)
        );
        output::write_atomic(&dir.join(DONE_FILE), text.as_bytes())?;
    }
    Ok((outcome, summary))
}

/// What a run reports to its progress display: the simulated time and the
/// collisions added since its last report.
struct Meter {
    progress: Option<Progress>,
    t0: f64,
    collisions: u64,
}

impl Meter {
    /// A meter of a run that starts (or resumes) `done_t0` into its plan.
    fn new(progress: Option<Progress>, engine: &dyn Engine, done_t0: f64) -> Self {
        if let Some(p) = &progress {
            p.add(done_t0, 0);
        }
        Meter {
            progress,
            t0: done_t0,
            collisions: engine.counts().collisions,
        }
    }

    /// Reports the run at `t0` into its plan.
    fn update(&mut self, engine: &dyn Engine, t0: f64) {
        if let Some(p) = &self.progress {
            let c = engine.counts().collisions;
            p.add(t0 - self.t0, c - self.collisions);
            (self.t0, self.collisions) = (t0, c);
        }
    }
}

/// A compact binary serde format for checkpoints: every number as its
/// little-endian bytes (so NaN, ±∞ and every f64 come back bit for bit,
/// which JSON cannot do), sequences and strings with a u64 length, options
/// with a tag byte, struct fields in order, enum variants by index. Not
/// self-describing: it reads only what the same types wrote.
pub mod binary {
    use serde::de::{self, DeserializeSeed, IntoDeserializer, Visitor};
    use serde::{Deserialize, Serialize, ser};

    /// An encoding or decoding failure.
    #[derive(Debug, Clone, PartialEq, Eq)]
    pub struct Error(pub String);

    impl std::fmt::Display for Error {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str(&self.0)
        }
    }

    impl std::error::Error for Error {}

    impl ser::Error for Error {
        fn custom<T: std::fmt::Display>(msg: T) -> Self {
            Error(msg.to_string())
        }
    }

    impl de::Error for Error {
        fn custom<T: std::fmt::Display>(msg: T) -> Self {
            Error(msg.to_string())
        }
    }

    type R<T> = std::result::Result<T, Error>;

    /// 64-bit FNV-1a hash (to detect a damaged file).
    pub fn fnv1a(bytes: &[u8]) -> u64 {
        bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
            (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
        })
    }

    /// Encodes `value`.
    pub fn to_vec<T: Serialize + ?Sized>(value: &T) -> R<Vec<u8>> {
        let mut s = Ser { out: Vec::new() };
        value.serialize(&mut s)?;
        Ok(s.out)
    }

    /// Decodes a `T` that fills `bytes` exactly.
    pub fn from_slice<'a, T: Deserialize<'a>>(bytes: &'a [u8]) -> R<T> {
        let mut d = De { input: bytes };
        let v = T::deserialize(&mut d)?;
        if d.input.is_empty() {
            Ok(v)
        } else {
            Err(Error(format!("{} bytes left over", d.input.len())))
        }
    }

    struct Ser {
        out: Vec<u8>,
    }

    impl Ser {
        fn len(&mut self, n: usize) {
            self.out.extend_from_slice(&(n as u64).to_le_bytes());
        }
    }

    macro_rules! put {
        ($($f:ident $t:ty),*) => {$(
            fn $f(self, v: $t) -> R<()> {
                self.out.extend_from_slice(&v.to_le_bytes());
                Ok(())
            }
        )*};
    }

    impl ser::Serializer for &mut Ser {
        type Ok = ();
        type Error = Error;
        type SerializeSeq = Self;
        type SerializeTuple = Self;
        type SerializeTupleStruct = Self;
        type SerializeTupleVariant = Self;
        type SerializeMap = Self;
        type SerializeStruct = Self;
        type SerializeStructVariant = Self;

        put!(serialize_i8 i8, serialize_i16 i16, serialize_i32 i32, serialize_i64 i64,
             serialize_u8 u8, serialize_u16 u16, serialize_u32 u32, serialize_u64 u64,
             serialize_f32 f32, serialize_f64 f64);

        fn serialize_bool(self, v: bool) -> R<()> {
            self.out.push(v as u8);
            Ok(())
        }
        fn serialize_char(self, v: char) -> R<()> {
            self.serialize_u32(v as u32)
        }
        fn serialize_str(self, v: &str) -> R<()> {
            self.serialize_bytes(v.as_bytes())
        }
        fn serialize_bytes(self, v: &[u8]) -> R<()> {
            self.len(v.len());
            self.out.extend_from_slice(v);
            Ok(())
        }
        fn serialize_none(self) -> R<()> {
            self.out.push(0);
            Ok(())
        }
        fn serialize_some<T: Serialize + ?Sized>(self, v: &T) -> R<()> {
            self.out.push(1);
            v.serialize(self)
        }
        fn serialize_unit(self) -> R<()> {
            Ok(())
        }
        fn serialize_unit_struct(self, _: &'static str) -> R<()> {
            Ok(())
        }
        fn serialize_unit_variant(self, _: &'static str, i: u32, _: &'static str) -> R<()> {
            self.serialize_u32(i)
        }
        fn serialize_newtype_struct<T: Serialize + ?Sized>(self, _: &'static str, v: &T) -> R<()> {
            v.serialize(self)
        }
        fn serialize_newtype_variant<T: Serialize + ?Sized>(
            self,
            _: &'static str,
            i: u32,
            _: &'static str,
            v: &T,
        ) -> R<()> {
            self.serialize_u32(i)?;
            v.serialize(self)
        }
        fn serialize_seq(self, len: Option<usize>) -> R<Self> {
            let n = len.ok_or_else(|| Error("a sequence of unknown length".into()))?;
            self.len(n);
            Ok(self)
        }
        fn serialize_tuple(self, _: usize) -> R<Self> {
            Ok(self)
        }
        fn serialize_tuple_struct(self, _: &'static str, _: usize) -> R<Self> {
            Ok(self)
        }
        fn serialize_tuple_variant(
            self,
            _: &'static str,
            i: u32,
            _: &'static str,
            _: usize,
        ) -> R<Self> {
            self.serialize_u32(i)?;
            Ok(self)
        }
        fn serialize_map(self, len: Option<usize>) -> R<Self> {
            let n = len.ok_or_else(|| Error("a map of unknown length".into()))?;
            self.len(n);
            Ok(self)
        }
        fn serialize_struct(self, _: &'static str, _: usize) -> R<Self> {
            Ok(self)
        }
        fn serialize_struct_variant(
            self,
            _: &'static str,
            i: u32,
            _: &'static str,
            _: usize,
        ) -> R<Self> {
            self.serialize_u32(i)?;
            Ok(self)
        }
        fn is_human_readable(&self) -> bool {
            false
        }
    }

    macro_rules! compound {
        ($($tr:ident $f:ident),*) => {$(
            impl ser::$tr for &mut Ser {
                type Ok = ();
                type Error = Error;
                fn $f<T: Serialize + ?Sized>(&mut self, v: &T) -> R<()> {
                    v.serialize(&mut **self)
                }
                fn end(self) -> R<()> {
                    Ok(())
                }
            }
        )*};
    }
    compound!(SerializeSeq serialize_element, SerializeTuple serialize_element,
              SerializeTupleStruct serialize_field, SerializeTupleVariant serialize_field);

    impl ser::SerializeMap for &mut Ser {
        type Ok = ();
        type Error = Error;
        fn serialize_key<T: Serialize + ?Sized>(&mut self, k: &T) -> R<()> {
            k.serialize(&mut **self)
        }
        fn serialize_value<T: Serialize + ?Sized>(&mut self, v: &T) -> R<()> {
            v.serialize(&mut **self)
        }
        fn end(self) -> R<()> {
            Ok(())
        }
    }

    impl ser::SerializeStruct for &mut Ser {
        type Ok = ();
        type Error = Error;
        fn serialize_field<T: Serialize + ?Sized>(&mut self, _: &'static str, v: &T) -> R<()> {
            v.serialize(&mut **self)
        }
        fn end(self) -> R<()> {
            Ok(())
        }
    }

    impl ser::SerializeStructVariant for &mut Ser {
        type Ok = ();
        type Error = Error;
        fn serialize_field<T: Serialize + ?Sized>(&mut self, _: &'static str, v: &T) -> R<()> {
            v.serialize(&mut **self)
        }
        fn end(self) -> R<()> {
            Ok(())
        }
    }

    struct De<'de> {
        input: &'de [u8],
    }

    impl<'de> De<'de> {
        fn take(&mut self, n: usize) -> R<&'de [u8]> {
            if self.input.len() < n {
                return Err(Error("unexpected end of data".into()));
            }
            let (a, b) = self.input.split_at(n);
            self.input = b;
            Ok(a)
        }
        fn array<const N: usize>(&mut self) -> R<[u8; N]> {
            Ok(self.take(N)?.try_into().expect("N bytes"))
        }
        fn len(&mut self) -> R<usize> {
            let n = u64::from_le_bytes(self.array()?);
            // Every element takes at least one byte except units: a length
            // beyond the data left is damage, not a long sequence.
            usize::try_from(n)
                .ok()
                .filter(|&n| n <= self.input.len().max(1) * 8)
                .ok_or_else(|| Error(format!("implausible length {n}")))
        }
    }

    macro_rules! get {
        ($($f:ident $t:ty, $visit:ident);*) => {$(
            fn $f<V: Visitor<'de>>(self, v: V) -> R<V::Value> {
                v.$visit(<$t>::from_le_bytes(self.array()?))
            }
        )*};
    }

    impl<'de> de::Deserializer<'de> for &mut De<'de> {
        type Error = Error;

        get!(deserialize_i8 i8, visit_i8; deserialize_i16 i16, visit_i16;
             deserialize_i32 i32, visit_i32; deserialize_i64 i64, visit_i64;
             deserialize_u8 u8, visit_u8; deserialize_u16 u16, visit_u16;
             deserialize_u32 u32, visit_u32; deserialize_u64 u64, visit_u64;
             deserialize_f32 f32, visit_f32; deserialize_f64 f64, visit_f64);

        fn deserialize_any<V: Visitor<'de>>(self, _: V) -> R<V::Value> {
            Err(Error("the checkpoint format is not self-describing".into()))
        }
        fn deserialize_bool<V: Visitor<'de>>(self, v: V) -> R<V::Value> {
            match self.take(1)?[0] {
                0 => v.visit_bool(false),
                1 => v.visit_bool(true),
                b => Err(Error(format!("bad bool byte {b}"))),
            }
        }
        fn deserialize_char<V: Visitor<'de>>(self, v: V) -> R<V::Value> {
            let c = u32::from_le_bytes(self.array()?);
            v.visit_char(char::from_u32(c).ok_or_else(|| Error(format!("bad char {c}")))?)
        }
        fn deserialize_str<V: Visitor<'de>>(self, v: V) -> R<V::Value> {
            let n = self.len()?;
            let b = self.take(n)?;
            v.visit_borrowed_str(std::str::from_utf8(b).map_err(|e| Error(e.to_string()))?)
        }
        fn deserialize_string<V: Visitor<'de>>(self, v: V) -> R<V::Value> {
            self.deserialize_str(v)
        }
        fn deserialize_bytes<V: Visitor<'de>>(self, v: V) -> R<V::Value> {
            let n = self.len()?;
            v.visit_borrowed_bytes(self.take(n)?)
        }
        fn deserialize_byte_buf<V: Visitor<'de>>(self, v: V) -> R<V::Value> {
            self.deserialize_bytes(v)
        }
        fn deserialize_option<V: Visitor<'de>>(self, v: V) -> R<V::Value> {
            match self.take(1)?[0] {
                0 => v.visit_none(),
                1 => v.visit_some(self),
                b => Err(Error(format!("bad option tag {b}"))),
            }
        }
        fn deserialize_unit<V: Visitor<'de>>(self, v: V) -> R<V::Value> {
            v.visit_unit()
        }
        fn deserialize_unit_struct<V: Visitor<'de>>(self, _: &'static str, v: V) -> R<V::Value> {
            v.visit_unit()
        }
        fn deserialize_newtype_struct<V: Visitor<'de>>(self, _: &'static str, v: V) -> R<V::Value> {
            v.visit_newtype_struct(self)
        }
        fn deserialize_seq<V: Visitor<'de>>(self, v: V) -> R<V::Value> {
            let left = self.len()?;
            v.visit_seq(Access { de: self, left })
        }
        fn deserialize_tuple<V: Visitor<'de>>(self, left: usize, v: V) -> R<V::Value> {
            v.visit_seq(Access { de: self, left })
        }
        fn deserialize_tuple_struct<V: Visitor<'de>>(
            self,
            _: &'static str,
            left: usize,
            v: V,
        ) -> R<V::Value> {
            v.visit_seq(Access { de: self, left })
        }
        fn deserialize_map<V: Visitor<'de>>(self, v: V) -> R<V::Value> {
            let left = self.len()?;
            v.visit_map(Access { de: self, left })
        }
        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _: &'static str,
            fields: &'static [&'static str],
            v: V,
        ) -> R<V::Value> {
            v.visit_seq(Access {
                de: self,
                left: fields.len(),
            })
        }
        fn deserialize_enum<V: Visitor<'de>>(
            self,
            _: &'static str,
            _: &'static [&'static str],
            v: V,
        ) -> R<V::Value> {
            v.visit_enum(self)
        }
        fn deserialize_identifier<V: Visitor<'de>>(self, v: V) -> R<V::Value> {
            self.deserialize_u32(v)
        }
        fn deserialize_ignored_any<V: Visitor<'de>>(self, _: V) -> R<V::Value> {
            Err(Error("the checkpoint format cannot skip values".into()))
        }
        fn is_human_readable(&self) -> bool {
            false
        }
    }

    struct Access<'a, 'de> {
        de: &'a mut De<'de>,
        left: usize,
    }

    impl<'de> de::SeqAccess<'de> for Access<'_, 'de> {
        type Error = Error;
        fn next_element_seed<T: DeserializeSeed<'de>>(&mut self, s: T) -> R<Option<T::Value>> {
            if self.left == 0 {
                return Ok(None);
            }
            self.left -= 1;
            s.deserialize(&mut *self.de).map(Some)
        }
        fn size_hint(&self) -> Option<usize> {
            Some(self.left)
        }
    }

    impl<'de> de::MapAccess<'de> for Access<'_, 'de> {
        type Error = Error;
        fn next_key_seed<K: DeserializeSeed<'de>>(&mut self, s: K) -> R<Option<K::Value>> {
            if self.left == 0 {
                return Ok(None);
            }
            self.left -= 1;
            s.deserialize(&mut *self.de).map(Some)
        }
        fn next_value_seed<V: DeserializeSeed<'de>>(&mut self, s: V) -> R<V::Value> {
            s.deserialize(&mut *self.de)
        }
        fn size_hint(&self) -> Option<usize> {
            Some(self.left)
        }
    }

    impl<'de> de::EnumAccess<'de> for &mut De<'de> {
        type Error = Error;
        type Variant = Self;
        fn variant_seed<V: DeserializeSeed<'de>>(self, s: V) -> R<(V::Value, Self)> {
            let i = u32::from_le_bytes(self.array()?);
            let v = s.deserialize(IntoDeserializer::<Error>::into_deserializer(i))?;
            Ok((v, self))
        }
    }

    impl<'de> de::VariantAccess<'de> for &mut De<'de> {
        type Error = Error;
        fn unit_variant(self) -> R<()> {
            Ok(())
        }
        fn newtype_variant_seed<T: DeserializeSeed<'de>>(self, s: T) -> R<T::Value> {
            s.deserialize(self)
        }
        fn tuple_variant<V: Visitor<'de>>(self, left: usize, v: V) -> R<V::Value> {
            v.visit_seq(Access { de: self, left })
        }
        fn struct_variant<V: Visitor<'de>>(
            self,
            fields: &'static [&'static str],
            v: V,
        ) -> R<V::Value> {
            v.visit_seq(Access {
                de: self,
                left: fields.len(),
            })
        }
    }

    #[cfg(test)]
    mod tests {
        use super::*;

        #[derive(Debug, PartialEq, Serialize, Deserialize)]
        enum Kind {
            A,
            B(f64),
            C { x: u8, y: Vec<i64> },
        }

        #[derive(Debug, PartialEq, Serialize, Deserialize)]
        struct Every {
            b: bool,
            f: Vec<f64>,
            g: f32,
            s: String,
            o: Option<u16>,
            n: Option<(i32, char)>,
            k: Vec<Kind>,
            m: std::collections::BTreeMap<String, u64>,
        }

        /// Every value comes back bit for bit, non-finite floats and signed
        /// zeros included, and damaged data is refused, not misread.
        #[test]
        fn values_round_trip_bit_for_bit() {
            let v = Every {
                b: true,
                f: vec![f64::NAN, f64::INFINITY, -0.0, 1e-310, 0.1 + 0.2],
                g: f32::NEG_INFINITY,
                s: "α = 0.8".into(),
                o: None,
                n: Some((-7, 'é')),
                k: vec![
                    Kind::A,
                    Kind::B(-1.5),
                    Kind::C {
                        x: 3,
                        y: vec![i64::MIN],
                    },
                ],
                m: [("a".to_string(), u64::MAX)].into_iter().collect(),
            };
            let bytes = to_vec(&v).unwrap();
            let back: Every = from_slice(&bytes).unwrap();
            let bits = |e: &Every| e.f.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&back), bits(&v));
            assert_eq!(back.g.to_bits(), v.g.to_bits());
            assert_eq!(back.k, v.k);
            assert_eq!((back.b, back.o), (v.b, v.o));
            assert_eq!((back.s, back.n, back.m), (v.s, v.n, v.m));
            assert!(from_slice::<Every>(&bytes[..bytes.len() - 1]).is_err());
            let mut longer = bytes.clone();
            longer.push(0);
            assert!(from_slice::<Every>(&longer).is_err());
        }
    }
}
