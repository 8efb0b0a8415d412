//! The run loop: equilibration, then the measurement segment by segment and
//! interval by interval (scene::schedule), each interval tallied, sampled
//! and offered as a checkpoint candidate where the module notes of
//! [`crate::simulation`] say.

use super::checkpoint::{Checkpoint, Cursor};
use super::saver::{Persistence, Saver};
use super::{CANDIDATE_CHUNKS, RunOptions};
use crate::engine::{Engine, EventCounts};
use crate::error::Result;
use crate::observe::sampling::{Due, Samplers};
use crate::observe::{Recorder, Tally};
use crate::output::extxyz;
use crate::output::{Progress, RunOutcome};
use crate::physics::Vec2;
use crate::scene::{Scene, schedule};
use std::sync::atomic::Ordering;
use std::time::Instant;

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
    let mut run = Loop::start(scene, engine, opts, persist, resume, start)?;
    run.equilibrate()?;
    run.measure()?;
    run.finish(start)
}

/// A run in progress: what it measured so far and where it stands.
struct Loop<'a> {
    scene: &'a Scene,
    engine: &'a mut dyn Engine,
    opts: &'a RunOptions,
    recorder: Recorder,
    samplers: Samplers,
    cur: Cursor,
    saver: Saver<'a>,
    meter: Meter,
    /// Wall-clock seconds of the processes before this one.
    prior_wall: f64,
    resumed_at: Vec<f64>,
    counts_at_start: EventCounts,
    /// The end of equilibration (internal time).
    eq_end: f64,
}

impl<'a> Loop<'a> {
    fn start(
        scene: &'a Scene,
        engine: &'a mut dyn Engine,
        opts: &'a RunOptions,
        persist: Option<&'a Persistence>,
        resume: Option<Checkpoint>,
        start: Instant,
    ) -> Result<Self> {
        let t0 = scene.units.time;
        let (recorder, samplers, cur, prior_wall, resumed_at) = match resume {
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
        let meter = Meter::new(opts.progress.clone(), engine, (cur.t - cur.begin) / t0);
        let mut saver = Saver::new(scene, persist, &recorder, &samplers, prior_wall, start)?;
        saver.resumed_at = resumed_at.clone();
        Ok(Loop {
            counts_at_start: engine.counts(),
            eq_end: cur.begin + scene.equilibration,
            scene,
            engine,
            opts,
            recorder,
            samplers,
            cur,
            saver,
            meter,
            prior_wall,
            resumed_at,
        })
    }

    fn stopped(&self) -> bool {
        self.opts
            .stop
            .as_ref()
            .is_some_and(|s| s.load(Ordering::Relaxed))
    }

    /// Simulated time since the start (t0).
    fn elapsed_t0(&self) -> f64 {
        (self.cur.t - self.cur.begin) / self.scene.units.time
    }

    /// A checkpoint candidate at the current state.
    fn candidate(&mut self, last: bool) -> Result<()> {
        self.saver
            .candidate(self.engine, &self.cur, &self.recorder, &self.samplers, last)
    }

    /// Equilibration: advanced in intervals, measured by nobody.
    fn equilibrate(&mut self) -> Result<()> {
        let (nint, t0) = (self.scene.intruders.len(), self.scene.units.time);
        if !self.cur.measuring && self.cur.t >= self.eq_end {
            self.cur.measuring = true;
        }
        while !self.cur.measuring && !self.stopped() {
            self.cur.t = (self.cur.t + schedule::INTERVAL_T0 * t0).min(self.eq_end);
            let mut scratch: Vec<Tally> = (0..self.engine.replicas())
                .map(|_| Tally::start(nint, 0.0))
                .collect();
            self.engine.advance(self.cur.t, &mut scratch)?;
            self.cur.equilibration_chunks += 1;
            self.meter.update(self.engine, self.elapsed_t0());
            let over = self.cur.t >= self.eq_end;
            if over {
                self.cur.measuring = true;
            }
            if over || self.cur.equilibration_chunks % CANDIDATE_CHUNKS == 0 {
                self.candidate(false)?;
            }
        }
        Ok(())
    }

    /// Measurement: windows of τ (or the whole run), each in intervals.
    fn measure(&mut self) -> Result<()> {
        let end = self.eq_end + self.scene.duration;
        let windows = schedule::window_count(
            self.scene.duration,
            Some(self.scene.window.unwrap_or(self.scene.duration)),
        );
        while self.cur.measuring && !self.stopped() && self.cur.t < end {
            if !self.segment(windows, end)? || self.cur.segment > windows {
                break;
            }
        }
        Ok(())
    }

    /// Measures the current segment (window k, or the remainder) to its end
    /// or to a stop; returns whether it was finished.
    fn segment(&mut self, windows: u64, end: f64) -> Result<bool> {
        let scene = self.scene;
        let k = self.cur.segment;
        let window = scene.window.unwrap_or(scene.duration);
        let w_end = if k < windows {
            self.eq_end + (k + 1) as f64 * window
        } else {
            end
        };
        let is_window = scene.window.is_some() && k < windows;
        // The remainder of a windowed run is not checkpointed (see the
        // module notes).
        let candidates = scene.window.is_none() || is_window;
        if self.cur.segment_chunks == 0 {
            let nint = scene.intruders.len();
            self.cur.tallies = self
                .engine
                .kinetic_energy()
                .iter()
                .map(|&e| Tally::start(nint, e))
                .collect();
            self.plan(w_end);
        } else if self.cur.segment_end != w_end {
            // Resumed inside a segment that a new run.duration lengthens
            // (a run without windows): the rest of it is cut afresh.
            self.plan(w_end);
        }
        let subs = self.cur.segment_chunks;
        while self.cur.chunk < subs {
            let s = self.cur.chunk + 1;
            self.interval(s, w_end)?;
            if s < subs {
                if candidates && s % CANDIDATE_CHUNKS == 0 {
                    self.candidate(false)?;
                }
                if self.stopped() {
                    break;
                }
            }
        }
        let whole = self.cur.chunk >= subs;
        for (r, tally) in self.cur.tallies.iter().enumerate() {
            self.recorder.record(r as u32, tally, is_window && whole);
        }
        if !whole {
            return Ok(false);
        }
        self.saver.append_windows(&self.recorder)?;
        self.cur.segment += 1;
        self.cur.segment_chunks = 0;
        self.cur.chunk = 0;
        self.cur.tallies.clear();
        if candidates {
            // The last candidate of the run is always kept for the end.
            let last = self.cur.t >= end || (scene.window.is_some() && self.cur.segment == windows);
            self.candidate(last)?;
        }
        Ok(true)
    }

    /// Cuts the rest of the current segment, to `w_end`, into intervals.
    fn plan(&mut self, w_end: f64) {
        let c = &mut self.cur;
        c.segment_chunks = schedule::intervals_in(w_end - c.t, self.scene.units.time);
        c.segment_start = c.t;
        c.segment_end = w_end;
        c.chunk = 0;
    }

    /// Advances through interval `s` of the current segment (ending at
    /// `w_end`): tallied on its own (for the errors of the run averages),
    /// added to its window, and sampled at its end.
    fn interval(&mut self, s: u64, w_end: f64) -> Result<()> {
        let (subs, w_start) = (self.cur.segment_chunks, self.cur.segment_start);
        let from = self.cur.t;
        self.cur.t = if s == subs {
            w_end
        } else {
            w_start + (w_end - w_start) * s as f64 / subs as f64
        };
        let nint = self.scene.intruders.len();
        let mut chunk: Vec<Tally> = self
            .cur
            .tallies
            .iter()
            .map(|w| Tally::start(nint, w.kinetic_end))
            .collect();
        self.engine.advance(self.cur.t, &mut chunk)?;
        for (r, (w, c)) in self.cur.tallies.iter_mut().zip(&chunk).enumerate() {
            self.recorder.sample(r as u32, c);
            w.merge(c);
        }
        self.sample(from)?;
        self.cur.chunk = s;
        self.meter.update(self.engine, self.elapsed_t0());
        Ok(())
    }

    /// At the end of an interval that began at `from`: the velocities are
    /// read once for whoever needs them, the velocity shape at every
    /// interval end and the samplers when due.
    fn sample(&mut self, from: f64) -> Result<()> {
        let scene = self.scene;
        let mut due = self
            .samplers
            .due(from - self.eq_end, self.cur.t - self.eq_end);
        due.snapshot &= self.saver.snapshots.is_some();
        let sampling = self.samplers.active() && due.any();
        let velocities = if scene.observe.velocity_shape || sampling {
            self.engine.velocities()
        } else {
            Vec::new()
        };
        if scene.observe.velocity_shape {
            for (r, v) in velocities.iter().enumerate() {
                self.recorder.sample_velocities(r as u32, v);
            }
        }
        if sampling {
            self.configuration(&velocities, &due)?;
        }
        Ok(())
    }

    /// Reads the positions once and gives them, with the interval end's
    /// `velocities`, to the samplers that are `due`: a snapshot frame of
    /// replica 0 appended to the run's file, the field maps, the structure
    /// factors, the local velocity shape.
    fn configuration(&mut self, velocities: &[Vec<Vec2>], due: &Due) -> Result<()> {
        let positions = self.engine.positions();
        let time = (self.cur.t - self.eq_end) / self.scene.units.time;
        if due.snapshot
            && let (Some(file), Some(p), Some(v)) = (
                &mut self.saver.snapshots,
                positions.first(),
                velocities.first(),
            )
        {
            let frame = extxyz::Frame::of(self.scene, time, p, v);
            let text = frame.to_text(&[
                ("frame", self.samplers.snapshot_frames.to_string()),
                ("replica", "0".to_string()),
                ("engine", self.engine.name().to_string()),
            ]);
            self.samplers.snapshot_bytes = file.append(&text)?;
            self.samplers.snapshot_frames += 1;
        }
        self.samplers.sample(due, &positions, velocities);
        Ok(())
    }

    /// At the end or at a stop: the latest candidate goes to disk and the
    /// run's outcome is assembled.
    fn finish(mut self, start: Instant) -> Result<RunOutcome> {
        let complete = self.cur.t >= self.eq_end + self.scene.duration;
        self.saver.finish()?;
        let counts = self.engine.counts();
        Ok(RunOutcome {
            recorder: self.recorder,
            samplers: self.samplers,
            counts,
            wall_seconds: self.prior_wall + start.elapsed().as_secs_f64(),
            complete,
            checkpoints_written: self.saver.written,
            resumed_at: self.resumed_at,
            counts_this_process: counts.since(&self.counts_at_start),
        })
    }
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
