//! The grid's linear drift J = −M, written once for the forward equations
//! and for their transpose Jᵀ, which the adjoint solution
//! ([`super::adjoint`]) integrates.
//!
//! Every term of the equations of [`super::langevin`] is one of a few grid
//! operators: the divergence D (faces → cells), the gradient G = −Dᵀ, the
//! cell Laplacian Δ_N and the face Laplacian Δ_u (both symmetric), and
//! local couplings. The general form
//!
//!   ∂t δn = c_nd D u + (c_nn' Δ_N δn + c_nt' Δ_N δT) + c_nn δn + c_nt δT,
//!   ∂t δT = c_td D u + (c_tn' Δ_N δn + c_tt' Δ_N δT) + c_tn δn + c_tt δT,
//!   ∂t u  = −G(c_un δn + c_ut δT) + ν Δ_u u + ν_b G D u,
//!
//! is closed under transposition: Jᵀ swaps c_nd ↔ c_un, c_td ↔ c_ut,
//! c_nt' ↔ c_tn' and c_nt ↔ c_tn (because Dᵀ = −G and the Laplacians are
//! symmetric), so both directions share this code.

use super::cut;
use super::grid::{Boundary, Grid};
use super::langevin::{Coefficients, Wall};

/// The fields: δn and δT on cells, u_x and u_y on faces (zero on closed
/// faces and in solid cells, always).
#[derive(Debug, Clone, PartialEq)]
pub struct Fields {
    /// δn (d⁻²).
    pub n: Vec<f64>,
    /// δT (e0).
    pub t: Vec<f64>,
    /// u_x on left faces (d/t0).
    pub ux: Vec<f64>,
    /// u_y on bottom faces (d/t0).
    pub uy: Vec<f64>,
}

impl Fields {
    /// All zero on `cells` cells.
    pub fn zeros(cells: usize) -> Self {
        Fields {
            n: vec![0.0; cells],
            t: vec![0.0; cells],
            ux: vec![0.0; cells],
            uy: vec![0.0; cells],
        }
    }

    /// δn, δT, u_x, u_y.
    pub fn parts(&self) -> [&Vec<f64>; 4] {
        [&self.n, &self.t, &self.ux, &self.uy]
    }

    /// δn, δT, u_x, u_y, mutable.
    pub fn parts_mut(&mut self) -> [&mut Vec<f64>; 4] {
        [&mut self.n, &mut self.t, &mut self.ux, &mut self.uy]
    }

    /// The Euclidean inner product over every entry, closed faces and
    /// solid cells included (they hold zeros).
    pub fn dot(&self, other: &Fields) -> f64 {
        self.parts()
            .into_iter()
            .zip(other.parts())
            .map(|(x, y)| x.iter().zip(y).map(|(u, v)| u * v).sum::<f64>())
            .sum()
    }

    /// c times these fields.
    pub fn scaled(&self, c: f64) -> Fields {
        let mut out = self.clone();
        for v in out.parts_mut() {
            v.iter_mut().for_each(|x| *x *= c);
        }
        out
    }

    /// self += c x.
    pub fn axpy(&mut self, c: f64, x: &Fields) {
        for (yv, xv) in self.parts_mut().into_iter().zip(x.parts()) {
            yv.iter_mut().zip(xv).for_each(|(a, b)| *a += c * b);
        }
    }

    /// self = f(self, a, b) entry by entry.
    pub fn combine(&mut self, f: impl Fn(f64, f64, f64) -> f64, a: &Fields, b: &Fields) {
        for (pv, (av, bv)) in self
            .parts_mut()
            .into_iter()
            .zip(a.parts().into_iter().zip(b.parts()))
        {
            for i in 0..pv.len() {
                pv[i] = f(pv[i], av[i], bv[i]);
            }
        }
    }
}

/// The couplings of the general form above.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Operator {
    /// c_nd, c_td: D u into δn and δT.
    pub div: [f64; 2],
    /// c_nn', c_nt', c_tn', c_tt': Laplacians, row by row.
    pub lap: [[f64; 2]; 2],
    /// c_nn, c_nt, c_tn, c_tt: local terms, row by row.
    pub local: [[f64; 2]; 2],
    /// c_un, c_ut: the "pressure" whose gradient drives u.
    pub grad: [f64; 2],
    /// ν = η/n0 on Δ_u.
    pub shear: f64,
    /// ν_b = γ/n0 on G D.
    pub bulk: f64,
    /// Whether Δ_u holds the tangential velocity at walls (no-slip).
    pub no_slip: bool,
}

impl Operator {
    /// The forward drift of the linearised hydrodynamics.
    pub fn forward(c: &Coefficients) -> Self {
        Operator {
            div: [-c.n0, -c.w],
            lap: [[0.0, 0.0], [c.mu / c.n0, c.kappa / c.n0]],
            local: [[0.0, 0.0], [-c.a, -c.b]],
            grad: [c.p_n / c.n0, c.p_t / c.n0],
            shear: c.eta / c.n0,
            bulk: c.bulk / c.n0,
            no_slip: c.wall == Wall::NoSlip,
        }
    }

    /// Jᵀ of this operator.
    pub fn transposed(&self) -> Self {
        Operator {
            div: self.grad,
            grad: self.div,
            lap: [
                [self.lap[0][0], self.lap[1][0]],
                [self.lap[0][1], self.lap[1][1]],
            ],
            local: [
                [self.local[0][0], self.local[1][0]],
                [self.local[0][1], self.local[1][1]],
            ],
            ..*self
        }
    }
}

/// Work arrays of [`drift`].
#[derive(Debug, Clone, PartialEq)]
pub struct Scratch {
    div: Vec<f64>,
    pressure: Vec<f64>,
}

impl Scratch {
    /// For `cells` cells.
    pub fn new(cells: usize) -> Self {
        Scratch {
            div: vec![0.0; cells],
            pressure: vec![0.0; cells],
        }
    }

    /// D u of the fields the last [`drift`] took, on every cell (zero on
    /// solid ones).
    pub fn divergence(&self) -> &[f64] {
        &self.div
    }
}

/// `out` = J f on `grid`.
///
/// Two passes: every row's inner cells through the stencil of a cell with
/// fluid all round ([`plain_rows`], branch-free, which the compiler
/// vectorises), then the cells of [`Grid::irregular`] (next to a wall, or
/// at a row's end where the neighbours wrap) one by one through the
/// general stencil, overwriting the first pass there. For a cell with
/// fluid all round both compute the same sums in the same order, so the
/// result does not depend on which pass a cell took, bit for bit.
pub fn drift(grid: &Grid, op: &Operator, f: &Fields, out: &mut Fields, scratch: &mut Scratch) {
    let g = grid;
    let ih = 1.0 / g.h;
    let (div, pressure) = (&mut scratch.div, &mut scratch.pressure);
    // D u and the pressure, first as if in the bulk, then the cells that
    // wrap or touch a wall (every solid cell is one) exactly.
    let nx = g.nx;
    for [span, _, above] in g.rows() {
        let (ux, n, t) = (&f.ux[span.clone()], &f.n[span.clone()], &f.t[span.clone()]);
        let (uy, uy_up) = (&f.uy[span.clone()], &f.uy[above]);
        let (dv, p) = (&mut div[span.clone()], &mut pressure[span]);
        for i in 0..nx - 1 {
            dv[i] = (ux[i + 1] - ux[i] + uy_up[i] - uy[i]) * ih;
        }
        for i in 0..nx {
            p[i] = op.grad[0] * n[i] + op.grad[1] * t[i];
        }
    }
    let cut = g.boundary == Boundary::Cut;
    assert!(
        !(cut && op.no_slip),
        "a cut-cell grid holds traction-free (slip) walls only"
    );
    for &k in &g.irregular {
        if g.is_fluid(k) {
            let [_, right, _, up] = g.nbrs[k];
            div[k] = if cut {
                cut::divergence(g, f, k)
            } else {
                (f.ux[right] - f.ux[k] + f.uy[up] - f.uy[k]) * ih
            };
            pressure[k] = op.grad[0] * f.n[k] + op.grad[1] * f.t[k];
        } else {
            div[k] = 0.0;
            pressure[k] = 0.0;
        }
    }
    plain_rows(g, op, f, out, div, pressure);
    for &k in &g.irregular {
        if cut {
            cut::cell(g, op, f, out, div, pressure, k);
        } else {
            general_cell(g, op, f, out, div, pressure, k);
        }
    }
}

/// The drift at the inner cells (not the first or last) of every row, as
/// if every neighbour were fluid and every face open.
fn plain_rows<'a>(
    g: &Grid,
    op: &Operator,
    f: &'a Fields,
    out: &mut Fields,
    div: &'a [f64],
    pressure: &'a [f64],
) {
    let (ih, ih2) = (1.0 / g.h, 1.0 / (g.h * g.h));
    let [[lnn, lnt], [ltn, ltt]] = op.lap;
    let [[cnn, cnt], [ctn, ctt]] = op.local;
    let nx = g.nx;
    for [span, below, above] in g.rows() {
        let rows = |v: &'a [f64]| [&v[span.clone()], &v[below.clone()], &v[above.clone()]];
        let [n, n_dn, n_up] = rows(&f.n);
        let [t, t_dn, t_up] = rows(&f.t);
        let [ux, ux_dn, ux_up] = rows(&f.ux);
        let [uy, uy_dn, uy_up] = rows(&f.uy);
        let [dv, dv_dn, _] = rows(div);
        let [p, p_dn, _] = rows(pressure);
        let on = &mut out.n[span.clone()];
        let ot = &mut out.t[span.clone()];
        let oux = &mut out.ux[span.clone()];
        let ouy = &mut out.uy[span];
        for i in 1..nx - 1 {
            let (nk, tk) = (n[i], t[i]);
            let lap_n = 0.0 + (n[i - 1] - nk) + (n[i + 1] - nk) + (n_dn[i] - nk) + (n_up[i] - nk);
            let lap_t = 0.0 + (t[i - 1] - tk) + (t[i + 1] - tk) + (t_dn[i] - tk) + (t_up[i] - tk);
            on[i] = op.div[0] * dv[i] + (lnn * lap_n + lnt * lap_t) * ih2 + cnn * nk + cnt * tk;
            ot[i] = op.div[1] * dv[i] + (ltn * lap_n + ltt * lap_t) * ih2 + ctn * nk + ctt * tk;
            let (uxk, uyk) = (ux[i], uy[i]);
            let lap_x =
                0.0 + (ux[i - 1] - uxk) + (ux[i + 1] - uxk) + (ux_dn[i] - uxk) + (ux_up[i] - uxk);
            let lap_y =
                0.0 + (uy_dn[i] - uyk) + (uy_up[i] - uyk) + (uy[i - 1] - uyk) + (uy[i + 1] - uyk);
            oux[i] = -(p[i] - p[i - 1]) * ih
                + op.shear * lap_x * ih2
                + op.bulk * (dv[i] - dv[i - 1]) * ih;
            ouy[i] =
                -(p[i] - p_dn[i]) * ih + op.shear * lap_y * ih2 + op.bulk * (dv[i] - dv_dn[i]) * ih;
        }
    }
}

/// The drift at cell `k` and its two faces, any neighbours.
fn general_cell(
    g: &Grid,
    op: &Operator,
    f: &Fields,
    out: &mut Fields,
    div: &[f64],
    pressure: &[f64],
    k: usize,
) {
    let (ih, ih2) = (1.0 / g.h, 1.0 / (g.h * g.h));
    let [left, right, down, up] = g.nbrs[k];
    cell_scalars(g, op, f, out, div, k);
    // u_x on the left face of k: its normal neighbours are the faces to
    // the left and right, its tangential ones those below and above;
    // u_y on the bottom face likewise with the axes swapped.
    let rate = |open: &[bool], u: &[f64], normal: [usize; 2], tangential: [usize; 2]| {
        if !open[k] {
            return 0.0;
        }
        let pick = |m: usize| (open[m], u[m]);
        let lap = face_laplacian(u[k], normal.map(pick), tangential.map(pick), op.no_slip);
        // The face lies between cell k and this neighbour.
        let back = normal[0];
        -(pressure[k] - pressure[back]) * ih
            + op.shear * lap * ih2
            + op.bulk * (div[k] - div[back]) * ih
    };
    out.ux[k] = rate(&g.open_x, &f.ux, [left, right], [down, up]);
    out.uy[k] = rate(&g.open_y, &f.uy, [down, up], [left, right]);
}

/// The density and temperature rates at cell `k`, any neighbours, on
/// either wall: the Laplacians link k to each neighbour through the open
/// part of the face between them (on a staircase a = 1 exactly when the
/// neighbour is fluid too); a solid cell's rates are zero.
pub(super) fn cell_scalars(
    g: &Grid,
    op: &Operator,
    f: &Fields,
    out: &mut Fields,
    div: &[f64],
    k: usize,
) {
    if !g.is_fluid(k) {
        out.n[k] = 0.0;
        out.t[k] = 0.0;
        return;
    }
    let ih2 = 1.0 / (g.h * g.h);
    let [[lnn, lnt], [ltn, ltt]] = op.lap;
    let [[cnn, cnt], [ctn, ctt]] = op.local;
    let [left, right, down, up] = g.nbrs[k];
    let (ax, ay) = (&g.aperture_x, &g.aperture_y);
    let (mut lap_n, mut lap_t) = (0.0, 0.0);
    for (m, a) in [
        (left, ax[k]),
        (right, ax[right]),
        (down, ay[k]),
        (up, ay[up]),
    ] {
        if a > 0.0 {
            lap_n += a * (f.n[m] - f.n[k]);
            lap_t += a * (f.t[m] - f.t[k]);
        }
    }
    let (n, t) = (f.n[k], f.t[k]);
    out.n[k] = op.div[0] * div[k] + (lnn * lap_n + lnt * lap_t) * ih2 + cnn * n + cnt * t;
    out.t[k] = op.div[1] * div[k] + (ltn * lap_n + ltt * lap_t) * ih2 + ctn * n + ctt * t;
}

/// Δ_u u·h² at a face from its two normal neighbours (a closed one is the
/// wall itself, u = 0) and two tangential ones (closed: u = 0 with
/// no-slip, no link with slip).
#[inline]
pub fn face_laplacian(
    u: f64,
    normal: [(bool, f64); 2],
    tangential: [(bool, f64); 2],
    no_slip: bool,
) -> f64 {
    let mut lap = 0.0;
    for (open, v) in normal {
        lap += if open { v - u } else { -u };
    }
    for (open, v) in tangential {
        if open {
            lap += v - u;
        } else if no_slip {
            lap -= u;
        }
    }
    lap
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::theory::boundary::grid::{Boundary, Obstacle};
    use crate::theory::hydro::Hydrodynamics;
    use crate::theory::meanfield::HomogeneousState;

    fn pseudo_random(cells: usize, seed: u64, grid: &Grid) -> Fields {
        let mut x = seed;
        let mut next = || {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut f = Fields::zeros(cells);
        for k in 0..cells {
            if grid.is_fluid(k) {
                f.n[k] = next();
                f.t[k] = next();
            }
            if grid.open_x[k] {
                f.ux[k] = next();
            }
            if grid.open_y[k] {
                f.uy[k] = next();
            }
        }
        f
    }

    /// The drift's two passes (the bulk rows branch-free, then the
    /// irregular cells) give, bit for bit, what the general stencil gives
    /// at every cell, on a grid with two discs, one of them across the
    /// periodic seam, for both wall conditions and the transposed operator.
    #[test]
    fn bulk_rows_and_the_general_stencil_agree_bit_for_bit() {
        let discs = [(7.0, 9.0), (0.5, 3.0)].map(|(x, y)| Obstacle::Disc { x, y, radius: 2.5 });
        let g = Grid::new(16.0, 12.0, 1.0, &discs).unwrap();
        let hydro = Hydrodynamics::new(HomogeneousState::driven(0.366, 0.8, 1.0));
        for wall in [Wall::NoSlip, Wall::Slip] {
            let forward = Operator::forward(&Coefficients::of(&hydro, wall));
            for op in [forward, forward.transposed()] {
                // Values of many exponents, so that the order of a sum
                // shows in its rounding (the generator's are fixed-point).
                let mut f = pseudo_random(g.cells(), 3, &g);
                for v in f.parts_mut() {
                    v.iter_mut()
                        .for_each(|x| *x = (7.0 * *x).sin() / (1.1 + *x));
                }
                let mut s = Scratch::new(g.cells());
                let mut out = Fields::zeros(g.cells());
                drift(&g, &op, &f, &mut out, &mut s);
                let ih = 1.0 / g.h;
                let (mut div, mut pressure) = (vec![0.0; g.cells()], vec![0.0; g.cells()]);
                for k in (0..g.cells()).filter(|&k| g.is_fluid(k)) {
                    let [_, right, _, up] = g.nbrs[k];
                    div[k] = (f.ux[right] - f.ux[k] + f.uy[up] - f.uy[k]) * ih;
                    pressure[k] = op.grad[0] * f.n[k] + op.grad[1] * f.t[k];
                }
                let mut want = Fields::zeros(g.cells());
                for k in 0..g.cells() {
                    general_cell(&g, &op, &f, &mut want, &div, &pressure, k);
                }
                for (a, b) in out.parts().into_iter().zip(want.parts()) {
                    let bits = |v: &Vec<f64>| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    assert_eq!(bits(a), bits(b), "{wall:?}");
                }
                assert!(g.irregular.len() < g.cells() / 2);
            }
        }
    }

    /// On a cut-cell grid with two discs, one across the periodic seam, the
    /// drift's bulk rows and its cut stencil at the irregular cells give
    /// what the cut stencil gives at every cell, to rounding (10⁻¹² of the
    /// largest rate): the irregular cells reach as far as the cut weights
    /// do. In the bulk the cut stencil's symmetric stress is η Δ u.
    #[test]
    fn bulk_rows_and_the_cut_stencil_agree() {
        let discs = [(7.0, 9.0), (0.5, 3.0)].map(|(x, y)| Obstacle::Disc { x, y, radius: 2.3 });
        let g = Grid::with_boundary(16.0, 12.0, 1.0, &discs, Boundary::Cut).unwrap();
        assert!(g.aperture_x.iter().any(|&a| a > 0.0 && a < 1.0));
        let hydro = Hydrodynamics::new(HomogeneousState::driven(0.366, 0.8, 1.0));
        let forward = Operator::forward(&Coefficients::of(&hydro, Wall::Slip));
        for op in [forward, forward.transposed()] {
            let f = pseudo_random(g.cells(), 3, &g);
            let mut s = Scratch::new(g.cells());
            let mut out = Fields::zeros(g.cells());
            drift(&g, &op, &f, &mut out, &mut s);
            let (mut div, mut pressure) = (vec![0.0; g.cells()], vec![0.0; g.cells()]);
            for k in (0..g.cells()).filter(|&k| g.is_fluid(k)) {
                div[k] = cut::divergence(&g, &f, k);
                pressure[k] = op.grad[0] * f.n[k] + op.grad[1] * f.t[k];
            }
            let mut want = Fields::zeros(g.cells());
            for k in 0..g.cells() {
                cut::cell(&g, &op, &f, &mut want, &div, &pressure, k);
            }
            let scale = want
                .parts()
                .iter()
                .flat_map(|v| v.iter())
                .fold(0.0f64, |m, x| m.max(x.abs()));
            for (a, b) in out.parts().into_iter().zip(want.parts()) {
                for (x, y) in a.iter().zip(b) {
                    assert!((x - y).abs() < 1e-12 * scale, "{x} against {y}");
                }
            }
            assert!(g.irregular.len() < g.cells());
        }
    }

    /// ⟨y, J x⟩ = ⟨Jᵀ y, x⟩ for random x, y on a grid with a disc, both
    /// wall conditions of the staircase and the cut cells: the transposed
    /// operator is the adjoint of the forward one to rounding (10⁻¹²
    /// relative), walls included.
    #[test]
    fn transposed_drift_is_the_adjoint_of_the_forward_drift() {
        let disc = Obstacle::Disc {
            x: 6.0,
            y: 6.0,
            radius: 2.5,
        };
        let hydro = Hydrodynamics::new(HomogeneousState::driven(0.366, 0.8, 1.0));
        let cases = [
            (Boundary::Staircase, Wall::NoSlip),
            (Boundary::Staircase, Wall::Slip),
            (Boundary::Cut, Wall::FreeSlip),
        ];
        for (boundary, wall) in cases {
            let g = Grid::with_boundary(12.0, 12.0, 1.0, &[disc], boundary).unwrap();
            let op = Operator::forward(&Coefficients::of(&hydro, wall));
            let (x, y) = (
                pseudo_random(g.cells(), 1, &g),
                pseudo_random(g.cells(), 2, &g),
            );
            let mut s = Scratch::new(g.cells());
            let (mut jx, mut jty) = (Fields::zeros(g.cells()), Fields::zeros(g.cells()));
            drift(&g, &op, &x, &mut jx, &mut s);
            drift(&g, &op.transposed(), &y, &mut jty, &mut s);
            let (a, b) = (y.dot(&jx), jty.dot(&x));
            assert!(
                (a - b).abs() < 1e-12 * a.abs().max(1.0),
                "{boundary:?}, {wall:?}: {a} vs {b}"
            );
        }
    }
}
