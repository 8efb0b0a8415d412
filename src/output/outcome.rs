//! What a run produced, as the outputs read it: the recorder's
//! observables, the configuration samplers, the engine's counts and the
//! record of the run's processes.

use crate::engine::EventCounts;
use crate::observe::Recorder;
use crate::observe::sampling::Samplers;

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
    /// Checkpoints written to disk by this process.
    pub checkpoints_written: u64,
    /// Simulated times since the run's start (t0, equilibration included)
    /// at which it was continued from a checkpoint, oldest first; empty
    /// for a run made in one go.
    pub resumed_at: Vec<f64>,
    /// What the engine did in this process (since the run started or was
    /// resumed).
    pub counts_this_process: EventCounts,
}
