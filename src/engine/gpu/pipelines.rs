//! Compute pipelines: each kernel's WGSL source (its file in `shaders/` after
//! the shared includes it needs, concatenated here), the override constants
//! that remove what a scene does not need, the binding numbers each kernel
//! uses, and dispatch sizes.

use super::layout::{CELL_WG, GRAIN_WG};

const COMMON: &str = include_str!("../../../shaders/common.wgsl");
const PHILOX: &str = include_str!("../../../shaders/philox.wgsl");
const ACCUM: &str = include_str!("../../../shaders/accum.wgsl");

/// The kernels of the engine (and two test kernels).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kernel {
    /// Bath kicks (shaders/kick.wgsl).
    Kick,
    /// Cell counts and the step's trajectories (shaders/bin.wgsl).
    Bin,
    /// Block-local prefix sums (shaders/scan_blocks.wgsl).
    ScanBlocks,
    /// Prefix sum of the block totals (shaders/scan_top.wgsl).
    ScanTop,
    /// Grains into their cells' slots (shaders/scatter.wgsl).
    Scatter,
    /// Sort of each cell by grain index (shaders/sort.wgsl).
    Sort,
    /// Earliest contacts from trajectories X (shaders/search.wgsl).
    SearchX,
    /// Earliest contacts from trajectories Y.
    SearchY,
    /// Mutual earliest contacts resolved, X into Y (shaders/resolve.wgsl).
    ResolveXy,
    /// Mutual earliest contacts resolved, Y into X.
    ResolveYx,
    /// End of step from trajectories X (shaders/finish.wgsl).
    Finish,
    /// [`Kernel::Finish`] that also sums the end-of-interval energy.
    FinishLast,
    /// |P|²·h per replica from the step's Σv (shaders/momentum.wgsl).
    Momentum,
    /// Test kernel: Philox words (shaders/philox_test.wgsl).
    PhiloxTest,
    /// Test kernel: accumulation (shaders/accum_test.wgsl).
    AccumTest,
}

/// Binding numbers shared by all kernels (see shaders/common.wgsl and each
/// kernel's declarations).
pub mod binding {
    /// `Params` uniform.
    pub const PARAMS: u32 = 0;
    /// `StepUniform` uniform.
    pub const STEP: u32 = 1;
    /// `Clock` storage.
    pub const CLOCK: u32 = 2;
    /// `Walls` uniform.
    pub const WALLS: u32 = 3;
    /// Grain state at the start of the step.
    pub const STATE: u32 = 4;
    /// Trajectories being read (X, or Y in the second round).
    pub const TRAJ: u32 = 5;
    /// Trajectories being written by a resolve pass.
    pub const TRAJ_OUT: u32 = 6;
    /// Per-cell counts.
    pub const COUNTS: u32 = 7;
    /// Block-local cell starts.
    pub const LOCAL_START: u32 = 8;
    /// Per-cell lengths.
    pub const LENS: u32 = 9;
    /// Per-block offsets.
    pub const BLOCK_OFF: u32 = 10;
    /// Grain indices sorted by cell.
    pub const SORTED: u32 = 11;
    /// 96-bit accumulators.
    pub const ACC: u32 = 12;
    /// Local time of each grain's trajectory.
    pub const TLOC: u32 = 13;
    /// Earliest contact (time bits, partner) of each grain.
    pub const EARLIEST: u32 = 14;
}

const CONTACTS: &str = include_str!("../../../shaders/contacts.wgsl");

impl Kernel {
    /// Every kernel, in a fixed order.
    pub const ALL: [Kernel; 15] = [
        Kernel::Kick,
        Kernel::Bin,
        Kernel::ScanBlocks,
        Kernel::ScanTop,
        Kernel::Scatter,
        Kernel::Sort,
        Kernel::SearchX,
        Kernel::SearchY,
        Kernel::ResolveXy,
        Kernel::ResolveYx,
        Kernel::Finish,
        Kernel::FinishLast,
        Kernel::Momentum,
        Kernel::PhiloxTest,
        Kernel::AccumTest,
    ];

    /// The kernel's full WGSL source: includes, then its own file.
    pub fn source(self) -> String {
        use Kernel::*;
        let (includes, own): (&[&str], &str) = match self {
            Kick => (
                &[COMMON, PHILOX, ACCUM],
                include_str!("../../../shaders/kick.wgsl"),
            ),
            Bin => (&[COMMON], include_str!("../../../shaders/bin.wgsl")),
            ScanBlocks => (&[COMMON], include_str!("../../../shaders/scan_blocks.wgsl")),
            ScanTop => (&[COMMON], include_str!("../../../shaders/scan_top.wgsl")),
            Scatter => (&[COMMON], include_str!("../../../shaders/scatter.wgsl")),
            Sort => (&[COMMON], include_str!("../../../shaders/sort.wgsl")),
            SearchX | SearchY => (
                &[COMMON, CONTACTS],
                include_str!("../../../shaders/search.wgsl"),
            ),
            ResolveXy | ResolveYx => (
                &[COMMON, ACCUM, CONTACTS],
                include_str!("../../../shaders/resolve.wgsl"),
            ),
            Finish | FinishLast => (
                &[COMMON, ACCUM],
                include_str!("../../../shaders/finish.wgsl"),
            ),
            Momentum => (
                &[COMMON, ACCUM],
                include_str!("../../../shaders/momentum.wgsl"),
            ),
            PhiloxTest => (
                &[COMMON, PHILOX],
                include_str!("../../../shaders/philox_test.wgsl"),
            ),
            AccumTest => (
                &[COMMON, ACCUM],
                include_str!("../../../shaders/accum_test.wgsl"),
            ),
        };
        let mut s = includes.join("\n");
        s.push('\n');
        s.push_str(own);
        s
    }

    /// The bindings the kernel's shader uses (its default layout's entries).
    pub fn bindings(self) -> &'static [u32] {
        use Kernel::*;
        use binding::*;
        match self {
            Kick => &[PARAMS, STEP, CLOCK, STATE, ACC],
            Bin => &[PARAMS, STATE, TRAJ, COUNTS, TLOC],
            ScanBlocks => &[PARAMS, COUNTS, LOCAL_START, LENS, BLOCK_OFF],
            ScanTop => &[PARAMS, BLOCK_OFF],
            Scatter => &[PARAMS, STATE, COUNTS, LOCAL_START, BLOCK_OFF, SORTED],
            Sort => &[PARAMS, LOCAL_START, LENS, BLOCK_OFF, SORTED],
            SearchX | SearchY => &[
                PARAMS,
                STEP,
                WALLS,
                STATE,
                TRAJ,
                LOCAL_START,
                LENS,
                BLOCK_OFF,
                SORTED,
                TLOC,
                EARLIEST,
            ],
            ResolveXy | ResolveYx => &[PARAMS, WALLS, TRAJ, TRAJ_OUT, TLOC, EARLIEST, ACC],
            Finish | FinishLast => &[PARAMS, STEP, CLOCK, STATE, TRAJ, ACC],
            Momentum => &[PARAMS, STEP, ACC],
            PhiloxTest => &[PARAMS, STATE],
            AccumTest => &[PARAMS, STATE, ACC],
        }
    }

    /// Whether the kernel runs one invocation per grain (else per cell, per
    /// replica, or a single workgroup).
    pub fn per_grain(self) -> bool {
        use Kernel::*;
        !matches!(self, ScanBlocks | ScanTop | Sort | Momentum | PhiloxTest)
    }
}

/// What the override constants are set from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Specialisation {
    /// Accumulated quantities (13 + 2 × intruders, see layout::quantities).
    pub quantities: u32,
    /// Intruders.
    pub intruders: u32,
    /// α = 1: no dissipation terms, no collapse guard.
    pub elastic: bool,
    /// White-noise bath (else Poisson).
    pub white: bool,
    /// The total momentum can change (a bath or intruders), so the finish
    /// kernel sums Σv for [`Kernel::Momentum`].
    pub momentum: bool,
}

impl Specialisation {
    /// The override constants of `kernel` (only those its shader declares).
    pub fn constants(&self, kernel: Kernel) -> Vec<(&'static str, f64)> {
        use Kernel::*;
        let q = ("QUANTITIES", self.quantities as f64);
        match kernel {
            Kick => vec![q, ("WHITE", self.white as u32 as f64)],
            SearchX | SearchY => vec![
                ("INTRUDERS", self.intruders as f64),
                ("ELASTIC", self.elastic as u32 as f64),
            ],
            ResolveXy | ResolveYx => vec![
                q,
                ("INTRUDERS", self.intruders as f64),
                ("ELASTIC", self.elastic as u32 as f64),
            ],
            Finish | FinishLast => vec![
                q,
                ("LAST", (kernel == FinishLast) as u32 as f64),
                ("MOMENTUM", self.momentum as u32 as f64),
            ],
            Momentum | AccumTest => vec![q],
            _ => Vec::new(),
        }
    }
}

/// Creates the compute pipeline of `kernel` with its default layout.
pub fn create(
    device: &wgpu::Device,
    kernel: Kernel,
    spec: &Specialisation,
) -> wgpu::ComputePipeline {
    let label = format!("{kernel:?}");
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(&label),
        source: wgpu::ShaderSource::Wgsl(kernel.source().into()),
    });
    let constants = spec.constants(kernel);
    device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(&label),
        layout: None,
        module: &module,
        entry_point: Some("main"),
        compilation_options: wgpu::PipelineCompilationOptions {
            constants: &constants,
            ..Default::default()
        },
        cache: None,
    })
}

/// Workgroups for one invocation per grain: (⌈N/64⌉, replicas).
pub fn grain_dispatch(grains: u32, replicas: u32) -> (u32, u32) {
    (grains.div_ceil(GRAIN_WG), replicas)
}

/// Workgroups of [`CELL_WG`] covering `items`, folded into 2D when more
/// than 65535 are needed (the shaders linearise the workgroup id).
pub fn cell_dispatch(items: u32) -> (u32, u32) {
    let groups = items.div_ceil(CELL_WG).max(1);
    let x = groups.min(65_535);
    (x, groups.div_ceil(x))
}
