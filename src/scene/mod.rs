//! Scenes: the TOML input (versioned schema, presets, `--set` overrides),
//! its validation into a [`Scene`] with every default filled, and units.
//! Errors name the key and the allowed range.

mod file;
mod overrides;
mod presets;
mod resolve;
pub mod schedule;
pub mod timestep;
mod units;

pub use file::*;
pub use overrides::{Override, apply as apply_overrides};
pub use presets::{PRESET_NAMES, preset_text};
pub use resolve::{
    CLOCK_RESOLUTION_T0, DURATION_SHEAR_TIMES, EQUILIBRATION_SHEAR_TIMES, MAX_END_T0, MAX_GRAINS,
    MAX_GRID_CELLS, MAX_GRID_SIDE, MAX_SNAPSHOT_BYTES, MAX_STRUCTURE_MODES, MAX_WINDOWS,
    MIN_WINDOW_COLLISION_TIMES, SNAPSHOT_LINE_BYTES, resolve,
};
pub use units::Units;

use crate::error::{Error, Result};
use serde::Serialize;
use std::path::Path;

/// Highest number density (d⁻²) a scene may ask for: the initial triangular
/// lattice reaches it with room to spare (close packing is 2/√3 ≈ 1.1547).
pub const MAX_DENSITY: f64 = 0.9;

/// A validated scene in the engines' internal units (d = m = 1; see [`Units`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scene {
    /// Box width and height (d).
    pub lx: f64,
    /// Box height (d).
    pub ly: f64,
    /// Number of grains.
    pub grains: usize,
    /// Number density over the free area (d⁻²), from the count.
    pub density: f64,
    /// Normal restitution α.
    pub restitution: f64,
    /// Normal restitution of grain–intruder contacts (`intruders.restitution`,
    /// default α).
    pub intruder_restitution: f64,
    /// Relative normal speed below which contacts are elastic (internal units).
    pub collapse_speed: f64,
    /// The bath, if any.
    pub bath: Option<Bath>,
    /// The intruders (possibly none).
    pub intruders: Vec<Intruder>,
    /// Initial temperature (internal energy units).
    pub initial_temperature: f64,
    /// Measured duration (internal time).
    pub duration: f64,
    /// Unmeasured equilibration (internal time).
    pub equilibration: f64,
    /// Force/measurement window (internal time), if any.
    pub window: Option<f64>,
    /// Random seed.
    pub seed: u64,
    /// Which engine runs the scene.
    pub engine: EngineKind,
    /// Independent replicas run together (`run.replicas`, default 1): on
    /// the GPU in the same dispatches, on the event engine on worker
    /// threads; their seeds derive from `seed` (replica r: initial state
    /// stream r, its own kick streams).
    pub replicas: u32,
    /// GPU engine settings.
    pub gpu: GpuSettings,
    /// Time between two snapshots (internal time), if the run writes them
    /// (`run.snapshots.every`).
    pub snapshots: Option<f64>,
    /// Field maps and structure factors the run samples (`[observe]`).
    pub observe: Observe,
    /// Reported units in internal units.
    pub units: Units,
    /// Relaxation time of the box's slowest shear mode at the reference
    /// temperature (internal time): L²/(4π²ν_s), L the longest side, ν_s
    /// the Enskog kinematic viscosity at the mean-field T0 (or the initial
    /// temperature without a bath).
    pub shear_relaxation: f64,
    /// Advice on the run lengths against [`Scene::shear_relaxation`]
    /// (equilibration or duration short of what a driven box needs); the
    /// command line prints it, the scene is run as given.
    #[serde(skip)]
    pub advice: Vec<String>,
    /// The key that set the grain count: `grains.count`, or with
    /// `grains.density` the box's (`box.size` or `box.lx`). Errors about
    /// the count (a scene too large for memory, say) name it.
    #[serde(skip)]
    pub grains_key: &'static str,
    /// The scene as a file with every default written out.
    #[serde(skip)]
    pub resolved_file: SceneFile,
    /// The scene as it was given (the file with its overrides, before
    /// defaults were filled): what [`Scene::with`] applies more overrides
    /// to, so that the defaults derived from a changed key follow it.
    #[serde(skip)]
    pub given: toml::Table,
}

/// Poisson bath (internal units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Bath {
    /// Γ: energy injected per grain per unit time.
    pub gamma: f64,
    /// Mean waiting time between a grain's kicks.
    pub tau: f64,
    /// Whether the centre-of-mass drift is removed.
    pub remove_drift: bool,
}

impl Bath {
    /// Variance P² = m Γ τ of each momentum component of a kick.
    pub fn kick_variance(&self) -> f64 {
        self.gamma * self.tau
    }
}

/// An immobile intruder (d).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Intruder {
    /// Centre x.
    pub x: f64,
    /// Centre y.
    pub y: f64,
    /// Diameter D.
    pub diameter: f64,
}

/// The engine a scene runs on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum EngineKind {
    /// Exact event-driven engine (CPU).
    Event,
    /// Time-stepped engine (GPU).
    Gpu,
}

impl EngineKind {
    /// The name used in scene files and outputs.
    pub fn name(self) -> &'static str {
        match self {
            EngineKind::Event => "event",
            EngineKind::Gpu => "gpu",
        }
    }
}

/// How the GPU engine applies the bath.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum BathMode {
    /// A Gaussian kick of variance m Γ dt per component every step.
    White,
    /// A Poisson(dt/τ) number of kicks of variance m Γ τ each per step.
    Poisson,
}

impl BathMode {
    /// The name used in scene files and outputs.
    pub fn name(self) -> &'static str {
        match self {
            BathMode::White => "white",
            BathMode::Poisson => "poisson",
        }
    }
}

/// What a run samples at interval ends besides its tallies (`[observe]`).
/// The velocity shape by default; the rest only where asked: a run
/// without those keys reads no positions.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Observe {
    /// Cells `[nx, ny]` of the field maps, if maps are made.
    pub grid: Option<[usize; 2]>,
    /// The structure-factor sampling, if any.
    pub structure: Option<StructureSampling>,
    /// Whether the velocity distribution's shape (kurtosis, a₂) is measured
    /// at every interval end (`observe.velocity_shape`).
    pub velocity_shape: bool,
    /// Cell sides (d) of the local frames of `observe.local_shape`, if
    /// asked for.
    pub local_shape: Option<Vec<f64>>,
    /// Angular bins of each intruder's wall stress profile
    /// (`observe.wall_profile`), if asked for. Tallied from the contacts
    /// themselves, not sampled: it reads no configuration.
    pub wall_profile: Option<usize>,
    /// Height bins of the plane stress (`observe.plane_stress`), if asked
    /// for. Tallied from crossings and contacts, not sampled.
    pub plane_stress: Option<usize>,
}

impl Observe {
    /// Whether anything is sampled.
    pub fn any(&self) -> bool {
        self.grid.is_some() || self.structure.is_some() || self.local_shape.is_some()
    }
}

/// `observe.structure` (internal units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StructureSampling {
    /// Time between two samples.
    pub every: f64,
    /// Largest |k| sampled (d⁻¹).
    pub kmax: f64,
}

/// GPU engine settings (internal units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GpuSettings {
    /// Time step.
    pub dt: f64,
    /// Bath mode.
    pub bath_mode: BathMode,
    /// Steps recorded into one GPU command buffer.
    pub steps_per_command_buffer: u32,
}

impl Scene {
    /// Box area Lx Ly (d²).
    pub fn area(&self) -> f64 {
        self.lx * self.ly
    }

    /// Area not covered by intruders (d²): the grains' volume.
    pub fn free_area(&self) -> f64 {
        free_area(self.lx, self.ly, &self.intruders)
    }

    /// The box key the scene was given by (`box.size` if square), which an
    /// error about the box's size names.
    pub fn box_key(&self) -> &'static str {
        match self.grains_key {
            "box.size" | "box.lx" => self.grains_key,
            _ if self.lx == self.ly => "box.size",
            _ => "box.lx",
        }
    }

    /// Simulated time of a whole run per replica, equilibration included
    /// (t0).
    pub fn planned_t0(&self) -> f64 {
        (self.equilibration + self.duration) / self.units.time
    }

    /// The scene as given with more `overrides`, resolved again: defaults
    /// that depend on a changed key (the GPU time step and the initial
    /// temperature on the density, say) are derived afresh.
    pub fn with(&self, overrides: &[Override]) -> Result<Scene> {
        let mut table = self.given.clone();
        apply_overrides(&mut table, overrides)?;
        let mut scene = resolve(&from_table(table.clone())?)?;
        scene.given = table;
        Ok(scene)
    }

    /// The resolved scene as TOML text, every default written out.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(&self.resolved_file).expect("a resolved scene always serialises")
    }
}

/// "must be at most …" for a box (given by `key`) of at most `area` d².
pub fn box_bound(key: &str, area: f64) -> String {
    if key == "box.size" {
        format!("box.size must be at most {:.0} d", area.sqrt().floor())
    } else {
        format!("box.lx × box.ly must be at most {area:.4e} d²")
    }
}

/// Area of an Lx × Ly box outside the intruders (d²).
pub fn free_area(lx: f64, ly: f64, intruders: &[Intruder]) -> f64 {
    lx * ly
        - intruders
            .iter()
            .map(|i| std::f64::consts::PI * i.diameter * i.diameter / 4.0)
            .sum::<f64>()
}

/// Parses scene text (`origin` names it in errors), applies overrides and
/// validates.
pub fn parse(text: &str, origin: &str, overrides: &[Override]) -> Result<Scene> {
    let mut table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
        let msg = e.message().replace('\n', " ");
        let at = e
            .span()
            .map(|s| {
                let line = text[..s.start].matches('\n').count() + 1;
                format!(" (line {line})")
            })
            .unwrap_or_default();
        Error::input(origin, format!("not valid TOML{at}: {msg}"))
    })?;
    apply_overrides(&mut table, overrides)?;
    let file = from_table(table.clone())?;
    let mut scene = resolve(&file)?;
    scene.given = table;
    Ok(scene)
}

/// Deserialises a table into the schema; an error names the dotted key.
fn from_table(table: toml::Table) -> Result<SceneFile> {
    let text = toml::to_string(&table).expect("a parsed table serialises");
    let de = toml::Deserializer::parse(&text)
        .map_err(|e| Error::input("scene", e.message().replace('\n', " ")))?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        let msg = inner.message().replace('\n', " ");
        let key = if path == "." || path.is_empty() {
            "scene".to_string()
        } else {
            path
        };
        Error::input(key, msg)
    })
}

/// Loads a scene file.
pub fn load(path: &Path, overrides: &[Override]) -> Result<Scene> {
    // An unreadable scene file is bad input (exit status 2), like a bad key.
    let text = std::fs::read_to_string(path).map_err(|e| {
        Error::input(
            path.display().to_string(),
            format!("cannot read the scene file: {e}"),
        )
    })?;
    parse(&text, &path.display().to_string(), overrides)
}

/// A built-in scene.
pub fn preset(name: &str, overrides: &[Override]) -> Result<Scene> {
    let text = preset_text(name).ok_or_else(|| {
        Error::input(
            "--preset",
            format!(
                "unknown preset `{name}`; known: {}",
                PRESET_NAMES.join(", ")
            ),
        )
    })?;
    parse(&text, name, overrides)
}
