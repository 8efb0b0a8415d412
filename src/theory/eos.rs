//! Hard-disk thermodynamics: Henderson's contact value χ(φ), the equation of
//! state p = T H(n) and its density derivatives H1 = H'(n), H2 = H''(n)/2,
//! and the Enskog pressure of inelastic disks used in the hydrodynamics.
//!
//! Units: lengths in d, masses in m (d = m = 1), so n is in d⁻², p in e0/d²
//! when T is in e0, and H in d⁻².

use std::f64::consts::PI;

/// Close-packing density of hard disks, n_cp = 2/(√3 d²) (hexagonal packing).
pub const CLOSE_PACKING_DENSITY: f64 = 1.154_700_538_379_251_5;

/// Area fraction φ = π n d²/4 of number density `n` (d⁻²).
pub fn area_fraction(n: f64) -> f64 {
    PI * n / 4.0
}

/// Henderson's contact value of the pair distribution of hard disks,
/// χ(φ) = (1 − 7φ/16)/(1 − φ)² (Henderson, Mol. Phys. 30, 971 (1975)).
pub fn contact_value(phi: f64) -> f64 {
    (1.0 - 7.0 * phi / 16.0) / ((1.0 - phi) * (1.0 - phi))
}

/// dχ/dφ of Henderson's contact value,
/// χ'(φ) = −(7/16)/(1 − φ)² + 2(1 − 7φ/16)/(1 − φ)³.
pub fn contact_value_derivative(phi: f64) -> f64 {
    let q = 1.0 - phi;
    -7.0 / 16.0 / (q * q) + 2.0 * (1.0 - 7.0 * phi / 16.0) / (q * q * q)
}

/// The logarithmic derivative φ ∂ ln χ/∂φ of Henderson's contact value.
pub fn contact_value_log_slope(phi: f64) -> f64 {
    phi * contact_value_derivative(phi) / contact_value(phi)
}

/// Enskog collision frequency per grain in 2D, ν = 2 n d χ √(π T / m)
/// (docs/model.md), in units of the time that `t` implies.
pub fn collision_frequency(n: f64, t: f64) -> f64 {
    2.0 * n * contact_value(area_fraction(n)) * (PI * t).sqrt()
}

/// Mean free path l = 1/(2√2 n d χ) (docs/model.md), in d.
pub fn mean_free_path(n: f64) -> f64 {
    1.0 / (2.0 * std::f64::consts::SQRT_2 * n * contact_value(area_fraction(n)))
}

/// g(φ) = (1 + φ²/8)/(1 − φ)², so that H(n) = n g(φ).
fn g(phi: f64) -> f64 {
    (1.0 + phi * phi / 8.0) / ((1.0 - phi) * (1.0 - phi))
}

/// g'(φ) = (φ/4)/(1 − φ)² + 2(1 + φ²/8)/(1 − φ)³.
fn g1(phi: f64) -> f64 {
    let q = 1.0 - phi;
    phi / 4.0 / (q * q) + 2.0 * (1.0 + phi * phi / 8.0) / (q * q * q)
}

/// g''(φ) = (1/4)/(1 − φ)² + φ/(1 − φ)³ + 6(1 + φ²/8)/(1 − φ)⁴.
fn g2(phi: f64) -> f64 {
    let q = 1.0 - phi;
    0.25 / (q * q) + phi / (q * q * q) + 6.0 * (1.0 + phi * phi / 8.0) / (q * q * q * q)
}

/// H(n) = n (1 + φ²/8)/(1 − φ)² (d⁻²): the hard-disk equation of state
/// p = T H(n), identical to Henderson's p = n T (1 + 2φχ) (docs/model.md).
pub fn h(n: f64) -> f64 {
    n * g(area_fraction(n))
}

/// H1 = H'(n) (dimensionless): with φ = πn/4, H' = g + φ g'(φ).
pub fn h1(n: f64) -> f64 {
    let phi = area_fraction(n);
    g(phi) + phi * g1(phi)
}

/// H2 = H''(n)/2 (d²): H'' = (π/4)(2g' + φ g'').
pub fn h2(n: f64) -> f64 {
    let phi = area_fraction(n);
    0.5 * (PI / 4.0) * (2.0 * g1(phi) + phi * g2(phi))
}

/// Equilibrium hard-disk pressure p = T H(n) (e0/d² for T in e0).
pub fn pressure(n: f64, t: f64) -> f64 {
    t * h(n)
}

/// Isothermal (∂p/∂n)_T = T H1 of the equilibrium pressure (e0).
pub fn pressure_dn(n: f64, t: f64) -> f64 {
    t * h1(n)
}

/// (∂p/∂T)_n = H(n) of the equilibrium pressure (d⁻²).
pub fn pressure_dt(n: f64) -> f64 {
    h(n)
}

/// Enskog pressure of smooth inelastic disks, p = n T [1 + (1 + α) φ χ]
/// (Garzó and Dufty, Phys. Rev. E 59, 5895 (1999), p* = 1 + 2^(d−2)(1+α)φχ
/// at d = 2); equal to [`pressure`] at α = 1. Units as [`pressure`].
pub fn enskog_pressure(n: f64, t: f64, restitution: f64) -> f64 {
    let phi = area_fraction(n);
    n * t * (1.0 + (1.0 + restitution) * phi * contact_value(phi))
}

/// (∂p/∂n)_T of [`enskog_pressure`]: T [1 + (1 + α)(2φχ + φ²χ')] (e0).
pub fn enskog_pressure_dn(n: f64, t: f64, restitution: f64) -> f64 {
    let phi = area_fraction(n);
    let chi = contact_value(phi);
    let dchi = contact_value_derivative(phi);
    t * (1.0 + (1.0 + restitution) * (2.0 * phi * chi + phi * phi * dchi))
}

/// (∂p/∂T)_n of [`enskog_pressure`]: p/T (d⁻²).
pub fn enskog_pressure_dt(n: f64, restitution: f64) -> f64 {
    enskog_pressure(n, 1.0, restitution)
}
