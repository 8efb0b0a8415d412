//! Forces on the intruders: zero in equilibrium, zero sideways when driven.

mod common;

/// paper-l60's geometry (L = 60, D = 8, R = 20) but elastic and undriven.
/// The intruders are not half a box apart (the inner gap is 12 d, the outer
/// 32 d), so no symmetry of the box forces ⟨F12⟩ = 0 (at R = L/2 a shift by
/// L/2 swaps the intruders and makes ⟨F12⟩ = 0 for any physics, the
/// driven gas's included).
const ELASTIC_PAIR: &str = r#"
version = 1
[box]
size = 60.0
[grains]
density = 0.366
[collisions]
restitution = 1.0
[intruders]
diameter = 8.0
separation = 20.0
[run]
duration = 2500.0
window = 10.0
seed = 3
"#;

/// Equilibrium (α = 1, no bath): the only force between the intruders is
/// the depletion force, which decays over a few grain diameters (the range
/// of the hard-disk pair correlation at n = 0.366); at a surface gap
/// R − D = 12 d it is zero within any reachable error. Asserted: F12 within
/// 3 standard errors (block averaging over 250 windows) of zero.
#[test]
fn equilibrium_fluid_exerts_no_force_between_intruders() {
    let scene = common::scene_text(ELASTIC_PAIR, &[]);
    let out = common::run(&scene);
    let f = out.recorder.observables().force.unwrap();
    eprintln!(
        "F12 = {:.5} ± {:.5} e0/d (sd {:.4}, plateau {}, block {})",
        f.mean, f.stderr, f.std, f.plateau, f.block
    );
    assert_eq!(f.count, 250);
    assert!(f.stderr > 0.0);
    assert!(
        f.mean.abs() < 3.0 * f.stderr,
        "F = {} ± {}",
        f.mean,
        f.stderr
    );
}

/// Driven inelastic fluid (paper-l60, shortened): the y-force (and each
/// intruder's y-force) vanishes by symmetry, within 3 standard errors.
#[test]
fn driven_fluid_exerts_no_mean_sideways_force() {
    let scene = common::preset("paper-l60", &["run.duration=1002", "run.equilibration=20"]);
    let out = common::run(&scene);
    let o = out.recorder.observables();
    let fy = o.force_y.unwrap();
    assert_eq!(fy.count, 30);
    assert!(
        fy.mean.abs() < 3.0 * fy.stderr,
        "Fy = {} ± {}",
        fy.mean,
        fy.stderr
    );
    for f in &o.intruder_force {
        assert!(
            f[1].mean.abs() < 3.0 * f[1].stderr,
            "Fy = {} ± {}",
            f[1].mean,
            f[1].stderr
        );
    }
    // Every window received momentum: the intruders are hit.
    assert!(out.counts.intruder_collisions > 1000);
}
