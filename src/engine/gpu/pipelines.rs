//! Compute pipelines: each kernel's WGSL source (its file in `shaders/` after
//! the shared includes it needs, concatenated here), the override constants
//! that remove what a scene does not need, the binding numbers each kernel
//! uses, the kernels of a step and of an interval, and dispatch sizes.

use super::layout::GRAIN_WG;

const COMMON: &str = include_str!("../../../shaders/common.wgsl");
const PHILOX: &str = include_str!("../../../shaders/philox.wgsl");
const ACCUM: &str = include_str!("../../../shaders/accum.wgsl");
const CONTACTS: &str = include_str!("../../../shaders/contacts.wgsl");
const KICK: &str = include_str!("../../../shaders/kick.wgsl");

/// The kernels of the engine (and two test kernels).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Kernel {
    /// Start of a submission: the first step's kicks and cell list
    /// (shaders/bin.wgsl).
    Bin,
    /// Earliest contacts from the state, round 1 (shaders/search1.wgsl).
    Search1,
    /// Round 1's mutual earliest contacts made (shaders/resolve1.wgsl), and
    /// the last step's momentum folded.
    Resolve1,
    /// Earliest contacts after round 1, where lines changed nearby
    /// (shaders/search2.wgsl).
    Search2,
    /// Round 2's contacts and the end of a step that another step of the
    /// submission follows: the next step's cell list and kicks
    /// (shaders/finish.wgsl with NEXT).
    FinishNext,
    /// Round 2's contacts and the end of a submission's last step.
    Finish,
    /// [`Kernel::Finish`] that also sums the end-of-interval energy.
    FinishLast,
    /// The submission's last |P|²·h per replica (shaders/momentum.wgsl).
    Momentum,
    /// Kinetic energy of the state (shaders/energy.wgsl).
    Energy,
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
    /// `IntruderDiscs` uniform.
    pub const INTRUDERS: u32 = 3;
    /// Grain state at the start of the step.
    pub const STATE: u32 = 4;
    /// Lines of the grains a contact of round 1 moved.
    pub const TRAJ: u32 = 5;
    /// Grain state at the end of the step (the other state buffer).
    pub const STATE_OUT: u32 = 6;
    /// Per-cell counts of the step's cell list.
    pub const COUNTS: u32 = 7;
    /// Per-cell counts of the next step's cell list.
    pub const COUNTS_NEXT: u32 = 8;
    /// Grain indices by cell, `Params::cap` per cell.
    pub const SLOTS: u32 = 11;
    /// 96-bit accumulators.
    pub const ACC: u32 = 12;
    /// Local time of each moved grain's line.
    pub const TLOC: u32 = 13;
    /// Earliest contact (time bits, partner) of each grain.
    pub const EARLIEST: u32 = 14;
    /// Each grain's cell in the step's cell list, and the MOVED flag.
    pub const INFO: u32 = 15;
    /// Each grain's cell in the next step's cell list.
    pub const INFO_NEXT: u32 = 16;
    /// Per-cell mark: a grain of the cell moved in round 1.
    pub const DIRTY: u32 = 17;
}

impl Kernel {
    /// Every kernel, in a fixed order.
    pub const ALL: [Kernel; 11] = [
        Kernel::Bin,
        Kernel::Search1,
        Kernel::Resolve1,
        Kernel::Search2,
        Kernel::FinishNext,
        Kernel::Finish,
        Kernel::FinishLast,
        Kernel::Momentum,
        Kernel::Energy,
        Kernel::PhiloxTest,
        Kernel::AccumTest,
    ];

    /// The kernel's full WGSL source: includes, then its own file.
    pub fn source(self) -> String {
        use Kernel::*;
        let (includes, own): (&[&str], &str) = match self {
            Bin => (
                &[COMMON, PHILOX, ACCUM, KICK],
                include_str!("../../../shaders/bin.wgsl"),
            ),
            Search1 => (
                &[COMMON, ACCUM, CONTACTS],
                include_str!("../../../shaders/search1.wgsl"),
            ),
            Resolve1 => (
                &[COMMON, ACCUM, CONTACTS],
                include_str!("../../../shaders/resolve1.wgsl"),
            ),
            Search2 => (
                &[COMMON, ACCUM, CONTACTS],
                include_str!("../../../shaders/search2.wgsl"),
            ),
            FinishNext | Finish | FinishLast => (
                &[COMMON, PHILOX, ACCUM, CONTACTS, KICK],
                include_str!("../../../shaders/finish.wgsl"),
            ),
            Momentum => (
                &[COMMON, ACCUM],
                include_str!("../../../shaders/momentum.wgsl"),
            ),
            Energy => (
                &[COMMON, ACCUM],
                include_str!("../../../shaders/energy.wgsl"),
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

    /// The bindings the kernel's shader uses (its default layout's entries),
    /// in ascending order.
    pub fn bindings(self) -> &'static [u32] {
        use Kernel::*;
        use binding::*;
        match self {
            Bin => &[PARAMS, STEP, CLOCK, STATE, COUNTS, SLOTS, ACC, INFO],
            Search1 => &[
                PARAMS, STEP, CLOCK, INTRUDERS, STATE, COUNTS, SLOTS, EARLIEST,
            ],
            Resolve1 => &[
                PARAMS, STEP, INTRUDERS, STATE, TRAJ, ACC, TLOC, EARLIEST, INFO, DIRTY,
            ],
            Search2 => &[
                PARAMS, STEP, INTRUDERS, STATE, TRAJ, COUNTS, SLOTS, TLOC, EARLIEST, INFO, DIRTY,
            ],
            FinishNext | Finish | FinishLast => &[
                PARAMS,
                STEP,
                CLOCK,
                INTRUDERS,
                STATE,
                TRAJ,
                STATE_OUT,
                COUNTS,
                COUNTS_NEXT,
                SLOTS,
                ACC,
                EARLIEST,
                INFO,
                INFO_NEXT,
                DIRTY,
            ],
            Momentum => &[PARAMS, STEP, ACC],
            Energy | AccumTest => &[PARAMS, STATE, ACC],
            PhiloxTest => &[PARAMS, STATE],
        }
    }

    /// Whether the kernel ends a step (and writes the other state buffer).
    pub fn ends_step(self) -> bool {
        matches!(
            self,
            Kernel::FinishNext | Kernel::Finish | Kernel::FinishLast
        )
    }
}

/// What the override constants are set from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Specialisation {
    /// Accumulated quantities (14 + 2 × intruders, see layout::quantities).
    pub quantities: u32,
    /// Intruders.
    pub intruders: u32,
    /// α = 1: no dissipation terms, no collapse guard.
    pub elastic: bool,
    /// The scene has a bath: kicks are compiled in.
    pub bath: bool,
    /// White-noise bath (else Poisson).
    pub white: bool,
    /// The total momentum can change (a bath or intruders), so the finish
    /// kernel sums Σv and the resolve and momentum kernels fold |P|².
    pub momentum: bool,
}

impl Specialisation {
    /// The override constants of `kernel` (only those its shader declares).
    pub fn constants(&self, kernel: Kernel) -> Vec<(&'static str, f64)> {
        use Kernel::*;
        let b = |x: bool| x as u32 as f64;
        let q = ("QUANTITIES", self.quantities as f64);
        let contacts = [
            ("INTRUDERS", self.intruders as f64),
            ("ELASTIC", b(self.elastic)),
        ];
        let kick = [("BATH", b(self.bath)), ("WHITE", b(self.white))];
        match kernel {
            Bin => vec![q, kick[0], kick[1]],
            Search1 | Search2 => vec![q, contacts[0], contacts[1]],
            Resolve1 => vec![q, contacts[0], contacts[1], ("MOMENTUM", b(self.momentum))],
            FinishNext | Finish | FinishLast => vec![
                q,
                contacts[0],
                contacts[1],
                kick[0],
                kick[1],
                ("NEXT", b(kernel == FinishNext)),
                ("LAST", b(kernel == FinishLast)),
                ("MOMENTUM", b(self.momentum)),
            ],
            Momentum | Energy | AccumTest => vec![q],
            PhiloxTest => Vec::new(),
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

/// The kernels of one step, in order: two rounds of search and resolution,
/// the second resolution fused with the end of the step. `final_step`: the
/// last step of a submission (no next step to bin and kick); `last`: it
/// also ends an interval.
pub fn step_kernels(final_step: bool, last: bool) -> [Kernel; 4] {
    let finish = match (final_step, last) {
        (false, _) => Kernel::FinishNext,
        (true, false) => Kernel::Finish,
        (true, true) => Kernel::FinishLast,
    };
    [Kernel::Search1, Kernel::Resolve1, Kernel::Search2, finish]
}

/// Invocations per replica of a per-grain kernel: one per grain, and for
/// the finish kernels at least one per cell (each clears its cell's count).
pub fn invocations(kernel: Kernel, grains: u32, cells: u32) -> u32 {
    if kernel.ends_step() {
        grains.max(cells)
    } else {
        grains
    }
}

/// Workgroups of [`GRAIN_WG`] for `items` invocations per replica and
/// `replicas` replicas: (x, y, replicas), x·y ≥ ⌈items/64⌉, folded into y
/// when more than 65535 are needed (the shaders linearise (x, y)).
pub fn grain_dispatch(items: u32, replicas: u32) -> (u32, u32, u32) {
    let groups = items.div_ceil(GRAIN_WG).max(1);
    let x = groups.min(65_535);
    (x, groups.div_ceil(x), replicas)
}
