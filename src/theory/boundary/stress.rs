//! A stress field on the staggered grid and its discrete divergence, shared
//! by the second-order mean state's source ([`super::mean`]) and the
//! flow's self-advection ([`super::advection`]).

use super::grid::Grid;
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
        self.add_divergence(g, -1.0 / (n0 * g.h), &mut s);
        s
    }

    /// Adds to the velocity of `out` on each open face `c` times the
    /// difference of Σ across the face's control volume (c = −1/(n0 h)
    /// gives −∇·Σ/n0): the one discrete divergence of the Reynolds
    /// stress's source and of the flow's self-advection
    /// ([`super::advection`]).
    ///
    /// Row by row, each row's inner faces at once and its two end faces
    /// (whose neighbours wrap) apart; a closed face adds zero.
    pub fn add_divergence(&self, g: &Grid, c: f64, out: &mut Fields) {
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
