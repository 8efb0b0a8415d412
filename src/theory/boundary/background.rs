//! The local coefficients of a nonuniform mean state: every fluid cell's
//! [`Coefficients`] at its own (n̄, T̄), the state of the cold layers
//! ([`super::thermal`]) that the fluctuations of a thermal wall live on.
//!
//! Each cell is taken as a homogeneous fluid at its own density and
//! temperature under the same bath ([`HomogeneousState::at`]): its
//! equation of state, Enskog transport and cooling. That is the local
//! approximation of Chapman–Enskog theory, first order in the gradients
//! of the mean state; the layers vary over 4 d, seven mean free paths.

use super::grid::Grid;
use super::langevin::{Coefficients, Wall};
use super::operator::Fields;
use crate::theory::hydro::Hydrodynamics;
use crate::theory::meanfield::HomogeneousState;

/// The coefficients of every cell (solid cells hold the bulk's).
#[derive(Debug, Clone, PartialEq)]
pub struct Background {
    /// The bulk state's coefficients, about which `mean` is the deviation.
    pub bulk: Coefficients,
    /// Each cell's coefficients at n0 + δn̄, T0 + δT̄.
    pub cells: Vec<Coefficients>,
}

impl Background {
    /// The coefficients of `hydro`'s fluid displaced by the mean fields
    /// `mean` (δn̄, δT̄ on cells) on `grid`, with `wall`. The transport
    /// reference and the noise model are `hydro`'s.
    pub fn new(grid: &Grid, hydro: &Hydrodynamics, mean: &Fields, wall: Wall) -> Self {
        let bulk = Coefficients::of(hydro, wall);
        let s = &hydro.state;
        let cells = (0..grid.cells())
            .map(|k| {
                if !grid.is_fluid(k) {
                    return bulk;
                }
                let state = HomogeneousState::at(
                    s.density + mean.n[k],
                    s.temperature + mean.t[k],
                    s.restitution,
                    s.gamma,
                );
                let local = Hydrodynamics::with_options(state, hydro.reference, hydro.noise);
                Coefficients::of(&local, wall)
            })
            .collect();
        Background { bulk, cells }
    }

    /// The cooling ζ(n̄, T̄) T̄ of cell `k` (e0/t0 per grain).
    pub fn cooling(&self, k: usize) -> f64 {
        let c = &self.cells[k];
        // b = ∂(ζT)/∂T = (3/2) ζ, so ζT = (2/3) b T.
        2.0 / 3.0 * c.b * c.t0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::theory::boundary::grid::{Boundary, Obstacle};
    use crate::theory::boundary::thermal::{Sink, cold_layers};

    fn hydro() -> Hydrodynamics {
        Hydrodynamics::new(HomogeneousState::driven(0.366, 0.8, 1.0))
    }

    /// Without layers every cell holds the bulk's coefficients, to 10⁻¹²
    /// relative (the local state recomputes ν(n, T) and ζ from the
    /// equation of state where the driven state solves Γ = ζT): the local
    /// state at (n0, T0) is the driven one.
    #[test]
    fn a_uniform_background_holds_the_bulk_coefficients() {
        let hydro = hydro();
        let disc = Obstacle::Disc {
            x: 8.0,
            y: 8.0,
            radius: 3.0,
        };
        let g = Grid::with_boundary(16.0, 16.0, 1.0, &[disc], Boundary::Cut).unwrap();
        let bg = Background::new(&g, &hydro, &Fields::zeros(g.cells()), Wall::FreeSlip);
        let c = bg.bulk;
        let pairs = |x: &Coefficients| {
            [
                x.n0, x.t0, x.p_n, x.p_t, x.w, x.eta, x.bulk, x.kappa, x.mu, x.a, x.b, x.gamma,
            ]
        };
        for k in (0..g.cells()).filter(|&k| g.is_fluid(k)) {
            for (x, y) in pairs(&bg.cells[k]).iter().zip(pairs(&c)) {
                assert!(
                    (x - y).abs() <= 1e-12 * y.abs(),
                    "cell {k}: {x} against {y}"
                );
            }
            assert!((bg.cooling(k) - c.gamma).abs() < 1e-12, "ζ0 T0 = Γ");
        }
    }

    /// The linear theory's cooling coefficients are the derivatives of the
    /// local cooling: across the cold layers of two intruders (kinetic
    /// sink, L = 40 d, R = 16 d), ζ(n̄, T̄)T̄ − ζ0T0 is a δn̄ + b δT̄ but for
    /// an error that vanishes with the layer: at most |δT̄/T0| + |δn̄/n0| of
    /// |a δn̄| + |b δT̄| at every fluid cell (measured: 0.66 |δn̄/n0| where
    /// the density's curvature through χ dominates). Where the layer has
    /// fallen to a per cent that is 1%, so an error of 10% in a or b would
    /// show there.
    #[test]
    fn local_cooling_is_the_linear_theorys_to_second_order() {
        let hydro = hydro();
        let discs = [12.0, 28.0].map(|x| Obstacle::Disc {
            x,
            y: 20.0,
            radius: 4.5,
        });
        let g = Grid::with_boundary(40.0, 40.0, 1.0, &discs, Boundary::Cut).unwrap();
        let layers = cold_layers(&g, &hydro, Sink::Kinetic { restitution: 0.8 }).unwrap();
        let f = &layers.fields;
        let bg = Background::new(&g, &hydro, f, Wall::FreeSlip);
        let c = bg.bulk;
        let mut largest = 0.0f64;
        for k in (0..g.cells()).filter(|&k| g.is_fluid(k)) {
            let exact = bg.cooling(k) - c.gamma;
            let linear = c.a * f.n[k] + c.b * f.t[k];
            let size = (f.t[k] / c.t0).abs() + (f.n[k] / c.n0).abs();
            let terms = (c.a * f.n[k]).abs() + (c.b * f.t[k]).abs();
            assert!(
                (exact - linear).abs() <= size * terms + 1e-12,
                "cell {k}: ζT − Γ = {exact}, linear {linear}, layer {size}, δn {}, δT {}",
                f.n[k],
                f.t[k]
            );
            largest = largest.max(linear.abs() / c.gamma);
        }
        assert!(largest > 0.1, "the layer's first order reaches {largest}");
    }
}
