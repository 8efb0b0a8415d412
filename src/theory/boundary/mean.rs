//! The mean state to second order and the force it carries: the momentum
//! balance (docs/model.md, section 11, "The momentum balance").
//!
//! Averaging the nonlinear hydrodynamic equations to second order in the
//! fluctuations gives the mean fields x̄ = (δn̄, δT̄, ū) as the steady
//! response of the same linear drift J to quadratic sources s:
//! 0 = J x̄ + s. The momentum source is −∇·Σ/n0, the divergence of the
//! second-order stress
//!
//!   Σ = [½ p_nn ⟨δn²⟩ + p_nT ⟨δn δT⟩] I + n0 ⟨u u⟩,
//!
//! the fluctuations' pressure and their Reynolds stress (the correlations
//! of the transport coefficients with the velocity gradients are left
//! out). The force on an intruder is the flux of the whole mean stress
//! into it: the mean state's pressure p_n δn̄ + p_T δT̄ and viscous stress,
//! and Σ, at its wall ([`wall_force`]).
//!
//! Two consequences, exact on the grid as in the continuum:
//!
//! - An isotropic Σ = σ I carries no force. The mean state answers with
//!   p_n δn̄ + p_T δT̄ = C − σ and ū = 0, so the whole normal stress is the
//!   constant C on every wall and cancels on a closed surface. The wall
//!   sum of [`super::force`], which reads the fluctuations' pressure
//!   against a uniform mean state, is therefore cancelled once the mean
//!   state balances momentum; what is left is the traceless part of Σ,
//!   the anisotropy of the Reynolds stress.
//! - The energy equation's second-order sources (cooling, viscous
//!   heating) move δT̄, and δn̄ with it, at fixed p_n δn̄ + p_T δT̄: they
//!   carry no force, and are left out. Only the Stokes problem of ū and
//!   the pressure matters.

use super::cut;
use super::grid::{Boundary, Grid};
use super::krylov;
use super::langevin::{Coefficients, Wall};
use super::operator::{Fields, Operator};
pub use super::stress::Stress;
use crate::error::{Error, Result};

/// The steady response x̄ of the drift of `coef` to the constant `source`:
/// J x̄ = −s solved on the matrix-free drift ([`krylov`]: BiCGSTAB, van der
/// Vorst 1992, and restarted GMRES where it fails), to a residual
/// |J x̄ + s| of `tolerance` times |s|. The source carries no mass (its δn
/// part is zero), so the system is consistent although J holds the
/// conserved total mass as a null mode. Errs when `max_iterations` do not
/// reach the tolerance.
pub fn steady(
    grid: &Grid,
    coef: &Coefficients,
    source: &Fields,
    tolerance: f64,
    max_iterations: usize,
) -> Result<Fields> {
    steady_from(grid, coef, source, None, tolerance, max_iterations)
}

/// [`steady`] started from `guess` ([`krylov::solve`]): the same
/// answer within the tolerance, in fewer steps when the guess is close.
pub fn steady_from(
    grid: &Grid,
    coef: &Coefficients,
    source: &Fields,
    guess: Option<&Fields>,
    tolerance: f64,
    max_iterations: usize,
) -> Result<Fields> {
    let op = Operator::forward(coef);
    krylov::solve(grid, &op, source, guess, tolerance, max_iterations).map_err(|residual| {
        Error::Runtime(format!(
            "the second-order mean state did not converge in {max_iterations} iterations (residual {residual:.2e} of the source)"
        ))
    })
}

/// The steady solve's tolerance on the residual, relative to the source
/// (round-off stalls BiCGSTAB near 10⁻⁹ at L = 60 d).
pub const STEADY_TOLERANCE: f64 = 1e-8;

/// The steady solve's iteration limit.
pub const STEADY_ITERATIONS: usize = 20_000;

/// The x-force (e0 d⁻¹) on obstacle `which` of the mean state `x` with the
/// second-order stress `sigma`: the x-momentum that the open u_x faces
/// next to it lose to its closed faces per unit time, term by term of
/// the drift (pressure and bulk viscous stress at the fluid cell between
/// an open and a closed face, the shear link to a wall) and of the
/// source (Σ_xx at that cell, Σ_xy at the corner shared with a closed
/// face above or below).
pub fn wall_force(g: &Grid, coef: &Coefficients, x: &Fields, sigma: &Stress, which: usize) -> f64 {
    if g.boundary == Boundary::Cut {
        return cut::wall_force(g, coef, x, sigma, which);
    }
    let h = g.h;
    let no_slip = coef.wall == Wall::NoSlip;
    // A closed u_x face (the left face of cell m) belongs to the obstacle
    // of whichever of its two cells is solid.
    let owner = |m: usize| g.blocker_x[m];
    let div = |c: usize| {
        let [_, right, _, up] = g.nbrs[c];
        (x.ux[right] - x.ux[c] + x.uy[up] - x.uy[c]) / h
    };
    let normal =
        |c: usize| coef.p_n * x.n[c] + coef.p_t * x.t[c] - coef.bulk * div(c) + sigma.xx[c];
    let mut f = 0.0;
    for k in 0..g.cells() {
        if !g.open_x[k] {
            continue;
        }
        let [left, right, down, up] = g.nbrs[k];
        let drag = coef.eta * x.ux[k];
        if !g.open_x[right] && owner(right) == Some(which) {
            f += h * normal(k) + drag;
        }
        if !g.open_x[left] && owner(left) == Some(which) {
            f += -h * normal(left) + drag;
        }
        let tangential_drag = if no_slip { drag } else { 0.0 };
        if !g.open_x[up] && owner(up) == Some(which) {
            f += h * sigma.xy[up] + tangential_drag;
        }
        if !g.open_x[down] && owner(down) == Some(which) {
            f += -h * sigma.xy[k] + tangential_drag;
        }
    }
    f
}

/// [`wall_force`] as the weights of a linear form: `which`'s force is
/// ⟨w_x, x⟩ + ⟨w_σ, σ⟩, term by term as there.
pub fn wall_force_weights(g: &Grid, coef: &Coefficients, which: usize) -> (Fields, Stress) {
    if g.boundary == Boundary::Cut {
        return cut::wall_force_weights(g, coef, which);
    }
    let h = g.h;
    let no_slip = coef.wall == Wall::NoSlip;
    let owner = |m: usize| g.blocker_x[m];
    let mut wx = Fields::zeros(g.cells());
    let mut ws = Stress::zeros(g.cells());
    // c times the normal stress of cell `m`: p_n δn + p_T δT − ζ D u + Σ_xx.
    let mut normal = |wx: &mut Fields, m: usize, c: f64| {
        let [_, right, _, up] = g.nbrs[m];
        wx.n[m] += c * coef.p_n;
        wx.t[m] += c * coef.p_t;
        let d = -c * coef.bulk / h;
        wx.ux[right] += d;
        wx.ux[m] -= d;
        wx.uy[up] += d;
        wx.uy[m] -= d;
        ws.xx[m] += c;
    };
    let mut xy = Vec::new();
    for k in 0..g.cells() {
        if !g.open_x[k] {
            continue;
        }
        let [left, right, down, up] = g.nbrs[k];
        let tangential = if no_slip { coef.eta } else { 0.0 };
        if !g.open_x[right] && owner(right) == Some(which) {
            normal(&mut wx, k, h);
            wx.ux[k] += coef.eta;
        }
        if !g.open_x[left] && owner(left) == Some(which) {
            normal(&mut wx, left, -h);
            wx.ux[k] += coef.eta;
        }
        if !g.open_x[up] && owner(up) == Some(which) {
            xy.push((up, h));
            wx.ux[k] += tangential;
        }
        if !g.open_x[down] && owner(down) == Some(which) {
            xy.push((k, -h));
            wx.ux[k] += tangential;
        }
    }
    for (m, c) in xy {
        ws.xy[m] += c;
    }
    // The mean state is zero on closed faces and solid cells: weights there
    // read nothing, and would make the adjoint system inconsistent.
    for c in 0..g.cells() {
        if !g.is_fluid(c) {
            wx.n[c] = 0.0;
            wx.t[c] = 0.0;
        }
        if !g.open_x[c] {
            wx.ux[c] = 0.0;
        }
        if !g.open_y[c] {
            wx.uy[c] = 0.0;
        }
    }
    (wx, ws)
}

/// F12·D/T0 of the momentum-balanced mean state as a linear form of the
/// second-order stress, for one grid.
///
/// The force is linear in the mean state x̄ and in Σ, and x̄ = −J⁻¹ s(Σ),
/// so ⟨w_x, x̄⟩ = −⟨y, s(Σ)⟩ with Jᵀ y = w_x: one adjoint solve per grid,
/// done before any sampling (a solve that fails, fails at once), gives
/// every batch's force as two scalar products, in place of a steady solve
/// per batch. The mass null mode of J is harmless: a uniform pressure
/// pushes a closed obstacle by zero, so w_x is orthogonal to it and the
/// adjoint system is consistent.
#[derive(Debug, Clone)]
pub struct ForceForm {
    /// y, the adjoint solution.
    adjoint: Fields,
    /// w_σ, the direct weights of the stress.
    stress: Stress,
    /// n0, to form the stress's source.
    n0: f64,
}

impl ForceForm {
    /// The form of (F2 − F1)/2 · D/T0 on `g`, intruders of diameter
    /// `diameter`.
    pub fn new(g: &Grid, coef: &Coefficients, diameter: f64) -> Result<Self> {
        let reduce = 0.5 * diameter / coef.t0;
        let (x0, s0) = wall_force_weights(g, coef, 0);
        let (mut wx, mut ws) = wall_force_weights(g, coef, 1);
        wx.combine(|w1, w0, _| reduce * (w1 - w0), &x0, &x0);
        for (w1, w0) in [
            (&mut ws.xx, &s0.xx),
            (&mut ws.yy, &s0.yy),
            (&mut ws.xy, &s0.xy),
        ] {
            w1.iter_mut()
                .zip(w0)
                .for_each(|(a, b)| *a = reduce * (*a - b));
        }
        let op = Operator::forward(coef).transposed();
        let adjoint = krylov::solve(g, &op, &wx.scaled(-1.0), None, STEADY_TOLERANCE, STEADY_ITERATIONS)
            .map_err(|residual| {
                Error::Runtime(format!(
                    "the adjoint of the second-order mean state did not converge in {STEADY_ITERATIONS} iterations (residual {residual:.2e} of the wall weights)"
                ))
            })?;
        Ok(ForceForm {
            adjoint,
            stress: ws,
            n0: coef.n0,
        })
    }

    /// F12·D/T0 under the stress `sigma` on the grid `g` of the form.
    pub fn force(&self, g: &Grid, sigma: &Stress) -> f64 {
        self.stress.dot(sigma) - self.adjoint.dot(&sigma.source(g, self.n0))
    }
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use crate::theory::boundary::{Setup, Shape};
    use crate::theory::hydro::Hydrodynamics;
    use crate::theory::meanfield::HomogeneousState;

    /// The steady solves of the tests, on a 20 d box, reach 10⁻¹⁰.
    const TIGHT: f64 = 1e-10;

    /// Two discs of 4 d, 8 d apart, on a 20 d staircase grid of h = 1 d,
    /// in the force table's fluid (also the sampled balance's tests').
    pub(in crate::theory::boundary) fn setup() -> (Hydrodynamics, Setup, Grid) {
        let hydro = Hydrodynamics::new(HomogeneousState::driven(0.366, 0.8, 1.0));
        let setup = Setup {
            box_size: 20.0,
            diameter: 4.0,
            separation: 8.0,
            shape: Shape::Discs,
        };
        let grid = Grid::new(20.0, 20.0, 1.0, &setup.obstacles()).unwrap();
        (hydro, setup, grid)
    }

    /// The grids and walls the wall bookkeeping is checked on: the setup's
    /// staircase with both walls, and its cut cells (slip).
    fn cases() -> Vec<(Grid, Wall)> {
        let (_, setup, g) = setup();
        let cut = Grid::with_boundary(20.0, 20.0, 1.0, &setup.obstacles(), Boundary::Cut).unwrap();
        vec![
            (g.clone(), Wall::NoSlip),
            (g, Wall::Slip),
            (cut, Wall::FreeSlip),
        ]
    }

    /// A smooth field without symmetry, on fluid cells only.
    fn field(g: &Grid, a: f64, b: f64) -> Vec<f64> {
        (0..g.cells())
            .map(|c| {
                let (x, y) = g.centre(c);
                if g.is_fluid(c) {
                    (a * x + 0.3).sin() * (b * y + 0.7).cos() + 0.2 * (0.5 * x * y).sin()
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// Momentum budget of the wall bookkeeping: in the steady state of an
    /// arbitrary body force on the faces, the two obstacles take all the
    /// x-momentum the force puts in, Σ n0 h² s_x, to 10⁻⁸; under an
    /// arbitrary stress, which puts none in, their forces cancel to 10⁻⁷
    /// of the stress's own wall sum ([`steady`] solves to 10⁻¹⁰).
    #[test]
    fn obstacles_take_all_the_momentum_a_body_force_puts_in() {
        let (hydro, _, _) = setup();
        for (g, wall) in cases() {
            let coef = Coefficients::of(&hydro, wall);
            let mut s = Fields::zeros(g.cells());
            let (fx, fy) = (field(&g, 0.4, 0.3), field(&g, 0.2, 0.5));
            for k in 0..g.cells() {
                s.ux[k] = if g.open_x[k] { 1.0 + fx[k] } else { 0.0 };
                s.uy[k] = if g.open_y[k] { fy[k] } else { 0.0 };
            }
            let x = steady(&g, &coef, &s, TIGHT, STEADY_ITERATIONS).unwrap();
            let zero = Stress::zeros(g.cells());
            let taken = wall_force(&g, &coef, &x, &zero, 0) + wall_force(&g, &coef, &x, &zero, 1);
            // A face's mass is a h² n0 and its field w = √a u.
            let put: f64 = (0..g.cells())
                .map(|k| coef.n0 * g.h * g.h * g.aperture_x[k].sqrt() * s.ux[k])
                .sum();
            assert!(
                (taken - put).abs() < 1e-8 * put.abs(),
                "{wall:?}: walls took {taken}, the force put in {put}"
            );
            // A stress only moves momentum: what its divergence puts into
            // the fluid, the walls' share of it takes back.
            let sigma = Stress {
                xx: field(&g, 0.31, 0.17),
                yy: field(&g, 0.13, 0.41),
                xy: field(&g, 0.27, 0.33),
            };
            let src = sigma.source(&g, coef.n0);
            let x = steady(&g, &coef, &src, TIGHT, STEADY_ITERATIONS).unwrap();
            let f = [0, 1].map(|o| wall_force(&g, &coef, &x, &sigma, o));
            let direct = wall_force(&g, &coef, &Fields::zeros(g.cells()), &sigma, 0);
            assert!(
                (f[0] + f[1]).abs() < 1e-7 * direct.abs(),
                "{wall:?}: a stress pushes the obstacles by {} and {}",
                f[0],
                f[1]
            );
        }
    }

    /// The drag coefficient K = 4πηU/F of Stokes flow through a square
    /// array of discs (one disc of radius 4.5 d, the intruders' radius of
    /// closest approach, in a periodic 40 d box; F the force on it, U the
    /// mean velocity over the box), from the steady state of a uniform body
    /// force on the fluid, is Sangani and Acrivos's (Int. J. Multiphase
    /// Flow 8, 193 (1982), eq. for the square array, driven through the
    /// whole cell) −½ ln c − 0.738 + c − 0.887c², divided by 1 − c since
    /// here the force acts on the fluid alone (c = πa²/L² = 0.0398):
    /// 0.9506. The no-slip staircase reaches it to first order in h:
    /// 1.0235 at h = 1 d, 0.9671 at 0.5 d (within 2%), 0.9582 at 0.25 d,
    /// 0.9556 at 0.125 d. (The slip staircase does not converge to free
    /// slip: docs/model.md, section 11, "The staircase is not free
    /// slip".)
    #[test]
    fn no_slip_staircase_disc_array_has_the_stokes_drag_of_sangani_and_acrivos() {
        use super::super::grid::Obstacle;
        let hydro = Hydrodynamics::new(HomogeneousState::driven(0.366, 0.8, 1.0));
        let coef = Coefficients::of(&hydro, Wall::NoSlip);
        let (l, a) = (40.0, 4.5);
        let c = std::f64::consts::PI * a * a / (l * l);
        let want = (-0.5 * c.ln() - 0.738 + c - 0.887 * c * c) / (1.0 - c);
        let drag = |h: f64| {
            let disc = Obstacle::Disc {
                x: l / 2.0,
                y: l / 2.0,
                radius: a,
            };
            let g = Grid::new(l, l, h, &[disc]).unwrap();
            let mut s = Fields::zeros(g.cells());
            for k in 0..g.cells() {
                s.ux[k] = if g.open_x[k] { 1.0 } else { 0.0 };
            }
            let x = steady(&g, &coef, &s, 1e-9, STEADY_ITERATIONS).unwrap();
            let force: f64 = s.ux.iter().map(|v| coef.n0 * h * h * v).sum();
            let mean_u = x.ux.iter().map(|v| v * h * h).sum::<f64>() / (l * l);
            4.0 * std::f64::consts::PI * coef.eta * mean_u / force
        };
        let (coarse, fine) = (drag(1.0), drag(0.5));
        assert!(
            (fine / want - 1.0).abs() < 0.02 && (fine - want).abs() < (coarse - want).abs(),
            "K = {coarse} (h = 1 d), {fine} (h = 0.5 d) against {want}"
        );
    }

    /// The same array with a free-slip disc: near it the stream function
    /// is sin θ B r ln(r/a), traction-free at r = a, where the no-slip
    /// disc's is B[r ln(r/a) − r/2 + a²/(2r)], so K = K_no-slip + ½ + O(c)
    /// = 1.431 (docs/model.md, "The staircase is not free slip"). The
    /// cut-cell grid converges on it: 1.586 at h = 1 d, 1.482 at 0.5 d
    /// (within 4%, the O(c) terms not known), 1.448 extrapolated at
    /// second order (within 1.5%); the slip staircase gives 1.537 and
    /// 1.182, moving away from it.
    #[test]
    fn cut_cell_disc_array_has_the_stokes_drag_of_free_slip() {
        use super::super::grid::{Boundary, Obstacle};
        let hydro = Hydrodynamics::new(HomogeneousState::driven(0.366, 0.8, 1.0));
        let coef = Coefficients::of(&hydro, Wall::Slip);
        let (l, a) = (40.0, 4.5);
        let c = std::f64::consts::PI * a * a / (l * l);
        let want = (-0.5 * c.ln() - 0.738 + 0.5) / (1.0 - c);
        let drag = |h: f64, boundary: Boundary| {
            let disc = Obstacle::Disc {
                x: l / 2.0,
                y: l / 2.0,
                radius: a,
            };
            let g = Grid::with_boundary(l, l, h, &[disc], boundary).unwrap();
            // A unit acceleration on the fluid: √a in the face variables
            // w = √a u, whose mass is a h² n0.
            let mut s = Fields::zeros(g.cells());
            for k in 0..g.cells() {
                s.ux[k] = g.aperture_x[k].sqrt();
            }
            let x = steady(&g, &coef, &s, 1e-9, STEADY_ITERATIONS).unwrap();
            let force: f64 = g.aperture_x.iter().map(|a| coef.n0 * h * h * a).sum();
            let flux: f64 = (0..g.cells())
                .map(|k| g.aperture_x[k].sqrt() * x.ux[k] * h * h)
                .sum();
            4.0 * std::f64::consts::PI * coef.eta * (flux / (l * l)) / force
        };
        let (coarse, fine) = (drag(1.0, Boundary::Cut), drag(0.5, Boundary::Cut));
        let staircase = drag(0.5, Boundary::Staircase);
        let extrapolated = fine + (fine - coarse) / 3.0;
        assert!(
            (fine / want - 1.0).abs() < 0.04
                && (fine - want).abs() < (coarse - want).abs()
                && (extrapolated / want - 1.0).abs() < 0.015,
            "cut cells: K = {coarse} (h = 1 d), {fine} (h = 0.5 d), {extrapolated} extrapolated, against {want}"
        );
        assert!(
            staircase < 0.85 * want,
            "the slip staircase at h = 0.5 d: K = {staircase} against {want}"
        );
    }

    /// The linear form of [`wall_force_weights`] is [`wall_force`] itself:
    /// on arbitrary states of the grid and stresses, both walls, both obstacles, to
    /// round-off (10⁻¹² of the force).
    #[test]
    fn wall_force_weights_are_the_linear_form_of_wall_force() {
        let (hydro, _, _) = setup();
        for (g, wall) in cases() {
            let coef = Coefficients::of(&hydro, wall);
            // A state of the grid: zero on closed faces, as the dynamics keeps it.
            let open = |f: Vec<f64>, open: &[bool]| -> Vec<f64> {
                f.iter()
                    .zip(open)
                    .map(|(v, o)| if *o { *v } else { 0.0 })
                    .collect()
            };
            let x = Fields {
                n: field(&g, 0.21, 0.37),
                t: field(&g, 0.43, 0.19),
                ux: open(field(&g, 0.29, 0.51), &g.open_x),
                uy: open(field(&g, 0.17, 0.23), &g.open_y),
            };
            let sigma = Stress {
                xx: field(&g, 0.31, 0.17),
                yy: field(&g, 0.13, 0.41),
                xy: field(&g, 0.27, 0.33),
            };
            for which in [0, 1] {
                let direct = wall_force(&g, &coef, &x, &sigma, which);
                let (wx, ws) = wall_force_weights(&g, &coef, which);
                let form = wx.dot(&x) + ws.dot(&sigma);
                assert!(
                    direct.abs() > 0.1,
                    "{wall:?}, {which}: a force of {direct} tests nothing"
                );
                assert!(
                    (form - direct).abs() < 1e-12 * direct.abs(),
                    "{wall:?}, obstacle {which}: form {form} against wall_force {direct}"
                );
            }
        }
    }

    /// One adjoint solve gives the force of the forward route (a steady
    /// solve of the mean state, then [`wall_force`] on each obstacle) for
    /// any stress: an anisotropic one, both walls, to 10⁻⁶ of the force
    /// (both solves stop at a relative residual of 10⁻⁸ or 10⁻¹⁰).
    #[test]
    fn the_adjoint_force_form_is_the_forward_solve() {
        let (hydro, setup, _) = setup();
        for (g, wall) in cases() {
            let coef = Coefficients::of(&hydro, wall);
            let form = ForceForm::new(&g, &coef, setup.diameter).unwrap();
            for (a, b) in [(0.31, 0.17), (0.53, 0.11)] {
                let sigma = Stress {
                    xx: field(&g, a, b),
                    yy: field(&g, b, a).iter().map(|v| -0.5 * v).collect(),
                    xy: field(&g, 0.27, 0.33),
                };
                let x = steady(
                    &g,
                    &coef,
                    &sigma.source(&g, coef.n0),
                    TIGHT,
                    STEADY_ITERATIONS,
                )
                .unwrap();
                let f = [0, 1].map(|o| wall_force(&g, &coef, &x, &sigma, o));
                let forward = 0.5 * (f[1] - f[0]) * setup.diameter / coef.t0;
                let adjoint = form.force(&g, &sigma);
                assert!(
                    forward.abs() > 1e-3,
                    "{wall:?}: a force of {forward} tests nothing"
                );
                assert!(
                    (adjoint - forward).abs() < 1e-6 * forward.abs(),
                    "{wall:?}: adjoint {adjoint} against forward {forward}"
                );
            }
        }
    }

    /// The momentum balance's theorem (module docs): an isotropic
    /// second-order stress σ I, however it varies, exerts no force on an
    /// obstacle once the mean state answers it, though its wall sum alone
    /// (what the uniform mean state reads) does not vanish. An anisotropic
    /// one does exert a force, so the check can fail.
    #[test]
    fn an_isotropic_second_order_stress_exerts_no_force_on_a_balanced_mean_state() {
        let (hydro, _, _) = setup();
        for (g, wall) in cases() {
            isotropic_stress_exerts_no_force(&hydro, &g, wall);
        }
    }

    fn isotropic_stress_exerts_no_force(hydro: &Hydrodynamics, g: &Grid, wall: Wall) {
        let coef = Coefficients::of(hydro, wall);
        let s = field(g, 0.37, 0.23);
        let iso = Stress {
            xx: s.clone(),
            yy: s,
            xy: vec![0.0; g.cells()],
        };
        let x = steady(g, &coef, &iso.source(g, coef.n0), TIGHT, STEADY_ITERATIONS).unwrap();
        let none = Fields::zeros(g.cells());
        let scale: f64 = iso.xx.iter().map(|v| v.abs()).sum::<f64>() / g.fluid_cells() as f64;
        for which in [0, 1] {
            let alone = wall_force(g, &coef, &none, &iso, which);
            let balanced = wall_force(g, &coef, &x, &iso, which);
            assert!(alone.abs() > 0.05 * scale, "wall sum {alone}");
            assert!(
                balanced.abs() < 1e-7 * alone.abs(),
                "{wall:?}, obstacle {which}: {balanced} against the wall sum {alone}"
            );
        }
        let mut aniso = iso.clone();
        aniso.yy.iter_mut().for_each(|v| *v = -*v);
        let x = steady(
            g,
            &coef,
            &aniso.source(g, coef.n0),
            TIGHT,
            STEADY_ITERATIONS,
        )
        .unwrap();
        let f = wall_force(g, &coef, &x, &aniso, 1);
        assert!(f.abs() > 1e-3 * scale, "{wall:?}, anisotropic stress: {f}");
    }
}
