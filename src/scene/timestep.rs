//! The time scales of a scene, in one place: the reference temperature,
//! the mean time between a grain's collisions, the relaxation time of the
//! box's slowest shear mode, and the GPU engine's time-step rule (the
//! largest accepted step and the default), all in t0 and e0 of the scene.
//! The resolver fills the scene's defaults from them, the GPU engine
//! checks its step against them, and the comparisons sweep from them.
//! Measured grounds of the rules are in docs/gpu-engine.md.

use super::Scene;
use crate::theory::eos;
use crate::theory::hydro::shear_relaxation_time;
use crate::theory::meanfield::HomogeneousState;

/// Largest distance a grain may move in one GPU step (d): the GPU engine's
/// cells are 1 + 2·SKIN wide, so every contact within a step is found.
pub const SKIN: f64 = 0.25;

/// Largest rms displacement per GPU step at the reference temperature
/// (d): a grain 20 times faster than the rms speed still moves at most
/// [`SKIN`].
pub const RMS_STEP: f64 = SKIN / 20.0;

/// The default `gpu.dt` as a fraction of the largest accepted: the largest
/// at which the comparisons with the event engine resolved no error
/// (docs/gpu-engine.md, "The default dt"). Its contacts per grain and step
/// depend on the density only (ν_E ∝ √T, dt_max ∝ 1/√T) and stay below
/// [`MAX_MEASURED_CONTACTS_PER_STEP`] up to the densest scene accepted.
pub const DEFAULT_DT_FRACTION: f64 = 0.5;

/// Most contacts per grain and step at which the GPU engine's accuracy was
/// measured against the event engine (the dense box at the largest dt,
/// docs/gpu-engine.md).
pub const MAX_MEASURED_CONTACTS_PER_STEP: f64 = 0.135;

/// The time scales of a scene (t0, e0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timescales {
    /// The reference temperature (e0): the initial one, or the mean-field
    /// T0 if the bath keeps the gas hotter.
    pub temperature: f64,
    /// Enskog's mean time between a grain's collisions at it, 1/ν_E (t0).
    pub collision: f64,
    /// The relaxation time of the box's slowest shear mode at it,
    /// L²/(4π²ν_s), L the longest side (t0).
    pub shear: f64,
    /// The largest accepted GPU step (t0): the rms speed √(2T) times dt is
    /// [`RMS_STEP`].
    pub max_dt: f64,
}

impl Timescales {
    /// The time scales of a box whose longest side is `side` (d) at number
    /// density `density`, restitution `restitution`, with or without a
    /// bath, starting at `initial` (e0).
    pub fn of(density: f64, restitution: f64, bath: bool, initial: f64, side: f64) -> Self {
        let temperature = reference_temperature(density, restitution, bath, initial);
        let state = HomogeneousState {
            temperature,
            restitution,
            ..HomogeneousState::equilibrium(density, temperature)
        };
        Timescales {
            temperature,
            collision: 1.0 / eos::collision_frequency(density, temperature),
            shear: shear_relaxation_time(&state, side),
            max_dt: RMS_STEP / (2.0 * temperature).sqrt(),
        }
    }

    /// The time scales of a resolved scene.
    pub fn of_scene(scene: &Scene) -> Self {
        Timescales::of(
            scene.density,
            scene.restitution,
            scene.bath.is_some(),
            scene.initial_temperature / scene.units.energy,
            scene.lx.max(scene.ly),
        )
    }

    /// The default GPU step (t0), [`DEFAULT_DT_FRACTION`] of the largest,
    /// rounded down to three significant digits so that a resolved scene
    /// file written with it gives the same step when read again.
    pub fn default_dt(&self) -> f64 {
        round_down(DEFAULT_DT_FRACTION * self.max_dt, 3)
    }
}

/// The reference temperature (e0): `initial`, or the mean-field T0 of the
/// driven state if a bath keeps the gas hotter (an inelastic gas with a
/// bath; in e0 the bath's Γ is 1).
fn reference_temperature(density: f64, restitution: f64, bath: bool, initial: f64) -> f64 {
    if bath && restitution < 1.0 {
        initial.max(HomogeneousState::driven(density, restitution, 1.0).temperature)
    } else {
        initial
    }
}

/// Largest accepted `gpu.dt` of a resolved scene (internal time).
pub fn max_dt(scene: &Scene) -> f64 {
    Timescales::of_scene(scene).max_dt * scene.units.time
}

/// The reference temperature of a resolved scene (internal energy).
pub fn reference_temperature_of(scene: &Scene) -> f64 {
    Timescales::of_scene(scene).temperature * scene.units.energy
}

/// `x` rounded down to `digits` significant digits, as the shortest
/// decimal that does not exceed it.
pub fn round_down(x: f64, digits: i32) -> f64 {
    let scale = 10f64.powi(digits - 1 - x.abs().log10().floor() as i32);
    let r = (x * scale).floor() / scale;
    // The quotient may land a rounding error below a representable
    // decimal: keep the shortest decimal that does not exceed x.
    let s: f64 = format!("{r:.*e}", (digits - 1) as usize)
        .parse()
        .unwrap_or(r);
    if s <= x { s } else { r }
}
