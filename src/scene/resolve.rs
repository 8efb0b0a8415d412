//! Validation: a [`SceneFile`] becomes a [`Scene`] with every default filled
//! and every value inside its allowed range, or an error naming the key.
//!
//! One function per section of the file, called in this order (box,
//! intruders, grains, collisions, bath, initial, run, gpu, observe) so that
//! a section's checks may use the sections before it (the grains the box
//! and the intruders, the run's window the collision time, the snapshots'
//! size the particle count, the structure factors' modes the box), which is also the
//! order in which errors are reported. Each returns the
//! section's values in the file's units (d, e0, t0) and writes the section
//! back with every default filled, for `scene.toml`; [`resolve`] only
//! converts to the engines' units and assembles. A new key touches its
//! section's function and struct. Every number is checked to be finite
//! (TOML reads `nan` and `inf`), with an error naming its key.

use super::schedule;
use super::timestep::{Timescales, round_down};
use super::*;
use crate::physics::lattice::min_image_x;
use crate::theory::meanfield::HomogeneousState;

/// Default collapse guard, in √(e0/m): contacts slower than this are elastic.
/// At thermal speeds a collision this slow has probability ~10⁻⁹, so the
/// guard only acts near inelastic collapse (where relative speeds shrink
/// geometrically).
pub const DEFAULT_COLLAPSE_SPEED: f64 = 1e-4;

/// Most grains a scene may have: the engines index grains with 32 bits and
/// keep `u32::MAX` for "no grain".
pub const MAX_GRAINS: u64 = u32::MAX as u64 - 1;

/// Most force windows a run may have (`run.duration / run.window`).
pub const MAX_WINDOWS: f64 = 1e7;

/// Shortest force window, as a fraction of the mean time between a grain's
/// collisions at the reference temperature: a window must be able to hold
/// a contact.
pub const MIN_WINDOW_COLLISION_TIMES: f64 = 1e-3;

/// Finest time step the engines must resolve at the end of a run (t0): the
/// simulation advances in intervals of at most 1 t0, whose ends must be
/// distinct and accurate.
pub const CLOCK_RESOLUTION_T0: f64 = 1e-6;

/// Longest run, `run.equilibration + run.duration` (t0): below it the f64
/// spacing of the clock (at most ε·t for a time t) stays within
/// [`CLOCK_RESOLUTION_T0`]; about 4.5·10⁹ t0.
pub const MAX_END_T0: f64 = CLOCK_RESOLUTION_T0 / f64::EPSILON;

/// Most bath kicks a run may expect to draw per replica, grains ×
/// (run.equilibration + run.duration)/bath.tau: at the event engine's few
/// 10⁶ events per second, 10¹⁵ kicks take years. A tiny `bath.tau`
/// (10⁻⁹ t0 on paper-l60 asks for 10¹⁶) would otherwise start a run that
/// never ends. (Replicas are bounded by memory, and a GPU step draws at
/// most `gpu.dt/bath.tau` ≤ 10 kicks per grain.)
pub const MAX_EXPECTED_KICKS: f64 = 1e15;

/// Most bytes a run's `snapshots.extxyz` may be expected to take (100 GB).
pub const MAX_SNAPSHOT_BYTES: f64 = 1e11;

/// Bytes per particle line of a snapshot, an upper estimate (species, three
/// coordinates, three velocity components, radius and kind, each number in
/// at most 22 characters).
pub const SNAPSHOT_LINE_BYTES: f64 = 170.0;

/// Most cells on one side of the field-map grid (`observe.grid`).
pub const MAX_GRID_SIDE: usize = 4096;

/// Most cells of the field-map grid, nx × ny (its sums take 40 bytes a cell
/// and travel with every checkpoint).
pub const MAX_GRID_CELLS: usize = 1 << 20;

/// Most wavevectors (one of each ±k pair) the structure factors may sample:
/// each sample costs grains × modes complex products, and the per-shell
/// block sums travel with every checkpoint.
pub const MAX_STRUCTURE_MODES: usize = 20_000;

/// Finest position the engines must resolve anywhere in the box (d): the
/// initial lattice leaves gaps of 10⁻⁶ d.
pub const POSITION_RESOLUTION: f64 = 1e-6;

/// Longest box side (d): below it the f64 spacing of positions (at most
/// ε·L) stays within [`POSITION_RESOLUTION`]; about 4.5·10⁹ d.
pub const MAX_SIDE: f64 = POSITION_RESOLUTION / f64::EPSILON;

/// Checks a scene file and fills defaults.
pub fn resolve(f: &SceneFile) -> Result<Scene> {
    check_version(f.version)?;
    let bx = resolve_box(&f.box_.clone().unwrap_or_default())?;
    let intruders = resolve_intruders(f.intruders.as_ref(), bx.lx, bx.ly)?;
    let grains = resolve_grains(&f.grains.clone().unwrap_or_default(), &bx, &intruders)?;
    let collisions = resolve_collisions(&f.collisions.clone().unwrap_or_default())?;
    let bath = resolve_bath(f.bath.as_ref())?;
    let initial = resolve_initial(
        &f.initial.clone().unwrap_or_default(),
        bath.as_ref(),
        &grains,
        &collisions,
    )?;
    let (units, initial_temperature) = units(bath.as_ref(), &initial);
    // In e0: without a bath the initial temperature is the energy unit.
    let scales = Timescales::of(
        grains.density,
        collisions.restitution,
        bath.is_some(),
        if bath.is_some() {
            initial.temperature
        } else {
            1.0
        },
        bx.lx.max(bx.ly),
    );
    let particles = grains.count + intruders.len();
    let run = resolve_run(
        &f.run.clone().unwrap_or_default(),
        &scales,
        units,
        particles,
    )?;
    let gpu = resolve_gpu(&f.gpu.clone().unwrap_or_default())?;
    check_kick_count(bath.as_ref(), &grains, &run, &gpu)?;
    let observe = resolve_observe(f.observe.as_ref(), &bx, &run)?;

    let resolved_file = SceneFile {
        version: Some(SCENE_VERSION),
        box_: Some(bx.section()),
        grains: Some(grains.section()),
        collisions: Some(collisions.section()),
        bath: bath.as_ref().map(BathE0::section),
        intruders: intruders_section(&intruders),
        initial: Some(initial.section()),
        run: Some(run.section()),
        gpu: Some(gpu.section()),
        observe: observe.section(),
    };

    let advice = shear_advice(
        bath.is_some(),
        run.equilibration,
        run.duration,
        scales.shear,
    );
    let mut scene = Scene {
        lx: bx.lx,
        ly: bx.ly,
        grains: grains.count,
        density: grains.density,
        restitution: collisions.restitution,
        collapse_speed: collisions.collapse_speed * units.speed(),
        bath: bath.map(|b| Bath {
            gamma: b.gamma,
            tau: b.tau * units.time,
            remove_drift: b.remove_drift,
        }),
        intruders,
        initial_temperature,
        duration: run.duration * units.time,
        equilibration: run.equilibration * units.time,
        window: run.window.map(|w| w * units.time),
        seed: run.seed,
        engine: run.engine,
        replicas: run.replicas,
        gpu: GpuSettings {
            dt: gpu.dt.unwrap_or(f64::NAN) * units.time,
            bath_mode: gpu.bath_mode,
            steps_per_submit: gpu.steps_per_submit,
        },
        snapshots: run.snapshots.map(|e| e * units.time),
        observe: Observe {
            velocity_shape: observe.velocity_shape,
            local_shape: observe.local_shape.clone(),
            grid: observe.grid,
            structure: observe.structure.map(|(every, kmax)| StructureSampling {
                every: every * units.time,
                kmax,
            }),
        },
        units,
        shear_relaxation: scales.shear * units.time,
        advice,
        grains_key: grains.key,
        resolved_file,
        given: toml::Table::try_from(f).unwrap_or_default(),
    };
    if gpu.dt.is_none() {
        // The default depends on the rest of the scene; it is written out
        // rounded down to three significant digits, so that the resolved
        // file gives the same dt when read again.
        let dt = scales.default_dt();
        scene.gpu.dt = dt * units.time;
        if let Some(g) = scene.resolved_file.gpu.as_mut() {
            g.dt = Some(dt);
        }
    }
    Ok(scene)
}

// ---------------------------------------------------------------- helpers

/// `x` if it is a finite number, else an error naming `key` and what is
/// `allowed` (NaN and ±∞ are never in range, whatever the comparison says).
fn finite(key: &str, x: f64, allowed: &str) -> Result<f64> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(Error::input(
            key,
            format!("must be a finite number {allowed}, got {}", Num(x)),
        ))
    }
}

/// A required number > 0 (in `unit`).
fn positive(key: &str, v: Option<f64>, unit: &str) -> Result<f64> {
    match v {
        None => Err(Error::input(key, format!("missing; must be > 0 {unit}"))),
        Some(x) => {
            finite(key, x, &format!("> 0 {unit}"))?;
            if x > 0.0 {
                Ok(x)
            } else {
                Err(Error::input(
                    key,
                    format!("must be > 0 {unit}, got {}", Num(x)),
                ))
            }
        }
    }
}

/// An optional number >= 0 (in `unit`), `default` when absent.
fn non_negative(key: &str, v: Option<f64>, default: f64, unit: &str) -> Result<f64> {
    match v {
        None => Ok(default),
        Some(x) => {
            finite(key, x, &format!(">= 0 {unit}"))?;
            if x >= 0.0 {
                Ok(x)
            } else {
                Err(Error::input(
                    key,
                    format!("must be >= 0 {unit}, got {}", Num(x)),
                ))
            }
        }
    }
}

/// A number in a message: as written in a scene file where that is short,
/// else in exponent form (Rust prints 1e-300 with 300 digits).
struct Num(f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let a = self.0.abs();
        if a == 0.0 || !a.is_finite() || (1e-5..1e16).contains(&a) {
            write!(f, "{}", self.0)
        } else {
            write!(f, "{:e}", self.0)
        }
    }
}

/// A computed number in a message, to four decimals.
fn short(x: f64) -> String {
    if (1e-3..1e6).contains(&x.abs()) {
        format!("{x:.4}")
    } else {
        format!("{x:.4e}")
    }
}

/// The f64 spacing at `x`: the distance to the next larger magnitude (NaN
/// for ±∞ and NaN).
fn ulp(x: f64) -> f64 {
    let a = x.abs();
    f64::from_bits(a.to_bits() + 1) - a
}

// ---------------------------------------------------------------- version

fn check_version(v: Option<u32>) -> Result<()> {
    match v {
        Some(SCENE_VERSION) => Ok(()),
        Some(v) => Err(Error::input(
            "version",
            format!("this program reads version {SCENE_VERSION}, got {v}"),
        )),
        None => Err(Error::input(
            "version",
            format!("missing; write `version = {SCENE_VERSION}`"),
        )),
    }
}

// ---------------------------------------------------------------- [box]

/// The box (d), and the key that set it.
struct BoxDims {
    lx: f64,
    ly: f64,
    /// `box.size` or `box.lx`: named when the box is too large.
    key: &'static str,
}

fn resolve_box(b: &BoxSection) -> Result<BoxDims> {
    let side = |key: &str, v: Option<f64>| {
        let x = positive(key, v, "d")?;
        if x <= MAX_SIDE {
            Ok(x)
        } else {
            Err(Error::input(
                key,
                format!(
                    "must be at most {MAX_SIDE:.4e} d (beyond, the f64 spacing of positions \
                     exceeds {POSITION_RESOLUTION:e} d), got {}",
                    Num(x)
                ),
            ))
        }
    };
    match (b.size, b.lx, b.ly) {
        (Some(_), Some(_), _) | (Some(_), _, Some(_)) => Err(Error::input(
            "box.size",
            "sets both sides; give either box.size or box.lx and box.ly",
        )),
        (Some(s), None, None) => {
            let s = side("box.size", Some(s))?;
            Ok(BoxDims {
                lx: s,
                ly: s,
                key: "box.size",
            })
        }
        (None, lx, ly) => Ok(BoxDims {
            lx: side("box.lx", lx)?,
            ly: side("box.ly", ly)?,
            key: "box.lx",
        }),
    }
}

impl BoxDims {
    fn section(&self) -> BoxSection {
        BoxSection {
            lx: Some(self.lx),
            ly: Some(self.ly),
            size: None,
        }
    }
}

// ---------------------------------------------------------------- [intruders]

fn resolve_intruders(sec: Option<&IntrudersSection>, lx: f64, ly: f64) -> Result<Vec<Intruder>> {
    let Some(sec) = sec else {
        return Ok(Vec::new());
    };
    let list = match (&sec.list, sec.diameter, sec.separation) {
        (Some(_), Some(_), _) | (Some(_), _, Some(_)) => {
            return Err(Error::input(
                "intruders.list",
                "give either intruders.list or intruders.diameter with intruders.separation",
            ));
        }
        (Some(list), None, None) => intruder_list(list, lx, ly)?,
        (None, dia, sep) => intruder_pair(dia, sep, lx, ly)?,
    };
    check_intruders_fit(&list, lx, ly)?;
    Ok(list)
}

/// `intruders.list`: each centre inside the box, each diameter > 0.
fn intruder_list(list: &[IntruderEntry], lx: f64, ly: f64) -> Result<Vec<Intruder>> {
    for (k, i) in list.iter().enumerate() {
        let key = format!("intruders.list[{k}]");
        let inside = format!("in [0, {lx}) × [0, {ly}) d");
        finite(&format!("{key}.x"), i.x, &inside)?;
        finite(&format!("{key}.y"), i.y, &inside)?;
        if !(i.x >= 0.0 && i.x < lx && i.y >= 0.0 && i.y < ly) {
            // The coordinate out of the box names the key (x first).
            let axis = if i.x >= 0.0 && i.x < lx { "y" } else { "x" };
            return Err(Error::input(
                format!("{key}.{axis}"),
                format!("centre ({}, {}) must lie {inside}", Num(i.x), Num(i.y)),
            ));
        }
        positive(&format!("{key}.diameter"), Some(i.diameter), "d")?;
    }
    Ok(list
        .iter()
        .map(|i| Intruder {
            x: i.x,
            y: i.y,
            diameter: i.diameter,
        })
        .collect())
}

/// `intruders.diameter` and `intruders.separation`: a symmetric pair on the
/// horizontal line through the box centre.
fn intruder_pair(dia: Option<f64>, sep: Option<f64>, lx: f64, ly: f64) -> Result<Vec<Intruder>> {
    let d = positive("intruders.diameter", dia, "d")?;
    if 2.0 * d >= lx || d + 1.0 >= ly {
        return Err(Error::input(
            "intruders.diameter",
            format!(
                "must be < min(Lx/2, Ly − d) = {} d so that the pair fits the box, got {}",
                (0.5 * lx).min(ly - 1.0),
                Num(d)
            ),
        ));
    }
    let r = positive("intruders.separation", sep, "d")?;
    if r <= d || lx - r <= d {
        return Err(Error::input(
            "intruders.separation",
            format!(
                "must be in ({d}, {}) d so the intruders (D = {d}) overlap neither each other nor their periodic images in Lx = {lx}, got {}",
                lx - d,
                Num(r),
                d = Num(d)
            ),
        ));
    }
    Ok(vec![
        Intruder {
            x: 0.5 * (lx - r),
            y: 0.5 * ly,
            diameter: d,
        },
        Intruder {
            x: 0.5 * (lx + r),
            y: 0.5 * ly,
            diameter: d,
        },
    ])
}

/// Each intruder narrower than the box less a grain, and no two overlapping
/// (periodic images included).
fn check_intruders_fit(list: &[Intruder], lx: f64, ly: f64) -> Result<()> {
    for (k, a) in list.iter().enumerate() {
        // An intruder wider than the box would overlap its own image, and a
        // grain must be able to pass beside it.
        if a.diameter + 1.0 >= lx.min(ly) {
            return Err(Error::input(
                "intruders.diameter",
                format!(
                    "must be < min(Lx, Ly) − d = {} d, got {}",
                    lx.min(ly) - 1.0,
                    Num(a.diameter)
                ),
            ));
        }
        for (j, b) in list.iter().enumerate().skip(k + 1) {
            let dx = min_image_x(a.x - b.x, lx);
            let dy = min_image_x(a.y - b.y, ly);
            if (dx * dx + dy * dy).sqrt() <= 0.5 * (a.diameter + b.diameter) {
                return Err(Error::input(
                    "intruders.list",
                    format!("intruders {k} and {j} overlap (periodic box {lx} × {ly} d)"),
                ));
            }
        }
    }
    Ok(())
}

/// The intruders as an explicit list (none: no section).
fn intruders_section(intruders: &[Intruder]) -> Option<IntrudersSection> {
    (!intruders.is_empty()).then(|| IntrudersSection {
        diameter: None,
        separation: None,
        list: Some(
            intruders
                .iter()
                .map(|i| IntruderEntry {
                    x: i.x,
                    y: i.y,
                    diameter: i.diameter,
                })
                .collect(),
        ),
    })
}

// ---------------------------------------------------------------- [grains]

/// The grains: their count and number density over the free area (d⁻²).
struct Grains {
    count: usize,
    density: f64,
    /// The key that set the count (see [`Scene::grains_key`]).
    key: &'static str,
}

fn resolve_grains(g: &GrainsSection, bx: &BoxDims, intruders: &[Intruder]) -> Result<Grains> {
    let free = free_area(bx.lx, bx.ly, intruders);
    let covered = bx.lx * bx.ly - free;
    let (count, key) = match (g.count, g.density) {
        (Some(c), _) => {
            let n = c as f64 / free;
            // Also refuses a density of 0 or NaN from a box too large to
            // have an area.
            if !(n > 0.0 && n <= MAX_DENSITY) {
                return Err(Error::input(
                    "grains.count",
                    format!(
                        "must give a density in (0, {MAX_DENSITY}] d⁻² over the free area {free:.1} d², got {c} ({n:.3} d⁻²)"
                    ),
                ));
            }
            if c > MAX_GRAINS {
                return Err(Error::input(
                    "grains.count",
                    format!(
                        "must be at most {MAX_GRAINS} (the engines index grains with 32 bits), got {c}"
                    ),
                ));
            }
            (c as usize, "grains.count")
        }
        (None, Some(n)) => {
            let allowed = format!(
                "in (0, {MAX_DENSITY}] d⁻² (close packing is 1.1547; the initial lattice reaches {MAX_DENSITY})"
            );
            finite("grains.density", n, &allowed)?;
            if !(n > 0.0 && n <= MAX_DENSITY) {
                return Err(Error::input(
                    "grains.density",
                    format!("must be {allowed}, got {}", Num(n)),
                ));
            }
            let c = (n * free).round();
            if c > MAX_GRAINS as f64 {
                return Err(box_too_large(bx, n, c, covered));
            }
            if c == 0.0 {
                return Err(Error::input(
                    "grains.density",
                    format!("gives no grain in the free area {free:.1} d²"),
                ));
            }
            (c as usize, bx.key)
        }
        (None, None) => {
            return Err(Error::input(
                "grains.density",
                "missing; give grains.density (d⁻²) or grains.count",
            ));
        }
    };
    Ok(Grains {
        count,
        density: count as f64 / free,
        key,
    })
}

/// The box gives `count` grains at density `n`, more than the engines'
/// 32-bit indices allow: the error names the box key and its largest value
/// (`covered`: the intruders' area, d²).
fn box_too_large(bx: &BoxDims, n: f64, count: f64, covered: f64) -> Error {
    // (An area too large for f64 leaves the covered area NaN: none then.)
    let covered = if covered.is_finite() { covered } else { 0.0 };
    let max_area = MAX_GRAINS as f64 / n + covered;
    let (what, allowed) = if bx.key == "box.size" {
        (
            format!("{} d", bx.lx),
            format!("must be at most {:.0} d", max_area.sqrt().floor()),
        )
    } else {
        (
            format!("{} × {} d", bx.lx, bx.ly),
            format!("box.lx × box.ly must be at most {max_area:.4e} d²"),
        )
    };
    Error::input(
        bx.key,
        format!(
            "{what} at grains.density = {n} d⁻² gives {count:.4e} grains, more than the {MAX_GRAINS} \
             the engines' 32-bit grain indices allow: {allowed}"
        ),
    )
}

impl Grains {
    fn section(&self) -> GrainsSection {
        GrainsSection {
            density: None,
            count: Some(self.count as u64),
        }
    }
}

// ---------------------------------------------------------------- [collisions]

/// The contact rule; the collapse guard in √(e0/m).
struct Collisions {
    restitution: f64,
    collapse_speed: f64,
}

fn resolve_collisions(c: &CollisionsSection) -> Result<Collisions> {
    let restitution = match c.restitution {
        Some(a) => {
            finite("collisions.restitution", a, "in (0, 1]")?;
            if !(a > 0.0 && a <= 1.0) {
                return Err(Error::input(
                    "collisions.restitution",
                    format!("must be in (0, 1], got {}", Num(a)),
                ));
            }
            a
        }
        None => {
            return Err(Error::input(
                "collisions.restitution",
                "missing; must be in (0, 1]",
            ));
        }
    };
    let collapse_speed = non_negative(
        "collisions.collapse_speed",
        c.collapse_speed,
        DEFAULT_COLLAPSE_SPEED,
        "√(e0/m)",
    )?;
    Ok(Collisions {
        restitution,
        collapse_speed,
    })
}

impl Collisions {
    fn section(&self) -> CollisionsSection {
        CollisionsSection {
            restitution: Some(self.restitution),
            collapse_speed: Some(self.collapse_speed),
        }
    }
}

// ---------------------------------------------------------------- [bath]

/// The bath in the file's units: Γ (e0/t0), τ (t0).
struct BathE0 {
    gamma: f64,
    tau: f64,
    remove_drift: bool,
}

fn resolve_bath(b: Option<&BathSection>) -> Result<Option<BathE0>> {
    let Some(b) = b else {
        return Ok(None);
    };
    Ok(Some(BathE0 {
        gamma: positive("bath.gamma", b.gamma, "e0/t0")?,
        tau: positive("bath.tau", b.tau, "t0")?,
        remove_drift: b.remove_drift.unwrap_or(false),
    }))
}

impl BathE0 {
    fn section(&self) -> BathSection {
        BathSection {
            gamma: Some(self.gamma),
            tau: Some(self.tau),
            remove_drift: Some(self.remove_drift),
        }
    }
}

// ---------------------------------------------------------------- [initial]

/// The initial state: its temperature (e0).
struct Initial {
    temperature: f64,
}

fn resolve_initial(
    i: &InitialSection,
    bath: Option<&BathE0>,
    grains: &Grains,
    collisions: &Collisions,
) -> Result<Initial> {
    let temperature = match (i.temperature, bath) {
        (Some(t), _) => positive("initial.temperature", Some(t), "e0")?,
        // In e0 and t0, Γ = 1.
        (None, Some(_)) if collisions.restitution < 1.0 => {
            HomogeneousState::driven(grains.density, collisions.restitution, 1.0).temperature
        }
        (None, Some(_)) => {
            return Err(Error::input(
                "initial.temperature",
                "missing; needed with a bath and restitution = 1 (no steady state), must be > 0 e0",
            ));
        }
        (None, None) => 1.0,
    };
    if !temperature.is_finite() {
        // The mean-field T0 of a nearly elastic, nearly empty gas.
        return Err(Error::input(
            "initial.temperature",
            format!(
                "the mean-field T0 at n = {:e} d⁻², α = {} is not a finite number; give \
                 initial.temperature (> 0 e0)",
                grains.density, collisions.restitution
            ),
        ));
    }
    Ok(Initial { temperature })
}

impl Initial {
    fn section(&self) -> InitialSection {
        InitialSection {
            temperature: Some(self.temperature),
        }
    }
}

/// The engines' units, and the initial temperature in them: Γ sets the
/// units with a bath; without, the initial temperature is the energy unit,
/// so the engines start at T = 1 internally and report in units of it.
fn units(bath: Option<&BathE0>, initial: &Initial) -> (Units, f64) {
    match bath {
        Some(b) => {
            let units = Units::from_gamma(b.gamma);
            (units, initial.temperature * units.energy)
        }
        None => (
            Units::from_temperature(initial.temperature),
            initial.temperature,
        ),
    }
}

/// Equilibration, in shear relaxation times, after which the slowest
/// mode's fluctuations have grown to 1 − e⁻⁴ = 98% of their stationary
/// size (a mode's variance relaxes at twice its amplitude's rate).
pub const EQUILIBRATION_SHEAR_TIMES: f64 = 2.0;

/// Measured time, in shear relaxation times, below which the temperature's
/// error reaches no plateau in a driven box (its slowest part decorrelates
/// over about one).
pub const DURATION_SHEAR_TIMES: f64 = 3.0;

/// What a driven scene's run lengths mean against its slowest shear mode:
/// a line of advice where the equilibration is shorter than one relaxation
/// time (its fluctuations then lack more than e⁻² of their size),
/// recommending [`EQUILIBRATION_SHEAR_TIMES`], and where the duration is
/// short of [`DURATION_SHEAR_TIMES`] (t0 throughout).
fn shear_advice(bath: bool, equilibration: f64, duration: f64, shear: f64) -> Vec<String> {
    let mut advice = Vec::new();
    if !bath {
        return advice;
    }
    let eq = EQUILIBRATION_SHEAR_TIMES * shear;
    if equilibration < shear {
        advice.push(format!(
            "run.equilibration = {} t0 is shorter than the relaxation time of the box's slowest \
             shear mode ({} t0, L²/(4π²ν) with the Enskog viscosity): the long-wavelength \
             fluctuations, and T with them, are still growing when measurement starts; {} t0 \
             is enough",
            Num(equilibration),
            Num(round_down(shear, 3)),
            Num(round_down(eq, 3)),
        ));
    }
    let least = DURATION_SHEAR_TIMES * shear;
    if duration < least {
        advice.push(format!(
            "run.duration = {} t0 is shorter than {DURATION_SHEAR_TIMES} shear relaxation times \
             ({} t0): the temperature's error may reach no plateau",
            Num(duration),
            Num(round_down(least, 3)),
        ));
    }
    advice
}

// ---------------------------------------------------------------- [run]

/// What to run, times in t0.
struct Run {
    duration: f64,
    equilibration: f64,
    window: Option<f64>,
    seed: u64,
    engine: EngineKind,
    replicas: u32,
    /// Time between two snapshots (t0).
    snapshots: Option<f64>,
}

fn resolve_run(r: &RunSection, scales: &Timescales, units: Units, particles: usize) -> Result<Run> {
    let (duration, equilibration) = run_length(r.duration, r.equilibration, units.time)?;
    let window = match r.window {
        None => None,
        Some(w) => Some(run_window(w, duration, scales)?),
    };
    let snapshots = match &r.snapshots {
        None => None,
        Some(s) => Some(run_snapshots(s, duration, window, particles)?),
    };
    let engine = match r.engine.as_deref().unwrap_or("event") {
        "event" => EngineKind::Event,
        "gpu" => EngineKind::Gpu,
        other => {
            return Err(Error::input(
                "run.engine",
                format!("must be \"event\" or \"gpu\", got \"{other}\""),
            ));
        }
    };
    let replicas = r.replicas.unwrap_or(1);
    if replicas == 0 {
        return Err(Error::input(
            "run.replicas",
            format!("must be >= 1, got {replicas}"),
        ));
    }
    Ok(Run {
        duration,
        equilibration,
        window,
        seed: r.seed.unwrap_or(1),
        engine,
        replicas,
        snapshots,
    })
}

/// A sampling period `every` (t0) under `key`: within the run, and no
/// shorter than the run's intervals, at whose ends samples are taken (a
/// shorter period would be taken as one sample an interval, silently).
fn sampling_period(key: &str, every: f64, duration: f64, window: Option<f64>) -> Result<f64> {
    if every > duration {
        return Err(Error::input(
            key,
            format!(
                "must be in (0, run.duration = {duration}] t0 (a sample at each multiple of it), got {}",
                Num(every)
            ),
        ));
    }
    let shortest = schedule::interval_length(duration, window, 1.0);
    if every < shortest * (1.0 - 1e-12) {
        return Err(Error::input(
            key,
            format!(
                "must be at least {} t0, the length of the run's intervals (samples are taken at \
                 their ends), got {}",
                Num(shortest),
                Num(every)
            ),
        ));
    }
    Ok(every)
}

/// `run.snapshots.every` (t0): a sampling period of the run
/// ([`sampling_period`]), and the expected file within
/// [`MAX_SNAPSHOT_BYTES`].
fn run_snapshots(
    s: &SnapshotsSection,
    duration: f64,
    window: Option<f64>,
    particles: usize,
) -> Result<f64> {
    let key = "run.snapshots.every";
    let every = positive(key, s.every, "t0")?;
    sampling_period(key, every, duration, window)?;
    let frame = particles as f64 * SNAPSHOT_LINE_BYTES + 400.0;
    let frames = (duration / every)
        .floor()
        .min(schedule::interval_count(duration, window, 1.0) as f64);
    if frames * frame > MAX_SNAPSHOT_BYTES {
        let most = (MAX_SNAPSHOT_BYTES / frame).floor().max(1.0);
        return Err(Error::input(
            key,
            format!(
                "must be at least {:.4e} t0: {frames:.4e} snapshots of {particles} particles would \
                 take about {:.4e} bytes, more than the {MAX_SNAPSHOT_BYTES:e} a run may write",
                duration / most,
                frames * frame
            ),
        ));
    }
    Ok(every)
}

/// `run.duration` and `run.equilibration` (t0). Each, and their sum (the
/// end time), must keep the clock's f64 spacing in the engines' units
/// within [`CLOCK_RESOLUTION_T0`]: the run advances in intervals of at most
/// 1 t0, whose ends must be distinct and accurate (beyond about 9·10¹⁵ t0
/// they are not even distinct, and the run would never end). `t0` is the
/// time unit in the engines' units.
fn run_length(duration: Option<f64>, equilibration: Option<f64>, t0: f64) -> Result<(f64, f64)> {
    let bound = |key: &str, x: f64, what: &str| {
        // x ≤ MAX_END_T0 implies the spacing bound (ε·t bounds the spacing at
        // t whatever the scale of t0); the spacing is also checked as such.
        if x <= MAX_END_T0 && ulp(x * t0) <= CLOCK_RESOLUTION_T0 * t0 {
            Ok(())
        } else {
            Err(Error::input(
                key,
                format!(
                    "{what} at most {MAX_END_T0:.4e} t0 (beyond, the f64 spacing of the clock \
                     exceeds {CLOCK_RESOLUTION_T0:e} t0), got {} t0",
                    Num(x)
                ),
            ))
        }
    };
    let duration = positive("run.duration", duration, "t0")?;
    bound("run.duration", duration, "must be")?;
    let equilibration = non_negative("run.equilibration", equilibration, 0.0, "t0")?;
    bound("run.equilibration", equilibration, "must be")?;
    bound(
        "run.duration",
        equilibration + duration,
        "must keep run.equilibration + run.duration",
    )?;
    Ok((duration, equilibration))
}

/// `run.window` (t0): within the run, at most [`MAX_WINDOWS`] of them, and
/// not shorter than [`MIN_WINDOW_COLLISION_TIMES`] mean collision times.
fn run_window(w: f64, duration: f64, scales: &Timescales) -> Result<f64> {
    let allowed = format!("in (0, run.duration = {duration}] t0");
    finite("run.window", w, &allowed)?;
    if !(w > 0.0 && w <= duration) {
        return Err(Error::input(
            "run.window",
            format!("must be {allowed}, got {}", Num(w)),
        ));
    }
    let by_count = duration / MAX_WINDOWS;
    let by_collisions = MIN_WINDOW_COLLISION_TIMES * scales.collision;
    let min = by_count.max(by_collisions);
    if w < min {
        let why = format!(
            "at most {MAX_WINDOWS:e} windows in run.duration = {duration} t0, and at least \
             {MIN_WINDOW_COLLISION_TIMES:e} of the mean collision time 1/ν = {:.4e} t0 (Enskog, at \
             T = {} e0)",
            scales.collision,
            short(scales.temperature)
        );
        let msg = if min <= duration {
            format!(
                "must be in [{min:.4e}, {duration}] t0 ({why}), got {}",
                Num(w)
            )
        } else {
            format!(
                "must be at least {min:.4e} t0 ({why}), more than the run: lengthen run.duration \
                 or remove run.window, got {}",
                Num(w)
            )
        };
        return Err(Error::input("run.window", msg));
    }
    Ok(w)
}

impl Run {
    fn section(&self) -> RunSection {
        RunSection {
            duration: Some(self.duration),
            equilibration: Some(self.equilibration),
            window: self.window,
            seed: Some(self.seed),
            engine: Some(self.engine.name().to_string()),
            replicas: Some(self.replicas),
            snapshots: self
                .snapshots
                .map(|every| SnapshotsSection { every: Some(every) }),
        }
    }
}

/// The run's expected number of bath kicks per replica within
/// [`MAX_EXPECTED_KICKS`], else an error naming `bath.tau` and the shortest
/// τ allowed. Only where kicks come at the bath's Poisson times (the event
/// engine, and the GPU's Poisson mode); the GPU's white mode kicks once per
/// step whatever τ.
fn check_kick_count(bath: Option<&BathE0>, grains: &Grains, run: &Run, gpu: &Gpu) -> Result<()> {
    let Some(b) = bath else {
        return Ok(());
    };
    if run.engine == EngineKind::Gpu && gpu.bath_mode == BathMode::White {
        return Ok(());
    }
    let grain_time = grains.count as f64 * (run.equilibration + run.duration);
    let kicks = grain_time / b.tau;
    if kicks <= MAX_EXPECTED_KICKS {
        return Ok(());
    }
    Err(Error::input(
        "bath.tau",
        format!(
            "must be at least {:.4e} t0: the run expects grains × (run.equilibration + \
             run.duration)/bath.tau = {} × {} t0 / {} t0 = {kicks:.4e} kicks per replica, more \
             than the {MAX_EXPECTED_KICKS:e} a run may draw",
            grain_time / MAX_EXPECTED_KICKS,
            grains.count,
            Num(run.equilibration + run.duration),
            Num(b.tau)
        ),
    ))
}

// ---------------------------------------------------------------- [gpu]

/// GPU settings, dt in t0 (checked fully by the GPU engine, which knows its
/// limits).
struct Gpu {
    /// Absent: the engine's default for the scene ([`crate::engine::gpu::default_dt`]).
    dt: Option<f64>,
    bath_mode: BathMode,
    steps_per_submit: u32,
}

fn resolve_gpu(g: &GpuSection) -> Result<Gpu> {
    let dt = match g.dt {
        None => None,
        Some(dt) => Some(positive("gpu.dt", Some(dt), "t0")?),
    };
    let bath_mode = match g.bath_mode.as_deref().unwrap_or("poisson") {
        "white" => BathMode::White,
        "poisson" => BathMode::Poisson,
        other => {
            return Err(Error::input(
                "gpu.bath_mode",
                format!("must be \"white\" or \"poisson\", got \"{other}\""),
            ));
        }
    };
    let steps_per_submit = match g.steps_per_submit {
        None => 256,
        Some(s) if s >= 1 => s,
        Some(s) => {
            return Err(Error::input(
                "gpu.steps_per_submit",
                format!("must be >= 1, got {s}"),
            ));
        }
    };
    Ok(Gpu {
        dt,
        bath_mode,
        steps_per_submit,
    })
}

impl Gpu {
    fn section(&self) -> GpuSection {
        GpuSection {
            dt: self.dt,
            bath_mode: Some(
                match self.bath_mode {
                    BathMode::White => "white",
                    BathMode::Poisson => "poisson",
                }
                .into(),
            ),
            steps_per_submit: Some(self.steps_per_submit),
        }
    }
}

// ---------------------------------------------------------------- [observe]

/// What the run samples, times in t0: the field-map grid, and the structure
/// factors' (every, kmax).
struct ObserveE0 {
    grid: Option<[usize; 2]>,
    structure: Option<(f64, f64)>,
    velocity_shape: bool,
    local_shape: Option<Vec<f64>>,
}

/// Most cell sizes `observe.local_shape` may list.
pub const MAX_LOCAL_SHAPE_CELLS: usize = 16;

/// `observe.local_shape = [ℓ, …]`: cell sides in (0, the box's shorter
/// side] d, at most [`MAX_LOCAL_SHAPE_CELLS`] of them.
fn observe_local_shape(sides: &[f64], bx: &BoxDims) -> Result<Vec<f64>> {
    let key = "observe.local_shape";
    let short = bx.lx.min(bx.ly);
    if sides.is_empty() || sides.len() > MAX_LOCAL_SHAPE_CELLS {
        return Err(Error::input(
            key,
            format!(
                "must list 1 to {MAX_LOCAL_SHAPE_CELLS} cell sides (d), got {}",
                sides.len()
            ),
        ));
    }
    for &l in sides {
        finite(key, l, &format!("in (0, {}] d", Num(short)))?;
        if !(l > 0.0 && l <= short) {
            return Err(Error::input(
                key,
                format!(
                    "cell sides must be in (0, {}] d (the box's shorter side), got {}",
                    Num(short),
                    Num(l)
                ),
            ));
        }
    }
    Ok(sides.to_vec())
}

fn resolve_observe(o: Option<&ObserveSection>, bx: &BoxDims, run: &Run) -> Result<ObserveE0> {
    let Some(o) = o else {
        return Ok(ObserveE0 {
            grid: None,
            structure: None,
            velocity_shape: true,
            local_shape: None,
        });
    };
    let grid = o.grid.as_ref().map(|g| observe_grid(g)).transpose()?;
    let structure = o
        .structure
        .as_ref()
        .map(|s| observe_structure(s, bx, run))
        .transpose()?;
    let local_shape = o
        .local_shape
        .as_ref()
        .map(|l| observe_local_shape(l, bx))
        .transpose()?;
    Ok(ObserveE0 {
        grid,
        structure,
        velocity_shape: o.velocity_shape.unwrap_or(true),
        local_shape,
    })
}

/// `observe.grid = [nx, ny]`.
fn observe_grid(g: &[i64]) -> Result<[usize; 2]> {
    let key = "observe.grid";
    let side = 1..=MAX_GRID_SIDE as i64;
    if g.len() != 2 || !g.iter().all(|n| side.contains(n)) {
        let shown: Vec<String> = g.iter().map(|n| n.to_string()).collect();
        return Err(Error::input(
            key,
            format!(
                "must be [nx, ny], two integers in [1, {MAX_GRID_SIDE}], got [{}]",
                shown.join(", ")
            ),
        ));
    }
    let (nx, ny) = (g[0] as usize, g[1] as usize);
    if nx * ny > MAX_GRID_CELLS {
        return Err(Error::input(
            key,
            format!(
                "must have at most {MAX_GRID_CELLS} cells nx × ny, got {nx} × {ny} = {}",
                nx * ny
            ),
        ));
    }
    Ok([nx, ny])
}

/// `observe.structure = { every, kmax }` (t0, d⁻¹): `kmax` must reach the
/// box's smallest |k| and keep the modes within [`MAX_STRUCTURE_MODES`].
fn observe_structure(s: &StructureSection, bx: &BoxDims, run: &Run) -> Result<(f64, f64)> {
    let key = "observe.structure.every";
    let every = positive(key, s.every, "t0")?;
    sampling_period(key, every, run.duration, run.window)?;
    let key = "observe.structure.kmax";
    let kmax = positive(key, s.kmax, "d⁻¹")?;
    let kmin = std::f64::consts::TAU / bx.lx.max(bx.ly);
    if kmax < kmin * (1.0 - 1e-12) {
        return Err(Error::input(
            key,
            format!(
                "must be at least the box's smallest wavenumber 2π/max(Lx, Ly) = {} d⁻¹, got {}",
                short(kmin),
                Num(kmax)
            ),
        ));
    }
    // The count from the area of the half disc first: a huge kmax is refused
    // before its modes are listed.
    let estimate = kmax * kmax * bx.lx * bx.ly / (8.0 * std::f64::consts::PI);
    let modes = if estimate > 4.0 * MAX_STRUCTURE_MODES as f64 {
        usize::MAX
    } else {
        crate::physics::lattice::modes(bx.lx, bx.ly, kmax).len()
    };
    if modes > MAX_STRUCTURE_MODES {
        let most =
            (8.0 * std::f64::consts::PI * MAX_STRUCTURE_MODES as f64 / (bx.lx * bx.ly)).sqrt();
        return Err(Error::input(
            key,
            format!(
                "must keep the sampled wavevectors within {MAX_STRUCTURE_MODES} (one of each ±k \
                 pair; about kmax² Lx Ly/(8π)), i.e. kmax ≲ {} d⁻¹ in this {} × {} d box, got {}",
                short(most),
                bx.lx,
                bx.ly,
                Num(kmax)
            ),
        ));
    }
    Ok((every, kmax))
}

impl ObserveE0 {
    fn section(&self) -> Option<ObserveSection> {
        Some(ObserveSection {
            grid: self.grid.map(|[nx, ny]| vec![nx as i64, ny as i64]),
            structure: self.structure.map(|(every, kmax)| StructureSection {
                every: Some(every),
                kmax: Some(kmax),
            }),
            velocity_shape: Some(self.velocity_shape),
            local_shape: self.local_shape.clone(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene(name: &str, sets: &[&str]) -> Result<Scene> {
        let o: Vec<Override> = sets.iter().map(|s| s.parse().unwrap()).collect();
        preset(name, &o)
    }

    fn refused(name: &str, sets: &[&str], key: &str) -> String {
        let e = scene(name, sets).expect_err(&format!("{sets:?} accepted"));
        let Error::Input(e) = e else {
            panic!("{sets:?}: not an input error: {e}")
        };
        assert_eq!(e.key, key, "{sets:?}: {e}");
        e.message
    }

    /// Rerunning `scene.toml` repeats the scene: the resolved file resolves
    /// to the same scene.
    #[test]
    fn resolved_file_resolves_to_the_same_scene() {
        for name in PRESET_NAMES {
            for sets in [
                &[][..],
                &["run.engine=gpu", "run.replicas=3", "gpu.bath_mode=white"][..],
                &["box.lx=70", "grains.count=900", "run.window=2"][..],
                &[
                    "run.snapshots.every=5",
                    "observe.grid=[10,12]",
                    "observe.structure.every=2",
                    "observe.structure.kmax=1",
                ][..],
            ] {
                let Ok(s) = scene(name, sets) else { continue };
                let again = parse(&s.to_toml(), "resolved", &[]).unwrap();
                assert_eq!(
                    Scene {
                        grains_key: s.grains_key,
                        given: s.given.clone(),
                        ..again.clone()
                    },
                    s,
                    "{name} {sets:?}"
                );
                assert_eq!(again.to_toml(), s.to_toml());
            }
        }
    }

    #[test]
    fn the_end_time_bound_keeps_the_clock_spacing() {
        assert!((4.5e9..4.51e9).contains(&MAX_END_T0));
        for t0 in [1e-100, 1e-7, 0.3, 1.0, 7.9, 1e5, 1e100] {
            let end = MAX_END_T0 * t0;
            assert!(ulp(end) <= CLOCK_RESOLUTION_T0 * t0, "t0 = {t0}");
        }
        assert!(ulp(f64::INFINITY).is_nan());
        refused("paper-l60", &["run.duration=1e300"], "run.duration");
        refused("paper-l60", &["run.duration=4.6e9"], "run.duration");
        refused(
            "paper-l60",
            &["run.equilibration=1e10"],
            "run.equilibration",
        );
        refused(
            "paper-l60",
            &["run.equilibration=3e9", "run.duration=3e9"],
            "run.duration",
        );
        // Without a bath t0 comes from the temperature: the bound is in t0.
        refused(
            "elastic-disks",
            &["initial.temperature=1e6", "run.duration=5e9"],
            "run.duration",
        );
        scene(
            "elastic-disks",
            &["run.equilibration=1e9", "run.duration=3e9"],
        )
        .unwrap();
    }

    #[test]
    fn runs_expecting_too_many_kicks_are_refused() {
        // paper-l60: 1281 grains × 10120 t0 / τ; τ = 10⁻⁹ t0 asks for
        // 1.3·10¹⁶ kicks.
        let m = refused("paper-l60", &["bath.tau=1e-9"], "bath.tau");
        assert!(m.contains("1.2964e16 kicks") && m.contains("1e15"), "{m}");
        assert!(m.contains("at least 1.2964e-8 t0"), "{m}");
        scene("paper-l60", &["bath.tau=1.3e-8"]).unwrap();
        // The GPU's Poisson bath is bounded alike; its white mode kicks once
        // per step whatever τ.
        let gpu = ["run.engine=gpu", "bath.tau=1e-9"];
        refused("paper-l60", &gpu, "bath.tau");
        scene("paper-l60", &[gpu[0], gpu[1], "gpu.bath_mode=white"]).unwrap();
    }

    #[test]
    fn windows_are_bounded_by_count_and_collision_time() {
        // paper-l60: 1/ν0 = 0.330 t0 at T0 = 1.84 e0, 10020 t0 of run.
        let m = refused("paper-l60", &["run.window=1e-9"], "run.window");
        assert!(m.contains("[1.0020e-3, 10020] t0"), "{m}");
        scene("paper-l60", &["run.window=1.01e-3"]).unwrap();
        // A short run: the collision time is the bound.
        let sets = ["run.duration=1", "run.window=1e-4"];
        let m = refused("paper-l60", &sets, "run.window");
        assert!(m.contains("[3.3034e-4, 1] t0"), "{m}");
        let m = refused(
            "paper-l60",
            &["run.duration=1e-4", "run.window=1e-4"],
            "run.window",
        );
        assert!(m.contains("more than the run"), "{m}");
    }

    #[test]
    fn grain_counts_beyond_32_bit_indices_are_refused() {
        let m = refused("elastic-disks", &["box.size=1e7"], "box.size");
        assert!(m.contains("must be at most 108327 d"), "{m}");
        refused("elastic-disks", &["box.lx=1e7", "box.ly=1e6"], "box.lx");
        refused(
            "elastic-disks",
            &["box.size=1e6", "grains.count=4294967295"],
            "grains.count",
        );
        let s = scene(
            "elastic-disks",
            &["box.size=1e6", "grains.count=4294967294"],
        )
        .unwrap();
        assert_eq!((s.grains, s.grains_key), (4_294_967_294, "grains.count"));
        assert_eq!(scene("elastic-disks", &[]).unwrap().grains_key, "box.size");
        refused("elastic-disks", &["box.size=1e200"], "box.size");
    }

    #[test]
    fn non_finite_numbers_are_refused_naming_the_key() {
        let keys = [
            ("paper-l60", "box.size"),
            ("paper-l60", "box.lx"),
            ("paper-l60", "box.ly"),
            ("paper-l60", "grains.density"),
            ("paper-l60", "collisions.restitution"),
            ("paper-l60", "collisions.collapse_speed"),
            ("paper-l60", "bath.gamma"),
            ("paper-l60", "bath.tau"),
            ("paper-l60", "intruders.diameter"),
            ("paper-l60", "intruders.separation"),
            ("paper-l60", "initial.temperature"),
            ("paper-l60", "run.duration"),
            ("paper-l60", "run.equilibration"),
            ("paper-l60", "run.window"),
            ("paper-l60", "gpu.dt"),
        ];
        for (name, key) in keys {
            for v in ["nan", "inf", "-inf"] {
                let m = refused(name, &[&format!("{key}={v}")], key);
                assert!(m.contains("finite"), "{key}={v}: {m}");
            }
        }
        for (field, key) in [("x", "x"), ("y", "y"), ("diameter", "diameter")] {
            for v in ["nan", "inf", "-inf"] {
                let mut e = [("x", "10.0"), ("y", "10.0"), ("diameter", "2.0")];
                e.iter_mut().find(|(f, _)| *f == field).unwrap().1 = v;
                let list = format!(
                    "intruders.list=[{{ x = {}, y = {}, diameter = {} }}]",
                    e[0].1, e[1].1, e[2].1
                );
                refused("driven-bulk", &[&list], &format!("intruders.list[0].{key}"));
            }
        }
    }
}
