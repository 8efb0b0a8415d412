//! The force with the intruders as real boundaries (docs/model.md,
//! section 11).
//!
//! The k-sum of [`super::force`] treats the gap between the intruders and
//! the fluid outside as two independent periodic rectangles. Here the same
//! linearised fluctuating hydrodynamics (the drift and noise of
//! [`super::hydro`]) is solved in the real geometry: the periodic L × L box
//! on a staggered grid ([`grid`], [`operator`]), with the intruders as
//! solid discs whose surface carries no flux of mass or heat and, by
//! default, no slip ([`langevin::Wall`]). The force on each intruder is
//! the sum over its surface of the mean second-order pressure,
//!
//!   F_x = ∮ [p0 + ½ p_nn ⟨δn²⟩ + p_nT ⟨δn δT⟩] n_x dS,
//!
//! (p_TT = 0 for both kernels of [`super::force::PressureKernel`]; the
//! uniform p0 cancels on a closed surface), read off the grid as the
//! pressure of each fluid cell on its faces to the solid.
//!
//! The covariances at the wall cells come from the adjoint integrals of
//! [`adjoint`], exact up to quadrature ([`force`]). That force reads the
//! fluctuations' pressure against a uniform mean state; [`mean`] lets the
//! mean state balance momentum to second order, which cancels every
//! isotropic stress and leaves the Reynolds stress's anisotropy. The sampled solution
//! ([`sampled`], integrating the stochastic equations of [`langevin`]) and
//! the exact sum over the modes of a grid without walls ([`discrete`]) are
//! their twins in the tests.

pub mod adjoint;
pub mod advection;
pub mod background;
pub mod balance;
pub mod cut;
pub mod discrete;
pub mod drift;
pub mod grid;
pub mod inertia;
pub mod knudsen;
pub mod krylov;
pub mod langevin;
pub mod layered;
pub mod mean;
pub mod operator;
pub mod sampled;
pub mod stress;
pub mod thermal;
pub mod uniform;

pub use balance::Control;
pub use langevin::Wall;
pub use sampled::{Batch, Estimate, Samples, simulate};

use self::grid::{Grid, Obstacle};
use self::langevin::Coefficients;
use super::force::PressureKernel;
use super::hydro::{self, Hydrodynamics};
use crate::error::{Error, Result};

/// How the theory is solved. Spacing, wall, horizon, time step and
/// threads serve both solutions; equilibration, duration, sampling,
/// replicas, batches and seed only the sampled one ([`simulate`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Grid spacing h (d). The grid's shortest wave, 2h, is the k-sum's
    /// cutoff 2π/k_c at h = 0.5 d. The staircase wall makes the force
    /// converge to first order in h (20% from h = 1 to 0.5 d at R = 12 d,
    /// docs/model.md), and the slip staircase converges on no slip, not on
    /// free slip (docs/model.md, "The staircase is not free slip").
    pub spacing: f64,
    /// Time step (t0); `None`: [`Coefficients::stable_time_step`] for
    /// the sampled solution, [`ADJOINT_STEP`] times it for the adjoint.
    pub time_step: Option<f64>,
    /// Equilibration of each replica from rest (t0); `None`: four times
    /// the slowest shear relaxation time of the box, L²/(4π²ν_s).
    pub equilibration: Option<f64>,
    /// Sampled time of each replica after equilibration (t0).
    pub duration: f64,
    /// Interval between samples (t0).
    pub sample_every: f64,
    /// Independent replicas.
    pub replicas: usize,
    /// Batches each replica's samples are cut into for the error.
    pub batches: usize,
    /// Seed of the noise.
    pub seed: u64,
    /// Velocity condition on the intruders.
    pub wall: Wall,
    /// Horizon of the adjoint integrals (t0); `None`:
    /// [`HORIZON_RELAXATION_TIMES`] slowest shear relaxation times.
    pub horizon: Option<f64>,
    /// Threads the wall cells (adjoint) or the replicas (sampled) run on.
    pub threads: usize,
    /// The control variate of the sampled momentum balance.
    pub control: Control,
    /// Whether the sampled momentum balance lets the bath's flow advect
    /// its own momentum ([`advection`]); the internal noise's local
    /// fluctuations stay linear, their advection being in the transport
    /// coefficients.
    pub advection: bool,
    /// The intruders' heat sink: when set, the momentum balance samples
    /// the bath's part a second time with its fluctuations on the cold
    /// layers' local coefficients ([`layered`]), in lockstep with the
    /// adiabatic one on the same noise, so that the layers' shift of the
    /// force is known better than either force.
    pub layers: Option<thermal::Sink>,
    /// Whether the momentum balance samples both parts a second time with
    /// the fluid's centre-of-mass velocity removed after every step
    /// ([`uniform`], the twin of the engines' `bath.remove_drift`), in
    /// lockstep with the plain ones on the same noise, so that the drift's
    /// share of the force is known better than either force. Not with
    /// `layers`.
    pub remove_drift: bool,
}

impl Settings {
    /// The settings of the internal noise's part of the momentum balance
    /// beside these of the bath's: half the duration on 2 replicas (its
    /// sampling error is a third of the bath's for the same time).
    pub fn internal_part(&self) -> Settings {
        Settings {
            duration: 0.5 * self.duration,
            replicas: 2,
            ..*self
        }
    }
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            spacing: 1.0,
            time_step: None,
            equilibration: None,
            duration: 3000.0,
            sample_every: 0.5,
            replicas: 4,
            batches: 8,
            seed: 2026,
            wall: Wall::NoSlip,
            horizon: None,
            threads: 1,
            control: Control::Symmetric,
            advection: false,
            layers: None,
            remove_drift: false,
        }
    }
}

/// The intruders' shape in the boundary theory.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Shape {
    /// Discs that exclude grain centres within (D + d)/2: the simulated
    /// intruders.
    #[default]
    Discs,
    /// Squares of side D: the plates of height b = D that the k-sum's
    /// rectangles stand for.
    Squares,
}

/// Two intruders of diameter D, centres R apart along x, in an L × L box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setup {
    /// Box side L (d).
    pub box_size: f64,
    /// Intruder diameter D (d).
    pub diameter: f64,
    /// Centre separation R (d).
    pub separation: f64,
    /// Their shape.
    pub shape: Shape,
}

impl Setup {
    /// The two obstacles, left one first, centred on the box's midline.
    pub fn obstacles(&self) -> [Obstacle; 2] {
        let (l, r, d) = (self.box_size, self.separation, self.diameter);
        let y = 0.5 * l;
        let xs = [0.5 * (l - r), 0.5 * (l + r)];
        xs.map(|x| match self.shape {
            Shape::Discs => Obstacle::Disc {
                x,
                y,
                radius: 0.5 * (d + 1.0),
            },
            Shape::Squares => Obstacle::Square {
                x,
                y,
                half: 0.5 * d,
            },
        })
    }

    /// Checks the geometry against the grid: the intruders must not touch
    /// and their centres must sit on grid lines or cell centres (R/h and
    /// L/h whole numbers), so that each is mirror-symmetric on the grid
    /// and the grid's local fluctuations cancel on its two sides.
    pub fn check(&self, h: f64) -> Result<()> {
        let (l, r, d) = (self.box_size, self.separation, self.diameter);
        let reach = match self.shape {
            Shape::Discs => d + 1.0,
            Shape::Squares => d,
        };
        if !(r > reach && r < l - reach) {
            return Err(Error::input(
                "separation",
                format!(
                    "must leave fluid between the intruders on both sides: in ({reach}, {}) d, got {r}",
                    l - reach
                ),
            ));
        }
        if !on_grid(r, h) || !on_grid(l, h) {
            return Err(Error::input(
                "separation",
                format!("R = {r} d and L = {l} d must be whole numbers of grid spacings h = {h} d"),
            ));
        }
        Ok(())
    }

    /// [`Setup::check`], and for a cut-cell wall two cells across each gap
    /// between the intruders' surfaces: in a gap one cell wide every
    /// normal strain needs a closed face and is left out, so the flow
    /// through it is not damped, and the steady solves diverge (seen at
    /// L = 60 d, D = 10 d, R = 12 d, h = 1 d).
    fn check_wall(&self, h: f64, wall: Wall) -> Result<()> {
        self.check(h)?;
        if wall.boundary() != grid::Boundary::Cut {
            return Ok(());
        }
        let reach = match self.shape {
            Shape::Discs => self.diameter + 1.0,
            Shape::Squares => self.diameter,
        };
        let gap = (self.separation - reach).min(self.box_size - self.separation - reach);
        if gap < 2.0 * h - 1e-9 {
            return Err(Error::input(
                "separation",
                format!(
                    "{} needs two grid cells across each gap between the intruders' surfaces: the narrower is {gap} d at h = {h} d (take a larger R or a smaller spacing)",
                    wall.name()
                ),
            ));
        }
        Ok(())
    }
}

/// `f(k, &items[k])` for every item, on up to `threads` scoped threads
/// each taking a contiguous run of items; results in item order, so they
/// do not depend on the thread count. (The theory sits beside
/// crate::parallel, not above it, so it keeps this small map of its own.)
fn map_on_threads<T: Sync, R: Send + Default>(
    threads: usize,
    items: &[T],
    f: impl Fn(usize, &T) -> R + Sync,
) -> Vec<R> {
    let mut out: Vec<R> = items.iter().map(|_| R::default()).collect();
    let size = items.len().div_ceil(threads.max(1)).max(1);
    std::thread::scope(|s| {
        for (c, (slots, chunk)) in out.chunks_mut(size).zip(items.chunks(size)).enumerate() {
            let f = &f;
            s.spawn(move || {
                for (i, (slot, item)) in slots.iter_mut().zip(chunk).enumerate() {
                    *slot = f(c * size + i, item);
                }
            });
        }
    });
    out
}

/// Whether `x` (d) is a whole number of grid spacings `h` (to 10⁻⁹ of a
/// spacing): what box sides and separations must be.
pub fn on_grid(x: f64, h: f64) -> bool {
    (x / h - (x / h).round()).abs() < 1e-9
}

/// The cost of a solution.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Cost {
    /// Grid cells.
    pub cells: usize,
    /// Time step (t0).
    pub time_step: f64,
    /// Steps of each replica, equilibration included.
    pub steps: usize,
    /// Wall-clock seconds of the whole solution.
    pub seconds: f64,
}

/// F·D/T0 of the boundary theory for both pressure kernels, and its two
/// parts (elastic, Enskog).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct BoundaryForce {
    /// With Henderson's elastic kernel.
    pub elastic: f64,
    /// With the Enskog kernel.
    pub enskog: f64,
    /// The part of the bath's noise.
    pub bath: [f64; 2],
    /// The part of the internal (Landau–Lifshitz) noise.
    pub internal: [f64; 2],
    /// What it cost (steps: of each adjoint integral).
    pub cost: Cost,
    /// Wall cells integrated (the upper half of one intruder's).
    pub wall_cells: usize,
}

impl BoundaryForce {
    /// F·D/T0 of `kernel`.
    pub fn of(&self, kernel: PressureKernel) -> f64 {
        match kernel {
            PressureKernel::Elastic => self.elastic,
            PressureKernel::Enskog => self.enskog,
        }
    }
}

/// The reduced force F·D/T0 of each kernel, K_nn S_nn + K_nT S_nT with
/// K_nn = T0 𝓗2 and K_nT = 𝓗1, from wall sums (S_nn, S_nT) (d⁻³, e0 d⁻¹).
fn reduced(hydro: &Hydrodynamics, diameter: f64, nn: f64, nt: f64) -> [f64; 2] {
    let st = &hydro.state;
    let (n, a, t0) = (st.density, st.restitution, st.temperature);
    PressureKernel::ALL.map(|k| (t0 * k.h2(n, a) * nn + k.h1(n, a) * nt) * diameter / t0)
}

/// Horizon of the adjoint integrals in units of the slowest shear
/// relaxation time L²/(4π²ν_s): the bath's covariance is built by the
/// box's slowest modes, whose share left beyond 6 of those times is
/// e^{−12} ≈ 6·10⁻⁶ of it. The internal noise's part has converged to
/// 10⁻⁶ by 10 t0 (docs/model.md).
pub const HORIZON_RELAXATION_TIMES: f64 = 6.0;

/// The boundary theory's force between the two intruders of `setup`.
///
/// The covariance at each fluid cell next to the right intruder is
/// integrated exactly by the adjoint equations ([`adjoint`]); the left
/// intruder is the mirror image of the right one across x = L/2 (so
/// F12 = F2), and each is symmetric about y = L/2, so the upper half's
/// cells are counted twice. The covariance is linear in the noise, so the
/// parts of the bath and of the internal noise come out of the same
/// integrals.
pub fn force(hydro: &Hydrodynamics, setup: &Setup, settings: &Settings) -> Result<BoundaryForce> {
    setup.check(settings.spacing)?;
    if settings.wall.boundary() == grid::Boundary::Cut {
        // The uniform-mean wall sum reads the staircase's x-facing walls.
        return Err(Error::input(
            "wall",
            format!(
                "{} (cut cells) is solved by the momentum balance alone (--method momentum)",
                settings.wall.name()
            ),
        ));
    }
    let l = setup.box_size;
    let grid = Grid::with_boundary(
        l,
        l,
        settings.spacing,
        &setup.obstacles(),
        settings.wall.boundary(),
    )?;
    let start = std::time::Instant::now();
    let coef = Coefficients::of(hydro, settings.wall);
    let dt = settings
        .time_step
        .unwrap_or_else(|| ADJOINT_STEP * coef.stable_time_step(grid.h));
    let horizon = settings.horizon.unwrap_or_else(|| {
        HORIZON_RELAXATION_TIMES * hydro::shear_relaxation_time(&hydro.state, l)
    });
    let noises = [
        adjoint::NoiseForm::with(coef, hydro.noise.part(true)),
        adjoint::NoiseForm::with(coef, hydro.noise.part(false)),
    ];
    let mid = 0.5 * grid.ny as f64 * grid.h;
    let walls: Vec<_> = grid
        .walls
        .iter()
        .filter(|w| w.obstacle == 1 && grid.centre(w.cell).1 > mid - 1e-9 * grid.h)
        .copied()
        .collect();
    let sums: Vec<[(f64, f64); 2]> = map_on_threads(settings.threads, &walls, |_, w| {
        let m = adjoint::cell_moments(&grid, &coef, &noises, w.cell, horizon, dt);
        // A cell on the midline is its own mirror image.
        let on_midline = (grid.centre(w.cell).1 - mid).abs() < 1e-9 * grid.h;
        let copies = if on_midline { 1.0 } else { 2.0 };
        let x = copies * w.sign as f64 * grid.h;
        [(x * m[0].nn, x * m[0].nt), (x * m[1].nn, x * m[1].nt)]
    });
    let total = |i: usize| {
        sums.iter()
            .fold((0.0, 0.0), |a, b| (a.0 + b[i].0, a.1 + b[i].1))
    };
    let (bath, internal) = (total(0), total(1));
    let bath = reduced(hydro, setup.diameter, bath.0, bath.1);
    let internal = reduced(hydro, setup.diameter, internal.0, internal.1);
    Ok(BoundaryForce {
        elastic: bath[0] + internal[0],
        enskog: bath[1] + internal[1],
        bath,
        internal,
        cost: Cost {
            cells: grid.cells(),
            time_step: dt,
            steps: (horizon / dt).ceil() as usize,
            seconds: start.elapsed().as_secs_f64(),
        },
        wall_cells: walls.len(),
    })
}

/// The adjoint's largest step as a multiple of
/// [`Coefficients::stable_time_step`] (which keeps Heun's rates below 1.4;
/// classical Runge–Kutta is stable to 2.78).
pub const ADJOINT_STEP: f64 = 1.4;

#[cfg(test)]
mod tests {
    use super::*;

    /// A cut-cell wall refuses a gap one cell wide between the intruders'
    /// surfaces (R − (D + 1) = 1 d at h = 1 d), naming the separation, and
    /// takes it at h = 0.5 d; the staircase walls take it at either.
    #[test]
    fn a_cut_cell_wall_needs_two_cells_across_the_gap() {
        let setup = Setup {
            box_size: 60.0,
            diameter: 10.0,
            separation: 12.0,
            shape: Shape::Discs,
        };
        match setup.check_wall(1.0, Wall::FreeSlip) {
            Err(Error::Input(e)) => {
                assert_eq!(e.key, "separation");
                assert!(e.to_string().contains("two grid cells"), "{e}");
            }
            other => panic!("expected an input error, got {other:?}"),
        }
        assert!(setup.check_wall(0.5, Wall::FreeSlip).is_ok());
        for wall in [Wall::NoSlip, Wall::Slip] {
            assert!(setup.check_wall(1.0, wall).is_ok());
        }
    }
}
