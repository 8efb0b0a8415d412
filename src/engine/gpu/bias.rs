//! What the GPU engine gives up: its stated bias allowance for each shared
//! observable at a time step, the numbers `casimir validate` adds to the
//! statistical errors before it calls two runs different.
//!
//! The bias of a time-stepped hard-disk engine grows with the displacement
//! per step, so the allowance is a power of x = dt / [`max_dt`], the step as
//! a fraction of the largest accepted one (x = 1 moves a grain at the rms
//! speed by [`super::RMS_STEP`] per step): allowance = a · x^p, for each
//! observable and bath mode. The coefficients are fits to `casimir accuracy`
//! sweeps against the event engine ([`MEASURED_ON`]), rounded up so that the
//! measured errors lie within them; outside the measured densities they are
//! an extrapolation, which the validation output states.

use super::max_dt;
use crate::scene::{BathMode, Scene};

/// The scenes and sweeps the coefficients come from.
pub const MEASURED_ON: &str = "casimir accuracy on paper-l60 and driven-bulk (n = 0.366 d⁻², \
     α = 0.8, Γ = 1, τ = 0.1 t0) in both bath modes";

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

/// a and p of a · x^p for each observable and bath mode.
fn coefficients(o: Observable, mode: BathMode) -> (f64, f64) {
    use Observable::*;
    match (o, mode) {
        (Temperature, BathMode::Poisson) => (0.02, 1.0),
        (Temperature, BathMode::White) => (0.02, 1.0),
        (CollisionFrequency, _) => (0.02, 1.0),
        (Pressure, _) => (0.02, 1.0),
        (ForceStd, _) => (0.03, 1.0),
        (VelocityKurtosis, _) => (0.02, 1.0),
        (EnergyBalance, _) => (1e-3, 0.0),
    }
}

/// The allowance for observable `o` of the GPU engine on `scene` at the
/// scene's time step and bath mode (relative, or absolute where
/// [`Observable`] says so).
pub fn allowance(scene: &Scene, o: Observable) -> f64 {
    let (a, p) = coefficients(o, scene.gpu.bath_mode);
    let x = scene.gpu.dt / max_dt(scene);
    a * x.powf(p)
}
