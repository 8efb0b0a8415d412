//! Navier–Stokes transport coefficients of smooth inelastic hard disks in
//! the Enskog approximation: shear viscosity η, bulk viscosity γ, thermal
//! conductivity κ, the density-gradient heat-flux coefficient μ
//! (q = −κ∇T − μ∇n) and the linear coefficients of the cooling rate.
//!
//! Source: Garzó and Dufty, Phys. Rev. E 59, 5895 (1999) (GD99), written
//! for any dimension d; the reduced forms below are theirs, with the
//! reference units η0, κ0 of the dilute elastic gas. Choices made here:
//!
//! - First Sonine approximation with a Maxwellian reference (the fourth
//!   cumulant c* of the reference state set to 0). This keeps the cooling
//!   rate ζ = (1 − α²)ν/2 of docs/model.md, which fixes T0 (the c* corrections
//!   change ζ by a few per cent at α = 0.8).
//! - Two reference states. [`Reference::Cooling`] is GD99's homogeneous
//!   cooling state, where ∂T/∂t = −ζT gives the kinetic denominators
//!   ν_η − ζ/2, ν_κ − 2ζ and ν_κ − 3ζ/2. [`Reference::Driven`] is the
//!   white-noise bath of docs/model.md at its steady state: the bath does not
//!   act on the traceless stress or on the heat flux (its velocity-space
//!   Laplacian annihilates both moments) and ∂T/∂t = Γ − ζT vanishes at
//!   T0, so the time derivative of a coefficient drops out, while its
//!   gradient, ∇(Γ − ζT) = −∂(ζT)/∂T ∇T − ∂(ζT)/∂n ∇n, does not because
//!   Γ is uniform. The Chapman–Enskog balance then gives the denominators
//!   ν_η, ν_κ − 3ζ/2 and ν_κ (same structure as GD99, same numerators at
//!   c* = 0; compare Garzó, Chamorro and Vega Reyes, Phys. Rev. E 87,
//!   032201 (2013), for a bath that cannot compensate cooling locally).
//!
//! Both reduce to the elastic Enskog coefficients at α = 1 (Gass,
//! J. Chem. Phys. 54, 1898 (1971) in 2D; Chapman and Cowling in 3D).
//! Units: d = m = 1, T in energy units; η, γ in (m T)^(1/2)/d^(d−1), κ in
//! (T/m)^(1/2)/d^(d−1), μ in T^(3/2)·d (2D), ζ_U dimensionless.

use std::f64::consts::PI;

use super::eos;
use super::meanfield::HomogeneousState;

/// Which homogeneous reference state the Chapman–Enskog expansion uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Reference {
    /// Steady state of the uniform white-noise bath (docs/model.md's driving).
    #[default]
    Driven,
    /// Homogeneous cooling state of GD99 (no bath).
    Cooling,
}

/// Reduced (dimensionless) Enskog coefficients of GD99: η* = η/η0,
/// γ* = γ/η0, κ* = κ/κ0, μ* = n μ/(T κ0), and the collision frequencies
/// and cooling rate in units of ν0 = n T/η0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReducedTransport {
    /// Shear viscosity η*.
    pub shear_viscosity: f64,
    /// Kinetic part η*_k of the shear viscosity.
    pub shear_viscosity_kinetic: f64,
    /// Bulk viscosity γ*.
    pub bulk_viscosity: f64,
    /// Thermal conductivity κ*.
    pub thermal_conductivity: f64,
    /// Kinetic part κ*_k of the thermal conductivity.
    pub thermal_conductivity_kinetic: f64,
    /// Density-gradient heat-flux coefficient μ*.
    pub mu: f64,
    /// Kinetic part μ*_k.
    pub mu_kinetic: f64,
    /// Cooling rate ζ* = ζ0/ν0.
    pub cooling_rate: f64,
    /// Coefficient ζ_U of ∇·u in the cooling rate, ζ = ζ0 + ζ_U ∇·u.
    pub cooling_rate_divergence: f64,
    /// Collision frequency ν*_η of the stress moment.
    pub nu_eta: f64,
    /// Collision frequency ν*_κ of the heat-flux moment.
    pub nu_kappa: f64,
}

/// Γ(d/2) for a positive integer d (Γ(1/2) = √π, Γ(1) = 1, Γ(x+1) = xΓ(x)).
fn gamma_half(d: u32) -> f64 {
    let mut x = if d % 2 == 0 { 1.0 } else { 0.5 };
    let mut value = if d % 2 == 0 { 1.0 } else { PI.sqrt() };
    while 2.0 * x < f64::from(d) {
        value *= x;
        x += 1.0;
    }
    value
}

/// Dilute elastic shear viscosity η0 = (d+2)/8 Γ(d/2) π^(−(d−1)/2) √(mT)
/// σ^(1−d) (GD99), with m = σ = 1; in 2D η0 = √(T/π)/2.
pub fn eta0(dim: u32, temperature: f64) -> f64 {
    let d = f64::from(dim);
    (d + 2.0) / 8.0 * gamma_half(dim) * PI.powf(-(d - 1.0) / 2.0) * temperature.sqrt()
}

/// Dilute elastic thermal conductivity κ0 = d(d+2)/(2(d−1)) η0/m (GD99);
/// in 2D κ0 = 4η0 = 2√(T/π).
pub fn kappa0(dim: u32, temperature: f64) -> f64 {
    let d = f64::from(dim);
    d * (d + 2.0) / (2.0 * (d - 1.0)) * eta0(dim, temperature)
}

/// GD99's reduced Enskog coefficients in `dim` ≥ 2 dimensions at area (or
/// volume) fraction `phi`, contact value `chi`, logarithmic slope
/// `log_slope` = φ ∂ln χ/∂φ and restitution `alpha`, in the first Sonine
/// approximation with c* = 0. Formula by formula (GD99 numbering of the
/// d-dimensional results, c* = 0):
///
/// - ζ* = (d+2)/(4d) χ (1 − α²);
/// - ν*_η = 3/(4d) χ (1 − α + 2d/3)(1 + α);
/// - η*_k = [1 − 2^(d−2)/(d+2) (1+α)(1−3α) φχ] / (ν*_η − ζ*/2) (cooling)
///   or / ν*_η (driven);
/// - γ* = 2^(2d+1)/(π(d+2)) φ²χ (1+α);
/// - η* = η*_k [1 + 2^(d−1)/(d+2) φχ (1+α)] + d/(d+2) γ*;
/// - ν*_κ = (1+α)/d χ [(d−1)/2 + 3(d+8)(1−α)/16];
/// - κ*_k = (d−1)/d [1 + 3·2^(d−3)/(d+2) φχ (1+α)² (2α−1)] / (ν*_κ − 2ζ*)
///   (cooling) or / (ν*_κ − 3ζ*/2) (driven);
/// - κ* = κ*_k [1 + 3·2^(d−2)/(d+2) φχ (1+α)]
///   + 2^(2d+1)(d−1)/((d+2)²π) φ²χ (1+α);
/// - μ*_k = [ζ* κ*_k (1 + φ∂ln χ/∂φ) − 3·2^(d−2)(d−1)/(d(d+2)) φχ
///   (1 + φ∂ln χ/∂φ /2) α(1−α²)] / (ν*_κ − 3ζ*/2) (cooling) or / ν*_κ
///   (driven);
/// - μ* = μ*_k [1 + 3·2^(d−2)/(d+2) φχ (1+α)];
/// - ζ_U = −3·2^(d−2)/d φχ (1 − α²) (the f1 part of ζ_U vanishes at c* = 0).
pub fn reduced(
    dim: u32,
    phi: f64,
    chi: f64,
    log_slope: f64,
    alpha: f64,
    reference: Reference,
) -> ReducedTransport {
    let d = f64::from(dim);
    let p2 = |e: i32| 2f64.powi(e);
    let d_exp = dim as i32;
    let zeta = (d + 2.0) / (4.0 * d) * chi * (1.0 - alpha * alpha);
    let nu_eta = 3.0 / (4.0 * d) * chi * (1.0 - alpha + 2.0 * d / 3.0) * (1.0 + alpha);
    let eta_num = 1.0 - p2(d_exp - 2) / (d + 2.0) * (1.0 + alpha) * (1.0 - 3.0 * alpha) * phi * chi;
    let eta_den = match reference {
        Reference::Cooling => nu_eta - 0.5 * zeta,
        Reference::Driven => nu_eta,
    };
    let eta_k = eta_num / eta_den;
    let bulk = p2(2 * d_exp + 1) / (PI * (d + 2.0)) * phi * phi * chi * (1.0 + alpha);
    let eta = eta_k * (1.0 + p2(d_exp - 1) / (d + 2.0) * phi * chi * (1.0 + alpha))
        + d / (d + 2.0) * bulk;

    let nu_kappa =
        (1.0 + alpha) / d * chi * ((d - 1.0) / 2.0 + 3.0 * (d + 8.0) * (1.0 - alpha) / 16.0);
    let kappa_num = (d - 1.0) / d
        * (1.0
            + 3.0 * p2(d_exp - 3) / (d + 2.0)
                * phi
                * chi
                * (1.0 + alpha)
                * (1.0 + alpha)
                * (2.0 * alpha - 1.0));
    let (kappa_den, mu_den) = match reference {
        Reference::Cooling => (nu_kappa - 2.0 * zeta, nu_kappa - 1.5 * zeta),
        Reference::Driven => (nu_kappa - 1.5 * zeta, nu_kappa),
    };
    let kappa_k = kappa_num / kappa_den;
    let collisional = 1.0 + 3.0 * p2(d_exp - 2) / (d + 2.0) * phi * chi * (1.0 + alpha);
    let kappa = kappa_k * collisional
        + p2(2 * d_exp + 1) * (d - 1.0) / ((d + 2.0) * (d + 2.0) * PI)
            * phi
            * phi
            * chi
            * (1.0 + alpha);
    let mu_k = (zeta * kappa_k * (1.0 + log_slope)
        - 3.0 * p2(d_exp - 2) * (d - 1.0) / (d * (d + 2.0))
            * phi
            * chi
            * (1.0 + 0.5 * log_slope)
            * alpha
            * (1.0 - alpha * alpha))
        / mu_den;
    let mu = mu_k * collisional;
    let zeta_u = -3.0 * p2(d_exp - 2) / d * phi * chi * (1.0 - alpha * alpha);
    ReducedTransport {
        shear_viscosity: eta,
        shear_viscosity_kinetic: eta_k,
        bulk_viscosity: bulk,
        thermal_conductivity: kappa,
        thermal_conductivity_kinetic: kappa_k,
        mu,
        mu_kinetic: mu_k,
        cooling_rate: zeta,
        cooling_rate_divergence: zeta_u,
        nu_eta,
        nu_kappa,
    }
}

/// Dimensional Enskog transport coefficients of hard disks (2D) at a
/// homogeneous state (d = m = 1).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Transport {
    /// Shear viscosity η (√(mT)/d in 2D).
    pub shear_viscosity: f64,
    /// Bulk viscosity γ (√(mT)/d in 2D).
    pub bulk_viscosity: f64,
    /// Thermal conductivity κ (√(T/m)/d in 2D), q = −κ∇T − μ∇n.
    pub thermal_conductivity: f64,
    /// Density-gradient heat-flux coefficient μ (T^(3/2) d in 2D).
    pub mu: f64,
    /// ζ_U, the coefficient of ∇·u in ζ = ζ0 + ζ_U ∇·u (dimensionless).
    pub cooling_rate_divergence: f64,
}

impl Transport {
    /// GD99 Enskog coefficients of hard disks (d = 2) at `state` with
    /// Henderson's χ, in units d = m = 1: η = η0 η*, γ = η0 γ*, κ = κ0 κ*,
    /// μ = (T κ0/n) μ*.
    pub fn enskog(state: &HomogeneousState, reference: Reference) -> Self {
        let phi = state.area_fraction();
        let r = reduced(
            2,
            phi,
            eos::contact_value(phi),
            eos::contact_value_log_slope(phi),
            state.restitution,
            reference,
        );
        let t = state.temperature;
        let e0 = eta0(2, t);
        let k0 = kappa0(2, t);
        Transport {
            shear_viscosity: e0 * r.shear_viscosity,
            bulk_viscosity: e0 * r.bulk_viscosity,
            thermal_conductivity: k0 * r.thermal_conductivity,
            mu: t * k0 / state.density * r.mu,
            cooling_rate_divergence: r.cooling_rate_divergence,
        }
    }

    /// Longitudinal viscosity 2(1 − 1/d)η + γ = η + γ in 2D (√(mT)/d).
    pub fn longitudinal_viscosity(&self) -> f64 {
        self.shear_viscosity + self.bulk_viscosity
    }
}
