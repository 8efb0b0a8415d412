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
//!   finite τ by the model's τ dependence (docs/model.md; on driven-bulk
//!   the event engine gives T = 2.003 ± 0.002, 2.011 ± 0.004 and
//!   2.004 ± 0.004 e0 at τ = 0.1, 0.03 and 0.01 t0: none resolved at the
//!   0.2–0.4% level);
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
pub mod context;
pub mod cost;
pub mod layout;
pub mod pipelines;
pub mod twin;

/// The time-step rule the engine is held to (scene::timestep).
pub use crate::scene::timestep::{SKIN, max_dt};
pub use bench::{GpuBenchResult, bench};
pub use context::{GpuContext, test_device};

use crate::engine::init;
use crate::engine::{Engine, EventCounts, ReplicaState, Snapshot};
use crate::error::{Error, Result};
use crate::observe::Tally;
use crate::physics::{Vec2, rng::Streams};
use crate::scene::{BathMode, Scene};
use layout::*;
use pipelines::{Kernel, Specialisation, binding};
use std::cell::RefCell;
use std::collections::{BTreeMap, HashMap};
use wgpu::util::DeviceExt;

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

/// Everything the GPU holds. Pairs are indexed by the parity of the step
/// (state, info and counts alternate between steps).
struct Buffers {
    params: wgpu::Buffer,
    step: wgpu::Buffer,
    clock: wgpu::Buffer,
    walls: wgpu::Buffer,
    state: [wgpu::Buffer; 2],
    traj: wgpu::Buffer,
    tloc: wgpu::Buffer,
    earliest: wgpu::Buffer,
    info: [wgpu::Buffer; 2],
    counts: [wgpu::Buffer; 2],
    slots: wgpu::Buffer,
    dirty: wgpu::Buffer,
    acc: wgpu::Buffer,
}

impl Buffers {
    /// The buffer at binding `b` for a step of parity `p` (0 or 1), and its
    /// name.
    fn at(&self, b: u32, p: usize) -> (&wgpu::Buffer, &'static str) {
        let q = 1 - p;
        match b {
            binding::PARAMS => (&self.params, "params"),
            binding::STEP => (&self.step, "step"),
            binding::CLOCK => (&self.clock, "clock"),
            binding::WALLS => (&self.walls, "walls"),
            binding::STATE => (&self.state[p], "state"),
            binding::STATE_OUT => (&self.state[q], "state"),
            binding::TRAJ => (&self.traj, "traj"),
            binding::TLOC => (&self.tloc, "tloc"),
            binding::EARLIEST => (&self.earliest, "earliest"),
            binding::INFO => (&self.info[p], "info"),
            binding::INFO_NEXT => (&self.info[q], "info"),
            binding::COUNTS => (&self.counts[p], "counts"),
            binding::COUNTS_NEXT => (&self.counts[q], "counts"),
            binding::SLOTS => (&self.slots, "slots"),
            binding::DIRTY => (&self.dirty, "dirty"),
            binding::ACC => (&self.acc, "acc"),
            _ => unreachable!("binding {b} is not used"),
        }
    }
}

/// A compiled kernel and its bind groups for steps of parity 0 and 1.
struct Compiled {
    pipeline: wgpu::ComputePipeline,
    groups: [wgpu::BindGroup; 2],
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
    walls: Walls,
    grains: u32,
    replicas: u32,
    intruders: usize,
    quantities: usize,
    momentum: bool,
    dt: f64,
    bath: Option<crate::scene::Bath>,
    bath_mode: BathMode,
    steps_per_submit: u32,
    time: f64,
    step: u64,
    kinetic: Vec<f64>,
    counts: EventCounts,
}

/// Converts a state to the GPU layout, wrapping positions into [0, L) in f32.
fn to_grains(pos: &[Vec2], vel: &[Vec2], lx: f32, ly: f32) -> Vec<Grain> {
    let wrap = |x: f64, l: f32| {
        let v = (x as f32).rem_euclid(l);
        if v >= l { 0.0 } else { v }
    };
    pos.iter()
        .zip(vel)
        .map(|(p, v)| [wrap(p.x, lx), wrap(p.y, ly), v.x as f32, v.y as f32])
        .collect()
}

/// Kinetic energy of grains in f64.
fn kinetic(grains: &[Grain]) -> f64 {
    grains
        .iter()
        .map(|g| 0.5 * ((g[2] as f64).powi(2) + (g[3] as f64).powi(2)))
        .sum()
}

/// Decodes the words of the accumulator buffer (see [`decode96`]).
fn decode_accumulators(bytes: &[u8]) -> Vec<i128> {
    let words: Vec<u32> = bytes
        .chunks_exact(4)
        .map(|w| u32::from_le_bytes([w[0], w[1], w[2], w[3]]))
        .collect();
    words.chunks(ACC_WORDS).map(decode96).collect()
}

/// Decodes a 96-bit two's-complement accumulator.
fn decode96(w: &[u32]) -> i128 {
    let raw = (w[0] as u128) | ((w[1] as u128) << 32) | ((w[2] as u128) << 64);
    if w[2] & 0x8000_0000 != 0 {
        raw as i128 - (1i128 << 96)
    } else {
        raw as i128
    }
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

    /// Checks everything the GPU engine cannot run, with errors naming the
    /// key: the one place its limits live (the time step against
    /// scene::timestep, the kicks per step, the intruders, the box, the
    /// grains and replicas, and its 32-bit cell and slot indices).
    pub fn check(scene: &Scene) -> Result<()> {
        let dt = scene.gpu.dt;
        let max = max_dt(scene);
        let t0 = scene.units.time;
        if !(dt > 0.0 && dt <= max * (1.0 + 1e-12)) {
            return Err(Error::input(
                "gpu.dt",
                format!(
                    "{} t0 is outside the allowed range (0, {:.6}] t0: the rms displacement per step \
                     √(2T)·dt at T = {:.4} e0 must be at most {} d so that grains up to 20× \
                     the rms speed move at most {SKIN} d per step",
                    crate::scene::timestep::RMS_STEP,
                    dt / t0,
                    max / t0,
                    crate::scene::timestep::reference_temperature_of(scene) / scene.units.energy
                ),
            ));
        }
        if let (Some(b), BathMode::Poisson) = (scene.bath, scene.gpu.bath_mode) {
            if dt / b.tau > MAX_KICKS_PER_STEP {
                return Err(Error::input(
                    "gpu.dt",
                    format!(
                        "{} t0 is more than {MAX_KICKS_PER_STEP} times bath.tau = {} t0: the \
                         Poisson bath draws at most {MAX_KICKS} kicks per grain and step; lower \
                         gpu.dt or use gpu.bath_mode = \"white\"",
                        dt / t0,
                        b.tau / t0
                    ),
                ));
            }
        }
        if scene.intruders.len() > MAX_INTRUDERS {
            return Err(Error::input(
                "intruders",
                format!(
                    "the GPU engine supports at most {MAX_INTRUDERS} intruders, got {}",
                    scene.intruders.len()
                ),
            ));
        }
        let side = 1.0 + 2.0 * SKIN;
        if scene.lx < 3.0 * side || scene.ly < 3.0 * side {
            return Err(Error::input(
                "box.lx",
                format!(
                    "the GPU engine needs both sides >= {} d (three cells of {side} d), got {} × {}",
                    3.0 * side,
                    scene.lx,
                    scene.ly
                ),
            ));
        }
        let most = u32::MAX as u64 / 2;
        if scene.grains == 0 || scene.grains as u64 > most {
            return Err(Error::input(
                "grains.density",
                format!(
                    "the GPU engine needs 1 to {most} grains per replica, got {}",
                    scene.grains
                ),
            ));
        }
        if scene.replicas > 65_535 || scene.grains as u64 * scene.replicas as u64 > most {
            return Err(Error::input(
                "run.replicas",
                format!(
                    "the GPU engine runs at most 65535 replicas and 2³¹ grains in all, got {} × {}",
                    scene.replicas, scene.grains
                ),
            ));
        }
        // Slot indices c·cap + k are 32-bit (and info words keep the cell in
        // 31 bits): too large a box, or too many replicas of it.
        let (nx, ny) = cell_grid(scene.lx, scene.ly);
        let cells = nx as u64 * ny as u64;
        let cap = cell_capacity(scene.lx / nx as f64, scene.ly / ny as f64) as u64;
        let most = u32::MAX as u64 / cap;
        if cells > most {
            let key = scene.box_key();
            return Err(Error::input(
                key,
                format!(
                    "the GPU engine indexes cell slots with 32 bits: at most {most} cells of {side} d, \
                     the {} × {} d box has {cells}: {}",
                    scene.lx,
                    scene.ly,
                    crate::scene::box_bound(key, most as f64 * side * side)
                ),
            ));
        }
        if cells * scene.replicas as u64 > most {
            return Err(Error::input(
                "run.replicas",
                format!(
                    "the GPU engine indexes cell slots with 32 bits: at most {most} cells in all, \
                     so at most {} replicas of {cells} cells, got {}",
                    most / cells,
                    scene.replicas
                ),
            ));
        }
        Ok(())
    }

    fn build(scene: &Scene, ctx: GpuContext) -> Result<Self> {
        let n = scene.grains as u32;
        let k = scene.replicas;
        let (lx, ly) = (scene.lx as f32, scene.ly as f32);
        let (nx, ny) = cell_grid(scene.lx, scene.ly);
        let cells = nx * ny;
        let total_cells = cells as u64 * k as u64;
        let cap = cell_capacity(scene.lx / nx as f64, scene.ly / ny as f64);
        // Within 32 bits: GpuEngine::check.
        let total_cells = total_cells as u32;
        let key = Streams::new(scene.seed).key();
        let params = Params {
            grains: n,
            replicas: k,
            nx,
            ny,
            cells,
            total_cells,
            cap,
            key0: key[0],
            key1: key[1],
            lx,
            ly,
            cell_x: nx as f32 / lx,
            cell_y: ny as f32 / ly,
            alpha: scene.restitution as f32,
            collapse: scene.collapse_speed as f32,
            dt: scene.gpu.dt as f32,
            skin: SKIN as f32,
            _pad: [0; 3],
        };
        let mut walls = Walls {
            w: [[0.0; 4]; MAX_INTRUDERS],
        };
        for (w, i) in walls.w.iter_mut().zip(&scene.intruders) {
            let s = 0.5 * (i.diameter + 1.0);
            *w = [i.x as f32, i.y as f32, s as f32, (s * s) as f32];
        }
        let intruders = scene.intruders.len();
        let quantities = layout::quantities(intruders);
        let momentum = scene.bath.is_some() || intruders > 0;

        let mut grains: Vec<Grain> = Vec::with_capacity((n * k) as usize);
        let mut kin = Vec::with_capacity(k as usize);
        for r in 0..k {
            let st = init::initial_state(scene, r)?;
            let g = to_grains(&st.positions, &st.velocities, lx, ly);
            kin.push(kinetic(&g));
            grains.extend(g);
        }

        let d = &ctx.device;
        let storage = wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_DST
            | wgpu::BufferUsages::COPY_SRC;
        let uniform = wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST;
        let init_buf = |label: &str, bytes: &[u8], usage| {
            d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytes,
                usage,
            })
        };
        let zeroed = |label: &str, size: u64| {
            d.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size.max(16),
                usage: storage,
                mapped_at_creation: false,
            })
        };
        let ng = (n as u64) * (k as u64);
        let tc = total_cells as u64;
        let bufs = Buffers {
            params: init_buf("params", bytemuck::bytes_of(&params), uniform),
            step: init_buf(
                "step",
                bytemuck::bytes_of(&StepUniform {
                    h: 0.0,
                    kick_sigma: 0.0,
                    kick_prob: 0.0,
                    kick_mean: 0.0,
                }),
                uniform,
            ),
            clock: zeroed("clock", std::mem::size_of::<Clock>() as u64),
            walls: init_buf("walls", bytemuck::bytes_of(&walls), uniform),
            state: [
                init_buf("state0", bytemuck::cast_slice(&grains), storage),
                zeroed("state1", ng * 16),
            ],
            traj: zeroed("traj", ng * 16),
            tloc: zeroed("tloc", ng * 4),
            earliest: zeroed("earliest", ng * 8),
            info: [zeroed("info0", ng * 4), zeroed("info1", ng * 4)],
            counts: [zeroed("counts0", tc * 4), zeroed("counts1", tc * 4)],
            slots: zeroed("slots", tc * 4 * cap as u64),
            dirty: zeroed("dirty", tc * 4),
            acc: zeroed(
                "acc",
                (k as u64) * (quantities as u64) * (ACC_WORDS as u64) * 4,
            ),
        };
        let spec = Specialisation {
            quantities: quantities as u32,
            intruders: intruders as u32,
            elastic: scene.restitution >= 1.0,
            bath: scene.bath.is_some(),
            white: scene.gpu.bath_mode == BathMode::White,
            momentum,
        };
        let mut kernels = HashMap::new();
        let mut bound = BTreeMap::new();
        for kernel in Kernel::ALL {
            let pipeline = pipelines::create(d, kernel, &spec);
            let layout = pipeline.get_bind_group_layout(0);
            let group = |p: usize| {
                let entries: Vec<wgpu::BindGroupEntry> = kernel
                    .bindings()
                    .iter()
                    .map(|&b| wgpu::BindGroupEntry {
                        binding: b,
                        resource: bufs.at(b, p).0.as_entire_binding(),
                    })
                    .collect();
                d.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some(&format!("{kernel:?}{p}")),
                    layout: &layout,
                    entries: &entries,
                })
            };
            let groups = [group(0), group(1)];
            bound.insert(
                kernel,
                kernel
                    .bindings()
                    .iter()
                    .map(|&b| {
                        let (buf, name) = bufs.at(b, 0);
                        Bound {
                            binding: b,
                            buffer: name,
                            bytes: buf.size(),
                        }
                    })
                    .collect(),
            );
            kernels.insert(kernel, Compiled { pipeline, groups });
        }
        let mut engine = GpuEngine {
            ctx,
            bufs,
            kernels,
            bound,
            record: RefCell::new(DispatchRecord::default()),
            spec,
            params,
            walls,
            grains: n,
            replicas: k,
            intruders,
            quantities,
            momentum,
            dt: scene.gpu.dt,
            bath: scene.bath,
            bath_mode: scene.gpu.bath_mode,
            steps_per_submit: scene.gpu.steps_per_submit,
            time: 0.0,
            step: 0,
            kinetic: kin,
            counts: EventCounts::default(),
        };
        engine.kinetic = engine.measure_kinetic();
        Ok(engine)
    }

    /// The run's constant parameters, as the kernels see them.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The intruders, as the kernels see them.
    pub fn walls(&self) -> &Walls {
        &self.walls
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
            &b.walls,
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

    /// The step uniform for a step of length `h`.
    pub fn step_uniform(&self, h: f64) -> StepUniform {
        let (sigma, prob, mean) = match (self.bath, self.bath_mode) {
            (None, _) => (0.0, 0.0, 0.0),
            (Some(b), BathMode::White) => ((b.gamma * h).sqrt(), 1.0, 1.0),
            (Some(b), BathMode::Poisson) => {
                (b.kick_variance().sqrt(), -(-h / b.tau).exp_m1(), h / b.tau)
            }
        };
        StepUniform {
            h: h as f32,
            kick_sigma: sigma as f32,
            kick_prob: prob as f32,
            kick_mean: mean as f32,
        }
    }

    /// Records the dispatch of `kernel` for a step of parity `p` into `pass`.
    fn dispatch(&self, pass: &mut wgpu::ComputePass<'_>, kernel: Kernel, p: usize) {
        let c = &self.kernels[&kernel];
        pass.set_pipeline(&c.pipeline);
        pass.set_bind_group(0, &c.groups[p], &[]);
        let (x, y, z) = match kernel {
            Kernel::Momentum => (self.replicas.div_ceil(GRAIN_WG), 1, 1),
            Kernel::PhiloxTest => (self.grains.div_ceil(GRAIN_WG), 1, 1),
            _ => pipelines::grain_dispatch(
                pipelines::invocations(kernel, self.grains, self.params.cells),
                self.replicas,
            ),
        };
        pass.dispatch_workgroups(x, y, z);
        let mut r = self.record.borrow_mut();
        *r.dispatches.entry(kernel).or_default() += 1;
        *r.invocations.entry(kernel).or_default() +=
            x as u64 * y as u64 * z as u64 * GRAIN_WG as u64;
    }

    /// Submits `steps` steps of length `h` (one submission: see
    /// [`pipelines::submission_kernels`]) in command buffers of
    /// `steps_per_submit` steps; the very last one sums the end energy if
    /// `last`. Nothing is read back.
    fn submit_steps(&mut self, steps: u64, h: f64, last: bool) {
        if steps == 0 {
            return;
        }
        let su = self.step_uniform(h);
        self.ctx
            .queue
            .write_buffer(&self.bufs.step, 0, bytemuck::bytes_of(&su));
        let mut done = 0u64;
        while done < steps {
            let batch = (steps - done).min(self.steps_per_submit as u64);
            let mut enc = self
                .ctx
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some("steps"),
                });
            {
                let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("steps"),
                    timestamp_writes: None,
                });
                let parity = |s: u64| ((self.step + s) & 1) as usize;
                if done == 0 {
                    self.dispatch(&mut pass, Kernel::Bin, parity(0));
                }
                for s in done..done + batch {
                    for kernel in pipelines::step_kernels(s + 1 == steps, last) {
                        self.dispatch(&mut pass, kernel, parity(s));
                    }
                }
                if done + batch == steps && self.momentum {
                    self.dispatch(&mut pass, Kernel::Momentum, parity(steps));
                }
            }
            self.ctx.queue.submit([enc.finish()]);
            self.record.borrow_mut().command_buffers += 1;
            done += batch;
        }
        self.step += steps;
        let mut r = self.record.borrow_mut();
        r.steps += steps;
        r.submissions += 1;
    }

    /// Runs the given kernels once each, in order, with step length `h`, for
    /// a step of the parity of the steps taken (for tests of single kernels
    /// against their CPU twins). A finish kernel ends the step: the state is
    /// then in the other buffer. The kernels of a step are [`Kernel::Bin`]
    /// (or the finish of the step before), [`Kernel::Search1`] (which
    /// advances the GPU's step counter), [`Kernel::Resolve1`],
    /// [`Kernel::Search2`] and a finish kernel.
    pub fn run_kernels(&mut self, kernels: &[Kernel], h: f64) {
        let su = self.step_uniform(h);
        self.ctx
            .queue
            .write_buffer(&self.bufs.step, 0, bytemuck::bytes_of(&su));
        let mut enc = self
            .ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("kernels"),
            });
        let p = (self.step & 1) as usize;
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("kernels"),
                timestamp_writes: None,
            });
            for &k in kernels {
                self.dispatch(&mut pass, k, p);
            }
        }
        self.ctx.queue.submit([enc.finish()]);
        if kernels.iter().any(|k| k.ends_step()) {
            self.step += 1;
        }
    }

    /// Reads `size` bytes of `buffer` back to the host (waits for the GPU).
    fn read(&self, buffer: &wgpu::Buffer, size: u64) -> Vec<u8> {
        self.read_many(&[(buffer, size)]).pop().unwrap()
    }

    /// Reads the first bytes of several buffers back to the host in one
    /// copy and one wait (sizes multiples of 4).
    fn read_many(&self, parts: &[(&wgpu::Buffer, u64)]) -> Vec<Vec<u8>> {
        let d = &self.ctx.device;
        let total: u64 = parts.iter().map(|p| p.1).sum();
        let staging = d.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: total,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut enc = d.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("readback"),
        });
        let mut at = 0;
        for &(buffer, size) in parts {
            enc.copy_buffer_to_buffer(buffer, 0, &staging, at, size);
            at += size;
        }
        self.ctx.queue.submit([enc.finish()]);
        let slice = staging.slice(..);
        slice.map_async(wgpu::MapMode::Read, |r| {
            r.expect("mapping a readback buffer");
        });
        d.poll(wgpu::PollType::wait_indefinitely())
            .expect("waiting for the GPU");
        let all = slice
            .get_mapped_range()
            .expect("a mapped readback buffer")
            .to_vec();
        staging.unmap();
        let mut r = self.record.borrow_mut();
        r.readbacks += 1;
        r.readback_bytes += total;
        let mut at = 0;
        parts
            .iter()
            .map(|&(_, size)| {
                let part = all[at as usize..(at + size) as usize].to_vec();
                at += size;
                part
            })
            .collect()
    }

    fn grain_bytes(&self) -> u64 {
        self.grains as u64 * self.replicas as u64 * 16
    }

    /// The parity of the step about to be taken (which buffer of each pair
    /// holds the current state, info words and cell counts).
    fn parity(&self) -> usize {
        (self.step & 1) as usize
    }

    /// All grains of all replicas (replica-major) at the start of the next
    /// step.
    pub fn read_grains(&self) -> Vec<Grain> {
        bytemuck::cast_slice(&self.read(&self.bufs.state[self.parity()], self.grain_bytes()))
            .to_vec()
    }

    /// Each grain's line and local time after round 1 of the step under way
    /// (after [`Kernel::Resolve1`]): the line written for a grain that
    /// moved, its state (local time 0) for any other.
    pub fn read_round1_lines(&self) -> (Vec<Grain>, Vec<f32>) {
        let state = self.read_grains();
        let traj: Vec<Grain> =
            bytemuck::cast_slice(&self.read(&self.bufs.traj, self.grain_bytes())).to_vec();
        let tloc: Vec<f32> =
            bytemuck::cast_slice(&self.read(&self.bufs.tloc, self.grain_bytes() / 4)).to_vec();
        let info = self.read_info();
        let moved = |g: usize| info[g] & MOVED != 0;
        (
            (0..state.len())
                .map(|g| if moved(g) { traj[g] } else { state[g] })
                .collect(),
            (0..state.len())
                .map(|g| if moved(g) { tloc[g] } else { 0.0 })
                .collect(),
        )
    }

    /// Each grain's info word of the step under way: its cell, and
    /// [`MOVED`] once round 1 moved it.
    pub fn read_info(&self) -> Vec<u32> {
        bytemuck::cast_slice(&self.read(&self.bufs.info[self.parity()], self.grain_bytes() / 4))
            .to_vec()
    }

    /// Each grain's earliest contact (time bits, partner).
    pub fn read_earliest(&self) -> Vec<[u32; 2]> {
        bytemuck::cast_slice(&self.read(&self.bufs.earliest, self.grain_bytes() / 2)).to_vec()
    }

    /// Replaces all grains (replica-major) and measures their energy.
    pub fn write_grains(&mut self, grains: &[Grain]) {
        self.write_raw(grains);
        self.kinetic = self.measure_kinetic();
    }

    /// Replaces the contents of the current state buffer without touching
    /// anything else (for the test kernels, which use it as plain input).
    pub fn write_raw(&mut self, words: &[Grain]) {
        assert_eq!(words.len() as u64 * 16, self.grain_bytes());
        self.ctx.queue.write_buffer(
            &self.bufs.state[self.parity()],
            0,
            bytemuck::cast_slice(words),
        );
    }

    /// Each replica's kinetic energy summed on the GPU exactly as at the end
    /// of an interval (so a restored engine reports the same numbers).
    fn measure_kinetic(&mut self) -> Vec<f64> {
        self.clear_accumulators();
        self.run_kernels(&[Kernel::Energy], 0.0);
        let acc = self.read_accumulators();
        (0..self.replicas as usize)
            .map(|r| acc[r * self.quantities + Q_KE_END] as f64 / FIXED_SCALE)
            .collect()
    }

    /// The cell list of the step about to be taken (as the bin kernel, or
    /// the finish kernel of the step before, built it), each cell's grains
    /// in ascending order.
    pub fn read_cells(&self) -> CellList {
        let tc = self.params.total_cells as u64;
        let counts: Vec<u32> =
            bytemuck::cast_slice(&self.read(&self.bufs.counts[self.parity()], tc * 4)).to_vec();
        let slots: Vec<u32> =
            bytemuck::cast_slice(&self.read(&self.bufs.slots, tc * 4 * self.params.cap as u64))
                .to_vec();
        let cap = self.params.cap as usize;
        let mut list = CellList {
            start: Vec::with_capacity(tc as usize),
            len: Vec::with_capacity(tc as usize),
            sorted: Vec::new(),
        };
        for (c, &n) in counts.iter().enumerate() {
            let n = n.min(self.params.cap) as usize;
            list.start.push(list.sorted.len() as u32);
            list.len.push(n as u32);
            let mut cell = slots[c * cap..c * cap + n].to_vec();
            cell.sort_unstable();
            list.sorted.extend(cell);
        }
        list
    }

    /// The accumulators, `[replica][quantity]` flattened, as signed integers
    /// (fixed-point quantities are value·2³²).
    pub fn read_accumulators(&self) -> Vec<i128> {
        decode_accumulators(&self.read(&self.bufs.acc, self.acc_bytes()))
    }

    fn acc_bytes(&self) -> u64 {
        (self.replicas as u64) * (self.quantities as u64) * (ACC_WORDS as u64) * 4
    }

    /// The accumulators and the clock in one read-back (the end of an
    /// interval).
    fn read_interval_end(&self) -> (Vec<i128>, Clock) {
        let clock = std::mem::size_of::<Clock>() as u64;
        let parts = self.read_many(&[
            (&self.bufs.acc, self.acc_bytes()),
            (&self.bufs.clock, clock),
        ]);
        (
            decode_accumulators(&parts[0]),
            bytemuck::pod_read_unaligned(&parts[1]),
        )
    }

    /// Zeroes the accumulators.
    pub fn clear_accumulators(&mut self) {
        let mut enc = self
            .ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("clear"),
            });
        enc.clear_buffer(&self.bufs.acc, 0, None);
        self.ctx.queue.submit([enc.finish()]);
    }

    /// The GPU's clock.
    pub fn read_clock(&self) -> Clock {
        *bytemuck::from_bytes(&self.read(&self.bufs.clock, std::mem::size_of::<Clock>() as u64))
    }

    /// Sets the step counter (the kicks' random counter) on both sides, for
    /// tests that step kernels by hand. The state buffer follows the
    /// parity, so this re-writes the current grains into it.
    pub fn set_steps(&mut self, step: u64) {
        let g = self.read_grains();
        self.step = step;
        self.write_clock(step);
        self.write_raw(&g);
    }

    fn write_clock(&self, step: u64) {
        let c = Clock {
            step_lo: step as u32,
            step_hi: (step >> 32) as u32,
            too_fast: 0,
            overflow: 0,
        };
        self.ctx
            .queue
            .write_buffer(&self.bufs.clock, 0, bytemuck::bytes_of(&c));
    }

    /// Accumulated quantities per intruder count (for tests).
    pub fn quantities(&self) -> usize {
        self.quantities
    }

    /// Removes each replica's centre-of-mass velocity on the host, adding the
    /// energy it removes to the tallies; returns the new kinetic energies.
    fn remove_drift(&mut self, tallies: &mut [Tally]) -> Vec<f64> {
        let mut g = self.read_grains();
        let per = self.grains as usize;
        for chunk in g.chunks_mut(per) {
            let (mut mx, mut my) = (0.0f64, 0.0f64);
            for x in chunk.iter() {
                mx += x[2] as f64;
                my += x[3] as f64;
            }
            let (mx, my) = (mx / per as f64, my / per as f64);
            for x in chunk.iter_mut() {
                x[2] = (x[2] as f64 - mx) as f32;
                x[3] = (x[3] as f64 - my) as f32;
            }
        }
        let before = self.kinetic.clone();
        self.write_grains(&g);
        for (r, tally) in tallies.iter_mut().enumerate().take(self.replicas as usize) {
            tally.energy_drift_removed += before[r] - self.kinetic[r];
        }
        self.kinetic.clone()
    }
}

impl GpuEngine {
    /// The body of [`Engine::advance`], run inside an error scope.
    fn advance_unguarded(&mut self, until: f64, tallies: &mut [Tally]) -> Result<()> {
        if tallies.len() < self.replicas as usize {
            return Err(Error::Runtime(format!(
                "advance needs {} tallies, got {}",
                self.replicas,
                tallies.len()
            )));
        }
        let span = until - self.time;
        if span <= TIME_EPS * self.dt {
            return Ok(());
        }
        let mut full = (span / self.dt).floor() as u64;
        let mut rem = span - full as f64 * self.dt;
        if rem > self.dt * (1.0 - TIME_EPS) {
            full += 1;
            rem = 0.0;
        } else if rem < self.dt * TIME_EPS {
            rem = 0.0;
        }
        self.clear_accumulators();
        // Reset the refusal counters only (the step counter is the GPU's).
        self.ctx.queue.write_buffer(&self.bufs.clock, 8, &[0u8; 8]);
        self.submit_steps(full, self.dt, rem == 0.0);
        if rem > 0.0 {
            self.submit_steps(1, rem, true);
        }
        let steps = full + (rem > 0.0) as u64;
        let (acc, clock) = self.read_interval_end();
        debug_assert_eq!(clock.step(), self.step);
        if clock.too_fast > 0 {
            return Err(Error::Runtime(format!(
                "{} grain-steps exceeded the speed {:.3} (a displacement of {SKIN} d per step) \
                 before t = {until}: contacts may have been missed; lower gpu.dt",
                clock.too_fast,
                SKIN / self.dt
            )));
        }
        if clock.overflow > 0 {
            return Err(Error::Runtime(format!(
                "{} times a grain found its cell's {} slots taken before t = {until} \
                 (grains overlapping by 0.14 d or more): contacts may have been missed; lower \
                 gpu.dt",
                clock.overflow, self.params.cap
            )));
        }
        let q = self.quantities;
        let fixed = |v: i128| v as f64 / FIXED_SCALE;
        for (r, tally) in tallies.iter_mut().take(self.replicas as usize).enumerate() {
            let a = &acc[r * q..(r + 1) * q];
            tally.duration += until - self.time;
            tally.kinetic_time_integral += fixed(a[Q_KE_INTEGRAL]);
            tally.momentum2_time_integral += fixed(a[Q_P2_INTEGRAL]) * self.grains as f64;
            tally.kinetic_end = fixed(a[Q_KE_END]);
            tally.collisions += a[Q_COLLISIONS] as u64;
            tally.intruder_collisions += a[Q_WALL_HITS] as u64;
            tally.kicks += a[Q_KICKS] as u64;
            tally.guarded_contacts += a[Q_GUARDED] as u64;
            tally.virial += fixed(a[Q_VIRIAL]);
            tally.normal_speed2 += fixed(a[Q_NORMAL_SPEED2]);
            tally.guarded_normal_speed2 += fixed(a[Q_GUARDED_SPEED2]);
            tally.energy_injected += fixed(a[Q_INJECTED]);
            tally.energy_dissipated += fixed(a[Q_DISSIPATED]);
            if tally.intruder_momentum.len() < self.intruders {
                tally.intruder_momentum.resize(self.intruders, [0.0; 2]);
            }
            for (m, p) in tally
                .intruder_momentum
                .iter_mut()
                .enumerate()
                .take(self.intruders)
            {
                p[0] += fixed(a[Q_MOMENTUM + 2 * m]);
                p[1] += fixed(a[Q_MOMENTUM + 2 * m + 1]);
            }
            self.kinetic[r] = tally.kinetic_end;
            self.counts.collisions += a[Q_COLLISIONS] as u64;
            self.counts.intruder_collisions += a[Q_WALL_HITS] as u64;
            self.counts.kicks += a[Q_KICKS] as u64;
            self.counts.guarded += a[Q_GUARDED] as u64;
        }
        self.counts.bookkeeping += steps;
        self.counts.total += steps * self.grains as u64 * self.replicas as u64;
        self.time = until;
        if self.bath.is_some_and(|b| b.remove_drift) {
            // Needs the kinetic energies just read.
            let ke = self.remove_drift(tallies);
            for (r, t) in tallies.iter_mut().take(self.replicas as usize).enumerate() {
                t.kinetic_end = ke[r];
            }
        }
        Ok(())
    }
}

/// Runs `f` inside validation and out-of-memory error scopes of `device`,
/// so that what wgpu would report to its default (panicking) handler comes
/// back as an error naming the step that failed.
fn guarded<T>(device: &wgpu::Device, what: &str, f: impl FnOnce() -> Result<T>) -> Result<T> {
    let oom = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
    let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let out = f();
    let v = pollster::block_on(validation.pop());
    let o = pollster::block_on(oom.pop());
    match (v, o) {
        (Some(e), _) | (None, Some(e)) => {
            Err(Error::Runtime(format!("GPU error while {what}: {e}")))
        }
        (None, None) => out,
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
