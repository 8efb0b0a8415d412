//! The predicted fluctuation-induced force between two intruders and the
//! density at which its prefactor C changes sign (docs/model.md; Cattuto,
//! Brito, Marini Bettolo Marconi, Nori and Soto, Phys. Rev. Lett. 96,
//! 178001 (2006)).
//!
//! Two intruders of diameter D, centres R apart in an L × L periodic box,
//! split the fluid into region I between them (a = R − D, b = D) and
//! region II outside (a = L − R − D, b = D), treated as independent. The
//! force on intruder 2 is F2 = D [⟨p*_I⟩ − ⟨p*_II⟩] (e0/d), positive when
//! the intruders repel; it is reported reduced as F2·D/T0.

use super::hydro::Hydrodynamics;
use super::ksum::{Part, PressureModel, Regularisation};
use super::meanfield::HomogeneousState;
use crate::error::{Error, Result};

/// The two rectangles of the intruder geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geometry {
    /// Box side L (d).
    pub box_size: f64,
    /// Intruder diameter D (d).
    pub diameter: f64,
}

impl Geometry {
    /// Checks L > 0, D > 0 and L > 2D (room for both regions).
    pub fn new(box_size: f64, diameter: f64) -> Result<Self> {
        if !(diameter > 0.0 && diameter.is_finite()) {
            return Err(Error::input(
                "diameter",
                format!("must be in (0, ∞) d, got {diameter}"),
            ));
        }
        if !(box_size > 2.0 * diameter && box_size.is_finite()) {
            return Err(Error::input(
                "box",
                format!("must exceed 2D = {} d, got {box_size}", 2.0 * diameter),
            ));
        }
        Ok(Geometry { box_size, diameter })
    }

    /// Checks D < R < L − D, the separations with both regions non-empty.
    pub fn check_separation(&self, separation: f64) -> Result<()> {
        let (l, d) = (self.box_size, self.diameter);
        if separation > d && separation < l - d {
            Ok(())
        } else {
            Err(Error::input(
                "separation",
                format!(
                    "must be in (D, L − D) = ({d}, {}) d, got {separation}",
                    l - d
                ),
            ))
        }
    }

    /// Side a of region I (between the intruders), R − D.
    pub fn inner_length(&self, separation: f64) -> f64 {
        separation - self.diameter
    }

    /// Side a of region II (outside, through the periodic boundary), L − R − D.
    pub fn outer_length(&self, separation: f64) -> f64 {
        self.box_size - separation - self.diameter
    }
}

/// F2 = D [⟨p*_I⟩ − ⟨p*_II⟩] at centre separation R (e0/d).
pub fn force(
    model: &PressureModel,
    geometry: &Geometry,
    separation: f64,
    part: Part,
    reg: Regularisation,
) -> Result<f64> {
    geometry.check_separation(separation)?;
    let d = geometry.diameter;
    let inner = model.excess_pressure(geometry.inner_length(separation), d, part, reg)?;
    let outer = model.excess_pressure(geometry.outer_length(separation), d, part, reg)?;
    Ok(d * (inner - outer))
}

/// F2·D/T0 (dimensionless) at centre separation R.
pub fn reduced_force(
    model: &PressureModel,
    geometry: &Geometry,
    separation: f64,
    part: Part,
    reg: Regularisation,
) -> Result<f64> {
    Ok(
        force(model, geometry, separation, part, reg)? * geometry.diameter
            / model.hydro.state.temperature,
    )
}

/// C(n, α) = H1 S⁰_nT + T0 H2 S⁰_nn (e0/d²) of the driven state (n, α, Γ).
pub fn casimir_prefactor(density: f64, restitution: f64, gamma: f64) -> f64 {
    Hydrodynamics::new(HomogeneousState::driven(density, restitution, gamma)).casimir_prefactor()
}

/// The densities in (`low`, `high`) where C(n, α) changes sign, found by
/// scanning a grid of `steps` intervals and refining each bracket by
/// bisection to 1e-12 d⁻². Requires 0 < α < 1 and Γ > 0.
pub fn sign_change_densities(
    restitution: f64,
    gamma: f64,
    low: f64,
    high: f64,
    steps: usize,
) -> Vec<f64> {
    let c = |n: f64| casimir_prefactor(n, restitution, gamma);
    let mut roots = Vec::new();
    let h = (high - low) / steps as f64;
    let mut x0 = low;
    let mut c0 = c(x0);
    for i in 1..=steps {
        let x1 = low + h * i as f64;
        let c1 = c(x1);
        if c0 == 0.0 {
            roots.push(x0);
        } else if c0 * c1 < 0.0 {
            let (mut lo, mut hi, mut clo) = (x0, x1, c0);
            while hi - lo > 1e-12 {
                let mid = 0.5 * (lo + hi);
                let cm = c(mid);
                if cm * clo > 0.0 {
                    lo = mid;
                    clo = cm;
                } else {
                    hi = mid;
                }
            }
            roots.push(0.5 * (lo + hi));
        }
        x0 = x1;
        c0 = c1;
    }
    roots
}

/// The lowest density in (0, n_cp) at which C changes sign, if any
/// (scan of 400 intervals from 10⁻³ d⁻² to 0.999 n_cp, then bisection).
pub fn sign_change_density(restitution: f64, gamma: f64) -> Option<f64> {
    let high = 0.999 * super::eos::CLOSE_PACKING_DENSITY;
    sign_change_densities(restitution, gamma, 1e-3, high, 400)
        .first()
        .copied()
}
