//! The shape of the velocity distribution in the centre-of-mass frame: the
//! excess kurtosis of one Cartesian component and the second Sonine
//! coefficient a₂ of the speed distribution, ⟨c⁴⟩ = 2⟨c²⟩²(1 + a₂) in 2D
//! (van Noije and Ernst, Granular Matter 1, 57 (1998), where the excess
//! kurtosis of a component is 3a₂). A Maxwellian gives 0 for both, so they
//! test the velocity statistics of an engine beyond the temperature.
//!
//! Both are estimated per configuration from its N velocities with their
//! mean removed, which biases them: for Maxwellian velocities the
//! estimators' means are exactly −3/N and −1/N ([`KURTOSIS_BIAS`],
//! [`A2_BIAS`]; checked by the tests below against samples of Gaussian
//! velocities). The run averages are reported with that bias removed.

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

/// N times the mean of [`excess_kurtosis`] over configurations of N
/// Maxwellian velocities (the 2N components with their mean removed): the
/// estimator's finite-N bias is this over N.
pub const KURTOSIS_BIAS: f64 = -3.0;

/// N times the mean of [`sonine_a2`] over configurations of N Maxwellian
/// velocities with their mean removed.
pub const A2_BIAS: f64 = -1.0;

/// a₂ = N Σ|c|⁴ / (2 (Σ|c|²)²) − 1 of `v`, c = v − ⟨v⟩ (2D).
pub fn sonine_a2(v: &[Vec2]) -> f64 {
    let n = v.len() as f64;
    if v.is_empty() {
        return f64::NAN;
    }
    let (mx, my) = v.iter().fold((0.0, 0.0), |(a, b), w| (a + w.x, b + w.y));
    let (mx, my) = (mx / n, my / n);
    let (mut m2, mut m4) = (0.0, 0.0);
    for w in v {
        let c2 = (w.x - mx).powi(2) + (w.y - my).powi(2);
        m2 += c2;
        m4 += c2 * c2;
    }
    n * m4 / (2.0 * m2 * m2) - 1.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::rng::{Stream, Streams, box_muller, unit_open0};

    /// Maxwellian velocities: `frames` configurations of `n` grains.
    fn maxwellian(n: usize, frames: usize) -> Vec<Vec<Vec2>> {
        let s = Streams::new(2026);
        (0..frames)
            .map(|f| {
                (0..n)
                    .map(|i| {
                        let w = s.draw(Stream::Kick, i as u32, f as u64);
                        let (x, y) = box_muller(unit_open0(w[0]), unit_open0(w[1]));
                        Vec2::new(x + 0.3, y - 1.0)
                    })
                    .collect()
            })
            .collect()
    }

    /// The finite-N bias of both estimators, exact for Maxwellian velocities
    /// with their mean removed: at N = 10 over 40 000 configurations, the
    /// mean estimate is −3/N and −1/N within 4 standard errors, and the
    /// bias of the estimators without the mean removed (−6/(2N + 2) and
    /// −1/(N + 1), the Dirichlet moments of χ² samples) is excluded, so the
    /// test sees the difference the mean makes.
    #[test]
    fn per_configuration_estimators_are_biased_by_minus_3_and_minus_1_over_n() {
        let n = 10;
        let frames = maxwellian(n, 40_000);
        let stats = |f: &dyn Fn(&[Vec2]) -> f64| {
            let x: Vec<f64> = frames.iter().map(|v| f(v)).collect();
            let m = x.iter().sum::<f64>() / x.len() as f64;
            let var = x.iter().map(|y| (y - m).powi(2)).sum::<f64>() / (x.len() - 1) as f64;
            (m, (var / x.len() as f64).sqrt())
        };
        let (k, ks) = stats(&excess_kurtosis);
        let (a, as_) = stats(&sonine_a2);
        let nf = n as f64;
        assert!((k - KURTOSIS_BIAS / nf).abs() < 4.0 * ks, "{k} ± {ks}");
        assert!((a - A2_BIAS / nf).abs() < 4.0 * as_, "{a} ± {as_}");
        assert!((a + 1.0 / (nf + 1.0)).abs() > 4.0 * as_, "{a} ± {as_}");
        assert!((k + 6.0 / (2.0 * nf + 2.0)).abs() > 4.0 * ks, "{k} ± {ks}");
    }

    /// a₂ of speeds that are all equal is −1/2 (⟨c⁴⟩ = ⟨c²⟩²), whatever the
    /// directions.
    #[test]
    fn a2_of_a_ring_of_equal_speeds_is_minus_one_half() {
        let v: Vec<Vec2> = (0..360)
            .map(|k| {
                let t = (k as f64).to_radians();
                Vec2::new(2.0 * t.cos(), 2.0 * t.sin())
            })
            .collect();
        assert!((sonine_a2(&v) + 0.5).abs() < 1e-12);
    }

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
