//! The TOML schema of a scene file, version 1. Every field is optional here
//! so that presets and `--set` overrides can be layered; [`super::resolve`]
//! fills defaults and checks values. Unknown keys are errors.

use serde::{Deserialize, Serialize};

/// The scene file's schema version this program reads and writes.
pub const SCENE_VERSION: u32 = 1;

/// A scene file as written by a user (all sections optional but `version`).
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Schema version; must be 1.
    pub version: Option<u32>,
    /// Periodic box (d).
    #[serde(rename = "box")]
    pub box_: Option<BoxSection>,
    /// The grains.
    pub grains: Option<GrainsSection>,
    /// The contact rule.
    pub collisions: Option<CollisionsSection>,
    /// The thermal bath; absent means an undriven (cooling or elastic) gas.
    pub bath: Option<BathSection>,
    /// Immobile intruders; absent means none.
    pub intruders: Option<IntrudersSection>,
    /// The initial state.
    pub initial: Option<InitialSection>,
    /// Run length, windows, seed and engine.
    pub run: Option<RunSection>,
    /// Settings of the GPU engine.
    pub gpu: Option<GpuSection>,
    /// What the run samples besides its tallies: field maps and structure
    /// factors; absent means nothing more is sampled.
    pub observe: Option<ObserveSection>,
}

/// `[box]`: a periodic Lx × Ly box in units of d. `size` sets both sides.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BoxSection {
    /// Width Lx (d).
    pub lx: Option<f64>,
    /// Height Ly (d).
    pub ly: Option<f64>,
    /// Side of a square box (d); exclusive with `lx`/`ly`.
    pub size: Option<f64>,
}

/// `[grains]`: number density (d⁻², over the area not covered by
/// intruders) or an explicit count.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GrainsSection {
    /// Number density n (d⁻²).
    pub density: Option<f64>,
    /// Number of grains; overrides `density`.
    pub count: Option<u64>,
}

/// `[collisions]`: constant normal restitution and the collapse guard.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CollisionsSection {
    /// Normal restitution α in (0, 1].
    pub restitution: Option<f64>,
    /// Relative normal speed below which a contact is elastic, in units of
    /// √(e0/m) (the TC-model-like guard against inelastic collapse).
    pub collapse_speed: Option<f64>,
}

/// `[bath]`: Poisson kicks with mean waiting time `tau` and intensity `gamma`.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BathSection {
    /// Γ = P²/(m τ_bath): energy injected per grain per unit time.
    pub gamma: Option<f64>,
    /// Mean time between a grain's kicks (t0).
    pub tau: Option<f64>,
    /// Remove the centre-of-mass drift the kicks cause (default false).
    pub remove_drift: Option<bool>,
}

/// `[intruders]`: either the symmetric pair shorthand (`diameter`,
/// `separation`) or an explicit `list`.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct IntrudersSection {
    /// Diameter D of the pair (d).
    pub diameter: Option<f64>,
    /// Centre-to-centre distance R of the pair along x (d).
    pub separation: Option<f64>,
    /// Explicit intruders, any number.
    pub list: Option<Vec<IntruderEntry>>,
    /// Normal restitution of grain–intruder contacts, in (0, 1]; absent:
    /// `collisions.restitution`, the grains' own.
    pub restitution: Option<f64>,
}

/// One explicit intruder.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct IntruderEntry {
    /// Centre x (d).
    pub x: f64,
    /// Centre y (d).
    pub y: f64,
    /// Diameter (d).
    pub diameter: f64,
}

/// `[initial]`: the initial state.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct InitialSection {
    /// Initial temperature (e0); defaults to the mean-field T0 with a bath,
    /// to 1 without (it then sets the energy unit).
    pub temperature: Option<f64>,
}

/// `[run]`: what to run and for how long.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RunSection {
    /// Measured duration (t0). Required.
    pub duration: Option<f64>,
    /// Unmeasured equilibration before it (t0). Default 0.
    pub equilibration: Option<f64>,
    /// Force window τ (t0); absent means no force windows.
    pub window: Option<f64>,
    /// Random seed. Default 1.
    pub seed: Option<u64>,
    /// `"event"` or `"gpu"`. Default `"event"`.
    pub engine: Option<String>,
    /// Independent copies run together, each with its own stream of the
    /// seed. Default 1.
    pub replicas: Option<u32>,
    /// Configurations written to `snapshots.extxyz`; absent means none.
    pub snapshots: Option<SnapshotsSection>,
}

/// `run.snapshots = { every = T }`: a configuration (extended XYZ) at the
/// first interval end at or after each multiple of `every` of measured time.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SnapshotsSection {
    /// Time between two snapshots (t0).
    pub every: Option<f64>,
}

/// `[observe]`: observables sampled at interval ends of the measurement.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ObserveSection {
    /// `[nx, ny]`: coarse-grained maps of density, temperature and flow on
    /// nx × ny cells, sampled at every interval end.
    pub grid: Option<Vec<i64>>,
    /// Structure factors of the grains' hydrodynamic fields.
    pub structure: Option<StructureSection>,
    /// The velocity distribution's excess kurtosis and Sonine a₂ from the
    /// velocities at every interval end (default true; false saves a read
    /// of the velocities per interval, about a tenth of a GPU run on a
    /// software adapter).
    pub velocity_shape: Option<bool>,
    /// Cell sides (d) of the local frames in which the velocity shape is
    /// also measured at every interval end (`observe::local_shape`).
    pub local_shape: Option<Vec<f64>>,
    /// Angular bins of each intruder's wall stress profile: the normal
    /// momentum grains deliver to the intruder, by contact angle (event
    /// engine only; `observe::wall`).
    pub wall_profile: Option<i64>,
    /// Height bins of the normal stress P_xx through the midline x = L/2
    /// and the edge x = 0, kinetic and collisional (event engine only;
    /// `observe::plane`).
    pub plane_stress: Option<i64>,
}

/// `observe.structure = { every = T, kmax = K }`.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct StructureSection {
    /// Time between two samples (t0).
    pub every: Option<f64>,
    /// Largest |k| sampled (d⁻¹).
    pub kmax: Option<f64>,
}

/// `[gpu]`: the time-stepped engine.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GpuSection {
    /// Time step (t0). Default: half the largest stable step of the
    /// scene's temperature, to three digits (`scene::timestep`).
    pub dt: Option<f64>,
    /// `"white"` or `"poisson"` bath kicks. Default `"poisson"`.
    pub bath_mode: Option<String>,
    /// Steps recorded into one GPU command buffer (at most; an interval
    /// end closes one early). Default 256. Read also under its name in
    /// 0.1, `steps_per_submit`, which the resolved scenes of 0.1 carry.
    #[serde(alias = "steps_per_submit")]
    pub steps_per_command_buffer: Option<u32>,
}
