//! Error of the mean of a correlated series by block averaging (Flyvbjerg
//! and Petersen, J. Chem. Phys. 91, 461 (1989)): blocks are doubled until
//! they are longer than the correlation time, and the standard error is read
//! where it stops growing: at the first level whose successor is no larger
//! than it by more than the successor's own statistical error
//! (σ/√(2(n_b − 1)), Flyvbjerg and Petersen eq. 28). If it never stops
//! growing while [`PLATEAU_BLOCKS`] blocks remain, the largest value over
//! the levels down to [`MIN_BLOCKS`] blocks is used, and the error is then
//! itself uncertain: the series is shorter than a few correlation times. [`SeriesStats::plateau`]
//! says which case it was, and the outputs carry it.

/// Fewest blocks a level may have to be used.
pub const MIN_BLOCKS: usize = 8;
/// Fewest blocks a level must have to count as the plateau.
pub const PLATEAU_BLOCKS: usize = 4 * MIN_BLOCKS;

/// Mean, sample standard deviation, and block-averaged standard error of
/// the mean (with the block length, in samples, that gave it).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct SeriesStats {
    /// Number of samples.
    pub count: usize,
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (n − 1).
    pub std: f64,
    /// Standard error of the mean from block averaging.
    pub stderr: f64,
    /// Block length used for `stderr`.
    pub block: usize,
    /// Whether the block errors reached a plateau. When false, `stderr` is
    /// a lower bound of unknown quality (the series is too short for its
    /// correlation time, or has fewer than 2·[`PLATEAU_BLOCKS`] samples).
    pub plateau: bool,
}

fn mean_var(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let v = if x.len() > 1 {
        x.iter().map(|a| (a - m) * (a - m)).sum::<f64>() / (n - 1.0)
    } else {
        f64::NAN
    };
    (m, v)
}

/// Statistics of one series. With fewer than `MIN_BLOCKS` samples the
/// naive standard error is returned (and is then itself uncertain).
pub fn series_stats(x: &[f64]) -> SeriesStats {
    if x.is_empty() {
        return SeriesStats {
            mean: f64::NAN,
            std: f64::NAN,
            stderr: f64::NAN,
            ..Default::default()
        };
    }
    let (mean, var) = mean_var(x);
    // (standard error, its own error, blocks, block length) at each level.
    let mut levels = vec![((var / x.len() as f64).sqrt(), 0.0, x.len(), 1usize)];
    let mut level: Vec<f64> = x.to_vec();
    while level.len() / 2 >= MIN_BLOCKS {
        level = level.chunks_exact(2).map(|p| 0.5 * (p[0] + p[1])).collect();
        let (_, v) = mean_var(&level);
        let nb = level.len();
        let se = (v / nb as f64).sqrt();
        let block = levels.last().expect("a first level").3 * 2;
        levels.push((se, se / (2.0 * (nb as f64 - 1.0)).sqrt(), nb, block));
    }
    // The plateau: the first level with at least PLATEAU_BLOCKS blocks whose
    // successor is no larger by more than the successor's error. Fewer
    // blocks cannot tell a plateau from noise: a series far shorter than its
    // correlation time grows by √2 a level, which a level of 16 blocks
    // (error ±18%) can hide.
    // The value reported is the larger of the plateau level's and its
    // successor's: a series still approaching its asymptote slowly (the
    // temperature of a driven gas, whose block errors level off only at
    // blocks of ~16 t0) is underestimated less, at the cost of a little
    // noise where the plateau is flat.
    let found = levels
        .windows(2)
        .find(|w| w[0].2 >= PLATEAU_BLOCKS && w[1].0 <= w[0].0 + w[1].1)
        .map(|w| if w[1].0 > w[0].0 { w[1] } else { w[0] });
    let (best, plateau) = match found {
        Some(l) => (l, true),
        None => (
            *levels
                .iter()
                .max_by(|a, b| a.0.total_cmp(&b.0))
                .expect("a first level"),
            false,
        ),
    };
    SeriesStats {
        count: x.len(),
        mean,
        std: var.sqrt(),
        stderr: best.0,
        block: best.3,
        plateau,
    }
}

/// Pools independent series (replicas) of equal weight per sample: the mean
/// over all samples, with the standard error combined from each series'
/// block-averaged error, or, where some series reached no plateau and there
/// are at least 2·[`MIN_BLOCKS`] series, from the spread of their means.
pub fn pooled_stats(series: &[Vec<f64>]) -> SeriesStats {
    let all: Vec<f64> = series.iter().flatten().copied().collect();
    if series.len() <= 1 {
        return series_stats(&all);
    }
    let total = all.len() as f64;
    let mut s = series_stats(&all);
    let mut var_of_mean = 0.0;
    let mut plateau = true;
    for x in series.iter().filter(|x| !x.is_empty()) {
        let st = series_stats(x);
        let w = x.len() as f64 / total;
        var_of_mean += w * w * st.stderr * st.stderr;
        plateau &= st.plateau;
    }
    s.stderr = var_of_mean.sqrt();
    s.plateau = plateau;
    // Independent replicas give a second, model-free error: the spread of
    // their means. Where some replica's own series is too short for a
    // plateau, enough replicas still give a trustworthy error that way.
    let means: Vec<(f64, f64)> = series
        .iter()
        .filter(|x| !x.is_empty())
        .map(|x| (x.iter().sum::<f64>() / x.len() as f64, x.len() as f64))
        .collect();
    if !plateau && means.len() >= 2 * MIN_BLOCKS {
        let k = means.len() as f64;
        let var: f64 = means
            .iter()
            .map(|(m, n)| (n / total * k) * (m - s.mean).powi(2))
            .sum::<f64>()
            / (k - 1.0);
        s.stderr = (var / k).sqrt();
        s.plateau = true;
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Standard normals from xorshift64 and Box–Muller (self-contained); the
    /// seed is spread over all bits first, so nearby seeds give unrelated
    /// series.
    fn normals(n: usize, seed: u64) -> Vec<f64> {
        let mut s = (seed ^ 0x5DEE_CE66_D1CE_4E5B).wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        let mut next = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            ((s >> 11) as f64 + 1.0) / (1u64 << 53) as f64
        };
        (0..n)
            .map(|_| {
                let (u1, u2) = (next(), next());
                (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
            })
            .collect()
    }

    /// AR(1) with coefficient ρ has integrated correlation (1 + ρ)/(1 − ρ):
    /// the true standard error is √((1+ρ)/(1−ρ)) times the naive one.
    #[test]
    fn block_error_recovers_ar1_correlation_factor() {
        let rho: f64 = 0.8;
        let x = ar1(rho, 1 << 16, 12345);
        let st = series_stats(&x);
        let naive = st.std / (x.len() as f64).sqrt();
        let ratio = st.stderr / naive;
        let expected = ((1.0 + rho) / (1.0 - rho)).sqrt();
        // The plateau is read at a level with hundreds of blocks, where the
        // estimate scatters by a few percent; the plateau rule stops slightly
        // before the asymptote, so allow 15%.
        assert!(
            (ratio / expected - 1.0).abs() < 0.15,
            "ratio {ratio} vs {expected}"
        );
    }

    fn ar1(rho: f64, n: usize, seed: u64) -> Vec<f64> {
        let mut state = 0.0;
        normals(n, seed)
            .into_iter()
            .map(|g| {
                state = rho * state + (1.0 - rho * rho).sqrt() * g;
                state
            })
            .collect()
    }

    /// A slowly correlated AR(1) series, ρ = 0.99 (integrated correlation
    /// time 199 samples), 2²⁰ samples long: the plateau is reached at blocks
    /// of ~2⁹–2¹¹ samples with 500–2000 blocks, and the error is the
    /// analytical √((1+ρ)/(1−ρ)) = 14.1 times the naive one within 20% (the
    /// estimate at ~500 blocks scatters by ~5%, and the stop rule sits a
    /// little below the asymptote).
    #[test]
    fn block_error_recovers_slow_ar1_correlation_and_reports_a_plateau() {
        let rho: f64 = 0.99;
        let x = ar1(rho, 1 << 20, 4242);
        let st = series_stats(&x);
        let ratio = st.stderr / (st.std / (x.len() as f64).sqrt());
        let expected = ((1.0 + rho) / (1.0 - rho)).sqrt();
        assert!(st.plateau, "a plateau is reached: {st:?}");
        assert!(
            (ratio / expected - 1.0).abs() < 0.2,
            "ratio {ratio} vs {expected}"
        );
    }

    /// A series shorter than its correlation time (AR(1), ρ = 0.999, so
    /// ~2000 samples of correlation, only 512 samples): no plateau can be
    /// found, the reported error is far below the true one, and it is
    /// flagged. The true error of the mean of 512 samples of this series is
    /// about σ·(1 − ρ^512 …) ~ 0.8σ, the naive σ/√512 = 0.044σ.
    #[test]
    fn block_error_of_a_series_shorter_than_its_correlation_is_flagged() {
        let x = ar1(0.999, 512, 99);
        let st = series_stats(&x);
        assert!(!st.plateau, "no plateau in 512 samples: {st:?}");
        // And a series too short to block at all.
        let st = series_stats(&x[..10]);
        assert!(!st.plateau && st.block == 1);
    }

    /// Independent replicas pool to the error of their combined mean: 32
    /// white-noise series of 64 samples give the naive error of all 2048
    /// samples (within 15%), and enough replicas count as a plateau.
    #[test]
    fn pooled_error_of_replicas_is_the_error_of_the_combined_mean() {
        let series: Vec<Vec<f64>> = (0..32).map(|k| normals(64, 1000 + k)).collect();
        let st = pooled_stats(&series);
        let naive = st.std / (2048f64).sqrt();
        assert!(
            (st.stderr / naive - 1.0).abs() < 0.15,
            "{} vs {naive}",
            st.stderr
        );
        assert!(st.plateau);
    }

    /// Replicas far shorter than their correlation time (64 series of 10
    /// samples of AR(1) with ρ = 0.999, each started in the stationary
    /// state): no series has a plateau, so the error comes from the spread
    /// of the 64 means, whose true value is σ/√64 = 0.125 (each mean is
    /// nearly its series' first value); 25% for the scatter of a spread
    /// over 64 values.
    #[test]
    fn pooled_error_of_short_replicas_comes_from_their_spread() {
        let series: Vec<Vec<f64>> = (0..64)
            .map(|k| ar1_stationary(0.999, 10, 500 + k))
            .collect();
        let st = pooled_stats(&series);
        assert!(st.plateau);
        assert!((st.stderr / 0.125 - 1.0).abs() < 0.25, "{}", st.stderr);
    }

    fn ar1_stationary(rho: f64, n: usize, seed: u64) -> Vec<f64> {
        let g = normals(n, seed);
        let mut state = g[0];
        std::iter::once(state)
            .chain(g[1..].iter().map(|x| {
                state = rho * state + (1.0 - rho * rho).sqrt() * x;
                state
            }))
            .collect()
    }

    /// Uncorrelated data: the naive error σ/√n is kept (within 10%).
    #[test]
    fn block_error_of_white_noise_is_the_naive_error() {
        let x = normals(4096, 777);
        let st = series_stats(&x);
        let naive = st.std / 64.0;
        assert!(
            (st.stderr / naive - 1.0).abs() < 0.1,
            "{} vs {naive}",
            st.stderr
        );
    }
}
