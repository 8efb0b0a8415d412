//! The cold layers of the mean state (src/theory/boundary/thermal.rs)
//! against the exact engine: the measured temperature profiles about an
//! intruder and the measured heat sink of docs/cold-layers.md and
//! docs/force-table.md.

use std::path::Path;
use std::process::Command;

/// The rows of the markdown table under `heading` in `doc`: the cells of
/// each row after the header and the rule.
fn table(doc: &str, heading: &str) -> Vec<Vec<String>> {
    let start = doc
        .find(heading)
        .unwrap_or_else(|| panic!("docs/cold-layers.md has no heading {heading:?}"));
    doc[start..]
        .lines()
        .skip_while(|l| !l.starts_with('|'))
        .take_while(|l| l.starts_with('|'))
        .skip(2)
        .map(|l| {
            l.trim_matches('|')
                .split('|')
                .map(|c| c.trim().to_string())
                .collect()
        })
        .collect()
}

/// Runs `casimir theory layers` with `args` into `out` and reads the
/// columns `names` of its CSV.
fn layers_columns<const N: usize>(args: &[&str], out: &Path, names: [&str; N]) -> Vec<[f64; N]> {
    let status = Command::new(env!("CARGO_BIN_EXE_casimir"))
        .args(["theory", "layers"])
        .args(args)
        .arg("--out")
        .arg(out)
        .status()
        .unwrap();
    assert!(status.success());
    let mut reader = csv::Reader::from_path(out).unwrap();
    let headers = reader.headers().unwrap().clone();
    let cols = names.map(|name| headers.iter().position(|h| h == name).unwrap());
    reader
        .records()
        .map(|rec| {
            let rec = rec.unwrap();
            cols.map(|c| rec[c].parse().unwrap())
        })
        .collect()
}

/// `casimir theory layers` for one geometry: (r, T/T_bulk) of the theory.
fn theory_profile(separation: f64, side: &str, dir: &Path) -> Vec<(f64, f64)> {
    let out = dir.join(format!("layers-{separation}-{side}.csv"));
    let separation = separation.to_string();
    let args = [
        "--box",
        "60",
        "--spacing",
        "0.5",
        "--separation",
        &separation,
        "--side",
        side,
    ];
    layers_columns(&args, &out, ["r_d", "temperature_theory_over_bulk"])
        .into_iter()
        .map(|[r, t]| (r, t))
        .collect()
}

/// The first-order cold layer with the kinetic sink (no fitted
/// parameter) is the measured one: T(r)/T_bulk about the right intruder of
/// paper-l60 (exact engine, 3 000 windows of 33.4 t0, seed 2026; field
/// maps of 0.5 d cells, docs/cold-layers.md), at R = 24 d on the side away
/// from the other intruder and at R = 12 d on the side facing it. Within
/// 0.01 (1% of the bulk temperature, above the bins' scatter of about
/// 0.003 about a smooth curve) at every bin from 1 d past the surface
/// (two mean free paths, where the hydrodynamic layer holds), except in
/// the 3 d gap at R = 12 d (r < 7.5 d), five mean free paths wide, where
/// the theory is colder by up to 0.026 and is held within 0.035. Nearer
/// than 1 d the packing of grains against the wall, which no hydrodynamic
/// theory has, moves the measured bins by up to 0.034 outside and 0.051
/// at the gap. And the documented
/// theory column is what the command computes, to the table's four
/// digits.
#[test]
fn cold_layer_is_the_measured_temperature_profile() {
    let doc = std::fs::read_to_string("docs/cold-layers.md").unwrap();
    let dir = std::env::temp_dir().join(format!("casimir-cold-layers-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (separation, side, heading) in [
        (24.0, "outside", "### R = 24 d, outside"),
        (12.0, "gap", "### R = 12 d, gap"),
    ] {
        let theory = theory_profile(separation, side, &dir);
        let rows = table(&doc, heading);
        assert_eq!(rows.len(), theory.len(), "{heading}: rows");
        let mut checked = 0;
        for (row, &(r, t)) in rows.iter().zip(&theory) {
            let value = |i: usize| row[i].parse::<f64>().unwrap();
            assert!((value(0) - r).abs() < 1e-9, "{heading}: r = {} d", row[0]);
            assert!(
                (value(3) - t).abs() <= 5e-5 + 1e-12,
                "{heading}, r = {r} d: documented theory {} against computed {t:.5}",
                row[3]
            );
            if r < 4.5 + 1.0 || !value(2).is_finite() {
                continue;
            }
            let in_gap = side == "gap" && r < separation - 4.5;
            let tolerance = if in_gap { 0.035 } else { 0.01 };
            assert!(
                (value(2) - t).abs() < tolerance,
                "{heading}, r = {r} d: measured T/T_bulk {} against the theory's {t:.4}",
                row[2]
            );
            checked += 1;
        }
        assert!(checked >= 10, "{heading}: {checked} bins checked");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// "x ± e" of a table cell.
fn value_and_error(cell: &str) -> (f64, f64) {
    let (v, e) = cell
        .split_once('±')
        .unwrap_or_else(|| panic!("{cell:?} is not a value with its error"));
    let clean = |s: &str| s.trim().replace('−', "-").replace('+', "");
    (clean(v).parse().unwrap(), clean(e).parse().unwrap())
}

/// The kinetic sink of the first-order layers, (1 − α_w²) p √(T_w/2πm)
/// at their own wall temperature (no fitted parameter), is the heat the
/// inelastic intruders take in the exact engine: the bulk is warmer with
/// elastic intruders by δT, and T ∝ Γ^(2/3) gives Q = (3/2) N Γ δT/T
/// (docs/model.md, section 11), from the temperatures of the two tables
/// of docs/force-table.md (7 000 windows at L = 60 d; 4 000 and 8 500 at
/// L = 80 d). Within 20% of the measured sink or 3 of its standard errors,
/// whichever is larger: the theory's state is the mean-field one, 8%
/// colder than the measured, which moves p √T_w by about 12%. (Measured:
/// 10.8 to 12.0 e0/t0 at L = 60 d, the theory 12.4 to 12.7; 8.4 ± 1.5
/// and 8.8 ± 1.6 at L = 80 d, the theory 12.7, 2.9 and 2.4 errors above:
/// the L = 80 d points are the weaker check.)
#[test]
fn kinetic_sink_is_the_measured_heat_sink() {
    use casimir::theory::boundary::grid::{Boundary, Grid};
    use casimir::theory::boundary::thermal::{Sink, cold_layers};
    use casimir::theory::boundary::{Setup, Shape};
    use casimir::theory::hydro::Hydrodynamics;
    use casimir::theory::meanfield::HomogeneousState;
    let doc = std::fs::read_to_string("docs/force-table.md").unwrap();
    let tables = tables(&doc);
    // The elastic-intruder table's first column is the box; the force
    // table's is L (d). Both have a "T (e0)" column.
    let find = |first: &str| {
        let (header, rows) = tables
            .iter()
            .find(|(h, _)| h[0] == first && h.iter().any(|c| c == "T (e0)"))
            .unwrap_or_else(|| {
                panic!("docs/force-table.md: no table headed {first:?} with T (e0)")
            });
        let t = header.iter().position(|c| c == "T (e0)").unwrap();
        (rows, t)
    };
    let (elastic_rows, t_el_col) = find("box");
    let (inelastic_rows, t_in_col) = find("L (d)");
    let hydro = Hydrodynamics::new(HomogeneousState::driven(0.366, 0.8, 1.0));
    let mut checked = 0;
    for elastic in elastic_rows {
        let l: f64 = elastic[0]
            .trim_start_matches("L = ")
            .trim_end_matches(" d")
            .parse()
            .unwrap();
        let r: f64 = elastic[1].parse().unwrap();
        let inelastic = inelastic_rows
            .iter()
            .find(|c| c[0] == format!("{l}") && c[1] == format!("{r}"))
            .unwrap_or_else(|| panic!("no inelastic row at L = {l} d, R = {r} d"));
        let (t_el, e_el) = value_and_error(&elastic[t_el_col]);
        let (t_in, e_in) = value_and_error(&inelastic[t_in_col]);
        let grains = (0.366 * (l * l - 2.0 * std::f64::consts::PI * 16.0)).round();
        let measured = 1.5 * grains * (t_el - t_in) / t_el;
        let error = 1.5 * grains * e_el.hypot(e_in) / t_el;
        let setup = Setup {
            box_size: l,
            diameter: 8.0,
            separation: r,
            shape: Shape::Discs,
        };
        let grid = Grid::with_boundary(l, l, 1.0, &setup.obstacles(), Boundary::Cut).unwrap();
        let layers = cold_layers(&grid, &hydro, Sink::Kinetic { restitution: 0.8 }).unwrap();
        let theory = layers.flux * layers.wall_length;
        assert!(
            (theory - measured).abs() < (0.2 * measured).max(3.0 * error),
            "L = {l} d, R = {r} d: the kinetic sink {theory:.2} e0/t0 against the measured {measured:.2} ± {error:.2}"
        );
        checked += 1;
    }
    assert_eq!(checked, 6, "points of the elastic-intruder table");
}

/// Every markdown table of `doc`: its header cells and its rows' cells.
fn tables(doc: &str) -> Vec<(Vec<String>, Vec<Vec<String>>)> {
    let cells = |l: &str| -> Vec<String> {
        l.trim_matches('|')
            .split('|')
            .map(|c| c.trim().to_string())
            .collect()
    };
    let lines: Vec<&str> = doc.lines().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i + 1 < lines.len() {
        if lines[i].starts_with('|') && lines[i + 1].starts_with("| ---") {
            let header = cells(lines[i]);
            let rows: Vec<Vec<String>> = lines[i + 2..]
                .iter()
                .take_while(|l| l.starts_with('|'))
                .map(|l| cells(l))
                .collect();
            i += 2 + rows.len();
            out.push((header, rows));
        } else {
            i += 1;
        }
    }
    out
}

/// Long version, a fresh measurement: paper-l60 at R = 24 d on the exact
/// engine with another seed (7), 2 replicas of 750 windows (25 050 t0
/// each after 400 t0), field maps of 0.5 d cells; T(r)/T_bulk on the side
/// away from the other intruder is the first-order layer's within 0.015
/// at every bin from 1 d past the surface (half the documented run's
/// samples, so its scatter is about 0.005; measured: within 0.0095).
/// About 4.5 minutes on 2 cores.
#[test]
#[ignore = "long: an exact-engine run of 1 500 windows with field maps, about 4.5 minutes on 2 cores"]
fn a_fresh_field_map_has_the_first_order_cold_layer() {
    let dir = std::env::temp_dir().join(format!("casimir-fresh-layer-{}", std::process::id()));
    let run = dir.join("run");
    let status = Command::new(env!("CARGO_BIN_EXE_casimir"))
        .args(["run", "--preset", "paper-l60", "--quiet", "--threads", "2"])
        .args(["--set", "intruders.separation=24", "--set", "run.seed=7"])
        .args([
            "--set",
            "run.duration=25050",
            "--set",
            "run.equilibration=400",
        ])
        .args(["--set", "run.replicas=2", "--set", "observe.grid=[120,120]"])
        .args(["--set", "observe.velocity_shape=false", "--out"])
        .arg(&run)
        .status()
        .unwrap();
    assert!(status.success());
    let out = dir.join("profile.csv");
    let fields = run.join("fields.csv");
    let args = [
        "--box",
        "60",
        "--separation",
        "24",
        "--spacing",
        "0.5",
        "--measured",
        fields.to_str().unwrap(),
    ];
    let names = [
        "r_d",
        "temperature_theory_over_bulk",
        "temperature_measured_over_bulk",
    ];
    let mut checked = 0;
    for [r, t, m] in layers_columns(&args, &out, names) {
        if r < 5.5 {
            continue;
        }
        eprintln!("r = {r:5.2} d: measured {m:.4}, theory {t:.4}");
        assert!((m - t).abs() < 0.015, "r = {r} d: measured {m} against {t}");
        checked += 1;
    }
    assert!(checked >= 15, "{checked} bins");
    std::fs::remove_dir_all(&dir).ok();
}
