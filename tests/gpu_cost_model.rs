//! The cost model of the GPU engine (src/engine/gpu/cost.rs) against the
//! engine: the bindings each kernel holds, the sizes of the buffers it
//! binds, the dispatches and invocations of a run, and the table of
//! docs/gpu-engine.md and the README, so that the table cannot drift from the code.

mod common;

use casimir::engine::Engine;
use casimir::engine::gpu::cost::{self, Config, Load};
use casimir::engine::gpu::layout::{DEVICE_BYTES_PER_GRAIN, device_bytes_per_cell};
use casimir::engine::gpu::pipelines::Kernel;
use casimir::engine::gpu::pipelines::binding::*;
use common::gpu::*;

#[test]
fn model_charges_exactly_the_bindings_each_kernel_holds() {
    for k in Kernel::ALL {
        assert_eq!(cost::model_bindings(k), k.bindings().to_vec(), "{k:?}");
    }
}

#[test]
fn docs_table_is_the_models() {
    let table = cost::markdown_table();
    for file in ["docs/gpu-engine.md", "README.md"] {
        let path = format!("{}/{file}", env!("CARGO_MANIFEST_DIR"));
        let doc = std::fs::read_to_string(&path).unwrap();
        assert!(
            doc.contains(&table),
            "{file} lacks the cost model's table; it is now:\n{table}"
        );
    }
}

#[test]
fn an_absent_effect_costs_no_bytes_and_no_dispatches() {
    // paper-l60's box without and with each effect: intruders and α < 1 add
    // nothing to the memory traffic or the dispatches (they add arithmetic
    // only); a bath adds its momentum kernel and sums, and one state write
    // per submission; contacts add what the model counts per moved grain.
    let plain = Config::of(&elastic(60.0, 0.366, &[]));
    let base = cost::step_cost(&plain, &Load::NONE, 256);
    assert_eq!(base.dispatches, 4.0 + 1.0 / 256.0);
    let inelastic = Config::of(&elastic(60.0, 0.366, &["collisions.restitution=0.5"]));
    assert!(!inelastic.elastic);
    assert_eq!(cost::step_cost(&inelastic, &Load::NONE, 256), base);
    let bath = Config::of(&driven(60.0, 0.366, 0.8, false, &[]));
    let b = cost::step_cost(&bath, &Load::NONE, 256);
    assert_eq!(b.dispatches, 4.0 + 2.0 / 256.0);
    assert!(b.bytes > base.bytes && b.bytes < base.bytes * 1.05);
    // The same grains and cells with two intruders.
    let with = Config::of(&driven(60.0, 0.366, 0.8, true, &[]));
    let intruder_discs = Config {
        intruders: with.intruders,
        quantities: with.quantities,
        ..bath
    };
    let w = cost::step_cost(&intruder_discs, &Load::NONE, 256);
    assert!((w.bytes - b.bytes).abs() < 1e-9 * b.bytes && w.dispatches == b.dispatches);
    let busy = cost::step_cost(&bath, &Load::at(&bath, 0.006), 256);
    assert!(busy.bytes > b.bytes && busy.bytes < 1.2 * b.bytes);
}

/// The scenes of the check: each specialisation (bath or not, intruders or
/// not, α = 1 or not, both bath modes, several replicas).
fn scenes() -> Vec<casimir::scene::Scene> {
    let walls_no_bath = scene(
        "version = 1\n[box]\nsize = 24.0\n[grains]\ndensity = 0.4\n[collisions]\n\
         restitution = 1.0\n[initial]\ntemperature = 1.0\n[intruders]\ndiameter = 4.0\n\
         separation = 5.0\n[run]\nduration = 1.0\nseed = 2\nengine = \"gpu\"\n",
        &[],
    );
    vec![
        elastic(16.0, 0.366, &[]),
        elastic(
            16.0,
            0.366,
            &["collisions.restitution=0.7", "run.replicas=3"],
        ),
        walls_no_bath,
        driven(
            16.0,
            0.366,
            1.0,
            false,
            &["gpu.bath_mode=\"white\"", "initial.temperature=1.5"],
        ),
        driven(20.0, 0.5, 0.8, false, &["run.replicas=2"]),
        // Cells of 1.67 d: 16 slots.
        driven(10.0, 0.6, 0.8, false, &[]),
        driven(24.0, 0.4, 0.8, true, &["run.replicas=2"]),
    ]
}

#[test]
fn model_matches_what_the_engine_binds_and_dispatches() {
    let Some(ctx) = device() else { return };
    for mut s in scenes() {
        s.gpu.steps_per_command_buffer = 3;
        let mut e = engine(&ctx, &s);
        let cfg = Config::of(&s);
        let what = format!("{cfg:?}");
        assert_eq!(cfg.cells, e.params().cells as u64, "{what}");
        let spec = e.specialisation();
        assert_eq!(
            (spec.bath, spec.elastic, spec.momentum, spec.intruders),
            (cfg.bath, cfg.elastic, cfg.momentum, cfg.intruders),
            "{what}"
        );
        // Every buffer as large as the model says.
        for (k, bound) in e.bound() {
            let bindings: Vec<u32> = bound.iter().map(|b| b.binding).collect();
            assert_eq!(bindings, cost::model_bindings(*k), "{k:?}");
            for b in bound {
                assert_eq!(
                    b.bytes,
                    cfg.buffer_bytes(b.binding).max(16),
                    "{k:?} binding {} ({}) in {what}",
                    b.binding,
                    b.buffer
                );
            }
        }
        // Device memory: per grain and per cell as layout.rs states (for
        // the memory estimate), plus the uniforms, clock and accumulators.
        let fixed = [PARAMS, STEP, CLOCK, INTRUDERS, ACC]
            .iter()
            .map(|&b| cfg.buffer_bytes(b))
            .sum::<u64>();
        assert_eq!(
            e.device_bytes(),
            cfg.grains * cfg.replicas * DEVICE_BYTES_PER_GRAIN
                + cfg.cells * cfg.replicas * device_bytes_per_cell(cfg.cap as u32)
                + fixed,
            "{what}"
        );
        // The memory estimate that refuses scenes too large for the machine
        // counts exactly these growing buffers (the fixed ones are in its
        // allowance for the program).
        assert_eq!(
            casimir::engine::memory::gpu_device_bytes(&s),
            (e.device_bytes() - fixed) as f64,
            "{what}"
        );
        // 7.5 steps: a submission of 7 steps in command buffers of 3, 3 and
        // 1, and one of the final half step.
        e.reset_record();
        let dt = s.gpu.dt;
        let mut ts = tallies(&s, &e);
        e.advance(7.5 * dt, &mut ts).unwrap();
        let r = e.record();
        let subs = [(7, false), (1, true)];
        assert_eq!(
            r.dispatches,
            cost::expected_dispatches(&cfg, &subs),
            "{what}"
        );
        for (k, n) in &r.dispatches {
            assert_eq!(r.invocations[k], n * cfg.invocations(*k), "{k:?} in {what}");
        }
        assert_eq!((r.steps, r.submissions, r.command_buffers), (8, 2, 4));
        // The accumulators and the clock, together, and nothing else.
        assert_eq!(r.readbacks, 1, "{what}");
        // The model's dispatches per step, over both submissions.
        let model: f64 = subs
            .iter()
            .map(|&(n, _)| cost::step_cost(&cfg, &Load::NONE, n).dispatches * n as f64)
            .sum();
        assert_eq!(model, r.total() as f64, "{what}");
    }
}
