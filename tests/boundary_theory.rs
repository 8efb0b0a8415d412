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

/// `casimir theory` flags as the binary parses them.
fn parse(args: &[&str]) -> Result<casimir::cli::theory::TheoryArgs, clap::Error> {
    use clap::Parser;
    #[derive(Parser, Debug)]
    struct Cli {
        #[command(flatten)]
        args: casimir::cli::theory::TheoryArgs,
    }
    let mut all = vec!["casimir-theory"];
    all.extend_from_slice(args);
    Cli::try_parse_from(all).map(|c| c.args)
}

/// `casimir theory force --method boundary` writes the k-sum's columns
/// and `force_boundary`, the library's value for the same geometry, and
/// refuses a bad method or spacing naming the flag.
#[test]
fn theory_force_method_boundary_writes_the_library_value() {
    use casimir::cli::theory;
    use casimir::error::Error;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("f.csv");
    let out = path.to_str().unwrap();
    // A small box (24 d, intruders of 4 d) keeps it to a second.
    let flags = [
        "force",
        "--method",
        "boundary",
        "--box",
        "24",
        "--diameter",
        "4",
        "--from",
        "8",
        "--to",
        "8",
        "--step",
        "2",
        "--threads",
        "2",
        "--out",
        out,
    ];
    theory::run(&parse(&flags).unwrap()).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("separation,force_full,force_k2,force_boundary")
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 1);
    for row in &rows {
        let setup = boundary::Setup {
            box_size: 24.0,
            diameter: 4.0,
            separation: row[0],
            shape: boundary::Shape::Discs,
        };
        let want = boundary::force(&hydro(), &setup, &Settings::default())
            .unwrap()
            .elastic;
        assert!(
            (row[3] - want).abs() <= 1e-12 * want.abs().max(1e-9),
            "{row:?} vs {want}"
        );
    }
    let svg = std::fs::read_to_string(dir.path().join("f.svg")).unwrap();
    assert!(svg.contains("boundary, L = 24"));
    let key = |args: &[&str]| match parse(args).map(|a| theory::run(&a)) {
        Ok(Err(Error::Input(e))) => e.key,
        other => panic!("{args:?}: expected an input error, got {other:?}"),
    };
    let mut bad = flags;
    bad[14] = "0";
    assert_eq!(key(&bad), "--threads");
    let with = |extra: &[&'static str]| {
        let mut v: Vec<&str> = flags.to_vec();
        v.extend_from_slice(extra);
        v
    };
    assert_eq!(key(&with(&["--spacing", "0.7"])), "--spacing");
    assert_eq!(key(&with(&["--spacing", "-1"])), "--spacing");
    assert!(parse(&with(&["--method", "fourier"])).is_err());
}

/// `casimir theory force --method momentum` adds `force_momentum` and its
/// error, the library's `balance::reynolds_force` for the same settings (the
/// bath's part on 4 replicas of --duration, the internal part on 2 of
/// half of it), bit for bit since both are seeded alike, with each
/// `--wall` and `--control`, another `--seed` and `--advection`, and
/// refuses a duration that is not positive naming the flag.
#[test]
fn theory_force_method_momentum_writes_the_library_value() {
    use casimir::cli::theory;
    use casimir::error::Error;
    use casimir::theory::boundary::balance;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.csv");
    let out = path.to_str().unwrap();
    let mut flags = vec![
        "force",
        "--method",
        "momentum",
        "--box",
        "16",
        "--diameter",
        "4",
        "--from",
        "6",
        "--to",
        "6",
        "--step",
        "2",
        "--threads",
        "2",
        "--duration",
        "40",
        "--out",
        out,
    ];
    // The header and the one row of the table a run wrote.
    let table = || {
        let text = std::fs::read_to_string(&path).unwrap();
        let mut lines = text.lines();
        let header = lines.next().unwrap().to_string();
        let row: Vec<f64> = lines
            .next()
            .unwrap()
            .split(',')
            .map(|x| x.parse().unwrap())
            .collect();
        (header, row)
    };
    theory::run(&parse(&flags).unwrap()).unwrap();
    let (header, row) = table();
    assert_eq!(
        header,
        "separation,force_full,force_k2,force_boundary,force_momentum,force_momentum_stderr"
    );
    let setup = boundary::Setup {
        box_size: 16.0,
        diameter: 4.0,
        separation: 6.0,
        shape: boundary::Shape::Discs,
    };
    let settings = Settings {
        duration: 40.0,
        threads: 1,
        ..Default::default()
    };
    let internal = Settings {
        duration: 20.0,
        replicas: 2,
        ..settings
    };
    let want = balance::reynolds_force(&hydro(), &setup, &settings, &internal).unwrap();
    assert_eq!((row[4], row[5]), (want.force.mean, want.force.stderr));
    assert!(want.force.stderr > 0.0 && want.force.mean.is_finite());
    let svg = std::fs::read_to_string(dir.path().join("m.svg")).unwrap();
    assert!(svg.contains("momentum balance, L = 16"));
    // `--wall slip` reaches the library: its value is the slip wall's,
    // which differs from the no-slip one.
    let mut slip = flags.clone();
    slip.extend(["--wall", "slip"]);
    theory::run(&parse(&slip).unwrap()).unwrap();
    let (_, row) = table();
    let slip_settings = Settings {
        wall: boundary::Wall::Slip,
        ..settings
    };
    let slip_internal = Settings {
        wall: boundary::Wall::Slip,
        ..internal
    };
    let want_slip =
        balance::reynolds_force(&hydro(), &setup, &slip_settings, &slip_internal).unwrap();
    assert_eq!(row[4], want_slip.force.mean);
    assert_ne!(want_slip.force.mean, want.force.mean);
    // `--wall free-slip` reaches it on cut cells, where the uniform-mean
    // wall sum is not defined: its column is NaN, and `--method boundary`
    // refuses the wall naming it.
    // (R = 7 d: cut cells need two cells across each gap, which the
    // 1 d gap at R = 6 d is not.)
    let mut free = flags.clone();
    free[8] = "7";
    free[10] = "7";
    free.extend(["--wall", "free-slip"]);
    theory::run(&parse(&free).unwrap()).unwrap();
    let (_, row) = table();
    let free_settings = Settings {
        wall: boundary::Wall::FreeSlip,
        ..settings
    };
    let free_internal = Settings {
        wall: boundary::Wall::FreeSlip,
        ..internal
    };
    let free_setup = boundary::Setup {
        separation: 7.0,
        ..setup
    };
    let want_free =
        balance::reynolds_force(&hydro(), &free_setup, &free_settings, &free_internal).unwrap();
    assert!(row[3].is_nan());
    assert_eq!(row[4], want_free.force.mean);
    assert_ne!(want_free.force.mean, want_slip.force.mean);
    match boundary::force(&hydro(), &free_setup, &free_settings) {
        Err(Error::Input(e)) => assert_eq!(e.key, "wall"),
        other => panic!("expected an input error, got {other:?}"),
    }
    // `--control none --seed 5` reaches it too: the plain mean of another
    // noise stream.
    let mut plain = flags.clone();
    plain.extend(["--control", "none", "--seed", "5"]);
    theory::run(&parse(&plain).unwrap()).unwrap();
    let (_, row) = table();
    let plain_settings = Settings {
        control: boundary::Control::None,
        seed: 5,
        ..settings
    };
    let plain_internal = Settings {
        control: boundary::Control::None,
        seed: 5,
        ..internal
    };
    let want_plain =
        balance::reynolds_force(&hydro(), &setup, &plain_settings, &plain_internal).unwrap();
    assert_eq!(row[4], want_plain.force.mean);
    assert_ne!(want_plain.force.mean, want.force.mean);
    // `--advection` reaches it: the bath's flow advects itself, the
    // internal part stays linear.
    let mut advected = flags.clone();
    advected.push("--advection");
    theory::run(&parse(&advected).unwrap()).unwrap();
    let (_, row) = table();
    let advected_settings = Settings {
        advection: true,
        ..settings
    };
    let want_advected =
        balance::reynolds_force(&hydro(), &setup, &advected_settings, &internal).unwrap();
    assert_eq!(row[4], want_advected.force.mean);
    assert_ne!(want_advected.force.mean, want.force.mean);
    assert_eq!(want_advected.internal, want.internal);
    // Only the advected flow is watched for its Courant number: here at
    // the stable step the bath's flow is far from the limit (its speeds
    // are a fraction of the thermal speed, docs/model.md, section 11).
    assert_eq!(want.courant, 0.0);
    assert!(
        want_advected.courant > 0.0 && want_advected.courant < 0.2 * balance::COURANT_LIMIT,
        "Courant number {}",
        want_advected.courant
    );
    assert!(parse(&[&flags[..], &["--wall", "rough"]].concat()).is_err());
    assert!(parse(&[&flags[..], &["--control", "mirror"]].concat()).is_err());
    // `--intruder-restitution` samples the bath's part again on the cold
    // layers, beside an adiabatic part that stays bit for bit the same.
    let layered_flags = [&flags[..], &["--intruder-restitution", "0.7"]].concat();
    theory::run(&parse(&layered_flags).unwrap()).unwrap();
    let (header, row) = table();
    assert!(header.ends_with(
        "force_momentum_stderr,force_layers,force_layers_stderr,layers_shift,layers_shift_stderr"
    ));
    let layered_settings = Settings {
        layers: Some(boundary::thermal::Sink::Kinetic { restitution: 0.7 }),
        ..settings
    };
    let want_layered =
        balance::reynolds_force(&hydro(), &setup, &layered_settings, &internal).unwrap();
    let l = want_layered.layered.unwrap();
    assert_eq!(want_layered.force, want.force);
    assert_eq!(row[4], want.force.mean);
    assert_eq!(
        row[6..10],
        [
            l.force.mean,
            l.force.stderr,
            l.shift.estimate.mean,
            l.shift.estimate.stderr
        ]
    );
    assert!(l.shift.estimate.mean != 0.0 && l.shift.estimate.stderr > 0.0);
    for (extra, bad) in [
        (
            &["--intruder-restitution", "1.5"][..],
            "--intruder-restitution",
        ),
        (
            &["--intruder-restitution", "0"][..],
            "--intruder-restitution",
        ),
    ] {
        match parse(&[&flags[..], extra].concat()).map(|a| theory::run(&a)) {
            Ok(Err(Error::Input(e))) => assert_eq!(e.key, bad),
            other => panic!("expected an input error, got {other:?}"),
        }
    }
    let boundary_flags: Vec<&str> = [&flags[..], &["--intruder-restitution", "0.7"]]
        .concat()
        .into_iter()
        .map(|f| if f == "momentum" { "boundary" } else { f })
        .filter(|f| *f != "--duration" && *f != "40")
        .collect();
    match parse(&boundary_flags).map(|a| theory::run(&a)) {
        Ok(Err(Error::Input(e))) => assert_eq!(e.key, "--intruder-restitution"),
        other => panic!("expected an input error, got {other:?}"),
    }
    flags[16] = "0";
    match parse(&flags).map(|a| theory::run(&a)) {
        Ok(Err(Error::Input(e))) => assert_eq!(e.key, "--duration"),
        other => panic!("expected an input error, got {other:?}"),
    }
}

/// `--remove-drift` samples both parts again with the centre-of-mass
/// velocity removed, beside plain parts that stay bit for bit the same,
/// and writes the library's drift-free force and the drift's share. With
/// the plain mean (`--control none`) the share is exactly the plain force
/// less the drift-free one, batch by batch on the same noise. It is
/// refused beside `--intruder-restitution`, naming the flag.
#[test]
fn theory_force_remove_drift_writes_the_library_value() {
    use casimir::cli::theory;
    use casimir::error::Error;
    use casimir::theory::boundary::balance;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("d.csv");
    let flags = [
        "force",
        "--method",
        "momentum",
        "--box",
        "16",
        "--diameter",
        "4",
        "--from",
        "6",
        "--to",
        "6",
        "--step",
        "2",
        "--threads",
        "2",
        "--duration",
        "40",
        "--control",
        "none",
        "--remove-drift",
        "--out",
        path.to_str().unwrap(),
    ];
    theory::run(&parse(&flags).unwrap()).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    assert!(lines.next().unwrap().ends_with(
        "force_momentum_stderr,force_drift_free,force_drift_free_stderr,drift_share,drift_share_stderr"
    ));
    let row: Vec<f64> = lines
        .next()
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    let setup = boundary::Setup {
        box_size: 16.0,
        diameter: 4.0,
        separation: 6.0,
        shape: boundary::Shape::Discs,
    };
    let plain = Settings {
        duration: 40.0,
        threads: 1,
        control: boundary::Control::None,
        ..Default::default()
    };
    let internal = Settings {
        duration: 20.0,
        replicas: 2,
        ..plain
    };
    let free = Settings {
        remove_drift: true,
        ..plain
    };
    let want_plain = balance::reynolds_force(&hydro(), &setup, &plain, &internal).unwrap();
    let want = balance::reynolds_force(&hydro(), &setup, &free, &internal).unwrap();
    let f = want.drift_free.unwrap();
    assert_eq!(want.force, want_plain.force);
    assert!(want_plain.drift_free.is_none());
    assert_eq!(
        row[4..10],
        [
            want.force.mean,
            want.force.stderr,
            f.force.mean,
            f.force.stderr,
            f.share.mean,
            f.share.stderr
        ]
    );
    assert!(
        (f.share.mean - (want.force.mean - f.force.mean)).abs()
            < 1e-10 * (want.force.mean.abs() + f.force.mean.abs()),
        "share {:?}, plain {:?}, drift-free {:?}",
        f.share,
        want.force,
        f.force
    );
    assert!(f.force.mean != want.force.mean && f.share.stderr > 0.0);
    let both = [&flags[..], &["--intruder-restitution", "0.7"]].concat();
    match parse(&both).map(|a| theory::run(&a)) {
        Ok(Err(Error::Input(e))) => assert_eq!(e.key, "--remove-drift"),
        other => panic!("expected an input error, got {other:?}"),
    }
    let layered_free = Settings {
        layers: Some(boundary::thermal::Sink::Kinetic { restitution: 0.7 }),
        ..free
    };
    match balance::reynolds_force(&hydro(), &setup, &layered_free, &internal) {
        Err(Error::Input(e)) => assert_eq!(e.key, "remove_drift"),
        other => panic!("expected an input error, got {other:?}"),
    }
}

/// `casimir theory drift` writes the library's drag, drift energy and
/// quasi-static share at each separation (and its figure), and names the
/// flag of a bad range, spacing or diameter.
#[test]
fn theory_drift_writes_the_library_value() {
    use casimir::cli::theory;
    use casimir::error::Error;
    use casimir::theory::boundary::drift;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("drift.csv");
    let out = path.to_str().unwrap();
    let flags = [
        "drift", "--box", "30", "--from", "12", "--to", "15", "--step", "3", "--out", out,
    ];
    theory::run(&parse(&flags).unwrap()).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "separation_d,drag_x_m_per_t0,drag_y_m_per_t0,drift_energy_e0,share_along,share_across,drift_share"
    );
    for (line, r) in lines.zip([12.0, 15.0]) {
        let row: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        let setup = boundary::Setup {
            box_size: 30.0,
            diameter: 8.0,
            separation: r,
            shape: boundary::Shape::Discs,
        };
        let s = drift::drift_share(&hydro(), &setup, 1.0, boundary::Wall::NoSlip).unwrap();
        assert_eq!(
            row,
            [
                r,
                s.drift.drag_x,
                s.drift.drag_y,
                s.drift.energy,
                s.along,
                s.across,
                s.force
            ]
        );
    }
    assert!(dir.path().join("drift.svg").exists());
    // Each flag once: the given value in place of the run's own.
    let with = |flag: &'static str, value: &'static str| -> Vec<&str> {
        let mut all: Vec<&str> = flags.to_vec();
        match all.iter().position(|f| *f == flag) {
            Some(i) => all[i + 1] = value,
            None => all.extend([flag, value]),
        }
        all
    };
    for (flag, value) in [
        ("--from", "8"),
        ("--to", "21"),
        ("--spacing", "0.7"),
        ("--diameter", "-1"),
        ("--step", "0"),
    ] {
        match parse(&with(flag, value)).map(|a| theory::run(&a)) {
            Ok(Err(Error::Input(e))) => assert_eq!(e.key, flag, "{flag} {value}"),
            other => panic!("{flag} {value}: expected an input error, got {other:?}"),
        }
    }
    assert!(parse(&[&flags[..], &["--wall", "rough"]].concat()).is_err());
}

/// `casimir theory drift --inertia` adds the library's share with the
/// drift flow's inertia and its drag ratios to the quasi-static columns,
/// by the rule `--hermite` names; `--hermite` without `--inertia` and a
/// rule it does not know are refused.
#[test]
fn theory_drift_inertia_writes_the_library_value() {
    use casimir::cli::theory;
    use casimir::theory::boundary::inertia::{Hermite, inertial_drift_share};
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("inertia.csv");
    let out = path.to_str().unwrap();
    let flags = [
        "drift",
        "--box",
        "30",
        "--from",
        "12",
        "--to",
        "12",
        "--inertia",
        "--hermite",
        "3",
        "--out",
        out,
    ];
    theory::run(&parse(&flags).unwrap()).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    assert!(
        lines
            .next()
            .unwrap()
            .ends_with(",drift_share,share_inertial,drift_energy_inertial_e0,drag_ratio_along,drag_ratio_across,share_inertial_stokes_drift")
    );
    let row: Vec<f64> = lines
        .next()
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    let setup = boundary::Setup {
        box_size: 30.0,
        diameter: 8.0,
        separation: 12.0,
        shape: boundary::Shape::Discs,
    };
    let s = inertial_drift_share(
        &hydro(),
        &setup,
        1.0,
        boundary::Wall::NoSlip,
        Hermite::Three,
    )
    .unwrap();
    assert_eq!(
        row[7..],
        [
            s.force,
            s.energy,
            s.drag_ratio[0],
            s.drag_ratio[1],
            s.force_stokes_drift
        ]
    );
    assert!(
        parse(&[
            "drift",
            "--box",
            "30",
            "--from",
            "12",
            "--to",
            "12",
            "--hermite",
            "3"
        ])
        .is_err()
    );
    assert!(parse(&[&flags[..7], &["--inertia", "--hermite", "5"]].concat()).is_err());
}

/// No flag of `casimir theory force` is silently ignored: the sampled
/// momentum balance's flags (`--duration`, `--control`, `--seed`,
/// `--advection`, `--remove-drift`) are refused with `--method boundary` and `ksum`, and the
/// grid's (`--spacing`, `--wall`, `--threads`) with `ksum`, each with an
/// input error naming the flag; with the method that reads them they pass.
#[test]
fn theory_force_refuses_a_flag_its_method_does_not_read() {
    use casimir::cli::theory;
    use casimir::error::Error;
    let base = [
        "force",
        "--box",
        "16",
        "--diameter",
        "4",
        "--from",
        "6",
        "--to",
        "6",
        "--step",
        "2",
    ];
    let sampled: [&[&str]; 5] = [
        &["--duration", "40"],
        &["--control", "none"],
        &["--seed", "5"],
        &["--advection"],
        &["--remove-drift"],
    ];
    let grid: [&[&str]; 3] = [
        &["--spacing", "1"],
        &["--wall", "slip"],
        &["--threads", "1"],
    ];
    let refused = |method: &str, flag: &[&str]| {
        let args = [&base[..], &["--method", method], flag].concat();
        match parse(&args).map(|a| theory::run(&a)) {
            Ok(Err(Error::Input(e))) => assert_eq!(e.key, flag[0], "--method {method}"),
            other => panic!("--method {method} {flag:?}: expected an input error, got {other:?}"),
        }
    };
    for flag in sampled {
        refused("boundary", flag);
        refused("ksum", flag);
    }
    for flag in grid {
        refused("ksum", flag);
    }
    // The grid's flags are read by --method boundary (its check passes:
    // the run goes on to a table).
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("b.csv");
    let mut args = [&base[..], &["--method", "boundary"]].concat();
    for flag in grid {
        args.extend_from_slice(flag);
    }
    args.extend(["--out", out.to_str().unwrap()]);
    theory::run(&parse(&args).unwrap()).unwrap();
    assert!(
        std::fs::read_to_string(&out)
            .unwrap()
            .contains("force_boundary")
    );
}

/// The rows of docs/force-table.md: (L, R, measured, error, boundary).
fn documented_table() -> Vec<[f64; 5]> {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/force-table.md"))
        .expect("docs/force-table.md");
    let number = |s: &str| s.trim().replace('−', "-").parse::<f64>().unwrap();
    text.lines()
        .filter(|l| l.starts_with("| 60 |") || l.starts_with("| 80 |"))
        .map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            let (m, e) = cells[4].split_once('±').unwrap();
            [
                number(cells[1]),
                number(cells[2]),
                number(m),
                number(e),
                number(cells[7]),
            ]
        })
        .collect()
}

fn boundary_at(l: f64, r: f64, spacing: f64) -> f64 {
    let setup = boundary::Setup {
        box_size: l,
        diameter: 8.0,
        separation: r,
        shape: boundary::Shape::Discs,
    };
    let settings = Settings {
        spacing,
        threads: 2,
        ..Default::default()
    };
    boundary::force(&hydro(), &setup, &settings)
        .unwrap()
        .elastic
}

/// The measured table and the theory meet in CI: the boundary-theory
/// column of docs/force-table.md at L = 60 d, R = 20 d is what the code
/// computes (to the 3 printed decimals), and the documented verdict holds
/// there: the theory is more than 3 measured errors below the measured
/// force. (Every row: the ignored test below.)
#[test]
fn documented_boundary_column_is_what_the_theory_computes() {
    let rows = documented_table();
    assert_eq!(rows.len(), 6, "six measured points");
    let row = rows.iter().find(|r| r[0] == 60.0 && r[1] == 20.0).unwrap();
    let f = boundary_at(60.0, 20.0, 1.0);
    assert!(
        (f - row[4]).abs() < 6e-4,
        "computed {f} against documented {}",
        row[4]
    );
    assert!(
        row[2] - f > 3.0 * row[3],
        "measured {} ± {} against {f}",
        row[2],
        row[3]
    );
}

/// Every row of the boundary-theory column of docs/force-table.md (about
/// 10 minutes on 2 cores).
#[test]
#[ignore]
fn documented_boundary_column_holds_at_every_point() {
    for row in documented_table() {
        let f = boundary_at(row[0], row[1], 1.0);
        assert!(
            (f - row[4]).abs() < 6e-4,
            "L = {}, R = {}: computed {f} against documented {}",
            row[0],
            row[1],
            row[4]
        );
    }
}

/// The momentum balance with slip walls and the bath's flow advecting
/// itself (`--wall slip --advection`, the default sampling and seed) at
/// L = 60 d, R = 20 and 24 d against the measured table of
/// docs/force-table.md, within the goal's tolerance: 20% of the measured
/// force or its error, whichever is larger. The noise of each grid depends
/// only on its size, seed and replica, so these are the values of the
/// four-separation run in docs/model.md (section 11, "The flow's
/// self-advection"). About 25 minutes on 2 cores.
#[test]
#[ignore]
fn advected_momentum_balance_meets_the_measured_force_at_long_range() {
    use casimir::theory::boundary::balance;
    let settings = Settings {
        wall: Wall::Slip,
        advection: true,
        duration: 4000.0,
        threads: 2,
        ..Default::default()
    };
    let rows: Vec<[f64; 5]> = documented_table()
        .into_iter()
        .filter(|r| r[0] == 60.0 && r[1] >= 20.0)
        .collect();
    assert_eq!(rows.len(), 2);
    let setups: Vec<_> = rows
        .iter()
        .map(|r| boundary::Setup {
            box_size: 60.0,
            diameter: 8.0,
            separation: r[1],
            shape: boundary::Shape::Discs,
        })
        .collect();
    let forces =
        balance::reynolds_forces(&hydro(), &setups, &settings, &settings.internal_part()).unwrap();
    for (row, f) in rows.iter().zip(&forces) {
        let tolerance = (0.2 * row[2].abs()).max(row[3]);
        assert!(
            (f.force.mean - row[2]).abs() < tolerance,
            "R = {}: {} ± {} against measured {} ± {}",
            row[1],
            f.force.mean,
            f.force.stderr,
            row[2],
            row[3]
        );
    }
}

/// Grid convergence of the boundary force at L = 30 d, R = 12 d (docs/model.md,
/// section 11): halving h from 1 to 0.5 d keeps the sign and moves the
/// force by less than a quarter of its value (measured −0.294 and −0.351:
/// 19%), as a first-order staircase wall allows. About 4 minutes.
#[test]
#[ignore]
fn boundary_force_converges_with_the_grid() {
    let coarse = boundary_at(30.0, 12.0, 1.0);
    let fine = boundary_at(30.0, 12.0, 0.5);
    assert!(coarse < 0.0 && fine < 0.0, "{coarse} {fine}");
    assert!((coarse - fine).abs() < 0.25 * fine.abs(), "{coarse} {fine}");
}

/// The flow's self-advection leaves the bulk statistics of the bath's
/// flow. Without walls the linear theory's k⁻² velocity spectrum is the
/// enstrophy equipartition that two-dimensional Euler flow conserves
/// (Kraichnan and Montgomery, Rep. Prog. Phys. 43, 547 (1980)), so
/// advection must leave both the mean kinetic energy on the faces and
/// that of the box's slowest shear mode as the linear run has them
/// (L = 32 d, 4 replicas of 800 t0, same noise).
#[test]
fn self_advection_keeps_the_bulk_spectrum_of_the_bath_flow() {
    let h = hydro();
    let l = 32.0;
    let grid = Grid::new(l, l, 1.0, &[]).unwrap();
    let full = Coefficients::of(&h, Wall::Slip);
    let coef = Coefficients {
        noise: full.noise.part(true),
        ..full
    };
    let dt = coef.stable_time_step(1.0);
    let k = 2.0 * std::f64::consts::PI / l;
    // (face energy, slowest shear mode energy) batch means of one run.
    let sample = |advect: bool| -> [Vec<f64>; 2] {
        let mut out = [Vec::new(), Vec::new()];
        for r in 0..4 {
            let it = Integrator::new(grid.clone(), coef, dt, 11, r);
            let mut it = if advect { it.with_advection() } else { it };
            for _ in 0..(100.0 / dt) as usize {
                it.step();
            }
            for _ in 0..8 {
                let (mut e, mut m, mut count) = (0.0, 0.0, 0);
                for s in 0..(100.0 / dt) as usize {
                    it.step();
                    if s % 10 != 0 {
                        continue;
                    }
                    let f = &it.fields;
                    e += f.ux.iter().chain(&f.uy).map(|u| u * u).sum::<f64>() / grid.cells() as f64;
                    let (mut c, mut s) = (0.0, 0.0);
                    for cell in 0..grid.cells() {
                        let y = grid.centre(cell).1;
                        c += f.ux[cell] * (k * y).cos();
                        s += f.ux[cell] * (k * y).sin();
                    }
                    m += (c * c + s * s) / grid.cells() as f64;
                    count += 1;
                }
                out[0].push(e / count as f64);
                out[1].push(m / count as f64);
            }
        }
        out
    };
    let linear = sample(false);
    let advected = sample(true);
    for (i, name) in ["face energy", "slowest shear mode"].iter().enumerate() {
        let a = boundary::Estimate::of(&linear[i]);
        let b = boundary::Estimate::of(&advected[i]);
        let tolerance = 4.0 * a.stderr.hypot(b.stderr);
        assert!(
            (a.mean - b.mean).abs() < tolerance,
            "{name}: linear {a:?}, advected {b:?} (tolerance {tolerance})"
        );
    }
}

/// The advected momentum balance on cut cells stays bounded where the
/// discs nearly close faces: L = 30 d with the intruders L/2 apart, their
/// centres on cell centres (x = 7.5 and 22.5 d, the symmetric control's
/// geometry at R = 15 d), h = 1 d. With the fluid-mean flux velocity
/// Σ √a w / Σ a this run diverged within its equilibration (about 5
/// core-seconds); with the fraction-weighted one it completes, and the
/// force of this mirror-symmetric geometry is zero within 4 of its
/// standard errors.
#[test]
fn cut_cell_advection_stays_bounded_where_discs_nearly_close_faces() {
    use casimir::theory::boundary::balance;
    let setup = boundary::Setup {
        box_size: 30.0,
        diameter: 8.0,
        separation: 15.0,
        shape: boundary::Shape::Discs,
    };
    let settings = Settings {
        wall: Wall::FreeSlip,
        advection: true,
        control: balance::Control::None,
        duration: 20.0,
        replicas: 2,
        threads: 2,
        ..Default::default()
    };
    let f =
        balance::reynolds_force(&hydro(), &setup, &settings, &settings.internal_part()).unwrap();
    assert!(f.courant > 0.0 && f.courant < balance::COURANT_LIMIT);
    assert!(
        f.force.mean.abs() < 4.0 * f.force.stderr,
        "{} ± {}",
        f.force.mean,
        f.force.stderr
    );
}
