//! The intruders' Knudsen layers as a stress, and the force they exert
//! once added (docs/model.md, section 11, "The Knudsen layers' force"):
//! none, in the continuum.
//!
//! Why: the measured wall stress (`observe.wall_profile`) suggested that
//! inelastic intruder walls weaken the force through the kinetic
//! anisotropy of the fluid next to them: grains leave an inelastic wall
//! slower along its normal than along it, so within a few mean free paths
//! P_θθ > P_rr. That anisotropy is traceless, and the momentum balance of
//! [`super::mean`] says that the traceless part of a stress is exactly
//! what pushes the intruders. So each intruder's layer is laid on the grid
//! as the stress
//!
//!   π = ½ Π(s) (t̂t̂ − n̂n̂),    s = r − a,
//!
//! (n̂ the normal of its wall, t̂ the tangent, a = (D + d)/2, Π = P_θθ − P_rr
//! in e0 d⁻²), the two intruders' layers are added (near the sum that the
//! field maps measure at the gap's centre, docs/model.md), and the mean
//! state's answer to it gives the force through [`ForceForm`].
//!
//! Two profiles Π(s): the field maps' measured one, as rings
//! ([`Profile::Rings`]), and the contact law's ([`Profile::contact_law`]),
//! which needs no measurement. Whatever the profile, one disc's layer is
//! balanced by a radial pressure and, continued into the other disc, is
//! divergence-free there, so the added layers push neither intruder: on
//! the grid their force is a discretisation error that falls as h² (the
//! tests). The weakening that inelastic walls make has to come from what
//! the narrow gap does that two lone layers do not.

use super::Setup;
use super::grid::{Grid, Obstacle};
use super::langevin::{Coefficients, Wall};
use super::mean::ForceForm;
use super::stress::Stress;
use crate::error::{Error, Result};
use crate::theory::hydro::Hydrodynamics;

/// Π(s) = P_θθ − P_rr of one wall's layer (e0 d⁻²) against the distance s
/// (d) of a grain's centre from the circle of closest approach.
#[derive(Debug, Clone, PartialEq)]
pub enum Profile {
    /// Piecewise constant: `values[i]` on `edges[i] ≤ s < edges[i + 1]`,
    /// zero beyond the last edge.
    Rings {
        /// Ring edges (d), increasing from 0.
        edges: Vec<f64>,
        /// Π in each ring (e0 d⁻²).
        values: Vec<f64>,
    },
    /// Π(0) e^{−s/λ}.
    Exponential {
        /// Π at contact (e0 d⁻²).
        contact: f64,
        /// Decay length λ (d).
        length: f64,
    },
}

impl Profile {
    /// Π at distance `s` (d); s < 0 (inside the circle of closest approach,
    /// where a staircase wall corner may sit) reads the contact value.
    pub fn at(&self, s: f64) -> f64 {
        let s = s.max(0.0);
        match self {
            Profile::Rings { edges, values } => edges
                .windows(2)
                .zip(values)
                .find(|(e, _)| s >= e[0] && s < e[1])
                .map_or(0.0, |(_, v)| *v),
            Profile::Exponential { contact, length } => contact * (-s / length).exp(),
        }
    }

    /// The wall stress deficit ∫ Π/r dr (e0 d⁻²) that the layer's hoop
    /// stress gives a lone disc of contact radius `a` (d): radial momentum
    /// balance, ∂r P_rr = (P_θθ − P_rr)/r, in a fluid without mean flow.
    /// For rings exact, Σ Π_i ln(r_{i+1}/r_i); for the exponential by
    /// Simpson's rule to 30 decay lengths.
    pub fn hoop_deficit(&self, a: f64) -> f64 {
        match self {
            Profile::Rings { edges, values } => edges
                .windows(2)
                .zip(values)
                .map(|(e, v)| v * ((a + e[1]) / (a + e[0])).ln())
                .sum(),
            Profile::Exponential { length, .. } => {
                let (top, n) = (30.0 * length, 3000);
                let dx = top / n as f64;
                (0..=n)
                    .map(|i| {
                        let s = i as f64 * dx;
                        let w = if i == 0 || i == n {
                            1.0
                        } else if i % 2 == 1 {
                            4.0
                        } else {
                            2.0
                        };
                        w * self.at(s) / (a + s)
                    })
                    .sum::<f64>()
                    * dx
                    / 3.0
            }
        }
    }

    /// The contact law's layer: grains leave a wall of restitution α_w at
    /// α_w times their normal speed, so the outgoing density is the
    /// incoming one over α_w (no flux through the wall) and the kinetic
    /// stress at contact is P_rr = n_in T (1 + α_w), P_θθ = n_in T (1 +
    /// 1/α_w): Π(0) = (1/α_w − α_w)/(1 + α_w) P_rr with P_rr the contact
    /// kinetic stress `contact_stress` (e0 d⁻²). The outgoing grains carry
    /// that anisotropy until collisions isotropise it, over `length` (d).
    pub fn contact_law(restitution: f64, contact_stress: f64, length: f64) -> Result<Self> {
        if !(restitution > 0.0 && restitution <= 1.0) {
            return Err(Error::input(
                "intruder-restitution",
                format!("must be in (0, 1], got {restitution}"),
            ));
        }
        if !(length > 0.0 && length.is_finite()) {
            return Err(Error::input(
                "layer length",
                format!("must be positive, got {length} d"),
            ));
        }
        let a = restitution;
        Ok(Profile::Exponential {
            contact: (1.0 / a - a) / (1.0 + a) * contact_stress,
            length,
        })
    }
}

/// The two intruders' layers of `profile` as a stress on `g` (e0 d⁻²):
/// ½ Π (t̂t̂ − n̂n̂) of each, added, xx and yy at the centres of cells with
/// fluid in them, xy at every cell's lower-left corner (on a staircase the
/// corners of the wall's steps carry the slanted wall's traction along x).
pub fn layer_stress(g: &Grid, obstacles: &[Obstacle], profile: &Profile) -> Stress {
    let (lx, ly) = (g.nx as f64 * g.h, g.ny as f64 * g.h);
    let wrap = |d: f64, l: f64| d - l * (d / l).round();
    // (xx, xy) of the traceless layer stress at (px, py); yy = −xx.
    let at = |px: f64, py: f64| {
        obstacles.iter().fold((0.0, 0.0), |(xx, xy), o| {
            let Obstacle::Disc { x, y, radius } = *o else {
                return (xx, xy);
            };
            let (dx, dy) = (wrap(px - x, lx), wrap(py - y, ly));
            let r = (dx * dx + dy * dy).sqrt();
            if r == 0.0 {
                return (xx, xy);
            }
            let pi = profile.at(r - radius);
            let (nx, ny) = (dx / r, dy / r);
            (xx + 0.5 * pi * (ny * ny - nx * nx), xy - pi * nx * ny)
        })
    };
    let mut s = Stress::zeros(g.cells());
    for c in 0..g.cells() {
        let (x, y) = g.centre(c);
        if g.cell_fraction[c] > 0.0 {
            let (xx, _) = at(x, y);
            s.xx[c] = xx;
            s.yy[c] = -xx;
        }
        s.xy[c] = at(x - 0.5 * g.h, y - 0.5 * g.h).1;
    }
    s
}

/// F12·D/T0 that the two intruders' layers of `profile` exert once the
/// mean state balances momentum, on a grid of spacing `h` with `wall` as
/// the mean flow's condition on the intruders (discs only).
pub fn layer_force(
    hydro: &Hydrodynamics,
    setup: &Setup,
    h: f64,
    wall: Wall,
    profile: &Profile,
) -> Result<f64> {
    setup.check_wall(h, wall)?;
    if setup.shape != super::Shape::Discs {
        return Err(Error::input(
            "shape",
            "the Knudsen layers are laid round discs".to_string(),
        ));
    }
    let l = setup.box_size;
    let obstacles = setup.obstacles();
    let g = Grid::with_boundary(l, l, h, &obstacles, wall.boundary())?;
    let coef = Coefficients::of(hydro, wall);
    let form = ForceForm::new(&g, &coef, setup.diameter)?;
    Ok(form.force(&g, &layer_stress(&g, &obstacles, profile)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::theory::boundary::Shape;
    use crate::theory::meanfield::HomogeneousState;

    /// Two discs of 4 d, 8 d apart (a 3 d gap between the circles of
    /// closest approach), in a 20 d box.
    fn small() -> Setup {
        Setup {
            box_size: 20.0,
            diameter: 4.0,
            separation: 8.0,
            shape: Shape::Discs,
        }
    }

    fn hydro() -> Hydrodynamics {
        Hydrodynamics::new(HomogeneousState::driven(0.366, 0.8, 1.0))
    }

    /// The theorem of the module's docs (docs/model.md, "The Knudsen
    /// layers' force"): each disc's layer alone, ½Π(r)(t̂t̂ − n̂n̂) about
    /// its own centre, is a stress whose divergence the pressure balances
    /// (it is radial and depends on r only), and that balanced stress,
    /// extended into the other disc, is divergence-free there, so its flux
    /// through the other disc's surface is zero: two added lone-disc
    /// layers exert no force in the continuum. On the grid the force is a
    /// discretisation error. Laid only on the far side of the midline
    /// x = L/2 from its own disc (not a lone disc's layer any more, so not
    /// balanced by a pressure), the left disc's layer pushes with a force
    /// that converges as h falls (−0.0997 and −0.0997 with no slip,
    /// −0.054 and −0.056 with free slip at h = 0.5 and 0.25 d; asserted: it
    /// changes by less than 30%), so the check sees a force where there is
    /// one. Against it the two whole layers push, with no slip, 1.1·10⁻³
    /// at h = 0.5 d and −7·10⁻⁵ at 0.25 d (asserted: falling by more than
    /// 2.5, and below 1% of the cut layer's force at 0.25 d); on cut cells
    /// (free slip), whose wall cells hold a whole cell's mass (a
    /// first-order error in a layer this thin), −0.005 and +0.012
    /// (asserted: below a quarter of the cut layer's force). At L = 60 d,
    /// R = 12 d with the measured profile the no-slip force falls from
    /// −0.065 to −0.016, the free-slip one from −0.135 to −0.037 (docs).
    #[test]
    fn added_lone_disc_layers_exert_no_force() {
        let profile = Profile::contact_law(0.8, 1.0, 1.0).unwrap();
        let setup = small();
        for wall in [Wall::NoSlip, Wall::FreeSlip] {
            let [coarse, fine] =
                [0.5, 0.25].map(|h| layer_force(&hydro(), &setup, h, wall, &profile).unwrap());
            let [coarse_cut, fine_cut] = [0.5, 0.25].map(|h| {
                let l = setup.box_size;
                let obstacles = setup.obstacles();
                let g = Grid::with_boundary(l, l, h, &obstacles, wall.boundary()).unwrap();
                let coef = Coefficients::of(&hydro(), wall);
                let form = ForceForm::new(&g, &coef, setup.diameter).unwrap();
                // The left disc's layer where x > L/2 only.
                let stress = layer_stress(&g, &obstacles[..1], &profile);
                let keep = |x: f64| if x > 0.5 * l && x < l { 1.0 } else { 0.0 };
                let cut = Stress {
                    xx: (0..g.cells())
                        .map(|c| stress.xx[c] * keep(g.centre(c).0))
                        .collect(),
                    yy: (0..g.cells())
                        .map(|c| stress.yy[c] * keep(g.centre(c).0))
                        .collect(),
                    xy: (0..g.cells())
                        .map(|c| stress.xy[c] * keep(g.centre(c).0 - 0.5 * h))
                        .collect(),
                };
                form.force(&g, &cut)
            });
            assert!(
                (fine_cut - coarse_cut).abs() < 0.3 * coarse_cut.abs(),
                "{wall:?}: the cut layer pushes {coarse_cut} at h = 0.5 d, {fine_cut} at 0.25 d"
            );
            let converges = match wall {
                Wall::FreeSlip => true,
                _ => fine.abs() < coarse.abs() / 2.5,
            };
            let bound = match wall {
                Wall::FreeSlip => 0.25,
                _ => 0.01,
            };
            assert!(
                converges && fine.abs() < bound * fine_cut.abs(),
                "{wall:?}: the added layers push {coarse} at h = 0.5 d, {fine} at 0.25 d, against {fine_cut} of the cut layer"
            );
        }
    }

    /// The measured rings (docs/figures/kinetic-anisotropy-l60-r12.csv,
    /// outside sector, inelastic minus elastic walls, e0 d⁻²).
    fn measured() -> Profile {
        Profile::Rings {
            edges: vec![0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0],
            values: vec![0.14184, 0.03759, 0.03499, 0.0221, 0.01813, 0.01132],
        }
    }

    /// The long check behind the docs' numbers: at L = 60 d, D = 8 d the
    /// measured layer (above), added round both intruders, pushes with a
    /// force that falls with h as a discretisation error, by more than 3
    /// from h = 0.5 to 0.25 d at R = 12, 16 and 20 d for both walls
    /// (measured, R = 12 d: −0.065 → −0.016 no slip, −0.135 → −0.037 free
    /// slip), against the −0.37 ± 0.09 that inelastic walls take from the
    /// measured force. About 3 min on one core.
    #[test]
    #[ignore]
    fn measured_layers_exert_no_force_at_l60() {
        for wall in [Wall::NoSlip, Wall::FreeSlip] {
            for r in [12.0, 16.0, 20.0] {
                let setup = Setup {
                    box_size: 60.0,
                    diameter: 8.0,
                    separation: r,
                    shape: Shape::Discs,
                };
                let [coarse, fine] = [0.5, 0.25]
                    .map(|h| layer_force(&hydro(), &setup, h, wall, &measured()).unwrap());
                println!("{wall:?}, R = {r} d: {coarse:+.4} at h = 0.5 d, {fine:+.4} at 0.25 d");
                assert!(fine.abs() < coarse.abs() / 3.0, "{wall:?}, R = {r} d");
            }
        }
    }

    /// The hoop deficit of a thin layer, λ ≪ a: ∫ Π0 e^{−s/λ}/(a + s) ds =
    /// (Π0 λ/a)(1 − λ/a + 2λ²/a² − …), the asymptotic series of
    /// e^{a/λ} E1(a/λ); at a = 100 λ its first three terms hold to 6·10⁻⁶
    /// of it. A ring profile's deficit, Σ Π_i ln(r_{i+1}/r_i), tends to the
    /// same as the rings shrink (200 rings of λ/20 each: 0.1%).
    #[test]
    fn a_thin_layer_lowers_a_lone_disc_wall_stress_by_its_integral_over_the_radius() {
        let (a, lambda, contact) = (100.0, 1.0, 0.3);
        let layer = Profile::Exponential {
            contact,
            length: lambda,
        };
        let e = lambda / a;
        let series = contact * e * (1.0 - e + 2.0 * e * e);
        let hoop = layer.hoop_deficit(a);
        assert!(
            (hoop - series).abs() < 1e-5 * series,
            "{hoop} against {series}"
        );
        let edges: Vec<f64> = (0..=200).map(|i| i as f64 * lambda / 20.0).collect();
        let values = edges
            .windows(2)
            .map(|w| layer.at(0.5 * (w[0] + w[1])))
            .collect();
        let rings = Profile::Rings { edges, values }.hoop_deficit(a);
        assert!(
            (rings - series).abs() < 1e-3 * series,
            "{rings} against {series}"
        );
    }
}
