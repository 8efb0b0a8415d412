//! The drift's share of the force with the flow's inertia kept to all
//! orders (docs/model.md, section 11, "The drift's inertia").
//!
//! [`super::drift::drift_share`] is the first term of an expansion in the
//! drift's velocity U: the Stokes flow U·φ, its Reynolds stress n0 u u, and
//! the mean state's answer to that stress. At the measured drift
//! (|U| ≈ 0.25 d/t0, ν ≈ 1.5 d²/t0) the Reynolds number U R/ν is 2–4 at
//! the separations of the force table and near 10 over the box, so the
//! expansion's later terms are not small. Here, for each U, the steady flow
//! of mean velocity U is solved with its own advection,
//!
//!   0 = J x + g + s(n0 u u),
//!
//! g the uniform push that holds the mean velocity at U, s the momentum
//! source −∇·(u u) of [`Stress::source`], by Picard iteration from the Stokes
//! flow. Its F12·D/T0 is the wall force of the whole state (pressure,
//! viscous stress and n0 u u at the walls). The force is even in U_x and in
//! U_y (the pair's two mirrors), so its mean over the Gaussian drift of
//! [`super::drift`] is a Gauss–Hermite sum over one quadrant.
//!
//! Left out, as in the mean state of [`super::mean`]: the energy equation's
//! nonlinear terms (advection of δT, viscous heating) and the density's
//! weight in the momentum flux (n u u in place of n0 u u). The drift's own
//! statistics stay those of the Stokes drag; [`InertialShare::drag_ratio`]
//! says how far the inertial drag at the rms drift departs from it.

use super::Setup;
use super::drift::{Drift, unit_flows};
use super::grid::Grid;
use super::langevin::{Coefficients, Wall};
use super::mean::{STEADY_ITERATIONS, Stress, steady_from, wall_force};
use super::operator::Fields;
use crate::error::{Error, Result};
use crate::theory::dense::gauss;
use crate::theory::hydro::Hydrodynamics;

/// The steady solves of each Picard step reach 10⁻⁹ of their source.
const TOLERANCE: f64 = 1e-9;

/// The Picard iteration stops when a step changes the flow by less than
/// 10⁻⁷ of its size.
const CONVERGED: f64 = 1e-7;

/// At most this many steps for one drift.
const MAX_STEPS: usize = 400;

/// The Gauss–Hermite rule of the mean over the drift: E f(Z) for a
/// standard normal Z and an even f as Σ w f(z) over the rule's nodes
/// z ≥ 0 (Abramowitz and Stegun, table 25.10, nodes times √2, weights over
/// √π, the two nodes ±z together). The 6-point rule's outer node,
/// 3.3 standard deviations out, is a near-sonic drift whose steady flow
/// the iteration does not reach; its weight is 0.5%.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Hermite {
    /// 3 points, exact to degree 5 (one node at zero).
    Three,
    /// 4 points, exact to degree 7.
    Four,
}

impl Hermite {
    /// The rule's nodes z ≥ 0 and weights.
    pub fn nodes(self) -> &'static [(f64, f64)] {
        match self {
            Hermite::Three => &[(0.0, 2.0 / 3.0), (1.732_050_807_568_877_2, 1.0 / 3.0)],
            Hermite::Four => &[
                (0.741_963_784_302_725_8, 0.908_248_290_463_863_4),
                (2.334_414_218_338_977, 0.091_751_709_536_136_86),
            ],
        }
    }
}

/// One drift's steady flow with its inertia.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InertialFlow {
    /// The drift velocity U (d/t0), along and across the line of centres.
    pub velocity: [f64; 2],
    /// F12·D/T0 of the flow.
    pub force: f64,
    /// The push that holds the mean velocity at U over the Stokes push
    /// ζ_i U_i, per component: the discs' drag with inertia over the
    /// Stokes drag (1 without inertia; NaN where U_i = 0).
    pub drag_ratio: [f64; 2],
    /// Picard steps taken.
    pub steps: usize,
}

/// The drift's share of the force with the flow's inertia.
#[derive(Debug, Clone, PartialEq)]
pub struct InertialShare {
    /// The Stokes drag and the drift energy it allows.
    pub drift: Drift,
    /// F12·D/T0 averaged over the drift whose spread the inertial drag
    /// balances: the inertial share.
    pub force: f64,
    /// ½ m ⟨U²⟩ a grain (e0) of that drift.
    pub energy: f64,
    /// The inertial drag over the Stokes drag there, along and across,
    /// weighted as the drift's energy balance weighs it: ⟨ζ(U) U_i²⟩ over
    /// ζ_i ⟨U_i²⟩.
    pub drag_ratio: [f64; 2],
    /// F12·D/T0 averaged over the Stokes drag's drift, which holds the
    /// flow's shape to blame alone.
    pub force_stokes_drift: f64,
    /// The expansion's first term over the Stokes drag's drift: the
    /// quasi-static share of [`super::drift::drift_share`], evaluated on
    /// this module's flows and wall force.
    pub quasi_static: f64,
    /// Rounds of the drift's spread until the balance held.
    pub rounds: usize,
    /// The flows at the quadrature's nodes, at the balanced spread.
    pub nodes: Vec<InertialFlow>,
}

impl InertialShare {
    /// The share, its drift energy (e0 a grain), the drag ratios along and
    /// across, and the share at the Stokes drag's drift: the columns
    /// `--inertia` adds to `casimir theory drift` (and `hermite` to
    /// Python's `casimir.theory.drift`), in their order.
    pub fn columns(&self) -> [f64; 5] {
        [
            self.force,
            self.energy,
            self.drag_ratio[0],
            self.drag_ratio[1],
            self.force_stokes_drift,
        ]
    }
}

/// The drift's spread stops when a round moves it by less than this.
const SPREAD_CONVERGED: f64 = 1e-3;

/// At most this many rounds of the drift's spread.
const MAX_ROUNDS: usize = 12;

/// The inertial share of the drift for `setup`'s pair (grid spacing `h`,
/// `wall`): the mean of F12·D/T0 over a Gaussian drift by the rule `rule`
/// in each component, each node's flow solved with its advection.
///
/// The drift's spread is the one the inertial drag holds. The bath puts
/// Γ/2 of energy a grain and unit time into each component of U and the
/// drag takes out ⟨F_i U_i⟩ = ⟨ζ_i(U) U_i²⟩, with ζ_i(U) the drag of the
/// flow of mean velocity U; the balance is exact in the stationary state.
/// The drift is taken Gaussian and its two variances set by that balance,
/// round after round from the Stokes drag's Γ/(2ζ_i).
pub fn inertial_drift_share(
    hydro: &Hydrodynamics,
    setup: &Setup,
    h: f64,
    wall: Wall,
    rule: Hermite,
) -> Result<InertialShare> {
    let problem = Problem::new(hydro, setup, h, wall)?;
    let gamma = problem.coef.gamma;
    let drags = [problem.drift.drag_x, problem.drift.drag_y];
    let stokes = drags.map(|z| (gamma / (2.0 * z)).sqrt());
    // The first term is quadratic in U: its mean is its value at the rms
    // drift along each axis.
    let quasi_static =
        problem.stokes_force([stokes[0], 0.0])? + problem.stokes_force([0.0, stokes[1]])?;
    let mut spread = stokes;
    let mut force_stokes_drift = f64::NAN;
    for round in 1..=MAX_ROUNDS {
        let mean = problem.mean_over(spread, rule)?;
        if round == 1 {
            force_stokes_drift = mean.force;
        }
        let next = [0, 1].map(|i| (gamma / (2.0 * drags[i] * mean.drag_ratio[i])).sqrt());
        let moved = (0..2)
            .map(|i| (next[i] / spread[i] - 1.0).abs())
            .fold(0.0, f64::max);
        if moved < SPREAD_CONVERGED {
            return Ok(InertialShare {
                drift: problem.drift,
                force: mean.force,
                energy: 0.5 * (spread[0] * spread[0] + spread[1] * spread[1]),
                drag_ratio: mean.drag_ratio,
                force_stokes_drift,
                quasi_static,
                rounds: round,
                nodes: mean.nodes,
            });
        }
        spread = next;
    }
    Err(Error::Runtime(format!(
        "the drift's spread under its inertial drag did not settle in {MAX_ROUNDS} rounds"
    )))
}

/// The means over one Gaussian drift.
struct DriftMean {
    force: f64,
    drag_ratio: [f64; 2],
    nodes: Vec<InertialFlow>,
}

/// F12·D/T0 of the steady flow of mean velocity `velocity` (d/t0) past
/// `setup`'s pair with its inertia: one node of [`inertial_drift_share`].
pub fn inertial_flow(
    hydro: &Hydrodynamics,
    setup: &Setup,
    h: f64,
    wall: Wall,
    velocity: [f64; 2],
) -> Result<InertialFlow> {
    Problem::new(hydro, setup, h, wall)?.solve(velocity)
}

/// The grid, the unit Stokes flows and the force's scale of one pair.
struct Problem {
    grid: Grid,
    coef: Coefficients,
    drift: Drift,
    /// φ_x, φ_y: the Stokes flows of unit mean velocity.
    unit: [Fields; 2],
    /// F12·D/T0 per unit wall force difference: D/(2 T0).
    reduce: f64,
}

impl Problem {
    fn new(hydro: &Hydrodynamics, setup: &Setup, h: f64, wall: Wall) -> Result<Self> {
        let (grid, coef, drift, unit) = unit_flows(hydro, setup, h, wall)?;
        Ok(Problem {
            reduce: 0.5 * setup.diameter / coef.t0,
            grid,
            coef,
            drift,
            unit,
        })
    }

    /// F12·D/T0 and the energy-weighted drag ratios averaged over the
    /// Gaussian drift of standard deviations `spread` (d/t0) by `rule`.
    fn mean_over(&self, spread: [f64; 2], rule: Hermite) -> Result<DriftMean> {
        let mut nodes = Vec::new();
        let mut force = 0.0;
        // ⟨r_i U_i²⟩ and ⟨U_i²⟩ over the rule.
        let (mut dissipated, mut energy) = ([0.0; 2], [0.0; 2]);
        for &(zx, wx) in rule.nodes() {
            for &(zy, wy) in rule.nodes() {
                if zx == 0.0 && zy == 0.0 {
                    continue; // no drift, no force
                }
                let flow = self.solve([zx * spread[0], zy * spread[1]])?;
                force += wx * wy * flow.force;
                for i in 0..2 {
                    let u2 = flow.velocity[i] * flow.velocity[i];
                    if u2 > 0.0 {
                        dissipated[i] += wx * wy * flow.drag_ratio[i] * u2;
                        energy[i] += wx * wy * u2;
                    }
                }
                nodes.push(flow);
            }
        }
        Ok(DriftMean {
            force,
            drag_ratio: [0, 1].map(|i| dissipated[i] / energy[i]),
            nodes,
        })
    }

    /// The mean velocity (mass-weighted, d/t0) of `x` along x and y.
    fn mean_velocity(&self, x: &Fields) -> [f64; 2] {
        let g = &self.grid;
        let mean = |a: &[f64], w: &[f64]| {
            let mass: f64 = a.iter().sum();
            a.iter().zip(w).map(|(a, w)| a.sqrt() * w).sum::<f64>() / mass
        };
        [mean(&g.aperture_x, &x.ux), mean(&g.aperture_y, &x.uy)]
    }

    /// n0 u u of `x`.
    fn reynolds(&self, x: &Fields) -> Stress {
        let mut sigma = Stress::zeros(self.grid.cells());
        sigma.add_reynolds(&self.grid, self.coef.n0, x, 1.0);
        sigma
    }

    /// F12·D/T0 of the state `x` under the stress `sigma`.
    fn force(&self, x: &Fields, sigma: &Stress) -> f64 {
        let (g, c) = (&self.grid, &self.coef);
        self.reduce * (wall_force(g, c, x, sigma, 1) - wall_force(g, c, x, sigma, 0))
    }

    /// U·φ.
    fn stokes(&self, velocity: [f64; 2]) -> Fields {
        let mut x = self.unit[0].scaled(velocity[0]);
        x.axpy(velocity[1], &self.unit[1]);
        x
    }

    /// The expansion's first term at `velocity`: the Stokes flow's
    /// Reynolds stress through the mean state, its response solved once.
    fn stokes_force(&self, velocity: [f64; 2]) -> Result<f64> {
        let x = self.stokes(velocity);
        let sigma = self.reynolds(&x);
        let (mut second, _) = self.answer(&sigma, &mut None)?;
        second.axpy(1.0, &x);
        Ok(self.force(&second, &sigma))
    }

    /// The mean state's steady answer to the source of `sigma`, its mean
    /// velocity m taken out again by the unit flows (a push of −ζ m), and m.
    /// The steady solve starts from `last`, the previous answer of the same
    /// iteration (none at its first step), and leaves its own there.
    fn answer(&self, sigma: &Stress, last: &mut Option<Fields>) -> Result<(Fields, [f64; 2])> {
        let g = &self.grid;
        let raw = steady_from(
            g,
            &self.coef,
            &sigma.source(g, self.coef.n0),
            last.as_ref(),
            TOLERANCE,
            STEADY_ITERATIONS,
        )?;
        let m = self.mean_velocity(&raw);
        let mut x = raw.clone();
        x.axpy(-m[0], &self.unit[0]);
        x.axpy(-m[1], &self.unit[1]);
        *last = Some(raw);
        Ok((x, m))
    }

    /// The steady flow of mean velocity `velocity` with its advection: the
    /// fixed point x = U·φ + answer(n0 u u of x), from the Stokes flow.
    /// Plain Picard steps diverge once U R/ν passes a few; Anderson's
    /// mixing of the last [`MEMORY`] steps (Walker and Ni, SIAM J. Numer.
    /// Anal. 49, 1715 (2011)) converges at every node of the drift.
    fn solve(&self, velocity: [f64; 2]) -> Result<InertialFlow> {
        Ok(self.solve_state(velocity)?.1)
    }

    /// [`Self::solve`] and the flow itself.
    fn solve_state(&self, velocity: [f64; 2]) -> Result<(Fields, InertialFlow)> {
        let base = self.stokes(velocity);
        let size = base.dot(&base).sqrt().max(f64::MIN_POSITIVE);
        // Each step's steady solve starts from the last one's answer: the
        // sources converge with the iteration, so its later solves start
        // near their answers.
        let mut last = None;
        let mut map = |x: &Fields| -> Result<(Fields, [f64; 2])> {
            let (mut next, m) = self.answer(&self.reynolds(x), &mut last)?;
            next.axpy(1.0, &base);
            next.axpy(-1.0, x);
            Ok((next, m))
        };
        let mut mixing = Anderson::new(MEMORY);
        let mut x = base.clone();
        for step in 1..=MAX_STEPS {
            let (residual, m) = map(&x)?;
            if residual.dot(&residual).sqrt() <= CONVERGED * size {
                let sigma = self.reynolds(&x);
                let flow = InertialFlow {
                    velocity,
                    force: self.force(&x, &sigma),
                    // The push is ζ (U − m): the Stokes push less what the
                    // advection's own source drives.
                    drag_ratio: [0, 1].map(|i| {
                        if velocity[i] == 0.0 {
                            f64::NAN
                        } else {
                            1.0 - m[i] / velocity[i]
                        }
                    }),
                    steps: step,
                };
                return Ok((x, flow));
            }
            x = mixing.next(&x, residual);
        }
        Err(Error::Runtime(format!(
            "the drift's steady flow with its inertia at U = ({:.3}, {:.3}) d/t0 did not converge in {MAX_STEPS} steps",
            velocity[0], velocity[1]
        )))
    }
}

/// Anderson mixing keeps this many past steps: with 8 or fewer it
/// stagnates or diverges on the free-slip pair's fastest nodes (|U| near
/// 1 d/t0 at L = 60 d); 16 and 30 converge there, 30 in the fewest steps.
const MEMORY: usize = 30;

/// Anderson acceleration of a fixed-point iteration x ← x + f(x): the next
/// iterate is the step from the combination of the last few iterates whose
/// residuals f cancel best in the least-squares sense.
struct Anderson {
    memory: usize,
    /// Differences of successive iterates and of their residuals.
    dx: Vec<Fields>,
    df: Vec<Fields>,
    last: Option<(Fields, Fields)>,
}

impl Anderson {
    fn new(memory: usize) -> Self {
        Anderson {
            memory,
            dx: Vec::new(),
            df: Vec::new(),
            last: None,
        }
    }

    /// The iterate after `x`, whose residual is `f`.
    fn next(&mut self, x: &Fields, f: Fields) -> Fields {
        if let Some((x0, f0)) = self.last.take() {
            let mut dx = x.clone();
            dx.axpy(-1.0, &x0);
            let mut df = f.clone();
            df.axpy(-1.0, &f0);
            if self.dx.len() == self.memory {
                self.dx.remove(0);
                self.df.remove(0);
            }
            self.dx.push(dx);
            self.df.push(df);
        }
        // γ minimises |f − ΔF γ|: the normal equations, small and
        // regularised against nearly parallel differences; a plain step
        // where they are singular all the same.
        let mut a: Vec<Vec<f64>> = (self.df.iter())
            .map(|di| self.df.iter().map(|dj| di.dot(dj)).collect())
            .collect();
        let b: Vec<f64> = self.df.iter().map(|d| d.dot(&f)).collect();
        let scale = (0..a.len()).map(|i| a[i][i]).fold(0.0, f64::max);
        for (i, row) in a.iter_mut().enumerate() {
            row[i] += 1e-12 * scale;
        }
        let gamma = gauss(a, b).unwrap_or_default();
        let mut next = x.clone();
        next.axpy(1.0, &f);
        for (g, (dx, df)) in gamma.iter().zip(self.dx.iter().zip(&self.df)) {
            next.axpy(-g, dx);
            next.axpy(-g, df);
        }
        self.last = Some((x.clone(), f));
        next
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::theory::boundary::Shape;
    use crate::theory::boundary::drift::drift_share;
    use crate::theory::meanfield::HomogeneousState;

    fn hydro() -> Hydrodynamics {
        Hydrodynamics::new(HomogeneousState::driven(0.366, 0.8, 1.0))
    }

    fn setup(l: f64, r: f64) -> Setup {
        Setup {
            box_size: l,
            diameter: 8.0,
            separation: r,
            shape: Shape::Discs,
        }
    }

    /// The expansion's first term is the quasi-static share: at a drift a
    /// thousandth of the rms, F12 over U_i² is the quasi-static share of
    /// [`drift_share`] over ⟨U_i²⟩, along and across, within 10⁻⁶, on the
    /// staircase (no slip) and on cut cells (free slip). The two
    /// reach the force by different roads: here the wall force of the
    /// solved state, there the adjoint form of the mean state.
    #[test]
    fn without_inertia_the_flow_carries_the_quasi_static_share() {
        let hydro = hydro();
        let setup = setup(30.0, 12.0);
        for wall in [Wall::NoSlip, Wall::FreeSlip] {
            let q = drift_share(&hydro, &setup, 1.0, wall).unwrap();
            let spread = [q.drift.drag_x, q.drift.drag_y].map(|z| 1.0 / (2.0 * z));
            let p = Problem::new(&hydro, &setup, 1.0, wall).unwrap();
            for (axis, share) in [(0, q.along), (1, q.across)] {
                let mut u = [0.0; 2];
                u[axis] = 1e-3 * spread[axis].sqrt();
                let f = p.solve(u).unwrap().force / (u[axis] * u[axis]);
                let want = share / spread[axis];
                assert!(
                    (f / want - 1.0).abs() < 1e-6,
                    "{wall:?}, axis {axis}: {f} against {want}"
                );
            }
        }
    }

    /// The pair with its periodic images is symmetric under the inversion
    /// through the box's centre, so its drag is odd in U and inertia
    /// changes it by O(U²): doubling a small drift quadruples the change,
    /// within 2%. The push that holds the drift is, in the steady state,
    /// the discs' whole x-drag, to 10⁻⁶.
    #[test]
    fn the_inertial_drag_grows_as_the_square_of_the_drift_and_is_the_discs_drag() {
        let hydro = hydro();
        let p = Problem::new(&hydro, &setup(30.0, 12.0), 1.0, Wall::NoSlip).unwrap();
        let u = [0.02, 0.015];
        let (small, large) = (p.solve(u).unwrap(), p.solve(u.map(|v| 2.0 * v)).unwrap());
        for i in 0..2 {
            let growth = (large.drag_ratio[i] - 1.0) / (small.drag_ratio[i] - 1.0);
            assert!(
                (growth / 4.0 - 1.0).abs() < 0.02,
                "component {i}: {small:?}, {large:?}"
            );
        }
        let v = [0.2, 0.15];
        let (x, flow) = p.solve_state(v).unwrap();
        let sigma = p.reynolds(&x);
        let discs: f64 = (0..2)
            .map(|k| wall_force(&p.grid, &p.coef, &x, &sigma, k))
            .sum();
        let push = p.drift.drag_x * v[0] * flow.drag_ratio[0];
        assert!(
            flow.drag_ratio[0] > 1.0 && (discs / push - 1.0).abs() < 1e-6,
            "discs' drag {discs}, push {push}"
        );
    }

    /// At R = L/2 each disc sees the other and its images as the other
    /// sees it: the steady flow is the same round both, whichever way the
    /// drift goes, and F12 vanishes to round-off.
    #[test]
    fn a_pair_half_a_box_apart_feels_no_inertial_force() {
        let hydro = hydro();
        let u = [0.25, 0.2];
        let force = |r| {
            let p = Problem::new(&hydro, &setup(30.0, r), 1.0, Wall::NoSlip).unwrap();
            p.solve(u).unwrap().force
        };
        let (half, near) = (force(15.0), force(12.0));
        assert!(
            half.abs() < 1e-6 * near.abs(),
            "{half} at R = L/2, {near} at R = 12 d"
        );
    }

    /// Each rule integrates the even moments of a standard normal exactly
    /// to its degree: E Z² = 1, E Z⁴ = 3, E Z⁶ = 15 (the double factorials),
    /// the 3-point rule to degree 5 (E Z⁶ is 9 there), the 4-point one to 7.
    #[test]
    fn the_hermite_rules_integrate_the_normal_moments_to_their_degree() {
        let moment = |rule: Hermite, k: i32| -> f64 {
            rule.nodes().iter().map(|(z, w)| w * z.powi(k)).sum()
        };
        for rule in [Hermite::Three, Hermite::Four] {
            for (k, want) in [(0, 1.0), (2, 1.0), (4, 3.0)] {
                assert!((moment(rule, k) - want).abs() < 1e-12, "{rule:?} E Z^{k}");
            }
        }
        assert!((moment(Hermite::Four, 6) - 15.0).abs() < 1e-12);
        assert!((moment(Hermite::Three, 6) - 9.0).abs() < 1e-12);
    }

    /// The exact engine's drift energy at L = 60 d with elastic walls,
    /// 0.0649 ± 0.0016, 0.0616 ± 0.0014 and 0.0578 ± 0.0014 e0 a grain at
    /// R = 12, 16 and 20 d (docs/figures/wall-l60-r{12,16,20}-elastic.json;
    /// 7 000 windows), is the free-slip wall's with the drift flow's
    /// inertia (cut cells, h = 1 d): within 5% and 2.5 measured errors at
    /// each R. The no-slip wall with inertia holds the drift more than 5
    /// errors too low, though its Stokes drag alone gave the measured
    /// energy (the test `the_measured_drift_energy_lies_between_no_slip_and_free_slip_nearer_no_slip`
    /// of [`super::super::drift`]). Smooth hard walls exchange no
    /// tangential momentum with the grains, and the drift says so once its
    /// inertia is in. About 10 minutes on one core.
    #[test]
    #[ignore]
    fn the_measured_drift_energy_is_the_free_slip_walls_with_inertia() {
        for (r, measured, error) in [
            (12.0, 0.0649, 0.0016),
            (16.0, 0.0616, 0.0014),
            (20.0, 0.0578, 0.0014),
        ] {
            drift_energy_is_the_free_slip_walls(60.0, r, measured, error);
        }
    }

    /// The same in the larger box: the exact engine's drift energy at
    /// L = 80 d, R = 20 d with elastic walls, 0.06119 ± 0.00246 e0 a grain
    /// (docs/figures/drift-energy-l80-r20-elastic.json; 4 000 windows, its
    /// force the force table's to its digits), against free slip with
    /// inertia, 0.0626 (no slip 0.0487, 5.1 errors below). About 45
    /// minutes on one core.
    #[test]
    #[ignore]
    fn the_drift_energy_at_l80_is_the_free_slip_walls_with_inertia() {
        drift_energy_is_the_free_slip_walls(80.0, 20.0, 0.06119, 0.00246);
    }

    /// The free-slip wall with inertia gives the `measured` drift energy
    /// (e0 a grain, standard error `error`) of the pair at L, R within 5%
    /// and 2.5 errors, and the no-slip wall with inertia more than 5
    /// errors below it.
    fn drift_energy_is_the_free_slip_walls(l: f64, r: f64, measured: f64, error: f64) {
        let hydro = hydro();
        let setup = setup(l, r);
        let free =
            inertial_drift_share(&hydro, &setup, 1.0, Wall::FreeSlip, Hermite::Four).unwrap();
        let no = inertial_drift_share(&hydro, &setup, 1.0, Wall::NoSlip, Hermite::Four).unwrap();
        println!(
            "L = {l} d, R = {r} d: measured {measured} ± {error}; free slip {:.5} (Stokes {:.5}), no slip {:.5} (Stokes {:.5}) e0",
            free.energy, free.drift.energy, no.energy, no.drift.energy
        );
        let off = free.energy - measured;
        assert!(
            off.abs() < 0.05 * measured && off.abs() < 2.5 * error,
            "L = {l} d, R = {r} d: free slip {} against {measured} ± {error}",
            free.energy
        );
        assert!(
            measured - no.energy > 5.0 * error,
            "L = {l} d, R = {r} d: no slip {}",
            no.energy
        );
    }
}
