//! Running the GPU engine: the steps of an interval submitted in command
//! buffers, the interval end's read-back of the sums into the tallies, and
//! the drift removal; failures of the device turned into errors.

use super::layout::*;
use super::pipelines::{self, Kernel};
use super::{GpuEngine, SKIN, TIME_EPS};
use crate::error::{Error, Result};
use crate::observe::Tally;
use crate::scene::BathMode;

impl GpuEngine {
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
    pub(super) fn dispatch(&self, pass: &mut wgpu::ComputePass<'_>, kernel: Kernel, p: usize) {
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

    /// Submits `steps` steps of length `h` (one submission: [`Kernel::Bin`],
    /// each step's [`pipelines::step_kernels`], and [`Kernel::Momentum`]
    /// where the scene can change the total momentum) in command buffers of
    /// `steps_per_command_buffer` steps; the very last one sums the end energy if
    /// `last`. Nothing is read back.
    pub(super) fn submit_steps(&mut self, steps: u64, h: f64, last: bool) {
        if steps == 0 {
            return;
        }
        let su = self.step_uniform(h);
        self.ctx
            .queue
            .write_buffer(&self.bufs.step, 0, bytemuck::bytes_of(&su));
        let mut done = 0u64;
        while done < steps {
            let batch = (steps - done).min(self.steps_per_command_buffer as u64);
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
    /// The body of [`Engine::advance`], run inside an error scope.
    pub(super) fn advance_unguarded(&mut self, until: f64, tallies: &mut [Tally]) -> Result<()> {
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
        let (full, rem) = self.split_span(span);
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
        Self::check_refusals(&clock, until, self.dt, self.params.cap)?;
        self.add_interval(&acc, until, tallies);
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
    /// A span as whole steps of dt and a remainder (0 where the span is a
    /// whole number of steps to within rounding).
    fn split_span(&self, span: f64) -> (u64, f64) {
        let mut full = (span / self.dt).floor() as u64;
        let mut rem = span - full as f64 * self.dt;
        if rem > self.dt * (1.0 - TIME_EPS) {
            full += 1;
            rem = 0.0;
        } else if rem < self.dt * TIME_EPS {
            rem = 0.0;
        }
        (full, rem)
    }

    /// The interval's refusals: a grain too fast for the skin, or a cell's
    /// slots all taken (both mean a contact may have been missed).
    fn check_refusals(clock: &Clock, until: f64, dt: f64, cap: u32) -> Result<()> {
        if clock.too_fast > 0 {
            return Err(Error::Runtime(format!(
                "{} grain-steps exceeded the speed {:.3} (a displacement of {SKIN} d per step) \
                 before t = {until}: contacts may have been missed; lower gpu.dt",
                clock.too_fast,
                SKIN / dt
            )));
        }
        if clock.overflow > 0 {
            return Err(Error::Runtime(format!(
                "{} times a grain found its cell's {} slots taken before t = {until} \
                 (grains overlapping by 0.14 d or more): contacts may have been missed; lower \
                 gpu.dt",
                clock.overflow, cap
            )));
        }
        Ok(())
    }

    /// Adds the interval's accumulated sums (fixed point) to each
    /// replica's tally and to the engine's counts.
    fn add_interval(&mut self, acc: &[i128], until: f64, tallies: &mut [Tally]) {
        let q = self.quantities;
        let fixed = |v: i128| v as f64 / FIXED_SCALE;
        for (r, tally) in tallies.iter_mut().take(self.replicas as usize).enumerate() {
            let a = &acc[r * q..(r + 1) * q];
            tally.duration += until - self.time;
            tally.kinetic_time_integral += fixed(a[Q_KE_INTEGRAL]);
            tally.momentum2_time_integral += fixed(a[Q_P2_INTEGRAL]) * self.grains as f64;
            tally.kinetic_end = fixed(a[Q_KE_END]);
            tally.collisions += a[Q_COLLISIONS] as u64;
            tally.intruder_collisions += a[Q_INTRUDER_HITS] as u64;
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
            self.counts.intruder_collisions += a[Q_INTRUDER_HITS] as u64;
            self.counts.kicks += a[Q_KICKS] as u64;
            self.counts.guarded += a[Q_GUARDED] as u64;
        }
    }

    /// Removes each replica's centre-of-mass velocity on the host, adding the
    /// energy it removes to the tallies; returns the new kinetic energies.
    pub(super) fn remove_drift(&mut self, tallies: &mut [Tally]) -> Vec<f64> {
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

/// Runs `f` inside validation and out-of-memory error scopes of `device`,
/// so that what wgpu would report to its default (panicking) handler comes
/// back as an error naming the step that failed.
pub(super) fn guarded<T>(
    device: &wgpu::Device,
    what: &str,
    f: impl FnOnce() -> Result<T>,
) -> Result<T> {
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
