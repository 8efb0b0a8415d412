//! Real Lyapunov equations M S + S Mᵀ = B for a symmetric S, the
//! equal-time covariance of the linear Langevin system dψ/dt = −Mψ + ξ
//! with ⟨ξ(t)ξᵀ(t')⟩ = B δ(t − t') (Gardiner, Handbook of Stochastic
//! Methods, §4.4.6). Small dense systems only: the N(N+1)/2 unknowns of S
//! are found by Gaussian elimination with row equilibration, partial
//! pivoting and one step of iterative refinement.

use super::dense::gauss;

/// A dense square matrix stored row by row.
pub type Matrix<const N: usize> = [[f64; N]; N];

/// Index of the unknown S_ij (i ≤ j) in the packed upper triangle.
fn packed(i: usize, j: usize, n: usize) -> usize {
    let (i, j) = if i <= j { (i, j) } else { (j, i) };
    i * n - i * (i + 1) / 2 + j
}

/// The linear system A x = r whose solution x packs S (upper triangle).
fn assemble<const N: usize>(m: &Matrix<N>, b: &Matrix<N>) -> (Vec<Vec<f64>>, Vec<f64>) {
    let size = N * (N + 1) / 2;
    let mut a = vec![vec![0.0; size]; size];
    let mut r = vec![0.0; size];
    for i in 0..N {
        for j in i..N {
            let row = packed(i, j, N);
            // (M S)_ij = Σ_l M_il S_lj and (S Mᵀ)_ij = Σ_l S_il M_jl.
            for l in 0..N {
                a[row][packed(l, j, N)] += m[i][l];
                a[row][packed(i, l, N)] += m[j][l];
            }
            r[row] = b[i][j];
        }
    }
    (a, r)
}

/// The symmetric solution S of M S + S Mᵀ = B (B symmetric), or `None`
/// when M has two eigenvalues summing to zero (no unique stationary
/// covariance, e.g. an undamped mode).
pub fn solve<const N: usize>(m: &Matrix<N>, b: &Matrix<N>) -> Option<Matrix<N>> {
    let (a, r) = assemble(m, b);
    let x = gauss(a.clone(), r.clone())?;
    // One step of iterative refinement: solve A δ = r − A x.
    let residual: Vec<f64> = a
        .iter()
        .zip(&r)
        .map(|(row, ri)| ri - row.iter().zip(&x).map(|(u, v)| u * v).sum::<f64>())
        .collect();
    let x = match gauss(a, residual) {
        Some(dx) => x.iter().zip(&dx).map(|(u, v)| u + v).collect(),
        None => x,
    };
    let mut s = [[0.0; N]; N];
    for (i, row) in s.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = x[packed(i, j, N)];
        }
    }
    Some(s)
}

/// The residual M S + S Mᵀ − B, for checking a solution.
pub fn residual<const N: usize>(m: &Matrix<N>, s: &Matrix<N>, b: &Matrix<N>) -> Matrix<N> {
    let mut out = [[0.0; N]; N];
    for i in 0..N {
        for j in 0..N {
            out[i][j] = (0..N)
                .map(|l| m[i][l] * s[l][j] + s[i][l] * m[j][l])
                .sum::<f64>()
                - b[i][j];
        }
    }
    out
}

/// Integrates the covariance equation dS/dt = B − M S − S Mᵀ of the
/// Langevin system from `s0` over `steps` classical Runge–Kutta steps of
/// length `dt`; its long-time limit is the Lyapunov solution.
pub fn integrate_covariance<const N: usize>(
    m: &Matrix<N>,
    b: &Matrix<N>,
    s0: &Matrix<N>,
    dt: f64,
    steps: usize,
) -> Matrix<N> {
    let rate = |s: &Matrix<N>| {
        let r = residual(m, s, b);
        let mut out = [[0.0; N]; N];
        for i in 0..N {
            for j in 0..N {
                out[i][j] = -r[i][j];
            }
        }
        out
    };
    let axpy = |s: &Matrix<N>, k: &Matrix<N>, h: f64| {
        let mut out = *s;
        for i in 0..N {
            for j in 0..N {
                out[i][j] += h * k[i][j];
            }
        }
        out
    };
    let mut s = *s0;
    for _ in 0..steps {
        let k1 = rate(&s);
        let k2 = rate(&axpy(&s, &k1, dt / 2.0));
        let k3 = rate(&axpy(&s, &k2, dt / 2.0));
        let k4 = rate(&axpy(&s, &k3, dt));
        for i in 0..N {
            for j in 0..N {
                s[i][j] += dt / 6.0 * (k1[i][j] + 2.0 * k2[i][j] + 2.0 * k3[i][j] + k4[i][j]);
            }
        }
    }
    s
}
