//! The elastic hard-disk gas (α = 1, no bath) against equilibrium theory.

mod common;

use casimir::engine::Engine;
use casimir::engine::event::EventEngine;
use casimir::observe::Tally;
use casimir::theory::eos;

/// Henderson, Mol. Phys. 30, 971 (1975): p/(nT) = 1 + 2φχ(φ) = 1.990 at
/// n = 0.366. Tolerance 1%: the equation of state itself is within 0.5% of
/// simulated hard disks at this density (Henderson's comparison), and
/// 200 t0 of 2342 grains give a statistical error near 0.1%.
#[test]
fn elastic_gas_matches_henderson_pressure() {
    let scene = common::preset("elastic-disks", &[]);
    let o = common::run(&scene).recorder.observables();
    let phi = eos::area_fraction(scene.density);
    let henderson = 1.0 + 2.0 * phi * eos::contact_value(phi);
    assert!((henderson - 1.990).abs() < 5e-4);
    let rel = o.reduced_pressure / henderson - 1.0;
    assert!(
        rel.abs() < 0.01,
        "p/(nT) = {} vs {henderson}",
        o.reduced_pressure
    );
}

/// Enskog collision frequency ν = 2 n d χ √(πT/m) (docs/model.md) at the
/// measured temperature, within 2%: Enskog's molecular chaos with
/// Henderson's χ is within about 1% of simulated equilibrium hard disks at
/// φ = 0.29 (measured here: +0.6%), and the statistical error is 0.1%.
#[test]
fn elastic_gas_collision_frequency_matches_enskog() {
    let scene = common::preset("elastic-disks", &[]);
    let o = common::run(&scene).recorder.observables();
    let enskog = eos::collision_frequency(scene.density, o.temperature);
    let rel = o.collision_frequency / enskog - 1.0;
    assert!(
        rel.abs() < 0.02,
        "ν = {} vs Enskog {enskog}",
        o.collision_frequency
    );
    // Elastic and undriven: the temperature stays the initial one.
    assert!((o.temperature - 1.0).abs() < 1e-9);
}

/// Elastic contacts conserve kinetic energy exactly; over 10⁶ collisions
/// the rounding error must stay below 10⁻⁹ relative.
#[test]
fn elastic_gas_conserves_kinetic_energy_over_a_million_collisions() {
    let scene = common::preset("elastic-disks", &[]);
    let mut e = EventEngine::new(&scene).unwrap();
    let e0 = e.kinetic_energy()[0];
    let mut tallies = vec![Tally::start(0, e0)];
    let mut t = 0.0;
    while e.counts().collisions < 1_000_000 {
        t += 10.0;
        e.advance(t, &mut tallies).unwrap();
    }
    let e1 = e.kinetic_energy()[0];
    assert!(
        ((e1 - e0) / e0).abs() < 1e-9,
        "relative drift {}",
        (e1 - e0) / e0
    );
    // Momentum starts at zero and is conserved by every contact.
    let p = e
        .velocities()
        .iter()
        .fold((0.0, 0.0), |s, v| (s.0 + v.x, s.1 + v.y));
    assert!(p.0.abs() < 1e-9 && p.1.abs() < 1e-9, "total momentum {p:?}");
}
