//! Field maps (`observe.grid`): what the cells hold adds up to what the
//! box holds, numbers that the maps do not compute: the scene's grain
//! count, the area the intruders leave to grain centres, the zero total
//! momentum of the centre-of-mass frame, the elastic gas's conserved
//! temperature and its equipartition. And `fields.csv` is the maps as
//! written.

mod common;

use casimir::observe::fields::FieldCell;

/// Elastic gas without intruders (L = 40 d, 585 grains, 50 t0 on 8 × 5
/// cells, about 0.1 s): per sample every grain is in one cell, so the mean
/// grains per cell add up to N and n A_cell summed is N (rounding only,
/// 10⁻⁹); the flow in the centre-of-mass frame sums to zero, Σ N_c u_c = 0
/// (10⁻⁹ of the thermal speed); and without dissipation or a bath the
/// kinetic energy in that frame is conserved, so the count-weighted
/// Σ N_c (T_c + |u_c|²/2) / N is the run's temperature (10⁻⁹).
#[test]
fn elastic_maps_add_up_to_the_box() {
    let scene = common::preset(
        "elastic-disks",
        &["box.size=40", "run.duration=50", "observe.grid=[8,5]"],
    );
    let out = common::run(&scene);
    let maps = out.samplers.fields.as_ref().unwrap();
    assert_eq!(maps.samples(), 50);
    let cells: Vec<FieldCell> = maps.results();
    assert_eq!(cells.len(), 40);
    let n = scene.grains as f64;
    let cell_area = 40.0 * 40.0 / 40.0;
    let grains: f64 = cells.iter().map(|c| c.grains).sum();
    let by_density: f64 = cells.iter().map(|c| c.density * cell_area).sum();
    assert!((grains / n - 1.0).abs() < 1e-9, "{grains}");
    assert!((by_density / n - 1.0).abs() < 1e-9, "{by_density}");
    let px: f64 = cells.iter().map(|c| c.grains * c.ux).sum();
    let py: f64 = cells.iter().map(|c| c.grains * c.uy).sum();
    assert!(px.abs() < 1e-9 * n && py.abs() < 1e-9 * n, "{px} {py}");
    let t = out.recorder.observables().temperature;
    let e: f64 = cells
        .iter()
        .map(|c| c.grains * (c.temperature + 0.5 * (c.ux * c.ux + c.uy * c.uy)))
        .sum::<f64>()
        / n;
    assert!((e / t - 1.0).abs() < 1e-9, "{e} vs {t}");
    // The kinetic stress: its trace is n T in each cell (its definition),
    // and equipartition in the elastic gas shares it equally between x
    // and y: each of the box's Σ P_ii A_c is N T within 3% (per sample the
    // x share of the kinetic energy scatters by √(2/N) = 5.8%, so over 50
    // nearly independent samples by 0.8%), and Σ P_xy A_c is 0 within 3%
    // of N T.
    for c in &cells {
        let trace = 0.5 * (c.pxx + c.pyy);
        assert!(
            (trace - c.density * c.temperature).abs() < 1e-9 * trace,
            "{c:?}"
        );
    }
    let sum = |f: &dyn Fn(&FieldCell) -> f64| cells.iter().map(|c| f(c) * cell_area).sum::<f64>();
    let nt = n * t;
    for (name, v) in [("P_xx", sum(&|c| c.pxx)), ("P_yy", sum(&|c| c.pyy))] {
        assert!((v / nt - 1.0).abs() < 0.03, "{name}: {v} vs N T = {nt}");
    }
    let xy = sum(&|c| c.pxy);
    assert!(xy.abs() < 0.03 * nt, "P_xy: {xy} vs N T = {nt}");
    // Rows from y = 0, x fastest, cell centres on the 5 d × 8 d grid.
    assert_eq!((cells[9].ix, cells[9].iy), (1, 1));
    assert_eq!((cells[9].x, cells[9].y), (7.5, 12.0));
}

/// paper-l60 (two intruders D = 8 d; 20 t0 on 60 × 60 cells of 1 d): the
/// free fractions add up to the area open to grain centres, L² − 2π(D +
/// d)²/4, within 0.5% (16 × 16 points a cell on the ~110 cells the discs'
/// edges cross); cells wholly inside have no density; the grains per cell
/// still add up to N; and fields.csv holds the same cells.
#[test]
fn maps_with_intruders_leave_them_out() {
    let scene = common::preset(
        "paper-l60",
        &[
            "run.equilibration=2",
            "run.duration=20",
            "run.window=10",
            "observe.grid=[60,60]",
        ],
    );
    let tmp = tempfile::tempdir().unwrap();
    let (out, _) = casimir::simulation::run_in_folder(
        &scene,
        tmp.path(),
        &Default::default(),
        std::time::Duration::from_secs(1000),
        false,
    )
    .unwrap();
    let cells = out.samplers.fields.as_ref().unwrap().results();
    let open: f64 = cells.iter().map(|c| c.free_fraction).sum();
    let want = 3600.0 - 2.0 * std::f64::consts::PI * 81.0 / 4.0;
    assert!((open / want - 1.0).abs() < 0.005, "{open} vs {want}");
    let centre = cells.iter().find(|c| c.ix == 20 && c.iy == 30).unwrap();
    assert_eq!(centre.free_fraction, 0.0);
    assert!(centre.density.is_nan());
    let grains: f64 = cells.iter().map(|c| c.grains).sum();
    assert!((grains / scene.grains as f64 - 1.0).abs() < 1e-9);
    let mut rdr = csv::Reader::from_path(tmp.path().join("fields.csv")).unwrap();
    let header: Vec<String> = rdr.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(
        header,
        [
            "ix",
            "iy",
            "x_d",
            "y_d",
            "free_fraction",
            "grains_mean",
            "density_per_d2",
            "temperature_e0",
            "ux_sqrt_e0_per_m",
            "uy_sqrt_e0_per_m",
            "pxx_kinetic_e0_per_d2",
            "pyy_kinetic_e0_per_d2",
            "pxy_kinetic_e0_per_d2"
        ]
    );
    let rows: Vec<csv::StringRecord> = rdr.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), cells.len());
    for (r, c) in rows.iter().zip(&cells) {
        let t: f64 = r[7].parse().unwrap();
        assert!(t == c.temperature || (t.is_nan() && c.temperature.is_nan()));
        assert_eq!(r[5].parse::<f64>().unwrap(), c.grains);
        let pxy: f64 = r[12].parse().unwrap();
        assert!(pxy == c.pxy || (pxy.is_nan() && c.pxy.is_nan()));
    }
    for f in [
        "fields_density.png",
        "fields_temperature.png",
        "fields_ux.png",
        "fields_uy.png",
    ] {
        assert!(tmp.path().join(f).is_file(), "{f}");
    }
}
