//! The cost model of the GPU engine: the bytes each kernel reads and writes
//! per grain, the dispatches per step and per submission, and the bound on
//! grain-steps per second they imply for a memory bandwidth and a dispatch
//! overhead.
//!
//! Bytes are the compulsory memory traffic: every element a kernel touches,
//! counted once per dispatch, as if the caches held whatever a kernel reads
//! twice within a dispatch (the neighbours' states and cells a contact
//! search gathers: each grain's state is read by the ~7 grains around it, at
//! n = 0.366 d⁻², but costs its 16 B once). Cell buffers are counted per
//! cell, c cells per grain (c = 1/(n·s²), s ≥ 1.5 d the cell side: 1.21 at
//! n = 0.366 d⁻²), and a cell's slots as one 32-byte sector, the unit of a
//! GPU's memory transactions. A grain that a contact of round 1 moved
//! (about ν·h of the grains in a step, 0.006 for paper-l60 at dt = 0.002
//! t0) costs more, and so does a grain near one (round 2 searches again
//! there); [`Load`] says how many there are. Uniforms cost nothing per
//! grain. The accumulators cost one 12-byte atomic add per quantity and
//! workgroup of 64.
//!
//! The bound assumes the kernels run at the memory bandwidth B and that each
//! dispatch adds a fixed overhead t_d (launch and the barrier between
//! dependent dispatches): a step of G grains (all replicas) takes at least
//! G·b/B + d·t_d for b bytes per grain-step and d dispatches per step.
//!
//! The model states which buffers each kernel binds and how large each
//! buffer is; tests/gpu_cost_model.rs checks both, and the dispatch counts,
//! against what the engine records ([`super::GpuEngine::bound`],
//! [`super::GpuEngine::record`]), and that the table in docs/gpu-engine.md
//! is [`markdown_table`]'s.

use super::layout::{
    ACC_WORDS, Clock, GRAIN_WG, IntruderDiscs, Params, StepUniform, cell_capacity,
};
use super::pipelines::{Kernel, binding::*};
use crate::scene::Scene;
use std::collections::BTreeMap;

/// What a buffer's elements are counted per.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Per {
    /// One element per grain (all replicas).
    Grain,
    /// One element per cell (all replicas).
    Cell,
    /// One element per slot of a cell (all replicas).
    Slot,
    /// One element per accumulated quantity and replica.
    Quantity,
    /// A single element (uniforms, the clock).
    Fixed,
}

/// A GPU's memory transaction (bytes): a cell's slots are read or written
/// as one sector (a cell rarely holds more than 8 grains).
pub const SECTOR: u64 = 32;

/// Bytes one access of a kernel moves per unit: an element, or a sector of
/// slots.
pub fn access_bytes(b: u32) -> u64 {
    if b == SLOTS { SECTOR } else { element(b).1 }
}

/// How a buffer is counted, and the bytes of one element.
pub fn element(b: u32) -> (Per, u64) {
    let fixed = |n: usize| (Per::Fixed, n as u64);
    match b {
        PARAMS => fixed(std::mem::size_of::<Params>()),
        STEP => fixed(std::mem::size_of::<StepUniform>()),
        CLOCK => fixed(std::mem::size_of::<Clock>()),
        INTRUDERS => fixed(std::mem::size_of::<IntruderDiscs>()),
        STATE | TRAJ | STATE_OUT => (Per::Grain, 16),
        TLOC | INFO | INFO_NEXT => (Per::Grain, 4),
        EARLIEST => (Per::Grain, 8),
        COUNTS | COUNTS_NEXT | DIRTY => (Per::Cell, 4),
        SLOTS => (Per::Slot, 4),
        ACC => (Per::Quantity, 4 * ACC_WORDS as u64),
        _ => unreachable!("binding {b} is not used"),
    }
}

/// What an access is counted per.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unit {
    /// Per grain.
    Grain,
    /// Per cell (c per grain).
    Cell,
    /// Per workgroup of [`GRAIN_WG`] grains.
    Workgroup,
    /// Per replica.
    Replica,
    /// Nothing per grain (uniforms, the clock).
    None,
}

/// When an access happens.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum When {
    /// Every dispatch.
    Always,
    /// Where the scene has a bath.
    Bath,
    /// Where the total momentum can change (a bath or intruders).
    Momentum,
    /// For a grain that a contact of round 1 moved.
    Moved,
    /// For a grain near one that moved (round 2 searches again).
    Near,
}

/// One access of a kernel to a binding: elements read and written per unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Access {
    /// The binding.
    pub binding: u32,
    /// Elements read per unit.
    pub read: f64,
    /// Elements written per unit.
    pub write: f64,
    /// The unit.
    pub unit: Unit,
    /// When.
    pub when: When,
}

const fn a(binding: u32, read: f64, write: f64, unit: Unit, when: When) -> Access {
    Access {
        binding,
        read,
        write,
        unit,
        when,
    }
}

const fn uniform(binding: u32) -> Access {
    a(binding, 0.0, 0.0, Unit::None, When::Always)
}

use Unit::{Cell, Grain, Workgroup};
use When::{Always, Bath, Moved, Near};

/// The contact search's reads (round 1, or round 2 where it searches).
const fn search(when: When) -> [Access; 4] {
    [
        a(STATE, 1.0, 0.0, Grain, when),
        a(COUNTS, 1.0, 0.0, Cell, when),
        a(SLOTS, 1.0, 0.0, Cell, when),
        a(EARLIEST, 0.0, 1.0, Grain, when),
    ]
}

/// Each kernel's accesses: every binding it holds appears at least once.
/// Accumulator flushes count the quantities a workgroup without contacts
/// adds (a contact adds up to six more, counted per moved grain).
pub fn accesses(kernel: Kernel) -> Vec<Access> {
    use Kernel::*;
    let mut v = Vec::new();
    match kernel {
        Bin => v.extend([
            uniform(PARAMS),
            uniform(STEP),
            uniform(CLOCK),
            a(STATE, 1.0, 0.0, Grain, Always),
            a(STATE, 0.0, 1.0, Grain, Bath),
            // An atomic add: the count is read and written.
            a(COUNTS, 1.0, 1.0, Cell, Always),
            a(SLOTS, 0.0, 1.0, Cell, Always),
            a(INFO, 0.0, 1.0, Grain, Always),
            // Injected energy and kicks.
            a(ACC, 2.0, 2.0, Workgroup, Bath),
        ]),
        Search1 => {
            v.extend([
                uniform(PARAMS),
                uniform(STEP),
                uniform(CLOCK),
                uniform(INTRUDERS),
            ]);
            v.extend(search(Always));
        }
        Resolve1 => v.extend([
            uniform(PARAMS),
            uniform(STEP),
            uniform(INTRUDERS),
            a(EARLIEST, 1.0, 0.0, Grain, Always),
            // The grain's and its partner's state and the partner's earliest.
            a(STATE, 2.0, 0.0, Grain, Moved),
            a(EARLIEST, 1.0, 0.0, Grain, Moved),
            a(TRAJ, 0.0, 1.0, Grain, Moved),
            a(TLOC, 0.0, 1.0, Grain, Moved),
            a(INFO, 1.0, 1.0, Grain, Moved),
            a(DIRTY, 0.0, 1.0, Grain, Moved),
            a(ACC, 6.0, 6.0, Grain, Moved),
        ]),
        Search2 => {
            v.extend([
                uniform(PARAMS),
                uniform(STEP),
                uniform(INTRUDERS),
                a(INFO, 1.0, 0.0, Grain, Always),
                a(DIRTY, 1.0, 0.0, Cell, Always),
                a(TRAJ, 1.0, 0.0, Grain, Near),
                a(TLOC, 1.0, 0.0, Grain, Near),
            ]);
            v.extend(search(Near));
        }
        FinishNext | Finish | FinishLast => {
            v.extend([
                uniform(PARAMS),
                uniform(STEP),
                uniform(CLOCK),
                uniform(INTRUDERS),
                a(STATE, 1.0, 0.0, Grain, Always),
                a(INFO, 1.0, 0.0, Grain, Always),
                a(EARLIEST, 1.0, 0.0, Grain, Always),
                a(STATE_OUT, 0.0, 1.0, Grain, Always),
                // This step's counts cleared.
                a(COUNTS, 0.0, 1.0, Cell, Always),
                // ∫E dt.
                a(ACC, 1.0, 1.0, Workgroup, Always),
                a(ACC, 2.0, 2.0, Workgroup, When::Momentum),
                // The grain's and its partner's lines, the partner's info
                // and earliest, and the mark of the grain's cell cleared.
                a(TRAJ, 2.0, 0.0, Grain, Moved),
                a(INFO, 1.0, 0.0, Grain, Moved),
                a(EARLIEST, 1.0, 0.0, Grain, Moved),
                a(DIRTY, 0.0, 1.0, Grain, Moved),
                a(ACC, 6.0, 6.0, Grain, Moved),
            ]);
            if kernel == FinishNext {
                v.extend([
                    a(COUNTS_NEXT, 1.0, 1.0, Cell, Always),
                    a(SLOTS, 0.0, 1.0, Cell, Always),
                    a(INFO_NEXT, 0.0, 1.0, Grain, Always),
                ]);
            } else {
                // Bound, not used (the same bind group layout).
                v.extend([
                    a(COUNTS_NEXT, 0.0, 0.0, Cell, Always),
                    a(SLOTS, 0.0, 0.0, Cell, Always),
                    a(INFO_NEXT, 0.0, 0.0, Grain, Always),
                ]);
            }
            if kernel == FinishLast {
                v.push(a(ACC, 1.0, 1.0, Workgroup, Always));
            }
        }
        Momentum => v.extend([
            uniform(PARAMS),
            uniform(STEP),
            a(ACC, 3.0, 3.0, Unit::Replica, Always),
        ]),
        Energy => v.extend([
            uniform(PARAMS),
            a(STATE, 1.0, 0.0, Grain, Always),
            a(ACC, 1.0, 1.0, Workgroup, Always),
        ]),
        PhiloxTest => v.extend([uniform(PARAMS), a(STATE, 1.0, 1.0, Grain, Always)]),
        AccumTest => v.extend([
            uniform(PARAMS),
            a(STATE, 1.0, 0.0, Grain, Always),
            a(ACC, 1.0, 1.0, Workgroup, Always),
        ]),
    }
    v
}

/// The bindings the model charges `kernel` for, ascending and distinct.
pub fn model_bindings(kernel: Kernel) -> Vec<u32> {
    let mut b: Vec<u32> = accesses(kernel).iter().map(|x| x.binding).collect();
    b.sort_unstable();
    b.dedup();
    b
}

/// The sizes and specialisation the model needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Config {
    /// Grains per replica.
    pub grains: u64,
    /// Replicas.
    pub replicas: u64,
    /// Cells per replica.
    pub cells: u64,
    /// Slots per cell.
    pub cap: u64,
    /// Accumulated quantities per replica.
    pub quantities: u64,
    /// Intruders.
    pub intruders: u32,
    /// A bath.
    pub bath: bool,
    /// α = 1.
    pub elastic: bool,
    /// The total momentum can change.
    pub momentum: bool,
}

impl Config {
    /// The model's configuration for a scene (no device needed).
    pub fn of(scene: &Scene) -> Config {
        let (nx, ny) = super::cell_grid(scene.lx, scene.ly);
        let intruders = scene.intruders.len();
        Config {
            grains: scene.grains as u64,
            replicas: scene.replicas as u64,
            cells: nx as u64 * ny as u64,
            cap: cell_capacity(scene.lx / nx as f64, scene.ly / ny as f64) as u64,
            quantities: super::layout::quantities(intruders) as u64,
            intruders: intruders as u32,
            bath: scene.bath.is_some(),
            elastic: scene.restitution >= 1.0,
            momentum: scene.bath.is_some() || intruders > 0,
        }
    }

    /// Cells per grain.
    pub fn cells_per_grain(&self) -> f64 {
        self.cells as f64 / self.grains as f64
    }

    /// Bytes of the buffer at binding `b`.
    pub fn buffer_bytes(&self, b: u32) -> u64 {
        let (per, bytes) = element(b);
        bytes
            * match per {
                Per::Grain => self.grains * self.replicas,
                Per::Cell => self.cells * self.replicas,
                Per::Slot => self.cells * self.replicas * self.cap,
                Per::Quantity => self.quantities * self.replicas,
                Per::Fixed => 1,
            }
    }

    /// Invocations (all replicas) a dispatch of `kernel` runs: whole
    /// workgroups of [`GRAIN_WG`] over one invocation per grain (per cell
    /// too for the finish kernels), or per replica for the momentum kernel.
    pub fn invocations(&self, kernel: Kernel) -> u64 {
        let wg = GRAIN_WG as u64;
        match kernel {
            Kernel::Momentum => self.replicas.div_ceil(wg) * wg,
            Kernel::PhiloxTest => self.grains.div_ceil(wg) * wg,
            k => {
                let items = if k.ends_step() {
                    self.grains.max(self.cells)
                } else {
                    self.grains
                };
                items.div_ceil(wg) * wg * self.replicas
            }
        }
    }
}

/// How many grains take the conditional paths in a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Load {
    /// Fraction of the grains that a contact of round 1 moves (about the
    /// contacts per grain and step, ν·h).
    pub moved: f64,
    /// Fraction of the grains with a moved grain in their 3×3 cells (about
    /// 9·moved·(grains per cell)).
    pub near: f64,
}

impl Load {
    /// No contacts: the floor of the cost.
    pub const NONE: Load = Load {
        moved: 0.0,
        near: 0.0,
    };

    /// The load at `contacts` contacts per grain and step in `config`.
    pub fn at(config: &Config, contacts: f64) -> Load {
        let per_cell = 1.0 / config.cells_per_grain();
        Load {
            moved: contacts,
            near: (9.0 * per_cell * contacts).min(1.0),
        }
    }
}

/// Bytes read and written per grain (all replicas) by one dispatch.
pub fn kernel_bytes(kernel: Kernel, config: &Config, load: &Load) -> (f64, f64) {
    let c = config.cells_per_grain();
    let (mut r, mut w) = (0.0, 0.0);
    for x in accesses(kernel) {
        let unit = match x.unit {
            Unit::Grain => 1.0,
            Unit::Cell => c,
            Unit::Workgroup => 1.0 / GRAIN_WG as f64,
            Unit::Replica => 1.0 / config.grains as f64,
            Unit::None => 0.0,
        };
        let when = match x.when {
            When::Always => 1.0,
            When::Bath => config.bath as u8 as f64,
            When::Momentum => config.momentum as u8 as f64,
            When::Moved => load.moved,
            When::Near => load.near,
        };
        let bytes = access_bytes(x.binding) as f64 * unit * when;
        r += x.read * bytes;
        w += x.write * bytes;
    }
    (r, w)
}

/// The kernels the model says a step dispatches (not the last of a
/// submission), and those a submission adds.
pub fn model_dispatches(config: &Config) -> (Vec<Kernel>, Vec<Kernel>) {
    let step = vec![
        Kernel::Search1,
        Kernel::Resolve1,
        Kernel::Search2,
        Kernel::FinishNext,
    ];
    let mut sub = vec![Kernel::Bin];
    if config.momentum {
        sub.push(Kernel::Momentum);
    }
    (step, sub)
}

/// The dispatches of each kernel that the model expects for submissions of
/// the given numbers of steps, each ending an interval if its flag is set:
/// per step a search, a resolve and a search kernel and a finish kernel
/// (the next step's cell list and kicks in all but a submission's last),
/// and per submission a bin kernel and, where the momentum can change, a
/// momentum kernel.
pub fn expected_dispatches(config: &Config, submissions: &[(u64, bool)]) -> BTreeMap<Kernel, u64> {
    let mut m = BTreeMap::new();
    let mut add = |k: Kernel, n: u64| {
        if n > 0 {
            *m.entry(k).or_insert(0) += n;
        }
    };
    for &(steps, last) in submissions {
        if steps == 0 {
            continue;
        }
        add(Kernel::Bin, 1);
        for k in [Kernel::Search1, Kernel::Resolve1, Kernel::Search2] {
            add(k, steps);
        }
        add(Kernel::FinishNext, steps - 1);
        add(
            if last {
                Kernel::FinishLast
            } else {
                Kernel::Finish
            },
            1,
        );
        add(Kernel::Momentum, config.momentum as u64);
    }
    m
}

/// The cost of a step, averaged over a submission of `steps` steps.
#[derive(Debug, Clone, PartialEq)]
pub struct StepCost {
    /// Each kernel's (read, written) bytes per grain and step.
    pub kernels: Vec<(Kernel, f64, f64)>,
    /// Bytes per grain-step, all kernels.
    pub bytes: f64,
    /// Dispatches per step.
    pub dispatches: f64,
}

/// The cost of a step in a submission of `steps` steps (the submission's
/// own kernels shared among its steps; its last step's finish kernel
/// counted as the others').
pub fn step_cost(config: &Config, load: &Load, steps: u64) -> StepCost {
    let (step, sub) = model_dispatches(config);
    let share = 1.0 / steps as f64;
    let mut kernels = Vec::new();
    for &k in &step {
        let (r, w) = kernel_bytes(k, config, load);
        kernels.push((k, r, w));
    }
    for &k in &sub {
        let (r, w) = kernel_bytes(k, config, load);
        kernels.push((k, r * share, w * share));
    }
    StepCost {
        bytes: kernels.iter().map(|k| k.1 + k.2).sum(),
        dispatches: step.len() as f64 + sub.len() as f64 * share,
        kernels,
    }
}

/// Upper bound on grain-steps per second for `grains` grains in all (every
/// replica) at bandwidth `bandwidth` (bytes/s) and `overhead` seconds per
/// dispatch.
pub fn bound(cost: &StepCost, grains: f64, bandwidth: f64, overhead: f64) -> f64 {
    grains / (grains * cost.bytes / bandwidth + cost.dispatches * overhead)
}

/// H100 SXM memory bandwidth (bytes/s).
pub const H100_BANDWIDTH: f64 = 3.35e12;
/// Dispatch overhead assumed in the table (s): launch and barrier of a
/// dependent compute dispatch, a few µs on current GPUs;
/// scripts/device-bench.sh measures it.
pub const DISPATCH_OVERHEAD: f64 = 2e-6;

/// The scenes of the table: n = 0.366 d⁻² at L = 60 d (paper-l60's
/// density), with each effect a scene may call for.
fn table_config(bath: bool, intruders: u32, elastic: bool) -> Config {
    // 1 281 grains, 40 × 40 cells at L = 60 d.
    Config {
        grains: 1281,
        replicas: 1,
        cells: 1600,
        cap: super::layout::CELL_CAP as u64,
        quantities: super::layout::quantities(intruders as usize) as u64,
        intruders,
        bath,
        elastic,
        momentum: bath || intruders > 0,
    }
}

/// The table of docs/gpu-engine.md: per specialisation, the bytes per
/// grain-step of each kernel (no contacts, submissions of 256 steps), the
/// dispatches per step and the bounds at the H100's bandwidth.
pub fn markdown_table() -> String {
    let mut s = String::new();
    s.push_str(
        "| bath | intruders | α | S1 | R1 | S2 | F | bin + momentum | B/grain-step | dispatches/step | bound at 3.35 TB/s | at 2 µs/dispatch: N = 10⁴ | 10⁵ | 10⁶ | 10⁷ |\n",
    );
    s.push_str("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
    let sci = |x: f64| {
        let e = x.log10().floor() as i32;
        format!("{:.1}·10^{e}", x / 10f64.powi(e))
    };
    for (bath, intruders, elastic) in [
        (false, 0, true),
        (false, 0, false),
        (false, 2, true),
        (true, 0, false),
        (true, 2, false),
    ] {
        let cfg = table_config(bath, intruders, elastic);
        let cost = step_cost(&cfg, &Load::NONE, 256);
        let k = |i: usize| cost.kernels[i].1 + cost.kernels[i].2;
        let sub: f64 = (4..cost.kernels.len()).map(k).sum();
        let bw = bound(&cost, 1e12, H100_BANDWIDTH, 0.0);
        let at = |n: f64| sci(bound(&cost, n, H100_BANDWIDTH, DISPATCH_OVERHEAD));
        s.push_str(&format!(
            "| {} | {} | {} | {:.0} | {:.0} | {:.0} | {:.0} | {:.1} | {:.0} | {:.3} | {} | {} | {} | {} | {} |\n",
            if bath { "yes" } else { "no" },
            intruders,
            if elastic { "1" } else { "< 1" },
            k(0),
            k(1),
            k(2),
            k(3),
            sub,
            cost.bytes,
            cost.dispatches,
            sci(bw),
            at(1e4),
            at(1e5),
            at(1e6),
            at(1e7),
        ));
    }
    s
}
