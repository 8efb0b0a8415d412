//! The `casimir theory` command: the mean-field state, the Casimir
//! prefactor and its sign-change density (`casimir theory [--json]`), the
//! predicted force against separation (`casimir theory force`) and the
//! structure factors against k (`casimir theory structure`).

use clap::builder::PossibleValuesParser;
use std::io::Write;
use std::path::PathBuf;

use super::table::TableOut;
use crate::error::{Error, Result};
use crate::output::figure::{Plot, Series};
use crate::parallel;
use crate::theory::boundary;
use crate::theory::force::{self, Geometry, KernelModel, PressureKernel};
use crate::theory::hydro::{self, Hydrodynamics};
use crate::theory::ksum::{Cutoff, PressureModel, Regularisation, Spectrum};
use crate::theory::meanfield::{self, HomogeneousState};
use crate::theory::{eos, temperature, transport};

/// Most rows one `force` or `structure` call may ask for.
const MAX_ROWS: usize = 100_000;

/// `casimir theory`: predictions of the mean-field and fluctuating
/// hydrodynamic theory (docs/model.md).
#[derive(clap::Args, Debug, Clone)]
pub struct TheoryArgs {
    /// Grain number density n (d⁻²), in (0, 2/√3).
    #[arg(
        long,
        global = true,
        default_value_t = 0.366,
        allow_negative_numbers = true
    )]
    pub density: f64,
    /// Normal restitution α, in (0, 1]; α = 1 is the equilibrium gas at T = 1 without bath.
    #[arg(
        long,
        global = true,
        default_value_t = 0.8,
        allow_negative_numbers = true
    )]
    pub restitution: f64,
    /// Bath intensity Γ (energy per grain per unit time), > 0.
    #[arg(
        long,
        global = true,
        default_value_t = 1.0,
        allow_negative_numbers = true
    )]
    pub gamma: f64,
    /// Print one JSON object instead of a table (state summary only).
    #[arg(long)]
    pub json: bool,
    /// Box side(s) L (d), comma separated: the summary adds the predicted
    /// fluctuation correction of the temperature in each L × L box.
    #[arg(long = "box", value_delimiter = ',', allow_negative_numbers = true)]
    pub boxes: Vec<f64>,
    /// `force`, `structure`, `layers` or `drift`; without one, the state summary.
    #[command(subcommand)]
    pub command: Option<TheoryCommand>,
}

/// The subcommands of `casimir theory`.
#[derive(clap::Subcommand, Debug, Clone)]
pub enum TheoryCommand {
    /// Predicted force F·D/T0 against intruder separation R.
    Force(Box<ForceArgs>),
    /// Structure factors S_nn, S_nT, S_TT, S_ll, S_tt against k.
    Structure(StructureArgs),
    /// The cold layers of heat-sinking intruders in the mean state: the
    /// radial temperature and density profile, beside a measured field map.
    Layers(Box<super::layers::LayersArgs>),
    /// The fluid's centre-of-mass drift past the fixed pair: its drag,
    /// its energy and its quasi-static share of the force against R.
    Drift(Box<super::drift::DriftArgs>),
}

/// Flags of `casimir theory force`.
#[derive(clap::Args, Debug, Clone)]
pub struct ForceArgs {
    /// Box side(s) L (d), comma separated, e.g. `60,80`.
    #[arg(
        long = "box",
        value_delimiter = ',',
        required = true,
        allow_negative_numbers = true
    )]
    pub boxes: Vec<f64>,
    /// Intruder diameter D (d).
    #[arg(long, default_value_t = 8.0, allow_negative_numbers = true)]
    pub diameter: f64,
    /// First separation R (d), > D.
    #[arg(long, allow_negative_numbers = true)]
    pub from: f64,
    /// Last separation R (d), < L − D.
    #[arg(long, allow_negative_numbers = true)]
    pub to: f64,
    /// Step in R (d), > 0.
    #[arg(long, allow_negative_numbers = true)]
    pub step: f64,
    #[command(flatten)]
    pub table: TableOut,
    /// Multiplies the cutoff k_c = 2π/max(d, l0).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub cutoff_scale: f64,
    /// Pressure kernel: `elastic` expands Henderson's T H(n) (as Cattuto et
    /// al.), `enskog` the inelastic Enskog pressure n T [1 + (1 + α)φχ].
    #[arg(long, default_value = "elastic", value_parser = PossibleValuesParser::new(PressureKernel::ALL.map(PressureKernel::name)))]
    pub kernel: String,
    /// `ksum`: the k-sum over two independent rectangles (seconds);
    /// `boundary`: adds `force_boundary`, the linearised hydrodynamics
    /// solved with the intruders as no-slip, no-flux discs in the box
    /// (docs/model.md; about a core-minute a point at L = 60 d, h = 1 d);
    /// `momentum`: adds as well `force_momentum` and its standard error,
    /// the force of the Reynolds stress on the momentum-balanced mean
    /// state, sampled (about 16 core-minutes a point at L = 60 d with the
    /// default --duration, four separations sharing the control).
    #[arg(long, default_value = "ksum", value_parser = ["ksum", "boundary", "momentum"])]
    pub method: String,
    /// Sampled time (t0) of each of the 4 replicas of the bath's part of
    /// `--method momentum`; the internal noise's part samples 2 replicas
    /// of half of it [default: 4000].
    #[arg(long, allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Velocity condition on the intruders of `--method boundary` and
    /// `momentum`: `no-slip` (u = 0 on the surface), `slip` (only
    /// u·n = 0, free slip in the face Laplacian, which the staircase of
    /// the grid still holds back: it converges on no slip) or `free-slip`
    /// (u·n = 0 on cut cells with a traction-free wall, which converges on
    /// free slip; `--method momentum` only, `force_boundary` NaN). The smooth intruder, whose
    /// contacts with smooth grains transfer normal momentum only, takes no
    /// tangential stress: free slip. docs/model.md, section 11
    /// [default: no-slip].
    #[arg(long, value_parser = PossibleValuesParser::new(boundary::Wall::ALL.map(boundary::Wall::name)))]
    pub wall: Option<String>,
    /// Control variate of `--method momentum`: `symmetric` samples beside
    /// a box's separations the same box with the intruders L/2 apart on
    /// the same noise, whose force vanishes by symmetry, and subtracts the
    /// regression on it (one more grid for all the separations, a smaller
    /// error where they err together; needs L/(2h) whole); `none` the
    /// plain mean [default: symmetric].
    #[arg(long, value_parser = PossibleValuesParser::new(boundary::Control::ALL.map(boundary::Control::name)))]
    pub control: Option<String>,
    /// Seed of the noise of `--method momentum` [default: 2026].
    #[arg(long)]
    pub seed: Option<u64>,
    /// Lets the bath's flow of `--method momentum` advect its own
    /// momentum, −∇·(u u), while it is sampled: the one nonlinear term
    /// the linear theory drops, which at the intruders' scale is not small
    /// (docs/model.md, section 11).
    #[arg(long)]
    pub advection: bool,
    /// Grain–intruder restitution α_w of `--method momentum`: samples the
    /// bath's part a second time with its fluctuations on the cold layers
    /// of the intruders' kinetic heat sink (1 − α_w²) p √(T_w/2πm), in
    /// lockstep with the adiabatic one on the same noise, and adds
    /// `force_layers`, `layers_shift` (layered less adiabatic, F·D/T0) and
    /// their standard errors (docs/model.md, section 11, "Fluctuations on
    /// the cold layers"; the bath's part costs about three times as much).
    #[arg(long, allow_negative_numbers = true)]
    pub intruder_restitution: Option<f64>,
    /// Samples both parts of `--method momentum` a second time with the
    /// fluid's centre-of-mass velocity removed after every step (the twin
    /// of the scene key `bath.remove_drift`), in lockstep with the plain
    /// ones on the same noise, and adds `force_drift_free`,
    /// `drift_share` (plain less drift-free, F·D/T0) and their standard
    /// errors (docs/model.md, section 11, "The centre-of-mass drift's
    /// share of the force"; it costs about twice as much). Not with
    /// --intruder-restitution.
    #[arg(long)]
    pub remove_drift: bool,
    /// Grid spacing h (d) of `--method boundary` and `momentum`; L and R
    /// must be whole numbers of it [default: 1].
    #[arg(long, allow_negative_numbers = true)]
    pub spacing: Option<f64>,
    /// Threads of `--method boundary` and `momentum` (default: every core
    /// the process may use).
    #[arg(long)]
    pub threads: Option<usize>,
    /// A merged scan table (`casimir merge`'s CSV) whose measured F·D/T0,
    /// with its errors, the figure shows beside the predictions (rows of
    /// the same box side).
    #[arg(long)]
    pub measured: Option<PathBuf>,
}

/// Flags of `casimir theory structure`.
#[derive(clap::Args, Debug, Clone)]
pub struct StructureArgs {
    /// Smallest k (d⁻¹), > 0.
    #[arg(long, allow_negative_numbers = true)]
    pub kmin: f64,
    /// Largest k (d⁻¹), > kmin.
    #[arg(long, allow_negative_numbers = true)]
    pub kmax: f64,
    /// Number of logarithmically spaced k values, ≥ 2.
    #[arg(long, default_value_t = 100)]
    pub points: usize,
    #[command(flatten)]
    pub table: TableOut,
}

/// Runs `casimir theory` with `args`.
pub fn run(args: &TheoryArgs) -> Result<()> {
    let state = state_from_flags(args.density, args.restitution, args.gamma)?;
    match &args.command {
        None => summary(&state, args.json, &args.boxes),
        Some(TheoryCommand::Force(f)) => force_command(&state, f),
        Some(TheoryCommand::Structure(s)) => structure_command(&state, s),
        Some(TheoryCommand::Layers(l)) => super::layers::layers_command(&state, l),
        Some(TheoryCommand::Drift(d)) => super::drift::drift_command(&state, d),
    }
}

/// The homogeneous state named by the flags, with input errors that name them.
pub fn state_from_flags(density: f64, restitution: f64, gamma: f64) -> Result<HomogeneousState> {
    meanfield::check_density("--density", density)?;
    if !(restitution > 0.0 && restitution <= 1.0) {
        return Err(Error::input(
            "--restitution",
            format!("must be in (0, 1], got {restitution}"),
        ));
    }
    if !(gamma > 0.0 && gamma.is_finite()) {
        return Err(Error::input(
            "--gamma",
            format!("must be in (0, ∞) e0/t0, got {gamma}"),
        ));
    }
    if restitution == 1.0 {
        Ok(HomogeneousState::equilibrium(density, 1.0))
    } else {
        Ok(HomogeneousState::driven(density, restitution, gamma))
    }
}

/// The state summary printed by `casimir theory`.
#[derive(Debug, Clone, serde::Serialize)]
struct Summary {
    state: &'static str,
    density: f64,
    restitution: f64,
    gamma: f64,
    area_fraction: f64,
    contact_value: f64,
    temperature_mean_field: f64,
    collision_frequency_mean_field: f64,
    cooling_rate: f64,
    mean_free_path: f64,
    pressure: f64,
    h: f64,
    h1: f64,
    h2: f64,
    transport: transport::Transport,
    prefactors: hydro::StructureFactors,
    c_prefactor: f64,
    c_sign_change_density: Option<f64>,
    c_prefactor_enskog: f64,
    c_sign_change_density_enskog: Option<f64>,
    cutoff_wavenumber: f64,
    /// B of T/T0 = A + B ln L, from the k⁻² prefactors, by part (each over
    /// T0).
    temperature_log_slope: TemperatureParts,
    /// ΔT/T0 in each box of `--box`.
    temperature_correction: Vec<BoxCorrection>,
}

/// The parts of a temperature correction over T0 (theory::temperature).
#[derive(Debug, Clone, serde::Serialize)]
struct TemperatureParts {
    flow: f64,
    density_temperature: f64,
    cooling: f64,
    total: f64,
}

impl TemperatureParts {
    fn of(p: &temperature::Parts, t0: f64) -> Self {
        TemperatureParts {
            flow: p.flow / t0,
            density_temperature: p.density_temperature / t0,
            cooling: p.cooling / t0,
            total: p.total() / t0,
        }
    }
}

/// The predicted ΔT/T0 of one L × L box.
#[derive(Debug, Clone, serde::Serialize)]
struct BoxCorrection {
    #[serde(rename = "box")]
    side: f64,
    relative: TemperatureParts,
}

/// The state summary of `casimir theory --json` as a JSON value (with the
/// temperature corrections of the boxes of side `boxes`).
pub fn summary_json(state: &HomogeneousState, boxes: &[f64]) -> Result<serde_json::Value> {
    serde_json::to_value(build_summary(state, boxes)?)
        .map_err(|e| Error::Runtime(format!("cannot encode JSON: {e}")))
}

fn build_summary(state: &HomogeneousState, boxes: &[f64]) -> Result<Summary> {
    let hydro = Hydrodynamics::new(*state);
    let n = state.density;
    let t0 = state.temperature;
    let cutoff = Cutoff::for_state(&hydro);
    let temperature_correction = boxes
        .iter()
        .map(|&l| {
            if !(l.is_finite() && l > 2.0) {
                return Err(Error::input(
                    "--box",
                    format!("must be box sides > 2 d, got {l}"),
                ));
            }
            let p = temperature::box_correction(&hydro, l, l, &cutoff)?;
            Ok(BoxCorrection {
                side: l,
                relative: TemperatureParts::of(&p, t0),
            })
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(Summary {
        state: if state.is_driven() {
            "driven"
        } else {
            "equilibrium"
        },
        density: n,
        restitution: state.restitution,
        gamma: state.gamma,
        area_fraction: state.area_fraction(),
        contact_value: state.contact_value(),
        temperature_mean_field: state.temperature,
        collision_frequency_mean_field: state.collision_frequency,
        cooling_rate: state.cooling_rate,
        mean_free_path: state.mean_free_path,
        pressure: state.pressure(),
        h: eos::h(n),
        h1: eos::h1(n),
        h2: eos::h2(n),
        transport: hydro.transport,
        prefactors: hydro.prefactors(),
        c_prefactor: hydro.casimir_prefactor(),
        c_sign_change_density: if state.is_driven() {
            force::sign_change_density(state.restitution, state.gamma)
        } else {
            None
        },
        c_prefactor_enskog: PressureKernel::Enskog.pressure_kernel(&hydro, &hydro.prefactors()),
        c_sign_change_density_enskog: if state.is_driven() {
            force::sign_change_density_with(PressureKernel::Enskog, state.restitution, state.gamma)
        } else {
            None
        },
        cutoff_wavenumber: hydro::cutoff_wavenumber(state),
        temperature_log_slope: TemperatureParts::of(&temperature::log_slope(&hydro), t0),
        temperature_correction,
    })
}

fn summary(state: &HomogeneousState, json: bool, boxes: &[f64]) -> Result<()> {
    let s = build_summary(state, boxes)?;
    let mut out = std::io::stdout().lock();
    let io = |e| Error::io("<stdout>", e);
    if json {
        let text = serde_json::to_string_pretty(&s)
            .map_err(|e| Error::Runtime(format!("cannot encode JSON: {e}")))?;
        writeln!(out, "{text}").map_err(io)?;
        return Ok(());
    }
    let t = &s.transport;
    let p = &s.prefactors;
    let show = |d: Option<f64>| match d {
        Some(x) => format!("{x:.4} d⁻²"),
        None => "none".to_string(),
    };
    let sign = show(s.c_sign_change_density);
    let rows: Vec<(&str, String)> = vec![
        ("state", s.state.to_string()),
        ("density n", format!("{:.4} d⁻²", s.density)),
        ("restitution α", format!("{:.4}", s.restitution)),
        ("bath Γ", format!("{:.4} e0/t0", s.gamma)),
        ("area fraction φ", format!("{:.5}", s.area_fraction)),
        ("contact value χ", format!("{:.5}", s.contact_value)),
        (
            "temperature T0",
            format!("{:.4} e0", s.temperature_mean_field),
        ),
        (
            "collision frequency ν0",
            format!("{:.4} t0⁻¹", s.collision_frequency_mean_field),
        ),
        ("cooling rate ζ0", format!("{:.4} t0⁻¹", s.cooling_rate)),
        ("mean free path l0", format!("{:.4} d", s.mean_free_path)),
        ("pressure p0 = T0 H", format!("{:.4} e0/d²", s.pressure)),
        ("H(n)", format!("{:.5} d⁻²", s.h)),
        ("H1 = H'(n)", format!("{:.5}", s.h1)),
        ("H2 = H''(n)/2", format!("{:.5} d²", s.h2)),
        (
            "shear viscosity η",
            format!("{:.5} (m e0)^½/d", t.shear_viscosity),
        ),
        (
            "bulk viscosity γ",
            format!("{:.5} (m e0)^½/d", t.bulk_viscosity),
        ),
        (
            "thermal conductivity κ",
            format!("{:.5} (e0/m)^½/d", t.thermal_conductivity),
        ),
        (
            "heat-flux coefficient μ",
            format!("{:.5} e0^(3/2) d/m^½", t.mu),
        ),
        (
            "cooling coefficient ζ_U",
            format!("{:.5}", t.cooling_rate_divergence),
        ),
        ("S⁰_nn", format!("{:.6} d⁻⁴", p.nn)),
        ("S⁰_nT", format!("{:.6} e0/d²", p.n_temp)),
        ("S⁰_TT", format!("{:.6} e0²", p.temp_temp)),
        ("S⁰_ll", format!("{:.6} e0", p.long)),
        ("S⁰_tt", format!("{:.6} e0", p.trans)),
        (
            "C = H1 S⁰_nT + T0 H2 S⁰_nn",
            format!("{:.6} e0/d²", s.c_prefactor),
        ),
        ("C changes sign at n", sign),
        (
            "C, Enskog kernel",
            format!("{:.6} e0/d²", s.c_prefactor_enskog),
        ),
        (
            "C changes sign at n (Enskog)",
            show(s.c_sign_change_density_enskog),
        ),
        ("cutoff k_c", format!("{:.4} d⁻¹", s.cutoff_wavenumber)),
        (
            "T/T0 = A + B ln L: B",
            format!(
                "{:.5} (flow {:.5}, δnδT {:.5}, cooling {:+.5})",
                s.temperature_log_slope.total,
                s.temperature_log_slope.flow,
                s.temperature_log_slope.density_temperature,
                s.temperature_log_slope.cooling
            ),
        ),
    ];
    let mut rows = rows;
    for c in &s.temperature_correction {
        let r = &c.relative;
        rows.push((
            "ΔT/T0 in an L × L box",
            format!(
                "L = {} d: {:+.5} (flow {:+.5}, δnδT {:+.5}, cooling {:+.5})",
                c.side, r.total, r.flow, r.density_temperature, r.cooling
            ),
        ));
    }
    let width = rows.iter().map(|r| r.0.chars().count()).max().unwrap_or(0);
    for (name, value) in rows {
        let pad = width - name.chars().count();
        writeln!(out, "{name}{}  {value}", " ".repeat(pad)).map_err(io)?;
    }
    Ok(())
}

/// Reads a length flag `key` (d) that must be positive and finite.
pub(super) fn positive_length(key: &str, v: f64) -> Result<f64> {
    if v > 0.0 && v.is_finite() {
        Ok(v)
    } else {
        Err(Error::input(key, format!("must be in (0, ∞) d, got {v}")))
    }
}

/// The separations from, from + step, … ≤ to (with a 1e-9 step tolerance).
pub(super) fn separations(from: f64, to: f64, step: f64) -> Result<Vec<f64>> {
    if !(step > 0.0 && step.is_finite()) {
        return Err(Error::input(
            "--step",
            format!("must be in (0, ∞) d, got {step}"),
        ));
    }
    if !(from.is_finite() && to.is_finite()) || from > to {
        return Err(Error::input(
            "--from",
            format!("must be finite and ≤ --to = {to}, got {from}"),
        ));
    }
    let count = ((to - from) / step + 1e-9).floor() + 1.0;
    if count > MAX_ROWS as f64 {
        return Err(Error::input(
            "--step",
            format!("gives {count} separations, more than {MAX_ROWS}: use a larger step"),
        ));
    }
    Ok((0..count as usize)
        .map(|i| from + step * i as f64)
        .collect())
}

fn force_command(state: &HomogeneousState, args: &ForceArgs) -> Result<()> {
    if !(args.diameter > 0.0 && args.diameter.is_finite()) {
        return Err(Error::input(
            "--diameter",
            format!("must be in (0, ∞) d, got {}", args.diameter),
        ));
    }
    if !(args.cutoff_scale > 0.0 && args.cutoff_scale.is_finite()) {
        return Err(Error::input(
            "--cutoff-scale",
            format!("must be in (0, ∞), got {}", args.cutoff_scale),
        ));
    }
    let d = args.diameter;
    let mut geometries = Vec::new();
    for &l in &args.boxes {
        let g = Geometry::new(l, d).map_err(|_| {
            Error::input(
                "--box",
                format!("must exceed 2 × --diameter = {} d, got {l}", 2.0 * d),
            )
        })?;
        geometries.push(g);
    }
    let rs = separations(args.from, args.to, args.step)?;
    if args.from <= d {
        return Err(Error::input(
            "--from",
            format!("must exceed --diameter = {d} d (R > D), got {}", args.from),
        ));
    }
    let lmin = args.boxes.iter().copied().fold(f64::INFINITY, f64::min);
    if args.to >= lmin - d {
        return Err(Error::input(
            "--to",
            format!(
                "must be below L − D = {} d (R < L − D), got {}",
                lmin - d,
                args.to
            ),
        ));
    }
    let hydro = Hydrodynamics::new(*state);
    let model = PressureModel::new(hydro, Cutoff::for_state(&hydro).scaled(args.cutoff_scale))?;
    let kernel = kernel_flag(&args.kernel)?;
    let model = KernelModel::new(model, kernel)?;
    let reg = Regularisation::SubtractLargeK;
    method_flags(args)?;
    let defaults = boundary::Settings::default();
    let duration = args.duration.unwrap_or(MOMENTUM_DURATION);
    let wall = args.wall.as_deref().unwrap_or(defaults.wall.name());
    let control = args.control.as_deref().unwrap_or(defaults.control.name());
    let boundary_settings = match args.method.as_str() {
        "ksum" => None,
        "boundary" | "momentum" => Some(boundary::Settings {
            spacing: spacing_flag(args.spacing.unwrap_or(defaults.spacing), &args.boxes, &rs)?,
            threads: parallel::threads_flag(args.threads, "--threads")?,
            duration,
            wall: wall_flag(wall)?,
            control: control_flag(control)?,
            seed: args.seed.unwrap_or(defaults.seed),
            advection: args.advection,
            layers: args
                .intruder_restitution
                .map(|restitution| boundary::thermal::Sink::Kinetic { restitution }),
            remove_drift: args.remove_drift,
            ..defaults
        }),
        other => {
            return Err(Error::input(
                "--method",
                format!("must be ksum, boundary or momentum, got {other}"),
            ));
        }
    };
    let momentum = args.method == "momentum";
    if let Some(a) = args.intruder_restitution {
        if !momentum {
            return Err(Error::input(
                "--intruder-restitution",
                "the cold layers' fluctuations are sampled by --method momentum only",
            ));
        }
        if !(a > 0.0 && a <= 1.0) {
            return Err(Error::input(
                "--intruder-restitution",
                format!("must be in (0, 1], got {a}"),
            ));
        }
    }
    if args.remove_drift && args.intruder_restitution.is_some() {
        return Err(Error::input(
            "--remove-drift",
            "is not sampled together with --intruder-restitution: ask for one",
        ));
    }
    if momentum && !(duration > 0.0 && duration.is_finite()) {
        return Err(Error::input(
            "--duration",
            format!("must be in (0, ∞) t0, got {duration}"),
        ));
    }
    let several = geometries.len() > 1;
    let mut writer = args.table.writer()?;
    let mut header: Vec<&str> = if several {
        vec!["box", "separation", "force_full", "force_k2"]
    } else {
        vec!["separation", "force_full", "force_k2"]
    };
    if boundary_settings.is_some() {
        header.push("force_boundary");
    }
    if momentum {
        header.extend(["force_momentum", "force_momentum_stderr"]);
    }
    if args.intruder_restitution.is_some() {
        header.extend([
            "force_layers",
            "force_layers_stderr",
            "layers_shift",
            "layers_shift_stderr",
        ]);
    }
    if args.remove_drift {
        header.extend([
            "force_drift_free",
            "force_drift_free_stderr",
            "drift_share",
            "drift_share_stderr",
        ]);
    }
    writer
        .write_record(&header)
        .map_err(|e| args.table.csv_error(e))?;
    let mut series = Vec::new();
    for g in &geometries {
        let mut full = Vec::with_capacity(rs.len());
        let mut k2 = Vec::with_capacity(rs.len());
        let mut walls = Vec::with_capacity(rs.len());
        let (mut balanced, mut balanced_err) = (Vec::new(), Vec::new());
        let setup = |r: f64| boundary::Setup {
            box_size: g.box_size,
            diameter: d,
            separation: r,
            shape: boundary::Shape::Discs,
        };
        // Every separation of the box on one noise stream, beside one
        // control geometry.
        let sampled = match &boundary_settings {
            Some(settings) if momentum => {
                let internal = settings.internal_part();
                let setups: Vec<_> = rs.iter().map(|&r| setup(r)).collect();
                boundary::balance::reynolds_forces(&hydro, &setups, settings, &internal)?
            }
            _ => Vec::new(),
        };
        for (i, &r) in rs.iter().enumerate() {
            let f = model.reduced_force(g, r, Spectrum::Full, reg)?;
            let f2 = model.reduced_force(g, r, Spectrum::InverseSquare, reg)?;
            let mut record = Vec::with_capacity(5);
            if several {
                record.push(g.box_size.to_string());
            }
            record.extend([r.to_string(), f.to_string(), f2.to_string()]);
            if let Some(settings) = &boundary_settings {
                // The uniform-mean wall sum reads a staircase: with cut
                // cells its column is NaN, not a number of another wall.
                if settings.wall.boundary() == boundary::grid::Boundary::Cut {
                    record.push(f64::NAN.to_string());
                } else {
                    let b = boundary::force(&hydro, &setup(r), settings)?;
                    let fb = b.of(kernel);
                    eprintln!(
                        "boundary theory: L = {} d, R = {r} d: F·D/T0 = {fb:.4} ({:.1} s)",
                        g.box_size, b.cost.seconds
                    );
                    record.push(fb.to_string());
                    walls.push((r, fb));
                }
                if let Some(m) = sampled.get(i) {
                    let part = |p: &boundary::balance::Controlled| {
                        format!(
                            "{:.4} ± {:.4} (plain {:.4} ± {:.4}, control {:.4} ± {:.4}, correlation {:.3})",
                            p.estimate.mean,
                            p.estimate.stderr,
                            p.plain.mean,
                            p.plain.stderr,
                            p.control.mean,
                            p.control.stderr,
                            p.correlation
                        )
                    };
                    eprintln!(
                        "momentum balance ({}, control {}{}): L = {} d, R = {r} d: F·D/T0 = {:.4} ± {:.4}; \
                         bath {}; internal {}; {:.1} s for all separations",
                        wall,
                        control,
                        if args.advection {
                            format!(", advection at Courant number ≤ {:.3}", m.courant)
                        } else {
                            String::new()
                        },
                        g.box_size,
                        m.force.mean,
                        m.force.stderr,
                        part(&m.bath),
                        part(&m.internal),
                        m.cost.seconds
                    );
                    record.extend([m.force.mean.to_string(), m.force.stderr.to_string()]);
                    if let Some(l) = &m.layered {
                        eprintln!(
                            "momentum balance on the cold layers: L = {} d, R = {r} d: F·D/T0 = {:.4} ± {:.4}; bath {}; shift of the bath's part {}",
                            g.box_size,
                            l.force.mean,
                            l.force.stderr,
                            part(&l.bath),
                            part(&l.shift)
                        );
                        record.extend([
                            l.force.mean.to_string(),
                            l.force.stderr.to_string(),
                            l.shift.estimate.mean.to_string(),
                            l.shift.estimate.stderr.to_string(),
                        ]);
                    }
                    if let Some(f) = &m.drift_free {
                        eprintln!(
                            "momentum balance without the drift: L = {} d, R = {r} d: F·D/T0 = {:.4} ± {:.4}; bath {}; internal {}; the drift's share {:.4} ± {:.4}",
                            g.box_size,
                            f.force.mean,
                            f.force.stderr,
                            part(&f.bath),
                            part(&f.internal),
                            f.share.mean,
                            f.share.stderr
                        );
                        record.extend([
                            f.force.mean.to_string(),
                            f.force.stderr.to_string(),
                            f.share.mean.to_string(),
                            f.share.stderr.to_string(),
                        ]);
                    }
                    balanced.push((r, m.force.mean));
                    balanced_err.push(m.force.stderr);
                }
            }
            writer
                .write_record(&record)
                .map_err(|e| args.table.csv_error(e))?;
            full.push((r, f));
            k2.push((r, f2));
        }
        series.push(Series::new(format!("full S(k), L = {}", g.box_size), full));
        series.push(Series::new(format!("k⁻² part, L = {}", g.box_size), k2));
        if !walls.is_empty() {
            series.push(Series::new(format!("boundary, L = {}", g.box_size), walls));
        }
        if !balanced.is_empty() {
            series.push(
                Series::new(format!("momentum balance, L = {}", g.box_size), balanced)
                    .with_errors(balanced_err),
            );
        }
    }
    args.table.finish(writer)?;
    if let Some(path) = &args.measured {
        for g in &geometries {
            let rows = measured_force(path, g.box_size)?;
            let errors = rows.iter().map(|r| r.2).collect();
            let points = rows.iter().map(|r| (r.0, r.1)).collect();
            series.push(
                Series::new(format!("measured, L = {}", g.box_size), points)
                    .with_errors(errors)
                    .markers(),
            );
        }
    }
    if let Some(path) = args.table.figure() {
        let title = format!(
            "Predicted force ({} kernel), n = {}, α = {}, D = {d}",
            kernel.name(),
            state.density,
            state.restitution
        );
        Plot::new(&title, "R / d", "F D / T0").draw(&path, &series)?;
    }
    Ok(())
}

/// (R, F·D/T0, its error) of the rows of box side `box_size` in a merged
/// scan table, sorted by R.
fn measured_force(path: &std::path::Path, box_size: f64) -> Result<Vec<(f64, f64, f64)>> {
    let bad = |m: String| Error::input("--measured", format!("{}: {m}", path.display()));
    let mut reader = csv::Reader::from_path(path).map_err(|e| bad(e.to_string()))?;
    let headers = reader.headers().map_err(|e| bad(e.to_string()))?.clone();
    let column = |name: &str| {
        headers
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| bad(format!("no column `{name}` (a table of `casimir merge`?)")))
    };
    let cols = [
        column("lx_d")?,
        column("separation_d")?,
        column("f_d_over_t0")?,
        column("f_d_over_t0_stderr")?,
    ];
    let mut rows = Vec::new();
    for (line, record) in reader.records().enumerate() {
        let record = record.map_err(|e| bad(e.to_string()))?;
        let value = |i: usize| -> Result<f64> {
            let text = record.get(cols[i]).unwrap_or("");
            text.parse::<f64>()
                .map_err(|_| bad(format!("row {}: `{text}` is not a number", line + 2)))
        };
        if (value(0)? - box_size).abs() < 1e-9 {
            rows.push((value(1)?, value(2)?, value(3)?));
        }
    }
    rows.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(rows)
}

/// Reads `--control`: one of [`boundary::Control::ALL`]'s names.
pub fn control_flag(name: &str) -> Result<boundary::Control> {
    named(
        "--control",
        name,
        boundary::Control::ALL,
        boundary::Control::name,
    )
}

/// Reads `--wall`: one of [`boundary::Wall::ALL`]'s names.
pub fn wall_flag(name: &str) -> Result<boundary::Wall> {
    named("--wall", name, boundary::Wall::ALL, boundary::Wall::name)
}

/// Reads `--kernel`: one of [`PressureKernel::ALL`]'s names.
pub fn kernel_flag(name: &str) -> Result<PressureKernel> {
    named("--kernel", name, PressureKernel::ALL, PressureKernel::name)
}

/// The one of `all` whose name is `name`, or an input error on `flag`
/// that lists the names.
fn named<T: Copy, const N: usize>(
    flag: &str,
    name: &str,
    all: [T; N],
    name_of: fn(T) -> &'static str,
) -> Result<T> {
    all.into_iter()
        .find(|&v| name_of(v) == name)
        .ok_or_else(|| {
            Error::input(
                flag,
                format!("must be one of {}, got {name}", all.map(name_of).join(", ")),
            )
        })
}

/// The sampled time of each bath replica of `--method momentum` without
/// `--duration` (t0).
const MOMENTUM_DURATION: f64 = 4000.0;

/// Refuses a flag that the chosen `--method` would not read: the sampled
/// momentum balance's own flags outside `--method momentum`, and the
/// grid's outside `boundary` and `momentum`, so that no flag is silently
/// ignored.
fn method_flags(args: &ForceArgs) -> Result<()> {
    let sampled = [
        ("--duration", args.duration.is_some()),
        ("--control", args.control.is_some()),
        ("--seed", args.seed.is_some()),
        ("--advection", args.advection),
        ("--remove-drift", args.remove_drift),
    ];
    let grid = [
        ("--spacing", args.spacing.is_some()),
        ("--wall", args.wall.is_some()),
        ("--threads", args.threads.is_some()),
    ];
    let method = args.method.as_str();
    let refused = sampled
        .iter()
        .filter(|_| method != "momentum")
        .map(|&(flag, given)| (flag, given, "the sampled --method momentum"))
        .chain(
            grid.iter()
                .filter(|_| method == "ksum")
                .map(|&(flag, given)| (flag, given, "--method boundary and momentum")),
        )
        .find(|&(_, given, _)| given);
    match refused {
        Some((flag, _, only)) => Err(Error::input(
            flag,
            format!("applies to {only} only, got --method {method}"),
        )),
        None => Ok(()),
    }
}

/// Checks `--spacing` h: positive, and every box side and separation a
/// whole number of it (the grid must hold each intruder symmetrically).
pub fn spacing_flag(h: f64, boxes: &[f64], separations: &[f64]) -> Result<f64> {
    if !(h > 0.0 && h.is_finite()) {
        return Err(Error::input(
            "--spacing",
            format!("must be in (0, ∞) d, got {h}"),
        ));
    }
    if let Some(x) = boxes
        .iter()
        .chain(separations)
        .find(|&&x| !boundary::on_grid(x, h))
    {
        return Err(Error::input(
            "--spacing",
            format!("every --box and separation must be a whole number of h = {h} d; {x} d is not"),
        ));
    }
    Ok(h)
}

fn structure_command(state: &HomogeneousState, args: &StructureArgs) -> Result<()> {
    if !(args.kmin > 0.0 && args.kmin.is_finite()) {
        return Err(Error::input(
            "--kmin",
            format!("must be in (0, ∞) d⁻¹, got {}", args.kmin),
        ));
    }
    if !(args.kmax > args.kmin && args.kmax.is_finite()) {
        return Err(Error::input(
            "--kmax",
            format!(
                "must be in (--kmin, ∞) = ({}, ∞) d⁻¹, got {}",
                args.kmin, args.kmax
            ),
        ));
    }
    if !(2..=MAX_ROWS).contains(&args.points) {
        return Err(Error::input(
            "--points",
            format!("must be in [2, {MAX_ROWS}], got {}", args.points),
        ));
    }
    let hydro = Hydrodynamics::new(*state);
    let ratio = (args.kmax / args.kmin).ln();
    let mut writer = args.table.writer()?;
    writer
        .write_record(["k", "S_nn", "S_nT", "S_TT", "S_ll", "S_tt"])
        .map_err(|e| args.table.csv_error(e))?;
    let names = ["S_nn", "|S_nT|", "S_TT", "S_ll", "S_tt"];
    let mut curves: Vec<Vec<(f64, f64)>> = vec![Vec::new(); names.len()];
    for i in 0..args.points {
        let k = args.kmin * (ratio * i as f64 / (args.points - 1) as f64).exp();
        let s = hydro
            .structure(k)
            .ok_or_else(|| Error::Runtime(format!("no stationary structure factor at k = {k}")))?;
        let values = [s.nn, s.n_temp, s.temp_temp, s.long, s.trans];
        let mut record = vec![k.to_string()];
        record.extend(values.iter().map(|v| v.to_string()));
        writer
            .write_record(&record)
            .map_err(|e| args.table.csv_error(e))?;
        for (curve, v) in curves.iter_mut().zip(values) {
            curve.push((k, v.abs()));
        }
    }
    args.table.finish(writer)?;
    if let Some(path) = args.table.figure() {
        let series: Vec<Series> = names
            .iter()
            .zip(curves)
            .map(|(name, points)| Series::new(*name, points))
            .collect();
        let title = format!(
            "Structure factors, n = {}, α = {}",
            state.density, state.restitution
        );
        Plot::new(&title, "k d", "S(k)")
            .log(true, true)
            .draw(&path, &series)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Args;

    /// The help of `--wall` and `--control` names as default the
    /// condition that `boundary::Settings::default()` holds, which is the
    /// one an unset flag gets; each name of a wall, control and kernel
    /// reads back as its own value, and other names are refused.
    #[test]
    fn help_names_the_defaults_that_unset_grid_flags_get() {
        let command = ForceArgs::augment_args(clap::Command::new("force"));
        let help = |id: &str| {
            let arg = command.get_arguments().find(|a| a.get_id() == id);
            arg.and_then(|a| a.get_help())
                .map(|h| h.to_string())
                .unwrap()
        };
        let defaults = boundary::Settings::default();
        let wall = format!("[default: {}]", defaults.wall.name());
        let control = format!("[default: {}]", defaults.control.name());
        assert!(help("wall").contains(&wall), "{}", help("wall"));
        assert!(help("control").contains(&control), "{}", help("control"));
        for w in boundary::Wall::ALL {
            assert_eq!(wall_flag(w.name()).unwrap(), w);
        }
        for c in boundary::Control::ALL {
            assert_eq!(control_flag(c.name()).unwrap(), c);
        }
        for k in PressureKernel::ALL {
            assert_eq!(kernel_flag(k.name()).unwrap(), k);
        }
        assert!(wall_flag("sticky").is_err() && control_flag("mirror").is_err());
        assert!(kernel_flag("virial").is_err());
    }
}
