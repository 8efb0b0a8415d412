//! The homogeneous (mean-field) state of the fluid: the driven balance
//! Γ = ζ(T0) T0 of docs/model.md, or the elastic equilibrium state without bath,
//! with the linear response of the cooling term ζ(n, T) T to δn and δT.
//!
//! Units: d = m = 1; energies in e0 = (m d² Γ²)^(1/3), times in
//! t0 = (m d²/Γ)^(1/3) for a driven state (Γ = 1 gives e0 = t0 = 1).

use super::eos;
use crate::error::{Error, Result};

/// The mean-field state of a driven inelastic hard-disk fluid (d = m = 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HomogeneousState {
    /// Number density n (d⁻²).
    pub density: f64,
    /// Normal restitution α.
    pub restitution: f64,
    /// Bath intensity Γ (energy per grain per unit time).
    pub gamma: f64,
    /// Temperature T0 (energy).
    pub temperature: f64,
    /// Enskog collision frequency ν0 per grain (1/time).
    pub collision_frequency: f64,
    /// Cooling rate ζ0 = (1 − α²) ν0 / 2 (1/time).
    pub cooling_rate: f64,
    /// Mean free path l0 = 1/(2√2 n d χ) (d).
    pub mean_free_path: f64,
}

impl HomogeneousState {
    /// Solves Γ = ζ(T0) T0 with ζ = (1 − α²) ν(T)/2 and ν ∝ √T, which gives
    /// T0 = (2Γ / ((1 − α²) ν(1)))^(2/3) in closed form. Requires α < 1.
    pub fn driven(density: f64, restitution: f64, gamma: f64) -> Self {
        let nu1 = eos::collision_frequency(density, 1.0);
        let temperature = (2.0 * gamma / ((1.0 - restitution * restitution) * nu1)).powf(2.0 / 3.0);
        Self::with_frequency(
            density,
            restitution,
            gamma,
            temperature,
            nu1 * temperature.sqrt(),
        )
    }

    /// The state of (n, α, Γ) at `temperature` with the collision
    /// frequency `collision_frequency` (its cooling rate and mean free path
    /// follow).
    fn with_frequency(
        density: f64,
        restitution: f64,
        gamma: f64,
        temperature: f64,
        collision_frequency: f64,
    ) -> Self {
        HomogeneousState {
            density,
            restitution,
            gamma,
            temperature,
            collision_frequency,
            cooling_rate: 0.5 * (1.0 - restitution * restitution) * collision_frequency,
            mean_free_path: eos::mean_free_path(density),
        }
    }

    /// The state at density `density` and temperature `temperature` of a
    /// fluid under the bath `gamma`, not at its balance Γ = ζT: one point of
    /// a nonuniform mean state, where conduction carries the difference
    /// (src/theory/boundary/background.rs). At the driven T0 it is
    /// [`HomogeneousState::driven`].
    pub fn at(density: f64, temperature: f64, restitution: f64, gamma: f64) -> Self {
        let nu = eos::collision_frequency(density, temperature);
        Self::with_frequency(density, restitution, gamma, temperature, nu)
    }

    /// [`HomogeneousState::driven`] after checking 0 < n < n_cp, 0 < α < 1
    /// and Γ > 0; errors name the parameter (`density`, `restitution`,
    /// `gamma`) and its allowed range.
    pub fn try_driven(density: f64, restitution: f64, gamma: f64) -> Result<Self> {
        check_density("density", density)?;
        if !(restitution > 0.0 && restitution < 1.0) {
            return Err(Error::input(
                "restitution",
                format!("a driven state needs α in (0, 1), got {restitution}"),
            ));
        }
        if !(gamma > 0.0 && gamma.is_finite()) {
            return Err(Error::input(
                "gamma",
                format!("must be in (0, ∞) e0/t0, got {gamma}"),
            ));
        }
        Ok(Self::driven(density, restitution, gamma))
    }

    /// The elastic (α = 1) equilibrium state without bath at temperature
    /// `temperature`: Γ = 0, ζ0 = 0, ν0 = 2nχ√(πT).
    pub fn equilibrium(density: f64, temperature: f64) -> Self {
        HomogeneousState {
            density,
            restitution: 1.0,
            gamma: 0.0,
            temperature,
            collision_frequency: eos::collision_frequency(density, temperature),
            cooling_rate: 0.0,
            mean_free_path: eos::mean_free_path(density),
        }
    }

    /// Whether a bath drives this state (Γ > 0).
    pub fn is_driven(&self) -> bool {
        self.gamma > 0.0
    }

    /// Area fraction φ0 = π n0/4.
    pub fn area_fraction(&self) -> f64 {
        eos::area_fraction(self.density)
    }

    /// Contact value χ(φ0).
    pub fn contact_value(&self) -> f64 {
        eos::contact_value(self.area_fraction())
    }

    /// Equilibrium-form pressure p0 = T0 H(n0) (e0/d²), the p0 of the
    /// renormalised pressure ⟨p*⟩ (docs/model.md).
    pub fn pressure(&self) -> f64 {
        eos::pressure(self.density, self.temperature)
    }

    /// ∂(ζT)/∂n at (n0, T0): ζ ∝ n χ(n) √T gives (ζ0 T0/n0)(1 + φ ∂ln χ/∂φ)
    /// (e0 d² per unit time). Linear coefficient of the cooling term in δn.
    pub fn cooling_dn(&self) -> f64 {
        self.cooling_rate * self.temperature / self.density
            * (1.0 + eos::contact_value_log_slope(self.area_fraction()))
    }

    /// ∂(ζT)/∂T at (n0, T0): ζ T ∝ T^(3/2) gives (3/2) ζ0 (1/time). Linear
    /// coefficient of the cooling term in δT.
    pub fn cooling_dt(&self) -> f64 {
        1.5 * self.cooling_rate
    }
}

/// Checks 0 < n < n_cp = 2/√3 d⁻², naming `key` in the error.
pub fn check_density(key: &str, density: f64) -> Result<()> {
    if density > 0.0 && density < eos::CLOSE_PACKING_DENSITY {
        Ok(())
    } else {
        Err(Error::input(
            key,
            format!(
                "must be in (0, {:.4}) d⁻² (below hard-disk close packing), got {density}",
                eos::CLOSE_PACKING_DENSITY
            ),
        ))
    }
}
