//! The event scheduler against a brute-force next-event search over all
//! pairs (DynamO-style reference check), on random small systems.

mod common;

use casimir::engine::event::{EventEngine, check};
use casimir::observe::Tally;
use proptest::prelude::*;

fn scene(
    n: usize,
    l: f64,
    alpha: f64,
    bath: bool,
    intruder: bool,
    seed: u64,
) -> casimir::scene::Scene {
    let mut text = format!(
        "version = 1\n[box]\nsize = {l}\n[grains]\ncount = {n}\n[collisions]\nrestitution = {alpha}\n[initial]\ntemperature = 1.0\n[run]\nduration = 1.0\nseed = {seed}\n"
    );
    if bath {
        text += "[bath]\ngamma = 1.0\ntau = 0.05\n";
    }
    if intruder {
        text += &format!(
            "[intruders]\nlist = [{{ x = {}, y = {}, diameter = 2.0 }}]\n",
            0.5 * l,
            0.5 * l
        );
    }
    common::scene_text(&text, &[])
}

/// Cases per run: 48, or `PROPTEST_CASES` (.ci/run takes fewer in its
/// build with debug assertions, where each case costs six times as much).
fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(48)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases()))]

    /// Every event the scheduler executes is the earliest physical event of
    /// the whole system, as found by checking all pairs, intruders and kicks.
    #[test]
    fn scheduler_always_picks_the_earliest_event(
        n in 2usize..30,
        l in 4.0f64..9.0,
        alpha in 0.3f64..=1.0,
        bath in any::<bool>(),
        intruder in any::<bool>(),
        seed in 0u64..1000,
    ) {
        let free = l * l - if intruder { std::f64::consts::PI } else { 0.0 };
        prop_assume!((n as f64) / free < 0.35);
        let s = scene(n, l, alpha, bath, intruder, seed);
        let mut e = EventEngine::new(&s).unwrap();
        let mut tally = Tally::start(s.intruders.len(), 0.0);
        for _ in 0..300 {
            let Some((t, ev)) = e.next_physical(&mut tally) else { break };
            let (tb, evb) = check::brute_force_next(&e).expect("a physical event exists");
            let tol = 1e-9 * (1.0 + t.abs());
            prop_assert!((t - tb).abs() < tol, "scheduler {ev:?} at {t}, brute force {evb:?} at {tb}");
            e.step(&mut tally);
        }
        prop_assert!(check::max_overlap(&e) < 1e-9);
    }
}
