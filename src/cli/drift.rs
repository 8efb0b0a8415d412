//! `casimir theory drift`: the fluid's centre-of-mass drift past the fixed
//! pair, its drag and energy, and its quasi-static share of the force
//! against R (docs/model.md, section 11, "The drift in the theory").

use clap::builder::PossibleValuesParser;

use super::table::TableOut;
use super::theory::{positive_length, separations, spacing_flag, wall_flag};
use crate::error::{Error, Result};
use crate::output::figure::{Plot, Series};
use crate::theory::boundary::drift::drift_share;
use crate::theory::boundary::inertia::{Hermite, inertial_drift_share};
use crate::theory::boundary::langevin::Wall;
use crate::theory::boundary::{Setup, Shape};
use crate::theory::hydro::Hydrodynamics;
use crate::theory::meanfield::HomogeneousState;

/// Flags of `casimir theory drift`.
#[derive(clap::Args, Debug, Clone)]
pub struct DriftArgs {
    /// Box side L (d).
    #[arg(long = "box", allow_negative_numbers = true)]
    pub box_size: f64,
    /// Intruder diameter D (d).
    #[arg(long, default_value_t = 8.0, allow_negative_numbers = true)]
    pub diameter: f64,
    /// Smallest centre separation R (d).
    #[arg(long, allow_negative_numbers = true)]
    pub from: f64,
    /// Largest centre separation R (d).
    #[arg(long, allow_negative_numbers = true)]
    pub to: f64,
    /// Step in R (d).
    #[arg(long, default_value_t = 4.0, allow_negative_numbers = true)]
    pub step: f64,
    /// Grid spacing h (d); L and every R must be whole numbers of it.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub spacing: f64,
    /// Velocity condition on the intruders (as for `casimir theory force`).
    #[arg(long, default_value = "no-slip", value_parser = PossibleValuesParser::new(Wall::ALL.map(Wall::name)))]
    pub wall: String,
    /// Also the share with the drift flow's inertia, each Gauss–Hermite
    /// node's steady flow solved with its own advection (docs/model.md,
    /// "The drift's inertia"; about 30 s a point at L = 60 d, h = 1 d, no
    /// slip, for each of the few rounds that balance the drift's energy
    /// against the inertial drag): the columns share_inertial,
    /// drift_energy_inertial_e0, drag_ratio_along, drag_ratio_across and
    /// share_inertial_stokes_drift.
    #[arg(long)]
    pub inertia: bool,
    /// Gauss–Hermite points in each component of the drift for --inertia
    /// (3: exact to degree 5; 4: to degree 7).
    #[arg(long, default_value = "4", requires = "inertia", value_parser = PossibleValuesParser::new(["3", "4"]))]
    pub hermite: String,
    #[command(flatten)]
    pub table: TableOut,
}

/// Runs `casimir theory drift` in the homogeneous `state`.
pub fn drift_command(state: &HomogeneousState, args: &DriftArgs) -> Result<()> {
    let (l, d) = (
        positive_length("--box", args.box_size)?,
        positive_length("--diameter", args.diameter)?,
    );
    let rs = separations(args.from, args.to, args.step)?;
    let h = spacing_flag(args.spacing, &[l], &rs)?;
    let wall = wall_flag(&args.wall)?;
    let hydro = Hydrodynamics::new(*state);
    let table = &args.table;
    let err = |e: csv::Error| table.csv_error(e);
    let rule = match args.hermite.as_str() {
        "3" => Hermite::Three,
        _ => Hermite::Four,
    };
    let mut w = table.writer()?;
    let mut header = vec![
        "separation_d",
        "drag_x_m_per_t0",
        "drag_y_m_per_t0",
        "drift_energy_e0",
        "share_along",
        "share_across",
        "drift_share",
    ];
    if args.inertia {
        header.extend([
            "share_inertial",
            "drift_energy_inertial_e0",
            "drag_ratio_along",
            "drag_ratio_across",
            "share_inertial_stokes_drift",
        ]);
    }
    w.write_record(&header).map_err(err)?;
    let mut curves = [Vec::new(), Vec::new(), Vec::new(), Vec::new()];
    for &r in &rs {
        let setup = Setup {
            box_size: l,
            diameter: d,
            separation: r,
            shape: Shape::Discs,
        };
        let start = std::time::Instant::now();
        // A separation the grid cannot hold is the range's fault: name its
        // end, --from for pairs too close, --to for pairs too close to
        // each other's periodic images.
        let range_end = |e| match e {
            Error::Input(i) if i.key == "separation" => {
                let end = if r > 0.5 * l { "--to" } else { "--from" };
                Error::input(end, format!("R = {r} d: {}", i.message))
            }
            other => other,
        };
        let s = drift_share(&hydro, &setup, h, wall).map_err(range_end)?;
        let inertial = if args.inertia {
            Some(inertial_drift_share(&hydro, &setup, h, wall, rule).map_err(range_end)?)
        } else {
            None
        };
        eprintln!(
            "drift: L = {l} d, R = {r} d, {} h = {h} d: ζ_x {:.4}, ζ_y {:.4} m/t0, drift energy {:.5} e0 a grain; share of F·D/T0 {:.4} (along {:.4}, across {:.4}); {:.1} s",
            args.wall,
            s.drift.drag_x,
            s.drift.drag_y,
            s.drift.energy,
            s.force,
            s.along,
            s.across,
            start.elapsed().as_secs_f64()
        );
        let mut row = vec![r];
        row.extend(s.columns());
        for (c, v) in curves.iter_mut().zip([s.along, s.across, s.force]) {
            c.push((r, v));
        }
        if let Some(i) = &inertial {
            eprintln!(
                "drift with its inertia ({}-point Gauss–Hermite, {} rounds): share of F·D/T0 {:.4} (at the Stokes drift {:.4}, first term {:.4}); drift energy {:.5} e0 a grain, drag over the Stokes drag {:.4} along, {:.4} across",
                args.hermite,
                i.rounds,
                i.force,
                i.force_stokes_drift,
                i.quasi_static,
                i.energy,
                i.drag_ratio[0],
                i.drag_ratio[1]
            );
            row.extend(i.columns());
            curves[3].push((r, i.force));
        }
        w.write_record(row.iter().map(|v| v.to_string()))
            .map_err(err)?;
    }
    table.finish(w)?;
    if let Some(fig) = table.figure() {
        let [along, across, total, inertial] = curves;
        let mut series = vec![
            Series::new("drift along the line of centres", along),
            Series::new("drift across it", across),
            Series::new("the drift's share", total),
        ];
        if args.inertia {
            series.push(Series::new("the drift's share with its inertia", inertial));
        }
        let title = format!(
            "Centre-of-mass drift's share, quasi-static: L = {l} d, D = {d} d, {} h = {h} d",
            args.wall
        );
        Plot::new(&title, "R / d", "F D / T0").draw(&fig, &series)?;
    }
    Ok(())
}
