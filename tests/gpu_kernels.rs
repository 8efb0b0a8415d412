//! Each GPU kernel against its CPU twin (src/engine/gpu/twin.rs) on small
//! systems: integer kernels bit for bit, floating-point ones to rounding.

mod common;

use casimir::engine::Engine;
use casimir::engine::gpu::layout::*;
use casimir::engine::gpu::pipelines::Kernel;
use casimir::engine::gpu::twin::{self, Accumulators, TwinConfig};
use casimir::physics::rng::philox4x32_10;
use common::gpu::*;

fn words_to_grains(w: &[[u32; 4]]) -> Vec<Grain> {
    w.iter().map(|x| x.map(f32::from_bits)).collect()
}

#[test]
fn philox_gpu_is_bit_equal_to_cpu_and_random123() {
    let Some(ctx) = device() else { return };
    // Random123 kat_vectors: counter and key 0, and the π-digits vector.
    let kat: [([u32; 4], u64, [u32; 4]); 2] = [
        ([0; 4], 0, [0x6627e8d5, 0xe169c58d, 0xbc57ac4c, 0x9b00dbd8]),
        (
            [0x243f6a88, 0x85a308d3, 0x13198a2e, 0x03707344],
            0x299f31d0_a4093822,
            [0xd16cfe09, 0x94fdcceb, 0x5001e420, 0x24126ea1],
        ),
    ];
    for (counter, seed, expect) in kat {
        let s = elastic(10.0, 0.3, &[&format!("run.seed={seed}")]);
        let mut e = engine(&ctx, &s);
        let n = s.grains;
        let mut words = vec![[0u32; 4]; n];
        words[0] = counter;
        for (i, w) in words.iter_mut().enumerate().skip(1) {
            *w = [
                2,
                i as u32 * 7919,
                i as u32 ^ 0xdead_beef,
                u32::MAX - i as u32,
            ];
        }
        e.write_raw(&words_to_grains(&words));
        e.run_kernels(&[Kernel::PhiloxTest], 0.0);
        let out: Vec<[u32; 4]> = e
            .read_grains()
            .iter()
            .map(|g| g.map(f32::to_bits))
            .collect();
        assert_eq!(out[0], expect, "known answer for seed {seed:#x}");
        let key = [seed as u32, (seed >> 32) as u32];
        for (w, o) in words.iter().zip(&out) {
            assert_eq!(*o, philox4x32_10(*w, key));
        }
    }
}

#[test]
fn accumulated_sums_equal_exact_cpu_sums() {
    let Some(ctx) = device() else { return };
    // Two replicas and two intruders (17 quantities), mixed signs and
    // magnitudes from 10⁻⁹ to 10⁶ so that carries cross all three words.
    let s = driven(24.0, 0.3, 0.8, true, &["run.replicas=2"]);
    let mut e = engine(&ctx, &s);
    let n = s.grains;
    let q = e.quantities();
    let mut vals = Vec::new();
    let mut cpu = Accumulators::new(2, q);
    let mut x = 0x1234_5678u32;
    for g in 0..2 * n {
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        let (r, i) = (g / n, g % n);
        let qi = i % q;
        let mag = 10f32.powi((x % 16) as i32 - 9);
        let sign = if x & 0x100 != 0 { -1.0 } else { 1.0 };
        let v = sign * mag * (1.0 + (x >> 12) as f32 / 1_048_576.0);
        if is_count(qi) {
            let c = x % 1000;
            vals.push([c as f32, 1.0, 0.0, 0.0]);
            cpu.count(r, qi, c);
        } else {
            vals.push([v, 0.0, 0.0, 0.0]);
            cpu.fixed(r, qi, v);
        }
    }
    e.write_raw(&vals);
    e.clear_accumulators();
    e.run_kernels(&[Kernel::AccumTest], 0.0);
    assert_eq!(e.read_accumulators(), cpu.values);
    // A second dispatch adds to the same sums.
    e.run_kernels(&[Kernel::AccumTest], 0.0);
    let twice: Vec<i128> = cpu.values.iter().map(|v| 2 * v).collect();
    assert_eq!(e.read_accumulators(), twice);
}

fn config(e: &casimir::engine::gpu::GpuEngine, s: &casimir::scene::Scene) -> TwinConfig {
    let _ = e;
    TwinConfig {
        intruders: s.intruders.len(),
        elastic: s.restitution >= 1.0,
        white: s.gpu.bath_mode == casimir::scene::BathMode::White,
        momentum: s.bath.is_some() || !s.intruders.is_empty(),
    }
}

fn assert_close(gpu: &[Grain], cpu: &[Grain], tol: f32, what: &str) {
    assert_eq!(gpu.len(), cpu.len());
    for (i, (a, b)) in gpu.iter().zip(cpu).enumerate() {
        for k in 0..4 {
            assert!(
                (a[k] - b[k]).abs() <= tol * (1.0 + b[k].abs()),
                "{what}: grain {i} component {k}: gpu {} cpu {}",
                a[k],
                b[k]
            );
        }
    }
}

/// Fixed-point sums agree to the rounding of their f32 terms: 10⁻⁵
/// relative plus 10⁻⁶ absolute per term, generously.
fn assert_acc_close(gpu: &[i128], cpu: &[i128], q: usize) {
    for (i, (a, b)) in gpu.iter().zip(cpu).enumerate() {
        if is_count(i % q) {
            assert_eq!(a, b, "count slot {i}");
        } else {
            let (x, y) = (*a as f64 / FIXED_SCALE, *b as f64 / FIXED_SCALE);
            assert!(
                (x - y).abs() <= 1e-5 * y.abs() + 1e-4,
                "slot {i}: gpu {x} cpu {y}"
            );
        }
    }
}

/// The kernels of step `k` of a submission of `n` steps: the bin kernel
/// first, then each step's four.
fn submission_step(k: u64, n: u64) -> Vec<Kernel> {
    let mut ks = if k == 0 {
        vec![Kernel::Bin]
    } else {
        Vec::new()
    };
    ks.extend(casimir::engine::gpu::pipelines::step_kernels(
        k + 1 == n,
        false,
    ));
    ks
}

#[test]
fn kicks_match_twin_in_both_bath_modes() {
    let Some(ctx) = device() else { return };
    // Poisson mode at the default τ = 0.1 (λ = h/τ = 0.02: at most one kick
    // a step, nearly always) and at τ = 0.001 (λ = 2: several kicks a step,
    // their sum drawn as one Gaussian), and white mode. Three steps by hand:
    // the bin kernel kicks the first, the finish kernel of each step the
    // next; the twin is the plain step.
    for (mode, tau) in [("poisson", 0.1), ("poisson", 0.001), ("white", 0.1)] {
        let s = driven(
            12.0,
            0.4,
            0.8,
            false,
            &[
                "run.replicas=2",
                &format!("gpu.bath_mode=\"{mode}\""),
                &format!("bath.tau={tau}"),
            ],
        );
        let mut e = engine(&ctx, &s);
        let cfg = config(&e, &s);
        let mut cpu = e.read_grains();
        let su = e.step_uniform(s.gpu.dt);
        let mut acc = Accumulators::new(2, e.quantities());
        e.clear_accumulators();
        for step in 0..3u64 {
            e.run_kernels(&submission_step(step, 3), s.gpu.dt);
            twin::step(
                e.params(),
                &su,
                e.intruder_discs(),
                &cfg,
                true,
                casimir::engine::gpu::CONTACT_ROUNDS,
                step,
                &mut cpu,
                &mut acc,
                false,
            );
        }
        e.run_kernels(&[Kernel::Momentum], s.gpu.dt);
        let gpu = e.read_grains();
        assert_close(&gpu, &cpu, 1e-5, mode);
        assert_acc_close(&e.read_accumulators(), &acc.values, e.quantities());
        assert!(acc.values[Q_KICKS] > 0, "{mode}: some kicks");
        assert_eq!(e.read_clock().step(), 3);
        if tau < 0.01 {
            // λ = dt/τ per grain-step: replica 0's count over 3 steps is
            // Poisson with mean 3·N·λ, so within 5√(mean) of it.
            let lambda = s.gpu.dt / s.bath.unwrap().tau;
            let expect = 3.0 * s.grains as f64 * lambda;
            let got = acc.values[Q_KICKS] as f64;
            assert!(
                (got - expect).abs() < 5.0 * expect.sqrt(),
                "{got} kicks, expected {expect}"
            );
        }
    }
}

#[test]
fn cell_list_is_bit_equal_to_twin() {
    let Some(ctx) = device() else { return };
    // 3 replicas × 676 cells of 8 slots, and a small dense box whose cells
    // (1.67 d) get 16, built by the bin kernel and then by the finish kernel
    // of each step (long steps, so that grains change cells).
    for (s, cap) in [
        (driven(40.0, 0.5, 0.8, false, &["run.replicas=3"]), 8),
        (driven(10.0, 0.7, 0.8, false, &["run.replicas=2"]), 16),
    ] {
        let mut e = engine(&ctx, &s);
        assert_eq!(e.params().cap, cap);
        cell_lists_match_twin(&mut e, &s);
    }
}

/// Two submissions of steps by hand, the cell list of each step against
/// the twin's.
fn cell_lists_match_twin(e: &mut casimir::engine::gpu::GpuEngine, s: &casimir::scene::Scene) {
    for _ in 0..2 {
        e.run_kernels(&[Kernel::Bin], s.gpu.dt);
        let cpu = twin::cell_list(e.params(), &e.read_grains());
        assert_eq!(e.read_cells(), cpu);
        e.run_kernels(&submission_step(1, 3), 0.3);
        let cpu = twin::cell_list(e.params(), &e.read_grains());
        assert_eq!(e.read_cells(), cpu, "the finish kernel's cell list");
        // The submission's last step: the counts must return to zero, so
        // that the next bin kernel starts from empty cells.
        e.run_kernels(&submission_step(2, 3), 0.3);
        assert!(e.read_cells().len.iter().all(|&n| n == 0));
    }
}

#[test]
fn contact_search_and_resolution_match_twin() {
    let Some(ctx) = device() else { return };
    // Dense and inelastic with intruders, and elastic; long steps so that
    // many grains have contacts, some several. Each kernel of a step
    // against its twin: search 1 and resolve 1, then search 2 (which skips
    // grains far from any that moved) against the full search from round
    // 1's lines, and the finish kernel against round 2's resolution and the
    // end of the step.
    for (s, h) in [
        (driven(14.0, 0.8, 0.5, true, &["run.replicas=2"]), 0.02),
        (elastic(12.0, 0.6, &[]), 0.05),
    ] {
        let mut e = engine(&ctx, &s);
        let cfg = config(&e, &s);
        // Melt the initial lattice first.
        let mut ts: Vec<casimir::observe::Tally> = (0..s.replicas)
            .map(|_| casimir::observe::Tally::start(s.intruders.len(), 0.0))
            .collect();
        e.advance(1.0, &mut ts).unwrap();
        e.run_kernels(&[Kernel::Bin], h);
        // The kicks of the bin kernel are not the twins' business here.
        e.clear_accumulators();
        let state = e.read_grains();
        let cells = e.read_cells();
        assert_eq!(cells, twin::cell_list(e.params(), &state));
        e.run_kernels(&[Kernel::Search1], h);
        let su = e.step_uniform(h);
        let (traj, mut tloc) = twin::start_trajectories(&state);
        let early = twin::search(
            e.params(),
            &su,
            e.intruder_discs(),
            &cfg,
            &cells,
            &state,
            &traj,
            &tloc,
        );
        let gpu_early = e.read_earliest();
        let mut found = 0;
        for (a, b) in gpu_early.iter().zip(&early) {
            assert_eq!(a[1], b[1], "partner");
            let (ta, tb) = (f32::from_bits(a[0]), f32::from_bits(b[0]));
            assert!((ta - tb).abs() <= 1e-5, "time {ta} vs {tb}");
            found += (b[1] != twin::NO_PARTNER) as usize;
        }
        assert!(found > 10, "the test sees contacts ({found})");
        e.run_kernels(&[Kernel::Resolve1], h);
        let mut acc = Accumulators::new(s.replicas as usize, e.quantities());
        let out = twin::resolve(
            e.params(),
            e.intruder_discs(),
            &cfg,
            &traj,
            &mut tloc,
            &gpu_early,
            &mut acc,
        );
        let (lines, gpu_tloc) = e.read_round1_lines();
        assert_close(&lines, &out, 1e-5, "trajectories");
        for (a, b) in gpu_tloc.iter().zip(&tloc) {
            assert!((a - b).abs() <= 1e-6);
        }
        assert_acc_close(&e.read_accumulators(), &acc.values, e.quantities());
        let moved = e.read_info().iter().filter(|&&w| w & MOVED != 0).count();
        assert!(moved > 0 && moved < state.len(), "{moved} moved");
        // Round 2 from the GPU's lines, so that a rounding difference of
        // round 1 cannot change a partner.
        e.run_kernels(&[Kernel::Search2], h);
        let early2 = twin::search(
            e.params(),
            &su,
            e.intruder_discs(),
            &cfg,
            &cells,
            &state,
            &lines,
            &gpu_tloc,
        );
        let gpu_early2 = e.read_earliest();
        for (a, b) in gpu_early2.iter().zip(&early2) {
            assert_eq!(a[1], b[1], "round 2 partner");
            let (ta, tb) = (f32::from_bits(a[0]), f32::from_bits(b[0]));
            assert!((ta - tb).abs() <= 1e-5, "round 2 time {ta} vs {tb}");
        }
        e.run_kernels(&[Kernel::Finish], h);
        let mut end = state.clone();
        let (_, next) = twin::end_step(
            e.params(),
            &su,
            e.intruder_discs(),
            &cfg,
            s.bath.is_some(),
            0,
            &lines,
            &gpu_tloc,
            &gpu_early2,
            &mut end,
            &mut acc,
            false,
            false,
        );
        assert!(next.is_none());
        assert_close(&e.read_grains(), &end, 1e-5, "end of step");
        assert_acc_close(&e.read_accumulators(), &acc.values, e.quantities());
    }
}

#[test]
fn whole_steps_match_twin() {
    let Some(ctx) = device() else { return };
    let s = driven(16.0, 0.6, 0.7, true, &["run.replicas=2"]);
    let mut e = engine(&ctx, &s);
    let cfg = config(&e, &s);
    let mut cpu = e.read_grains();
    let dt = s.gpu.dt;
    let su = e.step_uniform(dt);
    let steps = 10u64;
    let mut acc = Accumulators::new(2, e.quantities());
    let mut tallies: Vec<casimir::observe::Tally> = (0..2)
        .map(|_| casimir::observe::Tally::start(2, 0.0))
        .collect();
    e.advance(steps as f64 * dt, &mut tallies).unwrap();
    for k in 0..steps {
        twin::step(
            e.params(),
            &su,
            e.intruder_discs(),
            &cfg,
            true,
            casimir::engine::gpu::CONTACT_ROUNDS,
            k,
            &mut cpu,
            &mut acc,
            k + 1 == steps,
        );
    }
    assert_close(&e.read_grains(), &cpu, 1e-4, "after 10 steps");
    let fixed = |v: i128| v as f64 / FIXED_SCALE;
    assert_eq!(tallies[0].kicks as i128, acc.values[Q_KICKS]);
    assert!((tallies[1].kinetic_end - fixed(acc.values[e.quantities() + Q_KE_END])).abs() < 1e-3);
    // ∫|P|² dt: the twin's trajectories agree to rounding, so |P| does to
    // ~10⁻⁵ of the rms kick sum; 10⁻³ relative.
    for (r, t) in tallies.iter().enumerate() {
        let cpu = fixed(acc.values[r * e.quantities() + Q_P2_INTEGRAL]) * s.grains as f64;
        assert!(cpu > 0.0);
        assert!(
            (t.momentum2_time_integral / cpu - 1.0).abs() < 1e-3,
            "replica {r}: gpu {} cpu {cpu}",
            t.momentum2_time_integral
        );
    }
}

#[test]
fn momentum_kernel_matches_twin() {
    let Some(ctx) = device() else { return };
    // Three replicas given drifts of both signs and magnitudes from 10⁻² to
    // 10³ per grain (|P| up to 6·10⁴, so the scratch sums carry across
    // words); a step without contacts, then the momentum kernel (the fold
    // that the next step's resolve kernel makes otherwise).
    let s = driven(12.0, 0.4, 0.8, false, &["run.replicas=3"]);
    let mut e = engine(&ctx, &s);
    let cfg = config(&e, &s);
    assert!(cfg.momentum);
    let n = s.grains;
    let drift = [[0.3f32, -0.7], [-1000.0, 250.5], [0.02, -0.05]];
    let mut cpu = e.read_grains();
    for (g, x) in cpu.iter_mut().enumerate() {
        x[2] += drift[g / n][0];
        x[3] += drift[g / n][1];
    }
    e.write_raw(&cpu);
    let h = s.gpu.dt;
    let su = e.step_uniform(h);
    let q = e.quantities();
    let mut acc = Accumulators::new(3, q);
    e.clear_accumulators();
    // A step without the bin kernel: the cell list is empty, so there are
    // no contacts (and no kicks), and Σv is an exact sum of the written v.
    e.run_kernels(
        &[
            Kernel::Search1,
            Kernel::Resolve1,
            Kernel::Search2,
            Kernel::Finish,
        ],
        h,
    );
    let traj = cpu.clone();
    twin::finish(e.params(), &su, &cfg, &mut cpu, &traj, &mut acc, false);
    let gpu = e.read_accumulators();
    // The Σv scratch is an integer sum of exact terms: bit-equal.
    for r in 0..3 {
        for slot in [Q_PX, Q_PY] {
            assert_eq!(gpu[r * q + slot], acc.values[r * q + slot], "replica {r}");
        }
    }
    assert_acc_close(&gpu, &acc.values, q);
    e.run_kernels(&[Kernel::Momentum], h);
    twin::momentum(e.params(), &su, &mut acc);
    let gpu = e.read_accumulators();
    let fixed = |v: i128| v as f64 / FIXED_SCALE;
    for r in 0..3 {
        assert_eq!(gpu[r * q + Q_PX], 0, "scratch cleared");
        assert_eq!(gpu[r * q + Q_PY], 0, "scratch cleared");
        // The square may be fused on the GPU and its division is within
        // 2.5 ulp: a few 10⁻⁷ relative (the smallest term, ~10⁻⁴, is
        // quantised to 10⁻⁶ of itself).
        let (a, b) = (
            fixed(gpu[r * q + Q_P2_INTEGRAL]),
            fixed(acc.values[r * q + Q_P2_INTEGRAL]),
        );
        assert!((a / b - 1.0).abs() < 2e-6, "replica {r}: gpu {a} cpu {b}");
        // And |P|²·h/N from the grains in f64.
        let (px, py) = cpu[r * n..(r + 1) * n]
            .iter()
            .fold((0.0f64, 0.0f64), |(x, y), g| {
                (x + g[2] as f64, y + g[3] as f64)
            });
        let exact = (px * px + py * py) * h / n as f64;
        assert!(
            (a / exact - 1.0).abs() < 1e-5,
            "replica {r}: {a} vs {exact}"
        );
    }
    assert_acc_close(&gpu, &acc.values, q);
}
