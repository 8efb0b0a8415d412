//! `casimir theory layers`: the cold layers that heat-sinking intruders
//! make in the mean state (docs/model.md, section 11, "The cold layers"),
//! as a radial profile about the right intruder, beside the profile of a
//! measured field map of the same scene.

use std::path::{Path, PathBuf};

use super::table::TableOut;
use super::theory::positive_length;
use crate::error::{Error, Result};
use crate::output::figure::{Plot, Series};
use crate::theory::boundary::grid::{Boundary, Grid};
use crate::theory::boundary::langevin::{Coefficients, Wall};
use crate::theory::boundary::thermal::{self, Sink};
use crate::theory::boundary::{Setup, Shape};
use crate::theory::hydro::Hydrodynamics;
use crate::theory::meanfield::HomogeneousState;

/// How far past the surface the profile reaches (d): two and a half layer
/// thicknesses (4.05 d at the force table's state), where the layer has
/// fallen to about a per cent of the bulk temperature.
const PROFILE_REACH: f64 = 10.0;

/// The narrowest radial bin (d): a thousand bins over the profile.
const MIN_BIN: f64 = PROFILE_REACH / 1000.0;

/// Flags of `casimir theory layers`.
#[derive(clap::Args, Debug, Clone)]
pub struct LayersArgs {
    /// Box side L (d).
    #[arg(long = "box", allow_negative_numbers = true)]
    pub box_size: f64,
    /// Intruder diameter D (d).
    #[arg(long, default_value_t = 8.0, allow_negative_numbers = true)]
    pub diameter: f64,
    /// Centre separation R (d) of the two intruders, along x.
    #[arg(long, allow_negative_numbers = true)]
    pub separation: f64,
    /// Grid spacing h (d); L and R must be whole numbers of it.
    #[arg(long, default_value_t = 0.5, allow_negative_numbers = true)]
    pub spacing: f64,
    /// Grain–intruder restitution α_w of the kinetic sink
    /// (1 − α_w²) p √(T_w/2πm) [default: --restitution, the grains'].
    #[arg(long, allow_negative_numbers = true)]
    pub intruder_restitution: Option<f64>,
    /// A given sink q (e0 d⁻¹ t0⁻¹, per unit length of the circle of
    /// closest approach) in place of the kinetic one.
    #[arg(long, allow_negative_numbers = true)]
    pub sink: Option<f64>,
    /// `fields.csv` of a run of the same scene (`observe.grid`): its
    /// radial profile is written beside the theory's.
    #[arg(long)]
    pub measured: Option<PathBuf>,
    /// Which half of the right intruder's surroundings the profile
    /// averages: `outside`, facing away from the other intruder, or `gap`,
    /// facing it (where the two layers add).
    #[arg(long, default_value = "outside", value_parser = ["outside", "gap"])]
    pub side: String,
    /// Width of the radial bins (d).
    #[arg(long, default_value_t = 0.5, allow_negative_numbers = true)]
    pub bin: f64,
    #[command(flatten)]
    pub table: TableOut,
}

/// One radial bin of a profile: fluid-weighted temperature and density.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Bin {
    weight_t: f64,
    sum_t: f64,
    weight_n: f64,
    sum_n: f64,
}

impl Bin {
    fn temperature(&self) -> f64 {
        if self.weight_t > 0.0 {
            self.sum_t / self.weight_t
        } else {
            f64::NAN
        }
    }

    fn density(&self) -> f64 {
        if self.weight_n > 0.0 {
            self.sum_n / self.weight_n
        } else {
            f64::NAN
        }
    }
}

/// Radial bins about the right intruder's centre from `r0`, over the half
/// plane x > centre.x (`gap` false: the side away from the other
/// intruder) or x < centre.x; and the bulk, every cell farther than
/// r0 + [`PROFILE_REACH`] from both intruders. Distances are minimum
/// images in the periodic box; a cell whose centre lies within r0 (a cut
/// cell of the wall) is in no bin.
struct Profile {
    box_size: f64,
    centres: [(f64, f64); 2],
    gap: bool,
    r0: f64,
    bin: f64,
    bins: Vec<Bin>,
    bulk: Bin,
}

impl Profile {
    fn new(box_size: f64, centres: [(f64, f64); 2], gap: bool, r0: f64, bin: f64) -> Self {
        let count = (PROFILE_REACH / bin).ceil() as usize;
        Profile {
            box_size,
            centres,
            gap,
            r0,
            bin,
            bins: vec![Bin::default(); count],
            bulk: Bin::default(),
        }
    }

    /// Adds a cell at (x, y) with temperature weight `wt` and density
    /// weight `wn`.
    fn add(&mut self, (x, y): (f64, f64), (wt, t): (f64, f64), (wn, n): (f64, f64)) {
        if !t.is_finite() || !n.is_finite() {
            return;
        }
        let l = self.box_size;
        let image = |d: f64| d - l * (d / l).round();
        let [left, right] = self.centres.map(|c| image(x - c.0).hypot(image(y - c.1)));
        let b = if left.min(right) > self.r0 + PROFILE_REACH {
            &mut self.bulk
        } else {
            let i = ((right - self.r0) / self.bin).floor();
            let dx = image(x - self.centres[1].0);
            let side = (dx > 0.0) != self.gap && dx != 0.0;
            if !side || i < 0.0 || i as usize >= self.bins.len() {
                return;
            }
            &mut self.bins[i as usize]
        };
        b.weight_t += wt;
        b.sum_t += wt * t;
        b.weight_n += wn;
        b.sum_n += wn * n;
    }

    /// The bins' mid radii (d).
    fn radius(&self, i: usize) -> f64 {
        self.r0 + (i as f64 + 0.5) * self.bin
    }
}

/// Runs `casimir theory layers` in the homogeneous `state`.
pub fn layers_command(state: &HomogeneousState, args: &LayersArgs) -> Result<()> {
    let (l, d) = (
        positive_length("--box", args.box_size)?,
        positive_length("--diameter", args.diameter)?,
    );
    let h = positive_length("--spacing", args.spacing)?;
    let bin = positive_length("--bin", args.bin)?;
    if bin < MIN_BIN {
        return Err(Error::input(
            "--bin",
            format!("must be at least {MIN_BIN} d, got {bin}"),
        ));
    }
    let setup = Setup {
        box_size: l,
        diameter: d,
        separation: args.separation,
        shape: Shape::Discs,
    };
    super::theory::spacing_flag(h, &[l], &[args.separation])?;
    setup.check(h).map_err(|e| match e {
        Error::Input(i) if i.key == "separation" => Error::input("--separation", i.message),
        other => other,
    })?;
    let sink = match (args.sink, args.intruder_restitution) {
        (Some(_), Some(_)) => {
            return Err(Error::input(
                "--sink",
                "a given sink takes no --intruder-restitution (that sets the kinetic one)",
            ));
        }
        (Some(q), None) => Sink::PerLength(q),
        (None, a) => Sink::Kinetic {
            restitution: a.unwrap_or(state.restitution),
        },
    };
    let hydro = Hydrodynamics::new(*state);
    let grid = Grid::with_boundary(l, l, h, &setup.obstacles(), Boundary::Cut)?;
    let layers = thermal::cold_layers(&grid, &hydro, sink).map_err(|e| match e {
        Error::Input(i) if i.key == "restitution" => {
            Error::input("--intruder-restitution", i.to_string())
        }
        Error::Input(i) if i.key == "sink" => Error::input("--sink", i.to_string()),
        other => other,
    })?;
    let r0 = 0.5 * (d + 1.0);
    let centres = [-1.0, 1.0].map(|s| (0.5 * (l + s * args.separation), 0.5 * l));
    let (t0, n0) = (state.temperature, state.density);
    let gap = args.side == "gap";
    let mut theory = Profile::new(l, centres, gap, r0, bin);
    for k in (0..grid.cells()).filter(|&k| grid.is_fluid(k)) {
        let w = grid.cell_fraction[k];
        let f = &layers.fields;
        theory.add(grid.centre(k), (w, t0 + f.t[k]), (w, n0 + f.n[k]));
    }
    let measured = match &args.measured {
        Some(path) => Some(measured_profile(path, l, (centres, gap), r0, bin)?),
        None => None,
    };
    eprintln!(
        "cold layers, h = {h} d: sink {:.4} e0/(d t0) on {:.2} d of wall ({:.3} e0/t0 in all); \
         wall temperature {:.4} e0 (T0 = {t0:.4} e0); the fluid's mean temperature shifted by {:+.5} e0; \
         layer thickness {:.3} d (continuum, at fixed pressure)",
        layers.flux,
        layers.wall_length,
        layers.flux * layers.wall_length,
        layers.wall_temperature,
        layers.mean_shift,
        thermal::layer_thickness(&Coefficients::of(&hydro, Wall::FreeSlip))
    );
    if theory.bulk.weight_t <= 0.0 {
        return Err(Error::input(
            "--box",
            format!(
                "leaves no fluid farther than {} d from both intruders, where the bulk temperature is read",
                r0 + PROFILE_REACH
            ),
        ));
    }
    if let (Some(m), Some(path)) = (&measured, &args.measured) {
        if m.bulk.weight_t <= 0.0 {
            return Err(Error::input(
                path.display().to_string(),
                format!(
                    "has no cell with grains farther than {} d from both intruders, where the bulk temperature is read",
                    r0 + PROFILE_REACH
                ),
            ));
        }
    }
    write_profile(args, &theory, measured.as_ref())
}

/// The radial profile of a measured `fields.csv` (columns x_d, y_d,
/// free_fraction, grains_mean, density_per_d2, temperature_e0): the
/// temperature weighted by each cell's grains, the density by its free
/// area.
fn measured_profile(
    path: &Path,
    box_size: f64,
    (centres, gap): ([(f64, f64); 2], bool),
    r0: f64,
    bin: f64,
) -> Result<Profile> {
    let key = path.display().to_string();
    let mut reader = csv::Reader::from_path(path).map_err(|e| Error::input(&key, e.to_string()))?;
    let headers = reader
        .headers()
        .map_err(|e| Error::input(&key, e.to_string()))?
        .clone();
    let names = [
        "x_d",
        "y_d",
        "free_fraction",
        "grains_mean",
        "density_per_d2",
        "temperature_e0",
    ];
    let mut columns = [0usize; 6];
    for (c, name) in columns.iter_mut().zip(names) {
        *c = headers.iter().position(|h| h == name).ok_or_else(|| {
            Error::input(
                &key,
                format!("has no column {name}: not a fields.csv of casimir run"),
            )
        })?;
    }
    let mut profile = Profile::new(box_size, centres, gap, r0, bin);
    for (line, record) in reader.records().enumerate() {
        let record = record.map_err(|e| Error::input(&key, e.to_string()))?;
        let mut v = [0.0; 6];
        for (x, &c) in v.iter_mut().zip(&columns) {
            let text = record.get(c).unwrap_or("");
            *x = text.parse().map_err(|_| {
                Error::input(&key, format!("row {}: {text:?} is not a number", line + 2))
            })?;
        }
        let [x, y, free, grains, n, t] = v;
        if x > box_size || y > box_size {
            return Err(Error::input(
                &key,
                format!("a cell at ({x}, {y}) d lies outside the --box of {box_size} d"),
            ));
        }
        profile.add((x, y), (grains, t), (free, n));
    }
    Ok(profile)
}

/// The profile CSV and its figure: T(r) of both, and each over its own bulk
/// temperature (the theory's T0 is the mean-field one, the measured bulk
/// about 8% warmer: docs/model.md).
fn write_profile(args: &LayersArgs, theory: &Profile, measured: Option<&Profile>) -> Result<()> {
    let table = &args.table;
    let err = |e: csv::Error| table.csv_error(e);
    let mut w = table.writer()?;
    w.write_record([
        "r_d",
        "temperature_theory_e0",
        "density_theory_per_d2",
        "temperature_measured_e0",
        "density_measured_per_d2",
        "temperature_theory_over_bulk",
        "temperature_measured_over_bulk",
    ])
    .map_err(err)?;
    let mut curves = [Vec::new(), Vec::new()];
    let reference = |p: &Profile| p.bulk.temperature();
    for (i, b) in theory.bins.iter().enumerate() {
        let m = measured.map(|m| m.bins[i]);
        let (mt, mn) = m.map_or((f64::NAN, f64::NAN), |m| (m.temperature(), m.density()));
        let r = theory.radius(i);
        let (tt, mt_bulk) = (
            b.temperature() / reference(theory),
            measured.map_or(f64::NAN, |m| mt / reference(m)),
        );
        w.write_record([
            r.to_string(),
            b.temperature().to_string(),
            b.density().to_string(),
            mt.to_string(),
            mn.to_string(),
            tt.to_string(),
            mt_bulk.to_string(),
        ])
        .map_err(err)?;
        curves[0].push((r, tt));
        curves[1].push((r, mt_bulk));
    }
    table.finish(w)?;
    if let Some(fig) = table.figure() {
        let mut series = vec![Series::new("theory, first order", curves[0].clone())];
        if measured.is_some() {
            let points = curves[1]
                .iter()
                .copied()
                .filter(|p| p.1.is_finite())
                .collect();
            series.push(Series::new("measured (exact engine)", points).markers());
        }
        let title = format!(
            "Cold layer, L = {} d, R = {} d, h = {} d, {} side",
            args.box_size, args.separation, args.spacing, args.side
        );
        Plot::new(
            &title,
            "r (d), from the intruder's centre",
            "T(r) / T(bulk)",
        )
        .legend(crate::output::figure::Legend::LowerRight)
        .draw(&fig, &series)?;
    }
    Ok(())
}
