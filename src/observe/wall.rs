//! The intruders' wall stress profile (`observe.wall_profile = B`): the
//! normal momentum the grains take from each intruder's wall, binned by the
//! contact's angle θ (from +x, counter-clockwise, B equal bins), per unit
//! time and per unit length of the circle of closest approach (radius
//! a = (D + d)/2, where grain centres touch the wall):
//!
//!   σ(θ) = Σ Δp·n̂ / (τ a Δθ)   (e0/d²),
//!
//! so the intruder's force is F = −∮ σ(θ) n̂(θ) a dθ. A hard wall feels
//! only contacts, so σ is the whole normal stress on it. Far from other
//! walls, in an ideal gas at rest, σ = n T, the gas's pressure; what a
//! second intruder or an inelastic wall change is where along the wall
//! the force comes from. Tallied by the engine at each contact and read
//! per force window, so its errors come from block averaging like the
//! force's.

use serde::Serialize;

use super::blocks::{SeriesStats, pooled_stats};
use crate::scene::{Intruder, Units};

/// Radius of the circle of closest approach of grain centres (d).
pub fn contact_radius(intruder: &Intruder) -> f64 {
    0.5 * (intruder.diameter + 1.0)
}

/// One bin of one intruder's profile (reported units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WallBin {
    /// Intruder (its place in the scene's list).
    pub intruder: usize,
    /// Bin, from 0 at θ = 0.
    pub bin: usize,
    /// Lower edge of the bin (degrees from +x).
    pub theta_from: f64,
    /// Upper edge (degrees).
    pub theta_to: f64,
    /// Mean normal stress over the run's windows (e0/d²), with its
    /// block-averaged error.
    pub stress: SeriesStats,
}

/// The stress of each bin over one window of length `tau` (internal
/// units) from the window's normal impulses, in e0/d².
pub fn window_stress(impulse: &[f64], intruders: &[Intruder], tau: f64, units: Units) -> Vec<f64> {
    if impulse.is_empty() || intruders.is_empty() {
        return Vec::new();
    }
    let bins = impulse.len() / intruders.len();
    let dtheta = std::f64::consts::TAU / bins as f64;
    impulse
        .iter()
        .enumerate()
        .map(|(i, j)| j / (tau * contact_radius(&intruders[i / bins]) * dtheta) / units.energy)
        .collect()
}

/// The profile from each replica's windows (`series[r][w]`: window w of
/// replica r, its bins' stresses).
pub fn profile(series: &[Vec<&[f64]>], intruders: usize) -> Vec<WallBin> {
    let width = series.iter().flatten().map(|w| w.len()).max().unwrap_or(0);
    if width == 0 || intruders == 0 {
        return Vec::new();
    }
    let bins = width / intruders;
    let step = 360.0 / bins as f64;
    (0..width)
        .map(|i| {
            let per: Vec<Vec<f64>> = series
                .iter()
                .map(|r| r.iter().map(|w| w.get(i).copied().unwrap_or(0.0)).collect())
                .collect();
            let b = i % bins;
            WallBin {
                intruder: i / bins,
                bin: b,
                theta_from: b as f64 * step,
                theta_to: (b + 1) as f64 * step,
                stress: pooled_stats(&per),
            }
        })
        .collect()
}

/// The force on an intruder that its bins' stresses imply (one intruder's
/// bins, from θ = 0; units of stress times length), −Σ σ_b a ∫_bin n̂ dθ:
/// exact for a stress uniform within each bin, and within Σ σ_b a Δθ ·
/// Δθ/2 of the contacts' own force whatever the stress (no contact's n̂ is
/// further than Δθ/2 from its bin's middle).
pub fn implied_force(stress: &[f64], radius: f64) -> [f64; 2] {
    let dtheta = std::f64::consts::TAU / stress.len() as f64;
    let mut f = [0.0; 2];
    for (b, s) in stress.iter().enumerate() {
        let (t0, t1) = (b as f64 * dtheta, (b + 1) as f64 * dtheta);
        // ∫ (cos θ, sin θ) dθ over the bin.
        f[0] -= s * radius * (t1.sin() - t0.sin());
        f[1] -= s * radius * (t0.cos() - t1.cos());
    }
    f
}
