//! Every buffer the GPU kernels share, as `#[repr(C)]` [`bytemuck::Pod`]
//! structs, and the index of each accumulated quantity. Keep in sync with
//! `shaders/common.wgsl` (structs, bindings) and `shaders/accum.wgsl`
//! (quantity slots).

use bytemuck::{Pod, Zeroable};

/// Invocations per workgroup of the kernels. Keep in sync with `GRAIN_WG`
/// in shaders/common.wgsl.
pub const GRAIN_WG: u32 = 64;
/// Slots per cell of the cell list ([`Params::cap`]): cell c's grains are
/// `slots[c·cap ..][..count]`. Cells are at least 1 + 2·SKIN = 1.5 d wide;
/// up to [`CELL_CAP_SIDE`] d, 8 centres fit in a cell only if disks overlap
/// by 0.14 d or more (the largest least distance of 8 points in a unit
/// square is 0.518), and 8 slots are one 32-byte sector; wider cells (boxes
/// under about 15 d) get [`CELL_CAP_WIDE`]. A grain that finds its cell
/// full is counted and the interval refused.
pub const CELL_CAP: u32 = 8;
/// Slots per cell of cells wider than [`CELL_CAP_SIDE`] (16 centres in a
/// cell of 2 d need overlaps of 0.33 d).
pub const CELL_CAP_WIDE: u32 = 16;
/// Widest cell (d) that gets [`CELL_CAP`] slots.
pub const CELL_CAP_SIDE: f64 = 1.65;

/// Slots per cell for cells of `side_x` × `side_y` d.
pub fn cell_capacity(side_x: f64, side_y: f64) -> u32 {
    if side_x.max(side_y) <= CELL_CAP_SIDE {
        CELL_CAP
    } else {
        CELL_CAP_WIDE
    }
}

/// Device memory per grain of the engine's buffers (two states, the
/// round-1 lines, local times, earliest contacts, two info words); keep in
/// sync with `GpuEngine::build` (tests/gpu_cost_model.rs checks it).
pub const DEVICE_BYTES_PER_GRAIN: u64 = 2 * 16 + 16 + 4 + 8 + 2 * 4;

/// Device memory per cell of `cap` slots (two counts, the slots, the
/// round-1 mark).
pub fn device_bytes_per_cell(cap: u32) -> u64 {
    2 * 4 + 4 * cap as u64 + 4
}
/// Flag of a grain's info word (its cell index otherwise): a contact of
/// round 1 changed its line. Keep in sync with shaders/common.wgsl.
pub const MOVED: u32 = 0x8000_0000;
/// Most intruders a scene may have on the GPU (the size of [`IntruderDiscs`]).
/// Keep in sync with `MAX_INTRUDERS` in shaders/common.wgsl.
pub const MAX_INTRUDERS: usize = 8;
/// Most kicks a grain takes in one step in Poisson mode (keep in sync with
/// shaders/kick.wgsl); [`MAX_KICKS_PER_STEP`] keeps the mean far below it.
pub const MAX_KICKS: u32 = 64;
/// Largest mean number of kicks per grain and step, dt/τ, that Poisson mode
/// accepts: P(k > MAX_KICKS) < 10⁻³⁰ at this mean.
pub const MAX_KICKS_PER_STEP: f64 = 10.0;

/// Accumulated quantity: Σ over steps and grains of ½v²·h (fixed point).
pub const Q_KE_INTEGRAL: usize = 0;
/// Accumulated quantity: Σ ½v² at the end of the last step (fixed point).
pub const Q_KE_END: usize = 1;
/// Accumulated quantity: grain–grain collisions (integer).
pub const Q_COLLISIONS: usize = 2;
/// Accumulated quantity: grain–intruder collisions (integer).
pub const Q_INTRUDER_HITS: usize = 3;
/// Accumulated quantity: bath kicks (integer).
pub const Q_KICKS: usize = 4;
/// Accumulated quantity: contacts made elastic by the collapse guard (integer).
pub const Q_GUARDED: usize = 5;
/// Accumulated quantity: collisional virial Σ r_ij·Δp_i (fixed point).
pub const Q_VIRIAL: usize = 6;
/// Accumulated quantity: energy injected by the bath (fixed point).
pub const Q_INJECTED: usize = 7;
/// Accumulated quantity: energy dissipated in contacts (fixed point).
pub const Q_DISSIPATED: usize = 8;
/// Accumulated quantity: Σ over steps of |P|²·h/N, P the total grain
/// momentum at the end of the step (fixed point; the host multiplies by N).
/// Each step's term is at most 2E·h (|P|² ≤ 2N·E), inside the fixed-point
/// range while E·h < 2³⁰.
pub const Q_P2_INTEGRAL: usize = 9;
/// Scratch: Σ vx of the step's grains (fixed point), folded into
/// [`Q_P2_INTEGRAL`] and cleared after each step (by the next step's resolve
/// kernel, or the momentum kernel after a submission's last step).
pub const Q_PX: usize = 10;
/// Scratch: Σ vy of the step's grains (fixed point), as [`Q_PX`].
pub const Q_PY: usize = 11;
/// Accumulated quantity: Σ g_n² over grain–grain contacts, g_n the relative
/// normal speed before the contact (fixed point; a term stays inside the
/// fixed-point range, below 2³¹, while |g_n| < 46 000 in internal units).
pub const Q_NORMAL_SPEED2: usize = 12;
/// Accumulated quantity: the part of [`Q_NORMAL_SPEED2`] from contacts the
/// collapse guard made elastic (fixed point).
pub const Q_GUARDED_SPEED2: usize = 13;
/// First slot of the intruder momenta: slot `Q_MOMENTUM + 2k + c` holds
/// component c of the momentum received by intruder k (fixed point).
pub const Q_MOMENTUM: usize = 14;
/// Words per accumulator: a 96-bit two's-complement integer, least
/// significant word first.
pub const ACC_WORDS: usize = 3;
/// Fixed-point scale of the real-valued quantities: value = integer / 2³².
pub const FIXED_SCALE: f64 = 4_294_967_296.0;

/// Number of accumulated quantities for a scene with `intruders` intruders.
pub fn quantities(intruders: usize) -> usize {
    Q_MOMENTUM + 2 * intruders
}

/// Whether quantity `q` is a count (added as an integer) rather than a
/// fixed-point real.
pub fn is_count(q: usize) -> bool {
    matches!(q, Q_COLLISIONS | Q_INTRUDER_HITS | Q_KICKS | Q_GUARDED)
}

/// Constant parameters of a run (uniform, binding 0). Keep in sync with
/// `struct Params` in shaders/common.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct Params {
    /// Grains per replica.
    pub grains: u32,
    /// Replicas.
    pub replicas: u32,
    /// Cells along x.
    pub nx: u32,
    /// Cells along y.
    pub ny: u32,
    /// Cells per replica (nx·ny).
    pub cells: u32,
    /// Cells of all replicas.
    pub total_cells: u32,
    /// Slots per cell ([`cell_capacity`]).
    pub cap: u32,
    /// Philox key, low word (the seed's low 32 bits).
    pub key0: u32,
    /// Philox key, high word.
    pub key1: u32,
    /// Box width (d).
    pub lx: f32,
    /// Box height (d).
    pub ly: f32,
    /// Cells per unit length along x (nx / lx).
    pub cell_x: f32,
    /// Cells per unit length along y.
    pub cell_y: f32,
    /// Restitution α.
    pub alpha: f32,
    /// Collapse-guard speed: slower contacts are elastic.
    pub collapse: f32,
    /// Full time step dt.
    pub dt: f32,
    /// Largest distance a grain may move in one step (d).
    pub skin: f32,
    /// Padding to a multiple of 16 bytes.
    pub _pad: [u32; 3],
}

/// What changes with the length of a step (uniform, binding 1), written
/// before each submission. Keep in sync with `struct StepUniform` in
/// shaders/common.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct StepUniform {
    /// Step length h (dt, or the final shorter step of an interval).
    pub h: f32,
    /// Standard deviation of a kick's velocity components.
    pub kick_sigma: f32,
    /// Probability that a grain is kicked at least once in this step,
    /// 1 − e^{−λ} (Poisson mode).
    pub kick_prob: f32,
    /// Mean number of kicks per grain in this step, λ = h/τ (Poisson mode).
    pub kick_mean: f32,
}

/// The GPU's step counter and the counters of what makes the host refuse an
/// interval (storage, binding 2). Keep in sync with `struct Clock` in
/// shaders/common.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Pod, Zeroable)]
pub struct Clock {
    /// Steps taken, low word (the random stream's counter).
    pub step_lo: u32,
    /// Steps taken, high word.
    pub step_hi: u32,
    /// Grain-steps whose speed exceeded skin / dt since the last reset.
    pub too_fast: u32,
    /// Grains that found their cell's [`Params::cap`] slots taken since the
    /// last reset.
    pub overflow: u32,
}

impl Clock {
    /// The 64-bit step counter.
    pub fn step(&self) -> u64 {
        ((self.step_hi as u64) << 32) | self.step_lo as u64
    }
}

/// The intruders (uniform, binding 3): centre and contact distance
/// σ = (D + d)/2 of each. Keep in sync with `struct IntruderDiscs` in
/// shaders/common.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct IntruderDiscs {
    /// (x, y, σ, σ²) per intruder; unused entries are zero.
    pub w: [[f32; 4]; MAX_INTRUDERS],
}

/// One grain (storage, bindings 4, 5 and 6): position (x, y) in [0, L) and
/// velocity (vx, vy), or a line (p, v) of round 1. Keep in sync with the
/// `array<vec4<f32>>` state buffers of the shaders.
pub type Grain = [f32; 4];
