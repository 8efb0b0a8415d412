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
//!
//! Two kernels. The renormalised pressure expands a local equation of
//! state p*(n, T) = T 𝓗(n) to second order in δn and δT, giving the kernel
//! f(k) = 𝓗1 S_nT(k) + T0 𝓗2 S_nn(k) with 𝓗1 = 𝓗′(n0), 𝓗2 = 𝓗″(n0)/2.
//! [`PressureKernel::Elastic`] takes Henderson's elastic 𝓗 = H(n), as Cattuto et
//! al. do (the default); [`PressureKernel::Enskog`] the inelastic Enskog pressure
//! the fluid's dynamics use, 𝓗 = n[1 + (1 + α)φχ] (Garzó and Dufty, Phys.
//! Rev. E 59, 5895 (1999)), which an intruder feels as the momentum flux
//! of the grains. With φ = πn/4 the Enskog derivatives are
//!
//!   𝓗1 = 1 + (1 + α)(2φχ + φ²χ′),
//!   𝓗2 = (π/8)(1 + α)(2χ + 4φχ′ + φ²χ″),
//!
//! equal to H1 and H2 at α = 1 (tested below); the structure factors are
//! the same for both kernels.

use super::eos;
use super::hydro::{Hydrodynamics, StructureFactors};
use super::ksum::{PressureModel, Regularisation, Spectrum, lattice_sum};
use super::meanfield::HomogeneousState;
use crate::error::{Error, Result};

/// The equation of state whose expansion gives the pressure kernel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PressureKernel {
    /// Henderson's elastic p* = T H(n), as in Cattuto et al. (2006).
    #[default]
    Elastic,
    /// The inelastic Enskog pressure p* = n T [1 + (1 + α) φ χ].
    Enskog,
}

impl PressureKernel {
    /// Both kernels, in the order they are reported.
    pub const ALL: [PressureKernel; 2] = [PressureKernel::Elastic, PressureKernel::Enskog];

    /// `"elastic"` or `"enskog"`.
    pub fn name(self) -> &'static str {
        match self {
            PressureKernel::Elastic => "elastic",
            PressureKernel::Enskog => "enskog",
        }
    }

    /// 𝓗1 = 𝓗′(n) (dimensionless) at density `n` and restitution `alpha`.
    pub fn h1(self, n: f64, alpha: f64) -> f64 {
        match self {
            PressureKernel::Elastic => eos::h1(n),
            PressureKernel::Enskog => {
                let phi = eos::area_fraction(n);
                let chi = eos::contact_value(phi);
                let dchi = eos::contact_value_derivative(phi);
                1.0 + (1.0 + alpha) * (2.0 * phi * chi + phi * phi * dchi)
            }
        }
    }

    /// 𝓗2 = 𝓗″(n)/2 (d²) at density `n` and restitution `alpha`.
    pub fn h2(self, n: f64, alpha: f64) -> f64 {
        match self {
            PressureKernel::Elastic => eos::h2(n),
            PressureKernel::Enskog => {
                let phi = eos::area_fraction(n);
                let chi = eos::contact_value(phi);
                let dchi = eos::contact_value_derivative(phi);
                0.125
                    * std::f64::consts::PI
                    * (1.0 + alpha)
                    * (2.0 * chi + 4.0 * phi * dchi + phi * phi * contact_value_second(phi))
            }
        }
    }

    /// f = 𝓗1 S_nT + T0 𝓗2 S_nn for the structure factors `s` of `hydro`'s
    /// state (e0; C for the k⁻² prefactors).
    pub fn pressure_kernel(self, hydro: &Hydrodynamics, s: &StructureFactors) -> f64 {
        match self {
            PressureKernel::Elastic => hydro.pressure_kernel(s),
            PressureKernel::Enskog => {
                let st = &hydro.state;
                let (n, a) = (st.density, st.restitution);
                self.h1(n, a) * s.n_temp + st.temperature * self.h2(n, a) * s.nn
            }
        }
    }
}

/// χ″(φ) of Henderson's contact value: −(7/4)/(1 − φ)³ + 6(1 − 7φ/16)/(1 − φ)⁴.
pub fn contact_value_second(phi: f64) -> f64 {
    let q = 1.0 - phi;
    -1.75 / (q * q * q) + 6.0 * (1.0 - 7.0 * phi / 16.0) / (q * q * q * q)
}

/// The renormalised pressure with a chosen [`PressureKernel`]: the elastic one is
/// exactly [`PressureModel`]'s; the Enskog one sums its own kernel over
/// the same modes, with the same cutoff and regularisation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KernelModel {
    /// The structure factors, cutoff and elastic kernel.
    pub model: PressureModel,
    /// Which kernel is summed.
    pub kernel: PressureKernel,
    /// Its C (e0/d²).
    pub prefactor: f64,
    /// Its f(∞) (e0).
    pub kernel_at_infinity: f64,
}

impl KernelModel {
    /// `kernel` on `model`'s state and cutoff.
    pub fn new(model: PressureModel, kernel: PressureKernel) -> Result<Self> {
        let h = &model.hydro;
        let (prefactor, kernel_at_infinity) = match kernel {
            PressureKernel::Elastic => (model.prefactor, model.kernel_at_infinity),
            PressureKernel::Enskog => {
                let inf = h.large_k_limit().ok_or_else(|| {
                    Error::Runtime("no stationary structure factor at large k".into())
                })?;
                (
                    kernel.pressure_kernel(h, &h.prefactors()),
                    kernel.pressure_kernel(h, &inf),
                )
            }
        };
        Ok(KernelModel {
            model,
            kernel,
            prefactor,
            kernel_at_infinity,
        })
    }

    /// ⟨p*⟩ − p0 of an a × b rectangle (e0/d²).
    pub fn excess_pressure(
        &self,
        a: f64,
        b: f64,
        part: Spectrum,
        reg: Regularisation,
    ) -> Result<f64> {
        if self.kernel == PressureKernel::Elastic {
            return self.model.excess_pressure(a, b, part, reg);
        }
        let h = &self.model.hydro;
        lattice_sum(a, b, &self.model.cutoff, |k| match part {
            Spectrum::InverseSquare => Ok(self.prefactor / (k * k)),
            Spectrum::Full => {
                let s = h.structure(k).ok_or_else(|| {
                    Error::Runtime(format!("no stationary structure factor at k = {k}"))
                })?;
                let f = self.kernel.pressure_kernel(h, &s);
                Ok(match reg {
                    Regularisation::SubtractLargeK => f - self.kernel_at_infinity,
                    Regularisation::None => f,
                })
            }
        })
    }

    /// F2 = D [⟨p*_I⟩ − ⟨p*_II⟩] at centre separation R (e0/d).
    pub fn force(
        &self,
        geometry: &Geometry,
        separation: f64,
        part: Spectrum,
        reg: Regularisation,
    ) -> Result<f64> {
        geometry.check_separation(separation)?;
        let d = geometry.diameter;
        let inner = self.excess_pressure(geometry.inner_length(separation), d, part, reg)?;
        let outer = self.excess_pressure(geometry.outer_length(separation), d, part, reg)?;
        Ok(d * (inner - outer))
    }

    /// F2·D/T0 at centre separation R.
    pub fn reduced_force(
        &self,
        geometry: &Geometry,
        separation: f64,
        part: Spectrum,
        reg: Regularisation,
    ) -> Result<f64> {
        Ok(
            self.force(geometry, separation, part, reg)? * geometry.diameter
                / self.model.hydro.state.temperature,
        )
    }
}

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
    part: Spectrum,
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
    part: Spectrum,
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

/// C(n, α) of `kernel` (e0/d²) of the driven state (n, α, Γ).
pub fn casimir_prefactor_with(
    kernel: PressureKernel,
    density: f64,
    restitution: f64,
    gamma: f64,
) -> f64 {
    let h = Hydrodynamics::new(HomogeneousState::driven(density, restitution, gamma));
    kernel.pressure_kernel(&h, &h.prefactors())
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
    sign_change_densities_with(
        PressureKernel::Elastic,
        restitution,
        gamma,
        low,
        high,
        steps,
    )
}

/// [`sign_change_densities`] of `kernel`'s C.
pub fn sign_change_densities_with(
    kernel: PressureKernel,
    restitution: f64,
    gamma: f64,
    low: f64,
    high: f64,
    steps: usize,
) -> Vec<f64> {
    let c = |n: f64| casimir_prefactor_with(kernel, n, restitution, gamma);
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
    sign_change_density_with(PressureKernel::Elastic, restitution, gamma)
}

/// [`sign_change_density`] of `kernel`'s C.
pub fn sign_change_density_with(
    kernel: PressureKernel,
    restitution: f64,
    gamma: f64,
) -> Option<f64> {
    let high = 0.999 * super::eos::CLOSE_PACKING_DENSITY;
    sign_change_densities_with(kernel, restitution, gamma, 1e-3, high, 400)
        .first()
        .copied()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::theory::ksum::Cutoff;

    /// 𝓗1 and 𝓗2 of the Enskog kernel are the first derivative and half
    /// the second of p/T = n[1 + (1 + α)φχ] (eos::enskog_pressure), by
    /// central differences (step 10⁻⁴ d⁻²: truncation ~10⁻⁸, rounding
    /// ~10⁻⁸ for the second difference, so 10⁻⁶ relative is safe).
    #[test]
    fn enskog_kernel_coefficients_are_derivatives_of_the_enskog_pressure() {
        for (n, a) in [(0.2, 0.8), (0.366, 0.8), (0.7, 0.5), (0.85, 0.95)] {
            let p = |x: f64| eos::enskog_pressure(x, 1.0, a);
            let h = 1e-4;
            let d1 = (p(n + h) - p(n - h)) / (2.0 * h);
            let d2 = (p(n + h) - 2.0 * p(n) + p(n - h)) / (h * h) / 2.0;
            let (h1, h2) = (
                PressureKernel::Enskog.h1(n, a),
                PressureKernel::Enskog.h2(n, a),
            );
            assert!((h1 / d1 - 1.0).abs() < 1e-6, "n = {n}: H1 {h1} vs {d1}");
            assert!((h2 / d2 - 1.0).abs() < 1e-6, "n = {n}: H2 {h2} vs {d2}");
        }
    }

    /// At α = 1 the Enskog pressure is Henderson's, so both kernels give
    /// the same coefficients (to rounding) and, at α → 1 from a driven
    /// state, nearly the same force; at α = 0.8 they differ.
    #[test]
    fn kernels_agree_at_alpha_one_and_differ_below() {
        for n in [0.1, 0.366, 0.6, 0.8] {
            let (e, k) = (PressureKernel::Elastic, PressureKernel::Enskog);
            assert!((e.h1(n, 1.0) / k.h1(n, 1.0) - 1.0).abs() < 1e-12);
            assert!((e.h2(n, 1.0) / k.h2(n, 1.0) - 1.0).abs() < 1e-12);
        }
        let force = |kernel: PressureKernel, alpha: f64| {
            let h = Hydrodynamics::new(HomogeneousState::driven(0.366, alpha, 1.0));
            let m = PressureModel::new(h, Cutoff::for_state(&h)).unwrap();
            let km = KernelModel::new(m, kernel).unwrap();
            let g = Geometry::new(60.0, 8.0).unwrap();
            km.reduced_force(&g, 20.0, Spectrum::Full, Regularisation::SubtractLargeK)
                .unwrap()
        };
        let (e, k) = (
            force(PressureKernel::Elastic, 0.999),
            force(PressureKernel::Enskog, 0.999),
        );
        assert!((e - k).abs() < 1e-2 * e.abs(), "{e} vs {k}");
        let (e, k) = (
            force(PressureKernel::Elastic, 0.8),
            force(PressureKernel::Enskog, 0.8),
        );
        assert!((e - k).abs() > 1e-3 * e.abs(), "{e} vs {k}");
    }

    /// The sign change of C: 0.727 d⁻² with the elastic kernel for any α
    /// (docs/model.md); with the Enskog kernel it depends on α and lies
    /// near 0.735 d⁻² at α = 0.8.
    #[test]
    fn enskog_sign_change_moves_with_alpha() {
        let e = sign_change_density(0.8, 1.0).unwrap();
        assert!((e - 0.727).abs() < 1e-3, "{e}");
        let k8 = sign_change_density_with(PressureKernel::Enskog, 0.8, 1.0).unwrap();
        let k5 = sign_change_density_with(PressureKernel::Enskog, 0.5, 1.0).unwrap();
        assert!((k8 - 0.735).abs() < 5e-3, "{k8}");
        assert!((k5 - k8).abs() > 1e-3, "{k5} vs {k8}");
    }
}
