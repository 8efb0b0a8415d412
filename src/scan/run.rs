//! Running a scan: its unfinished points, several at a time on the
//! machine's threads, reporting into one progress display.

use super::folder::{MANIFEST_FILE, PointState, point_dir, prepare};
use super::{Scan, Shard};
use crate::error::Result;
use crate::output::{self, Progress, Summary};
use crate::simulation::{self, RunOptions};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Duration;

/// How to run a scan.
#[derive(Debug, Clone)]
pub struct ScanOptions {
    /// The scan's folder.
    pub dir: PathBuf,
    /// Which points.
    pub shard: Shard,
    /// Run options for each point: its threads, the stop flag, and the
    /// scan's progress display, which every point reports into.
    pub run: RunOptions,
    /// Points run at once.
    pub jobs: usize,
    /// Least wall time between two checkpoints of a point.
    pub checkpoint_every: Duration,
    /// Print a line per point.
    pub verbose: bool,
}

/// Points a scan runs at once by default on `threads` threads: one per
/// thread, or fewer when a point's replicas can use several (the largest
/// number of replicas of any point, up to `threads`, share one point).
pub fn default_jobs(scan: &Scan, threads: usize) -> usize {
    let widest = scan
        .points
        .iter()
        .map(|p| p.scene.replicas as usize)
        .max()
        .unwrap_or(1)
        .clamp(1, threads.max(1));
    (threads / widest).max(1)
}

/// What a scan run did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ScanReport {
    /// Points of this shard.
    pub owned: usize,
    /// Points found finished and skipped.
    pub skipped: usize,
    /// Points run to completion now.
    pub finished: usize,
    /// Whether a stop request ended the scan early.
    pub stopped: bool,
}

/// Runs this shard's unfinished points of `scan`, `opts.jobs` at a time in
/// scan order (see the module notes); stops at a stop request, leaving the
/// points that were running resumable. A point that fails stops the
/// others at their next interval boundary; its error is returned.
pub fn run(scan: &Scan, opts: &ScanOptions) -> Result<ScanReport> {
    let states = prepare(scan, &opts.dir, opts.shard)?;
    write_folder(scan, &opts.dir)?;
    let stop = opts.run.stop.clone().unwrap_or_default();
    let runner = Runner {
        scan,
        opts,
        run: RunOptions {
            stop: Some(stop.clone()),
            ..opts.run.clone()
        },
        progress: opts.run.progress.clone().unwrap_or_default(),
        stop,
        owned: states.len(),
        skipped: states.iter().filter(|s| s.1 == PointState::Done).count(),
        finished: AtomicUsize::new(0),
        running: AtomicUsize::new(0),
    };
    let mut pending: Vec<(usize, usize, PointState)> = Vec::new();
    for (k, &(index, state)) in states.iter().enumerate() {
        if state == PointState::Done {
            runner
                .progress
                .add(scan.points[index].scene.planned_t0(), 0);
        } else {
            pending.push((k, index, state));
        }
    }
    runner.note();
    let mut outcomes: Vec<Option<bool>> = vec![None; pending.len()];
    crate::parallel::for_each(opts.jobs, &mut outcomes, |j, outcome| {
        let (k, index, state) = pending[j];
        *outcome = runner.point(k, index, state)?;
        Ok(())
    })?;
    let finished = outcomes.iter().filter(|o| **o == Some(true)).count();
    Ok(ScanReport {
        owned: states.len(),
        skipped: runner.skipped,
        finished,
        stopped: finished < pending.len(),
    })
}

/// Writes the scan's point list and creates its points' folder.
fn write_folder(scan: &Scan, dir: &Path) -> Result<()> {
    output::io(dir, std::fs::create_dir_all(dir))?;
    let json = serde_json::to_string_pretty(&scan.manifest()).expect("a manifest serialises");
    output::write_atomic(&dir.join(MANIFEST_FILE), (json + "\n").as_bytes())?;
    output::io(dir, std::fs::create_dir_all(dir.join("points")))
}

/// What the points of a scan share while they run on several threads.
struct Runner<'a> {
    scan: &'a Scan,
    opts: &'a ScanOptions,
    /// Each point's run options: the scan's, with a stop flag that a
    /// failing point also sets.
    run: RunOptions,
    progress: Progress,
    stop: Arc<AtomicBool>,
    owned: usize,
    skipped: usize,
    finished: AtomicUsize,
    running: AtomicUsize,
}

impl Runner<'_> {
    /// Shows the points done and running after the rates.
    fn note(&self) {
        self.progress.set_note(format!(
            "  points: {} of {} done, {} running",
            self.skipped + self.finished.load(Ordering::Relaxed),
            self.owned,
            self.running.load(Ordering::Relaxed)
        ));
    }

    /// Runs point `index` (the `k`-th of the shard, found in `state`) in its
    /// folder; whether it finished, or `None` if the scan was stopping.
    fn point(&self, k: usize, index: usize, state: PointState) -> Result<Option<bool>> {
        if self.stop.load(Ordering::Relaxed) {
            return Ok(None);
        }
        let point = &self.scan.points[index];
        let folder = point_dir(&self.opts.dir, &point.name);
        if self.opts.verbose {
            self.progress.println(&format!(
                "[{}/{}] point {}: {} ({} grains × {} replicas, {} engine, {} t0)",
                k + 1,
                self.owned,
                point.name,
                state.word(),
                point.scene.grains,
                point.scene.replicas,
                point.scene.engine.name(),
                point.scene.duration / point.scene.units.time
            ));
            for line in &point.scene.advice {
                self.progress.println(&format!("      note: {line}"));
            }
        }
        self.running.fetch_add(1, Ordering::Relaxed);
        self.note();
        let done = simulation::run_in_folder(
            &point.scene,
            &folder,
            &self.run,
            self.opts.checkpoint_every,
            true,
        );
        let (out, summary) = done.inspect_err(|_| {
            // The others stop at their next boundary, resumable.
            self.stop.store(true, Ordering::Relaxed);
        })?;
        if out.complete {
            self.finished.fetch_add(1, Ordering::Relaxed);
        }
        self.running.fetch_sub(1, Ordering::Relaxed);
        self.note();
        if self.opts.verbose {
            self.report(&point.name, &summary, out.complete);
        }
        Ok(Some(out.complete))
    }

    /// The line of a point that ended.
    fn report(&self, name: &str, summary: &Summary, complete: bool) {
        let force = summary
            .force
            .as_ref()
            .map(|f| {
                format!(
                    ", F·D/{} = {:+.4} ± {:.4}",
                    f.reduced_by, f.mean_reduced, f.stderr_reduced
                )
            })
            .unwrap_or_default();
        self.progress.println(&format!(
            "      point {name}: T = {:.5} ± {:.5} e0{force}, {:.1} s wall{}",
            summary.temperature,
            summary.temperature_stderr,
            summary.wall_seconds,
            if complete { "" } else { " (stopped)" }
        ));
    }
}
