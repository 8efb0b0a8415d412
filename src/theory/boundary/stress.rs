//! A stress field on the staggered grid and its discrete divergence, shared
//! by the second-order mean state's source ([`super::mean`]) and the
//! flow's self-advection ([`super::advection`]), on a staircase and on cut
//! cells.

use super::grid::{Boundary, Grid};
use super::operator::Fields;

/// A stress field on the grid (e0 d⁻²): xx and yy at cell centres, xy at
/// each cell's lower-left corner, where the u_x face of the cell below
/// meets its own and the u_y faces of the cells to its left meet.
#[derive(Debug, Clone, PartialEq)]
pub struct Stress {
    /// Σ_xx on cells.
    pub xx: Vec<f64>,
    /// Σ_yy on cells.
    pub yy: Vec<f64>,
    /// Σ_xy on corners.
    pub xy: Vec<f64>,
}

impl Stress {
    /// Zero on `cells` cells.
    pub fn zeros(cells: usize) -> Self {
        Stress {
            xx: vec![0.0; cells],
            yy: vec![0.0; cells],
            xy: vec![0.0; cells],
        }
    }

    /// Adds `weight` n0 u u of the face velocities `f` (closed faces hold
    /// zero): on a cell the mean of the squares of its two faces of each
    /// component, on a corner the product of the means of the two faces
    /// of each component meeting there. A corner on a wall touches a
    /// closed face of each component, so the Reynolds stress vanishes on
    /// the wall.
    pub fn add_reynolds(&mut self, g: &Grid, n0: f64, f: &Fields, weight: f64) {
        if g.boundary == Boundary::Cut {
            add_cut_reynolds(g, self, n0, f, weight);
            return;
        }
        let w = weight * n0;
        for k in 0..g.cells() {
            let [left, right, down, up] = g.nbrs[k];
            if g.is_fluid(k) {
                self.xx[k] += w * 0.5 * (f.ux[k] * f.ux[k] + f.ux[right] * f.ux[right]);
                self.yy[k] += w * 0.5 * (f.uy[k] * f.uy[k] + f.uy[up] * f.uy[up]);
            }
            self.xy[k] += w * 0.25 * (f.ux[k] + f.ux[down]) * (f.uy[k] + f.uy[left]);
        }
    }

    /// Σ of the products of the components of `self` and `other`, cell by
    /// cell and corner by corner.
    pub fn dot(&self, other: &Stress) -> f64 {
        [
            (&self.xx, &other.xx),
            (&self.yy, &other.yy),
            (&self.xy, &other.xy),
        ]
        .iter()
        .map(|(a, b)| a.iter().zip(b.iter()).map(|(a, b)| a * b).sum::<f64>())
        .sum()
    }

    /// Every component times `factor`.
    pub fn scale(&mut self, factor: f64) {
        for v in [&mut self.xx, &mut self.yy, &mut self.xy] {
            v.iter_mut().for_each(|x| *x *= factor);
        }
    }

    /// The momentum source −∇·Σ/n0 on the open faces (d t0⁻²).
    pub fn source(&self, g: &Grid, n0: f64) -> Fields {
        let mut s = Fields::zeros(g.cells());
        self.add_force(g, 1.0 / n0, &mut s);
        s
    }

    /// Adds `c` times the force −∇·Σ per unit volume to the velocity rates
    /// of `out` on the open faces (c = 1/n0: the momentum source).
    pub fn add_force(&self, g: &Grid, c: f64, out: &mut Fields) {
        match g.boundary {
            Boundary::Staircase => self.add_divergence(g, -c / g.h, out),
            Boundary::Cut => add_cut_force(g, self, c, out),
        }
    }

    /// Adds to the velocity of `out` on each open face of a staircase `c`
    /// times the
    /// difference of Σ across the face's control volume (c = −1/(n0 h)
    /// gives −∇·Σ/n0): the one discrete divergence of the Reynolds
    /// stress's source and of the flow's self-advection
    /// ([`super::advection`]).
    ///
    /// Row by row, each row's inner faces at once and its two end faces
    /// (whose neighbours wrap) apart; a closed face adds zero.
    fn add_divergence(&self, g: &Grid, c: f64, out: &mut Fields) {
        let nx = g.nx;
        for [span, below, above] in g.rows() {
            let (xx, yy, xy) = (
                &self.xx[span.clone()],
                &self.yy[span.clone()],
                &self.xy[span.clone()],
            );
            let (yy_dn, xy_up) = (&self.yy[below], &self.xy[above]);
            let (ox, oy) = (&g.open_x[span.clone()], &g.open_y[span.clone()]);
            let (ux, uy) = (&mut out.ux[span.clone()], &mut out.uy[span]);
            let face = |open: bool, v: f64| if open { c * v } else { 0.0 };
            for i in 1..nx - 1 {
                ux[i] += face(ox[i], xx[i] - xx[i - 1] + xy_up[i] - xy[i]);
                uy[i] += face(oy[i], yy[i] - yy_dn[i] + xy[i + 1] - xy[i]);
            }
            for (i, left, right) in [(0, nx - 1, 1), (nx - 1, nx - 2, 0)] {
                ux[i] += face(ox[i], xx[i] - xx[left] + xy_up[i] - xy[i]);
                uy[i] += face(oy[i], yy[i] - yy_dn[i] + xy[right] - xy[i]);
            }
        }
    }
}

/// Adds to the velocity rates of `out` `c` times the force per unit
/// mass of the stress `sigma` on each open face of a cut grid (c = 1/n0
/// gives the momentum source −∇·Σ/n0, as the staircase's divergence does
/// on a staircase).
///
/// Why this form: the stress's isotropic part σ = ½(Σ_xx + Σ_yy) acts as a
/// pressure, through the gradient G = −Dᵀ whose net is the pressure on the
/// open parts of the faces, so that an isotropic stress is balanced by the
/// mean state's pressure alone, exactly; its deviatoric part acts through
/// the virtual work Σ:∇u of the strains of the cut drift's dissipation ([`super::cut`]) with
/// their weights, so that, as for the viscous stress, the wall carries no
/// tangential traction and its normal one passes to the pressure. On a
/// face of aperture a the force h² F/√a goes on w = √a u, whose mass is
/// a h² n0.
fn add_cut_force(g: &Grid, sigma: &Stress, c: f64, out: &mut Fields) {
    let h = g.h;
    let iso = |k: usize| 0.5 * (sigma.xx[k] + sigma.yy[k]);
    let dev = |k: usize| 0.5 * (sigma.xx[k] - sigma.yy[k]) * g.normal_weight(k);
    let shear = |k: usize| sigma.xy[k] * g.shear_weight(k);
    let (ax, ay) = (&g.aperture_x, &g.aperture_y);
    for k in 0..g.cells() {
        let [left, right, down, up] = g.nbrs[k];
        if ax[k] > 0.0 {
            let force =
                -ax[k] * h * (iso(k) - iso(left)) + h * (dev(left) - dev(k) + shear(k) - shear(up));
            out.ux[k] += c * force / (ax[k].sqrt() * h * h);
        }
        if ay[k] > 0.0 {
            let force = -ay[k] * h * (iso(k) - iso(down))
                + h * (dev(k) - dev(down) + shear(k) - shear(right));
            out.uy[k] += c * force / (ay[k].sqrt() * h * h);
        }
    }
}

/// The aperture-weighted means of u_x over the two faces (`k`, `m`) of a
/// cut grid, in the face variables w = √a u: Σ a u / Σ a (zero when both
/// are closed).
fn mean_x(g: &Grid, f: &Fields, k: usize, m: usize) -> f64 {
    weighted_mean(g.aperture_x[k], f.ux[k], g.aperture_x[m], f.ux[m])
}

/// As [`mean_x`] for u_y.
fn mean_y(g: &Grid, f: &Fields, k: usize, m: usize) -> f64 {
    weighted_mean(g.aperture_y[k], f.uy[k], g.aperture_y[m], f.uy[m])
}

fn weighted_mean(a: f64, w: f64, b: f64, v: f64) -> f64 {
    let total = a + b;
    if total > 0.0 {
        (a.sqrt() * w + b.sqrt() * v) / total
    } else {
        0.0
    }
}

/// Adds `weight` n0 u u of the face fields `f` of a cut grid to `sigma`,
/// as [`Stress::add_reynolds`] on a staircase: on a cell the
/// aperture-weighted mean of the squares of its two faces of each
/// component, Σ a u²/Σ a = Σ w²/Σ a, on a corner the product of the
/// weighted means of the two faces of each component meeting there. A
/// nearly closed face, whose u = w/√a fluctuates most, counts by its
/// aperture.
fn add_cut_reynolds(g: &Grid, sigma: &mut Stress, n0: f64, f: &Fields, weight: f64) {
    let w = weight * n0;
    let (ax, ay) = (&g.aperture_x, &g.aperture_y);
    let square = |a: f64, u: f64, b: f64, v: f64| {
        if a + b > 0.0 {
            (u * u + v * v) / (a + b)
        } else {
            0.0
        }
    };
    for k in 0..g.cells() {
        let [left, right, down, up] = g.nbrs[k];
        sigma.xx[k] += w * square(ax[k], f.ux[k], ax[right], f.ux[right]);
        sigma.yy[k] += w * square(ay[k], f.uy[k], ay[up], f.uy[up]);
        sigma.xy[k] += w * mean_x(g, f, k, down) * mean_y(g, f, k, left);
    }
}

/// The momentum flux u u of the face fields `f` of a cut grid for the
/// flow's self-advection ([`super::advection`]): the squares of the
/// fraction-weighted mean velocities at the cells, their product at the
/// corners.
///
/// Why fraction-weighted, ½ Σ a u = ½ Σ √a w, and not the fluid mean
/// Σ a u / Σ a of [`add_cut_reynolds`]: on a nearly closed face the fluid
/// mean grows as w/√a, and the flux it feeds back into the flow grows
/// with it: the advection diverged in seconds where a disc nearly closes
/// a face (L = 30 d with the disc centres on cell centres, at h = 1 and
/// 0.5 d). The fraction-weighted mean is at most the faces' root mean
/// square w (√a ≤ 1), so the flux is bounded by the faces' kinetic
/// energy. The two means differ only on cut cells, whose area vanishes as
/// h → 0, and are the same in the bulk.
pub(super) fn cut_momentum_flux(g: &Grid, f: &Fields, flux: &mut Stress) {
    let (ax, ay) = (&g.aperture_x, &g.aperture_y);
    let mean = |a: f64, w: f64, b: f64, v: f64| 0.5 * (a.sqrt() * w + b.sqrt() * v);
    for k in 0..g.cells() {
        let [left, right, down, up] = g.nbrs[k];
        let (cx, cy) = (
            mean(ax[k], f.ux[k], ax[right], f.ux[right]),
            mean(ay[k], f.uy[k], ay[up], f.uy[up]),
        );
        flux.xx[k] = cx * cx;
        flux.yy[k] = cy * cy;
        flux.xy[k] =
            mean(ax[k], f.ux[k], ax[down], f.ux[down]) * mean(ay[k], f.uy[k], ay[left], f.uy[left]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::theory::boundary::grid::Obstacle;

    /// On a box without obstacles the cut-cell Reynolds stress and stress
    /// force are the staircase's, to round-off (10⁻¹²): the cut forms
    /// differ from the staircase's only through their weights.
    #[test]
    fn cut_cell_stress_is_the_staircase_s_without_obstacles() {
        let stair = Grid::new(12.0, 10.0, 1.0, &[]).unwrap();
        let cut = Grid::with_boundary(12.0, 10.0, 1.0, &[], Boundary::Cut).unwrap();
        let wave = |a: f64, b: f64| -> Vec<f64> {
            (0..stair.cells())
                .map(|c| {
                    let (x, y) = stair.centre(c);
                    (a * x + 0.3).sin() * (b * y + 0.7).cos()
                })
                .collect()
        };
        let mut f = Fields::zeros(stair.cells());
        f.ux = wave(0.7, 0.4);
        f.uy = wave(0.2, 0.9);
        let (mut s, mut c) = (Stress::zeros(stair.cells()), Stress::zeros(stair.cells()));
        s.add_reynolds(&stair, 0.4, &f, 1.5);
        c.add_reynolds(&cut, 0.4, &f, 1.5);
        let worst = |a: &[f64], b: &[f64]| {
            a.iter()
                .zip(b)
                .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        };
        assert!(
            worst(&s.xx, &c.xx)
                .max(worst(&s.yy, &c.yy))
                .max(worst(&s.xy, &c.xy))
                < 1e-12
        );
        let sigma = Stress {
            xx: wave(0.5, 0.3),
            yy: wave(0.1, 0.6),
            xy: wave(0.8, 0.2),
        };
        let (a, b) = (sigma.source(&stair, 0.4), sigma.source(&cut, 0.4));
        assert!(worst(&a.ux, &b.ux).max(worst(&a.uy, &b.uy)) < 1e-12);
        // With a disc they differ.
        let disc = [Obstacle::Disc {
            x: 6.2,
            y: 5.1,
            radius: 2.5,
        }];
        let stair = Grid::new(12.0, 10.0, 1.0, &disc).unwrap();
        let cut = Grid::with_boundary(12.0, 10.0, 1.0, &disc, Boundary::Cut).unwrap();
        let (a, b) = (sigma.source(&stair, 0.4), sigma.source(&cut, 0.4));
        assert!(worst(&a.ux, &b.ux) > 1e-3);
    }

    /// The advective flux of a cut grid is bounded by the kinetic energy
    /// of its faces (each component at most the largest w² = a u²), by
    /// Cauchy–Schwarz on its fraction-weighted means, however nearly a
    /// disc closes a face. The disc here leaves faces open by less than
    /// 1% (it nearly covers the face segments at 45° from its centre); the
    /// fluid mean Σ √a w / Σ a of the Reynolds stress would exceed the
    /// bound tenfold there (the check can fail).
    #[test]
    fn cut_advective_flux_is_bounded_by_the_face_kinetic_energy() {
        // A centre on a cell centre and a radius just short of the corner
        // distance √(2.5² + 0.5²) leaves slivers of faces open.
        let disc = [Obstacle::Disc {
            x: 10.5,
            y: 10.5,
            radius: 2.549,
        }];
        let g = Grid::with_boundary(20.0, 20.0, 1.0, &disc, Boundary::Cut).unwrap();
        let least = g
            .aperture_x
            .iter()
            .chain(&g.aperture_y)
            .filter(|&&a| a > 0.0)
            .fold(1.0f64, |m, &a| m.min(a));
        assert!(least < 1e-2, "least open aperture {least}");
        let mut f = Fields::zeros(g.cells());
        for k in 0..g.cells() {
            let open = |a: f64| if a > 0.0 { 1.0 } else { 0.0 };
            f.ux[k] = open(g.aperture_x[k]) * (1.7 * k as f64 + 0.3).sin();
            f.uy[k] = open(g.aperture_y[k]) * (2.3 * k as f64 + 0.9).cos();
        }
        let energy = f.ux.iter().chain(&f.uy).fold(0.0f64, |m, w| m.max(w * w));
        let mut flux = Stress::zeros(g.cells());
        cut_momentum_flux(&g, &f, &mut flux);
        let largest = flux
            .xx
            .iter()
            .chain(&flux.yy)
            .chain(&flux.xy)
            .fold(0.0f64, |m, s| m.max(s.abs()));
        assert!(largest <= energy, "flux {largest} above w² {energy}");
        let fluid_mean = (0..g.cells())
            .map(|k| {
                let [_, right, _, up] = g.nbrs[k];
                mean_x(&g, &f, k, right)
                    .powi(2)
                    .max(mean_y(&g, &f, k, up).powi(2))
            })
            .fold(0.0f64, f64::max);
        assert!(fluid_mean > 10.0 * energy, "fluid mean {fluid_mean}");
    }
}
