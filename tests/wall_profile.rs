//! The intruders' wall stress profile (`observe.wall_profile`): its bins
//! add up to the force the engine's momentum tally gives, window by window
//! and half by half,
//! and in a dilute elastic gas every bin presses with the gas's pressure
//! from the second virial coefficient of a disc against a curved wall.

mod common;

use casimir::observe::wall::{contact_radius, implied_force};

/// paper-l60 (two intruders, 3 600 bins of 0.1°, 10 windows of 10 t0):
/// each window's bins imply each intruder's force within the binning's
/// bound, Σ σ_b a Δθ · Δθ/2 (a contact's n̂ is at most Δθ/2 from its bin's
/// middle), while the forces themselves are many times that bound (so a
/// wrong angle, sign or radius would show). The halves facing and away
/// from the neighbour add up to each intruder's mean push away from it, and
/// the pair's mean push to F12, within twice the mean per-window bound (the
/// two intruders' bounds are alike).
#[test]
fn wall_profile_adds_up_to_each_intruders_force() {
    let bins = 3600;
    let scene = common::preset(
        "paper-l60",
        &[
            "run.equilibration=2",
            "run.duration=100",
            "run.window=10",
            &format!("observe.wall_profile={bins}"),
        ],
    );
    let out = common::run(&scene);
    let windows = &out.recorder.windows;
    assert_eq!(windows.len(), 10);
    let dtheta = std::f64::consts::TAU / bins as f64;
    let mut force_scale = 0.0;
    let mut bound_scale = 0.0;
    for w in windows {
        assert_eq!(w.wall_stress.len(), 2 * bins);
        for (k, intruder) in scene.intruders.iter().enumerate() {
            let stress = &w.wall_stress[k * bins..(k + 1) * bins];
            let a = contact_radius(intruder);
            let f = implied_force(stress, a);
            let bound = stress.iter().map(|s| s * a * dtheta).sum::<f64>() * dtheta / 2.0;
            let want = w.intruder_force[k];
            for c in 0..2 {
                assert!(
                    (f[c] - want[c]).abs() <= bound,
                    "window {}, intruder {k}, component {c}: {} vs {} (bound {bound})",
                    w.index,
                    f[c],
                    want[c]
                );
            }
            force_scale += want[0].abs() + want[1].abs();
            bound_scale += 2.0 * bound;
        }
    }
    assert!(
        force_scale > 20.0 * bound_scale,
        "forces {force_scale} against bounds {bound_scale}"
    );
    // The mean profile written out is the windows' mean.
    let profile = out.recorder.wall_profile();
    assert_eq!(profile.len(), 2 * bins);
    let mean: f64 = windows.iter().map(|w| w.wall_stress[5]).sum::<f64>() / 10.0;
    assert!((profile[5].stress.mean - mean).abs() <= 1e-12 * mean.abs().max(1.0));
    assert_eq!((profile[bins].intruder, profile[bins].bin), (1, 0));
    // The halves: intruder 0 (x = 24 d) has its neighbour at +x, intruder 1
    // at −x; the near half pushes each away, the far half toward, and both
    // together give the tally's push away, −F·ê, whose pair mean is F12.
    let halves = out.recorder.wall_halves();
    assert_eq!(halves.len(), 2);
    assert_eq!((halves[0].toward, halves[1].toward), (0.0, 180.0));
    let mean_of = |f: &dyn Fn(&casimir::observe::WindowRecord) -> f64| {
        windows.iter().map(f).sum::<f64>() / windows.len() as f64
    };
    let away = [
        -mean_of(&|w| w.intruder_force[0][0]),
        mean_of(&|w| w.intruder_force[1][0]),
    ];
    let bound = bound_scale / (2.0 * windows.len() as f64);
    for (h, want) in halves.iter().zip(away) {
        assert!(h.near.mean > 0.0 && h.far.mean < 0.0, "{h:?}");
        assert!((h.near.mean + h.far.mean - h.total.mean).abs() < 1e-9);
        assert!(
            (h.total.mean - want).abs() <= bound,
            "intruder {}: {} vs {want}",
            h.intruder,
            h.total.mean
        );
    }
    let f12 = mean_of(&|w| w.force_x);
    let pair = 0.5 * (halves[0].total.mean + halves[1].total.mean);
    assert!((pair - f12).abs() <= bound, "{pair} vs F12 {f12}");
}

/// Area of the lens where a disc of radius r centred on a circle of radius
/// R overlaps the disc that circle bounds.
fn lens(r: f64, big: f64) -> f64 {
    let d = big;
    let a1 = r * r * ((d * d + r * r - big * big) / (2.0 * d * r)).acos();
    let a2 = big * big * ((d * d + big * big - r * r) / (2.0 * d * big)).acos();
    let k = 0.5 * ((-d + r + big) * (d + r - big) * (d - r + big) * (d + r + big)).sqrt();
    a1 + a2 - k
}

/// A dilute elastic gas about one fixed disc (n ≈ 0.02 d⁻², D = 10 d,
/// 10⁵ t0 in 500 windows, some 5 000 contacts a bin). At rest the wall's
/// normal stress is the momentum flux of the grains at contact,
/// n_c m⟨v_n²⟩ = n_c T, and to first order in density the contact density
/// is n_c = n (1 + n A), A the part of a grain's excluded disc (radius d)
/// inside the intruder's (radius a = (D + d)/2) when the grain touches it:
/// the lens area, π/2 d² less a curvature correction (for a flat wall
/// n A = B₂ n, B₂ = π d²/2, the hard discs' second virial coefficient,
/// and the stress is the gas's pressure). So every one of the 8 bins
/// presses with n T (1 + n A) within 3.5 block errors, the mean of the
/// bins within 3 errors of its own (0.6%): fine enough to tell n A (2.9%)
/// from none and a from D/2 (10%). T is the grains' mean kinetic energy
/// per grain in the intruder's frame, the lab's.
#[test]
fn dilute_gas_presses_each_bin_with_its_pressure() {
    let scene = common::scene_text(
        r#"
version = 1
[box]
lx = 100.0
ly = 100.0
[grains]
count = 198
[collisions]
restitution = 1.0
[[intruders.list]]
x = 50.0
y = 50.0
diameter = 10.0
[initial]
temperature = 1.0
[run]
duration = 100000.0
equilibration = 200.0
window = 200.0
seed = 11
engine = "event"
[observe]
velocity_shape = false
wall_profile = 8
"#,
        &[],
    );
    let out = common::run(&scene);
    let total = out.recorder.total();
    let a = contact_radius(&scene.intruders[0]);
    // Grain centres per area they can reach (outside the circle of radius a).
    let n = scene.grains as f64 / (scene.lx * scene.ly - std::f64::consts::PI * a * a);
    let t_lab =
        total.kinetic_time_integral / (total.duration * scene.grains as f64) / scene.units.energy;
    let want = n * t_lab * (1.0 + n * lens(1.0, a));
    let profile = out.recorder.wall_profile();
    assert_eq!(profile.len(), 8);
    let mut var = 0.0;
    let mut mean = 0.0;
    for b in &profile {
        let s = b.stress;
        assert!(
            (s.mean - want).abs() < 3.5 * s.stderr,
            "bin {}: {} ± {} vs n T (1 + n A) = {want}",
            b.bin,
            s.mean,
            s.stderr
        );
        mean += s.mean / 8.0;
        var += s.stderr * s.stderr / 64.0;
    }
    let err = var.sqrt();
    assert!(err < 0.007 * want, "error {err} too large to tell n A");
    assert!(
        (mean - want).abs() < 3.0 * err,
        "mean {mean} ± {err} vs n T (1 + n A) = {want} (n T alone: {})",
        n * t_lab
    );
}

/// Windows (0.2 t0, about 0.1 contacts each) in which a grain touches an
/// intruder, or none does: every
/// window still has all bins of both intruders, zero where nothing
/// touched, so that no window is left out of the mean or binned wrong.
#[test]
fn windows_without_contacts_keep_every_bin() {
    let scene = common::scene_text(
        r#"
version = 1
[box]
lx = 100.0
ly = 100.0
[grains]
count = 400
[collisions]
restitution = 1.0
[[intruders.list]]
x = 30.0
y = 50.0
diameter = 4.0
[[intruders.list]]
x = 70.0
y = 50.0
diameter = 4.0
[initial]
temperature = 1.0
[run]
duration = 40.0
equilibration = 1.0
window = 0.2
seed = 5
engine = "event"
[observe]
velocity_shape = false
wall_profile = 6
"#,
        &[],
    );
    let out = common::run(&scene);
    let windows = &out.recorder.windows;
    assert_eq!(windows.len(), 200);
    assert!(windows.iter().all(|w| w.wall_stress.len() == 12));
    let empty = windows
        .iter()
        .filter(|w| w.wall_stress.iter().all(|&s| s == 0.0))
        .count();
    assert!(empty > 0 && empty < 200, "{empty} windows without contacts");
    assert!(
        out.recorder
            .wall_profile()
            .iter()
            .all(|b| b.stress.count == 200)
    );
}
