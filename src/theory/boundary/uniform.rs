//! The fluid's uniform flow on the grid, and its removal: the theory's
//! twin of the engines' `bath.remove_drift` (docs/model.md, section 11,
//! "The centre-of-mass drift's share of the force").
//!
//! On the grid the velocity variable of a face is w = √a u, a its aperture
//! (1 or 0 on a staircase), and the face holds the mass a h² n0. The
//! fluid's momentum along x is n0 h² Σ a u = n0 h² Σ √a w, and its
//! centre-of-mass velocity U = Σ √a w / Σ a. Removing it, w ← w − √a U,
//! is the orthogonal projection of the w's onto zero momentum: it takes
//! out of each component the one direction √a and leaves every flow of no
//! net momentum as it was. The engine subtracts the mean velocity from
//! every grain at most every 1 t0, against the drift's relaxation time
//! N m/ζ of some 200 t0 at L = 60 d; the integrator projects after every
//! step.

use super::grid::Grid;
use super::operator::Fields;

/// The weights √a of one grid's faces along each axis, and their sums Σa.
#[derive(Debug, Clone)]
pub struct UniformMode {
    root_x: Vec<f64>,
    root_y: Vec<f64>,
    mass_x: f64,
    mass_y: f64,
}

impl UniformMode {
    /// The uniform mode of `grid`.
    pub fn of(grid: &Grid) -> Self {
        let roots = |a: &[f64]| a.iter().map(|a| a.sqrt()).collect::<Vec<_>>();
        UniformMode {
            root_x: roots(&grid.aperture_x),
            root_y: roots(&grid.aperture_y),
            mass_x: grid.aperture_x.iter().sum(),
            mass_y: grid.aperture_y.iter().sum(),
        }
    }

    /// The centre-of-mass velocity (U_x, U_y) of `f` (d/t0).
    pub fn velocity(&self, f: &Fields) -> (f64, f64) {
        let dot = |r: &[f64], w: &[f64]| r.iter().zip(w).map(|(r, w)| r * w).sum::<f64>();
        (
            dot(&self.root_x, &f.ux) / self.mass_x,
            dot(&self.root_y, &f.uy) / self.mass_y,
        )
    }

    /// Takes the centre-of-mass velocity out of `f`.
    pub fn remove(&self, f: &mut Fields) {
        let (ux, uy) = self.velocity(f);
        for (w, r) in f.ux.iter_mut().zip(&self.root_x) {
            *w -= r * ux;
        }
        for (w, r) in f.uy.iter_mut().zip(&self.root_y) {
            *w -= r * uy;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::theory::boundary::grid::{Boundary, Obstacle};
    use crate::theory::boundary::langevin::{Coefficients, Integrator, Wall};
    use crate::theory::hydro::Hydrodynamics;
    use crate::theory::meanfield::HomogeneousState;

    fn hydro() -> Hydrodynamics {
        Hydrodynamics::new(HomogeneousState::driven(0.366, 0.8, 1.0))
    }

    /// The plain and the drift-free integrator of one grid, on one seed.
    fn pair(grid: &Grid, wall: Wall) -> (Integrator, Integrator) {
        let coef = Coefficients::of(&hydro(), wall);
        let dt = coef.stable_time_step(grid.h);
        let plain = Integrator::new(grid.clone(), coef, dt, 7, 0);
        let free = plain.clone().without_drift();
        (plain, free)
    }

    /// Without intruders the box is translation invariant: the uniform
    /// flow feels no force, sets no density or temperature gradient, and
    /// every other mode evolves without it. So on the same noise the
    /// drift-free fields are the plain ones less their centre-of-mass
    /// velocity, to rounding (10⁻¹⁰ of the velocities), after 400 steps
    /// in which the plain drift has grown to some 0.1 d/t0. A projection
    /// with the wrong weights, or one that touched δn or δT, fails.
    #[test]
    fn without_intruders_removing_the_drift_takes_out_the_uniform_flow_alone() {
        let grid = Grid::new(12.0, 12.0, 1.0, &[]).unwrap();
        let (mut plain, mut free) = pair(&grid, Wall::NoSlip);
        for _ in 0..400 {
            plain.step();
            free.step();
        }
        let mode = UniformMode::of(&grid);
        let (ux, uy) = mode.velocity(&plain.fields);
        let scale = plain.fields.ux.iter().fold(0.0f64, |m, u| m.max(u.abs()));
        assert!(ux.hypot(uy) > 1e-3 * scale, "U = ({ux}, {uy})");
        let close = |a: &[f64], b: &[f64], shift: f64| {
            a.iter()
                .zip(b)
                .all(|(a, b)| (a - shift - b).abs() < 1e-10 * scale.max(1.0))
        };
        assert!(close(&plain.fields.n, &free.fields.n, 0.0));
        assert!(close(&plain.fields.t, &free.fields.t, 0.0));
        assert!(close(&plain.fields.ux, &free.fields.ux, ux));
        assert!(close(&plain.fields.uy, &free.fields.uy, uy));
    }

    /// With a pair of discs, on a staircase and on cut cells, the
    /// drift-free fluid carries no momentum after any step (to 10⁻¹² of
    /// the flow) while the plain one drifts, and removing the drift again
    /// changes nothing: the removal is a projection.
    #[test]
    fn the_drift_free_fluid_carries_no_momentum_round_the_discs() {
        let discs = [12.0, 24.0].map(|x| Obstacle::Disc {
            x,
            y: 18.0,
            radius: 4.0,
        });
        for (boundary, wall) in [
            (Boundary::Staircase, Wall::NoSlip),
            (Boundary::Cut, Wall::FreeSlip),
        ] {
            let grid = Grid::with_boundary(36.0, 36.0, 1.0, &discs, boundary).unwrap();
            let mode = UniformMode::of(&grid);
            let (mut plain, mut free) = pair(&grid, wall);
            for _ in 0..300 {
                plain.step();
                free.step();
                let scale = free.fields.ux.iter().fold(0.0f64, |m, u| m.max(u.abs()));
                let (ux, uy) = mode.velocity(&free.fields);
                assert!(
                    ux.hypot(uy) < 1e-12 * scale,
                    "{boundary:?}: U = ({ux}, {uy})"
                );
            }
            let (ux, uy) = mode.velocity(&plain.fields);
            assert!(ux.hypot(uy) > 1e-3, "{boundary:?}: plain U = ({ux}, {uy})");
            let mut again = free.fields.clone();
            mode.remove(&mut again);
            assert!(
                again
                    .ux
                    .iter()
                    .zip(&free.fields.ux)
                    .all(|(a, b)| (a - b).abs() < 1e-15)
            );
            assert!(
                again
                    .uy
                    .iter()
                    .zip(&free.fields.uy)
                    .all(|(a, b)| (a - b).abs() < 1e-15)
            );
        }
    }
}
