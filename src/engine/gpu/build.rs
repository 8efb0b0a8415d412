//! Building the GPU engine: its constant parameters, the initial grains,
//! the buffers (laid out as `layout` says; keep in sync with the shaders'
//! bindings, `pipelines::binding`) and each kernel's pipeline.

use super::layout::{self, *};
use super::pipelines::{self, Kernel, Specialisation, binding};
use super::{Bound, DispatchRecord, GpuContext, GpuEngine, SKIN, cell_grid};
use crate::engine::EventCounts;
use crate::engine::init;
use crate::error::Result;
use crate::physics::{Vec2, rng::Streams};
use crate::scene::{BathMode, Scene};
use std::cell::RefCell;
use std::collections::{BTreeMap, HashMap};
use wgpu::util::DeviceExt;

/// Everything the GPU holds. Pairs are indexed by the parity of the step
/// (state, info and counts alternate between steps).
pub(super) struct Buffers {
    pub(super) params: wgpu::Buffer,
    pub(super) step: wgpu::Buffer,
    pub(super) clock: wgpu::Buffer,
    pub(super) intruder_discs: wgpu::Buffer,
    pub(super) state: [wgpu::Buffer; 2],
    pub(super) traj: wgpu::Buffer,
    pub(super) tloc: wgpu::Buffer,
    pub(super) earliest: wgpu::Buffer,
    pub(super) info: [wgpu::Buffer; 2],
    pub(super) counts: [wgpu::Buffer; 2],
    pub(super) slots: wgpu::Buffer,
    pub(super) dirty: wgpu::Buffer,
    pub(super) acc: wgpu::Buffer,
}

impl Buffers {
    /// The buffer at binding `b` for a step of parity `p` (0 or 1), and its
    /// name.
    pub(super) fn at(&self, b: u32, p: usize) -> (&wgpu::Buffer, &'static str) {
        let q = 1 - p;
        match b {
            binding::PARAMS => (&self.params, "params"),
            binding::STEP => (&self.step, "step"),
            binding::CLOCK => (&self.clock, "clock"),
            binding::INTRUDERS => (&self.intruder_discs, "intruder discs"),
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
pub(super) struct Compiled {
    pub(super) pipeline: wgpu::ComputePipeline,
    pub(super) groups: [wgpu::BindGroup; 2],
}

/// Converts a state to the GPU layout, wrapping positions into [0, L) in f32.
pub(super) fn to_grains(pos: &[Vec2], vel: &[Vec2], lx: f32, ly: f32) -> Vec<Grain> {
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
pub(super) fn kinetic(grains: &[Grain]) -> f64 {
    grains
        .iter()
        .map(|g| 0.5 * ((g[2] as f64).powi(2) + (g[3] as f64).powi(2)))
        .sum()
}

/// Decodes the words of the accumulator buffer (see [`decode96`]).
pub(super) fn decode_accumulators(bytes: &[u8]) -> Vec<i128> {
    let words: Vec<u32> = bytes
        .chunks_exact(4)
        .map(|w| u32::from_le_bytes([w[0], w[1], w[2], w[3]]))
        .collect();
    words.chunks(ACC_WORDS).map(decode96).collect()
}

/// Decodes a 96-bit two's-complement accumulator.
pub(super) fn decode96(w: &[u32]) -> i128 {
    let raw = (w[0] as u128) | ((w[1] as u128) << 32) | ((w[2] as u128) << 64);
    if w[2] & 0x8000_0000 != 0 {
        raw as i128 - (1i128 << 96)
    } else {
        raw as i128
    }
}

impl GpuEngine {
    /// Builds the engine for a checked scene: its parameters, the initial
    /// grains of every replica, the buffers, and each kernel's pipeline and
    /// bindings.
    pub(super) fn build(scene: &Scene, ctx: GpuContext) -> Result<Self> {
        let (params, intruder_discs) = parameters(scene);
        let intruders = scene.intruders.len();
        let quantities = layout::quantities(intruders);
        let momentum = scene.bath.is_some() || intruders > 0;
        let (grains, kin) = initial_grains(scene, params.lx, params.ly)?;
        let bufs = buffers(&ctx.device, &params, &intruder_discs, &grains, quantities);
        let spec = Specialisation {
            quantities: quantities as u32,
            intruders: intruders as u32,
            elastic: scene.restitution >= 1.0,
            bath: scene.bath.is_some(),
            white: scene.gpu.bath_mode == BathMode::White,
            momentum,
        };
        let (kernels, bound) = compile(&ctx.device, &bufs, &spec);
        let mut engine = GpuEngine {
            ctx,
            bufs,
            kernels,
            bound,
            record: RefCell::new(DispatchRecord::default()),
            spec,
            grains: params.grains,
            replicas: params.replicas,
            params,
            intruder_discs,
            intruders,
            quantities,
            momentum,
            dt: scene.gpu.dt,
            bath: scene.bath,
            bath_mode: scene.gpu.bath_mode,
            steps_per_command_buffer: scene.gpu.steps_per_command_buffer,
            time: 0.0,
            step: 0,
            kinetic: kin,
            counts: EventCounts::default(),
        };
        engine.kinetic = engine.measure_kinetic();
        Ok(engine)
    }
}

/// The kernels' constant parameters and intruders for `scene`.
fn parameters(scene: &Scene) -> (Params, IntruderDiscs) {
    let (n, k) = (scene.grains as u32, scene.replicas);
    let (lx, ly) = (scene.lx as f32, scene.ly as f32);
    let (nx, ny) = cell_grid(scene.lx, scene.ly);
    let cells = nx * ny;
    let cap = cell_capacity(scene.lx / nx as f64, scene.ly / ny as f64);
    let key = Streams::new(scene.seed).key();
    let params = Params {
        grains: n,
        replicas: k,
        nx,
        ny,
        cells,
        // Within 32 bits: GpuEngine::check.
        total_cells: cells * k,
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
    let mut intruder_discs = IntruderDiscs {
        w: [[0.0; 4]; MAX_INTRUDERS],
    };
    for (w, i) in intruder_discs.w.iter_mut().zip(&scene.intruders) {
        let s = 0.5 * (i.diameter + 1.0);
        *w = [i.x as f32, i.y as f32, s as f32, (s * s) as f32];
    }
    (params, intruder_discs)
}

/// Every replica's initial grains (replica-major) and kinetic energies.
fn initial_grains(scene: &Scene, lx: f32, ly: f32) -> Result<(Vec<Grain>, Vec<f64>)> {
    let k = scene.replicas;
    let mut grains: Vec<Grain> = Vec::with_capacity(scene.grains * k as usize);
    let mut kin = Vec::with_capacity(k as usize);
    for r in 0..k {
        let st = init::initial_state(scene, r)?;
        let g = to_grains(&st.positions, &st.velocities, lx, ly);
        kin.push(kinetic(&g));
        grains.extend(g);
    }
    Ok((grains, kin))
}

/// The engine's buffers, sized from `layout` (DEVICE_BYTES_PER_GRAIN and
/// device_bytes_per_cell count the same), the first state holding `grains`.
fn buffers(
    d: &wgpu::Device,
    params: &Params,
    intruder_discs: &IntruderDiscs,
    grains: &[Grain],
    quantities: usize,
) -> Buffers {
    let storage =
        wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::COPY_SRC;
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
    let k = params.replicas as u64;
    let ng = params.grains as u64 * k;
    let tc = params.total_cells as u64;
    let empty_step = StepUniform {
        h: 0.0,
        kick_sigma: 0.0,
        kick_prob: 0.0,
        kick_mean: 0.0,
    };
    Buffers {
        params: init_buf("params", bytemuck::bytes_of(params), uniform),
        step: init_buf("step", bytemuck::bytes_of(&empty_step), uniform),
        clock: zeroed("clock", std::mem::size_of::<Clock>() as u64),
        intruder_discs: init_buf(
            "intruder discs",
            bytemuck::bytes_of(intruder_discs),
            uniform,
        ),
        state: [
            init_buf("state0", bytemuck::cast_slice(grains), storage),
            zeroed("state1", ng * 16),
        ],
        traj: zeroed("traj", ng * 16),
        tloc: zeroed("tloc", ng * 4),
        earliest: zeroed("earliest", ng * 8),
        info: [zeroed("info0", ng * 4), zeroed("info1", ng * 4)],
        counts: [zeroed("counts0", tc * 4), zeroed("counts1", tc * 4)],
        slots: zeroed("slots", tc * 4 * params.cap as u64),
        dirty: zeroed("dirty", tc * 4),
        acc: zeroed("acc", k * (quantities as u64) * (ACC_WORDS as u64) * 4),
    }
}

/// Every kernel's pipeline, specialised, with its bind groups for both step
/// parities, and what each binds (for the cost model's checks).
fn compile(
    d: &wgpu::Device,
    bufs: &Buffers,
    spec: &Specialisation,
) -> (HashMap<Kernel, Compiled>, BTreeMap<Kernel, Vec<Bound>>) {
    let mut kernels = HashMap::new();
    let mut bound = BTreeMap::new();
    for kernel in Kernel::ALL {
        let pipeline = pipelines::create(d, kernel, spec);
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
        let binds = kernel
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
            .collect();
        bound.insert(kernel, binds);
        kernels.insert(kernel, Compiled { pipeline, groups });
    }
    (kernels, bound)
}
