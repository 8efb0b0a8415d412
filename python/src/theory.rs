//! The theory as `casimir theory`, `casimir theory force` and `casimir
//! theory structure` compute it, for arrays of separations and wavenumbers.

use crate::{input_error, to_py};
use casimir::cli::theory::{
    control_flag, kernel_flag, spacing_flag, state_from_flags, summary_json, wall_flag,
};
use casimir::error::{Error, InputError};
use casimir::theory::boundary::inertia::{Hermite, inertial_drift_share};
use casimir::theory::boundary::{self, balance, thermal};
use casimir::theory::force::{Geometry, KernelModel, PressureKernel};
use casimir::theory::hydro::Hydrodynamics;
use casimir::theory::ksum::{Cutoff, PressureModel, Regularisation, Spectrum};
use casimir::theory::meanfield::HomogeneousState;
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;

/// An input error about a command-line flag renamed to the Python
/// argument it comes from (`--density` → `density`).
fn renamed(err: Error, names: &[(&str, &str)]) -> PyErr {
    match err {
        Error::Input(InputError { key, message }) => {
            let key = names
                .iter()
                .find(|(flag, _)| *flag == key)
                .map_or(key.clone(), |(_, name)| name.to_string());
            to_py(Error::Input(InputError { key, message }))
        }
        other => to_py(other),
    }
}

/// One table's rows, one per separation or wavenumber, as one NumPy array
/// per column: the shared tail of the functions that return several
/// columns. `width` columns, so that no row still gives them all.
fn arrays<'py>(py: Python<'py>, rows: &[Vec<f64>], width: usize) -> Vec<Bound<'py, PyArray1<f64>>> {
    (0..width)
        .map(|j| {
            rows.iter()
                .map(|r| r[j])
                .collect::<Vec<f64>>()
                .into_pyarray(py)
        })
        .collect()
}

const STATE_NAMES: [(&str, &str); 4] = [
    ("--density", "density"),
    ("--restitution", "restitution"),
    ("--gamma", "gamma"),
    ("--box", "boxes"),
];

/// The homogeneous state of (n, α, Γ), checked as `casimir theory` checks
/// its flags: the driven state for α < 1, the elastic equilibrium at T = 1
/// for α = 1.
fn state(density: f64, restitution: f64, gamma: f64) -> PyResult<HomogeneousState> {
    state_from_flags(density, restitution, gamma).map_err(|e| renamed(e, &STATE_NAMES))
}

/// The pressure kernel called `name`.
fn kernel_named(name: &str) -> PyResult<PressureKernel> {
    kernel_flag(name).map_err(|e| renamed(e, &[("--kernel", "kernel")]))
}

/// `casimir theory --json [--box L,...]` as JSON text.
#[pyfunction]
#[pyo3(signature = (density, restitution, gamma = 1.0, boxes = Vec::new()))]
pub fn mean_field_json(
    density: f64,
    restitution: f64,
    gamma: f64,
    boxes: Vec<f64>,
) -> PyResult<String> {
    let s = state(density, restitution, gamma)?;
    let v = summary_json(&s, &boxes).map_err(|e| renamed(e, &STATE_NAMES))?;
    Ok(v.to_string())
}

/// The predicted F2·D/T0 at each separation R (d) of `separations`, from
/// the full structure factors and from their k⁻² part, as `casimir theory
/// force` computes them.
#[pyfunction]
#[pyo3(signature = (box_size, diameter, separations, density, restitution, kernel, gamma, cutoff_scale))]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
pub fn force<'py>(
    py: Python<'py>,
    box_size: f64,
    diameter: f64,
    separations: PyReadonlyArray1<'py, f64>,
    density: f64,
    restitution: f64,
    kernel: &str,
    gamma: f64,
    cutoff_scale: f64,
) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>)> {
    let state = state(density, restitution, gamma)?;
    if !(cutoff_scale > 0.0 && cutoff_scale.is_finite()) {
        return Err(input_error(
            "cutoff_scale",
            format!("must be in (0, ∞), got {cutoff_scale}"),
        ));
    }
    let kernel = kernel_named(kernel)?;
    let names = [("separation", "separations")];
    let geometry = Geometry::new(box_size, diameter).map_err(|e| renamed(e, &names))?;
    let rs: Vec<f64> = separations.as_array().to_vec();
    let result = py.detach(move || -> casimir::error::Result<(Vec<f64>, Vec<f64>)> {
        for &r in &rs {
            geometry.check_separation(r)?;
        }
        let hydro = Hydrodynamics::new(state);
        let model = PressureModel::new(hydro, Cutoff::for_state(&hydro).scaled(cutoff_scale))?;
        let model = KernelModel::new(model, kernel)?;
        let reg = Regularisation::SubtractLargeK;
        let mut full = Vec::with_capacity(rs.len());
        let mut k2 = Vec::with_capacity(rs.len());
        for &r in &rs {
            full.push(model.reduced_force(&geometry, r, Spectrum::Full, reg)?);
            k2.push(model.reduced_force(&geometry, r, Spectrum::InverseSquare, reg)?);
        }
        Ok((full, k2))
    });
    let (full, k2) = result.map_err(|e| renamed(e, &names))?;
    Ok((full.into_pyarray(py), k2.into_pyarray(py)))
}

/// The flags of the boundary theory that `force_boundary` and
/// `force_momentum` share, named after their Python arguments.
const BOUNDARY_NAMES: [(&str, &str); 5] = [
    ("separation", "separations"),
    ("--spacing", "spacing"),
    ("--wall", "wall"),
    ("--duration", "duration"),
    ("--control", "control"),
];

/// The grid settings and the geometry of each separation, checked as
/// `casimir theory force --method boundary` checks its flags.
fn boundary_plan(
    box_size: f64,
    diameter: f64,
    rs: &[f64],
    spacing: f64,
    wall: &str,
    threads: usize,
) -> casimir::error::Result<(boundary::Settings, Vec<boundary::Setup>)> {
    let geometry = Geometry::new(box_size, diameter)?;
    let settings = boundary::Settings {
        spacing: spacing_flag(spacing, &[box_size], rs)?,
        wall: wall_flag(wall)?,
        threads,
        ..Default::default()
    };
    let setups = rs
        .iter()
        .map(|&r| {
            geometry.check_separation(r)?;
            Ok(boundary::Setup {
                box_size,
                diameter,
                separation: r,
                shape: boundary::Shape::Discs,
            })
        })
        .collect::<casimir::error::Result<_>>()?;
    Ok((settings, setups))
}

/// The boundary theory's F2·D/T0 at each separation R (d) of
/// `separations`, as `casimir theory force --method boundary` computes it
/// (discs with the `wall` condition on a grid of spacing `spacing`,
/// `threads` threads).
#[pyfunction]
#[pyo3(signature = (box_size, diameter, separations, density, restitution, kernel, gamma, spacing, wall, threads))]
#[allow(clippy::too_many_arguments)]
pub fn force_boundary<'py>(
    py: Python<'py>,
    box_size: f64,
    diameter: f64,
    separations: PyReadonlyArray1<'py, f64>,
    density: f64,
    restitution: f64,
    kernel: &str,
    gamma: f64,
    spacing: f64,
    wall: &str,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let state = state(density, restitution, gamma)?;
    let kernel = kernel_named(kernel)?;
    let threads = casimir::parallel::threads_flag(threads, "threads").map_err(to_py)?;
    let rs: Vec<f64> = separations.as_array().to_vec();
    let wall = wall.to_string();
    let result = py.detach(move || -> casimir::error::Result<Vec<f64>> {
        let (settings, setups) = boundary_plan(box_size, diameter, &rs, spacing, &wall, threads)?;
        let hydro = Hydrodynamics::new(state);
        setups
            .iter()
            .map(|setup| Ok(boundary::force(&hydro, setup, &settings)?.of(kernel)))
            .collect()
    });
    Ok(result
        .map_err(|e| renamed(e, &BOUNDARY_NAMES))?
        .into_pyarray(py))
}

/// The centre-of-mass drift past the pair at each separation R (d) of
/// `separations`, as `casimir theory drift` computes it: the drags along
/// and across the line of centres (m/t0), the drift energy (e0 a grain)
/// and its quasi-static share of F·D/T0, along, across and together; with
/// `hermite` (3 or 4 points, `--inertia --hermite`) also the share with the
/// drift flow's inertia, its drift energy (e0 a grain), the drag ratios
/// along and across and the share at the Stokes drag's drift.
#[pyfunction]
#[pyo3(signature = (box_size, diameter, separations, density, restitution, gamma, spacing, wall, hermite))]
#[allow(clippy::too_many_arguments)]
pub fn drift<'py>(
    py: Python<'py>,
    box_size: f64,
    diameter: f64,
    separations: PyReadonlyArray1<'py, f64>,
    density: f64,
    restitution: f64,
    gamma: f64,
    spacing: f64,
    wall: &str,
    hermite: Option<u32>,
) -> PyResult<Vec<Bound<'py, PyArray1<f64>>>> {
    let state = state(density, restitution, gamma)?;
    let rs: Vec<f64> = separations.as_array().to_vec();
    let wall = wall.to_string();
    let width = if hermite.is_some() { 11 } else { 6 };
    let result = py.detach(move || -> casimir::error::Result<Vec<Vec<f64>>> {
        let rule = match hermite {
            None => None,
            Some(3) => Some(Hermite::Three),
            Some(4) => Some(Hermite::Four),
            Some(n) => {
                return Err(Error::input(
                    "hermite",
                    format!("{n} Gauss–Hermite points: 3 or 4"),
                ));
            }
        };
        let (settings, setups) = boundary_plan(box_size, diameter, &rs, spacing, &wall, 1)?;
        let hydro = Hydrodynamics::new(state);
        let mut rows = Vec::new();
        for setup in &setups {
            let (h, wall) = (settings.spacing, settings.wall);
            let s = boundary::drift::drift_share(&hydro, setup, h, wall)?;
            let mut row = s.columns().to_vec();
            if let Some(rule) = rule {
                row.extend(inertial_drift_share(&hydro, setup, h, wall, rule)?.columns());
            }
            rows.push(row);
        }
        Ok(rows)
    });
    let rows = result.map_err(|e| renamed(e, &BOUNDARY_NAMES))?;
    Ok(arrays(py, &rows, width))
}

/// The momentum balance at each separation R (d) of `separations`, as
/// `casimir theory force --method momentum` samples it (the bath's part on
/// 4 replicas of `duration` t0, the internal part on 2 of half of it, with
/// the `control` variate, the noise of `seed`, with `advection` the bath's
/// flow advecting its own momentum and, with `layers`, the bath's part
/// sampled again on the cold layers of that sink; with `remove_drift`
/// both parts sampled again without the centre-of-mass drift).
#[allow(clippy::too_many_arguments)]
fn momentum_forces(
    state: HomogeneousState,
    box_size: f64,
    diameter: f64,
    rs: &[f64],
    spacing: f64,
    wall: &str,
    duration: f64,
    control: &str,
    seed: u64,
    advection: bool,
    layers: Option<thermal::Sink>,
    remove_drift: bool,
    threads: usize,
) -> casimir::error::Result<Vec<balance::ReynoldsForce>> {
    let (settings, setups) = boundary_plan(box_size, diameter, rs, spacing, wall, threads)?;
    if !(duration > 0.0 && duration.is_finite()) {
        return Err(Error::input(
            "--duration",
            format!("must be in (0, ∞) t0, got {duration}"),
        ));
    }
    let settings = boundary::Settings {
        duration,
        control: control_flag(control)?,
        seed,
        advection,
        layers,
        remove_drift,
        ..settings
    };
    let internal = settings.internal_part();
    balance::reynolds_forces(&Hydrodynamics::new(state), &setups, &settings, &internal)
}

/// The momentum balance's F2·D/T0 and its standard error at each
/// separation R (d) of `separations` ([`momentum_forces`]).
#[pyfunction]
#[pyo3(signature = (box_size, diameter, separations, density, restitution, gamma, spacing, wall, duration, control, seed, advection, threads))]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
pub fn force_momentum<'py>(
    py: Python<'py>,
    box_size: f64,
    diameter: f64,
    separations: PyReadonlyArray1<'py, f64>,
    density: f64,
    restitution: f64,
    gamma: f64,
    spacing: f64,
    wall: &str,
    duration: f64,
    control: &str,
    seed: u64,
    advection: bool,
    threads: Option<usize>,
) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>)> {
    let state = state(density, restitution, gamma)?;
    let threads = casimir::parallel::threads_flag(threads, "threads").map_err(to_py)?;
    let rs: Vec<f64> = separations.as_array().to_vec();
    let (wall, control) = (wall.to_string(), control.to_string());
    let result = py.detach(move || -> casimir::error::Result<(Vec<f64>, Vec<f64>)> {
        let forces = momentum_forces(
            state, box_size, diameter, &rs, spacing, &wall, duration, &control, seed, advection,
            None, false, threads,
        )?;
        Ok(forces
            .iter()
            .map(|f| (f.force.mean, f.force.stderr))
            .unzip())
    });
    let (mean, stderr) = result.map_err(|e| renamed(e, &BOUNDARY_NAMES))?;
    Ok((mean.into_pyarray(py), stderr.into_pyarray(py)))
}

/// The momentum balance with the bath's fluctuations also on the cold
/// layers of a kinetic sink of grain–intruder restitution
/// `intruder_restitution` ([`momentum_forces`]): at each separation the
/// adiabatic force, the layered force and the layers' shift of the bath's
/// part, each with its standard error, as the columns `force_momentum`,
/// `force_layers` and `layers_shift` of `casimir theory force --method
/// momentum --intruder-restitution`.
#[pyfunction]
#[pyo3(signature = (box_size, diameter, separations, density, restitution, gamma, spacing, wall, duration, control, seed, advection, intruder_restitution, threads))]
#[allow(clippy::too_many_arguments)]
pub fn force_layers<'py>(
    py: Python<'py>,
    box_size: f64,
    diameter: f64,
    separations: PyReadonlyArray1<'py, f64>,
    density: f64,
    restitution: f64,
    gamma: f64,
    spacing: f64,
    wall: &str,
    duration: f64,
    control: &str,
    seed: u64,
    advection: bool,
    intruder_restitution: f64,
    threads: Option<usize>,
) -> PyResult<Vec<Bound<'py, PyArray1<f64>>>> {
    let state = state(density, restitution, gamma)?;
    let threads = casimir::parallel::threads_flag(threads, "threads").map_err(to_py)?;
    if !(intruder_restitution > 0.0 && intruder_restitution <= 1.0) {
        return Err(input_error(
            "intruder_restitution",
            format!("must be in (0, 1], got {intruder_restitution}"),
        ));
    }
    let rs: Vec<f64> = separations.as_array().to_vec();
    let (wall, control) = (wall.to_string(), control.to_string());
    let sink = thermal::Sink::Kinetic {
        restitution: intruder_restitution,
    };
    let result = py.detach(move || -> casimir::error::Result<Vec<Vec<f64>>> {
        let forces = momentum_forces(
            state,
            box_size,
            diameter,
            &rs,
            spacing,
            &wall,
            duration,
            &control,
            seed,
            advection,
            Some(sink),
            false,
            threads,
        )?;
        let mut rows = Vec::new();
        for f in &forces {
            let l = f
                .layered
                .ok_or_else(|| Error::Runtime("the layered balance was not sampled".into()))?;
            rows.push(vec![
                f.force.mean,
                f.force.stderr,
                l.force.mean,
                l.force.stderr,
                l.shift.estimate.mean,
                l.shift.estimate.stderr,
            ]);
        }
        Ok(rows)
    });
    let rows = result.map_err(|e| renamed(e, &BOUNDARY_NAMES))?;
    Ok(arrays(py, &rows, 6))
}

/// The momentum balance sampled again with the fluid's centre-of-mass
/// velocity removed after every step ([`momentum_forces`]): at each
/// separation the plain force, the drift-free force and the drift's share
/// (plain less drift-free), each with its standard error, as the columns
/// `force_momentum`, `force_drift_free` and `drift_share` of `casimir
/// theory force --method momentum --remove-drift`.
#[pyfunction]
#[pyo3(signature = (box_size, diameter, separations, density, restitution, gamma, spacing, wall, duration, control, seed, advection, threads))]
#[allow(clippy::too_many_arguments)]
pub fn force_drift_free<'py>(
    py: Python<'py>,
    box_size: f64,
    diameter: f64,
    separations: PyReadonlyArray1<'py, f64>,
    density: f64,
    restitution: f64,
    gamma: f64,
    spacing: f64,
    wall: &str,
    duration: f64,
    control: &str,
    seed: u64,
    advection: bool,
    threads: Option<usize>,
) -> PyResult<Vec<Bound<'py, PyArray1<f64>>>> {
    let state = state(density, restitution, gamma)?;
    let threads = casimir::parallel::threads_flag(threads, "threads").map_err(to_py)?;
    let rs: Vec<f64> = separations.as_array().to_vec();
    let (wall, control) = (wall.to_string(), control.to_string());
    let result = py.detach(move || -> casimir::error::Result<Vec<Vec<f64>>> {
        let forces = momentum_forces(
            state, box_size, diameter, &rs, spacing, &wall, duration, &control, seed, advection,
            None, true, threads,
        )?;
        let mut rows = Vec::new();
        for f in &forces {
            let d = f
                .drift_free
                .ok_or_else(|| Error::Runtime("the drift-free balance was not sampled".into()))?;
            rows.push(vec![
                f.force.mean,
                f.force.stderr,
                d.force.mean,
                d.force.stderr,
                d.share.mean,
                d.share.stderr,
            ]);
        }
        Ok(rows)
    });
    let rows = result.map_err(|e| renamed(e, &BOUNDARY_NAMES))?;
    Ok(arrays(py, &rows, 6))
}

/// S_nn, S_nT, S_TT, S_ll, S_tt at each |k| (d⁻¹) of `k`, as `casimir
/// theory structure` computes them.
#[pyfunction]
#[pyo3(signature = (k, density, restitution, gamma))]
#[allow(clippy::type_complexity)]
pub fn structure<'py>(
    py: Python<'py>,
    k: PyReadonlyArray1<'py, f64>,
    density: f64,
    restitution: f64,
    gamma: f64,
) -> PyResult<Vec<Bound<'py, PyArray1<f64>>>> {
    let state = state(density, restitution, gamma)?;
    let ks: Vec<f64> = k.as_array().to_vec();
    if let Some(bad) = ks.iter().find(|k| !(**k > 0.0 && k.is_finite())) {
        return Err(input_error(
            "k",
            format!("must be in (0, ∞) d⁻¹, got {bad}"),
        ));
    }
    let rows = py.detach(move || -> casimir::error::Result<Vec<Vec<f64>>> {
        let hydro = Hydrodynamics::new(state);
        ks.iter()
            .map(|&k| {
                let s = hydro.structure(k).ok_or_else(|| {
                    Error::Runtime(format!("no stationary structure factor at k = {k}"))
                })?;
                Ok(vec![s.nn, s.n_temp, s.temp_temp, s.long, s.trans])
            })
            .collect()
    });
    Ok(arrays(py, &rows.map_err(to_py)?, 5))
}

/// The cold layers' fields and their sink, as `casimir theory layers`
/// computes them: cell centres x, y (d), free fractions, δn̄ (d⁻²) and
/// δT̄ (e0) on the fluid cells, and (flux e0/(d t0), wall length d, wall
/// temperature e0, mean shift e0).
type Layers<'py> = ([Bound<'py, PyArray1<f64>>; 5], (f64, f64, f64, f64));

/// The first-order cold layers of two heat-sinking intruders of diameter
/// `diameter` (d), centres `separation` (d) apart in a box of side
/// `box_size` (d), on cut cells of spacing `spacing` (d), with the kinetic
/// sink of restitution `intruder_restitution` (default: the grains') or a
/// given `sink` (e0 d⁻¹ t0⁻¹).
#[pyfunction]
#[pyo3(signature = (box_size, diameter, separation, density, restitution, gamma, spacing, intruder_restitution, sink))]
#[allow(clippy::too_many_arguments)]
pub fn cold_layers<'py>(
    py: Python<'py>,
    box_size: f64,
    diameter: f64,
    separation: f64,
    density: f64,
    restitution: f64,
    gamma: f64,
    spacing: f64,
    intruder_restitution: Option<f64>,
    sink: Option<f64>,
) -> PyResult<Layers<'py>> {
    use boundary::grid::{Boundary, Grid};
    use boundary::thermal::{self, Sink};
    let state = state(density, restitution, gamma)?;
    let sink = match (sink, intruder_restitution) {
        (Some(_), Some(_)) => {
            return Err(input_error(
                "sink",
                "a given sink takes no intruder_restitution (that sets the kinetic one)",
            ));
        }
        (Some(q), None) => Sink::PerLength(q),
        (None, a) => Sink::Kinetic {
            restitution: a.unwrap_or(restitution),
        },
    };
    let result = py.detach(move || -> casimir::error::Result<_> {
        spacing_flag(spacing, &[box_size], &[separation])?;
        if !(diameter > 0.0 && diameter.is_finite()) {
            return Err(Error::input(
                "diameter",
                format!("must be in (0, ∞) d, got {diameter}"),
            ));
        }
        let setup = boundary::Setup {
            box_size,
            diameter,
            separation,
            shape: boundary::Shape::Discs,
        };
        setup.check(spacing)?;
        let grid = Grid::with_boundary(
            box_size,
            box_size,
            spacing,
            &setup.obstacles(),
            Boundary::Cut,
        )?;
        let layers = thermal::cold_layers(&grid, &Hydrodynamics::new(state), sink)?;
        let fluid: Vec<usize> = (0..grid.cells()).filter(|&k| grid.is_fluid(k)).collect();
        let pick = |f: &dyn Fn(usize) -> f64| fluid.iter().map(|&k| f(k)).collect::<Vec<_>>();
        let columns = [
            pick(&|k| grid.centre(k).0),
            pick(&|k| grid.centre(k).1),
            pick(&|k| grid.cell_fraction[k]),
            pick(&|k| layers.fields.n[k]),
            pick(&|k| layers.fields.t[k]),
        ];
        let summary = (
            layers.flux,
            layers.wall_length,
            layers.wall_temperature,
            layers.mean_shift,
        );
        Ok((columns, summary))
    });
    let names = [
        ("--spacing", "spacing"),
        ("restitution", "intruder_restitution"),
    ];
    let (columns, summary) = result.map_err(|e| renamed(e, &names))?;
    Ok((columns.map(|c| c.into_pyarray(py)), summary))
}
