//! The observables sampled from configurations at interval ends of the
//! measurement (`run.snapshots`, `observe.grid`, `observe.structure`), and
//! when each is due. A run whose scene asks for none has no [`Samplers`]
//! work at all: nothing is read from the engine.
//!
//! Schedule. Samples are taken only at the ends of the run's intervals (at
//! most 1 t0 apart, fixed by the scene), where the engine is stopped
//! anyway, and reading a configuration does not disturb the trajectory. A
//! sampler with a period T is due at the end of an interval (a, b] of
//! measured time when the interval holds a multiple of T: at the first
//! interval end at or after each multiple. A period shorter than the
//! intervals samples at every interval end. The field maps sample at every
//! interval end. The schedule depends only on the scene, so a resumed run
//! samples exactly where the uninterrupted one does.

use serde::{Deserialize, Serialize};

use super::fields::{FieldMaps, FieldSums};
use super::local_shape::{LocalShape, LocalShapeState};
use super::structure::{StructureSampler, StructureState};
use crate::error::{Error, Result};
use crate::physics::Vec2;
use crate::scene::Scene;

/// Which samplers are due at an interval end.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Due {
    /// A snapshot frame.
    pub snapshot: bool,
    /// The field maps.
    pub fields: bool,
    /// The structure factors.
    pub structure: bool,
    /// The velocity shape in local frames.
    pub local_shape: bool,
}

impl Due {
    /// Whether anything is due (a configuration must be read).
    pub fn any(&self) -> bool {
        self.snapshot || self.fields || self.structure || self.local_shape
    }
}

/// Everything the samplers accumulated, as data: what a checkpoint saves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct SamplersState {
    /// The field maps' sums.
    pub fields: Option<FieldSums>,
    /// The structure factors' series.
    pub structure: Option<StructureState>,
    /// The local velocity shape's series.
    #[serde(default)]
    pub local_shape: Option<LocalShapeState>,
    /// Snapshot frames written to `snapshots.extxyz`.
    pub snapshot_frames: u64,
    /// Bytes of `snapshots.extxyz` holding them (a resumed run cuts the
    /// file back to this length: frames written after the checkpoint are
    /// written again).
    pub snapshot_bytes: u64,
}

/// The configuration samplers of a run.
#[derive(Debug, Clone)]
pub struct Samplers {
    snapshot_every: Option<f64>,
    structure_every: Option<f64>,
    /// The field maps, if the scene asks for them.
    pub fields: Option<FieldMaps>,
    /// The structure factors, if the scene asks for them.
    pub structure: Option<StructureSampler>,
    /// The velocity shape in local frames, if the scene asks for it.
    pub local_shape: Option<LocalShape>,
    /// Snapshot frames written so far.
    pub snapshot_frames: u64,
    /// Bytes of the snapshot file holding them.
    pub snapshot_bytes: u64,
}

/// Index of the last multiple of `every` at or before `t` (a relative
/// 10⁻¹² allowance, so that an interval end computed a rounding below a
/// multiple counts it).
fn multiple(t: f64, every: f64) -> f64 {
    (t / every * (1.0 + 1e-12)).floor()
}

impl Samplers {
    /// The samplers `scene` asks for, empty.
    pub fn new(scene: &Scene) -> Self {
        let o = &scene.observe;
        Samplers {
            snapshot_every: scene.snapshots,
            structure_every: o.structure.map(|s| s.every),
            fields: o.grid.map(|g| FieldMaps::new(scene, g)),
            structure: o.structure.map(|s| StructureSampler::new(scene, s.kmax)),
            local_shape: o
                .local_shape
                .as_ref()
                .map(|l| LocalShape::new(scene.lx, scene.ly, l, scene.seed)),
            snapshot_frames: 0,
            snapshot_bytes: 0,
        }
    }

    /// The samplers continuing from a checkpoint's state; a state that does
    /// not fit the scene's samplers is bad input naming the checkpoint.
    pub fn restored(scene: &Scene, state: SamplersState) -> Result<Self> {
        let bad = |what: &str| {
            Error::input(
                "checkpoint",
                format!("its {what} do not match the scene's [observe] settings"),
            )
        };
        let mut s = Samplers::new(scene);
        s.fields = match (scene.observe.grid, state.fields) {
            (Some(g), Some(sums)) => {
                Some(FieldMaps::restored(scene, g, sums).ok_or_else(|| bad("field maps"))?)
            }
            (None, None) => None,
            _ => return Err(bad("field maps")),
        };
        s.structure = match (scene.observe.structure, state.structure) {
            (Some(st), Some(series)) => Some(
                StructureSampler::restored(scene, st.kmax, series)
                    .ok_or_else(|| bad("structure factors"))?,
            ),
            (None, None) => None,
            _ => return Err(bad("structure factors")),
        };
        s.local_shape = match (&scene.observe.local_shape, state.local_shape) {
            (Some(l), Some(st)) => Some(
                LocalShape::restored(scene.lx, scene.ly, l, scene.seed, st)
                    .ok_or_else(|| bad("local velocity shape"))?,
            ),
            (None, None) => None,
            _ => return Err(bad("local velocity shape")),
        };
        s.snapshot_frames = state.snapshot_frames;
        s.snapshot_bytes = state.snapshot_bytes;
        Ok(s)
    }

    /// What a checkpoint saves.
    pub fn state(&self) -> SamplersState {
        SamplersState {
            fields: self.fields.as_ref().map(|f| f.sums().clone()),
            structure: self.structure.as_ref().map(|s| s.state().clone()),
            local_shape: self.local_shape.as_ref().map(|s| s.state().clone()),
            snapshot_frames: self.snapshot_frames,
            snapshot_bytes: self.snapshot_bytes,
        }
    }

    /// Whether the scene asks for any sampling.
    pub fn active(&self) -> bool {
        self.snapshot_every.is_some()
            || self.fields.is_some()
            || self.structure.is_some()
            || self.local_shape.is_some()
    }

    /// What is due at the end of the interval (`from`, `to`] of measured
    /// time (internal units, from the start of the measurement).
    pub fn due(&self, from: f64, to: f64) -> Due {
        let crosses =
            |every: Option<f64>| every.is_some_and(|e| multiple(to, e) > multiple(from, e));
        Due {
            snapshot: crosses(self.snapshot_every),
            fields: self.fields.is_some(),
            structure: crosses(self.structure_every),
            local_shape: self.local_shape.is_some(),
        }
    }

    /// Adds the configuration (each replica's grain positions, d, and
    /// velocities, internal units) to the field maps and structure factors
    /// that are due.
    pub fn sample(&mut self, due: &Due, positions: &[Vec<Vec2>], velocities: &[Vec<Vec2>]) {
        if due.fields {
            if let Some(f) = &mut self.fields {
                f.sample(positions, velocities);
            }
        }
        if due.structure {
            if let Some(s) = &mut self.structure {
                s.sample(positions, velocities);
            }
        }
        if due.local_shape {
            if let Some(s) = &mut self.local_shape {
                s.sample(positions, velocities);
            }
        }
    }
}
