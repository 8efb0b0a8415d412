//! A fixed-bin histogram of a sample, normalised to a probability density.

use serde::Serialize;

/// One bin.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Bin {
    /// Lower edge.
    pub low: f64,
    /// Upper edge.
    pub high: f64,
    /// Samples in [low, high) (the last bin includes its upper edge).
    pub count: u64,
    /// count / (total · width).
    pub density: f64,
}

/// Histogram of `x` with `bins` equal bins spanning its range.
pub fn histogram(x: &[f64], bins: usize) -> Vec<Bin> {
    if x.is_empty() || bins == 0 {
        return Vec::new();
    }
    let lo = x.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let width = if hi > lo {
        (hi - lo) / bins as f64
    } else {
        1.0
    };
    let mut counts = vec![0u64; bins];
    for &v in x {
        let k = (((v - lo) / width) as usize).min(bins - 1);
        counts[k] += 1;
    }
    let total = x.len() as f64;
    counts
        .iter()
        .enumerate()
        .map(|(k, &c)| Bin {
            low: lo + k as f64 * width,
            high: lo + (k + 1) as f64 * width,
            count: c,
            density: c as f64 / (total * width),
        })
        .collect()
}

/// Bins for `n` samples: the square-root rule, between 5 and 50.
pub fn default_bins(n: usize) -> usize {
    ((n as f64).sqrt().round() as usize).clamp(5, 50)
}
