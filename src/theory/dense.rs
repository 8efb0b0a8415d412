//! Small dense linear systems, solved directly: the Lyapunov equation's
//! Kronecker system ([`super::lyapunov`]) and the least-squares mixing of
//! the drift's inertial flow ([`super::boundary::inertia`]).

/// Solves A x = r by Gaussian elimination with partial pivoting after
/// scaling each row to unit maximum; `None` when a pivot falls below
/// 1e-14 of its row scale (singular or numerically singular A).
pub fn gauss(mut a: Vec<Vec<f64>>, mut r: Vec<f64>) -> Option<Vec<f64>> {
    let n = r.len();
    for (row, rhs) in a.iter_mut().zip(r.iter_mut()) {
        let scale = row.iter().fold(0.0f64, |s, v| s.max(v.abs()));
        if scale == 0.0 {
            return None;
        }
        row.iter_mut().for_each(|v| *v /= scale);
        *rhs /= scale;
    }
    for col in 0..n {
        let pivot = (col..n).max_by(|&p, &q| a[p][col].abs().total_cmp(&a[q][col].abs()))?;
        if a[pivot][col].abs() < 1e-14 {
            return None;
        }
        a.swap(col, pivot);
        r.swap(col, pivot);
        let (upper, lower) = a.split_at_mut(col + 1);
        let pivot_row = &upper[col];
        for (offset, row) in lower.iter_mut().enumerate() {
            let f = row[col] / pivot_row[col];
            if f != 0.0 {
                for (x, p) in row[col..].iter_mut().zip(&pivot_row[col..]) {
                    *x -= f * p;
                }
                r[col + 1 + offset] -= f * r[col];
            }
        }
    }
    let mut x = vec![0.0; n];
    for row in (0..n).rev() {
        let s: f64 = (row + 1..n).map(|k| a[row][k] * x[k]).sum();
        x[row] = (r[row] - s) / a[row][row];
    }
    Some(x)
}
