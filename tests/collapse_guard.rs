//! The collapse guard (docs/model.md, "The collapse guard"): contacts slower
//! than `collisions.collapse_speed` are elastic and counted. Checked where
//! it must act, a dense, very inelastic driven gas with a large guard
//! speed, on both engines.

mod common;

use casimir::engine::Engine;
use casimir::engine::gpu::GpuEngine;
use casimir::observe::Tally;

/// n = 0.7, α = 0.3, Γ = 1, τ = 0.1, in an L = 14 box (137 grains), with
/// contacts below 0.2 √(e0/m) elastic.
const DENSE: &str = r#"
version = 1
[box]
size = 14.0
[grains]
density = 0.7
[collisions]
restitution = 0.3
collapse_speed = 0.2
[bath]
gamma = 1.0
tau = 0.1
[run]
duration = 100.0
seed = 4
"#;

/// A guarded contact is elastic, so it adds its g_n² to Σ g_n² but nothing
/// to the dissipation: the contact rule over all collisions,
/// (1 − α²)/4 Σ g_n², exceeds the dissipation by exactly (1 − α²)/4 times
/// the guarded contacts' own Σ g_n² (tallied apart, to `rel` of the
/// dissipation: rounding), which is positive and below guarded · u² (each
/// guarded g_n is below the guard speed u). A guard that counted its
/// contacts but left them inelastic would leave no excess and fail here.
fn assert_guard_bound(t: &Tally, alpha: f64, u: f64, rel: f64, what: &str) {
    let c = 0.25 * (1.0 - alpha * alpha);
    let excess = c * t.normal_speed2 - t.energy_dissipated;
    let guarded = c * t.guarded_normal_speed2;
    let bound = t.guarded_contacts as f64 * u * u;
    let slack = rel * t.energy_dissipated;
    eprintln!(
        "{what}: {} of {} contacts guarded; rule − dissipated = {excess:.4e}, \
         (1 − α²)/4 Σ_guarded g_n² = {guarded:.4e}, Σ_guarded g_n² {:.4e} < {bound:.4e}",
        t.guarded_contacts, t.collisions, t.guarded_normal_speed2
    );
    assert!(
        (excess - guarded).abs() < slack,
        "{what}: the rule exceeds the dissipation by {excess}, the guarded contacts' share is {guarded}"
    );
    assert!(
        t.guarded_normal_speed2 > 0.0 && t.guarded_normal_speed2 < bound,
        "{what}: Σ_guarded g_n² = {} outside (0, {bound})",
        t.guarded_normal_speed2
    );
}

/// Event engine: the guard acts (here on a fifth of the contacts; the
/// summary's `events.collapse_guarded` is this count), the energy still
/// balances to 10⁻⁶ of the injection (every contact, guarded or not, is
/// booked exactly), and guarded contacts dissipate nothing (the bound
/// above). Without the guard this gas collapses (with collapse_speed = 0
/// the event engine stalls in ever more frequent collisions).
#[test]
fn collapse_guard_acts_in_a_dense_very_inelastic_gas_and_energy_still_balances() {
    let s = common::scene_text(DENSE, &[]);
    let out = common::run(&s);
    let t = out.recorder.total();
    assert!(out.counts.guarded > 0, "the guard never acted");
    assert_eq!(out.counts.guarded, t.guarded_contacts);
    let rel = t.energy_residual() / t.energy_injected;
    assert!(rel.abs() < 1e-6, "relative residual {rel}");
    let u = 0.2 * s.units.speed();
    assert_guard_bound(&t, s.restitution, u, 1e-9, "event");
    let (share, maxwell) = shares(&t, u);
    eprintln!("dense: guarded share {share:.4}, flux-weighted Maxwellian {maxwell:.4}");
}

/// Share of guarded contacts, and what it would be if colliding pairs'
/// normal speeds had the flux-weighted Maxwellian form p(g) ∝ g
/// exp(−g²/⟨g_n²⟩) (kinetic theory, docs/model.md section 4):
/// P(g < u) = 1 − exp(−u²/⟨g_n²⟩) with the measured ⟨g_n²⟩.
fn shares(t: &Tally, u: f64) -> (f64, f64) {
    let g2 = t.normal_speed2 / t.collisions as f64;
    (
        t.guarded_contacts as f64 / t.collisions as f64,
        1.0 - (-u * u / g2).exp(),
    )
}

/// Where the gas is nearly Maxwellian (n = 0.366, α = 0.99: ⟨g_n²⟩/4T =
/// 0.996, tests/driven_gas.rs) the guard takes the share of contacts that
/// kinetic theory gives, within 8% (with u = 1.6 √(e0/m) about 5% of the
/// contacts, 3000 of 6·10⁴: statistical error 2%). At Γ = 8, where
/// √(e0/m) is 2 in the engines' units, so that a guard speed left
/// unconverted would guard a quarter of that share. In the dense, very
/// inelastic gas above the share is 4.5 times the Maxwellian one: the
/// excess of slow repeated contacts that precede collapse.
#[test]
fn collapse_guard_takes_the_kinetic_theory_share_in_a_nearly_elastic_gas() {
    let s = common::scene_text(
        DENSE,
        &[
            "box.size=20",
            "grains.density=0.366",
            "collisions.restitution=0.99",
            "collisions.collapse_speed=1.6",
            "bath.gamma=8",
            "run.equilibration=20",
        ],
    );
    assert!((s.units.speed() - 2.0).abs() < 1e-12);
    let out = common::run(&s);
    let t = out.recorder.total();
    let (share, maxwell) = shares(&t, 1.6 * s.units.speed());
    eprintln!(
        "α = 0.99: {} contacts, guarded share {share:.4}, flux-weighted Maxwellian {maxwell:.4}",
        t.collisions
    );
    assert!((share / maxwell - 1.0).abs() < 0.08, "{share} vs {maxwell}");
    assert_guard_bound(&t, s.restitution, 1.6 * s.units.speed(), 1e-9, "α = 0.99");
}

/// GPU engine (shaders/common.wgsl `restitution`): the same scene, 2
/// replicas for 2 t0 at dt = 0.001: the guard acts, guarded contacts
/// dissipate nothing (bound above, to f32 rounding of the sums, 10⁻⁵), and
/// the energy balances within the engine's f32 tolerance (10⁻³, as in
/// tests/gpu_stability.rs).
#[test]
fn gpu_collapse_guard_acts_and_energy_still_balances() {
    let Some(ctx) = common::gpu::device() else {
        return;
    };
    let s = common::scene_text(
        DENSE,
        &["run.engine=\"gpu\"", "run.replicas=2", "gpu.dt=0.001"],
    );
    let mut e = GpuEngine::with_context(&s, ctx).unwrap();
    let mut ts = common::gpu::tallies(&s, &e);
    e.advance(2.0, &mut ts).unwrap();
    let mut total = Tally::default();
    let (mut res, mut inj) = (0.0, 0.0);
    for t in &ts {
        total.merge(t);
        res += t.energy_residual();
        inj += t.energy_injected;
    }
    assert!(total.guarded_contacts > 0, "the guard never acted");
    assert_eq!(e.counts().guarded, total.guarded_contacts);
    assert_guard_bound(&total, s.restitution, 0.2, 1e-5, "gpu");
    let rel = res / inj;
    eprintln!("gpu: energy residual {rel:.2e} of the injection");
    assert!(rel.abs() < 1e-3, "relative residual {rel}");
}
