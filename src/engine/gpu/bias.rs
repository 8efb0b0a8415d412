//! What the GPU engine gives up: its stated bias allowance for each shared
//! observable at a time step, the numbers `casimir validate` adds to the
//! statistical errors before it calls two runs different.
//!
//! The time-step error comes from contacts a step cannot resolve in time
//! (see the list at the top of this module's parent), so it grows with the
//! number of contacts per grain and step, c = ν_E·dt, ν_E the Enskog
//! collision frequency at the scene's reference temperature
//! ([`super::reference_temperature`]): the allowance is a·c^p for each
//! observable. No sweep has resolved a time-step error in Poisson mode
//! ([`MEASURED_ON`]): at n = 0.8 d⁻² and the largest accepted dt (c = 0.135)
//! T is +0.23 ± 0.26%, ν +0.02 ± 0.14%, p +0.19 ± 0.18% and the velocity
//! kurtosis −0.016 ± 0.009 off the event engine's. The coefficients are the
//! two-standard-error bounds there, |error| + 2σ, divided by c: a first-order
//! bound that every measured error of the sweeps (paper-l60 and driven boxes
//! at n = 0.366 and 0.8 d⁻², dt down to 1/16 of the largest) lies within,
//! with three standard errors. σ_F is not resolved by the sweeps (±7–12%
//! per point); its allowance is the temperature's, by σ_F² ∝ T. Outside the
//! measured densities the allowance is an extrapolation.

use super::reference_temperature;
use crate::scene::Scene;
use crate::theory::eos;

/// The sweeps the coefficients come from.
pub const MEASURED_ON: &str = "casimir accuracy against the event engine on driven boxes at \
     n = 0.366 and 0.8 d⁻² (8 replicas × 200 t0 against 32 seeds) and on paper-l60 (α = 0.8, \
     Γ = 1, τ = 0.1 t0), dt from the largest accepted down to 1/16 of it, in both bath modes";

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

/// a and p of a·c^p for each observable (both bath modes: white mode's
/// time-step error is no larger; its difference from a bath of finite τ is
/// the model's, not an error, and is not allowed for).
fn coefficients(o: Observable) -> (f64, f64) {
    use Observable::*;
    match o {
        Temperature => (0.06, 1.0),
        CollisionFrequency => (0.03, 1.0),
        Pressure => (0.04, 1.0),
        ForceStd => (0.06, 1.0),
        VelocityKurtosis => (0.25, 1.0),
        EnergyBalance => (1e-3, 0.0),
    }
}

/// Contacts per grain and step at the scene's time step, ν_E·dt.
pub fn contacts_per_step(scene: &Scene) -> f64 {
    eos::collision_frequency(scene.density, reference_temperature(scene)) * scene.gpu.dt
}

/// The allowance for observable `o` of the GPU engine on `scene` at the
/// scene's time step (relative, or absolute where [`Observable`] says so).
pub fn allowance(scene: &Scene, o: Observable) -> f64 {
    let (a, p) = coefficients(o);
    a * contacts_per_step(scene).powf(p)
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

    /// The default dt: on paper-l60 the largest accepted, rms step
    /// √(2 T0) dt = SKIN/20 with T0 = 1.8355 e0 (docs/model.md), to the
    /// three digits it is written with; at n = 0.85 d⁻² the contacts per
    /// step, ν_E·dt, reach the measured bound instead (within the 1% of
    /// rounding to three digits).
    #[test]
    fn default_dt_is_the_largest_accepted_within_the_measured_contacts() {
        let s = scene::preset("paper-l60", &["run.engine=\"gpu\"".parse().unwrap()]).unwrap();
        let top = super::super::SKIN / 20.0 / (2.0 * 1.8355f64).sqrt();
        assert!(
            s.gpu.dt <= top && s.gpu.dt > top * 0.998,
            "{} {top}",
            s.gpu.dt
        );
        let sets = ["run.engine=\"gpu\"", "grains.density=0.85"].map(|s| s.parse().unwrap());
        let s = scene::preset("paper-l60", &sets).unwrap();
        let c = contacts_per_step(&s);
        let bound = super::super::MAX_MEASURED_CONTACTS_PER_STEP;
        assert!(c <= bound && c > 0.99 * bound, "{c}");
        assert!(s.gpu.dt < super::super::max_dt(&s));
    }
}
