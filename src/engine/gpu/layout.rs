//! Every buffer the GPU kernels share, as `#[repr(C)]` [`bytemuck::Pod`]
//! structs, and the index of each accumulated quantity. Keep in sync with
//! `shaders/common.wgsl` (structs, bindings) and `shaders/accum.wgsl`
//! (quantity slots).

use bytemuck::{Pod, Zeroable};

/// Invocations per workgroup of the per-grain kernels. Keep in sync with
/// `GRAIN_WG` in shaders/common.wgsl.
pub const GRAIN_WG: u32 = 64;
/// Invocations per workgroup of the per-cell kernels (and the scan block).
/// Keep in sync with `CELL_WG` in shaders/common.wgsl.
pub const CELL_WG: u32 = 256;
/// Most intruders a scene may have on the GPU (the size of [`Walls`]).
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
pub const Q_WALL_HITS: usize = 3;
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
/// Scratch: Σ vx of the step's grains (fixed point), cleared by the
/// momentum kernel after each step.
pub const Q_PX: usize = 10;
/// Scratch: Σ vy of the step's grains (fixed point), as [`Q_PX`].
pub const Q_PY: usize = 11;
/// Accumulated quantity: Σ g_n² over grain–grain contacts, g_n the relative
/// normal speed before the contact (fixed point; a term stays inside the
/// fixed-point range, below 2³¹, while |g_n| < 46 000 in internal units).
pub const Q_NORMAL_SPEED2: usize = 12;
/// First slot of the intruder momenta: slot `Q_MOMENTUM + 2k + c` holds
/// component c of the momentum received by intruder k (fixed point).
pub const Q_MOMENTUM: usize = 13;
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
    matches!(q, Q_COLLISIONS | Q_WALL_HITS | Q_KICKS | Q_GUARDED)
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
    /// Scan blocks of [`CELL_WG`] cells covering all cells.
    pub blocks: u32,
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

/// The GPU's step counter and speed-limit flag (storage, binding 2). Keep in
/// sync with `struct Clock` in shaders/common.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Pod, Zeroable)]
pub struct Clock {
    /// Steps taken, low word (the random stream's counter).
    pub step_lo: u32,
    /// Steps taken, high word.
    pub step_hi: u32,
    /// Grain-steps whose speed exceeded skin / dt since the last reset.
    pub too_fast: u32,
    /// Padding to 16 bytes.
    pub _pad: u32,
}

impl Clock {
    /// The 64-bit step counter.
    pub fn step(&self) -> u64 {
        ((self.step_hi as u64) << 32) | self.step_lo as u64
    }
}

/// The intruders (uniform, binding 3): centre and contact distance
/// σ = (D + d)/2 of each. Keep in sync with `struct Walls` in
/// shaders/common.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct Walls {
    /// (x, y, σ, σ²) per intruder; unused entries are zero.
    pub w: [[f32; 4]; MAX_INTRUDERS],
}

/// One grain (storage, bindings 4 and 5): position (x, y) in [0, L) and
/// velocity (vx, vy). Keep in sync with the `array<vec4<f32>>` state
/// buffers of the shaders.
pub type Grain = [f32; 4];
