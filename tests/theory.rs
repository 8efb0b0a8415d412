//! Tests of the theory module: mean-field state, hard-disk thermodynamics,
//! Enskog transport, the Lyapunov structure factors, the k-sums and the
//! predicted force, and the `casimir theory` command.

// Matrix checks read best with explicit row and column indices.
#![allow(clippy::needless_range_loop)]

use std::f64::consts::PI;

use approx::assert_relative_eq;
use casimir::theory::eos;
use casimir::theory::force::{self, Geometry};
use casimir::theory::hydro::{Hydrodynamics, NoiseModel, StructureFactors};
use casimir::theory::ksum::{self, Cutoff, PressureModel, Regularisation, Spectrum};
use casimir::theory::lyapunov;
use casimir::theory::meanfield::HomogeneousState;
use casimir::theory::transport::{self, Reference, Transport};

/// The reference state of Cattuto et al. (2006): n = 0.366, α = 0.8, Γ = 1.
fn reference_state() -> HomogeneousState {
    HomogeneousState::driven(0.366, 0.8, 1.0)
}

fn reference_model() -> PressureModel {
    let h = Hydrodynamics::new(reference_state());
    PressureModel::new(h, Cutoff::for_state(&h)).unwrap()
}

// ---------------------------------------------------------------- mean field

#[test]
fn reference_temperature_and_collision_frequency_match_cattuto() {
    let s = reference_state();
    // Quoted as T0 = 1.84 e0 and ν0 = 3.03/t0: equal to the printed digits,
    // i.e. within half a unit of the last one.
    assert!(
        (s.temperature - 1.84).abs() < 0.005,
        "T0 = {}",
        s.temperature
    );
    assert!(
        (s.collision_frequency - 3.03).abs() < 0.005,
        "ν0 = {}",
        s.collision_frequency
    );
    // Energy balance Γ = ζ0 T0 holds to rounding.
    assert_relative_eq!(s.cooling_rate * s.temperature, 1.0, max_relative = 1e-12);
    assert_relative_eq!(
        s.mean_free_path,
        1.0 / (2.0 * 2f64.sqrt() * 0.366 * s.contact_value()),
        max_relative = 1e-15
    );
}

#[test]
fn try_driven_rejects_bad_input() {
    assert!(HomogeneousState::try_driven(-1.0, 0.8, 1.0).is_err());
    assert!(HomogeneousState::try_driven(1.2, 0.8, 1.0).is_err());
    assert!(HomogeneousState::try_driven(0.3, 1.0, 1.0).is_err());
    assert!(HomogeneousState::try_driven(0.3, 0.8, 0.0).is_err());
    assert!(HomogeneousState::try_driven(0.3, 0.8, 1.0).is_ok());
}

// -------------------------------------------------------------- eos

#[test]
fn h_over_n_is_henderson_equation_of_state() {
    for i in 1..100 {
        let phi = 0.009 * f64::from(i);
        let n = 4.0 * phi / PI;
        let henderson = 1.0 + 2.0 * phi * eos::contact_value(phi);
        // Two algebraically equal forms: agreement to rounding (1e-13).
        assert_relative_eq!(eos::h(n) / n, henderson, max_relative = 1e-13);
        // And p = T H(n) is Henderson's n T (1 + 2φχ).
        assert_relative_eq!(
            eos::pressure(n, 1.7),
            1.7 * n * henderson,
            max_relative = 1e-13
        );
        // The Enskog pressure of inelastic disks reduces to it at α = 1.
        assert_relative_eq!(
            eos::enskog_pressure(n, 1.7, 1.0),
            eos::pressure(n, 1.7),
            max_relative = 1e-13
        );
        assert_relative_eq!(
            eos::enskog_pressure_dn(n, 1.7, 1.0),
            eos::pressure_dn(n, 1.7),
            max_relative = 1e-12
        );
    }
}

#[test]
fn derivatives_match_finite_differences() {
    // Central differences with step 1e-5 have truncation error ~1e-10 and
    // rounding ~1e-11/1e-5: 1e-6 relative is a safe bound.
    let step = 1e-5;
    for i in 1..40 {
        let n = 0.025 * f64::from(i);
        let fd1 = (eos::h(n + step) - eos::h(n - step)) / (2.0 * step);
        assert_relative_eq!(eos::h1(n), fd1, max_relative = 1e-6);
        let fd2 = (eos::h1(n + step) - eos::h1(n - step)) / (2.0 * step) / 2.0;
        assert_relative_eq!(eos::h2(n), fd2, max_relative = 1e-6);
        let phi = eos::area_fraction(n);
        let fdc = (eos::contact_value(phi + step) - eos::contact_value(phi - step)) / (2.0 * step);
        assert_relative_eq!(eos::contact_value_derivative(phi), fdc, max_relative = 1e-6);
        let fdp = (eos::enskog_pressure(n + step, 1.3, 0.7)
            - eos::enskog_pressure(n - step, 1.3, 0.7))
            / (2.0 * step);
        assert_relative_eq!(
            eos::enskog_pressure_dn(n, 1.3, 0.7),
            fdp,
            max_relative = 1e-6
        );
    }
    // The cooling-term coefficients: ζ T ∝ n χ(n) T^(3/2) (docs/model.md).
    let s = reference_state();
    let zt = |n: f64, t: f64| 0.5 * (1.0 - 0.64) * eos::collision_frequency(n, t) * t;
    let fdn =
        (zt(s.density + step, s.temperature) - zt(s.density - step, s.temperature)) / (2.0 * step);
    let fdt =
        (zt(s.density, s.temperature + step) - zt(s.density, s.temperature - step)) / (2.0 * step);
    assert_relative_eq!(s.cooling_dn(), fdn, max_relative = 1e-6);
    assert_relative_eq!(s.cooling_dt(), fdt, max_relative = 1e-6);
}

// -------------------------------------------------------------- transport

/// Elastic 2D Enskog values (Gass, J. Chem. Phys. 54, 1898 (1971)):
/// η/η0 = 1/χ + 2φ + (1 + 8/π)φ²χ, κ/κ0 = 1/χ + 3φ + (9/4 + 4/π)φ²χ,
/// γ/η0 = 16φ²χ/π.
#[test]
fn elastic_limit_is_enskog_2d() {
    for reference in [Reference::Driven, Reference::Cooling] {
        for i in 1..10 {
            let phi = 0.07 * f64::from(i);
            let chi = eos::contact_value(phi);
            let r = transport::reduced(
                2,
                phi,
                chi,
                eos::contact_value_log_slope(phi),
                1.0,
                reference,
            );
            let eta = 1.0 / chi + 2.0 * phi + (1.0 + 8.0 / PI) * phi * phi * chi;
            let kappa = 1.0 / chi + 3.0 * phi + (2.25 + 4.0 / PI) * phi * phi * chi;
            // Same polynomials written two ways: rounding only.
            assert_relative_eq!(r.shear_viscosity, eta, max_relative = 1e-13);
            assert_relative_eq!(r.thermal_conductivity, kappa, max_relative = 1e-13);
            assert_relative_eq!(
                r.bulk_viscosity,
                16.0 * phi * phi * chi / PI,
                max_relative = 1e-13
            );
            assert_eq!(r.mu, 0.0);
            assert_eq!(r.cooling_rate, 0.0);
            assert_eq!(r.cooling_rate_divergence, 0.0);
        }
    }
}

/// Elastic 3D Enskog (Chapman and Cowling): η/η0 = (1/χ)(1 + 8φχ/5)² +
/// 768φ²χ/(25π), κ/κ0 = (1/χ)(1 + 12φχ/5)² + 512φ²χ/(25π).
#[test]
fn elastic_limit_is_enskog_3d() {
    for i in 1..8 {
        let phi = 0.06 * f64::from(i);
        let chi = 1.0 + 2.5 * phi; // any positive contact value will do
        let r = transport::reduced(3, phi, chi, 0.1, 1.0, Reference::Cooling);
        let eta = (1.0 + 1.6 * phi * chi).powi(2) / chi + 768.0 * phi * phi * chi / (25.0 * PI);
        let kappa = (1.0 + 2.4 * phi * chi).powi(2) / chi + 512.0 * phi * phi * chi / (25.0 * PI);
        assert_relative_eq!(r.shear_viscosity, eta, max_relative = 1e-13);
        assert_relative_eq!(r.thermal_conductivity, kappa, max_relative = 1e-13);
    }
    // Reference units: η0 = (5/16)√(T/π) in 3D, √(T/π)/2 in 2D; κ0 = 15η0/4, 4η0.
    assert_relative_eq!(
        transport::eta0(3, 2.0),
        5.0 / 16.0 * (2.0 / PI).sqrt(),
        max_relative = 1e-14
    );
    assert_relative_eq!(
        transport::eta0(2, 2.0),
        0.5 * (2.0 / PI).sqrt(),
        max_relative = 1e-14
    );
    assert_relative_eq!(
        transport::kappa0(3, 2.0),
        3.75 * transport::eta0(3, 2.0),
        max_relative = 1e-14
    );
    assert_relative_eq!(
        transport::kappa0(2, 2.0),
        4.0 * transport::eta0(2, 2.0),
        max_relative = 1e-14
    );
}

/// Dilute inelastic limit (φ → 0, χ → 1) of the Boltzmann coefficients in
/// the first Sonine approximation with c* = 0 (Brey, Dufty, Kim and Santos,
/// Phys. Rev. E 58, 4638 (1998), for the cooling state).
#[test]
fn dilute_inelastic_limit() {
    let alpha = 0.7;
    let zeta = 0.5 * (1.0 - alpha * alpha);
    let nu_eta = 3.0 / 8.0 * (1.0 - alpha + 4.0 / 3.0) * (1.0 + alpha);
    let nu_kappa = (1.0 + alpha) / 2.0 * (0.5 + 15.0 / 8.0 * (1.0 - alpha));
    let c = transport::reduced(2, 0.0, 1.0, 0.0, alpha, Reference::Cooling);
    assert_relative_eq!(c.cooling_rate, zeta, max_relative = 1e-14);
    assert_relative_eq!(
        c.shear_viscosity,
        1.0 / (nu_eta - zeta / 2.0),
        max_relative = 1e-14
    );
    assert_relative_eq!(
        c.thermal_conductivity,
        0.5 / (nu_kappa - 2.0 * zeta),
        max_relative = 1e-14
    );
    assert_relative_eq!(
        c.mu,
        zeta * c.thermal_conductivity / (nu_kappa - 1.5 * zeta),
        max_relative = 1e-14
    );
    let d = transport::reduced(2, 0.0, 1.0, 0.0, alpha, Reference::Driven);
    assert_relative_eq!(d.shear_viscosity, 1.0 / nu_eta, max_relative = 1e-14);
    assert_relative_eq!(
        d.thermal_conductivity,
        0.5 / (nu_kappa - 1.5 * zeta),
        max_relative = 1e-14
    );
    assert_relative_eq!(
        d.mu,
        zeta * d.thermal_conductivity / nu_kappa,
        max_relative = 1e-14
    );
    // The cooling rate agrees with docs/model.md's ζ = (1 − α²)ν/2 once ν0 = nT/η0.
    let s = HomogeneousState::driven(0.2, alpha, 1.0);
    let phi = s.area_fraction();
    let r = transport::reduced(2, phi, s.contact_value(), 0.0, alpha, Reference::Driven);
    let nu0 = s.density * s.temperature / transport::eta0(2, s.temperature);
    assert_relative_eq!(r.cooling_rate * nu0, s.cooling_rate, max_relative = 1e-13);
}

#[test]
fn transport_coefficients_are_positive_at_the_reference_state() {
    let t = Transport::enskog(&reference_state(), Reference::Driven);
    assert!(t.shear_viscosity > 0.0 && t.bulk_viscosity > 0.0);
    assert!(t.thermal_conductivity > 0.0 && t.mu > 0.0);
    assert!(t.cooling_rate_divergence < 0.0);
}

// -------------------------------------------------------------- Lyapunov

#[test]
fn lyapunov_solution_has_zero_residual() {
    let h = Hydrodynamics::new(reference_state());
    for k in [1e-3, 0.1, 1.0, 6.0, 100.0] {
        let m = h.drift(k);
        let b = h.noise_matrix(k);
        let s = h.covariance(k).unwrap();
        let r = lyapunov::residual(&m, &s, &b);
        let scale = b.iter().flatten().fold(0.0f64, |x, v| x.max(v.abs()));
        for v in r.iter().flatten() {
            // Gaussian elimination of a 10 × 10 system: residual at rounding
            // level relative to the noise (1e-10 leaves room for conditioning).
            assert!(
                v.abs() <= 1e-10 * scale,
                "k = {k}: residual {v}, scale {scale}"
            );
        }
        // S is a covariance: symmetric with a positive diagonal.
        for i in 0..4 {
            assert!(s[i][i] > 0.0);
            for j in 0..4 {
                assert_eq!(s[i][j], s[j][i]);
            }
        }
    }
}

#[test]
fn elastic_limit_is_equilibrium() {
    // α = 1, no bath, internal noise only: S_nn = nT/(∂p/∂n)_T at every k,
    // S_nT = 0, S_TT = T²/n (2D: c_v = 1 per grain), S_ll = S_tt = T/n.
    let state = HomogeneousState::equilibrium(0.4, 1.3);
    let h = Hydrodynamics::with_options(
        state,
        Reference::Driven,
        NoiseModel {
            bath_momentum: false,
            bath_energy: false,
            internal: true,
        },
    );
    let (n, t) = (0.4, 1.3);
    let snn = n * t / eos::pressure_dn(n, t);
    for k in [1e-2, 0.3, 1.0, 3.0, 30.0] {
        let s = h.structure(k).unwrap();
        // Exact solution; the solve is accurate to ~1e-12 relative.
        assert_relative_eq!(s.nn, snn, max_relative = 1e-9);
        assert!(s.n_temp.abs() < 1e-9 * (snn * t), "S_nT = {}", s.n_temp);
        assert_relative_eq!(s.temp_temp, t * t / n, max_relative = 1e-9);
        assert_relative_eq!(s.long, t / n, max_relative = 1e-9);
        assert_relative_eq!(s.trans, t / n, max_relative = 1e-9);
    }
    assert_eq!(h.prefactors().nn, 0.0);
}

#[test]
fn lyapunov_agrees_with_integrating_the_covariance() {
    // dS/dt = B − MS − SMᵀ from S = 0 at k = 0.5: the slowest rate is ≳ 0.1,
    // so t = 600 leaves e⁻⁶⁰ of the transient; RK4 with dt = 0.01 (rates ≲ 3)
    // is accurate far beyond the 1e-8 asked for.
    let h = Hydrodynamics::new(reference_state());
    let k = 0.5;
    let (m, b) = (h.drift(k), h.noise_matrix(k));
    let exact = h.covariance(k).unwrap();
    let integrated = lyapunov::integrate_covariance(&m, &b, &[[0.0; 4]; 4], 0.01, 60_000);
    for i in 0..4 {
        for j in 0..4 {
            assert!(
                (exact[i][j] - integrated[i][j]).abs() <= 1e-8 * exact[i][i].max(exact[j][j]),
                "S[{i}][{j}]: {} vs {}",
                exact[i][j],
                integrated[i][j]
            );
        }
    }
}

/// A small xorshift generator with Box–Muller normals for the Langevin test.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * PI * v).cos()
    }
}

#[test]
#[ignore = "slow: stochastic Euler–Maruyama run of the Langevin system (~10 s in release)"]
fn lyapunov_agrees_with_a_langevin_simulation() {
    // dψ = −Mψ dt + √B dW at k = 1 (B diagonal), time-averaged over
    // t = 2×10⁵ after a burn-in; the slowest relaxation time is ~10, so
    // there are ~10⁴ independent samples: a 3% statistical bound on the
    // diagonal (≈ 3σ), and on the off-diagonal relative to √(S_ii S_jj).
    let h = Hydrodynamics::new(reference_state());
    let k = 1.0;
    let (m, b) = (h.drift(k), h.noise_matrix(k));
    let exact = h.covariance(k).unwrap();
    let dt = 2e-3;
    let sd: Vec<f64> = (0..4).map(|i| (b[i][i] * dt).sqrt()).collect();
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let mut psi = [0.0f64; 4];
    let mut acc = [[0.0f64; 4]; 4];
    let (burn, steps) = (50_000usize, 100_000_000usize);
    for step in 0..burn + steps {
        let mut next = psi;
        for i in 0..4 {
            let drift: f64 = (0..4).map(|j| m[i][j] * psi[j]).sum();
            next[i] += -drift * dt + sd[i] * rng.normal();
        }
        psi = next;
        if step >= burn {
            for i in 0..4 {
                for j in 0..4 {
                    acc[i][j] += psi[i] * psi[j];
                }
            }
        }
    }
    for i in 0..4 {
        for j in 0..4 {
            let est = acc[i][j] / steps as f64;
            let scale = (exact[i][i] * exact[j][j]).sqrt();
            assert!(
                (est - exact[i][j]).abs() < 0.03 * scale,
                "S[{i}][{j}]: simulated {est}, Lyapunov {}",
                exact[i][j]
            );
        }
    }
}

// -------------------------------------------------------------- small and large k

fn relative_gap(a: &StructureFactors, b: &StructureFactors) -> f64 {
    [
        (a.nn, b.nn),
        (a.n_temp, b.n_temp),
        (a.temp_temp, b.temp_temp),
        (a.long, b.long),
        (a.trans, b.trans),
    ]
    .iter()
    .map(|(x, y)| ((x - y) / y).abs())
    .fold(0.0, f64::max)
}

#[test]
fn driven_structure_factors_diverge_as_k_minus_two() {
    for (n, alpha) in [(0.366, 0.8), (0.1, 0.9), (0.6, 0.5)] {
        let h = Hydrodynamics::new(HomogeneousState::driven(n, alpha, 1.0));
        let s0 = h.prefactors();
        let gap = |k: f64| relative_gap(&h.structure(k).unwrap().scaled(k * k), &s0);
        // k²S(k) = S⁰ + O(k²): the closed-form prefactors match to 1e-4 at
        // k = 1e-4 (the O(k²) term is largest at low density, measured
        // 1.2e-5 at n = 0.1, 3e-7 at n = 0.366) ...
        assert!(gap(1e-4) < 1e-4, "n = {n}: gap {}", gap(1e-4));
        // ... and the gap shrinks like k² (a factor 100 per decade; > 30).
        assert!(gap(1e-4) / gap(1e-3) < 1.0 / 30.0, "n = {n}");
        assert!(s0.nn > 0.0 && s0.temp_temp > 0.0 && s0.long > 0.0 && s0.trans > 0.0);
    }
}

#[test]
fn structure_factors_tend_to_a_constant_at_large_k() {
    let h = Hydrodynamics::new(reference_state());
    let inf = h.large_k_limit().unwrap();
    // The approach is ∝ k⁻² with a crossover near k ~ 1: at k = 10³ the
    // gap is ~1e-6 relative; 1e-5 allows for it.
    assert!(relative_gap(&h.structure(1e3).unwrap(), &inf) < 1e-5);
    // Transverse: exactly S_tt = Γ/(2ηk²) + T0/n0 (bath + internal noise).
    let s = h.structure(2.0).unwrap();
    let (t0, n0) = (h.state.temperature, h.state.density);
    assert_relative_eq!(
        s.trans,
        1.0 / (2.0 * h.transport.shear_viscosity * 4.0) + t0 / n0,
        max_relative = 1e-10
    );
    assert!(inf.nn > 0.0 && inf.long > 0.0);
}

// -------------------------------------------------------------- C and its sign

#[test]
fn casimir_prefactor_changes_sign_once() {
    let root = force::sign_change_density(0.8, 1.0).expect("C changes sign");
    // C < 0 at the reference density (repulsion), > 0 above the root.
    assert!(force::casimir_prefactor(0.366, 0.8, 1.0) < 0.0);
    assert!(force::casimir_prefactor(root - 1e-3, 0.8, 1.0) < 0.0);
    assert!(force::casimir_prefactor(root + 1e-3, 0.8, 1.0) > 0.0);
    assert!(root > 0.366 && root < eos::CLOSE_PACKING_DENSITY);
    // Only one sign change below close packing.
    let all = force::sign_change_densities(0.8, 1.0, 1e-3, 1.15, 400);
    assert_eq!(all.len(), 1, "{all:?}");
    // sign C = sign(H2 − (2H1/3n)(1 + φ∂ln χ/∂φ)) does not involve α or Γ:
    // the roots coincide to the bisection tolerance (1e-12, so 1e-9).
    for (alpha, gamma) in [(0.5, 1.0), (0.95, 3.0)] {
        let other = force::sign_change_density(alpha, gamma).unwrap();
        assert!((other - root).abs() < 1e-9, "{other} vs {root}");
    }
}

// -------------------------------------------------------------- k-sums

#[test]
fn inverse_square_sums_follow_the_aspect_ratio() {
    // Σ_k C/k² over an a × b rectangle: the i-line at j = 0 gives
    // (1/(ab)) 2 Σ_i C a²/(4π²i²) = C a/(12 b) (Σ 1/i² = π²/6), the rest grows
    // only logarithmically; so ⟨p*⟩ − p0 = C a/(12 b) + o(a) for a ≫ b, and
    // by symmetry C b/(12 a) for b ≫ a. The slope in a removes the
    // a-independent remainder; corrections are O(b/a), below 1% here.
    let model = reference_model();
    let c = model.prefactor;
    let p = |a: f64, b: f64| {
        model
            .excess_pressure(a, b, Spectrum::InverseSquare, Regularisation::None)
            .unwrap()
    };
    let b = 8.0;
    let slope = (p(800.0, b) - p(400.0, b)) / 400.0;
    assert_relative_eq!(slope, c / (12.0 * b), max_relative = 1e-2);
    let slope_b = (p(b, 800.0) - p(b, 400.0)) / 400.0;
    assert_relative_eq!(slope_b, c / (12.0 * b), max_relative = 1e-2);
    // The leading term dominates the whole excess once a/b is large.
    assert_relative_eq!(p(2000.0, b), c * 2000.0 / (12.0 * b), max_relative = 5e-2);
}

#[test]
fn lattice_sum_counts_modes_once() {
    // f = 1: the sum is (number of k ≠ 0 in the disk)/(ab); for a = b = 2π
    // and k_c = 2.5 the lattice is Z², with 20 points 0 < |k| < 2.5.
    let cut = Cutoff {
        wavenumber: 2.5,
        inclusive: false,
    };
    let a = 2.0 * PI;
    let s = ksum::lattice_sum(a, a, &cut, |_| Ok(1.0)).unwrap();
    assert_relative_eq!(s * a * a, 20.0, max_relative = 1e-14);
    // On the circle |k| = 2: (±2, 0), (0, ±2) count only when inclusive.
    let strict = Cutoff {
        wavenumber: 2.0,
        inclusive: false,
    };
    let closed = Cutoff {
        wavenumber: 2.0,
        inclusive: true,
    };
    let n_strict = ksum::lattice_sum(a, a, &strict, |_| Ok(1.0)).unwrap() * a * a;
    let n_closed = ksum::lattice_sum(a, a, &closed, |_| Ok(1.0)).unwrap() * a * a;
    assert_relative_eq!(n_strict, 8.0, max_relative = 1e-14);
    assert_relative_eq!(n_closed, 12.0, max_relative = 1e-14);
}

// -------------------------------------------------------------- force

fn separations(l: f64, d: f64) -> Vec<f64> {
    let mut r = d + 1.0;
    let mut out = Vec::new();
    while r <= l / 2.0 + 1e-9 {
        out.push(r);
        r += 1.0;
    }
    out
}

#[test]
fn forces_exist_and_repel_at_the_reference_state() {
    let model = reference_model();
    let reg = Regularisation::SubtractLargeK;
    for l in [60.0, 80.0] {
        let g = Geometry::new(l, 8.0).unwrap();
        for r in separations(l, 8.0) {
            let full = force::reduced_force(&model, &g, r, Spectrum::Full, reg).unwrap();
            let k2 = force::reduced_force(&model, &g, r, Spectrum::InverseSquare, reg).unwrap();
            assert!(full.is_finite() && k2.is_finite());
            if r == l / 2.0 {
                // Regions I and II coincide: no force, to rounding.
                assert!(full.abs() < 1e-12 && k2.abs() < 1e-12);
            } else {
                // C < 0: the shorter region I has the larger pressure, so
                // the k⁻² force repels; so does the full one from R = D + 2.
                assert!(k2 > 0.0, "L = {l}, R = {r}: k2 {k2}");
                if r >= 10.0 {
                    assert!(full > 0.0, "L = {l}, R = {r}: full {full}");
                }
            }
        }
    }
    // At R = 20 the two agree within 10% (measured: 5% at L = 60, 1% at 80)
    // and the force grows with L (the outer region grows).
    let at = |l: f64, part| {
        force::reduced_force(&model, &Geometry::new(l, 8.0).unwrap(), 20.0, part, reg).unwrap()
    };
    for l in [60.0, 80.0] {
        assert_relative_eq!(
            at(l, Spectrum::Full),
            at(l, Spectrum::InverseSquare),
            max_relative = 0.1
        );
    }
    assert!(at(80.0, Spectrum::Full) > at(60.0, Spectrum::Full));
}

#[test]
fn regularised_force_barely_depends_on_the_cutoff() {
    let base = reference_model();
    let variants = [
        base.with_cutoff(Cutoff {
            inclusive: true,
            ..base.cutoff
        }),
        base.with_cutoff(base.cutoff.scaled(1.1)),
        base.with_cutoff(base.cutoff.scaled(0.9)),
    ];
    let reg = Regularisation::SubtractLargeK;
    for l in [60.0, 80.0] {
        let g = Geometry::new(l, 8.0).unwrap();
        let mut worst_full: f64 = 0.0;
        let mut worst_raw: f64 = 0.0;
        for r in separations(l, 8.0) {
            let f0 = force::reduced_force(&base, &g, r, Spectrum::Full, reg).unwrap();
            let k0 = force::reduced_force(&base, &g, r, Spectrum::InverseSquare, reg).unwrap();
            let raw0 =
                force::reduced_force(&base, &g, r, Spectrum::Full, Regularisation::None).unwrap();
            for v in &variants {
                let f = force::reduced_force(v, &g, r, Spectrum::Full, reg).unwrap();
                let k = force::reduced_force(v, &g, r, Spectrum::InverseSquare, reg).unwrap();
                let raw =
                    force::reduced_force(v, &g, r, Spectrum::Full, Regularisation::None).unwrap();
                worst_full = worst_full.max((f - f0).abs());
                worst_raw = worst_raw.max((raw - raw0).abs());
                // From R = D + 4 (region I at least 4 × 8) the regularised
                // force moves by less than 0.015 (measured ≤ 0.011, i.e.
                // ≤ 1.3% of F·D/T0 ≈ 0.8 there); the k⁻² part likewise.
                if r >= 12.0 {
                    assert!((f - f0).abs() < 0.015, "L = {l}, R = {r}: {f} vs {f0}");
                    assert!((k - k0).abs() < 0.015, "L = {l}, R = {r}: {k} vs {k0}");
                }
            }
        }
        // Over all R from D + 1, where region I holds only a handful of modes,
        // the regularised force still moves by < 0.1 (measured 0.055, as
        // much as the k⁻² part alone: the sharp edge of a 1 × 8 region), while
        // the raw sum, counting lattice points against the constant S(∞),
        // jumps by tens (measured ~ 50): the trap the regularisation removes.
        assert!(worst_full < 0.1, "L = {l}: {worst_full}");
        assert!(worst_raw > 10.0, "L = {l}: {worst_raw}");
    }
}

// -------------------------------------------------------------- command

mod command {
    use casimir::cli::theory::{self, TheoryArgs};
    use casimir::error::Error;
    use clap::Parser;

    #[derive(Parser, Debug)]
    struct Cli {
        #[command(flatten)]
        args: TheoryArgs,
    }

    fn parse(args: &[&str]) -> TheoryArgs {
        let mut all = vec!["casimir-theory"];
        all.extend_from_slice(args);
        Cli::try_parse_from(all).expect("parses").args
    }

    fn input_key(args: &[&str]) -> String {
        match theory::run(&parse(args)) {
            Err(Error::Input(e)) => e.key,
            other => panic!("{args:?}: expected an input error, got {other:?}"),
        }
    }

    #[test]
    fn bad_input_names_the_flag() {
        assert_eq!(input_key(&["--density", "-1"]), "--density");
        assert_eq!(input_key(&["--density", "1.2"]), "--density");
        assert_eq!(input_key(&["--restitution", "0"]), "--restitution");
        assert_eq!(input_key(&["--restitution", "1.5"]), "--restitution");
        assert_eq!(input_key(&["--gamma", "0"]), "--gamma");
        assert_eq!(
            input_key(&[
                "force", "--box", "60", "--from", "9", "--to", "20", "--step", "0"
            ]),
            "--step"
        );
        assert_eq!(
            input_key(&[
                "force", "--box", "60", "--from", "20", "--to", "9", "--step", "1"
            ]),
            "--from"
        );
        assert_eq!(
            input_key(&[
                "force", "--box", "60", "--from", "7", "--to", "20", "--step", "1"
            ]),
            "--from"
        );
        assert_eq!(
            input_key(&[
                "force", "--box", "60", "--from", "9", "--to", "55", "--step", "1"
            ]),
            "--to"
        );
        assert_eq!(
            input_key(&[
                "force", "--box", "10", "--from", "9", "--to", "9", "--step", "1"
            ]),
            "--box"
        );
        assert_eq!(
            input_key(&[
                "force",
                "--box",
                "60",
                "--diameter",
                "-2",
                "--from",
                "9",
                "--to",
                "9",
                "--step",
                "1"
            ]),
            "--diameter"
        );
        assert_eq!(
            input_key(&["structure", "--kmin", "0", "--kmax", "1"]),
            "--kmin"
        );
        assert_eq!(
            input_key(&["structure", "--kmin", "2", "--kmax", "1"]),
            "--kmax"
        );
        assert_eq!(
            input_key(&["--density", "2", "structure", "--kmin", "1", "--kmax", "2"]),
            "--density"
        );
        assert_eq!(
            input_key(&[
                "structure",
                "--density",
                "nan",
                "--kmin",
                "1",
                "--kmax",
                "2"
            ]),
            "--density"
        );
    }

    #[test]
    fn json_summary_has_the_contract_fields() {
        let state = theory::state_from_flags(0.366, 0.8, 1.0).unwrap();
        let v = theory::summary_json(&state, &[]).unwrap();
        for key in [
            "temperature_mean_field",
            "collision_frequency_mean_field",
            "mean_free_path",
            "h1",
            "h2",
            "c_prefactor",
            "c_sign_change_density",
        ] {
            assert!(v.get(key).is_some_and(|x| x.is_number()), "{key} in {v}");
        }
        // Printed-precision check as in the mean-field test.
        assert!((v["temperature_mean_field"].as_f64().unwrap() - 1.84).abs() < 0.005);
        // The elastic gas has no C sign change to report.
        let eq =
            theory::summary_json(&theory::state_from_flags(0.366, 1.0, 1.0).unwrap(), &[]).unwrap();
        assert!(eq["c_sign_change_density"].is_null());
    }

    /// `--measured` puts a merged scan's F·D/T0 of the same box, with its
    /// errors, into the figure; a table without the merge's columns is
    /// refused naming the flag and the column.
    #[test]
    fn force_figure_shows_a_measured_table() {
        let dir = tempfile::tempdir().unwrap();
        let table = dir.path().join("merged.csv");
        std::fs::write(
            &table,
            "status,lx_d,separation_d,f_d_over_t0,f_d_over_t0_stderr\n\
             done,60,12,0.514,0.057\ndone,80,20,0.174,0.065\n",
        )
        .unwrap();
        let svg = dir.path().join("f.svg");
        let m = table.to_str().unwrap();
        let flags = [
            "force",
            "--box",
            "60",
            "--from",
            "12",
            "--to",
            "20",
            "--step",
            "4",
            "--figure",
            svg.to_str().unwrap(),
            "--measured",
            m,
        ];
        theory::run(&parse(&flags)).unwrap();
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(text.contains("measured, L = 60"), "no measured series");
        std::fs::write(&table, "lx_d,separation_d,force\n60,12,0.5\n").unwrap();
        let e = theory::run(&parse(&flags)).unwrap_err();
        assert!(
            matches!(&e, Error::Input(i) if i.key == "--measured"),
            "{e}"
        );
        assert!(e.to_string().contains("f_d_over_t0"), "{e}");
    }

    #[test]
    fn force_and_structure_write_csv_and_svg() {
        let dir = tempfile::tempdir().unwrap();
        let csv_path = dir.path().join("force.csv");
        let out = csv_path.to_str().unwrap();
        let args = parse(&[
            "force",
            "--box",
            "60,80",
            "--diameter",
            "8",
            "--from",
            "9",
            "--to",
            "30",
            "--step",
            "1",
            "--out",
            out,
        ]);
        theory::run(&args).unwrap();
        let text = std::fs::read_to_string(&csv_path).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some("box,separation,force_full,force_k2"));
        assert_eq!(lines.count(), 2 * 22);
        let svg = std::fs::read_to_string(dir.path().join("force.svg")).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("<polyline"));

        let one = dir.path().join("one.csv");
        let args = parse(&[
            "force",
            "--box",
            "60",
            "--from",
            "20",
            "--to",
            "20",
            "--step",
            "1",
            "--out",
            one.to_str().unwrap(),
            "--density",
            "0.3",
        ]);
        theory::run(&args).unwrap();
        let text = std::fs::read_to_string(&one).unwrap();
        assert_eq!(text.lines().next(), Some("separation,force_full,force_k2"));
        assert_eq!(text.lines().count(), 2);

        let s_path = dir.path().join("s.csv");
        let args = parse(&[
            "structure",
            "--kmin",
            "0.01",
            "--kmax",
            "10",
            "--points",
            "7",
            "--out",
            s_path.to_str().unwrap(),
        ]);
        theory::run(&args).unwrap();
        let text = std::fs::read_to_string(&s_path).unwrap();
        assert_eq!(text.lines().next(), Some("k,S_nn,S_nT,S_TT,S_ll,S_tt"));
        assert_eq!(text.lines().count(), 8);
        assert!(dir.path().join("s.svg").exists());
    }

    #[test]
    fn global_flags_work_on_either_side_of_the_subcommand() {
        let before = parse(&[
            "--density",
            "0.3",
            "structure",
            "--kmin",
            "1",
            "--kmax",
            "2",
        ]);
        let after = parse(&[
            "structure",
            "--kmin",
            "1",
            "--kmax",
            "2",
            "--density",
            "0.3",
        ]);
        assert_eq!(before.density, 0.3);
        assert_eq!(after.density, 0.3);
        assert_eq!(parse(&[]).density, 0.366);
    }
}

// ------------------------------------------------- temperature against L

/// The temperature correction's slope in ln L from the k⁻² prefactors
/// (the analytic (1/V)Σ 1/k² → ln(L)/(2π)) matches the full box sums of
/// theory::temperature between L = 160 and 320 d, where the k⁻² part
/// dominates the modes that change, within 3%; and the flow's share is
/// the k-sum of S_ll + S_tt alone, m(S⁰_ll + S⁰_tt)/(4π T0).
#[test]
fn temperature_grows_like_ln_l_at_the_slope_of_the_prefactors() {
    use casimir::theory::temperature;
    let h = Hydrodynamics::new(reference_state());
    let cut = Cutoff::for_state(&h);
    let t0 = h.state.temperature;
    let at = |l: f64| temperature::box_correction(&h, l, l, &cut).unwrap().total() / t0;
    let slope = (at(320.0) - at(160.0)) / 2f64.ln();
    let b = temperature::log_slope(&h);
    assert_relative_eq!(slope, b.total() / t0, max_relative = 0.03);
    let p = h.prefactors();
    assert_relative_eq!(
        b.flow,
        (p.long + p.trans) / (4.0 * PI),
        max_relative = 1e-12
    );
    // It is positive at the reference state: T grows with L.
    assert!(b.total() > 0.0);
}
