//! The driven inelastic gas: steady state near mean field, the Enskog
//! collision frequency, dissipation by the contact rule, reduced units that
//! do not depend on Γ, the fluctuation correction that vanishes as α → 1,
//! and the energy balance window by window.

mod common;

use casimir::engine::gpu::GpuEngine;
use casimir::observe::{Observables, Tally};
use casimir::output::RunOutcome;
use casimir::scene::Scene;
use casimir::theory::eos;
use casimir::theory::meanfield::HomogeneousState;
use std::sync::OnceLock;

/// driven-bulk (L = 60, n = 0.366, α = 0.8, Γ = 1, τ = 0.1), 1002 t0 after
/// 50 t0: one run shared by the tests that read it (about 2·10⁶ collisions).
fn driven_bulk() -> &'static (Scene, RunOutcome) {
    static RUN: OnceLock<(Scene, RunOutcome)> = OnceLock::new();
    RUN.get_or_init(|| {
        let scene = common::preset(
            "driven-bulk",
            &["run.duration=1002", "run.equilibration=50"],
        );
        let out = common::run(&scene);
        (scene, out)
    })
}

/// driven-bulk (n = 0.366, α = 0.8, Γ = 1): the mean-field balance
/// Γ = ζ(T0) T0 gives T0 = 1.84 e0 (Cattuto et al. 2006); fluctuations and
/// velocity correlations move the measured value (theory::temperature puts
/// the fluctuation correction alone at +25% in this box), so the bound is
/// loose, 40% either side (the measured value, 2.00 e0, is pinned by the
/// tests below: the collision frequency and the dissipation per
/// collision). The
/// temperature must also be steady: the second half of the run within 5%
/// of the first (window-to-window scatter is ~3%).
#[test]
fn driven_bulk_reaches_a_steady_temperature_near_mean_field() {
    let (scene, out) = driven_bulk();
    let reference = HomogeneousState::driven(0.366, 0.8, 1.0).temperature;
    assert!((reference - 1.84).abs() < 0.005);
    // T0 at the scene's actual density (N is rounded to an integer).
    let t0 = HomogeneousState::driven(scene.density, 0.8, 1.0).temperature;
    let o = out.recorder.observables();
    assert!(
        (o.temperature / t0 - 1.0).abs() < 0.4,
        "T = {} vs T0 = {t0}",
        o.temperature
    );
    let w = &out.recorder.windows;
    assert_eq!(w.len(), 30);
    let half = |s: &[casimir::observe::WindowRecord]| {
        s.iter().map(|r| r.temperature).sum::<f64>() / s.len() as f64
    };
    let (a, b) = (half(&w[..15]), half(&w[15..]));
    assert!(
        (a / b - 1.0).abs() < 0.05,
        "first half {a}, second half {b}"
    );
    // In the steady state the bath injects Γ = 1 e0/t0 per grain on average
    // (docs/model.md); over 1000 t0 the Poisson noise of the kicks is < 1%.
    assert!(
        (o.injection_rate - 1.0).abs() < 0.02,
        "injection {}",
        o.injection_rate
    );
}

/// Enskog's collision frequency 2nχ√(πT/m) (docs/model.md, section 4; χ
/// from Henderson) at the measured temperature, within 3%: the size of the
/// velocity correlations of a driven gas at α = 0.8 (kinetic theory beyond
/// molecular chaos puts them at a few per cent; measured on driven-bulk:
/// ν/ν_Enskog = 0.980, at α = 0.5 1.13, at α = 0.99 0.997); the
/// statistical error is 0.2%.
#[test]
fn driven_collision_frequency_matches_enskog_at_the_measured_temperature() {
    let (scene, out) = driven_bulk();
    let o = out.recorder.observables();
    let enskog = eos::collision_frequency(scene.density, o.temperature);
    let rel = o.collision_frequency / enskog - 1.0;
    eprintln!(
        "ν = {:.4} ± {:.4} t0⁻¹ at T = {:.4} e0, Enskog {enskog:.4}: ratio − 1 = {rel:+.4}",
        o.collision_frequency, o.stderr.collision_frequency, o.temperature
    );
    assert!(rel.abs() < 0.03, "ν/ν_Enskog − 1 = {rel}");
}

/// A freely cooling gas (α = 0.9, no bath, n = 0.2, T = 1 at the start) in
/// intervals of `chunk`: per interval, the kinetic energy of the
/// velocities at its ends (summed here from `Engine::velocities`, not by
/// the engine), the energy the contacts say they dissipated, the
/// collisions and the time-averaged temperature.
fn cooling_intervals(e: &mut dyn casimir::engine::Engine, chunk: f64, n: usize) -> Vec<[f64; 5]> {
    let energy = |e: &mut dyn casimir::engine::Engine| -> Vec<f64> {
        e.velocities()
            .iter()
            .map(|v| v.iter().map(|w| 0.5 * w.norm2()).sum())
            .collect()
    };
    let start = e.time();
    let mut out = Vec::new();
    for k in 1..=n {
        let before = energy(e);
        let mut ts: Vec<Tally> = before.iter().map(|&x| Tally::start(0, x)).collect();
        e.advance(start + k as f64 * chunk, &mut ts).unwrap();
        let after = energy(e);
        let grains = e.velocities()[0].len();
        for (r, t) in ts.iter().enumerate() {
            out.push([
                before[r],
                after[r],
                t.energy_dissipated,
                t.collisions as f64,
                t.temperature(grains),
            ]);
        }
    }
    out
}

const COOLING: &str = "version = 1\n[box]\nsize = 60.0\n[grains]\ndensity = 0.3\n\
                       [collisions]\nrestitution = 0.95\n[initial]\ntemperature = 1.0\n\
                       [run]\nduration = 16.0\nseed = 8\n";

/// Each grain–grain contact dissipates (1 − α²) m g_n²/4 (docs/model.md).
/// Two independent checks on a freely cooling gas (L = 40, 320 grains,
/// 8 intervals of 0.5 t0, about 10⁴ collisions): the energy the velocities
/// lose in each interval is what the contacts' sum says they dissipated,
/// to rounding (10⁻⁹ of the energy); and the loss per collision is
/// (1 − α²) T, the contact rule averaged over uncorrelated Maxwellian pairs
/// (⟨g_n²⟩ = 4T/m over collisions, as the elastic test below measures),
/// within 3%: the statistical error is 1% (g_n² exponential, relative sd
/// 1), the homogeneous cooling state's a₂ and velocity correlations at
/// α = 0.9 and n = 0.2 move it by less than 1%. A rule with α for α², a
/// dissipation sum left empty or doubled, or a contact that loses the
/// tangential velocity, fails one or the other.
#[test]
fn a_cooling_gas_loses_what_its_contacts_dissipate_by_the_rule() {
    let scene = common::scene_text(COOLING, &[]);
    let mut e = common::engine(&scene);
    let rows = cooling_intervals(e.as_mut(), 1.0, 16);
    check_cooling(&scene, &rows, 1e-9, "event");
}

fn check_cooling(scene: &Scene, rows: &[[f64; 5]], exact: f64, what: &str) {
    let alpha = scene.restitution;
    let (mut lost, mut rule, mut collisions) = (0.0, 0.0, 0.0);
    for r in rows {
        let [before, after, dissipated, c, t] = *r;
        assert!(
            ((before - after) - dissipated).abs() < exact * before,
            "{what}: the velocities lost {} but the contacts dissipated {dissipated}",
            before - after
        );
        lost += dissipated;
        rule += (1.0 - alpha * alpha) * t * c;
        collisions += c;
    }
    eprintln!(
        "{what}: {collisions} collisions, loss per collision over (1 − α²)T = {:.4}",
        lost / rule
    );
    assert!(collisions > 5000.0, "{collisions} collisions");
    assert!((lost / rule - 1.0).abs() < 0.03, "{what}: {}", lost / rule);
}

/// The same on the GPU engine (4 replicas at dt = 0.002): the velocities'
/// loss against the contacts' f32 sums to 10⁻⁵ of the energy, and the loss
/// per collision against (1 − α²)T within 3%. A g_n² or dissipation slot
/// left empty, added by both grains of a pair, or filled after the contact
/// (α² g_n²) would miss by 100%, 50% or 1 − α² = 19%.
#[test]
fn gpu_cooling_gas_loses_what_its_contacts_dissipate_by_the_rule() {
    let Some(ctx) = common::gpu::device() else {
        return;
    };
    let s = common::scene_text(
        COOLING,
        &["run.engine=\"gpu\"", "box.size=40", "run.replicas=8"],
    );
    let mut g = GpuEngine::with_context(&s, ctx).unwrap();
    let rows = cooling_intervals(&mut g, 1.0, 16);
    check_cooling(&s, &rows, 1e-5, "GPU");
}

/// An elastic gas in equilibrium has no velocity correlations: colliding
/// pairs sample the Maxwellian weighted by |g_n|, p(g_n) ∝ |g_n|
/// exp(−m g_n²/4T), so ⟨g_n²⟩ = 4T/m (kinetic theory of hard disks; e.g.
/// Chapman and Cowling). L = 40 (586 grains), 100 t0 (6.5·10⁴
/// collisions; g_n² is exponentially distributed, relative sd 1):
/// statistical error 0.4%, finite-N (microcanonical) corrections
/// O(1/N) = 0.2%; tolerance 1.5%. Measured: 1.001.
#[test]
fn elastic_collisions_sample_the_maxwellian_normal_speed() {
    let s = common::preset(
        "elastic-disks",
        &["box.size=40", "run.duration=100", "run.equilibration=5"],
    );
    let out = common::run(&s);
    let t = out.recorder.total();
    let o = out.recorder.observables();
    let r = t.normal_speed2 / t.collisions as f64 / (4.0 * o.temperature);
    eprintln!(
        "elastic ⟨g_n²⟩/4T = {r:.4} over {} collisions",
        t.collisions
    );
    assert!((r - 1.0).abs() < 0.015, "⟨g_n²⟩/4T = {r}");
}

/// Reduced results of `scene` over `seeds`: per seed, [T, ν, p, F12, sd of
/// F12 over windows] and their standard errors (the last from the windows'
/// count, 1/√(2(n − 1)) relative).
fn reduced(text: &str, sets: &[&str], seeds: u64) -> Vec<([f64; 5], [f64; 5])> {
    (1..=seeds)
        .map(|seed| {
            let mut all: Vec<&str> = sets.to_vec();
            let s = format!("run.seed={seed}");
            all.push(&s);
            let scene = common::scene_text(text, &all);
            let o: Observables = common::run(&scene).recorder.observables();
            let (f, fe, sd, sde) = match &o.force {
                Some(f) => (
                    f.mean,
                    f.stderr,
                    f.std,
                    f.std / (2.0 * (f.count as f64 - 1.0)).sqrt(),
                ),
                None => (0.0, 0.0, 0.0, 0.0),
            };
            (
                [o.temperature, o.collision_frequency, o.pressure, f, sd],
                [
                    o.stderr.temperature,
                    o.stderr.collision_frequency,
                    o.stderr.pressure,
                    fe,
                    sde,
                ],
            )
        })
        .collect()
}

/// Means over seeds and their errors.
fn pooled(v: &[([f64; 5], [f64; 5])]) -> ([f64; 5], [f64; 5]) {
    let k = v.len() as f64;
    let mut m = [0.0; 5];
    let mut e = [0.0; 5];
    for (x, s) in v {
        for q in 0..5 {
            m[q] += x[q] / k;
            e[q] += s[q] * s[q] / (k * k);
        }
    }
    (m, e.map(f64::sqrt))
}

/// Asserts that the first `n` quantities of two pooled sets agree within 4
/// combined standard errors (and names which quantity did not).
fn assert_same_reduced(a: &([f64; 5], [f64; 5]), b: &([f64; 5], [f64; 5]), n: usize, what: &str) {
    let names = ["T/e0", "ν·t0", "p d²/e0", "F12 d/e0", "sd(F12) d/e0"];
    for (q, name) in names.iter().enumerate().take(n) {
        // (Plus rounding: T/e0 of an elastic gas is 1 to 10⁻¹⁴.)
        let err = (a.1[q].powi(2) + b.1[q].powi(2)).sqrt() + 1e-9 * a.0[q].abs();
        eprintln!(
            "{what}: {name}: {:.5} ± {:.5} vs {:.5} ± {:.5}",
            a.0[q], a.1[q], b.0[q], b.1[q]
        );
        assert!(
            (a.0[q] - b.0[q]).abs() <= 4.0 * err,
            "{what}: {name} differs: {} vs {} (± {err})",
            a.0[q],
            b.0[q]
        );
    }
}

/// A small driven box with intruders (L = 20, n = 0.366, α = 0.8, D = 4 at
/// R = 8; 400 t0 in windows of 4 t0).
fn small_driven_pair() -> String {
    common::scenes::driven_pair("[run]\nduration = 400.0\nequilibration = 20.0\nwindow = 4.0\n")
}

/// Units (docs/model.md, section 2): with Γ = 8 instead of 1 the time unit
/// t0 = Γ^(−1/3) halves and e0 = Γ^(2/3) quadruples; the scene is the same
/// in t0 and e0, so its reduced results (T/e0, ν·t0, p d²/e0, F12 d/e0 and
/// its window-to-window spread) must agree within statistical error (the
/// two runs diverge by chaos). A wrong exponent in src/scene/units.rs
/// would show as a factor 2 or 4. Pooled over 3 seeds; the standard errors
/// are 0.3–1% (T, ν, p) and 8% (the spread), tolerance 4 combined errors.
#[test]
fn reduced_results_of_a_driven_gas_do_not_depend_on_gamma() {
    let one = pooled(&reduced(&small_driven_pair(), &["bath.gamma=1"], 3));
    let eight = pooled(&reduced(&small_driven_pair(), &["bath.gamma=8"], 3));
    assert_same_reduced(&one, &eight, 5, "Γ = 1 vs 8");
    // F·D/T0 with the mean-field T0 in e0 (what summary.json reports) is
    // then the same too; the reference state itself is Γ-free in e0.
    let s1 = common::scene_text(&small_driven_pair(), &["bath.gamma=1"]);
    let s8 = common::scene_text(&small_driven_pair(), &["bath.gamma=8"]);
    let ratio = s8.initial_temperature / s1.initial_temperature;
    assert!((ratio - 4.0).abs() < 1e-12, "initial temperatures {ratio}");
}

/// An elastic gas without bath (L = 20, n = 0.366): the initial temperature
/// is the energy unit and t0 = d√(m/T_init), so T_init = 4 gives the
/// reduced results of T_init = 1 (T/e0 = 1, ν·t0, p d²/e0) within
/// statistical error; a wrong exponent would give a factor 2 or 4.
#[test]
fn reduced_results_of_an_elastic_gas_do_not_depend_on_the_initial_temperature() {
    let text = "version = 1\n[box]\nsize = 20.0\n[grains]\ndensity = 0.366\n[collisions]\n\
                restitution = 1.0\n[run]\nduration = 200.0\nequilibration = 5.0\n";
    let one = pooled(&reduced(text, &["initial.temperature=1"], 3));
    let four = pooled(&reduced(text, &["initial.temperature=4"], 3));
    assert!((one.0[0] - 1.0).abs() < 1e-9 && (four.0[0] - 1.0).abs() < 1e-9);
    assert_same_reduced(&one, &four, 3, "T_init = 1 vs 4");
}

/// T/T0 − 1 and its error for the driven gas at restitution `alpha` (Γ = 1,
/// τ = 0.1, n = 0.366) in an L × L box, over `duration` t0 after 50 t0.
fn fluctuation_correction(l: f64, alpha: f64, duration: f64) -> (f64, f64) {
    let s = common::preset(
        "driven-bulk",
        &[
            &format!("box.size={l}"),
            &format!("collisions.restitution={alpha}"),
            &format!("run.duration={duration}"),
            "run.equilibration=50",
        ],
    );
    let t0 = HomogeneousState::driven(s.density, alpha, 1.0).temperature;
    let o = common::run(&s).recorder.observables();
    (o.temperature / t0 - 1.0, o.stderr.temperature / t0)
}

/// The driven state's temperature departs from mean field through the
/// velocity correlations (the k⁻² structure factors of van Noije et al.,
/// PRE 59, 4326 (1999), docs/model.md section 6), whose prefactors vanish
/// with 1 − α² at fixed Γ: T/T0 − 1 must shrink toward zero as α → 1.
/// Short version, L = 30: at α = 0.5 it is +0.175 ± 0.008, at α = 0.95
/// +0.017 ± 0.005 (measured); asserted: the α = 0.95 value at least three
/// combined errors closer to zero than the α = 0.5 one, and below 0.05.
#[test]
fn fluctuation_correction_to_the_temperature_shrinks_as_restitution_nears_one() {
    let (c5, e5) = fluctuation_correction(30.0, 0.5, 300.0);
    let (c95, e95) = fluctuation_correction(30.0, 0.95, 300.0);
    eprintln!("T/T0 − 1: α = 0.5 {c5:+.4} ± {e5:.4}; α = 0.95 {c95:+.4} ± {e95:.4}");
    assert!(c5 > 0.0, "α = 0.5: {c5}");
    assert!(
        c5 - c95.abs() > 3.0 * (e5 * e5 + e95 * e95).sqrt(),
        "{c5} ± {e5} vs {c95} ± {e95}"
    );
    assert!(c95.abs() < 0.05, "α = 0.95: {c95}");
}

/// Long version: driven-bulk's box (L = 60) at α = 0.5, 0.8, 0.95, 0.99,
/// 5000 t0 each (about 2 minutes): T/T0 − 1 decreases monotonically (each
/// step by more than two combined errors where the errors allow) and at
/// α = 0.99 is within 0.02 of zero.
#[test]
#[ignore = "long: four 5000 t0 driven runs at L = 60, about 2 minutes"]
fn fluctuation_correction_to_the_temperature_vanishes_as_restitution_goes_to_one() {
    let alphas = [0.5, 0.8, 0.95, 0.99];
    let c: Vec<(f64, f64)> = alphas
        .iter()
        .map(|&a| fluctuation_correction(60.0, a, 5000.0))
        .collect();
    for (a, (x, e)) in alphas.iter().zip(&c) {
        eprintln!("α = {a}: T/T0 − 1 = {x:+.4} ± {e:.4}");
    }
    for w in c.windows(2) {
        let (a, b) = (w[0], w[1]);
        assert!(
            a.0 - b.0 > 2.0 * (a.1 * a.1 + b.1 * b.1).sqrt(),
            "{a:?} then {b:?}"
        );
    }
    assert!(c[3].0.abs() < 0.02, "α = 0.99: {:?}", c[3]);
}

/// Energy balance: ΔE_kin = injected − dissipated, to 10⁻⁶ relative in every
/// force window of a driven inelastic run with intruders (paper-l60, ten
/// windows of 33.4 t0 from the start) and over the run (the engine accounts
/// every contact and kick exactly; only rounding remains). Each window's
/// tally is taken from the engine itself, as the simulation loop does.
#[test]
fn energy_balance_closes_window_by_window_in_a_driven_inelastic_run() {
    let scene = common::preset("paper-l60", &["run.duration=334", "run.equilibration=0"]);
    let mut e = common::engine(&scene);
    let window = scene.window.unwrap();
    let windows = (scene.duration / window).round() as u64;
    assert_eq!(windows, 10);
    let mut total = Tally::start(scene.intruders.len(), e.kinetic_energy()[0]);
    for k in 1..=windows {
        let mut t = vec![Tally::start(scene.intruders.len(), e.kinetic_energy()[0])];
        e.advance(k as f64 * window, &mut t).unwrap();
        let t = &t[0];
        assert!(t.energy_injected > 0.0 && t.energy_dissipated > 0.0);
        assert!(t.intruder_collisions > 0, "window {k}: intruders not hit");
        let rel = t.energy_residual() / t.energy_injected;
        assert!(rel.abs() < 1e-6, "window {k}: relative residual {rel}");
        total.merge(t);
    }
    let rel = total.energy_residual() / total.energy_injected;
    assert!(rel.abs() < 1e-6, "run: relative residual {rel}");
}
