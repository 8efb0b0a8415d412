//! The fluctuation correction of the measured temperature in a periodic
//! box: why T grows like ln L (docs/model.md, "T against the box size").
//!
//! The measured temperature is the kinetic energy per grain in the
//! centre-of-mass frame, N T = ∫ n T_loc dr + ∫ ½ m n |u|² dr. To second
//! order in the fluctuations of the hydrodynamic fields around (n0, T0, 0)
//! it exceeds T0 by
//!
//!   ΔT = (m/2) ⟨|u|²⟩ + ⟨δn δT⟩/n0 + ⟨δT⟩,
//!
//! the flow's kinetic energy, the correlation of density and temperature,
//! and the shift of the mean local temperature that keeps the energy
//! balance when the cooling per area q(n, T) = n ζ(n, T) T is curved:
//! ⟨q⟩ = n0 Γ to second order gives
//!
//!   q_T ⟨δT⟩ = −[½ q_nn ⟨δn²⟩ + q_nT ⟨δn δT⟩ + ½ q_TT ⟨δT²⟩].
//!
//! Each average is a sum over the box's modes, ⟨A B⟩ = (1/V) Σ_k S_AB(k),
//! k ≠ 0 (the centre of mass is not counted), |k| < k_c = 2π/max(d, l0),
//! summed as the force is ([`super::ksum`]: the large-k constant of local,
//! equilibrium-like fluctuations subtracted, which the local equations
//! already hold). With S_AB ≈ S⁰_AB/k² at small k, (1/V) Σ_k 1/k² grows
//! like ln(L)/(2π) in an L × L box, so T/T0 = A + B ln L with
//!
//!   B T0 = [(m/2)(S⁰_ll + S⁰_tt) + S⁰_nT/n0
//!           − (½ q_nn S⁰_nn + q_nT S⁰_nT + ½ q_TT S⁰_TT)/q_T] / (2π).
//!
//! The flow's share alone, m(S⁰_ll + S⁰_tt)/(4π T0), is the k-sum of the
//! longitudinal and transverse structure factors.

use super::eos;
use super::hydro::{Hydrodynamics, StructureFactors};
use super::ksum::{self, Cutoff};
use crate::error::{Error, Result};

/// The parts of ΔT (e0) of one box, or of the slope B T0 (e0).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Parts {
    /// (m/2)⟨|u|²⟩: the flow's kinetic energy per grain.
    pub flow: f64,
    /// ⟨δn δT⟩/n0.
    pub density_temperature: f64,
    /// ⟨δT⟩: the mean local temperature's shift by the cooling's
    /// curvature.
    pub cooling: f64,
}

impl Parts {
    /// All three together.
    pub fn total(&self) -> f64 {
        self.flow + self.density_temperature + self.cooling
    }

    fn of(h: &Hydrodynamics, s: &StructureFactors) -> Self {
        let q = Cooling::at(h);
        Parts {
            flow: 0.5 * (s.long + s.trans),
            density_temperature: s.n_temp / h.state.density,
            // Without cooling (α = 1) there is no balance to keep.
            cooling: if q.t == 0.0 {
                0.0
            } else {
                -(0.5 * q.nn * s.nn + q.nt * s.n_temp + 0.5 * q.tt * s.temp_temp) / q.t
            },
        }
    }
}

/// Derivatives of the cooling per area q(n, T) = n ζ T =
/// n (1 − α²)/2 · ν_E(n, T) · T at the state, by central differences of
/// Enskog's collision frequency (relative steps of 10⁻⁴: q is smooth, and
/// the second differences keep about eight digits).
struct Cooling {
    t: f64,
    nn: f64,
    nt: f64,
    tt: f64,
}

impl Cooling {
    fn at(h: &Hydrodynamics) -> Self {
        let (n0, t0, a) = (h.state.density, h.state.temperature, h.state.restitution);
        let q = |n: f64, t: f64| n * 0.5 * (1.0 - a * a) * eos::collision_frequency(n, t) * t;
        let (dn, dt) = (1e-4 * n0, 1e-4 * t0);
        Cooling {
            t: (q(n0, t0 + dt) - q(n0, t0 - dt)) / (2.0 * dt),
            nn: (q(n0 + dn, t0) - 2.0 * q(n0, t0) + q(n0 - dn, t0)) / (dn * dn),
            nt: (q(n0 + dn, t0 + dt) - q(n0 + dn, t0 - dt) - q(n0 - dn, t0 + dt)
                + q(n0 - dn, t0 - dt))
                / (4.0 * dn * dt),
            tt: (q(n0, t0 + dt) - 2.0 * q(n0, t0) + q(n0, t0 - dt)) / (dt * dt),
        }
    }
}

/// ΔT of a periodic lx × ly box (e0), each part, from the full structure
/// factors with their large-k constants subtracted.
pub fn box_correction(h: &Hydrodynamics, lx: f64, ly: f64, cutoff: &Cutoff) -> Result<Parts> {
    let far = h
        .large_k_limit()
        .ok_or_else(|| Error::Runtime("no stationary structure factors at large k".into()))?;
    let sum = |f: &dyn Fn(&StructureFactors) -> f64| {
        ksum::lattice_sum(lx, ly, cutoff, |k| {
            let s = h
                .structure(k)
                .ok_or_else(|| Error::Runtime(format!("no stationary state at k = {k}")))?;
            Ok(f(&s) - f(&far))
        })
    };
    let flow = sum(&|s| Parts::of(h, s).flow)?;
    let density_temperature = sum(&|s| Parts::of(h, s).density_temperature)?;
    let cooling = sum(&|s| Parts::of(h, s).cooling)?;
    Ok(Parts {
        flow,
        density_temperature,
        cooling,
    })
}

/// The slope B T0 of T against ln L (e0), each part, from the k⁻²
/// prefactors: (1/V) Σ_k S⁰/k² → S⁰ ln(L)/(2π).
pub fn log_slope(h: &Hydrodynamics) -> Parts {
    let p = Parts::of(h, &h.prefactors());
    let c = 1.0 / (2.0 * std::f64::consts::PI);
    Parts {
        flow: c * p.flow,
        density_temperature: c * p.density_temperature,
        cooling: c * p.cooling,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::theory::meanfield::HomogeneousState;

    /// The cooling's derivatives against the closed form q ∝ n² χ(n) T^{3/2}
    /// (ν_E = 2 n χ √(πT)): q_T = 3q/(2T) and q_TT = 3q/(4T²) exactly, and
    /// q_nT = (3/(2T)) q_n with q_n from a difference of the closed form.
    #[test]
    fn cooling_derivatives_match_the_closed_form() {
        let h = Hydrodynamics::new(HomogeneousState::driven(0.366, 0.8, 1.0));
        let (n, t) = (h.state.density, h.state.temperature);
        let q = n * h.state.cooling_rate * t;
        let c = Cooling::at(&h);
        assert!((c.t / (1.5 * q / t) - 1.0).abs() < 1e-7);
        assert!((c.tt / (0.75 * q / (t * t)) - 1.0).abs() < 1e-6);
        let qn = |m: f64| {
            let phi = eos::area_fraction(m);
            m * m * eos::contact_value(phi)
        };
        let dn = 1e-6;
        let q_n = q * (qn(n + dn) - qn(n - dn)) / (2.0 * dn) / qn(n);
        assert!((c.nt / (1.5 * q_n / t) - 1.0).abs() < 1e-6);
    }

    /// Without a bath (α = 1, the equilibrium gas) there is no long-range
    /// part: the slope is zero and the box correction vanishes (the
    /// structure factors are their large-k constants at every k).
    #[test]
    fn the_equilibrium_gas_has_no_correction() {
        let h = Hydrodynamics::new(HomogeneousState::equilibrium(0.366, 1.0));
        assert_eq!(log_slope(&h).total(), 0.0);
        let p = box_correction(&h, 60.0, 60.0, &Cutoff::for_state(&h)).unwrap();
        assert!(p.total().abs() < 1e-9, "{p:?}");
    }
}
