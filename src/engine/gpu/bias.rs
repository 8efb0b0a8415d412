//! What the GPU engine gives up: its stated bias allowance for each shared
//! observable at a time step, the numbers `casimir validate` adds to the
//! statistical errors before it calls two runs different.
//!
//! The time-step error grows with the step: the allowance is a·s for each
//! observable, s = dt/dt_max the step as a fraction of the largest accepted
//! ([`super::max_dt`], where the rms displacement per step is the same
//! fraction of the cell skin at any density and temperature). The
//! coefficients are the two-standard-error bounds |error| + 2σ at s = 1 of
//! the sweeps ([`MEASURED_ON`]), the largest over them; the errors they
//! come from are listed in docs/gpu-engine.md ("What the GPU engine gives
//! up"), where a re-measurement is recorded. The bound is linear in s. The
//! count of contacts per grain and step, ν_E·dt, does not order the errors
//! and is not used. σ_F's allowance is the temperature's, by σ_F² ∝ T; for
//! boxes larger than those swept the allowance is an extrapolation.

use super::max_dt;
use crate::scene::Scene;
use crate::scene::timestep::reference_temperature_of as reference_temperature;
use crate::theory::eos;

/// The sweeps the coefficients come from.
pub const MEASURED_ON: &str = "casimir accuracy against the event engine on driven boxes \
     (α = 0.8, Γ = 1, τ = 0.1 t0) at n = 0.366 d⁻² in L = 20 and 60 d and at n = 0.8 d⁻² in \
     L = 14 d (8 replicas × 200 t0 against 32 seeds) and on paper-l60, dt from the largest \
     accepted down to 1/16 of it, in both bath modes";

/// An observable with a stated allowance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Observable {
    /// Temperature (relative allowance; also used for the drift energy).
    Temperature,
    /// Collision frequency (relative).
    CollisionFrequency,
    /// Virial pressure (relative; also the mean forces, which are pressure
    /// differences).
    Pressure,
    /// Standard deviation of the window force (relative).
    ForceStd,
    /// Excess kurtosis of a velocity component (absolute).
    VelocityKurtosis,
    /// Energy-balance residual relative to the injected energy (absolute):
    /// f32 rounding of the state, not a time-step error.
    EnergyBalance,
}

/// a and p of a·s^p for each observable (both bath modes: white mode's
/// time-step error is no larger; its difference from a bath of finite τ is
/// the model's, not an error, and is not allowed for).
fn coefficients(o: Observable) -> (f64, f64) {
    use Observable::*;
    match o {
        Temperature => (0.014, 1.0),
        CollisionFrequency => (0.004, 1.0),
        Pressure => (0.008, 1.0),
        ForceStd => (0.014, 1.0),
        VelocityKurtosis => (0.034, 1.0),
        EnergyBalance => (1e-3, 0.0),
    }
}

/// Contacts per grain and step at the scene's time step, ν_E·dt (ν_E the
/// Enskog collision frequency at the [`reference_temperature`]).
pub fn contacts_per_step(scene: &Scene) -> f64 {
    eos::collision_frequency(scene.density, reference_temperature(scene)) * scene.gpu.dt
}

/// The scene's dt as a fraction of the largest accepted, s = dt/dt_max.
pub fn step_fraction(scene: &Scene) -> f64 {
    scene.gpu.dt / max_dt(scene)
}

/// The allowance for observable `o` of the GPU engine on `scene` at the
/// scene's time step (relative, or absolute where [`Observable`] says so).
pub fn allowance(scene: &Scene, o: Observable) -> f64 {
    let (a, p) = coefficients(o);
    a * step_fraction(scene).powf(p)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene;

    /// paper-l60 at dt = 0.002 t0: ν_E = 3.03 t0⁻¹ at the mean-field
    /// T0 = 1.84 e0 (Cattuto et al. 2006; docs/model.md), so 0.0061
    /// contacts per grain and step (1% for N's rounding).
    #[test]
    fn contacts_per_step_of_paper_l60_at_dt_0_002() {
        let sets = ["run.engine=\"gpu\"", "gpu.dt=0.002"].map(|s| s.parse().unwrap());
        let s = scene::preset("paper-l60", &sets).unwrap();
        let c = contacts_per_step(&s);
        assert!((c / (3.03 * 0.002) - 1.0).abs() < 0.01, "{c}");
    }

    /// A regression guard, not a measurement: it pins the coded default dt
    /// rule (half the largest accepted, whose rms step √(2 T0) dt is
    /// SKIN/20 with T0 = 1.8355 e0, docs/model.md) on paper-l60, to the
    /// three digits it is written with, so that a change to the rule is
    /// seen; and checks that at the densest scene accepted, n = 0.9 d⁻², and
    /// at a temperature 100 times higher, its contacts per grain and step,
    /// ν_E·dt, stay within those the engine was measured at (the sweeps of
    /// docs/gpu-engine.md are the measurement).
    #[test]
    fn regression_guard_default_dt_is_half_the_largest_within_the_measured_contacts() {
        let s = scene::preset("paper-l60", &["run.engine=\"gpu\"".parse().unwrap()]).unwrap();
        let half = 0.5 * crate::scene::timestep::SKIN / 20.0 / (2.0 * 1.8355f64).sqrt();
        assert!(
            s.gpu.dt <= half && s.gpu.dt > half * 0.998,
            "{} {half}",
            s.gpu.dt
        );
        assert!((step_fraction(&s) - 0.5).abs() < 0.005);
        let bound = crate::scene::timestep::MAX_MEASURED_CONTACTS_PER_STEP;
        for t in ["1.0", "100.0"] {
            let sets = [
                "run.engine=\"gpu\"".to_string(),
                "grains.density=0.9".into(),
                "collisions.restitution=1.0".into(),
                format!("initial.temperature={t}"),
            ]
            .map(|s| s.parse().unwrap());
            let s = scene::preset("elastic-disks", &sets).unwrap();
            let c = contacts_per_step(&s);
            assert!(
                c < bound && (step_fraction(&s) - 0.5).abs() < 0.005,
                "T = {t}: {c}"
            );
        }
    }

    /// A regression guard, not a measurement: the allowance formula is
    /// linear in the step fraction, so at paper-l60's default, half the
    /// largest dt, T's is half the 1.4% coefficient, 0.7%. What the
    /// allowance is checked against is measured in tests/engines_agree.rs
    /// (`bias_allowance_holds_on_fresh_seeds_and_an_unfitted_scene`).
    #[test]
    fn regression_guard_allowance_of_paper_l60_at_its_default_dt() {
        let s = scene::preset("paper-l60", &["run.engine=\"gpu\"".parse().unwrap()]).unwrap();
        let a = allowance(&s, Observable::Temperature);
        assert!((a - 0.007).abs() < 0.0001, "{a}");
    }
}
