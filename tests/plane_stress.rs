//! The normal stress through the midline and the edge
//! (`observe.plane_stress`): the momentum it tallies through the two planes
//! is, interval by interval, what the fluid between them and the intruders
//! exchange, and in a bulk elastic gas it is the gas's pressure.

mod common;

use casimir::observe::{Tally, plane};
use casimir::theory::eos;

/// Two elastic intruders in an elastic gas without a bath (L = 30 d,
/// D = 6 d at x = 10.5 and 19.5 d, 300 grains), advanced over 40 internal
/// time units: momentum is conserved in every contact, so the x-momentum
/// the right half-box x ∈ [L/2, L) gains is what the planes carry in
/// through the midline, less what they carry out through the edge, less
/// what the right intruder takes; likewise the left half. Both hold to
/// 10⁻⁹ of the momentum carried through the planes, which is some 200
/// times the intruders' own (1 704 against 8.7 internal units; so a wrong
/// sign of a part, a missed crossing or a contact counted twice would
/// show).
#[test]
fn momentum_through_the_planes_balances_each_half_box_exactly() {
    let scene = common::scene_text(
        r#"
version = 1
[box]
lx = 30.0
ly = 30.0
[grains]
count = 300
[collisions]
restitution = 1.0
[[intruders.list]]
x = 10.5
y = 15.0
diameter = 6.0
[[intruders.list]]
x = 19.5
y = 15.0
diameter = 6.0
[initial]
temperature = 1.0
[run]
duration = 40.0
equilibration = 0.0
window = 40.0
seed = 5
engine = "event"
[observe]
velocity_shape = false
plane_stress = 30
"#,
        &[],
    );
    let mut e = common::engine(&scene);
    let half = |e: &mut Box<dyn casimir::engine::Engine>| -> [f64; 2] {
        let (x, v) = (e.positions().remove(0), e.velocities().remove(0));
        let mut p = [0.0; 2];
        for (x, v) in x.iter().zip(&v) {
            p[usize::from(x.x >= 0.5 * scene.lx)] += v.x;
        }
        p
    };
    let before = half(&mut e);
    let mut tallies = vec![Tally::start(2, e.kinetic_energy()[0])];
    e.advance(40.0, &mut tallies).unwrap();
    let after = half(&mut e);
    let t = &tallies[0];
    let bins = 30;
    assert_eq!(t.plane_momentum.len(), 4 * bins);
    let block = |b: usize| -> f64 { t.plane_momentum[b * bins..(b + 1) * bins].iter().sum() };
    let (mid, edge) = (block(0) + block(1), block(2) + block(3));
    let carried: f64 = t.plane_momentum.iter().map(|p| p.abs()).sum();
    // Right half: gains mid − edge, loses what intruder 1 takes.
    let right = mid - edge - t.intruder_momentum[1][0];
    let left = edge - mid - t.intruder_momentum[0][0];
    for (name, got, want) in [
        ("right", after[1] - before[1], right),
        ("left", after[0] - before[0], left),
    ] {
        assert!(
            (got - want).abs() < 1e-9 * carried,
            "{name} half: momentum changed by {got}, the planes and the intruder give {want}"
        );
    }
    let taken = t.intruder_momentum[0][0].abs() + t.intruder_momentum[1][0].abs();
    assert!(
        carried > 100.0 * taken && taken > 0.0,
        "carried {carried}, taken {taken}"
    );
    // Each part is there: the kinetic part ~ n T, the collisional ~ p − n T.
    for b in 0..4 {
        assert!(block(b) > 0.0, "block {b}: {}", block(b));
    }
}

/// elastic-disks (n = 0.366 d⁻², L = 80 d, 2 000 t0 at T = 1 e0) with 4
/// bins on each plane: each plane's P_xx, kinetic plus collisional, is the
/// hard-disk pressure of Henderson's equation of state
/// (`theory::eos::pressure`, within 0.1% of the simulations it was fitted
/// to at this density) at the measured temperature, within 4 of its
/// block-averaged errors, which are below 0.5% (measured: 0.72825 ±
/// 0.00160 through the midline, 0.72834 ± 0.00147 through the edge,
/// against 0.72809); the kinetic part alone is n T (the momentum flux
/// n m⟨v_x²⟩ of an equilibrium gas) within 4 errors (0.3653 ± 0.0019
/// and 0.3663 ± 0.0017 against 0.366).
#[test]
fn planes_in_a_bulk_elastic_gas_carry_its_pressure() {
    let scene = common::preset(
        "elastic-disks",
        &[
            "observe.plane_stress=4",
            "run.duration=2000",
            "run.window=20",
        ],
    );
    let out = common::run(&scene);
    let obs = out.recorder.observables();
    let n = scene.grains as f64 / (scene.lx * scene.ly);
    let want = eos::pressure(n, obs.temperature);
    let profile = out.recorder.plane_profile();
    assert_eq!(profile.len(), 8);
    for name in plane::PLANES {
        let bins: Vec<_> = profile.iter().filter(|b| b.plane == name).collect();
        let k = bins.len() as f64;
        let mean = |f: &dyn Fn(&plane::PlaneBin) -> (f64, f64)| {
            let m = bins.iter().map(|b| f(b).0).sum::<f64>() / k;
            let e = bins.iter().map(|b| f(b).1.powi(2)).sum::<f64>().sqrt() / k;
            (m, e)
        };
        let (p, dp) = mean(&|b| (b.total.mean, b.total.stderr));
        let (pk, dpk) = mean(&|b| (b.kinetic.mean, b.kinetic.stderr));
        assert!(
            (p - want).abs() < 4.0 * dp && dp < 0.005 * want,
            "{name}: P_xx {p} ± {dp} against Henderson's {want}"
        );
        let nt = n * obs.temperature;
        assert!(
            (pk - nt).abs() < 4.0 * dpk,
            "{name}: kinetic P_xx {pk} ± {dpk} against n T = {nt}"
        );
    }
    // No intruders, no force to carry: the two planes agree.
    let f = out.recorder.plane_force().unwrap();
    assert!(f.total.mean.abs() < 4.0 * f.total.stderr, "{:?}", f.total);
}
