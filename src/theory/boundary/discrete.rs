//! The exact stationary moments of the grid equations without walls, the
//! twin against which the Langevin integrator is tested.
//!
//! On a periodic grid the staggered operators are diagonal in Fourier
//! space: mode k has the continuum drift M and noise B of
//! [`Hydrodynamics`] at |s| with s_i = 2 sin(k_i h/2)/h, the symbol of the
//! grid's differences. Heun's step maps ψ to Aψ + (I − dt M/2)ΔW with
//! A = I − dt M + dt²M²/2, so its stationary covariance solves the Stein
//! equation C = A C Aᵀ + (I − dt M/2) B dt (I − dt M/2)ᵀ, summed here by
//! doubling (C ← C + A C Aᵀ, A ← A²), which converges when every mode is
//! damped; as dt → 0 it tends to the Lyapunov solution of M C + C Mᵀ = B.

use crate::error::{Error, Result};
use crate::theory::hydro::{Hydrodynamics, StructureFactors};
use crate::theory::lyapunov::Matrix;

fn mul(a: &Matrix<4>, b: &Matrix<4>) -> Matrix<4> {
    let mut out = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            out[i][j] = (0..4).map(|l| a[i][l] * b[l][j]).sum();
        }
    }
    out
}

fn transpose(a: &Matrix<4>) -> Matrix<4> {
    let mut out = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            out[i][j] = a[j][i];
        }
    }
    out
}

fn add(a: &Matrix<4>, b: &Matrix<4>, x: f64) -> Matrix<4> {
    let mut out = *a;
    for i in 0..4 {
        for j in 0..4 {
            out[i][j] += x * b[i][j];
        }
    }
    out
}

fn identity() -> Matrix<4> {
    let mut out = [[0.0; 4]; 4];
    (0..4).for_each(|i| out[i][i] = 1.0);
    out
}

/// The stationary covariance of Heun's step of length `dt` for the mode of
/// symbol |s| = `s`, or `None` when it does not settle (an undamped mode,
/// or a step beyond the stable range).
pub fn heun_covariance(hydro: &Hydrodynamics, s: f64, dt: f64) -> Option<Matrix<4>> {
    let m = hydro.drift(s);
    let b = hydro.noise_matrix(s);
    let m2 = mul(&m, &m);
    let mut a = add(&add(&identity(), &m, -dt), &m2, 0.5 * dt * dt);
    let g = add(&identity(), &m, -0.5 * dt);
    let q = mul(&mul(&g, &b), &transpose(&g));
    let mut c = add(&[[0.0; 4]; 4], &q, dt);
    for _ in 0..200 {
        let next = add(&c, &mul(&mul(&a, &c), &transpose(&a)), 1.0);
        a = mul(&a, &a);
        let change = (0..4)
            .flat_map(|i| (0..4).map(move |j| (i, j)))
            .map(|(i, j)| (next[i][j] - c[i][j]).abs())
            .fold(0.0, f64::max);
        let scale = (0..4).map(|i| next[i][i].abs()).fold(0.0, f64::max);
        c = next;
        if !c.iter().flatten().all(|x| x.is_finite()) {
            return None;
        }
        if change <= 1e-15 * scale {
            return Some(c);
        }
    }
    None
}

/// ⟨δn²⟩, ⟨δn δT⟩, ⟨δT²⟩, ⟨u_l²⟩ and ⟨u_t²⟩ of one cell of a periodic
/// lx × ly grid of spacing `h` stepped with `dt` (`None`: the continuum
/// time limit), (1/V) Σ over its modes k ≠ 0 (the total mass is fixed).
pub fn cell_moments(
    hydro: &Hydrodynamics,
    lx: f64,
    ly: f64,
    h: f64,
    dt: Option<f64>,
) -> Result<StructureFactors> {
    let (nx, ny) = ((lx / h).round() as usize, (ly / h).round() as usize);
    let mut sum = [[0.0; 4]; 4];
    for i in 0..nx {
        for j in 0..ny {
            if i == 0 && j == 0 {
                continue;
            }
            let s = mode_symbol(i, lx, h).hypot(mode_symbol(j, ly, h));
            let c = match dt {
                Some(dt) => heun_covariance(hydro, s, dt),
                None => hydro.covariance(s),
            }
            .ok_or_else(|| Error::Runtime(format!("no stationary covariance at |s| = {s}")))?;
            sum = add(&sum, &c, 1.0);
        }
    }
    Ok(StructureFactors::from_covariance(&sum).scaled(1.0 / (lx * ly)))
}

/// The difference symbol |2 sin(k h/2)/h| of mode k = 2πi/l along a side
/// of length `l`.
pub fn mode_symbol(i: usize, l: f64, h: f64) -> f64 {
    let k = 2.0 * std::f64::consts::PI * i as f64 / l;
    2.0 * (0.5 * k * h).sin().abs() / h
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::theory::meanfield::HomogeneousState;

    /// Heun's stationary covariance tends to the Lyapunov solution as
    /// dt → 0, with an error falling like dt² (the analysis of one mode
    /// gives −(λ dt)²/4): halving dt divides it by 4 ± 20%.
    #[test]
    fn heun_covariance_tends_to_the_lyapunov_solution_like_dt_squared() {
        let h = Hydrodynamics::new(HomogeneousState::driven(0.366, 0.8, 1.0));
        let s = 1.3;
        let exact = h.covariance(s).unwrap();
        let err = |dt: f64| {
            let c = heun_covariance(&h, s, dt).unwrap();
            (c[0][0] / exact[0][0] - 1.0).abs()
        };
        let (e1, e2) = (err(0.02), err(0.01));
        assert!(e1 < 2e-2, "{e1}");
        assert!((e1 / e2 - 4.0).abs() < 0.8, "{e1} {e2}");
    }
}
