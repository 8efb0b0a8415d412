//! Engines behind one trait: advance to a time while filling the shared
//! observables' [`Tally`], report counters, and save or restore state. The
//! engines know nothing about files or the command line.

pub mod event;
pub mod gpu;
pub mod init;
pub mod memory;
pub mod replicas;

use crate::error::Result;
use crate::observe::Tally;
use crate::physics::Vec2;
use crate::scene::{EngineKind, Scene};
use serde::{Deserialize, Serialize};

/// Counts of what an engine did (all replicas together).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct EventCounts {
    /// Grain–grain collisions.
    pub collisions: u64,
    /// Grain–intruder collisions.
    pub intruder_collisions: u64,
    /// Bath kicks.
    pub kicks: u64,
    /// Cell crossings (event engine) or steps (GPU engine).
    pub bookkeeping: u64,
    /// Events found stale when they came due (event engine).
    pub stale: u64,
    /// Contacts made elastic by the collapse guard.
    pub guarded: u64,
    /// All events processed, stale ones included (event engine), or
    /// grain-steps (GPU engine).
    pub total: u64,
}

impl EventCounts {
    /// The counts of two engines (or replicas) together.
    pub fn plus(&self, o: &EventCounts) -> EventCounts {
        EventCounts {
            collisions: self.collisions + o.collisions,
            intruder_collisions: self.intruder_collisions + o.intruder_collisions,
            kicks: self.kicks + o.kicks,
            bookkeeping: self.bookkeeping + o.bookkeeping,
            stale: self.stale + o.stale,
            guarded: self.guarded + o.guarded,
            total: self.total + o.total,
        }
    }

    /// What was counted since `earlier` (counts of the same engine).
    pub fn since(&self, earlier: &EventCounts) -> EventCounts {
        EventCounts {
            collisions: self.collisions - earlier.collisions,
            intruder_collisions: self.intruder_collisions - earlier.intruder_collisions,
            kicks: self.kicks - earlier.kicks,
            bookkeeping: self.bookkeeping - earlier.bookkeeping,
            stale: self.stale - earlier.stale,
            guarded: self.guarded - earlier.guarded,
            total: self.total - earlier.total,
        }
    }
}

/// The dynamic state of one replica, enough to continue a run exactly.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReplicaState {
    /// Grain positions (d), wrapped into the box.
    pub positions: Vec<Vec2>,
    /// Grain velocities (internal units).
    pub velocities: Vec<Vec2>,
    /// Kicks each grain has received (its random-stream counter).
    pub kick_counts: Vec<u64>,
    /// Time from the snapshot to each grain's next kick (event engine).
    pub next_kick: Vec<f64>,
    /// Steps taken (GPU engine's random-stream counter).
    pub step: u64,
    /// Each grain's random-stream id (event engine, which reorders grains
    /// in memory by cell; empty elsewhere).
    #[serde(default)]
    pub stream_ids: Vec<u32>,
}

/// A serialisable snapshot of an engine, taken at a synchronised time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    /// Which engine wrote it.
    pub engine: String,
    /// Simulated time since the start (internal units).
    pub time: f64,
    /// Counters so far.
    pub counts: EventCounts,
    /// One state per replica.
    pub replicas: Vec<ReplicaState>,
}

/// A simulation engine.
pub trait Engine {
    /// `"event"` or `"gpu"`.
    fn name(&self) -> &'static str;
    /// Simulated time since the start (internal units).
    fn time(&self) -> f64;
    /// Number of independent replicas advanced together.
    fn replicas(&self) -> u32 {
        1
    }
    /// Advances every replica to time `until`, adding to `tallies[r]`.
    fn advance(&mut self, until: f64, tallies: &mut [Tally]) -> Result<()>;
    /// Current kinetic energy of each replica (internal units).
    fn kinetic_energy(&self) -> Vec<f64>;
    /// Current grain velocities of each replica (internal units), without
    /// disturbing the trajectory.
    fn velocities(&mut self) -> Vec<Vec<Vec2>>;
    /// Current grain positions of each replica (d), wrapped into the box,
    /// in the order of [`Engine::velocities`], without disturbing the
    /// trajectory (for snapshots, field maps and structure factors).
    fn positions(&mut self) -> Vec<Vec<Vec2>>;
    /// What the engine did so far.
    fn counts(&self) -> EventCounts;
    /// Synchronises and returns the state; continuing afterwards gives the
    /// same trajectory as restoring the snapshot into a fresh engine.
    fn snapshot(&mut self) -> Snapshot;
    /// Replaces the state with a snapshot of the same scene.
    fn restore(&mut self, snapshot: &Snapshot) -> Result<()>;
}

/// Refuses a scene the engine it names cannot run, naming the key: the
/// engine's own limits, then the machine's memory (before anything large is
/// allocated).
pub fn check(scene: &Scene) -> Result<()> {
    match scene.engine {
        EngineKind::Event => event::EventEngine::check(scene)?,
        EngineKind::Gpu => gpu::GpuEngine::check(scene)?,
    }
    memory::check(scene)
}

/// Builds the engine the scene asks for, in its initial state, after
/// [`check`]. The event engine runs its `run.replicas` on up to `threads`
/// threads (the GPU engine runs its own in the same dispatches); the
/// trajectories do not depend on `threads`.
pub fn build(scene: &Scene, threads: usize) -> Result<Box<dyn Engine>> {
    check(scene)?;
    match scene.engine {
        EngineKind::Event if scene.replicas == 1 => {
            Ok(Box::new(event::EventEngine::replica(scene, 0)?))
        }
        EngineKind::Event => {
            let scene = std::sync::Arc::new(scene.clone());
            Ok(Box::new(replicas::Replicas::new(
                scene.replicas,
                threads,
                move |r| event::EventEngine::replica(&scene, r),
            )?))
        }
        EngineKind::Gpu => Ok(Box::new(gpu::GpuEngine::open_checked(
            scene,
            gpu::GpuContext::new()?,
        )?)),
    }
}
