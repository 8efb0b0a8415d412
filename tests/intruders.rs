//! Forces on the intruders: zero in equilibrium, zero sideways when driven.

mod common;

/// paper-l60's geometry but elastic and undriven: an equilibrium fluid
/// exerts no net force between the intruders beyond what its (short-range)
/// depletion structure gives, which at R − D = 12 d is zero within error.
const ELASTIC_PAIR: &str = r#"
version = 1
[box]
size = 40.0
[grains]
density = 0.366
[collisions]
restitution = 1.0
[intruders]
diameter = 8.0
separation = 20.0
[run]
duration = 2000.0
window = 10.0
seed = 3
"#;

/// Equilibrium (α = 1, no bath): F within 3 standard errors of zero.
#[test]
fn equilibrium_fluid_exerts_no_force_between_intruders() {
    let scene = common::scene_text(ELASTIC_PAIR, &[]);
    let out = common::run(&scene);
    let f = out.recorder.observables().force.unwrap();
    assert_eq!(f.count, 200);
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
