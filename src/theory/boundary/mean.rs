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
use super::langevin::{Coefficients, Integrator, Wall};
use super::operator::{Fields, Operator, Scratch, drift};
use super::sampled::Schedule;
pub use super::stress::Stress;
use super::{Cost, Estimate, Settings, Setup, map_on_threads};
use crate::error::{Error, Result};
use crate::theory::hydro::{Hydrodynamics, NoiseModel};

/// The steady response x̄ of the drift of `coef` to the constant `source`:
/// J x̄ = −s solved by BiCGSTAB (van der Vorst 1992) on the matrix-free
/// drift, to a residual |J x̄ + s| of `tolerance` times |s|. The source
/// carries no mass (its δn part is zero), so the system is consistent
/// although J holds the conserved total mass as a null mode. Errs when
/// `max_iterations` do not reach the tolerance.
pub fn steady(
    grid: &Grid,
    coef: &Coefficients,
    source: &Fields,
    tolerance: f64,
    max_iterations: usize,
) -> Result<Fields> {
    let op = Operator::forward(coef);
    bicgstab(grid, &op, source, tolerance, max_iterations).map_err(|residual| {
        Error::Runtime(format!(
            "the second-order mean state did not converge in {max_iterations} iterations (residual {residual:.2e} of the source)"
        ))
    })
}

/// J y = −s for the drift `op` (forward or transposed) by BiCGSTAB, to a
/// residual of `tolerance` times |s|; the relative residual reached when
/// `max_iterations` run out.
fn bicgstab(
    grid: &Grid,
    op: &Operator,
    source: &Fields,
    tolerance: f64,
    max_iterations: usize,
) -> std::result::Result<Fields, f64> {
    let cells = grid.cells();
    let mut scratch = Scratch::new(cells);
    let mut apply = |v: &Fields, out: &mut Fields| drift(grid, op, v, out, &mut scratch);
    let b = source.scaled(-1.0);
    let target = tolerance * b.dot(&b).sqrt();
    let mut x = Fields::zeros(cells);
    let mut r = b.clone();
    let mut v = Fields::zeros(cells);
    let mut p = Fields::zeros(cells);
    let mut t = Fields::zeros(cells);
    let mut iterations = 0;
    // BiCGSTAB can break down (ρ or ω → 0) before it converges, and its
    // recursive residual drifts from the true one: it restarts from the
    // present iterate with the true residual, which alone decides.
    while iterations < max_iterations {
        apply(&x, &mut t);
        r.clone_from(&b);
        r.axpy(-1.0, &t);
        if r.dot(&r).sqrt() <= target {
            return Ok(x);
        }
        let r0 = r.clone();
        let (mut rho, mut alpha, mut omega) = (1.0, 1.0, 1.0);
        v.parts_mut().into_iter().for_each(|f| f.fill(0.0));
        p.parts_mut().into_iter().for_each(|f| f.fill(0.0));
        while iterations < max_iterations {
            iterations += 1;
            let rho_next = r0.dot(&r);
            let beta = (rho_next / rho) * (alpha / omega);
            rho = rho_next;
            // p = r + β (p − ω v)
            p.combine(|p, r, v| r + beta * (p - omega * v), &r, &v);
            apply(&p, &mut v);
            alpha = rho / r0.dot(&v);
            if !(alpha.is_finite() && beta.is_finite()) {
                break;
            }
            // s = r − α v (kept in r)
            r.axpy(-alpha, &v);
            x.axpy(alpha, &p);
            if r.dot(&r).sqrt() <= target {
                break;
            }
            apply(&r, &mut t);
            omega = t.dot(&r) / t.dot(&t);
            if !(omega.is_finite() && omega != 0.0) {
                break;
            }
            x.axpy(omega, &r);
            r.axpy(-omega, &t);
            if r.dot(&r).sqrt() <= target {
                break;
            }
        }
    }
    Err(r.dot(&r).sqrt() / b.dot(&b).sqrt())
}

/// The steady solve's tolerance on the residual, relative to the source
/// (round-off stalls BiCGSTAB near 10⁻⁹ at L = 60 d).
pub const STEADY_TOLERANCE: f64 = 1e-8;

/// The steady solve's iteration limit.
pub const STEADY_ITERATIONS: usize = 20_000;

/// The largest advective Courant number max|u| dt/h that the sampled,
/// self-advected flow may reach. Heun's step of a centred advection is not
/// stable on its own: a mode of Courant number c grows by
/// √(1 + c⁴/4) − 1 ≈ c⁴/8 per step, which only the viscous damping beside
/// it removes. Below 0.5 that growth stays under 1% per step and the
/// phase error, c³/6, under 0.021 rad per step. At the diffusive stable
/// step the sampled flows reach about a tenth of it at n = 0.366 d⁻². The
/// ratio grows as n^(−1/2) at low density, where the dilute viscosity no
/// longer falls with n: the check is for such states, not the scans'.
pub const COURANT_LIMIT: f64 = 0.5;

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
        let adjoint = bicgstab(g, &op, &wx.scaled(-1.0), STEADY_TOLERANCE, STEADY_ITERATIONS)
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

/// The control variate of the sampled momentum balance.
///
/// The sampling error of the force comes mostly from the box's slow
/// flows, which the bath drives and which hardly depend on where the
/// intruders sit: two geometries driven by the same noise stream (the
/// integrator draws the same variates on the faces they share) see nearly
/// the same slow flows, and their sampled forces err together. With the
/// intruders L/2 apart the box is symmetric under a shift by L/2 and a
/// mirror, which exchange them, so F12 vanishes there exactly on average.
/// Sampling that geometry beside the actual one and subtracting the
/// regression of the actual force on it removes the shared error without
/// moving the mean.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Control {
    /// The plain sample mean.
    None,
    /// The intruders L/2 apart, on the same noise; needs L/(2h) a whole
    /// number, so that the shift and the mirror map the grid onto itself.
    #[default]
    Symmetric,
}

impl Control {
    /// Every control.
    pub const ALL: [Control; 2] = [Control::Symmetric, Control::None];

    /// The name the command line and the Python package take.
    pub fn name(self) -> &'static str {
        match self {
            Control::None => "none",
            Control::Symmetric => "symmetric",
        }
    }
}

/// A controlled estimate: the mean of the actual batches less β times
/// the mean of the control's (whose expectation is zero), with β the
/// least-squares slope of the one on the other.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Controlled {
    /// The controlled estimate (F·D/T0).
    pub estimate: Estimate,
    /// The plain mean of the actual batches.
    pub plain: Estimate,
    /// The control's own mean (zero within its error when all is well).
    pub control: Estimate,
    /// The correlation of the actual and control batches.
    pub correlation: f64,
}

impl Controlled {
    /// From paired batch values; with no control values, the plain mean.
    /// The error of the controlled mean is that of the residuals
    /// f − β f_c, with n − 2 degrees of freedom for the fitted mean and β.
    pub fn of(values: &[f64], control: Option<&[f64]>) -> Self {
        let plain = Estimate::of(values);
        let Some(c) = control else {
            return Controlled {
                estimate: plain,
                plain,
                control: Estimate {
                    mean: 0.0,
                    stderr: 0.0,
                },
                correlation: 0.0,
            };
        };
        let n = values.len() as f64;
        let cm = Estimate::of(c);
        let (mut sfc, mut scc, mut sff) = (0.0, 0.0, 0.0);
        for (f, g) in values.iter().zip(c) {
            let (df, dc) = (f - plain.mean, g - cm.mean);
            sfc += df * dc;
            scc += dc * dc;
            sff += df * df;
        }
        let beta = if scc > 0.0 { sfc / scc } else { 0.0 };
        let residual = (sff - beta * sfc).max(0.0) / (n - 2.0).max(1.0);
        Controlled {
            estimate: Estimate {
                mean: plain.mean - beta * cm.mean,
                stderr: (residual * (1.0 / n + cm.mean * cm.mean / scc.max(f64::MIN_POSITIVE)))
                    .sqrt(),
            },
            plain,
            control: cm,
            correlation: sfc / (sff * scc).sqrt().max(f64::MIN_POSITIVE),
        }
    }
}

/// The force of the Reynolds stress on a momentum-balanced mean state:
/// what the momentum balance leaves of the boundary theory.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ReynoldsForce {
    /// F12·D/T0, the sum of the two parts, errors added in quadrature.
    pub force: Estimate,
    /// The part of the bath's noise.
    pub bath: Controlled,
    /// The part of the internal noise, less its equilibrium twin's.
    pub internal: Controlled,
    /// What it cost (steps: of each replica's sampling).
    pub cost: Cost,
    /// The largest advective Courant number max|u| dt/h of the bath's
    /// flow at its samples, over every replica and grid (0 without
    /// advection); the sampling errs past [`COURANT_LIMIT`].
    pub courant: f64,
}

/// F12·D/T0 of the momentum-balanced mean state of `setup` under the
/// Reynolds stress sampled from the grid's stochastic equations
/// (`settings` as for [`super::simulate`]; each batch's mean stress gives
/// one force through the grid's [`ForceForm`], the adjoint of [`steady`]
/// and [`wall_force`], the two intruders averaged as mirror images, F12 = (F2 − F1)/2), with the control
/// variate of `settings.control` ([`Control`]). One separation of
/// [`reynolds_forces`].
///
/// The covariance is linear in the noise, so the bath's part and the
/// internal noise's part are sampled apart. (With `settings.advection`
/// the bath's flow advects itself and its part is no longer linear in
/// its noise; the split then reads the bath's flow as the one that
/// carries the advection, the internal noise's local fluctuations as
/// already in the transport coefficients.) The internal noise alone
/// drives a state close to local equilibrium, whose velocity covariance
/// is white, T0/(n0h²) on each open face: the equipartition over the
/// n0h² grains of a cell, which the pressure p(n, T) already holds and
/// which is no Reynolds stress (on the grid it even looks anisotropic
/// next to a wall, where a cell has one closed face). So that part is
/// sampled against an equilibrium twin driven by the same noise stream:
/// the same grid, viscosities, conductivity and pressure derivatives,
/// without cooling (a = b = μ = 0) and with w = T0 p_T/n0, for which the
/// grid's stationary covariance is a Gibbs state, exactly white on the
/// faces. Its stress, nearly the actual run's white fluctuations and
/// Heun's bias of them, is subtracted. Its sampling error is a third of
/// the bath's for the same time, so `internal_settings` (its duration,
/// replicas, batches; the grid, wall and control of `settings`) may ask
/// for less.
pub fn reynolds_force(
    hydro: &Hydrodynamics,
    setup: &Setup,
    settings: &Settings,
    internal_settings: &Settings,
) -> Result<ReynoldsForce> {
    let mut all = reynolds_forces(hydro, &[*setup], settings, internal_settings)?;
    Ok(all.remove(0))
}

/// [`reynolds_force`] of several setups of one box and intruder size, all
/// sampled in lockstep on the same noise stream beside one control
/// geometry: the control's cost is shared, and the forces' differences
/// between separations are known better than the forces. The cost of
/// each is that of the whole solution.
pub fn reynolds_forces(
    hydro: &Hydrodynamics,
    setups: &[Setup],
    settings: &Settings,
    internal_settings: &Settings,
) -> Result<Vec<ReynoldsForce>> {
    let Some(first) = setups.first() else {
        return Ok(Vec::new());
    };
    if setups
        .iter()
        .any(|s| s.box_size != first.box_size || s.diameter != first.diameter)
    {
        return Err(Error::input(
            "separation",
            "setups sampled together must share the box side and the intruder diameter",
        ));
    }
    let start = std::time::Instant::now();
    let l = first.box_size;
    let grid_of = |setup: &Setup| -> Result<Grid> {
        setup.check_wall(settings.spacing, settings.wall)?;
        Grid::with_boundary(
            l,
            l,
            settings.spacing,
            &setup.obstacles(),
            settings.wall.boundary(),
        )
    };
    let mut grids = Vec::with_capacity(setups.len() + 1);
    for setup in setups {
        grids.push(grid_of(setup)?);
    }
    let actual = grids.len();
    if settings.control == Control::Symmetric {
        let symmetric = Setup {
            separation: 0.5 * l,
            ..*first
        };
        if !super::on_grid(0.5 * l, settings.spacing) {
            return Err(Error::input(
                "control",
                format!(
                    "the symmetric control needs L/2 = {} d a whole number of grid spacings h = {} d (or no control)",
                    0.5 * l,
                    settings.spacing
                ),
            ));
        }
        grids.push(grid_of(&symmetric)?);
    }
    let grid = &grids[0];
    let coef = Coefficients::of(hydro, settings.wall);
    let bath = Coefficients {
        noise: coef.noise.part(true),
        ..coef
    };
    let internal = Coefficients {
        noise: coef.noise.part(false),
        ..coef
    };
    let twin = equilibrium_twin(&internal);
    // Each grid's force as a linear form of the stress (one adjoint solve
    // a grid, before any sampling).
    let forms = map_on_threads(settings.threads, &grids, |_, g| {
        Some(ForceForm::new(g, &coef, first.diameter))
    })
    .into_iter()
    .flatten()
    .collect::<Result<Vec<_>>>()?;
    let run = |members: &[(Coefficients, f64)], settings: &Settings, offset: usize, advect| {
        let plan = Schedule::of(hydro, grid, &coef, settings)?;
        let replicas: Vec<u64> = (0..settings.replicas)
            .map(|r| (r + offset) as u64)
            .collect();
        // Every grid runs each member, all on the same noise stream.
        let lockstep: Vec<Member> = grids
            .iter()
            .enumerate()
            .flat_map(|(group, g): (usize, &Grid)| {
                members.iter().map(move |&(coef, sign)| Member {
                    grid: g,
                    coef,
                    group,
                    sign,
                    advect,
                })
            })
            .collect();
        let sampled = map_on_threads(settings.threads, &replicas, |_, &r| {
            sample_stress(
                &lockstep,
                grids.len(),
                &plan,
                settings.seed,
                r,
                settings.batches,
            )
        });
        let speed = sampled.iter().fold(0.0f64, |s, (_, v)| s.max(*v));
        // (group, stress) of every batch.
        let batches: Vec<(usize, Stress)> = sampled
            .into_iter()
            .flat_map(|(stresses, _)| stresses)
            .flat_map(|groups| groups.into_iter().enumerate())
            .collect();
        if batches
            .iter()
            .any(|(_, s)| !s.xx.iter().chain(&s.yy).all(|v| v.is_finite()))
        {
            // The cut cells' advection is bounded on nearly closed faces
            // (docs/model.md, section 11, "Bounded advection") but has no
            // proof of stability: where it still diverges, say so.
            let cause = if advect && grid.boundary == Boundary::Cut {
                ": the advection on cut cells diverged (docs/model.md, section 11, \"Bounded advection\"): run this one without --advection or on a staircase wall"
            } else {
                ": take a smaller time step"
            };
            return Err(Error::Runtime(format!(
                "the grid equations diverged at dt = {} t0, h = {} d{cause}",
                plan.dt, grid.h
            )));
        }
        let courant = speed * plan.dt / grid.h;
        if courant > COURANT_LIMIT {
            return Err(Error::Runtime(format!(
                "the advected flow reached a Courant number max|u| dt/h = {courant:.3} at dt = {} t0, h = {} d, past {COURANT_LIMIT}: take a smaller time step",
                plan.dt, grid.h
            )));
        }
        let values: Vec<f64> = batches
            .iter()
            .map(|(group, s)| forms[*group].force(&grids[*group], s))
            .collect();
        let of_group = |g: usize| -> Vec<f64> {
            values
                .iter()
                .zip(&batches)
                .filter(|(_, (group, _))| *group == g)
                .map(|(v, _)| *v)
                .collect()
        };
        let control = (grids.len() > actual).then(|| of_group(actual));
        let estimates = (0..actual)
            .map(|g| Controlled::of(&of_group(g), control.as_deref()))
            .collect::<Vec<_>>();
        Ok((estimates, courant))
    };
    let (bath, courant) = run(&[(bath, 1.0)], settings, 0, settings.advection)?;
    let (internal, _) = run(
        &[(internal, 1.0), (twin, -1.0)],
        internal_settings,
        settings.replicas,
        false,
    )?;
    let plan = Schedule::of(hydro, grid, &coef, settings)?;
    let cost = Cost {
        cells: grid.cells(),
        time_step: plan.dt,
        steps: plan.warm + plan.samples * plan.every,
        seconds: start.elapsed().as_secs_f64(),
    };
    Ok(bath
        .into_iter()
        .zip(internal)
        .map(|(bath, internal)| ReynoldsForce {
            force: Estimate {
                mean: bath.estimate.mean + internal.estimate.mean,
                stderr: bath.estimate.stderr.hypot(internal.estimate.stderr),
            },
            bath,
            internal,
            cost,
            courant,
        })
        .collect())
}

/// The equilibrium twin of `coef` (see [`reynolds_force`]): no cooling
/// (a = b = μ = 0), compression heating w = T0 p_T/n0 and the internal
/// noise alone, whose stationary state on the grid is the Gibbs state
/// with ⟨u_f²⟩ = T0/(n0h²) on each open face, ⟨δT²⟩ = T0²/(n0h²) and
/// ⟨δn²⟩ = n0T0/(p_n h²) on each fluid cell, all uncorrelated.
pub fn equilibrium_twin(coef: &Coefficients) -> Coefficients {
    Coefficients {
        a: 0.0,
        b: 0.0,
        mu: 0.0,
        w: coef.t0 * coef.p_t / coef.n0,
        noise: NoiseModel {
            bath_momentum: false,
            bath_energy: false,
            internal: true,
        },
        ..*coef
    }
}

/// One system of a lockstep sample: a grid, its coefficients, the group
/// whose stress it adds to and its sign there, and whether its flow
/// advects itself.
struct Member<'a> {
    grid: &'a Grid,
    coef: Coefficients,
    group: usize,
    sign: f64,
    advect: bool,
}

/// The batch means of the Reynolds stress of one replica of each member,
/// all driven by the same noise stream, summed with their signs into
/// `groups` stresses per batch; and the largest face speed |u| (d/t0) of
/// the advected members at the samples.
fn sample_stress(
    members: &[Member],
    groups: usize,
    plan: &Schedule,
    seed: u64,
    replica: u64,
    batches: usize,
) -> (Vec<Vec<Stress>>, f64) {
    let mut runs: Vec<Integrator> = members
        .iter()
        .map(|m| {
            let it = Integrator::new(m.grid.clone(), m.coef, plan.dt, seed, replica);
            if m.advect { it.with_advection() } else { it }
        })
        .collect();
    let step = |runs: &mut Vec<Integrator>| runs.iter_mut().for_each(|it| it.step());
    for _ in 0..plan.warm {
        step(&mut runs);
    }
    let cells = members[0].grid.cells();
    let mut speed = 0.0f64;
    let stresses = (0..batches)
        .map(|_| {
            let mut sigma = vec![Stress::zeros(cells); groups];
            for _ in 0..plan.per_batch {
                for _ in 0..plan.every {
                    step(&mut runs);
                }
                for (m, it) in members.iter().zip(&runs) {
                    sigma[m.group].add_reynolds(m.grid, it.coef.n0, &it.fields, m.sign);
                    if m.advect {
                        let f = &it.fields;
                        speed = f.ux.iter().chain(&f.uy).fold(speed, |s, u| s.max(u.abs()));
                    }
                }
            }
            sigma
                .iter_mut()
                .for_each(|s| s.scale(1.0 / plan.per_batch as f64));
            sigma
        })
        .collect();
    (stresses, speed)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::theory::boundary::{Shape, adjoint};
    use crate::theory::hydro;
    use crate::theory::meanfield::HomogeneousState;

    /// The steady solves of the tests, on a 20 d box, reach 10⁻¹⁰.
    const TIGHT: f64 = 1e-10;

    fn setup() -> (Hydrodynamics, Setup, Grid) {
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

    /// The twin is an equilibrium: the exact (adjoint) covariance at a
    /// fluid cell touching a disc and at one far from it is the Gibbs
    /// value ⟨δn²⟩ = n0T0/(p_n h²)(1 − 1/N) to 5·10⁻⁴ with ⟨δn δT⟩ = 0 to
    /// 3·10⁻⁴ of it (the adjoint's quadrature: 2·10⁻⁴ at its step, 4·10⁻⁵
    /// at a quarter of it; without the 1/N of the conserved mass it would
    /// be 3·10⁻³ off), though the wall moves the actual state's local
    /// ⟨δn²⟩ by 35% (docs/model.md, section 11). The same on a cut grid,
    /// where a shear noise weighted by λ in place of √λ, out of step with
    /// the dissipation, is 3% off in both.
    #[test]
    fn the_equilibrium_twin_has_the_gibbs_covariance_next_to_a_wall() {
        let (hydro, _, g) = setup();
        let at_wall = g.walls[0].cell;
        let far = (0..g.cells())
            .find(|&c| g.is_fluid(c) && g.centre(c).1 < 2.0)
            .unwrap();
        twin_is_gibbs(&hydro, &g, Wall::NoSlip, &[far, at_wall]);
        twin_is_gibbs(&hydro, &g, Wall::Slip, &[at_wall]);
        // On cut cells, at a cell the disc cuts and one beside it.
        let (_, setup, _) = setup();
        let g = Grid::with_boundary(
            20.0,
            20.0,
            1.0,
            &setup.obstacles(),
            super::super::grid::Boundary::Cut,
        )
        .unwrap();
        let cut: Vec<usize> = (0..g.cells())
            .filter(|&c| g.is_fluid(c) && g.cell_fraction[c] < 0.5)
            .take(1)
            .chain(
                (0..g.cells())
                    .filter(|&c| g.aperture_x[c] > 0.0 && g.aperture_x[c] < 1.0)
                    .take(1),
            )
            .collect();
        assert_eq!(cut.len(), 2);
        twin_is_gibbs(&hydro, &g, Wall::FreeSlip, &cut);
    }

    /// The adjoint ⟨δn²⟩ and ⟨δn δT⟩ of the equilibrium twin with `wall`
    /// against the Gibbs values at each of `cells`.
    fn twin_is_gibbs(hydro: &Hydrodynamics, g: &Grid, wall: Wall, cells: &[usize]) {
        let twin = equilibrium_twin(&Coefficients::of(hydro, wall));
        // Started from rest, Σ δn stays zero: the Gibbs state on that
        // plane has 1 − 1/N of the variance on each of the N fluid cells.
        let fluid = g.fluid_cells() as f64;
        let gibbs = twin.n0 * twin.t0 / (twin.p_n * g.h * g.h) * (1.0 - 1.0 / fluid);
        let dt = super::super::ADJOINT_STEP * twin.stable_time_step(g.h);
        let horizon = 40.0 * hydro::shear_relaxation_time(&hydro.state, 20.0);
        for &cell in cells {
            let m = adjoint::cell_moments(
                g,
                &twin,
                &[adjoint::NoiseForm::new(twin)],
                cell,
                horizon,
                dt,
            )[0];
            assert!(
                (m.nn / gibbs - 1.0).abs() < 5e-4 && m.nt.abs() < 3e-4 * gibbs,
                "{wall:?}, cell {cell}: ⟨δn²⟩ {} ⟨δnδT⟩ {} against the Gibbs {gibbs}",
                m.nn,
                m.nt
            );
        }
    }

    /// The controlled estimate of paired batches f = μ + 2c + e, with c of
    /// zero expectation and e independent of it (uniform variates, unit
    /// and 0.1 variance): the control takes the shared 2c out, so over
    /// 400 trials of 32 pairs the estimates scatter about μ = 0.3 with the
    /// spread of e alone, 0.1/√32 (within 10%), and the stated error
    /// matches that spread (within 10%); the plain mean's spread is
    /// √4.01/√32. A χ² of the estimates against μ near one checks both.
    #[test]
    fn the_control_variate_removes_the_shared_error_and_keeps_the_mean() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut unit = || (rng.random::<f64>() - 0.5) * 12f64.sqrt();
        let (mu, n, trials) = (0.3, 32, 400);
        let (mut sq, mut stated, mut chi2, mut plain_sq) = (0.0, 0.0, 0.0, 0.0);
        for _ in 0..trials {
            let c: Vec<f64> = (0..n).map(|_| unit()).collect();
            let f: Vec<f64> = c.iter().map(|c| mu + 2.0 * c + 0.1 * unit()).collect();
            let e = Controlled::of(&f, Some(&c));
            let d = e.estimate.mean - mu;
            sq += d * d;
            stated += e.estimate.stderr.powi(2);
            chi2 += (d / e.estimate.stderr).powi(2);
            plain_sq += (e.plain.mean - mu).powi(2);
            assert!(e.correlation > 0.99, "correlation {}", e.correlation);
        }
        let t = trials as f64;
        let want = 0.1 / (n as f64).sqrt();
        let spread = (sq / t).sqrt();
        assert!(
            (spread / want - 1.0).abs() < 0.1,
            "spread {spread} against {want}"
        );
        assert!(((stated / t).sqrt() / spread - 1.0).abs() < 0.1);
        assert!((chi2 / t - 1.0).abs() < 0.25, "χ²/trial {}", chi2 / t);
        let plain = (plain_sq / t).sqrt();
        assert!((plain / (4.01f64.sqrt() / (n as f64).sqrt()) - 1.0).abs() < 0.1);
        // Without a control it is the plain mean.
        let f = [1.0, 2.0, 4.0];
        assert_eq!(Controlled::of(&f, None).estimate, Estimate::of(&f));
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
