//! Linearised fluctuating hydrodynamics of the driven inelastic hard-disk
//! fluid around (n0, T0, u = 0): the drift matrix M(k), the noise matrix
//! B(k), the equal-time structure factors S_AB(k) from M S + S Mᵀ = B, and
//! their small-k prefactors S⁰_AB = lim k² S_AB(k).
//!
//! Model (van Noije, Ernst, Trizac and Pagonabarraga, Phys. Rev. E 59,
//! 4326 (1999), with the Enskog coefficients of [`super::transport`]), in
//! 2D with m = d = 1, for one Fourier mode k (∇ → ik):
//!
//! - ∂t δn = −n0 ∇·u;
//! - n0 ∂t u = −∇δp + η∇²u + γ∇(∇·u) + noise, with the Enskog pressure
//!   p = nT[1 + (1+α)φχ] and δp = p_n δn + p_T δT;
//! - n0 ∂t δT = −(p0 + n0T0ζ_U)∇·u + κ∇²δT + μ∇²δn
//!   − n0[∂(ζT)/∂n δn + ∂(ζT)/∂T δT] + noise, the last bracket being the
//!   cooling term ζ(n,T)T linearised at fixed Γ (docs/model.md's ζ ∝ nχ√T).
//!
//! The fields are ψ = (δn, δT, v, u_t) with v = i u_l (u_l the velocity
//! along k, u_t across it): multiplying u_l by i makes M(k) real, and
//! S_vv = S_ll, while S_nn, S_nT, S_TT are unchanged. Noise (white in time,
//! S_AB(k) = ⟨A_k B_k*⟩/V):
//!
//! - bath on the momentum: ⟨F_i F_j⟩ = mΓ δ_ij per grain gives Γ/n0 on
//!   each velocity component, independent of k (docs/model.md);
//! - internal (Landau–Lifshitz) noise at T0: 2T0(η+γ)k²/n0² on u_l,
//!   2T0ηk²/n0² on u_t, 2κT0²k²/n0² on δT, the elastic
//!   fluctuation–dissipation form used by van Noije et al.;
//! - optionally the bath's energy noise: each kick changes a grain's
//!   kinetic energy by v·Δp, uncorrelated with the momentum kicks, giving
//!   2ΓT0/n0 on δT. It is off by default, as in van Noije et al., and,
//!   like the collisional noise of inelastic collisions that this model
//!   leaves out, it changes neither S⁰ nor S(k → ∞).

use super::eos;
use super::lyapunov::{self, Matrix};
use super::meanfield::HomogeneousState;
use super::transport::{Reference, Transport};

/// Index of δn in ψ.
pub const DENSITY: usize = 0;
/// Index of δT in ψ.
pub const TEMPERATURE: usize = 1;
/// Index of v = i u_l (longitudinal velocity) in ψ.
pub const LONGITUDINAL: usize = 2;
/// Index of u_t (transverse velocity) in ψ.
pub const TRANSVERSE: usize = 3;

/// Which noise sources enter B(k).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NoiseModel {
    /// White-noise bath on the momentum (Γ/n0 on each velocity component).
    pub bath_momentum: bool,
    /// The bath's energy noise on δT (2ΓT0/n0).
    pub bath_energy: bool,
    /// Internal Landau–Lifshitz noise of the fluid at T0.
    pub internal: bool,
}

impl NoiseModel {
    /// The bath's noises of this model (`bath`) or its internal noise
    /// alone: the two parts a covariance, linear in the noise, splits into.
    pub fn part(&self, bath: bool) -> Self {
        NoiseModel {
            bath_momentum: bath && self.bath_momentum,
            bath_energy: bath && self.bath_energy,
            internal: !bath && self.internal,
        }
    }
}

impl Default for NoiseModel {
    /// Bath momentum noise and internal noise, as van Noije et al.
    fn default() -> Self {
        NoiseModel {
            bath_momentum: true,
            bath_energy: false,
            internal: true,
        }
    }
}

/// Equal-time structure factors at one k (all real).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct StructureFactors {
    /// S_nn (d⁻²).
    pub nn: f64,
    /// S_nT (e0).
    pub n_temp: f64,
    /// S_TT (e0² d²).
    pub temp_temp: f64,
    /// S_ll, longitudinal velocity (e0 d² with m = 1).
    pub long: f64,
    /// S_tt, transverse velocity (e0 d² with m = 1).
    pub trans: f64,
}

impl StructureFactors {
    /// Reads the structure factors off a covariance matrix of ψ.
    pub fn from_covariance(s: &Matrix<4>) -> Self {
        StructureFactors {
            nn: s[DENSITY][DENSITY],
            n_temp: s[DENSITY][TEMPERATURE],
            temp_temp: s[TEMPERATURE][TEMPERATURE],
            long: s[LONGITUDINAL][LONGITUDINAL],
            trans: s[TRANSVERSE][TRANSVERSE],
        }
    }

    /// Each factor multiplied by `x`.
    pub fn scaled(&self, x: f64) -> Self {
        StructureFactors {
            nn: x * self.nn,
            n_temp: x * self.n_temp,
            temp_temp: x * self.temp_temp,
            long: x * self.long,
            trans: x * self.trans,
        }
    }
}

/// The linearised fluctuating hydrodynamics of one homogeneous state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hydrodynamics {
    /// The homogeneous state (n0, T0, α, Γ).
    pub state: HomogeneousState,
    /// Its Enskog transport coefficients.
    pub transport: Transport,
    /// The noise sources in B(k).
    pub noise: NoiseModel,
    /// The reference state of the transport coefficients.
    pub reference: Reference,
    /// (∂p/∂n)_T of the Enskog pressure (e0).
    pub pressure_dn: f64,
    /// (∂p/∂T)_n of the Enskog pressure (d⁻²).
    pub pressure_dt: f64,
    /// Enskog pressure p0 at (n0, T0) (e0/d²).
    pub pressure: f64,
}

impl Hydrodynamics {
    /// Driven-reference transport coefficients and the default noise.
    pub fn new(state: HomogeneousState) -> Self {
        Self::with_options(state, Reference::Driven, NoiseModel::default())
    }

    /// With a chosen transport reference state and noise model.
    pub fn with_options(state: HomogeneousState, reference: Reference, noise: NoiseModel) -> Self {
        let (n, t, a) = (state.density, state.temperature, state.restitution);
        Hydrodynamics {
            state,
            transport: Transport::enskog(&state, reference),
            noise,
            reference,
            pressure_dn: eos::enskog_pressure_dn(n, t, a),
            pressure_dt: eos::enskog_pressure_dt(n, a),
            pressure: eos::enskog_pressure(n, t, a),
        }
    }

    /// Coefficient of k·v in the δT equation: (p0 + n0T0ζ_U)/n0 (e0).
    pub fn heating_by_compression(&self) -> f64 {
        let s = &self.state;
        (self.pressure + s.density * s.temperature * self.transport.cooling_rate_divergence)
            / s.density
    }

    /// The drift matrix M(k) of dψ/dt = −M(k)ψ + ξ for |k| = `k` (d⁻¹),
    /// in the real variables ψ = (δn, δT, i u_l, u_t).
    pub fn drift(&self, k: f64) -> Matrix<4> {
        let s = &self.state;
        let tr = &self.transport;
        let n0 = s.density;
        let k2 = k * k;
        let mut m = [[0.0; 4]; 4];
        m[DENSITY][LONGITUDINAL] = k * n0;
        m[LONGITUDINAL][DENSITY] = -k * self.pressure_dn / n0;
        m[LONGITUDINAL][TEMPERATURE] = -k * self.pressure_dt / n0;
        m[LONGITUDINAL][LONGITUDINAL] = k2 * tr.longitudinal_viscosity() / n0;
        m[TEMPERATURE][DENSITY] = s.cooling_dn() + k2 * tr.mu / n0;
        m[TEMPERATURE][TEMPERATURE] = s.cooling_dt() + k2 * tr.thermal_conductivity / n0;
        m[TEMPERATURE][LONGITUDINAL] = k * self.heating_by_compression();
        m[TRANSVERSE][TRANSVERSE] = k2 * tr.shear_viscosity / n0;
        m
    }

    /// The noise matrix B(k) (diagonal in ψ) for |k| = `k`.
    pub fn noise_matrix(&self, k: f64) -> Matrix<4> {
        let s = &self.state;
        let tr = &self.transport;
        let (n0, t0) = (s.density, s.temperature);
        let k2 = k * k;
        let mut b = [[0.0; 4]; 4];
        if self.noise.bath_momentum {
            b[LONGITUDINAL][LONGITUDINAL] += s.gamma / n0;
            b[TRANSVERSE][TRANSVERSE] += s.gamma / n0;
        }
        if self.noise.bath_energy {
            b[TEMPERATURE][TEMPERATURE] += 2.0 * s.gamma * t0 / n0;
        }
        if self.noise.internal {
            b[LONGITUDINAL][LONGITUDINAL] +=
                2.0 * t0 * tr.longitudinal_viscosity() * k2 / (n0 * n0);
            b[TRANSVERSE][TRANSVERSE] += 2.0 * t0 * tr.shear_viscosity * k2 / (n0 * n0);
            b[TEMPERATURE][TEMPERATURE] += 2.0 * tr.thermal_conductivity * t0 * t0 * k2 / (n0 * n0);
        }
        b
    }

    /// The equal-time covariance of ψ at |k| = `k` > 0, or `None` where
    /// the Lyapunov equation has no unique solution.
    pub fn covariance(&self, k: f64) -> Option<Matrix<4>> {
        lyapunov::solve(&self.drift(k), &self.noise_matrix(k))
    }

    /// S_nn, S_nT, S_TT, S_ll, S_tt at |k| = `k` > 0.
    pub fn structure(&self, k: f64) -> Option<StructureFactors> {
        self.covariance(k)
            .map(|s| StructureFactors::from_covariance(&s))
    }

    /// Small-k prefactors S⁰_AB = lim k² S_AB(k), in closed form. At small
    /// k the temperature relaxes at the rate b = ∂(ζT)/∂T while δn and v
    /// are conserved, so δT follows δn adiabatically,
    /// δT ≈ −(a/b)δn − (k/b)(w + a n0/b)v with a = ∂(ζT)/∂n and
    /// w = (p0 + n0T0ζ_U)/n0 (the a n0/b term is the lag of δT behind
    /// ∂t δn = −k n0 v); the remaining (δn, v) pair has sound speed
    /// c² = p_n − p_T a/b, damping ν = (η+γ)/n0 + p_T(w + a n0/b)/(n0 b)
    /// and noise Γ/n0, whose 2 × 2 Lyapunov solution gives
    /// S⁰_ll = Γ/(2n0ν), S⁰_nn = n0² S⁰_ll/c², S⁰_nT = −(a/b)S⁰_nn,
    /// S⁰_TT = (a/b)² S⁰_nn, and S⁰_tt = Γ/(2η). All zero without bath.
    pub fn prefactors(&self) -> StructureFactors {
        let s = &self.state;
        if !(self.noise.bath_momentum && s.is_driven() && s.cooling_dt() > 0.0) {
            return StructureFactors {
                nn: 0.0,
                n_temp: 0.0,
                temp_temp: 0.0,
                long: 0.0,
                trans: 0.0,
            };
        }
        let n0 = s.density;
        let (a, b) = (s.cooling_dn(), s.cooling_dt());
        let slave = a / b;
        let w = self.heating_by_compression();
        let c2 = self.pressure_dn - self.pressure_dt * slave;
        let nu = self.transport.longitudinal_viscosity() / n0
            + self.pressure_dt * (w + a * n0 / b) / (n0 * b);
        let long = s.gamma / n0 / (2.0 * nu);
        let nn = n0 * n0 * long / c2;
        StructureFactors {
            nn,
            n_temp: -slave * nn,
            temp_temp: slave * slave * nn,
            long,
            trans: s.gamma / (2.0 * self.transport.shear_viscosity),
        }
    }

    /// The large-k limit S(∞) of the structure factors, where the internal
    /// noise leaves a constant, local (equilibrium-like) part. Found by
    /// Richardson extrapolation S(∞) ≈ [4S(2K) − S(K)]/3 from the
    /// Lyapunov solutions at K = 10⁴ and 2K (the approach is ∝ k⁻²); the
    /// transverse part is exactly T0/n0.
    pub fn large_k_limit(&self) -> Option<StructureFactors> {
        const K: f64 = 1.0e4;
        let s1 = self.structure(K)?;
        let s2 = self.structure(2.0 * K)?;
        let r = |x1: f64, x2: f64| (4.0 * x2 - x1) / 3.0;
        Some(StructureFactors {
            nn: r(s1.nn, s2.nn),
            n_temp: r(s1.n_temp, s2.n_temp),
            temp_temp: r(s1.temp_temp, s2.temp_temp),
            long: r(s1.long, s2.long),
            trans: if self.noise.internal {
                self.state.temperature / self.state.density
            } else {
                0.0
            },
        })
    }

    /// The combination that enters the renormalised pressure,
    /// H1 S_nT + T0 H2 S_nn (docs/model.md), for the given structure factors
    /// (e0; (1/V) Σ_k of it is a pressure).
    pub fn pressure_kernel(&self, s: &StructureFactors) -> f64 {
        let n0 = self.state.density;
        eos::h1(n0) * s.n_temp + self.state.temperature * eos::h2(n0) * s.nn
    }

    /// The Casimir prefactor C = H1 S⁰_nT + T0 H2 S⁰_nn (e0/d²): the
    /// small-k pressure kernel is C/k².
    pub fn casimir_prefactor(&self) -> f64 {
        self.pressure_kernel(&self.prefactors())
    }
}

/// The relaxation time (t0) of the slowest transverse (shear) mode of a
/// periodic box whose longest side is `side` (d): 1/(ν_s k²) at
/// k = 2π/side, ν_s = η/(m n0) the Enskog kinematic viscosity of `state`.
/// The long-wavelength fluctuations, and the temperature with them, take
/// about this long to build up from a homogeneous start (docs/model.md).
pub fn shear_relaxation_time(state: &HomogeneousState, side: f64) -> f64 {
    let nu = Transport::enskog(state, Reference::Driven).shear_viscosity / state.density;
    let k = 2.0 * std::f64::consts::PI / side;
    1.0 / (nu * k * k)
}

/// The k-space cutoff k_c = 2π/max(d, l0) of docs/model.md (d⁻¹).
pub fn cutoff_wavenumber(state: &HomogeneousState) -> f64 {
    2.0 * std::f64::consts::PI / state.mean_free_path.max(1.0)
}
