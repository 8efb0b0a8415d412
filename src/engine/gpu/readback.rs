//! Reading the GPU engine's buffers back to the host, and writing them: the
//! grains, the cell lists, the accumulators and the clock (for the run
//! loop, snapshots and the tests of single kernels against their twins).

use super::build::decode_accumulators;
use super::layout::*;
use super::pipelines::Kernel;
use super::{CellList, GpuEngine};

impl GpuEngine {
    /// Reads `size` bytes of `buffer` back to the host (waits for the GPU).
    pub(super) fn read(&self, buffer: &wgpu::Buffer, size: u64) -> Vec<u8> {
        self.read_many(&[(buffer, size)]).pop().unwrap()
    }

    /// Reads the first bytes of several buffers back to the host in one
    /// copy and one wait (sizes multiples of 4).
    pub(super) fn read_many(&self, parts: &[(&wgpu::Buffer, u64)]) -> Vec<Vec<u8>> {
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

    pub(super) fn grain_bytes(&self) -> u64 {
        self.grains as u64 * self.replicas as u64 * 16
    }

    /// The parity of the step about to be taken (which buffer of each pair
    /// holds the current state, info words and cell counts).
    pub(super) fn parity(&self) -> usize {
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
    pub(super) fn measure_kinetic(&mut self) -> Vec<f64> {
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

    pub(super) fn acc_bytes(&self) -> u64 {
        (self.replicas as u64) * (self.quantities as u64) * (ACC_WORDS as u64) * 4
    }

    /// The accumulators and the clock in one read-back (the end of an
    /// interval).
    pub(super) fn read_interval_end(&self) -> (Vec<i128>, Clock) {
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

    pub(super) fn write_clock(&self, step: u64) {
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
}
