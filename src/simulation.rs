//! Drives an engine through a scene: equilibration, then measurement in
//! force windows, feeding the [`Recorder`]. Interval boundaries depend only
//! on the scene, never on wall-clock time, so a seed gives the same run
//! whatever the progress display or the machine. A stop request (Ctrl-C)
//! is honoured at the next boundary and the run returns what it measured.

use crate::engine::{Engine, EventCounts};
use crate::error::Result;
use crate::observe::{Recorder, Tally};
use crate::scene::Scene;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Longest interval (t0) between two checks for a stop request and two
/// progress updates.
const CHUNK_T0: f64 = 1.0;

/// How to run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Show a progress bar on stderr.
    pub progress: bool,
    /// Set to true to stop at the next interval boundary.
    pub stop: Option<Arc<AtomicBool>>,
    /// Sample the grain velocities at the end of every measured interval
    /// (for the velocity distribution's kurtosis; costs a copy of the
    /// velocities per interval, so only runs that report it ask).
    pub sample_velocities: bool,
}

/// What a run produced.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// The measured observables.
    pub recorder: Recorder,
    /// The engine's counters over the whole run, equilibration included.
    pub counts: EventCounts,
    /// Wall-clock seconds of the whole run.
    pub wall_seconds: f64,
    /// Whether the run reached its planned duration.
    pub complete: bool,
}

/// Runs `scene` on `engine` from its current state.
pub fn run(scene: &Scene, engine: &mut dyn Engine, opts: &RunOptions) -> Result<RunOutcome> {
    let start = Instant::now();
    let replicas = engine.replicas() as usize;
    let nint = scene.intruders.len();
    let t0 = scene.units.time;
    let stopped = || {
        opts.stop
            .as_ref()
            .is_some_and(|s| s.load(Ordering::Relaxed))
    };
    let total_t0 = (scene.equilibration + scene.duration) / t0;
    let bar = progress_bar(opts.progress, total_t0);
    let mut recorder = Recorder::new(scene);
    let begin = engine.time();

    // Equilibration: advanced in chunks, measured by nobody.
    let eq_end = begin + scene.equilibration;
    let mut t = begin;
    while t < eq_end && !stopped() {
        t = (t + CHUNK_T0 * t0).min(eq_end);
        let mut scratch: Vec<Tally> = (0..replicas).map(|_| Tally::start(nint, 0.0)).collect();
        engine.advance(t, &mut scratch)?;
        update_bar(&bar, engine, (t - begin) / t0, start);
    }

    // Measurement: windows of τ (or the whole run), each in chunks.
    let end = eq_end + scene.duration;
    let window = scene.window.unwrap_or(scene.duration);
    let windows = (scene.duration / window * (1.0 + 1e-12)).floor() as u64;
    let mut k = 0u64;
    while !stopped() && t < end {
        let w_end = if k < windows {
            eq_end + (k + 1) as f64 * window
        } else {
            end
        };
        let is_window = scene.window.is_some() && k < windows;
        let ke = engine.kinetic_energy();
        let mut tallies: Vec<Tally> = ke.iter().map(|&e| Tally::start(nint, e)).collect();
        let subs = ((w_end - t) / (CHUNK_T0 * t0)).ceil().max(1.0) as u64;
        let w_start = t;
        for s in 1..=subs {
            t = if s == subs {
                w_end
            } else {
                w_start + (w_end - w_start) * s as f64 / subs as f64
            };
            // Each interval is tallied on its own (for the errors of the run
            // averages) and added to its window.
            let mut chunk: Vec<Tally> = tallies
                .iter()
                .map(|w| Tally::start(nint, w.kinetic_end))
                .collect();
            engine.advance(t, &mut chunk)?;
            for (r, (w, c)) in tallies.iter_mut().zip(&chunk).enumerate() {
                recorder.sample(r as u32, c);
                w.merge(c);
            }
            if opts.sample_velocities {
                for (r, v) in engine.velocities().iter().enumerate() {
                    recorder.sample_velocities(r as u32, v);
                }
            }
            update_bar(&bar, engine, (t - begin) / t0, start);
            if stopped() && s < subs {
                break;
            }
        }
        let whole = t >= w_end;
        for (r, tally) in tallies.iter().enumerate() {
            recorder.record(r as u32, tally, is_window && whole);
        }
        if !whole {
            break;
        }
        k += 1;
        if k > windows {
            break;
        }
    }
    let complete = t >= end;
    bar.finish_and_clear();
    Ok(RunOutcome {
        recorder,
        counts: engine.counts(),
        wall_seconds: start.elapsed().as_secs_f64(),
        complete,
    })
}

fn progress_bar(show: bool, total_t0: f64) -> ProgressBar {
    if !show {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(
        Some((total_t0 * 100.0).ceil() as u64),
        ProgressDrawTarget::stderr_with_hz(4),
    );
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:30} {msg}  elapsed {elapsed_precise}  ETA {eta_precise}",
        )
        .expect("the progress template is valid"),
    );
    bar
}

fn update_bar(bar: &ProgressBar, engine: &dyn Engine, t_t0: f64, start: Instant) {
    if bar.is_hidden() {
        return;
    }
    let c = engine.counts();
    let secs = start.elapsed().as_secs_f64().max(1e-9);
    bar.set_position((t_t0 * 100.0) as u64);
    bar.set_message(format!(
        "t = {:.1}/{:.1} t0  {:.2e} collisions/s",
        t_t0,
        bar.length().unwrap_or(0) as f64 / 100.0,
        c.collisions as f64 / secs
    ));
}
