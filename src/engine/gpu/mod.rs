//! The GPU soft-step engine (WGSL through wgpu): inelastic hard disks
//! advanced in time steps, K independent replicas in the same dispatches.
//!
//! One step of length h (dt, or a final shorter step that makes an interval
//! end exactly at `until`):
//! 1. bath kicks (white or Poisson, Philox4x32-10 keyed by the seed, counter
//!    (stream, r·N + i, step)), only when the scene has a bath;
//! 2. the cell list: each grain takes one of its cell's slots ([`CELL_CAP`])
//!    (an atomic count; the order within a cell is free, because the search
//!    takes a minimum with ties broken by index);
//! 3. [`CONTACT_ROUNDS`] rounds of contact search and resolution: each grain
//!    finds its earliest contact in the rest of the step (swept test against
//!    the grains of the 3×3 neighbouring cells and the intruders, from its
//!    local time); a grain whose earliest contact is an intruder, or a pair
//!    that are each other's earliest contact, collide at that time with the
//!    exact inelastic rule, and the grain's line and local time move on.
//!    Round 2 searches again only where a grain of the 3×3 cells moved in
//!    round 1 (elsewhere it would find round 1's answer from the same
//!    lines);
//! 4. streaming to the end of the step with the final velocities, and the
//!    per-step observables;
//! 5. the squared total momentum of each replica, only when the scene has a
//!    bath or intruders: without both the total momentum keeps its initial
//!    value, zero.
//!
//! These run as four dispatches a step (search 1, resolve 1, search 2, and
//! the finish kernel, which makes round 2's contacts, ends the step, and
//! builds the next step's cell list and draws its kicks), plus, per
//! submission of consecutive steps, a bin kernel for the first step's kicks
//! and cells and a momentum kernel after the last (the next step's resolve
//! kernel folds each earlier step's momentum). The state alternates between
//! two buffers, step by step. The trajectories are those of the plain
//! sequence above, bit for bit; the cost of each kernel is in [`cost`].
//!
//! Observables are 96-bit fixed-point integer sums (see shaders/accum.wgsl),
//! cleared at the start of each [`Engine::advance`] and read back once at its
//! end, so they are exact sums of the f32 per-grain contributions
//! (quantised to 2⁻³²) and do not depend on scheduling.
//!
//! What the engine gives up against the exact event engine, and where each
//! effect is bounded (the net bias of every observable against the event
//! engine is measured by `casimir accuracy` and stated in [`bias`]):
//! - f32 state: positions resolve L·2⁻²⁴ (5·10⁻⁶ d at L = 80 d), velocities
//!   6·10⁻⁸ relative, and positions advanced step by step accumulate one
//!   rounding per step. Bounded by the elastic gas's energy conservation
//!   (drift < 10⁻⁴ over 22 500 steps, tests/gpu_physics.rs) and by exact
//!   two-grain contacts (tests/exact_contacts.rs: ∫E dt to 10⁻⁴ after 250
//!   steps, momentum transfers to intruders to 10⁻⁵);
//! - contacts per step: a grain takes part in at most [`CONTACT_ROUNDS`]
//!   contacts in a step, and in a round only grains whose earliest contacts
//!   are mutual collide. A contact left over (a grain's third in one step, or
//!   one whose partner first meets a third grain) is made at the start of the
//!   next step, at the pair's overlapping positions: it comes up to one step
//!   late, with the normal of the overlapping pair, and its virial uses the
//!   overlapping distance. Overlaps stay below the relative displacement of
//!   a step (tests/gpu_stability.rs: depth < 0.05 d in dense, strongly
//!   inelastic, fast and crowded-intruder scenes); the effect on T, ν, p
//!   and the force is what the dt sweep measures;
//! - pairs that overlap (from a late contact or rounding) and approach
//!   collide at once; overlapping pairs that recede are left to separate;
//! - momentum: the two grains of a pair get bit-identical opposite impulses,
//!   so momentum is conserved up to the f32 rounding of the velocity sums
//!   (tests/gpu_drift.rs: the drift follows the kicks' random walk);
//! - kicks come at the start of a step instead of at Poisson times within
//!   it; ∫E dt is exact for that (the end-of-step energy times h plus, for
//!   each contact, the energy it dissipated times its time in the step;
//!   tests/exact_contacts.rs), and ∫|P|² dt is the end-of-step |P|² times h
//!   (P from the exact fixed-point Σv, squared in f32), exact between kicks
//!   because collisions conserve P; with intruders, P changes at contacts
//!   within the step, an O(h) error in the drift energy only;
//! - Poisson mode: the number of kicks a grain gets in a step is drawn from
//!   the Poisson distribution of mean h/τ (the 24-bit uniform quantises its
//!   probabilities to 6·10⁻⁸), and their sum is one Gaussian kick, so the
//!   bath injects Γ on average at any h/τ (tests/gpu_bath.rs; twin tests of
//!   the count's mean, variance and P(0)); h/τ is limited to
//!   [`layout::MAX_KICKS_PER_STEP`];
//! - white mode: a Gaussian kick of variance Γ h per component every step,
//!   the τ → 0 limit of the bath; it differs from the event engine's bath at
//!   finite τ by the model's τ dependence (measured in docs/gpu-engine.md
//!   and by `casimir accuracy --engine event`);
//! - a step never finds a contact with a grain more than 1 + 2·[`SKIN`] d
//!   away, so grains faster than SKIN/dt would miss contacts: `gpu.dt` is
//!   limited by [`max_dt`] and an interval in which any grain exceeded
//!   SKIN/dt is refused with an error (tests/gpu_stability.rs); so is one
//!   in which a cell held more than its slots ([`CELL_CAP`]: overlaps of
//!   0.14 d or more);
//! - an `until` within 10⁻⁹ dt of a whole number of steps counts as reached
//!   (tests/gpu_physics.rs: interval ends are exact).

pub mod bench;
pub mod bias;
mod build;
mod check;
pub mod context;
pub mod cost;
pub mod layout;
pub mod pipelines;
mod readback;
mod submit;
pub mod twin;

/// The time-step rule the engine is held to (scene::timestep).
pub use crate::scene::timestep::{SKIN, max_dt};
pub use bench::{GpuBenchResult, bench};
pub use context::{GpuContext, test_device};

use crate::engine::{Engine, EventCounts, ReplicaState, Snapshot};
use crate::error::{Error, Result};
use crate::observe::Tally;
use crate::physics::Vec2;
use crate::scene::{BathMode, Scene};
use build::{Buffers, Compiled, to_grains};
use layout::*;
use pipelines::{Kernel, Specialisation};
use std::cell::RefCell;
use std::collections::{BTreeMap, HashMap};
use submit::guarded;

/// Rounds of contact search and resolution per step: a grain can take part
/// in up to this many contacts, in time order, within one step. The kernels
/// are written for two (round 1, and round 2 fused with the finish).
pub const CONTACT_ROUNDS: usize = 2;
/// Fraction of dt below which a remaining time counts as reached.
const TIME_EPS: f64 = 1e-9;

/// Cells along x and y for a box (each at least 1 + 2·[`SKIN`] wide).
pub fn cell_grid(lx: f64, ly: f64) -> (u32, u32) {
    let side = 1.0 + 2.0 * SKIN;
    ((lx / side).floor() as u32, (ly / side).floor() as u32)
}

/// A cell list read back from the GPU, in the order of the CPU twin.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CellList {
    /// First slot of each cell in `sorted`.
    pub start: Vec<u32>,
    /// Grains in each cell.
    pub len: Vec<u32>,
    /// Global grain indices, cell by cell, ascending within a cell.
    pub sorted: Vec<u32>,
}

/// One buffer a kernel binds, as the engine bound it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Bound {
    /// Binding number (see [`pipelines::binding`]).
    pub binding: u32,
    /// The buffer's name ("state", "counts", …).
    pub buffer: &'static str,
    /// Its size in bytes.
    pub bytes: u64,
}

/// What the engine dispatched, counted as it records the commands.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct DispatchRecord {
    /// Dispatches of each kernel.
    pub dispatches: BTreeMap<Kernel, u64>,
    /// Invocations (workgroups × [`GRAIN_WG`]) of each kernel, all replicas.
    pub invocations: BTreeMap<Kernel, u64>,
    /// Steps taken.
    pub steps: u64,
    /// Submissions of consecutive steps (one or two per interval).
    pub submissions: u64,
    /// Command buffers submitted for steps.
    pub command_buffers: u64,
    /// Read-backs from the device, and their bytes.
    pub readbacks: u64,
    /// Bytes read back.
    pub readback_bytes: u64,
}

impl DispatchRecord {
    /// All dispatches.
    pub fn total(&self) -> u64 {
        self.dispatches.values().sum()
    }
}

/// The GPU engine.
pub struct GpuEngine {
    ctx: GpuContext,
    bufs: Buffers,
    kernels: HashMap<Kernel, Compiled>,
    bound: BTreeMap<Kernel, Vec<Bound>>,
    record: RefCell<DispatchRecord>,
    spec: Specialisation,
    params: Params,
    intruder_discs: IntruderDiscs,
    grains: u32,
    replicas: u32,
    intruders: usize,
    quantities: usize,
    momentum: bool,
    dt: f64,
    bath: Option<crate::scene::Bath>,
    bath_mode: BathMode,
    steps_per_command_buffer: u32,
    time: f64,
    step: u64,
    kinetic: Vec<f64>,
    counts: EventCounts,
}

impl GpuEngine {
    /// The engine in the scene's initial state on the preferred adapter
    /// (the scene is checked first, before an adapter is opened).
    pub fn new(scene: &Scene) -> Result<Self> {
        Self::check(scene)?;
        Self::open(scene, GpuContext::new()?)
    }

    /// The engine in the scene's initial state on an open device.
    pub fn with_context(scene: &Scene, ctx: GpuContext) -> Result<Self> {
        Self::check(scene)?;
        Self::open(scene, ctx)
    }

    /// Builds the engine for a scene that passed [`GpuEngine::check`] (as
    /// `engine::build` does, through `engine::check`).
    pub(crate) fn open_checked(scene: &Scene, ctx: GpuContext) -> Result<Self> {
        Self::open(scene, ctx)
    }

    /// Builds the engine for a scene that passed [`GpuEngine::check`].
    fn open(scene: &Scene, ctx: GpuContext) -> Result<Self> {
        let device = ctx.device.clone();
        guarded(&device, "setting up the GPU engine", || {
            Self::build(scene, ctx)
        })
    }

    /// The run's constant parameters, as the kernels see them.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The intruders, as the kernels see them.
    pub fn intruder_discs(&self) -> &IntruderDiscs {
        &self.intruder_discs
    }

    /// The override constants the kernels were compiled with.
    pub fn specialisation(&self) -> &Specialisation {
        &self.spec
    }

    /// The device this engine runs on.
    pub fn context(&self) -> &GpuContext {
        &self.ctx
    }

    /// Steps taken so far (the kicks' random counter).
    pub fn steps(&self) -> u64 {
        self.step
    }

    /// The buffers each kernel binds, with their sizes (as bound for steps
    /// of even parity; the odd ones swap the buffers of a pair, which have
    /// the same sizes).
    pub fn bound(&self) -> &BTreeMap<Kernel, Vec<Bound>> {
        &self.bound
    }

    /// Bytes of device memory in the engine's buffers.
    pub fn device_bytes(&self) -> u64 {
        let b = &self.bufs;
        [
            &b.params,
            &b.step,
            &b.clock,
            &b.intruder_discs,
            &b.state[0],
            &b.state[1],
            &b.traj,
            &b.tloc,
            &b.earliest,
            &b.info[0],
            &b.info[1],
            &b.counts[0],
            &b.counts[1],
            &b.slots,
            &b.dirty,
            &b.acc,
        ]
        .iter()
        .map(|x| x.size())
        .sum()
    }

    /// What the engine has dispatched since it was built or the record was
    /// last reset.
    pub fn record(&self) -> DispatchRecord {
        self.record.borrow().clone()
    }

    /// Resets the dispatch record.
    pub fn reset_record(&self) {
        *self.record.borrow_mut() = DispatchRecord::default();
    }
}

impl Engine for GpuEngine {
    fn name(&self) -> &'static str {
        "gpu"
    }

    fn time(&self) -> f64 {
        self.time
    }

    fn replicas(&self) -> u32 {
        self.replicas
    }

    fn advance(&mut self, until: f64, tallies: &mut [Tally]) -> Result<()> {
        let device = self.ctx.device.clone();
        guarded(&device, "advancing the GPU engine", || {
            self.advance_unguarded(until, tallies)
        })
    }

    fn kinetic_energy(&self) -> Vec<f64> {
        self.kinetic.clone()
    }

    fn counts(&self) -> EventCounts {
        self.counts
    }

    fn velocities(&mut self) -> Vec<Vec<Vec2>> {
        self.read_grains()
            .chunks(self.grains as usize)
            .map(|c| {
                c.iter()
                    .map(|x| Vec2::new(x[2] as f64, x[3] as f64))
                    .collect()
            })
            .collect()
    }

    fn positions(&mut self) -> Vec<Vec<Vec2>> {
        // A read-back of the grain buffer: nothing on the device changes.
        self.read_grains()
            .chunks(self.grains as usize)
            .map(|c| {
                c.iter()
                    .map(|x| Vec2::new(x[0] as f64, x[1] as f64))
                    .collect()
            })
            .collect()
    }

    fn snapshot(&mut self) -> Snapshot {
        let g = self.read_grains();
        let per = self.grains as usize;
        let replicas = g
            .chunks(per)
            .map(|c| ReplicaState {
                positions: c
                    .iter()
                    .map(|x| Vec2::new(x[0] as f64, x[1] as f64))
                    .collect(),
                velocities: c
                    .iter()
                    .map(|x| Vec2::new(x[2] as f64, x[3] as f64))
                    .collect(),
                kick_counts: Vec::new(),
                next_kick: Vec::new(),
                stream_ids: Vec::new(),
                step: self.step,
            })
            .collect();
        Snapshot {
            engine: "gpu".into(),
            time: self.time,
            counts: self.counts,
            replicas,
        }
    }

    fn restore(&mut self, s: &Snapshot) -> Result<()> {
        let n = self.grains as usize;
        let ok = s.engine == "gpu"
            && s.replicas.len() == self.replicas as usize
            && s.replicas
                .iter()
                .all(|r| r.positions.len() == n && r.velocities.len() == n)
            && s.replicas.iter().all(|r| r.step == s.replicas[0].step);
        if !ok {
            return Err(Error::input(
                "snapshot",
                format!(
                    "does not match this scene's GPU engine with {} replicas of {n} grains",
                    self.replicas
                ),
            ));
        }
        let mut g = Vec::with_capacity(n * self.replicas as usize);
        for r in &s.replicas {
            g.extend(to_grains(
                &r.positions,
                &r.velocities,
                self.params.lx,
                self.params.ly,
            ));
        }
        self.step = s.replicas[0].step;
        self.write_clock(self.step);
        self.write_grains(&g);
        self.time = s.time;
        self.counts = s.counts;
        Ok(())
    }
}
