//! The normal stress P_xx through two planes (`observe.plane_stress = B`):
//! the midline x = L/2 and the box's edge x = 0, each in B equal bins of
//! height y. It is the x-momentum carried in +x across the plane per unit
//! time and length (the method of planes: Todd, Evans and Daivis, Phys.
//! Rev. E 52, 1627 (1995)), in two parts:
//!
//! - kinetic: m |v_x| of each grain crossing the plane;
//! - collisional: of each grain–grain contact whose line of centres
//!   crosses the plane, the x-impulse the grain on the −x side gives the
//!   one on the +x side.
//!
//! Why: with one intruder on each side of the midline (the paper's pair,
//! symmetric about the box's centre) momentum balance of the fluid between
//! the two planes makes the force on the right intruder the difference of
//! the momentum fluxes through them,
//!
//!   F12 = ∫ [P_xx(L/2, y) − P_xx(0, y)] dy,
//!
//! so the midline's profile shows where across the gap, and in which part
//! of the stress, the force is carried (docs/model.md, section 3). Each
//! window's bins are read like the force, so the errors come from block
//! averaging.

use serde::Serialize;

use super::blocks::{SeriesStats, pooled_stats};
use super::tally::PLANE_PARTS;
use super::wall::contact_radius;
use crate::scene::{Intruder, Units};

/// The planes, in the tally's order.
pub const PLANES: [&str; 2] = ["midline", "edge"];

/// One bin of one plane (reported units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PlaneBin {
    /// "midline" (x = L/2) or "edge" (x = 0).
    pub plane: &'static str,
    /// Bin, from 0 at y = 0.
    pub bin: usize,
    /// Lower edge of the bin (d).
    pub y_from: f64,
    /// Upper edge (d).
    pub y_to: f64,
    /// Kinetic part of P_xx (e0/d²), with its block-averaged error.
    pub kinetic: SeriesStats,
    /// Collisional part (e0/d²).
    pub collisional: SeriesStats,
    /// Both (e0/d²).
    pub total: SeriesStats,
}

/// F12 as the planes carry it, ∫ [P_xx(L/2) − P_xx(0)] dy, by part (e0/d).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PlaneForce {
    /// Of the kinetic stress.
    pub kinetic: SeriesStats,
    /// Of the collisional stress.
    pub collisional: SeriesStats,
    /// Of both: F12 within its error, in a steady state.
    pub total: SeriesStats,
}

/// The stress of each bin over one window of length `tau` (internal
/// units) from the window's plane momenta, in e0/d² (the tally's layout).
pub fn window_stress(momentum: &[f64], ly: f64, tau: f64, units: Units) -> Vec<f64> {
    if momentum.is_empty() {
        return Vec::new();
    }
    let dy = ly / (momentum.len() / PLANE_PARTS) as f64;
    momentum
        .iter()
        .map(|p| p / (tau * dy) / units.energy)
        .collect()
}

/// The two planes' profiles from each replica's windows (`series[r][w]`:
/// window w of replica r, its bins' stresses), for a box of height `ly`.
pub fn profile(series: &[Vec<&[f64]>], ly: f64) -> Vec<PlaneBin> {
    let bins = width(series) / PLANE_PARTS;
    if bins == 0 {
        return Vec::new();
    }
    let dy = ly / bins as f64;
    let stats = |f: &dyn Fn(&[f64]) -> f64| {
        let per: Vec<Vec<f64>> = series
            .iter()
            .map(|r| r.iter().map(|w| f(w)).collect())
            .collect();
        pooled_stats(&per)
    };
    let at = |w: &[f64], block: usize, b: usize| w.get(block * bins + b).copied().unwrap_or(0.0);
    (0..PLANES.len())
        .flat_map(|plane| (0..bins).map(move |b| (plane, b)))
        .map(|(plane, b)| PlaneBin {
            plane: PLANES[plane],
            bin: b,
            y_from: b as f64 * dy,
            y_to: (b + 1) as f64 * dy,
            kinetic: stats(&|w| at(w, 2 * plane, b)),
            collisional: stats(&|w| at(w, 2 * plane + 1, b)),
            total: stats(&|w| at(w, 2 * plane, b) + at(w, 2 * plane + 1, b)),
        })
        .collect()
}

/// F12 from the planes (see [`PlaneForce`]); `None` without plane bins.
pub fn force(series: &[Vec<&[f64]>], ly: f64) -> Option<PlaneForce> {
    let bins = width(series) / PLANE_PARTS;
    if bins == 0 {
        return None;
    }
    let dy = ly / bins as f64;
    // ∫ over the midline minus over the edge, of the part `part`.
    let part = |w: &[f64], part: usize| -> f64 {
        let sum = |block: usize| -> f64 {
            w.get(block * bins..(block + 1) * bins)
                .map_or(0.0, |s| s.iter().sum())
        };
        (sum(part) - sum(2 + part)) * dy
    };
    let stats = |f: &dyn Fn(&[f64]) -> f64| {
        let per: Vec<Vec<f64>> = series
            .iter()
            .map(|r| r.iter().map(|w| f(w)).collect())
            .collect();
        pooled_stats(&per)
    };
    Some(PlaneForce {
        kinetic: stats(&|w| part(w, 0)),
        collisional: stats(&|w| part(w, 1)),
        total: stats(&|w| part(w, 0) + part(w, 1)),
    })
}

/// Whether the planes' difference is F12: two intruders, one in each half
/// of the box, neither one's circle of closest approach reaching a plane
/// (so that no contact with it is counted as a plane's collisional
/// stress), in a box `lx` wide.
pub fn splits_pair(intruders: &[Intruder], lx: f64) -> bool {
    let half = |k: &Intruder| {
        let a = contact_radius(k);
        if k.x - a > 0.0 && k.x + a < 0.5 * lx {
            Some(0)
        } else if k.x - a > 0.5 * lx && k.x + a < lx {
            Some(1)
        } else {
            None
        }
    };
    matches!(intruders, [a, b] if matches!((half(a), half(b)), (Some(0), Some(1)) | (Some(1), Some(0))))
}

fn width(series: &[Vec<&[f64]>]) -> usize {
    series.iter().flatten().map(|w| w.len()).max().unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper's pair splits the box at its midline; a pair on one side,
    /// an intruder across a plane or a lone intruder does not.
    #[test]
    fn only_a_pair_split_by_the_midline_has_its_force_on_the_planes() {
        let at = |x: f64| Intruder {
            x,
            y: 30.0,
            diameter: 8.0,
        };
        assert!(splits_pair(&[at(24.0), at(36.0)], 60.0));
        assert!(splits_pair(&[at(40.0), at(10.0)], 60.0));
        assert!(!splits_pair(&[at(10.0), at(20.0)], 60.0));
        assert!(!splits_pair(&[at(27.0), at(40.0)], 60.0));
        assert!(!splits_pair(&[at(2.0), at(40.0)], 60.0));
        assert!(!splits_pair(&[at(24.0)], 60.0));
    }

    /// Two windows of 2 bins: the force is the midline's integral less the
    /// edge's, part by part, and the profile keeps each block's bin.
    #[test]
    fn plane_force_is_the_midline_integral_less_the_edges() {
        // [mid kinetic, mid collisional, edge kinetic, edge collisional] × 2 bins.
        let a = [1.0, 2.0, 0.5, 0.5, 1.0, 1.0, 0.25, 0.25];
        let b = [3.0, 2.0, 0.5, 0.5, 1.0, 1.0, 0.25, 0.25];
        let series = vec![vec![&a[..], &b[..]]];
        let f = force(&series, 4.0).unwrap();
        // dy = 2: kinetic (3 − 2)·2 and (5 − 2)·2, collisional (1 − 0.5)·2.
        assert_eq!((f.kinetic.mean, f.collisional.mean), (4.0, 1.0));
        assert_eq!(f.total.mean, 5.0);
        let p = profile(&series, 4.0);
        assert_eq!(p.len(), 4);
        assert_eq!(
            (p[0].plane, p[0].kinetic.mean, p[0].total.mean),
            ("midline", 2.0, 2.5)
        );
        assert_eq!(
            (p[3].plane, p[3].y_from, p[3].collisional.mean),
            ("edge", 2.0, 0.25)
        );
    }
}
