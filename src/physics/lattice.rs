//! The periodic box's lattices: the minimum image of a separation, and the
//! wavevectors of the box's Fourier modes. (The theory's sums over the
//! modes of a rectangle are `theory::ksum`.)

/// Minimum-image separation along a periodic axis of length `l`.
pub fn min_image_x(dx: f64, l: f64) -> f64 {
    dx - l * (dx / l).round()
}

/// The wavevectors (i, j), k = 2π(i/Lx, j/Ly), with |k| ≤ `kmax` (d⁻¹), one
/// of each ±k pair (j > 0, or j = 0 and i > 0), in order of |k| and then
/// of (j, i).
pub fn modes(lx: f64, ly: f64, kmax: f64) -> Vec<(i32, i32)> {
    let tau = std::f64::consts::TAU;
    let imax = (kmax * lx / tau * (1.0 + 1e-12)).floor() as i32;
    let jmax = (kmax * ly / tau * (1.0 + 1e-12)).floor() as i32;
    let limit = (kmax / tau).powi(2) * (1.0 + 1e-12);
    let mut out: Vec<(f64, i32, i32)> = Vec::new();
    for j in 0..=jmax {
        for i in -imax..=imax {
            if j == 0 && i <= 0 {
                continue;
            }
            let q = (i as f64 / lx).powi(2) + (j as f64 / ly).powi(2);
            if q <= limit {
                out.push((q, j, i));
            }
        }
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0).then((a.1, a.2).cmp(&(b.1, b.2))));
    out.into_iter().map(|(_, j, i)| (i, j)).collect()
}
