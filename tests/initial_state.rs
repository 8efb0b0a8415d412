//! The initial state: non-overlapping, clear of intruders, the requested
//! count, zero momentum and the requested temperature.

mod common;

use casimir::engine::Engine;
use casimir::engine::event::{EventEngine, check};

/// From dilute (random insertion) to n = 0.9 d⁻² (lattice), with two
/// intruders: no contact at all (strictly positive gaps), N from the density
/// over the area outside the intruders (docs/model.md), Σ p = 0 and
/// E_kin = N T_init to rounding.
#[test]
fn initial_state_is_overlap_free_at_rest_and_at_temperature_up_to_n_0_9() {
    for n in [0.05, 0.366, 0.5, 0.7, 0.8, 0.9] {
        let scene = common::preset(
            "paper-l60",
            &[
                &format!("grains.density={n}"),
                "box.size=30",
                "intruders.separation=12",
            ],
        );
        let free = 900.0 - 2.0 * std::f64::consts::PI * 16.0;
        assert_eq!(scene.grains, (n * free).round() as usize);
        let e = EventEngine::new(&scene).unwrap();
        assert_eq!(check::max_overlap(&e), 0.0, "n = {n}");
        let p = e
            .velocities()
            .iter()
            .fold((0.0, 0.0), |s, v| (s.0 + v.x, s.1 + v.y));
        assert!(
            p.0.abs() < 1e-10 && p.1.abs() < 1e-10,
            "n = {n}: momentum {p:?}"
        );
        let ke = e.kinetic_energy()[0];
        let want = scene.grains as f64 * scene.initial_temperature;
        assert!(
            (ke / want - 1.0).abs() < 1e-12,
            "n = {n}: E_kin {ke} vs {want}"
        );
    }
}
