//! Runs on a thread of their own: [`start`] writes the run folder exactly
//! as `casimir run --out DIR` does (the same library calls, so the same
//! bytes), while Python polls the [`RunHandle`] for progress, asks it to
//! stop, and waits for it without holding the GIL.

use crate::scene::Scene;
use crate::{input_error, to_py};
use casimir::engine::{self, Engine, EventCounts, Snapshot};
use casimir::error::{Error, InputError, Result};
use casimir::observe::Tally;
use casimir::output::{self, Summary};
use casimir::parallel;
use casimir::physics::Vec2;
use casimir::simulation::{self, CHECKPOINT_FILE, Checkpoint, DONE_FILE, Persistence, RunOptions};
use pyo3::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

/// How a run ended, kept so that it can be reported more than once.
#[derive(Debug, Clone)]
enum Ended {
    /// The folder was written; whether the run reached its duration.
    Written { complete: bool },
    /// Bad input (no output written).
    Input(InputError),
    /// A file that could not be read or written.
    Io(String),
    /// Any other failure.
    Failed(String),
}

impl Ended {
    fn of(r: Result<bool>) -> Self {
        match r {
            Ok(complete) => Ended::Written { complete },
            Err(Error::Input(e)) => Ended::Input(e),
            Err(e @ Error::Io { .. }) => Ended::Io(e.to_string()),
            Err(e) => Ended::Failed(e.to_string()),
        }
    }
}

/// What the run thread and Python share.
#[derive(Debug)]
struct Shared {
    /// Simulated time done per replica, equilibration included (t0), as
    /// f64 bits.
    t0_done: AtomicU64,
    /// Grain–grain collisions so far (all replicas).
    collisions: AtomicU64,
    /// Set to stop at the next interval boundary.
    stop: Arc<AtomicBool>,
    /// `None` while the run goes.
    ended: Mutex<Option<Ended>>,
    finished: Condvar,
}

impl Shared {
    fn report(&self, t0: f64, collisions: u64) {
        self.t0_done.store(t0.to_bits(), Ordering::Relaxed);
        self.collisions.store(collisions, Ordering::Relaxed);
    }

    fn end(&self, how: Ended) {
        *self.ended.lock().expect("no panic holds the lock") = Some(how);
        self.finished.notify_all();
    }
}

/// An engine that reports where it stands after every step the run loop
/// makes, and otherwise is the engine it wraps (every method forwarded,
/// so the trajectory and the outputs are those of the bare engine).
struct Observed<'a> {
    inner: &'a mut dyn Engine,
    shared: &'a Shared,
    /// Engine time at the start of the run (internal units).
    begin: f64,
    /// t0 in internal time units.
    unit: f64,
}

impl Observed<'_> {
    fn report(&self) {
        self.shared.report(
            (self.inner.time() - self.begin) / self.unit,
            self.inner.counts().collisions,
        );
    }
}

impl Engine for Observed<'_> {
    fn name(&self) -> &'static str {
        self.inner.name()
    }
    fn time(&self) -> f64 {
        self.inner.time()
    }
    fn replicas(&self) -> u32 {
        self.inner.replicas()
    }
    fn advance(&mut self, until: f64, tallies: &mut [Tally]) -> Result<()> {
        let r = self.inner.advance(until, tallies);
        self.report();
        r
    }
    fn kinetic_energy(&self) -> Vec<f64> {
        self.inner.kinetic_energy()
    }
    fn velocities(&mut self) -> Vec<Vec<Vec2>> {
        self.inner.velocities()
    }
    fn positions(&mut self) -> Vec<Vec<Vec2>> {
        self.inner.positions()
    }
    fn counts(&self) -> EventCounts {
        self.inner.counts()
    }
    fn snapshot(&mut self) -> Snapshot {
        self.inner.snapshot()
    }
    fn restore(&mut self, snapshot: &Snapshot) -> Result<()> {
        let r = self.inner.restore(snapshot);
        self.report();
        r
    }
}

/// `casimir::simulation::run_in_folder` with the engine observed: the same
/// steps in the same order (engine built and checkpoint checked before
/// anything is written, stale files cleared, scene.toml, the run with its
/// folder kept up to date, every output, the done marker).
fn run_folder(
    scene: &casimir::scene::Scene,
    dir: &Path,
    threads: usize,
    checkpoint_every: Duration,
    resume: bool,
    shared: &Shared,
) -> Result<bool> {
    let mut engine = engine::build(scene, threads)?;
    let checkpoint = if resume {
        Checkpoint::read(&dir.join(CHECKPOINT_FILE))?
    } else {
        None
    };
    if let Some(c) = &checkpoint {
        c.check_resumes(scene)?;
    }
    let written = if checkpoint.is_some() {
        bytes_in(dir)
    } else {
        0.0
    };
    output::disk::check(scene, dir, written)?;
    clear(dir, resume)?;
    output::write_atomic(&dir.join("scene.toml"), scene.to_toml().as_bytes())?;
    let persist = Persistence {
        dir: dir.to_path_buf(),
        checkpoint_every,
    };
    let begin = checkpoint
        .as_ref()
        .map_or_else(|| engine.time(), |c| c.cursor.begin);
    let mut observed = Observed {
        inner: engine.as_mut(),
        shared,
        begin,
        unit: scene.units.time,
    };
    let opts = RunOptions {
        progress: None,
        threads: Some(threads),
        stop: Some(shared.stop.clone()),
    };
    let outcome = simulation::run_with(scene, &mut observed, &opts, Some(&persist), checkpoint)?;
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
    Ok(outcome.complete)
}

/// Bytes of the files in `dir` (0 where it cannot be read).
fn bytes_in(dir: &Path) -> f64 {
    std::fs::read_dir(dir).map_or(0.0, |files| {
        files
            .flatten()
            .filter_map(|f| f.metadata().ok())
            .map(|m| m.len() as f64)
            .sum()
    })
}

/// Creates `dir` and removes what an older run left that could be taken
/// for this one's (as `casimir run` does).
fn clear(dir: &Path, resume: bool) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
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
    Ok(())
}

/// A run going on a thread of its own (from `casimir._casimir.start`).
///
/// Its progress can be read at any time without waiting; `stop()` asks it
/// to stop at the next interval boundary (what was measured is written,
/// summary `complete: false`); `wait()` waits without holding the GIL.
#[pyclass(frozen, module = "casimir")]
pub struct RunHandle {
    shared: Arc<Shared>,
    thread: Mutex<Option<std::thread::JoinHandle<()>>>,
    dir: PathBuf,
    planned_t0: f64,
    started: Instant,
}

#[pymethods]
impl RunHandle {
    /// Simulated time done per replica, equilibration included (t0).
    #[getter]
    fn t0_done(&self) -> f64 {
        f64::from_bits(self.shared.t0_done.load(Ordering::Relaxed))
    }

    /// Simulated time planned per replica, equilibration included (t0).
    #[getter]
    fn t0_planned(&self) -> f64 {
        self.planned_t0
    }

    /// Grain–grain collisions so far (all replicas).
    #[getter]
    fn collisions(&self) -> u64 {
        self.shared.collisions.load(Ordering::Relaxed)
    }

    /// Wall-clock seconds since the run started.
    #[getter]
    fn elapsed(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }

    /// The run's output folder.
    #[getter]
    fn path(&self) -> PathBuf {
        self.dir.clone()
    }

    /// Whether the run has ended (finished, stopped or failed).
    #[getter]
    fn done(&self) -> bool {
        self.shared
            .ended
            .lock()
            .expect("no panic holds the lock")
            .is_some()
    }

    /// Whether a stop was asked for.
    #[getter]
    fn stopping(&self) -> bool {
        self.shared.stop.load(Ordering::Relaxed)
    }

    /// Asks the run to stop at the next interval boundary (at most 1 t0 of
    /// simulated time away); it then writes what it measured.
    fn stop(&self) {
        self.shared.stop.store(true, Ordering::SeqCst);
    }

    /// Waits, without holding the GIL, until the run has ended or
    /// `timeout` seconds have passed (None: no limit); returns whether it
    /// has ended.
    #[pyo3(signature = (timeout = None))]
    fn wait(&self, py: Python<'_>, timeout: Option<f64>) -> bool {
        let shared = self.shared.clone();
        py.detach(move || {
            let guard = shared.ended.lock().expect("no panic holds the lock");
            match timeout {
                None => {
                    let g = shared
                        .finished
                        .wait_while(guard, |e| e.is_none())
                        .expect("no panic holds the lock");
                    g.is_some()
                }
                Some(t) => {
                    let t = Duration::try_from_secs_f64(t.max(0.0)).unwrap_or(Duration::MAX);
                    let (g, _) = shared
                        .finished
                        .wait_timeout_while(guard, t, |e| e.is_none())
                        .expect("no panic holds the lock");
                    g.is_some()
                }
            }
        })
    }

    /// How the run ended: True if it reached its duration, False if it was
    /// stopped early (its folder holds what it measured either way). Raises
    /// what stopped it (`SceneError`, `OSError`, `RunError`) if it failed,
    /// and `RunError` if it is still going.
    fn result(&self) -> PyResult<bool> {
        let ended = self
            .shared
            .ended
            .lock()
            .expect("no panic holds the lock")
            .clone();
        let Some(ended) = ended else {
            return Err(crate::RunError::new_err(
                "the run is still going: wait() for it first",
            ));
        };
        if let Some(t) = self.thread.lock().expect("no panic holds the lock").take() {
            let _ = t.join();
        }
        match ended {
            Ended::Written { complete } => Ok(complete),
            Ended::Input(e) => Err(to_py(Error::Input(e))),
            Ended::Io(m) => Err(pyo3::exceptions::PyOSError::new_err(m)),
            Ended::Failed(m) => Err(crate::RunError::new_err(m)),
        }
    }

    fn __repr__(&self) -> String {
        format!(
            "RunHandle({}: {:.1} of {:.1} t0{})",
            self.dir.display(),
            self.t0_done(),
            self.planned_t0,
            if self.done() { ", ended" } else { "" }
        )
    }
}

/// Starts `scene` on a thread of its own with its outputs in `out`, as
/// `casimir run --out OUT` (or, with `resume`, `casimir run --resume OUT`)
/// writes them, and returns its handle at once. `threads`: threads for the
/// event engine's replicas (None: every core this process may use; the
/// results do not depend on it). `checkpoint_every`: least wall-clock
/// seconds between two checkpoints. Bad input that the scene alone shows
/// raises `SceneError` here; what the engine finds (no GPU adapter, say)
/// comes from `RunHandle.result()`.
#[pyfunction]
#[pyo3(signature = (scene, out, threads = None, checkpoint_every = 120.0, resume = false))]
pub fn start(
    scene: &Bound<'_, Scene>,
    out: PathBuf,
    threads: Option<usize>,
    checkpoint_every: f64,
    resume: bool,
) -> PyResult<RunHandle> {
    let threads = parallel::threads_flag(threads, "threads").map_err(to_py)?;
    let every = Duration::try_from_secs_f64(checkpoint_every).map_err(|_| {
        input_error(
            "checkpoint_every",
            format!("must be a number of seconds ≥ 0, got {checkpoint_every}"),
        )
    })?;
    let scene = scene.get().inner.clone();
    engine::check(&scene).map_err(to_py)?;
    let shared = Arc::new(Shared {
        t0_done: AtomicU64::new(0.0f64.to_bits()),
        collisions: AtomicU64::new(0),
        stop: Arc::new(AtomicBool::new(false)),
        ended: Mutex::new(None),
        finished: Condvar::new(),
    });
    let planned_t0 = scene.planned_t0();
    let dir = out.clone();
    let s = shared.clone();
    let thread = std::thread::Builder::new()
        .name("casimir-run".into())
        .spawn(move || {
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                run_folder(&scene, &dir, threads, every, resume, &s)
            }));
            let ended = match r {
                Ok(r) => Ended::of(r),
                Err(p) => {
                    let why = p
                        .downcast_ref::<String>()
                        .cloned()
                        .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                        .unwrap_or_else(|| "unknown cause".into());
                    Ended::Failed(format!("the run failed: {why}"))
                }
            };
            s.end(ended);
        })
        .map_err(|e| crate::RunError::new_err(format!("cannot start the run's thread: {e}")))?;
    Ok(RunHandle {
        shared,
        thread: Mutex::new(Some(thread)),
        dir: out,
        planned_t0,
        started: Instant::now(),
    })
}

/// The GPU adapter the GPU engine would open, described in one line
/// (name, type, backend), or None where there is none.
#[pyfunction]
pub fn gpu_adapter(py: Python<'_>) -> Option<String> {
    py.detach(|| engine::gpu::GpuContext::new().ok().map(|c| c.describe()))
}

/// Threads a run uses when `threads` is None: every core this process may
/// use (under Slurm, SLURM_CPUS_PER_TASK).
#[pyfunction]
pub fn default_threads() -> usize {
    parallel::default_threads()
}
