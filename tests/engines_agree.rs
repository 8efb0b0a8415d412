//! The GPU engine judged by the exact event engine: the two agree on the
//! temperature, collision frequency, pressure and σ_F within the GPU
//! engine's stated allowance (src/engine/gpu/bias.rs) plus three combined
//! standard errors, the rule of `casimir validate`; the comparison that runs
//! in CI has the power to see a 1.5% bias in T and 10% in σ_F; the
//! allowance holds on fresh seeds and a scene it was not fitted on; and the
//! GPU's error does not grow as dt shrinks. The `#[ignore]` versions are the
//! long measurements behind the README's accuracy table.

mod common;

use casimir::compare::{self, EngineRun, Line};
use casimir::engine::Engine;
use casimir::engine::gpu::{GpuContext, GpuEngine, bias, layout::Grain, max_dt};
use casimir::observe::Tally;
use casimir::scene::{BathMode, Scene};
use casimir::simulation::RunOptions;

/// The observables every comparison must hold: within the GPU engine's
/// stated allowance (src/engine/gpu/bias.rs) plus three combined standard
/// errors, the rule of `casimir validate`. σ_F only with force windows.
const COMPARED: [&str; 3] = ["temperature", "collision_frequency", "pressure"];

/// Both engines on `scene`: the GPU at `dt` (t0) in `mode`, the event engine
/// with `seeds` seeds; returns the comparison lines.
fn both(
    ctx: &GpuContext,
    scene: &Scene,
    dt: f64,
    mode: BathMode,
    seeds: u32,
) -> (Vec<Line>, EngineRun, EngineRun) {
    let opts = RunOptions {
        ..Default::default()
    };
    let (gs, gpu) = compare::run_gpu(scene, ctx, Some(dt), Some(mode), &[], &opts).unwrap();
    let event = compare::run_event(scene, seeds, &opts).unwrap();
    let c = compare::compare(&gs, &event, &gpu);
    (c.observables, event, gpu)
}

/// Asserts that every observable of [`COMPARED`] (and σ_F with `windows`)
/// is compared on `lines` and agrees, printing every line. One left out of
/// the comparison fails here instead of passing unseen.
fn assert_agree(name: &str, lines: &[Line], windows: bool) {
    for l in lines {
        eprintln!(
            "{name}: {:<20} event {:>10.5} ± {:.5}  gpu {:>10.5} ± {:.5}  z {:+.2}  {:?}",
            l.name,
            l.event.unwrap_or(f64::NAN),
            l.event_stderr.unwrap_or(f64::NAN),
            l.gpu.unwrap_or(f64::NAN),
            l.gpu_stderr.unwrap_or(f64::NAN),
            l.z(),
            l.verdict
        );
    }
    let force: &[&str] = if windows { &["force_std"] } else { &[] };
    for obs in COMPARED.iter().chain(force) {
        let l = lines
            .iter()
            .find(|l| l.name == *obs)
            .unwrap_or_else(|| panic!("{name}: {obs} is missing from the comparison"));
        assert!(l.agree, "{name}: {obs}: {l:?}");
    }
}

/// The dense box with two intruders (L = 14 d, n = 0.8 d⁻², α = 0.8,
/// D = 3 d at R = 6 d; 140 grains): where the GPU makes the most contacts
/// per step and T and σ_F decorrelate fastest, so that a software adapter
/// reaches small errors in little time. 24 replicas × 120 t0 in windows of
/// 1 t0 against 64 event seeds (the event engine is cheap here: 4 s).
fn dense_pair(sets: &[&str]) -> Scene {
    let mut all = vec![
        "intruders.diameter=3",
        "intruders.separation=6",
        "run.window=1",
        "run.duration=120",
        "run.replicas=24",
    ];
    all.extend_from_slice(sets);
    dense(&all)
}

/// The largest difference (relative to the event engine's value) that the
/// comparison `line` accepts: the GPU engine's allowance plus three
/// standard errors of the difference, the rule `casimir validate` applies.
fn accepted(l: &Line) -> f64 {
    let se = l.event_stderr.unwrap().hypot(l.gpu_stderr.unwrap());
    (l.allowance + compare::AGREE_SIGMAS * se) / l.event.unwrap().abs()
}

/// The comparison that runs in CI, strong enough to catch a real bias: in
/// the dense box with intruders at the default dt, the engines agree on T,
/// ν, p and σ_F within the GPU's stated allowance plus three standard
/// errors (`casimir validate`'s verdict), and that test has the power to
/// see a GPU temperature 1.5% off and a σ_F 10% off: the difference it
/// accepts is below both (measured: 1.39% and 6.8% on a software adapter).
/// `comparison_catches_a_hotter_gpu_run_and_a_wider_force` (ignored)
/// shows it failing on such a bias. About 1.5 min on a 2-core software
/// adapter.
#[test]
fn gpu_agrees_with_event_engine_and_would_see_a_small_bias() {
    let Some(ctx) = common::gpu::device() else {
        return;
    };
    let s = dense_pair(&[]);
    let (lines, _, _) = both(&ctx, &s, s.gpu.dt / s.units.time, BathMode::Poisson, 64);
    assert_agree("dense pair", &lines, true);
    let line = |n: &str| lines.iter().find(|l| l.name == n).unwrap();
    let (t, f) = (accepted(line("temperature")), accepted(line("force_std")));
    eprintln!(
        "accepted differences: T {:.2}%, σ_F {:.2}%",
        100.0 * t,
        100.0 * f
    );
    assert!(
        t < 0.015,
        "the test cannot see a 1.5% bias in T: it accepts {t}"
    );
    assert!(
        f < 0.10,
        "the test cannot see a 10% bias in σ_F: it accepts {f}"
    );
}

/// The same comparison with the GPU run shifted on purpose: at α = 0.79325
/// (mean field: T0 ∝ (1 − α²)^(−2/3) falls by 2%; measured: by 1.45%) the
/// temperature line disagrees; with force windows of 0.8264 t0 instead of
/// 1 (σ_F ∝ τ^(−1/2) rises by 10%; measured: 9.6%) the σ_F line does. What
/// the CI test above would report on a GPU engine biased by as much.
#[test]
#[ignore = "a demonstration of the CI comparison's power, ~4 min on a software adapter"]
fn comparison_catches_a_hotter_gpu_run_and_a_wider_force() {
    let Some(ctx) = common::gpu::device() else {
        return;
    };
    let s = dense_pair(&[]);
    let dt = s.gpu.dt / s.units.time;
    let opts = RunOptions::default();
    let event = compare::run_event(&s, 64, &opts).unwrap();
    for (set, name) in [
        ("collisions.restitution=0.79325", "temperature"),
        ("run.window=0.8264", "force_std"),
    ] {
        let (gs, gpu) = compare::run_gpu(
            &s,
            &ctx,
            Some(dt),
            Some(BathMode::Poisson),
            &[set.into()],
            &opts,
        )
        .unwrap();
        let c = compare::compare(&gs, &event, &gpu);
        let l = c.observables.iter().find(|l| l.name == name).unwrap();
        eprintln!(
            "{set}: {name} event {:.5} ± {:.5}, gpu {:.5} ± {:.5}: {:?}",
            l.event.unwrap(),
            l.event_stderr.unwrap(),
            l.gpu.unwrap(),
            l.gpu_stderr.unwrap(),
            l.verdict
        );
        assert!(!l.agree, "{set}: the {name} line still agrees");
    }
}

/// The long versions: 400 t0 of driven-bulk and of paper-l60 (windows of
/// 2 t0 for σ_F) at a small dt, 0.002 t0, and at the default (half the
/// largest accepted, 0.00326 t0), against 16 event seeds (about 5 minutes
/// per scene and dt on a 2-core software adapter).
#[test]
#[ignore = "long: the engine comparison behind the README, ~1 h on a software adapter"]
fn gpu_agrees_with_event_engine_at_small_dt_long() {
    let Some(ctx) = common::gpu::device() else {
        return;
    };
    for (preset, extra) in [("driven-bulk", vec![]), ("paper-l60", vec!["run.window=2"])] {
        let mut sets = vec![
            "run.duration=400",
            "run.equilibration=20",
            "run.engine=\"gpu\"",
        ];
        sets.extend(extra);
        let s = common::preset(preset, &sets);
        for dt in [0.002, s.gpu.dt / s.units.time] {
            eprintln!("{preset} at dt = {dt} t0");
            let (lines, _, _) = both(&ctx, &s, dt, BathMode::Poisson, 16);
            assert_agree(preset, &lines, preset == "paper-l60");
            if preset == "paper-l60" {
                let fy = lines.iter().find(|l| l.name == "force_y_mean").unwrap();
                assert!(fy.gpu.unwrap().abs() < 3.0 * fy.gpu_stderr.unwrap());
            }
        }
    }
}

/// The allowance checked where it was not fitted: the coefficients of
/// src/engine/gpu/bias.rs come from sweeps at n = 0.366 and 0.8 d⁻², α = 0.8
/// (`bias::MEASURED_ON`); here a box of L = 30 d at n = 0.55 d⁻² and
/// α = 0.7, with seeds from 2026 that no sweep used, at the largest dt
/// (where the allowance is the fitted coefficient itself) and at the
/// default: 8 replicas × 300 t0 against 32 event seeds, T, ν and p within
/// the allowance plus three standard errors.
#[test]
#[ignore = "long: ~15 min on a software adapter"]
fn bias_allowance_holds_on_fresh_seeds_and_an_unfitted_scene() {
    let Some(ctx) = common::gpu::device() else {
        return;
    };
    let s = common::scene_text(
        "version = 1\n[box]\nsize = 30.0\n[grains]\ndensity = 0.55\n[collisions]\n\
         restitution = 0.7\n[bath]\ngamma = 1.0\ntau = 0.1\n[run]\nduration = 300.0\n\
         equilibration = 40.0\nseed = 2026\nreplicas = 8\nengine = \"gpu\"\n",
        &[],
    );
    let top = max_dt(&s) / s.units.time;
    for dt in [top, s.gpu.dt / s.units.time] {
        let (lines, _, _) = both(&ctx, &s, dt, BathMode::Poisson, 32);
        assert_agree(&format!("n = 0.55, α = 0.7, dt = {dt:.5}"), &lines, false);
    }
}

/// A dense driven box (n = 0.8, α = 0.8, L = 14): the scene where the GPU
/// makes the most contacts per step (about 0.13 per grain at the largest
/// dt, against 0.02 on paper-l60).
fn dense(sets: &[&str]) -> Scene {
    let mut all = vec!["run.engine=\"gpu\""];
    all.extend_from_slice(sets);
    common::scene_text(
        r#"
version = 1
[box]
size = 14.0
[grains]
density = 0.8
[collisions]
restitution = 0.8
[bath]
gamma = 1.0
tau = 0.1
[run]
duration = 200.0
equilibration = 10.0
seed = 4
replicas = 8
"#,
        &all,
    )
}

/// Convergence, as far as it can be measured: in the dense box, where the
/// GPU makes the most contacts per step, the error of T and ν against the
/// event engine at the largest dt and at dt/2 is within the engine's stated
/// allowance plus three standard errors, and does not grow when dt is
/// halved beyond two standard errors of the difference; in both bath modes
/// (white mode against the event engine at τ = 0.01 t0, the white-noise
/// limit it reproduces; Poisson mode at the scene's τ = 0.1 t0). The
/// stronger statement, a smaller error at dt/2 beyond the noise, needs an
/// error that is resolved, and none is: at the largest dt T is
/// +0.23 ± 0.26% off here, and in the driven box of L = 60 d two runs of
/// 8 replicas × 200 t0 gave +0.88 ± 0.24% and −0.03 ± 0.22%, errors that
/// reach no plateau in 200 t0 (docs/gpu-engine.md). 8 replicas × 200 t0
/// against 32 event seeds.
#[test]
#[ignore = "long: ~10 min on a software adapter"]
fn gpu_error_stays_within_its_allowance_and_does_not_grow_as_dt_shrinks() {
    let Some(ctx) = common::gpu::device() else {
        return;
    };
    for (mode, tau) in [(BathMode::Poisson, "0.1"), (BathMode::White, "0.01")] {
        let s = dense(&[&format!("bath.tau={tau}")]);
        let top = max_dt(&s) / s.units.time;
        let opts = RunOptions::default();
        let event = compare::run_event(&s, 32, &opts).unwrap();
        let oe = event.recorder.observables();
        let mut errs = Vec::new();
        for dt in [top, top / 2.0] {
            let (gs, g) = compare::run_gpu(&s, &ctx, Some(dt), Some(mode), &[], &opts).unwrap();
            let og = g.recorder.observables();
            let rel =
                |a: f64, sa: f64, b: f64, sb: f64| (a / b - 1.0, (sa / b).hypot(a * sb / (b * b)));
            let t = rel(
                og.temperature,
                og.stderr.temperature,
                oe.temperature,
                oe.stderr.temperature,
            );
            let nu = rel(
                og.collision_frequency,
                og.stderr.collision_frequency,
                oe.collision_frequency,
                oe.stderr.collision_frequency,
            );
            let allow = [
                bias::allowance(&gs, bias::Observable::Temperature),
                bias::allowance(&gs, bias::Observable::CollisionFrequency),
            ];
            eprintln!(
                "{} dt = {dt:.5}: T error {:+.4} ± {:.4} (allowance {:.4}), ν error {:+.4} ± {:.4} \
                 (allowance {:.4})",
                mode.name(),
                t.0,
                t.1,
                allow[0],
                nu.0,
                nu.1,
                allow[1]
            );
            for (k, (e, a)) in [t, nu].iter().zip(allow).enumerate() {
                assert!(
                    e.0.abs() <= a + 3.0 * e.1,
                    "{}: quantity {k} error {e:?} beyond allowance {a}",
                    mode.name()
                );
            }
            errs.push([t, nu]);
        }
        for (k, name) in ["T", "ν"].iter().enumerate() {
            let (a, b) = (errs[0][k], errs[1][k]);
            let se = a.1.hypot(b.1);
            assert!(
                b.0.abs() <= a.0.abs() + 2.0 * se,
                "{}: {name} error {:+.4} at dt, {:+.4} at dt/2 (± {se:.4})",
                mode.name(),
                a.0,
                b.0
            );
        }
    }
}

/// Mean depth of the overlapping pairs (d) and their number per grain at
/// the end of a step.
fn overlap_depth(s: &Scene, g: &[Grain]) -> (f64, f64) {
    let (mut sum, mut count) = (0.0, 0usize);
    for rep in g.chunks(s.grains) {
        for (i, a) in rep.iter().enumerate() {
            for b in &rep[i + 1..] {
                let dx = casimir::physics::lattice::min_image_x((a[0] - b[0]) as f64, s.lx);
                let dy = casimir::physics::lattice::min_image_x((a[1] - b[1]) as f64, s.ly);
                let depth = 1.0 - (dx * dx + dy * dy).sqrt();
                if depth > 1e-5 {
                    sum += depth;
                    count += 1;
                }
            }
        }
    }
    (sum / count.max(1) as f64, count as f64 / g.len() as f64)
}

/// The mechanism of the GPU's time-step error, measured without statistical
/// noise: contacts a step cannot resolve (a grain's third, or one whose
/// partner meets another grain first) are made one step late at overlapping
/// positions. In the dense box at the largest dt and at dt/2, sampled at
/// 20 step ends after 2 t0: the overlaps left per grain fall by at least a
/// factor 2 when dt is halved (their number per step goes like the rate of
/// contacts per step squared, their depth like the displacement per step).
#[test]
fn overlaps_left_by_late_contacts_shrink_with_dt() {
    let Some(ctx) = common::gpu::device() else {
        return;
    };
    let s0 = dense(&["run.replicas=1"]);
    let top = max_dt(&s0) / s0.units.time;
    let mut per = Vec::new();
    for dt in [top, top / 2.0] {
        let s = dense(&["run.replicas=1", &format!("gpu.dt={dt}")]);
        let mut e = GpuEngine::with_context(&s, ctx.clone()).unwrap();
        let mut ts: Vec<Tally> = vec![Tally::start(0, e.kinetic_energy()[0])];
        e.advance(2.0, &mut ts).unwrap();
        let (mut depth, mut number) = (0.0, 0.0);
        for k in 1..=20 {
            e.advance(2.0 + k as f64 * 25.0 * s.gpu.dt, &mut ts)
                .unwrap();
            let (d, n) = overlap_depth(&s, &e.read_grains());
            depth += d / 20.0;
            number += n / 20.0;
        }
        eprintln!("dt = {dt:.5}: {number:.2e} overlaps per grain, mean depth {depth:.2e} d");
        per.push(number * depth);
    }
    assert!(per[1] < 0.5 * per[0], "overlap per grain {per:?}");
}

/// White mode is the τ → 0 limit of the bath: in the dense box, where white
/// mode's velocity kurtosis and collision frequency differ from the event
/// engine's at τ = 0.1 t0 (docs/gpu-engine.md), the GPU in white mode at
/// half the largest dt agrees with the event engine at τ = 0.01 t0 on T, ν,
/// p and the kurtosis (the allowances of `bias.rs` plus three standard
/// errors). 8 replicas × 100 t0 against 32 seeds.
#[test]
#[ignore = "long: ~15 min on a software adapter"]
fn white_mode_matches_the_event_engine_at_short_tau() {
    let Some(ctx) = common::gpu::device() else {
        return;
    };
    let s = dense(&["bath.tau=0.01", "run.duration=100"]);
    let dt = max_dt(&s) / s.units.time / 2.0;
    let (lines, _, _) = both(&ctx, &s, dt, BathMode::White, 32);
    for l in &lines {
        eprintln!(
            "white vs τ = 0.01: {:<20} event {:>9.5} ± {:.5}  gpu {:>9.5} ± {:.5}  {:?}",
            l.name,
            l.event.unwrap_or(f64::NAN),
            l.event_stderr.unwrap_or(f64::NAN),
            l.gpu.unwrap_or(f64::NAN),
            l.gpu_stderr.unwrap_or(f64::NAN),
            l.verdict
        );
    }
    for name in [
        "temperature",
        "collision_frequency",
        "pressure",
        "velocity_kurtosis",
    ] {
        let l = lines.iter().find(|l| l.name == name).unwrap();
        assert!(l.agree, "{name}: {l:?}");
    }
}
