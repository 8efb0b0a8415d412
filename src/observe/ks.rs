//! The two-sample Kolmogorov–Smirnov test: the largest distance between two
//! empirical distribution functions, and the probability of a distance at
//! least that large if both samples came from one continuous distribution
//! (the asymptotic Kolmogorov distribution with Stephens' small-sample
//! correction: Press et al., Numerical Recipes, 3rd ed., §14.3.3).

/// The KS statistic D and its p-value.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct KsTest {
    /// sup |F₁ − F₂|.
    pub statistic: f64,
    /// Probability of a larger D under the null hypothesis.
    pub p_value: f64,
    /// The effective sample size n₁n₂/(n₁ + n₂) the p-value used.
    pub effective_size: f64,
}

/// Q_KS(λ) = 2 Σ_{j≥1} (−1)^{j−1} exp(−2 j² λ²), the Kolmogorov tail.
pub fn kolmogorov_tail(lambda: f64) -> f64 {
    if lambda < 0.2 {
        return 1.0;
    }
    let mut sum = 0.0;
    for j in 1..=100 {
        let j = j as f64;
        let term = (-2.0 * j * j * lambda * lambda).exp();
        sum += if j as u64 % 2 == 1 { term } else { -term };
        if term < 1e-16 {
            break;
        }
    }
    (2.0 * sum).clamp(0.0, 1.0)
}

/// The KS test of samples `a` and `b`. Correlated samples carry less
/// information than their count: `a_eff`, `b_eff` are the effective numbers
/// of independent samples (for a time series, n·σ²/(n·stderr²)), used for the
/// p-value.
pub fn two_sample(a: &[f64], b: &[f64], a_eff: f64, b_eff: f64) -> KsTest {
    let mut x = a.to_vec();
    let mut y = b.to_vec();
    x.sort_by(f64::total_cmp);
    y.sort_by(f64::total_cmp);
    let (n1, n2) = (x.len() as f64, y.len() as f64);
    let (mut i, mut j, mut d) = (0usize, 0usize, 0.0f64);
    while i < x.len() && j < y.len() {
        let v = x[i].min(y[j]);
        while i < x.len() && x[i] <= v {
            i += 1;
        }
        while j < y.len() && y[j] <= v {
            j += 1;
        }
        d = d.max((i as f64 / n1 - j as f64 / n2).abs());
    }
    let ne = a_eff * b_eff / (a_eff + b_eff);
    let s = ne.sqrt();
    KsTest {
        statistic: d,
        p_value: kolmogorov_tail((s + 0.12 + 0.11 / s) * d),
        effective_size: ne,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Q_KS at tabulated points (Kolmogorov's distribution: Q(1.36) = 0.049,
    /// Q(1.63) = 0.0098, the familiar 5% and 1% critical values).
    #[test]
    fn kolmogorov_tail_at_the_critical_values() {
        assert!((kolmogorov_tail(1.358) - 0.05).abs() < 1e-3);
        assert!((kolmogorov_tail(1.628) - 0.01).abs() < 3e-4);
        assert_eq!(kolmogorov_tail(0.1), 1.0);
    }

    /// Identical samples have D = 0; disjoint ones D = 1 and a tiny p; two
    /// halves of one stratified uniform sample are close.
    #[test]
    fn ks_statistic_limits() {
        let a: Vec<f64> = (0..500).map(|k| k as f64).collect();
        let same = two_sample(&a, &a, 500.0, 500.0);
        assert_eq!(same.statistic, 0.0);
        assert_eq!(same.p_value, 1.0);
        let b: Vec<f64> = (1000..1500).map(|k| k as f64).collect();
        let apart = two_sample(&a, &b, 500.0, 500.0);
        assert_eq!(apart.statistic, 1.0);
        assert!(apart.p_value < 1e-30);
        let even: Vec<f64> = (0..500).map(|k| (2 * k) as f64).collect();
        let odd: Vec<f64> = (0..500).map(|k| (2 * k + 1) as f64).collect();
        let close = two_sample(&even, &odd, 500.0, 500.0);
        assert!(close.statistic <= 0.002 + 1e-12 && close.p_value > 0.99);
    }
}
