//! Error of the mean of a correlated series by block averaging (Flyvbjerg
//! and Petersen, J. Chem. Phys. 91, 461 (1989)): blocks are doubled until
//! they are longer than the correlation time, and the standard error is read
//! where it stops growing: at the first level whose successor is no larger
//! than it by more than the successor's own statistical error
//! (σ/√(2(n_b − 1)), Flyvbjerg and Petersen eq. 28). If it never stops
//! growing before fewer than [`MIN_BLOCKS`] blocks remain, the last level's
//! (largest) value is used, and the error is then itself uncertain.

/// Fewest blocks a level may have to be used.
pub const MIN_BLOCKS: usize = 8;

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
    let mut best = ((var / x.len() as f64).sqrt(), 1usize);
    let mut level: Vec<f64> = x.to_vec();
    let mut block = 1;
    while level.len() / 2 >= MIN_BLOCKS {
        level = level.chunks_exact(2).map(|p| 0.5 * (p[0] + p[1])).collect();
        block *= 2;
        let (_, v) = mean_var(&level);
        let nb = level.len() as f64;
        let se = (v / nb).sqrt();
        let se_err = se / (2.0 * (nb - 1.0)).sqrt();
        if se <= best.0 + se_err {
            break;
        }
        best = (se, block);
    }
    SeriesStats {
        count: x.len(),
        mean,
        std: var.sqrt(),
        stderr: best.0,
        block: best.1,
    }
}

/// Pools independent series (replicas) of equal weight per sample: the mean
/// over all samples, with the standard error combined from each series'
/// block-averaged error.
pub fn pooled_stats(series: &[Vec<f64>]) -> SeriesStats {
    let all: Vec<f64> = series.iter().flatten().copied().collect();
    if series.len() <= 1 {
        return series_stats(&all);
    }
    let total = all.len() as f64;
    let mut s = series_stats(&all);
    let var_of_mean: f64 = series
        .iter()
        .filter(|x| !x.is_empty())
        .map(|x| {
            let st = series_stats(x);
            let w = x.len() as f64 / total;
            w * w * st.stderr * st.stderr
        })
        .sum();
    s.stderr = var_of_mean.sqrt();
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Standard normals from xorshift64 and Box–Muller (self-contained).
    fn normals(n: usize, mut s: u64) -> Vec<f64> {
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
        let mut state = 0.0;
        let x: Vec<f64> = normals(1 << 16, 12345)
            .into_iter()
            .map(|g| {
                state = rho * state + (1.0 - rho * rho).sqrt() * g;
                state
            })
            .collect();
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
