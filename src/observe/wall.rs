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
        let n = swept_normal(b as f64 * dtheta, (b + 1) as f64 * dtheta);
        f[0] -= s * radius * n[0];
        f[1] -= s * radius * n[1];
    }
    f
}

/// ∫ (cos θ, sin θ) dθ from `t0` to `t1` (radians): a bin's outward
/// normal summed over its arc, in the frame its angles are measured in.
fn swept_normal(t0: f64, t1: f64) -> [f64; 2] {
    [t1.sin() - t0.sin(), t0.cos() - t1.cos()]
}

/// The force on one intruder along the line to its nearest neighbour,
/// from the half of its wall that faces that neighbour and from the half
/// away from it (e0/d, positive pushing it away from the neighbour: the
/// near half's push is the gap's, the far half's the outside's).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WallHalves {
    /// Intruder (its place in the scene's list).
    pub intruder: usize,
    /// Direction of its nearest other intruder (degrees from +x,
    /// counter-clockwise, minimum image).
    pub toward: f64,
    /// Push of the bins whose middles face the neighbour (within 90° of
    /// `toward`).
    pub near: SeriesStats,
    /// Push of the other bins (negative: they press it toward the
    /// neighbour).
    pub far: SeriesStats,
    /// The two together: the force pushing it away, whose mean over the
    /// two intruders of a pair is F12.
    pub total: SeriesStats,
}

/// Direction (radians from +x) from intruder `k` to its nearest other
/// intruder in a periodic lx × ly box; `None` without another intruder.
pub fn toward_nearest(intruders: &[Intruder], k: usize, size: [f64; 2]) -> Option<f64> {
    use crate::physics::lattice::min_image_x;
    let me = &intruders[k];
    intruders
        .iter()
        .enumerate()
        .filter(|&(j, _)| j != k)
        .map(|(_, o)| {
            let dx = min_image_x(o.x - me.x, size[0]);
            let dy = min_image_x(o.y - me.y, size[1]);
            (dx * dx + dy * dy, dy.atan2(dx))
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, phi)| phi)
}

/// Each intruder's near- and far-half push (see [`WallHalves`]) from each
/// replica's windows (`series[r][w]`: all intruders' bins of window w), in
/// the stresses' units times d.
pub fn halves(series: &[Vec<&[f64]>], intruders: &[Intruder], size: [f64; 2]) -> Vec<WallHalves> {
    let width = series.iter().flatten().map(|w| w.len()).max().unwrap_or(0);
    if width == 0 || intruders.len() < 2 {
        return Vec::new();
    }
    let bins = width / intruders.len();
    let dtheta = std::f64::consts::TAU / bins as f64;
    (0..intruders.len())
        .map(|k| {
            let phi = toward_nearest(intruders, k, size).expect("two intruders or more");
            let a = contact_radius(&intruders[k]);
            // Per bin: the push away from the neighbour per unit stress,
            // a ∫ n̂·ê_φ dθ over the bin, and whether its middle faces it.
            let weight: Vec<(f64, bool)> = (0..bins)
                .map(|b| {
                    let (t0, t1) = (b as f64 * dtheta - phi, (b + 1) as f64 * dtheta - phi);
                    (a * swept_normal(t0, t1)[0], (0.5 * (t0 + t1)).cos() > 0.0)
                })
                .collect();
            let push = |w: &[f64], near: Option<bool>| -> f64 {
                w[k * bins..(k + 1) * bins]
                    .iter()
                    .zip(&weight)
                    .filter(|(_, (_, faces))| near.is_none_or(|n| n == *faces))
                    .map(|(s, (c, _))| s * c)
                    .sum()
            };
            let stats = |near: Option<bool>| {
                let per: Vec<Vec<f64>> = series
                    .iter()
                    .map(|r| r.iter().map(|w| push(w, near)).collect())
                    .collect();
                pooled_stats(&per)
            };
            WallHalves {
                intruder: k,
                toward: phi.to_degrees().rem_euclid(360.0),
                near: stats(Some(true)),
                far: stats(Some(false)),
                total: stats(None),
            }
        })
        .collect()
}
