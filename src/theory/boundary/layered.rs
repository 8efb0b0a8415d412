//! The fluctuations' drift and bath noise on the cold layers: the
//! linearised hydrodynamics about a nonuniform mean state (n̄, T̄), each
//! coefficient at its cell's or face's own value ([`super::background`]),
//! written as the homogeneous drift J0 of [`super::operator`] plus what
//! the layers change (docs/model.md, section 11, "Fluctuations on the
//! cold layers").
//!
//! The equations, with f the face mean of two cells' values:
//!
//!   ∂t δn = −D(n̄_f u),
//!   ∂t u  = [−G(p̄_n δn + p̄_T δT) + (η̄_f/η0) V_η + (γ̄_f/γ0) V_γ]/n̄_f,
//!   ∂t δT = −w̄ D u − u·∇T̄ + (κ̄/n̄) Δ δT + (μ̄/n̄) Δ δn − ā δn − b̄ δT,
//!
//! with V_η and V_γ the bulk fluid's shear and bulk viscous forces, and
//! the bath's kicks Γ/n̄_f per velocity component of each face (2ΓT̄/n̄ on
//! δT). For a uniform shift of the mean state these are exactly the
//! homogeneous equations of the shifted state. What they leave out is of
//! first order in the gradients of the layer, 4 d thick: the viscosity's
//! and conductivity's gradients against the fluctuations' strains
//! (∇η̄·∇u, ∇κ̄·∇δT), the heat flux's own fluctuation (δκ ∇T̄ and the
//! δn/n̄² ∇·q̄ of the mean flux), and the internal noise, whose local
//! equilibrium the transport coefficients already hold: the internal
//! part of the momentum balance keeps the bulk's coefficients.
//!
//! Why as a correction added to J0 and not a drift of its own: without
//! layers nothing here runs, so every homogeneous result stays bit for
//! bit what it was, and the vectorised bulk stencil serves both.

use super::background::Background;
use super::grid::Grid;
use super::langevin::{Coefficients, Wall};
use super::operator::{Fields, Operator, Scratch, cell_scalars, drift};
use super::stress::Stress;
use super::thermal::{Sink, cold_layers};
use crate::error::{Error, Result};
use crate::theory::hydro::Hydrodynamics;

/// A cell quantity's value on the faces: the mean of the two cells either
/// side where both are fluid, the fluid one's where one is (a cut face
/// may open onto a cell whose centre is solid), `bulk` where neither is.
fn on_faces(g: &Grid, cell: &[f64], bulk: f64) -> [Vec<f64>; 2] {
    let value = |a: usize, b: usize| match (g.is_fluid(a), g.is_fluid(b)) {
        (true, true) => 0.5 * (cell[a] + cell[b]),
        (true, false) => cell[a],
        (false, true) => cell[b],
        (false, false) => bulk,
    };
    let x = (0..g.cells()).map(|k| value(g.nbrs[k][0], k)).collect();
    let y = (0..g.cells()).map(|k| value(g.nbrs[k][2], k)).collect();
    [x, y]
}

/// What the layers change in the drift, noise and Reynolds stress of one
/// grid (module docs).
#[derive(Debug, Clone)]
pub struct LayeredDrift {
    /// The bulk's coefficients, which J0 holds.
    bulk: Coefficients,
    /// n̄_f − n0 on x and y faces.
    dn_face: [Vec<f64>; 2],
    /// n0/n̄_f on x and y faces.
    inertia: [Vec<f64>; 2],
    /// η̄_f/η0 − 1 on x and y faces.
    shear: [Vec<f64>; 2],
    /// γ̄_f/γ0 − 1 on x and y faces.
    bulk_viscosity: [Vec<f64>; 2],
    /// √(n0/n̄_f), the bath kicks' scale on x and y faces.
    kick: [Vec<f64>; 2],
    /// √(T̄ n0/(T0 n̄)), the bath energy noise's scale on cells.
    heat_kick: Vec<f64>,
    /// Per cell: p̄_n − p_n, p̄_T − p_T, w̄ − w, ā − a, b̄ − b,
    /// κ̄/n̄ − κ/n0, μ̄/n̄ − μ/n0.
    cells: Vec<[f64; 7]>,
    /// ∇T̄ on cells (e0/d), by central differences between fluid cells
    /// (one-sided next to a wall).
    grad_t: Vec<[f64; 2]>,
    /// n̄/n0 on cells and on corners (the mean of the fluid cells around).
    density: [Vec<f64>; 2],
    /// The bulk's shear force alone, J0 with every other coupling zero.
    shear_op: Operator,
    /// The cell Laplacians Δ_N δn and Δ_N δT (the drift's rows with the
    /// identity on the Laplacians and nothing else).
    laplacian_op: Operator,
    work: Scratch,
    viscous: Fields,
    laplacians: Fields,
    pressure: Vec<f64>,
    zeros: Vec<f64>,
}

impl LayeredDrift {
    /// The correction on `grid` for the local coefficients `background`
    /// of the mean fields `mean` (δn̄, δT̄ about the bulk on cells).
    pub fn new(grid: &Grid, background: &Background, mean: &Fields) -> Self {
        let c = background.bulk;
        let g = grid;
        let cells = g.cells();
        let local = &background.cells;
        let of = |f: &dyn Fn(&Coefficients) -> f64| -> Vec<f64> {
            (0..cells).map(|k| f(&local[k])).collect()
        };
        let density = of(&|x| x.n0);
        let faces_of = |v: &[f64], bulk: f64| on_faces(g, v, bulk);
        let n_face = faces_of(&density, c.n0);
        let eta_face = faces_of(&of(&|x| x.eta), c.eta);
        let gamma_face = faces_of(&of(&|x| x.bulk), c.bulk);
        let map2 = |a: &[Vec<f64>; 2], f: &dyn Fn(usize, usize) -> f64| -> [Vec<f64>; 2] {
            [0, 1].map(|d| (0..a[d].len()).map(|k| f(d, k)).collect())
        };
        let dn_face = map2(&n_face, &|d, k| n_face[d][k] - c.n0);
        let inertia = map2(&n_face, &|d, k| c.n0 / n_face[d][k]);
        let kick = map2(&n_face, &|d, k| (c.n0 / n_face[d][k]).sqrt());
        let shear = map2(&eta_face, &|d, k| eta_face[d][k] / c.eta - 1.0);
        let bulk_viscosity = map2(&gamma_face, &|d, k| {
            if c.bulk > 0.0 {
                gamma_face[d][k] / c.bulk - 1.0
            } else {
                0.0
            }
        });
        let heat_kick = (0..cells)
            .map(|k| {
                let x = &local[k];
                (x.t0 * c.n0 / (c.t0 * x.n0)).sqrt()
            })
            .collect();
        let cell_terms = (0..cells)
            .map(|k| {
                let x = &local[k];
                [
                    x.p_n - c.p_n,
                    x.p_t - c.p_t,
                    x.w - c.w,
                    x.a - c.a,
                    x.b - c.b,
                    x.kappa / x.n0 - c.kappa / c.n0,
                    x.mu / x.n0 - c.mu / c.n0,
                ]
            })
            .collect();
        let grad_t = (0..cells)
            .map(|k| {
                let [left, right, down, up] = g.nbrs[k];
                let slope = |back: usize, front: usize| {
                    let (b, f) = (g.is_fluid(back), g.is_fluid(front));
                    match (b, f) {
                        (true, true) => (mean.t[front] - mean.t[back]) / (2.0 * g.h),
                        (true, false) => (mean.t[k] - mean.t[back]) / g.h,
                        (false, true) => (mean.t[front] - mean.t[k]) / g.h,
                        (false, false) => 0.0,
                    }
                };
                if g.is_fluid(k) {
                    [slope(left, right), slope(down, up)]
                } else {
                    [0.0, 0.0]
                }
            })
            .collect();
        let ratio: Vec<f64> = density.iter().map(|n| n / c.n0).collect();
        let corners = (0..cells)
            .map(|k| {
                // The corner at k's lower left: cells k, left, down and
                // down-left.
                let [left, _, down, _] = g.nbrs[k];
                let diagonal = g.nbrs[down][0];
                let around = [k, left, down, diagonal];
                let fluid: Vec<f64> = around
                    .iter()
                    .filter(|&&m| g.is_fluid(m))
                    .map(|&m| ratio[m])
                    .collect();
                if fluid.is_empty() {
                    1.0
                } else {
                    fluid.iter().sum::<f64>() / fluid.len() as f64
                }
            })
            .collect();
        let mut shear_op = Operator::forward(&c);
        shear_op.div = [0.0; 2];
        shear_op.lap = [[0.0; 2]; 2];
        shear_op.local = [[0.0; 2]; 2];
        shear_op.grad = [0.0; 2];
        shear_op.bulk = 0.0;
        let laplacian_op = Operator {
            div: [0.0; 2],
            lap: [[1.0, 0.0], [0.0, 1.0]],
            local: [[0.0; 2]; 2],
            grad: [0.0; 2],
            shear: 0.0,
            bulk: 0.0,
            no_slip: shear_op.no_slip,
        };
        LayeredDrift {
            bulk: c,
            dn_face,
            inertia,
            shear,
            bulk_viscosity,
            kick,
            heat_kick,
            cells: cell_terms,
            grad_t,
            density: [ratio, corners],
            shear_op,
            laplacian_op,
            work: Scratch::new(cells),
            viscous: Fields::zeros(cells),
            laplacians: Fields::zeros(cells),
            pressure: vec![0.0; cells],
            zeros: vec![0.0; cells],
        }
    }

    /// The correction for the cold layers of `sink` on `grid` (its
    /// obstacles the intruders), about the bulk far from them: the layers'
    /// fields less their value at the warmest fluid cell, the farthest
    /// from the sinks (the bulk's own first-order cooling, some 0.6% of T0
    /// at L = 60 d, is the same in every cell and moves only the unit of
    /// the force).
    pub fn of_sink(grid: &Grid, hydro: &Hydrodynamics, sink: Sink, wall: Wall) -> Result<Self> {
        let mut mean = cold_layers(grid, hydro, sink)?.fields;
        let far = (0..grid.cells())
            .filter(|&k| grid.is_fluid(k))
            .max_by(|&a, &b| mean.t[a].total_cmp(&mean.t[b]))
            .ok_or_else(|| Error::input("obstacles", "the grid holds no fluid"))?;
        let (n_far, t_far) = (mean.n[far], mean.t[far]);
        for k in (0..grid.cells()).filter(|&k| grid.is_fluid(k)) {
            mean.n[k] -= n_far;
            mean.t[k] -= t_far;
        }
        let background = Background::new(grid, hydro, &mean, wall);
        Ok(Self::new(grid, &background, &mean))
    }

    /// Turns `rate` = J0 f (as [`drift`] left it, with the divergence D u
    /// of f in `div`) into the layered drift's rate of f (module docs).
    pub fn add(&mut self, g: &Grid, f: &Fields, div: &[f64], rate: &mut Fields) {
        let c = self.bulk;
        let ih = 1.0 / g.h;
        // The bulk's shear force alone, and the cell Laplacians.
        drift(g, &self.shear_op, f, &mut self.viscous, &mut self.work);
        for k in (0..g.cells()).filter(|&k| g.is_fluid(k)) {
            cell_scalars(
                g,
                &self.laplacian_op,
                f,
                &mut self.laplacians,
                &self.zeros,
                k,
            );
        }
        // The pressure's change p̄_n − p_n, p̄_T − p_T on cells.
        for k in 0..g.cells() {
            let [dp_n, dp_t, ..] = self.cells[k];
            self.pressure[k] = if g.is_fluid(k) {
                dp_n * f.n[k] + dp_t * f.t[k]
            } else {
                0.0
            };
        }
        let (ax, ay) = (&g.aperture_x, &g.aperture_y);
        // The velocity: n0/n̄_f [J0 u − G δP/n0 + (η̄/η0 − 1) V_η + (γ̄/γ0 − 1) V_γ].
        for k in 0..g.cells() {
            let [left, _, down, _] = g.nbrs[k];
            for (d, (a, back, u, vis)) in [
                (ax[k], left, &mut rate.ux, &self.viscous.ux),
                (ay[k], down, &mut rate.uy, &self.viscous.uy),
            ]
            .into_iter()
            .enumerate()
            {
                if a <= 0.0 {
                    continue;
                }
                let root = a.sqrt();
                let grad_p = root * (self.pressure[k] - self.pressure[back]) * ih / c.n0;
                let bulk_force = c.bulk / c.n0 * root * (div[k] - div[back]) * ih;
                u[k] = self.inertia[d][k]
                    * (u[k] - grad_p
                        + self.shear[d][k] * vis[k]
                        + self.bulk_viscosity[d][k] * bulk_force);
            }
        }
        // The scalars: −D(δn̄_f u) on δn; the local couplings and −u·∇T̄
        // on δT.
        for k in (0..g.cells()).filter(|&k| g.is_fluid(k)) {
            let [_, right, _, up] = g.nbrs[k];
            let flux = |a: &[f64], w: &[f64], dn: &[f64], m: usize| a[m].sqrt() * dn[m] * w[m];
            let mass = (flux(ax, &f.ux, &self.dn_face[0], right)
                - flux(ax, &f.ux, &self.dn_face[0], k)
                + flux(ay, &f.uy, &self.dn_face[1], up)
                - flux(ay, &f.uy, &self.dn_face[1], k))
                * ih;
            rate.n[k] -= mass;
            let [_, _, dw, da, db, dk, dm] = self.cells[k];
            // The cell's mean velocity Σ a u/Σ a of each component (u = w/√a).
            let mean = |a: &[f64], w: &[f64], m: usize| {
                let s = a[k] + a[m];
                if s > 0.0 {
                    (a[k].sqrt() * w[k] + a[m].sqrt() * w[m]) / s
                } else {
                    0.0
                }
            };
            let [gx, gy] = self.grad_t[k];
            let advection = mean(ax, &f.ux, right) * gx + mean(ay, &f.uy, up) * gy;
            rate.t[k] += -dw * div[k] - da * f.n[k] - db * f.t[k]
                + dk * self.laplacians.t[k]
                + dm * self.laplacians.n[k]
                - advection;
        }
    }

    /// Scales a bath-only noise increment to the local kicks: Γ/n̄_f on
    /// each face, 2ΓT̄/n̄ on each cell's δT.
    pub fn scale_noise(&self, noise: &mut Fields) {
        for (d, v) in [&mut noise.ux, &mut noise.uy].into_iter().enumerate() {
            v.iter_mut().zip(&self.kick[d]).for_each(|(x, s)| *x *= s);
        }
        noise
            .t
            .iter_mut()
            .zip(&self.heat_kick)
            .for_each(|(x, s)| *x *= s);
    }

    /// Turns a Reynolds stress n0 ⟨u u⟩ into n̄ ⟨u u⟩: each cell by its
    /// n̄/n0, each corner by the mean of its fluid cells'.
    pub fn weigh(&self, sigma: &mut Stress) {
        let [cells, corners] = &self.density;
        for (v, w) in [(&mut sigma.xx, cells), (&mut sigma.yy, cells)] {
            v.iter_mut().zip(w).for_each(|(x, s)| *x *= s);
        }
        sigma.xy.iter_mut().zip(corners).for_each(|(x, s)| *x *= s);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::theory::boundary::grid::{Boundary, Obstacle};
    use crate::theory::boundary::langevin::Integrator;
    use crate::theory::boundary::thermal::Sink;
    use crate::theory::hydro::NoiseModel;
    use crate::theory::meanfield::HomogeneousState;

    /// The driven fluid of the force table with the bath's noises alone,
    /// energy noise included (so that its scaling is checked too).
    fn bath_fluid(state: HomogeneousState) -> Hydrodynamics {
        let reference = Hydrodynamics::new(state).reference;
        let noise = NoiseModel {
            bath_momentum: true,
            bath_energy: true,
            internal: false,
        };
        Hydrodynamics::with_options(state, reference, noise)
    }

    fn discs() -> [Obstacle; 2] {
        [(7.0, 6.0), (0.5, 3.0)].map(|(x, y)| Obstacle::Disc { x, y, radius: 2.3 })
    }

    fn largest(f: &Fields) -> f64 {
        f.parts()
            .iter()
            .flat_map(|v| v.iter())
            .fold(0.0f64, |m, x| m.max(x.abs()))
    }

    /// For a uniform shift (δn̄, δT̄) of the mean state the layered
    /// equations are the homogeneous ones of the shifted state
    /// (`HomogeneousState::at`, an independent evaluation of every
    /// coefficient): 40 Heun steps of the layered integrator and of the
    /// shifted state's on the same noise agree to 10⁻¹⁰ of the fields'
    /// scale, on cut cells (free slip) and on a staircase (no slip), with
    /// two discs, one across the periodic seam.
    #[test]
    fn a_uniform_shift_is_the_shifted_states_dynamics() {
        let base = bath_fluid(HomogeneousState::driven(0.366, 0.8, 1.0));
        let s = base.state;
        let (dn, dt) = (0.03, -0.15);
        let shifted = bath_fluid(HomogeneousState::at(
            s.density + dn,
            s.temperature + dt,
            s.restitution,
            s.gamma,
        ));
        for wall in [Wall::FreeSlip, Wall::NoSlip] {
            let g = Grid::with_boundary(16.0, 12.0, 1.0, &discs(), wall.boundary()).unwrap();
            let mut mean = Fields::zeros(g.cells());
            for k in (0..g.cells()).filter(|&k| g.is_fluid(k)) {
                mean.n[k] = dn;
                mean.t[k] = dt;
            }
            let layers = LayeredDrift::new(&g, &Background::new(&g, &base, &mean, wall), &mean);
            let (c0, c1) = (
                Coefficients::of(&base, wall),
                Coefficients::of(&shifted, wall),
            );
            let step = 0.5 * c0.stable_time_step(g.h);
            let mut a = Integrator::new(g.clone(), c0, step, 5, 1)
                .with_layers(layers)
                .unwrap();
            let mut b = Integrator::new(g.clone(), c1, step, 5, 1);
            for _ in 0..40 {
                a.step();
                b.step();
            }
            let scale = largest(&b.fields);
            let mut diff = a.fields.clone();
            diff.axpy(-1.0, &b.fields);
            assert!(
                largest(&diff) <= 1e-10 * scale,
                "{wall:?}: differ by {} of {scale}",
                largest(&diff)
            );
            assert!(scale > 0.0 && (c1.n0 - c0.n0 - dn).abs() < 1e-15);
        }
    }

    /// The layers' gradients enter as the continuum's: on a 24 d box
    /// without obstacles (h = 1 d), with δn̄ = ε sin(2πx/L),
    /// δT̄ = ε' sin(2πy/L) and a uniform flow (U, V), what the layers add to
    /// the rates is −U ∂x δn̄ on δn, −V ∂y T̄ on δT and nothing on u, to the
    /// central differences' (kh)²/6 = 1.1% (held at 2% of the amplitude).
    #[test]
    fn the_layers_gradients_advect_as_the_continuums() {
        let base = bath_fluid(HomogeneousState::driven(0.366, 0.8, 1.0));
        let (l, eps_n, eps_t, u, v) = (24.0, 0.02, 0.1, 0.3, -0.2);
        let g = Grid::with_boundary(l, l, 1.0, &[], Boundary::Cut).unwrap();
        let k = 2.0 * std::f64::consts::PI / l;
        let mut mean = Fields::zeros(g.cells());
        for c in 0..g.cells() {
            let (x, y) = g.centre(c);
            mean.n[c] = eps_n * (k * x).sin();
            mean.t[c] = eps_t * (k * y).sin();
        }
        let bg = Background::new(&g, &base, &mean, Wall::FreeSlip);
        let mut layers = LayeredDrift::new(&g, &bg, &mean);
        let mut f = Fields::zeros(g.cells());
        f.ux.iter_mut().for_each(|x| *x = u);
        f.uy.iter_mut().for_each(|x| *x = v);
        let op = Operator::forward(&bg.bulk);
        let mut scratch = Scratch::new(g.cells());
        let mut rate = Fields::zeros(g.cells());
        drift(&g, &op, &f, &mut rate, &mut scratch);
        let bulk = rate.clone();
        layers.add(&g, &f, scratch.divergence(), &mut rate);
        for c in 0..g.cells() {
            let (x, y) = g.centre(c);
            let want_n = -u * eps_n * k * (k * x).cos();
            let want_t = -v * eps_t * k * (k * y).cos();
            let got_n = rate.n[c] - bulk.n[c];
            let got_t = rate.t[c] - bulk.t[c];
            assert!(
                (got_n - want_n).abs() <= 0.02 * u.abs() * eps_n * k,
                "cell {c}: δn rate {got_n} against {want_n}"
            );
            assert!(
                (got_t - want_t).abs() <= 0.02 * v.abs() * eps_t * k,
                "cell {c}: δT rate {got_t} against {want_t}"
            );
            assert!((rate.ux[c] - bulk.ux[c]).abs() < 1e-15);
            assert!((rate.uy[c] - bulk.uy[c]).abs() < 1e-15);
        }
    }

    /// The layered mass equation is a flux form: over the fluid cells of a
    /// cut grid with two discs and their kinetic cold layers (α_w = 0.8),
    /// the δn rates of any fields sum to zero, to 10⁻¹² of their sum of
    /// magnitudes, so the layers neither make nor lose grains.
    #[test]
    fn the_layered_drift_conserves_mass() {
        let hydro = bath_fluid(HomogeneousState::driven(0.366, 0.8, 1.0));
        let discs = [6.0, 16.0].map(|x| Obstacle::Disc {
            x,
            y: 10.0,
            radius: 3.3,
        });
        let g = Grid::with_boundary(24.0, 20.0, 1.0, &discs, Boundary::Cut).unwrap();
        let mut layers = LayeredDrift::of_sink(
            &g,
            &hydro,
            Sink::Kinetic { restitution: 0.8 },
            Wall::FreeSlip,
        )
        .unwrap();
        let mut f = Fields::zeros(g.cells());
        for c in 0..g.cells() {
            let r = ((c * 7919) % 101) as f64 / 101.0 - 0.5;
            f.n[c] = if g.is_fluid(c) { 0.1 * r } else { 0.0 };
            f.t[c] = if g.is_fluid(c) { -0.3 * r } else { 0.0 };
            f.ux[c] = if g.aperture_x[c] > 0.0 { r } else { 0.0 };
            f.uy[c] = if g.aperture_y[c] > 0.0 { 0.7 - r } else { 0.0 };
        }
        let op = Operator::forward(&Coefficients::of(&hydro, Wall::FreeSlip));
        let mut scratch = Scratch::new(g.cells());
        let mut rate = Fields::zeros(g.cells());
        drift(&g, &op, &f, &mut rate, &mut scratch);
        layers.add(&g, &f, scratch.divergence(), &mut rate);
        let fluid = (0..g.cells()).filter(|&c| g.is_fluid(c));
        let (sum, size) = fluid.fold((0.0, 0.0), |(s, m), c| (s + rate.n[c], m + rate.n[c].abs()));
        assert!(sum.abs() <= 1e-12 * size, "Σ δn rate {sum} of {size}");
        // The layers are there: the wall cells are a tenth denser.
        assert!(layers.density[0].iter().fold(0.0f64, |m, x| m.max(*x)) > 1.05);
    }
}
