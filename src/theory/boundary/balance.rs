//! The sampled momentum balance: the Reynolds stress of the grid's
//! stochastic equations ([`super::langevin`]), batch by batch, through the
//! force form of the momentum-balanced mean state ([`super::mean`]), with
//! a control variate, the bath's and the internal noise's parts apart, and
//! optionally, in lockstep on the same noise, the bath's fluctuations on
//! the cold layers ([`super::layered`]) or the fluid with its
//! centre-of-mass drift removed ([`super::uniform`]) (docs/model.md,
//! section 11, "The momentum balance").

use super::grid::{Boundary, Grid};
use super::langevin::{Coefficients, Integrator};
use super::layered::LayeredDrift;
use super::mean::ForceForm;
use super::sampled::Schedule;
use super::stress::Stress;
use super::{Cost, Estimate, Settings, Setup, map_on_threads};
use crate::error::{Error, Result};
use crate::theory::hydro::{Hydrodynamics, NoiseModel};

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
    /// The same on the cold layers, when `Settings::layers` asks for them.
    pub layered: Option<LayeredForce>,
    /// The same without the centre-of-mass drift, when
    /// `Settings::remove_drift` asks for it.
    pub drift_free: Option<DriftFreeForce>,
}

/// The momentum balance with the fluid's centre-of-mass velocity removed
/// after every step ([`super::uniform`]), both parts sampled in lockstep
/// with the plain ones.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct DriftFreeForce {
    /// F12·D/T0 without the drift, the two parts' errors added in
    /// quadrature.
    pub force: Estimate,
    /// The bath's part without the drift.
    pub bath: Controlled,
    /// The internal noise's part without the drift.
    pub internal: Controlled,
    /// The drift's share of the force, plain less drift-free: each part's
    /// difference batch by batch on the same noise, the two added, their
    /// errors in quadrature.
    pub share: Estimate,
}

/// The system each grid runs, beside the plain one, in lockstep on the same
/// noise.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Variant {
    Plain,
    /// The bath's fluctuations on the cold layers.
    Layered,
    /// The centre-of-mass drift removed.
    DriftFree,
}

/// The momentum balance with the bath's fluctuations on the cold layers
/// ([`super::layered`]), sampled in lockstep with the adiabatic one.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LayeredForce {
    /// F12·D/T0: the layered bath's part and the (adiabatic) internal
    /// part, errors added in quadrature.
    pub force: Estimate,
    /// The bath's part on the layers.
    pub bath: Controlled,
    /// The layers' shift of the bath's part, layered less adiabatic, batch
    /// by batch on the same noise.
    pub shift: Controlled,
}

/// F12·D/T0 of the momentum-balanced mean state of `setup` under the
/// Reynolds stress sampled from the grid's stochastic equations
/// (`settings` as for [`super::simulate`]; each batch's mean stress gives
/// one force through the grid's [`ForceForm`], the adjoint of [`super::mean::steady`]
/// and [`super::mean::wall_force`], the two intruders averaged as mirror images, F12 = (F2 − F1)/2), with the control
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
    if settings.layers.is_some() && settings.remove_drift {
        return Err(Error::input(
            "remove_drift",
            "the drift-free and the layered balance are not sampled together: ask for one",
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
    // The cold layers' correction of each grid, when asked for.
    let layers: Vec<LayeredDrift> = match settings.layers {
        Some(sink) => grids
            .iter()
            .map(|g| LayeredDrift::of_sink(g, hydro, sink, settings.wall))
            .collect::<Result<_>>()?,
        None => Vec::new(),
    };
    // The second system of each grid, if any.
    let second = if !layers.is_empty() {
        Some(Variant::Layered)
    } else if settings.remove_drift {
        Some(Variant::DriftFree)
    } else {
        None
    };
    // Group g: grid g's plain members; group G + g: its second ones.
    let group_count = grids.len() * if second.is_some() { 2 } else { 1 };
    let weights: Vec<Option<&LayeredDrift>> = (0..group_count)
        .map(|g| g.checked_sub(grids.len()).and_then(|i| layers.get(i)))
        .collect();
    let run = |members: &[(Coefficients, f64, Variant)],
               settings: &Settings,
               offset: usize,
               advect| {
        let plan = Schedule::of(hydro, grid, &coef, settings)?;
        let replicas: Vec<u64> = (0..settings.replicas)
            .map(|r| (r + offset) as u64)
            .collect();
        // Every grid runs each member, all on the same noise stream.
        let layers = &layers;
        let count = grids.len();
        let lockstep: Vec<Member> = grids
            .iter()
            .enumerate()
            .flat_map(|(i, g): (usize, &Grid)| {
                members.iter().map(move |&(coef, sign, variant)| Member {
                    grid: g,
                    coef,
                    group: if variant == Variant::Plain {
                        i
                    } else {
                        count + i
                    },
                    sign,
                    advect,
                    layers: (variant == Variant::Layered).then(|| &layers[i]),
                    drift_free: variant == Variant::DriftFree,
                })
            })
            .collect();
        let groups = if members.iter().any(|m| m.2 != Variant::Plain) {
            group_count
        } else {
            grids.len()
        };
        let sampled = map_on_threads(settings.threads, &replicas, |_, &r| {
            sample_stress(
                &lockstep,
                &weights[..groups],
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
            .map(|(group, s)| {
                let g = group % grids.len();
                forms[g].force(&grids[g], s)
            })
            .collect();
        // Each group's batch values, in the same order of replica and
        // batch for every group.
        let of_group = |g: usize| -> Vec<f64> {
            values
                .iter()
                .zip(&batches)
                .filter(|(_, (group, _))| *group == g)
                .map(|(v, _)| *v)
                .collect()
        };
        Ok(((0..groups).map(of_group).collect::<Vec<_>>(), courant))
    };
    // Each actual grid's controlled estimate: the batch values of group
    // `of(g)` for grid g, controlled by those of `of(control grid)` when
    // there is a control.
    let controlled = |values: &[Vec<f64>], of: &dyn Fn(usize) -> usize| -> Vec<Controlled> {
        let control = (grids.len() > actual).then(|| values[of(actual)].clone());
        (0..actual)
            .map(|g| Controlled::of(&values[of(g)], control.as_deref()))
            .collect()
    };
    let mut bath_members = vec![(bath, 1.0, Variant::Plain)];
    bath_members.extend(second.map(|v| (bath, 1.0, v)));
    let (bath_values, courant) = run(&bath_members, settings, 0, settings.advection)?;
    let mut internal_members = vec![
        (internal, 1.0, Variant::Plain),
        (twin, -1.0, Variant::Plain),
    ];
    if second == Some(Variant::DriftFree) {
        internal_members.extend([
            (internal, 1.0, Variant::DriftFree),
            (twin, -1.0, Variant::DriftFree),
        ]);
    }
    let (internal_values, _) = run(
        &internal_members,
        internal_settings,
        settings.replicas,
        false,
    )?;
    let bath = controlled(&bath_values, &|g| g);
    let internal = controlled(&internal_values, &|g| g);
    // Each grid's batch values of its plain members less those of its
    // second ones, on the same noise.
    let n = grids.len();
    let differences = |values: &[Vec<f64>]| -> Vec<Vec<f64>> {
        (0..n)
            .map(|g| {
                values[g]
                    .iter()
                    .zip(&values[n + g])
                    .map(|(a, b)| a - b)
                    .collect()
            })
            .collect()
    };
    let drift_free: Vec<Option<DriftFreeForce>> = if second == Some(Variant::DriftFree) {
        let bath_share = controlled(&differences(&bath_values), &|g| g);
        let internal_share = controlled(&differences(&internal_values), &|g| g);
        let bath_free = controlled(&bath_values, &|g| n + g);
        let internal_free = controlled(&internal_values, &|g| n + g);
        (0..actual)
            .map(|g| {
                let (b, i) = (bath_free[g], internal_free[g]);
                let (sb, si) = (bath_share[g].estimate, internal_share[g].estimate);
                Some(DriftFreeForce {
                    force: b.estimate.plus(i.estimate),
                    bath: b,
                    internal: i,
                    share: sb.plus(si),
                })
            })
            .collect()
    } else {
        vec![None; actual]
    };
    let layered: Vec<Option<LayeredForce>> = if layers.is_empty() {
        vec![None; actual]
    } else {
        // Layered less adiabatic.
        let shifts: Vec<Vec<f64>> = differences(&bath_values)
            .into_iter()
            .map(|d| d.into_iter().map(|d| -d).collect())
            .collect();
        let on_layers = controlled(&bath_values, &|g| n + g);
        let shift = controlled(&shifts, &|g| g);
        on_layers
            .into_iter()
            .zip(shift)
            .zip(&internal)
            .map(|((bath, shift), internal)| {
                Some(LayeredForce {
                    force: bath.estimate.plus(internal.estimate),
                    bath,
                    shift,
                })
            })
            .collect()
    };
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
        .zip(layered)
        .zip(drift_free)
        .map(|(((bath, internal), layered), drift_free)| ReynoldsForce {
            force: bath.estimate.plus(internal.estimate),
            bath,
            internal,
            cost,
            courant,
            layered,
            drift_free,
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
/// whose stress it adds to and its sign there, whether its flow advects
/// itself, the cold layers its fluctuations live on, if any, and whether
/// its centre-of-mass drift is removed.
struct Member<'a> {
    grid: &'a Grid,
    coef: Coefficients,
    group: usize,
    sign: f64,
    advect: bool,
    layers: Option<&'a LayeredDrift>,
    drift_free: bool,
}

/// The batch means of the Reynolds stress of one replica of each member,
/// all driven by the same noise stream, summed with their signs into one
/// stress per group and batch (a group with layers in `weights` weighed by
/// their density, n̄ ⟨u u⟩); and the largest face speed |u| (d/t0) of the
/// advected members at the samples.
fn sample_stress(
    members: &[Member],
    weights: &[Option<&LayeredDrift>],
    plan: &Schedule,
    seed: u64,
    replica: u64,
    batches: usize,
) -> (Vec<Vec<Stress>>, f64) {
    let mut runs: Vec<Integrator> = members
        .iter()
        .map(|m| {
            let mut it = Integrator::new(m.grid.clone(), m.coef, plan.dt, seed, replica);
            if let Some(l) = m.layers {
                it = it
                    .with_layers(l.clone())
                    .expect("the bath's part carries no internal noise");
            }
            if m.drift_free {
                it = it.without_drift();
            }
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
            let mut sigma = vec![Stress::zeros(cells); weights.len()];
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
            for (s, w) in sigma.iter_mut().zip(weights) {
                s.scale(1.0 / plan.per_batch as f64);
                if let Some(l) = w {
                    l.weigh(s);
                }
            }
            sigma
        })
        .collect();
    (stresses, speed)
}

#[cfg(test)]
mod tests {
    use super::super::mean::tests::setup;
    use super::*;
    use crate::theory::boundary::adjoint;
    use crate::theory::boundary::langevin::Wall;
    use crate::theory::hydro;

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
        let g = Grid::with_boundary(20.0, 20.0, 1.0, &setup.obstacles(), Boundary::Cut).unwrap();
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
}
