//! Runs on a thread of their own: [`start`] writes the run folder with
//! `casimir::simulation::run_in_folder`, as `casimir run --out DIR` does (so
//! the same bytes), while Python polls the [`RunHandle`] for progress, asks it to
//! stop, and waits for it without holding the GIL.

use crate::scene::Scene;
use crate::{input_error, to_py};
use casimir::engine;
use casimir::error::{Error, InputError, Result};
use casimir::output::Progress;
use casimir::parallel;
use casimir::simulation::{self, RunOptions};
use pyo3::prelude::*;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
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
    /// A hidden display the run adds to: simulated time done per replica,
    /// equilibration included (t0), and collisions (all replicas).
    progress: Progress,
    /// Set to stop at the next interval boundary.
    stop: Arc<AtomicBool>,
    /// `None` while the run goes.
    ended: Mutex<Option<Ended>>,
    finished: Condvar,
}

impl Shared {
    fn end(&self, how: Ended) {
        *self.ended.lock().expect("no panic holds the lock") = Some(how);
        self.finished.notify_all();
    }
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
        self.shared.progress.done().0
    }

    /// Simulated time planned per replica, equilibration included (t0).
    #[getter]
    fn t0_planned(&self) -> f64 {
        self.planned_t0
    }

    /// Grain–grain collisions made by this run so far (all replicas; a
    /// resumed run counts from where it resumed).
    #[getter]
    fn collisions(&self) -> u64 {
        self.shared.progress.done().1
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
        progress: Progress::hidden(),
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
                let opts = RunOptions {
                    progress: Some(s.progress.clone()),
                    threads: Some(threads),
                    stop: Some(s.stop.clone()),
                };
                simulation::run_in_folder(&scene, &dir, &opts, every, resume)
                    .map(|(outcome, _)| outcome.complete)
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
