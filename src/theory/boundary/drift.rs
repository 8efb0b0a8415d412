//! The fluid's centre-of-mass drift past the fixed intruders
//! (docs/model.md, section 11, "The centre-of-mass drift's share of the
//! force").
//!
//! The bath's kicks do not conserve momentum. The fluid's mean velocity U
//! takes Γ/N per component and unit time from them: the bath noise's
//! uniform part, independent on every face at Γ/n0, summed over the box.
//! The internal noise is the divergence of a stress and has no uniform
//! part. The intruders take that momentum out through their drag,
//! N m dU/dt = −ζ U. In the stationary state this gives
//! ⟨U_i²⟩ = Γ/(2 m ζ_i) along each axis. The pair is mirror-symmetric
//! about its line of centres, so the drag tensor is diagonal, with ζ_x
//! along the line and ζ_y across it.
//!
//! The engines' `drift_energy` is ½ m (⟨U_x²⟩ + ⟨U_y²⟩) a grain:
//! (Γ/4)(1/ζ_x + 1/ζ_y). Each ζ_i is the grid's steady response to a
//! uniform acceleration g of the fluid along i: the force put in,
//! M g, over the mean velocity of the fluid's mass. That is the
//! force-free steady solve of [`super::mean`], whose Stokes drag the tests
//! there check against Sangani and Acrivos. The drag is the wall
//! condition's fingerprint, so the measured drift energy tells which wall
//! the hard, smooth intruders are.

use super::Setup;
use super::grid::Grid;
use super::langevin::{Coefficients, Wall};
use super::mean::{ForceForm, STEADY_ITERATIONS, Stress, steady};
use super::operator::Fields;
use crate::error::Result;
use crate::theory::hydro::Hydrodynamics;

/// The steady solves reach 10⁻⁹ of the source.
const TOLERANCE: f64 = 1e-9;

/// The pair's drag and the drift energy it allows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drift {
    /// Drag coefficient along the line of centres (m/t0): force on the
    /// fluid over its centre-of-mass velocity.
    pub drag_x: f64,
    /// Drag coefficient across it (m/t0).
    pub drag_y: f64,
    /// ½ m ⟨U²⟩ a grain (e0), the engines' `drift_energy`.
    pub energy: f64,
}

/// The drag of `setup`'s pair on a grid of spacing `h` with `wall`, and the
/// drift energy the bath of `hydro` drives against it.
pub fn drift(hydro: &Hydrodynamics, setup: &Setup, h: f64, wall: Wall) -> Result<Drift> {
    Ok(share(hydro, setup, h, wall, false)?.drift)
}

/// The drift's share of the force, quasi-static: the drift and F12·D/T0
/// of its flow's Reynolds stress.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriftShare {
    /// The drag and the drift energy.
    pub drift: Drift,
    /// F12·D/T0 of the drift along the line of centres.
    pub along: f64,
    /// F12·D/T0 of the drift across it.
    pub across: f64,
    /// The two together.
    pub force: f64,
}

impl DriftShare {
    /// ζ_x, ζ_y (m/t0), the drift energy (e0 a grain), and the share
    /// along, across and together: the columns of `casimir theory drift`
    /// and of Python's `casimir.theory.drift`, in their order.
    pub fn columns(&self) -> [f64; 6] {
        [
            self.drift.drag_x,
            self.drift.drag_y,
            self.drift.energy,
            self.along,
            self.across,
            self.force,
        ]
    }
}

/// The drift's quasi-static share of F12·D/T0 for `setup`'s pair (grid
/// spacing `h`, `wall`), and the drift itself.
///
/// The drift turns over in N m/ζ, some 200 t0 at L = 60 d, slower than the
/// flow round the discs settles, so at each instant the fluid carries the
/// steady flow of the drift's velocity U: U_x φ_x + U_y φ_y, with φ_i the
/// steady response to a uniform push along i scaled to a unit mean
/// velocity. Its Reynolds stress, averaged with ⟨U_i²⟩ = Γ/(2 m ζ_i) and
/// ⟨U_x U_y⟩ = 0, is n0 Σ_i ⟨U_i²⟩ φ_i φ_i. The mean state's momentum
/// balance turns that stress into a force ([`ForceForm`]) as it does the
/// sampled Reynolds stress of [`super::balance`]: this is the part of the
/// sampled balance's force that the drift's slow, uniform flow carries,
/// without the sampling error. (The drag's force on each disc is linear in
/// U and averages out; the share is second order in U, the flow's inertia
/// round the pair.)
pub fn drift_share(hydro: &Hydrodynamics, setup: &Setup, h: f64, wall: Wall) -> Result<DriftShare> {
    share(hydro, setup, h, wall, true)
}

/// The drift and, when `with_force`, its share of the force.
fn share(
    hydro: &Hydrodynamics,
    setup: &Setup,
    h: f64,
    wall: Wall,
    with_force: bool,
) -> Result<DriftShare> {
    let (grid, coef, drift, [flow_x, flow_y]) = unit_flows(hydro, setup, h, wall)?;
    let (drag_x, drag_y) = (drift.drag_x, drift.drag_y);
    if !with_force {
        return Ok(DriftShare {
            drift,
            along: f64::NAN,
            across: f64::NAN,
            force: f64::NAN,
        });
    }
    let form = ForceForm::new(&grid, &coef, setup.diameter)?;
    let part = |phi: &Fields, drag: f64| {
        let mut sigma = Stress::zeros(grid.cells());
        sigma.add_reynolds(&grid, coef.n0, phi, coef.gamma / (2.0 * drag));
        form.force(&grid, &sigma)
    };
    let (along, across) = (part(&flow_x, drag_x), part(&flow_y, drag_y));
    Ok(DriftShare {
        drift,
        along,
        across,
        force: along + across,
    })
}

/// The grid and coefficients of `setup`'s pair, its drag and drift, and the
/// steady Stokes flows of unit mean velocity along x and y, φ_x and φ_y.
pub(super) fn unit_flows(
    hydro: &Hydrodynamics,
    setup: &Setup,
    h: f64,
    wall: Wall,
) -> Result<(Grid, Coefficients, Drift, [Fields; 2])> {
    setup.check_wall(h, wall)?;
    let l = setup.box_size;
    let grid = Grid::with_boundary(l, l, h, &setup.obstacles(), wall.boundary())?;
    let coef = Coefficients::of(hydro, wall);
    let (drag_x, flow_x) = flow(&grid, &coef, Axis::X)?;
    let (drag_y, flow_y) = flow(&grid, &coef, Axis::Y)?;
    let energy = 0.25 * coef.gamma * (1.0 / drag_x + 1.0 / drag_y);
    let drift = Drift {
        drag_x,
        drag_y,
        energy,
    };
    Ok((grid, coef, drift, [flow_x, flow_y]))
}

#[derive(Clone, Copy)]
enum Axis {
    X,
    Y,
}

/// ζ along `axis`: a unit acceleration of the fluid, √a on each face in the
/// face variables w = √a u (a face's mass is a h² n0), puts in the force
/// n0 h² Σa; the fluid's mean velocity is Σ√a w / Σa.
#[cfg(test)]
fn drag(grid: &Grid, coef: &Coefficients, axis: Axis) -> Result<f64> {
    Ok(flow(grid, coef, axis)?.0)
}

/// ζ along `axis` ([`drag`]) and the steady flow of a unit mean velocity
/// along it.
fn flow(grid: &Grid, coef: &Coefficients, axis: Axis) -> Result<(f64, Fields)> {
    let apertures = match axis {
        Axis::X => &grid.aperture_x,
        Axis::Y => &grid.aperture_y,
    };
    let mut source = Fields::zeros(grid.cells());
    let push = match axis {
        Axis::X => &mut source.ux,
        Axis::Y => &mut source.uy,
    };
    for (s, a) in push.iter_mut().zip(apertures) {
        *s = a.sqrt();
    }
    let x = steady(grid, coef, &source, TOLERANCE, STEADY_ITERATIONS)?;
    let w = match axis {
        Axis::X => &x.ux,
        Axis::Y => &x.uy,
    };
    let mass: f64 = apertures.iter().sum();
    let momentum: f64 = apertures.iter().zip(w).map(|(a, w)| a.sqrt() * w).sum();
    let h2 = grid.h * grid.h;
    let mean = momentum / mass;
    Ok((coef.n0 * h2 * mass / mean, x.scaled(1.0 / mean)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::theory::boundary::Shape;
    use crate::theory::boundary::grid::Obstacle;
    use crate::theory::meanfield::HomogeneousState;

    fn hydro() -> Hydrodynamics {
        Hydrodynamics::new(HomogeneousState::driven(0.366, 0.8, 1.0))
    }

    /// One no-slip disc of radius 4.5 d in a periodic 40 d box is a square
    /// array. Its drag per centre-of-mass velocity is 4πη(1 − c)/K, with
    /// Sangani and Acrivos's K = (−½ ln c − 0.738 + c − 0.887c²)/(1 − c)
    /// (Int. J. Multiphase Flow 8, 193 (1982); U the mean over the whole
    /// cell, the force on the fluid alone, as in the tests of
    /// [`super::super::mean`]). The staircase converges on it to first
    /// order in h: within 3% at h = 0.5 d and closer than at h = 1 d (its
    /// disc's area, which sets the fluid's mass here, is itself off by
    /// O(h)). The drag is the same along x and y, whose grids are mirror
    /// images.
    #[test]
    fn a_square_array_of_discs_drags_as_sangani_and_acrivos_say() {
        let hydro = hydro();
        let coef = Coefficients::of(&hydro, Wall::NoSlip);
        let (l, a) = (40.0, 4.5);
        let disc = Obstacle::Disc {
            x: l / 2.0,
            y: l / 2.0,
            radius: a,
        };
        let c = std::f64::consts::PI * a * a / (l * l);
        let k = (-0.5 * c.ln() - 0.738 + c - 0.887 * c * c) / (1.0 - c);
        let want = 4.0 * std::f64::consts::PI * coef.eta * (1.0 - c) / k;
        let drags = [1.0, 0.5].map(|h| {
            let grid = Grid::new(l, l, h, &[disc]).unwrap();
            (
                drag(&grid, &coef, Axis::X).unwrap(),
                drag(&grid, &coef, Axis::Y).unwrap(),
            )
        });
        let [(coarse, _), (zx, zy)] = drags;
        assert!(
            (zx / zy - 1.0).abs() < 1e-6,
            "drag {zx} along x, {zy} along y"
        );
        assert!(
            (zx / want - 1.0).abs() < 0.03 && (zx - want).abs() < (coarse - want).abs(),
            "drag {coarse} (h = 1 d), {zx} (h = 0.5 d) against Sangani and Acrivos's {want}"
        );
    }

    /// The pair's drag is smaller along its line of centres, where each
    /// disc shelters in the other's wake, than across it. Both fall, and
    /// the drift energy rises, from no slip to free slip.
    #[test]
    fn the_pair_drags_less_along_its_line_and_with_free_slip() {
        let hydro = hydro();
        let setup = Setup {
            box_size: 30.0,
            diameter: 8.0,
            separation: 12.0,
            shape: Shape::Discs,
        };
        let no = drift(&hydro, &setup, 1.0, Wall::NoSlip).unwrap();
        let free = drift(&hydro, &setup, 1.0, Wall::FreeSlip).unwrap();
        assert!(
            no.drag_x < no.drag_y && free.drag_x < free.drag_y,
            "{no:?}, {free:?}"
        );
        assert!(free.drag_x < no.drag_x && free.drag_y < no.drag_y && free.energy > no.energy);
    }

    /// The force table's pairs (L = 60 d, D = 8 d) with elastic walls, the
    /// like-for-like of an adiabatic wall. The exact engine's drift energy
    /// is 0.0649 ± 0.0016 e0 at R = 12 d and 0.0578 ± 0.0014 e0 at
    /// R = 20 d (docs/figures/plane-l60-r{12,20}-elastic.json; 7 000
    /// windows). It lies between the two walls' Stokes drags: above no
    /// slip's (h = 0.5 d: 0.0638 and 0.0516) and below free slip's (cut
    /// cells, h = 1 d: 0.0923 and 0.0766; at h = 0.5 d BiCGSTAB does not
    /// converge here). It is nearer no slip, within a third of the way to free
    /// slip. That reading of the walls holds for the Stokes drag alone:
    /// with the drift flow's inertia the measured drift is the free-slip
    /// wall's ([`super::super::inertia`]'s test
    /// `the_measured_drift_energy_is_the_free_slip_walls_with_inertia`).
    #[test]
    fn the_measured_drift_energy_lies_between_no_slip_and_free_slip_nearer_no_slip() {
        let hydro = hydro();
        for (r, measured) in [(12.0, 0.0649), (20.0, 0.0578)] {
            let setup = Setup {
                box_size: 60.0,
                diameter: 8.0,
                separation: r,
                shape: Shape::Discs,
            };
            let no = drift(&hydro, &setup, 0.5, Wall::NoSlip).unwrap();
            let coarse = drift(&hydro, &setup, 1.0, Wall::NoSlip).unwrap();
            let free = drift(&hydro, &setup, 1.0, Wall::FreeSlip).unwrap();
            println!(
                "R = {r} d: no slip h = 1 d {coarse:?}; h = 0.5 d {no:?}; free slip h = 1 d {free:?}; measured {measured}"
            );
            let way = (measured - no.energy) / (free.energy - no.energy);
            assert!(
                (0.0..1.0 / 3.0).contains(&way),
                "R = {r} d: the measured {measured} e0 is {way:.2} of the way from no slip ({}) to free slip ({})",
                no.energy,
                free.energy
            );
        }
    }

    /// The drift the grid's own stochastic equations make: sampled with
    /// the bath's noise alone, the centre-of-mass velocity of a fluid
    /// round one no-slip disc in a periodic 16 d box has
    /// ⟨U_x²⟩ = ⟨U_y²⟩ = Γ/(2 m ζ), with ζ this module's steady drag: the
    /// fluctuation–dissipation balance the drift energy rests on. Sampled
    /// over 24 000 t0 (some 2 000 relaxation times N m/ζ), within 4
    /// batch errors (about 10%). A noise of the wrong size on the faces,
    /// or a drag with the wrong mass, fails it.
    #[test]
    fn the_sampled_drift_has_the_energy_the_drag_allows() {
        use super::super::langevin::Integrator;
        use super::super::uniform::UniformMode;
        use crate::theory::boundary::sampled::Estimate;
        let hydro = hydro();
        let coef = Coefficients::of(&hydro, Wall::NoSlip);
        let bath = Coefficients {
            noise: coef.noise.part(true),
            ..coef
        };
        let l = 16.0;
        let disc = Obstacle::Disc {
            x: l / 2.0,
            y: l / 2.0,
            radius: 3.5,
        };
        let grid = Grid::new(l, l, 1.0, &[disc]).unwrap();
        let zeta = drag(&grid, &coef, Axis::X).unwrap();
        let want = coef.gamma / (2.0 * zeta);
        let dt = bath.stable_time_step(grid.h);
        let mode = UniformMode::of(&grid);
        let mut it = Integrator::new(grid, bath, dt, 2026, 0);
        let every = (1.0 / dt).round() as usize;
        let (warm, batches, per_batch) = (200, 24, 1000);
        for _ in 0..warm * every {
            it.step();
        }
        let means: Vec<f64> = (0..batches)
            .map(|_| {
                let mut sum = 0.0;
                for _ in 0..per_batch {
                    for _ in 0..every {
                        it.step();
                    }
                    let (ux, uy) = mode.velocity(&it.fields);
                    sum += 0.5 * (ux * ux + uy * uy);
                }
                sum / per_batch as f64
            })
            .collect();
        let got = Estimate::of(&means);
        println!("⟨U²⟩ per axis {got:?} against Γ/(2ζ) = {want} (ζ = {zeta} m/t0)");
        assert!(
            (got.mean - want).abs() < 4.0 * got.stderr && got.stderr < 0.05 * want,
            "sampled ⟨U_i²⟩ = {} ± {} d²/t0², Γ/(2ζ) = {want}",
            got.mean,
            got.stderr
        );
    }

    /// With the intruders L/2 apart the box is symmetric under a shift
    /// by L/2 and a mirror, which exchange them: F12 vanishes, so the
    /// drift's share must vanish along and across the line, on a staircase
    /// and on cut cells (to 10⁻⁹ of the share of the same pair 12 d
    /// apart). A flow or a stress read on the wrong faces breaks the
    /// symmetry and fails it.
    #[test]
    fn the_drift_carries_no_force_where_the_pair_is_symmetric() {
        let hydro = hydro();
        let pair = |separation| Setup {
            box_size: 30.0,
            diameter: 8.0,
            separation,
            shape: Shape::Discs,
        };
        for wall in [Wall::NoSlip, Wall::FreeSlip] {
            let near = drift_share(&hydro, &pair(12.0), 1.0, wall).unwrap();
            let even = drift_share(&hydro, &pair(15.0), 1.0, wall).unwrap();
            let scale = near.along.abs().max(near.across.abs());
            assert!(
                scale > 0.01 && even.along.abs() < 1e-9 * scale && even.across.abs() < 1e-9 * scale,
                "{wall:?}: 12 d apart {near:?}, L/2 apart {even:?}"
            );
        }
    }

    /// The quasi-static share is the sampled balance's: the advected
    /// free-slip momentum balance of the force table (cut cells,
    /// h = 1 d, L = 60 d, 4 replicas of 4 000 t0, seed 2026, symmetric
    /// control) with `--remove-drift` gave the drift's share
    /// +0.517 ± 0.154, +0.467 ± 0.118, +0.424 ± 0.092 and +0.290 ± 0.058 at
    /// R = 12, 16, 20 and 24 d (docs/model.md, section 11, "The drift in
    /// the theory"; docs/figures/theory-drift-free-l60.csv; 4 060–4 200 s
    /// on 2 threads a pair of separations). The quasi-static share of the
    /// same grid lies within 2
    /// of those errors: the drift turns over slowly enough for its flow to
    /// be the steady one.
    #[test]
    fn documented_drift_share_is_the_quasi_static_one() {
        let hydro = hydro();
        for (r, sampled, stderr) in [
            (12.0, 0.517, 0.154),
            (16.0, 0.467, 0.118),
            (20.0, 0.424, 0.092),
            (24.0, 0.290, 0.058),
        ] {
            let setup = Setup {
                box_size: 60.0,
                diameter: 8.0,
                separation: r,
                shape: Shape::Discs,
            };
            let s = drift_share(&hydro, &setup, 1.0, Wall::FreeSlip).unwrap();
            assert!(
                (s.force - sampled).abs() < 2.0 * stderr,
                "R = {r} d: quasi-static {s:?} against the sampled {sampled} ± {stderr}"
            );
        }
    }
}
