//! The renormalised pressure of an a × b rectangle as a sum over its
//! Fourier modes (docs/model.md):
//!
//!   ⟨p*⟩ = p0 + (1/(ab)) Σ_k [H1 S_nT(k) + T0 H2 S_nn(k)],
//!   k = (2πi/a, 2πj/b), k ≠ 0, |k| < k_c = 2π/max(d, l0),
//!
//! with either the full S_AB(k) or only its k⁻² part S⁰_AB/k².
//!
//! Regularisation. With the internal noise the full kernel
//! f(k) = H1 S_nT + T0 H2 S_nn tends to a nonzero constant f(∞) at large k:
//! the local, equilibrium-like fluctuations, δ-correlated in space, which
//! the local equation of state p0 already contains. Summed with a sharp
//! cutoff, that constant contributes f(∞) N(a, b)/(ab), where N counts the
//! lattice points inside the disk |k| < k_c; N/(ab) is k_c²/(4π) only on
//! average and jumps by 1/(ab) each time a lattice point crosses the
//! circle, so a rectangle-size-dependent "pressure" appears that is pure
//! mode counting. [`Regularisation::SubtractLargeK`] therefore sums
//! f(k) − f(∞): what is left is the k-dependent, long-range part, which
//! decays like k⁻² at large k, so the points near the cutoff weigh
//! ~1/k_c² as much and the result barely depends on where exactly the
//! cutoff falls (tested in tests/theory.rs). [`Regularisation::None`] keeps
//! the raw sum for comparison.

use super::hydro::{self, Hydrodynamics};
use crate::error::{Error, Result};

/// A sharp cutoff on |k|.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cutoff {
    /// k_c (d⁻¹).
    pub wavenumber: f64,
    /// Whether |k| = k_c itself is kept (|k| ≤ k_c) or not (|k| < k_c).
    pub inclusive: bool,
}

impl Cutoff {
    /// docs/model.md's cutoff |k| < 2π/max(d, l0) for `hydro`'s state.
    pub fn for_state(hydro: &Hydrodynamics) -> Self {
        Cutoff {
            wavenumber: hydro::cutoff_wavenumber(&hydro.state),
            inclusive: false,
        }
    }

    /// The same cutoff with k_c multiplied by `factor`.
    pub fn scaled(self, factor: f64) -> Self {
        Cutoff {
            wavenumber: self.wavenumber * factor,
            ..self
        }
    }

    /// Whether a mode with |k|² = `k2` is inside.
    pub fn admits(&self, k2: f64) -> bool {
        let kc2 = self.wavenumber * self.wavenumber;
        // Lattice points that sit on the circle up to rounding count as on it.
        let on = (k2 - kc2).abs() <= 1e-12 * kc2;
        if on { self.inclusive } else { k2 < kc2 }
    }
}

/// Which part of the structure factors is summed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Spectrum {
    /// The full S_AB(k) from the Lyapunov equation.
    Full,
    /// Only the k⁻² part S⁰_AB/k², i.e. the kernel C/k².
    InverseSquare,
}

/// How the large-k constant of the full kernel is treated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Regularisation {
    /// Sum f(k) − f(∞) (the default; see the module notes).
    #[default]
    SubtractLargeK,
    /// Raw sum of f(k): mode counting included.
    None,
}

/// (1/(ab)) Σ f(|k|) over k = (2πi/a, 2πj/b) ≠ 0 inside `cutoff` (d⁻²
/// times the units of f). Uses the symmetry f(±kx, ±ky) = f(|k|).
pub fn lattice_sum(
    a: f64,
    b: f64,
    cutoff: &Cutoff,
    mut f: impl FnMut(f64) -> Result<f64>,
) -> Result<f64> {
    let two_pi = 2.0 * std::f64::consts::PI;
    let (dx, dy) = (two_pi / a, two_pi / b);
    let kc = cutoff.wavenumber;
    let imax = (kc / dx).floor() as i64 + 1;
    let jmax = (kc / dy).floor() as i64 + 1;
    let mut sum = 0.0;
    for i in 0..=imax {
        for j in 0..=jmax {
            if i == 0 && j == 0 {
                continue;
            }
            let (kx, ky) = (dx * i as f64, dy * j as f64);
            let k2 = kx * kx + ky * ky;
            if !cutoff.admits(k2) {
                continue;
            }
            let weight = match (i, j) {
                (0, _) | (_, 0) => 2.0,
                _ => 4.0,
            };
            sum += weight * f(k2.sqrt())?;
        }
    }
    Ok(sum / (a * b))
}

/// The renormalised-pressure calculator of one homogeneous state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PressureModel {
    /// The linear hydrodynamics that gives S_AB(k).
    pub hydro: Hydrodynamics,
    /// The k-space cutoff.
    pub cutoff: Cutoff,
    /// C = H1 S⁰_nT + T0 H2 S⁰_nn (e0/d²).
    pub prefactor: f64,
    /// The large-k constant f(∞) of the full kernel (e0).
    pub kernel_at_infinity: f64,
}

impl PressureModel {
    /// For `hydro` with `cutoff`; fails if S(k → ∞) cannot be found.
    pub fn new(hydro: Hydrodynamics, cutoff: Cutoff) -> Result<Self> {
        let inf = hydro
            .large_k_limit()
            .ok_or_else(|| Error::Runtime("no stationary structure factor at large k".into()))?;
        Ok(PressureModel {
            hydro,
            cutoff,
            prefactor: hydro.casimir_prefactor(),
            kernel_at_infinity: hydro.pressure_kernel(&inf),
        })
    }

    /// The same model with another cutoff.
    pub fn with_cutoff(self, cutoff: Cutoff) -> Self {
        PressureModel { cutoff, ..self }
    }

    /// The pressure kernel f(k) = H1 S_nT(k) + T0 H2 S_nn(k) of `part`
    /// (e0), with f(∞) removed when `reg` says so (full part only).
    pub fn kernel(&self, k: f64, part: Spectrum, reg: Regularisation) -> Result<f64> {
        match part {
            Spectrum::InverseSquare => Ok(self.prefactor / (k * k)),
            Spectrum::Full => {
                let s = self.hydro.structure(k).ok_or_else(|| {
                    Error::Runtime(format!("no stationary structure factor at k = {k}"))
                })?;
                let f = self.hydro.pressure_kernel(&s);
                Ok(match reg {
                    Regularisation::SubtractLargeK => f - self.kernel_at_infinity,
                    Regularisation::None => f,
                })
            }
        }
    }

    /// ⟨p*⟩ − p0 of an a × b rectangle (e0/d²).
    pub fn excess_pressure(
        &self,
        a: f64,
        b: f64,
        part: Spectrum,
        reg: Regularisation,
    ) -> Result<f64> {
        lattice_sum(a, b, &self.cutoff, |k| self.kernel(k, part, reg))
    }

    /// ⟨p*⟩ = p0 + excess of an a × b rectangle, with p0 = T0 H(n0) (e0/d²).
    pub fn renormalised_pressure(
        &self,
        a: f64,
        b: f64,
        part: Spectrum,
        reg: Regularisation,
    ) -> Result<f64> {
        Ok(self.hydro.state.pressure() + self.excess_pressure(a, b, part, reg)?)
    }
}
