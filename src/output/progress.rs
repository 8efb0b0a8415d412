//! The progress display of long runs on stderr: simulated time done of the
//! time planned, grain–grain collisions per wall-clock second, and the time
//! left. One display serves one run, or every run of a scan at once: runs
//! report what they add (simulated time, collisions), never where they
//! stand, so several runs on several threads can share it.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// Hundredths of a t0 per step of the bar.
const STEPS_PER_T0: f64 = 100.0;

/// A progress display (hidden when the run is quiet); clones share it.
#[derive(Debug, Clone)]
pub struct Progress {
    bar: ProgressBar,
    /// Simulated time done (t0) and collisions made by this process.
    done: Arc<Mutex<(f64, u64)>>,
    start: Instant,
    /// What the display adds after the rates (a scan's points, say).
    note: Arc<Mutex<String>>,
}

impl Default for Progress {
    fn default() -> Self {
        Progress::hidden()
    }
}

impl Progress {
    /// A display that shows nothing.
    pub fn hidden() -> Self {
        Progress {
            bar: ProgressBar::hidden(),
            done: Arc::default(),
            start: Instant::now(),
            note: Arc::default(),
        }
    }

    /// A display for `total_t0` of simulated time in all.
    pub fn new(total_t0: f64) -> Self {
        let bar = ProgressBar::with_draw_target(
            Some((total_t0 * STEPS_PER_T0).ceil() as u64),
            ProgressDrawTarget::stderr_with_hz(4),
        );
        bar.set_style(
            ProgressStyle::with_template(
                "{bar:30} {msg}  elapsed {elapsed_precise}  ETA {eta_precise}",
            )
            .expect("the progress template is valid"),
        );
        Progress {
            bar,
            ..Progress::hidden()
        }
    }

    /// Whether anything is shown.
    pub fn is_hidden(&self) -> bool {
        self.bar.is_hidden()
    }

    /// Adds `t0` of simulated time done and `collisions` made (counted
    /// also when hidden, for [`Progress::done`]).
    pub fn add(&self, t0: f64, collisions: u64) {
        let (t, c) = {
            let mut d = self.done.lock().expect("no panic holds the counts");
            d.0 += t0;
            d.1 += collisions;
            *d
        };
        if self.is_hidden() {
            return;
        }
        self.bar.set_position((t * STEPS_PER_T0) as u64);
        let secs = self.start.elapsed().as_secs_f64().max(1e-9);
        let note = self.note.lock().expect("no panic holds the note").clone();
        self.bar.set_message(format!(
            "t = {t:.1}/{:.1} t0  {:.2e} collisions/s{note}",
            self.bar.length().unwrap_or(0) as f64 / STEPS_PER_T0,
            c as f64 / secs
        ));
    }

    /// Simulated time done (t0, a resumed run's earlier part included) and
    /// collisions made by this process, as added so far: what a caller
    /// with a display of its own (the Python package's) shows.
    pub fn done(&self) -> (f64, u64) {
        *self.done.lock().expect("no panic holds the counts")
    }

    /// Sets the words shown after the rates.
    pub fn set_note(&self, note: String) {
        *self.note.lock().expect("no panic holds the note") = note;
    }

    /// Prints a line above the display (or to stderr when it is hidden).
    pub fn println(&self, line: &str) {
        if self.is_hidden() {
            eprintln!("{line}");
        } else {
            self.bar.println(line);
        }
    }

    /// Removes the display.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
