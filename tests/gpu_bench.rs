//! Throughput of the GPU engine on the elastic gas at n = 0.366 for
//! N = 10³, 10⁴, 10⁵ (ignored by default: run with `--ignored`).

mod common;

use casimir::engine::gpu::bench;
use common::gpu::*;

#[test]
#[ignore = "a measurement, not a check"]
fn gpu_throughput_at_three_sizes() {
    if device().is_none() {
        return;
    }
    for (n, steps) in [(1_000.0f64, 2_000u64), (10_000.0, 500), (100_000.0, 60)] {
        let l = (n / 0.366).sqrt();
        let s = elastic(
            l,
            0.366,
            &["gpu.dt=0.002", "gpu.steps_per_command_buffer=256"],
        );
        let r = bench(&s, steps).unwrap();
        eprintln!(
            "N = {}: {:.3e} grain-steps/s, {:.3e} collisions/s ({} steps in {:.2} s on {})",
            r.grains,
            r.grain_steps_per_second(),
            r.collisions_per_second(),
            r.steps,
            r.seconds,
            r.adapter
        );
    }
}
