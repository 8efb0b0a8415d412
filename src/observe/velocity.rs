//! The shape of the velocity distribution: the excess kurtosis of one
//! Cartesian component in the centre-of-mass frame. A Maxwellian gives 0;
//! a driven inelastic gas a small positive value (3a₂ in 2D, a₂ the
//! second Sonine coefficient of the speed distribution: van Noije and
//! Ernst, Granular Matter 1, 57 (1998)), so it tests the velocity statistics
//! of an engine beyond the temperature.

use crate::physics::Vec2;

/// ⟨c⁴⟩/⟨c²⟩² − 3 over both components of `v` (each an independent sample
/// of the one-component distribution by isotropy), c = v − ⟨v⟩.
pub fn excess_kurtosis(v: &[Vec2]) -> f64 {
    let n = v.len() as f64;
    if v.is_empty() {
        return f64::NAN;
    }
    let (mx, my) = v.iter().fold((0.0, 0.0), |(a, b), w| (a + w.x, b + w.y));
    let (mx, my) = (mx / n, my / n);
    let (mut m2, mut m4) = (0.0, 0.0);
    for w in v {
        for c in [w.x - mx, w.y - my] {
            let c2 = c * c;
            m2 += c2;
            m4 += c2 * c2;
        }
    }
    let (m2, m4) = (m2 / (2.0 * n), m4 / (2.0 * n));
    m4 / (m2 * m2) - 3.0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Analytical values: a uniform component on [−1, 1] has kurtosis 9/5
    /// (excess −1.2); two-point ±1 components have kurtosis 1 (excess −2).
    #[test]
    fn excess_kurtosis_of_known_distributions() {
        let m = 20_000;
        let uniform: Vec<Vec2> = (0..m)
            .map(|k| {
                let x = -1.0 + (2 * k + 1) as f64 / m as f64;
                Vec2::new(x, -x)
            })
            .collect();
        assert!((excess_kurtosis(&uniform) + 1.2).abs() < 1e-6);
        let two: Vec<Vec2> = (0..m)
            .map(|k| {
                let s = if k % 2 == 0 { 1.0 } else { -1.0 };
                Vec2::new(s + 5.0, 3.0 - s)
            })
            .collect();
        assert!((excess_kurtosis(&two) + 2.0).abs() < 1e-12);
    }
}
