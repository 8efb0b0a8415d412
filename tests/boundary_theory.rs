//! The boundary theory (src/theory/boundary) against its exact twins: the
//! sampled (Langevin) and the adjoint solutions of the grid equations
//! against the exact sum over the grid's Fourier modes without walls, the
//! two solutions against each other next to a wall, and the grid's
//! periodic rectangles against the k-sum of src/theory/force.rs.

use casimir::theory::boundary::discrete;
use casimir::theory::boundary::grid::{Grid, Obstacle};
use casimir::theory::boundary::langevin::{Coefficients, Integrator, Wall};
use casimir::theory::boundary::{self, Settings, adjoint};
use casimir::theory::force::{Geometry, KernelModel, PressureKernel};
use casimir::theory::hydro::Hydrodynamics;
use casimir::theory::ksum::{Cutoff, PressureModel, Regularisation, Spectrum};
use casimir::theory::meanfield::HomogeneousState;

/// The reference state of Cattuto et al. (2006): n = 0.366, α = 0.8, Γ = 1.
fn hydro() -> Hydrodynamics {
    Hydrodynamics::new(HomogeneousState::driven(0.366, 0.8, 1.0))
}

/// Without walls the sampled solution must give the exact stationary
/// moments of Heun's step (discrete::cell_moments with its dt) for the
/// local ⟨δn²⟩ and ⟨δn δT⟩ and for the box's lowest density mode, within
/// 4 standard errors (16 batch means of 100 t0); and that mode must be
/// the continuum S_nn(2π/L) of `casimir theory structure` within the grid's
/// (kh)²/12 and the same statistics.
#[test]
fn sampled_grid_without_walls_has_the_exact_grid_moments_and_the_bulk_structure() {
    let h = hydro();
    let (l, sp) = (16.0, 1.0);
    let grid = Grid::new(l, l, sp, &[]).unwrap();
    let settings = Settings {
        spacing: sp,
        duration: 400.0,
        replicas: 4,
        batches: 4,
        threads: 2,
        ..Default::default()
    };
    let s = boundary::simulate(&h, &grid, &settings).unwrap();
    let dt = s.cost.time_step;
    let est = |f: &dyn Fn(&boundary::Batch) -> f64| {
        boundary::Estimate::of(&s.batches.iter().map(f).collect::<Vec<_>>())
    };
    let exact = discrete::cell_moments(&h, l, l, sp, Some(dt)).unwrap();
    let nn = est(&|b| b.cell_nn);
    let nt = est(&|b| b.cell_nt);
    assert!(
        (nn.mean - exact.nn).abs() < 4.0 * nn.stderr,
        "⟨δn²⟩ {nn:?} vs {}",
        exact.nn
    );
    assert!(
        (nt.mean - exact.n_temp).abs() < 4.0 * nt.stderr,
        "⟨δnδT⟩ {nt:?} vs {}",
        exact.n_temp
    );
    let mode = est(&|b| b.lowest_mode_nn);
    let s1 = discrete::mode_symbol(1, l, sp);
    let heun = discrete::heun_covariance(&h, s1, dt).unwrap()[0][0];
    assert!(
        (mode.mean - heun).abs() < 4.0 * mode.stderr,
        "S_nn {mode:?} vs {heun}"
    );
    let k = std::f64::consts::TAU / l;
    let bulk = h.structure(k).unwrap().nn;
    let grid_error = (k * sp).powi(2) / 12.0 * bulk;
    assert!(
        (mode.mean - bulk).abs() < 4.0 * mode.stderr + grid_error,
        "S_nn {mode:?} vs theory structure {bulk}"
    );
}

/// Without walls the adjoint integrals give the exact grid sum in the
/// continuum time limit (discrete::cell_moments with dt = None) to 10⁻³:
/// the trapezoid rule on the growing steps is the only approximation.
#[test]
fn adjoint_covariance_equals_the_exact_grid_sum_without_walls() {
    let h = hydro();
    for (l, sp) in [(16.0, 1.0), (8.0, 0.5)] {
        let grid = Grid::new(l, l, sp, &[]).unwrap();
        let coef = Coefficients::of(&h, Wall::NoSlip);
        let dt = boundary::ADJOINT_STEP * coef.stable_time_step(sp);
        let horizon = 8.0 * casimir::theory::hydro::shear_relaxation_time(&h.state, l);
        let m = adjoint::cell_moments(
            &grid,
            &coef,
            &[adjoint::NoiseForm::new(coef)],
            3,
            horizon,
            dt,
        )[0];
        let exact = discrete::cell_moments(&h, l, l, sp, None).unwrap();
        assert!(
            (m.nn / exact.nn - 1.0).abs() < 1e-3,
            "h = {sp}: {} vs {}",
            m.nn,
            exact.nn
        );
        assert!(
            (m.nt / exact.n_temp - 1.0).abs() < 1e-3,
            "h = {sp}: {} vs {}",
            m.nt,
            exact.n_temp
        );
    }
}

/// Next to a wall the two solutions are independent (one samples the
/// noise face by face, the other integrates its covariance form), so they
/// must agree at wall cells too: ⟨δn²⟩ and ⟨δn δT⟩ of the bath's noise at
/// cells touching a disc, on a corner of its staircase and on its flat
/// side, for both wall conditions, within 4 standard errors plus the Heun
/// bias of the same grid without walls (a bound on the step's O(dt²)
/// error). The wall moves ⟨δn²⟩ by more than that tolerance, so a wall
/// term missing from either solution fails here.
#[test]
fn sampled_and_adjoint_solutions_agree_at_wall_cells() {
    // The bath's noise alone: its local moments are 30 times smaller than
    // the internal noise's and change by tens of percent at a wall, so
    // affordable sampling resolves the wall (the internal noise is checked
    // cell by cell without walls above, and by the adjoint twin).
    let mut h = hydro();
    h.noise.internal = false;
    let (l, sp) = (12.0, 1.0);
    let disc = Obstacle::Disc {
        x: 6.0,
        y: 6.0,
        radius: 2.5,
    };
    let grid = Grid::new(l, l, sp, &[disc]).unwrap();
    let cells: Vec<usize> = {
        let mut w: Vec<_> = grid.walls.iter().map(|w| w.cell).collect();
        w.sort();
        w.dedup();
        vec![w[0], w[w.len() / 2]]
    };
    let bulk_exact = discrete::cell_moments(&h, l, l, sp, None).unwrap();
    for wall in [Wall::NoSlip, Wall::Slip] {
        let coef = Coefficients::of(&h, wall);
        let dt = coef.stable_time_step(sp);
        let heun = discrete::cell_moments(&h, l, l, sp, Some(dt)).unwrap();
        let bias = [
            (heun.nn - bulk_exact.nn).abs(),
            (heun.n_temp - bulk_exact.n_temp).abs(),
        ];
        let horizon = 8.0 * casimir::theory::hydro::shear_relaxation_time(&h.state, l);
        let exact: Vec<_> = cells
            .iter()
            .map(|&c| {
                adjoint::cell_moments(
                    &grid,
                    &coef,
                    &[adjoint::NoiseForm::new(coef)],
                    c,
                    horizon,
                    1.4 * dt,
                )[0]
            })
            .collect();
        // 8 replicas × 250 t0, 8 batch means each.
        let mut batches: Vec<Vec<[f64; 2]>> = vec![Vec::new(); cells.len()];
        for r in 0..8 {
            let mut it = Integrator::new(grid.clone(), coef, dt, 7, r);
            for _ in 0..(40.0 / dt) as usize {
                it.step();
            }
            for _ in 0..8 {
                let mut acc = vec![[0.0; 2]; cells.len()];
                let steps = (250.0 / 8.0 / dt) as usize;
                for _ in 0..steps {
                    it.step();
                    for (a, &c) in acc.iter_mut().zip(&cells) {
                        a[0] += it.fields.n[c] * it.fields.n[c];
                        a[1] += it.fields.n[c] * it.fields.t[c];
                    }
                }
                for (b, a) in batches.iter_mut().zip(&acc) {
                    b.push([a[0] / steps as f64, a[1] / steps as f64]);
                }
            }
        }
        for ((b, e), &c) in batches.iter().zip(&exact).zip(&cells) {
            for (i, want) in [e.nn, e.nt].into_iter().enumerate() {
                let got = boundary::Estimate::of(&b.iter().map(|x| x[i]).collect::<Vec<_>>());
                let tol = 4.0 * got.stderr + bias[i];
                assert!(
                    (got.mean - want).abs() < tol,
                    "{wall:?}, cell {c}, moment {i}: sampled {got:?} vs adjoint {want} (tolerance {tol})"
                );
                let away = [bulk_exact.nn, bulk_exact.n_temp][i];
                if i == 0 {
                    assert!(
                        (want - away).abs() > tol,
                        "{wall:?}: the wall changes ⟨δn²⟩ by less than the tolerance"
                    );
                }
            }
        }
    }
}

/// With the correlations cut, i.e. the gap and the outside as two
/// independent periodic rectangles a × D of the grid, the grid gives the
/// k-sum of Cattuto et al. (src/theory/force.rs): the two differ only in
/// the cutoff (the grid's square Brillouin zone against the circle
/// |k| < 2π/max(d, l0)) and in the grid's difference symbols, which the
/// kernel's k⁻² tail makes a 2% matter. The k = 0 mode, absent from both,
/// is removed from a closed rectangle's large-k constant f(∞)/(ab), which
/// the k-sum subtracts for every mode: it is added back.
#[test]
fn grid_rectangles_with_correlations_cut_reproduce_the_k_sum() {
    let h = hydro();
    let model = PressureModel::new(h, Cutoff::for_state(&h)).unwrap();
    let km = KernelModel::new(model, PressureKernel::Elastic).unwrap();
    let t0 = h.state.temperature;
    let d = 8.0;
    for (l, r) in [(60.0, 12.0), (60.0, 20.0), (80.0, 30.0)] {
        let ksum = km
            .reduced_force(
                &Geometry::new(l, d).unwrap(),
                r,
                Spectrum::Full,
                Regularisation::SubtractLargeK,
            )
            .unwrap();
        for sp in [1.0, 0.5] {
            let pressure = |a: f64| {
                let c = discrete::cell_moments(&h, a, d, sp, None).unwrap();
                h.pressure_kernel(&c) + model.kernel_at_infinity / (a * d)
            };
            let grid = d * (pressure(r - d) - pressure(l - r - d)) * d / t0;
            assert!(
                (grid - ksum).abs() < 0.02 * ksum.abs(),
                "L = {l}, R = {r}, h = {sp}: grid {grid} vs k-sum {ksum}"
            );
        }
    }
}

/// The boundary theory refuses a geometry the grid cannot hold
/// symmetrically, naming the key.
#[test]
fn boundary_theory_refuses_an_off_grid_separation() {
    let setup = boundary::Setup {
        box_size: 60.0,
        diameter: 8.0,
        separation: 20.3,
        shape: boundary::Shape::Discs,
    };
    let e = boundary::force(&hydro(), &setup, &Settings::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("separation") && e.contains("whole number"),
        "{e}"
    );
}
