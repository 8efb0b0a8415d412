//! No overlap in a hard case: dense, strongly inelastic, with intruders.

mod common;

use casimir::engine::Engine;
use casimir::engine::event::{EventEngine, check};
use casimir::observe::Tally;

const DENSE: &str = r#"
version = 1
[box]
size = 30.0
[grains]
density = 0.8
[collisions]
restitution = 0.5
[bath]
gamma = 1.0
tau = 0.1
[intruders]
diameter = 8.0
separation = 12.0
[run]
duration = 1.0
"#;

/// n = 0.8 d⁻², α = 0.5, two intruders 4 d apart, bath: after 10⁶ events
/// no pair overlaps by more than 10⁻⁹ d (rounding of contact distances of
/// O(10) coordinates is ~10⁻¹⁴ d), and the energy balance still closes.
#[test]
fn no_overlap_after_a_million_events_in_dense_inelastic_system() {
    let scene = common::scene_text(DENSE, &[]);
    let mut e = EventEngine::new(&scene).unwrap();
    assert!(check::max_overlap(&e) < 1e-9, "initial state overlaps");
    let mut tallies = vec![Tally::start(2, e.kinetic_energy()[0])];
    let mut t = 0.0;
    let mut worst: f64 = 0.0;
    while e.counts().total < 1_000_000 {
        t += 0.5;
        e.advance(t, &mut tallies).unwrap();
        worst = worst.max(check::max_overlap(&e));
    }
    assert!(worst < 1e-9, "overlap {worst}");
    let tally = &tallies[0];
    assert!(tally.intruder_collisions > 0);
    assert!((tally.energy_residual() / tally.energy_injected).abs() < 1e-6);
    assert!(e.kinetic_energy()[0].is_finite());
}
