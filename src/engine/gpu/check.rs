//! What the GPU engine cannot run: the one place its limits are checked
//! (errors name the key), before an adapter is opened or a buffer made.

use super::layout::*;
use super::{GpuEngine, SKIN, cell_grid, max_dt};
use crate::error::{Error, Result};
use crate::scene::{BathMode, Scene};

impl GpuEngine {
    /// Checks everything the GPU engine cannot run, with errors naming the
    /// key: the one place its limits live (the time step against
    /// scene::timestep, the kicks per step, the intruders, the box, the
    /// grains and replicas, and its 32-bit cell and slot indices).
    pub fn check(scene: &Scene) -> Result<()> {
        if scene.intruder_restitution != scene.restitution {
            return Err(Error::input(
                "intruders.restitution",
                format!(
                    "{} differs from collisions.restitution = {}: the GPU engine's contacts have one \
                     restitution; run this scene on the event engine",
                    scene.intruder_restitution, scene.restitution
                ),
            ));
        }
        if scene.observe.plane_stress.is_some() {
            return Err(Error::input(
                "observe.plane_stress",
                "the GPU engine does not tally momentum through planes; run this scene on the \
                 event engine",
            ));
        }
        if scene.observe.wall_profile.is_some() {
            return Err(Error::input(
                "observe.wall_profile",
                "the GPU engine does not bin its intruder contacts by angle; run this scene on \
                 the event engine",
            ));
        }
        check_step(scene)?;
        check_geometry(scene)?;
        check_indices(scene)
    }
}

/// The time step: stable at the scene's temperature, and no more Poisson
/// kicks per step than the kernel draws.
fn check_step(scene: &Scene) -> Result<()> {
    let dt = scene.gpu.dt;
    let max = max_dt(scene);
    let t0 = scene.units.time;
    if !(dt > 0.0 && dt <= max * (1.0 + 1e-12)) {
        return Err(Error::input(
            "gpu.dt",
            format!(
                "{} t0 is outside the allowed range (0, {:.6}] t0: the rms displacement per step \
                     √(2T)·dt at T = {:.4} e0 must be at most {} d so that grains up to 20× \
                     the rms speed move at most {SKIN} d per step",
                crate::scene::timestep::RMS_STEP,
                dt / t0,
                max / t0,
                crate::scene::timestep::reference_temperature_of(scene) / scene.units.energy
            ),
        ));
    }
    if let (Some(b), BathMode::Poisson) = (scene.bath, scene.gpu.bath_mode) {
        if dt / b.tau > MAX_KICKS_PER_STEP {
            return Err(Error::input(
                "gpu.dt",
                format!(
                    "{} t0 is more than {MAX_KICKS_PER_STEP} times bath.tau = {} t0: the \
                         Poisson bath draws at most {MAX_KICKS} kicks per grain and step; lower \
                         gpu.dt or use gpu.bath_mode = \"white\"",
                    dt / t0,
                    b.tau / t0
                ),
            ));
        }
    }
    Ok(())
}

/// The intruders and the box: as many intruders as the uniform holds, and
/// three cells a side.
fn check_geometry(scene: &Scene) -> Result<()> {
    if scene.intruders.len() > MAX_INTRUDERS {
        return Err(Error::input(
            "intruders",
            format!(
                "the GPU engine supports at most {MAX_INTRUDERS} intruders, got {}",
                scene.intruders.len()
            ),
        ));
    }
    let side = 1.0 + 2.0 * SKIN;
    if scene.lx < 3.0 * side || scene.ly < 3.0 * side {
        return Err(Error::input(
            "box.lx",
            format!(
                "the GPU engine needs both sides >= {} d (three cells of {side} d), got {} × {}",
                3.0 * side,
                scene.lx,
                scene.ly
            ),
        ));
    }
    Ok(())
}

/// The grains, replicas and cells: within the engine's 32-bit indices.
fn check_indices(scene: &Scene) -> Result<()> {
    let side = 1.0 + 2.0 * SKIN;
    let most = u32::MAX as u64 / 2;
    if scene.grains == 0 || scene.grains as u64 > most {
        return Err(Error::input(
            "grains.density",
            format!(
                "the GPU engine needs 1 to {most} grains per replica, got {}",
                scene.grains
            ),
        ));
    }
    if scene.replicas > 65_535 || scene.grains as u64 * scene.replicas as u64 > most {
        return Err(Error::input(
            "run.replicas",
            format!(
                "the GPU engine runs at most 65535 replicas and 2³¹ grains in all, got {} × {}",
                scene.replicas, scene.grains
            ),
        ));
    }
    // Slot indices c·cap + k are 32-bit (and info words keep the cell in
    // 31 bits): too large a box, or too many replicas of it.
    let (nx, ny) = cell_grid(scene.lx, scene.ly);
    let cells = nx as u64 * ny as u64;
    let cap = cell_capacity(scene.lx / nx as f64, scene.ly / ny as f64) as u64;
    let most = u32::MAX as u64 / cap;
    if cells > most {
        let key = scene.box_key();
        return Err(Error::input(
            key,
            format!(
                "the GPU engine indexes cell slots with 32 bits: at most {most} cells of {side} d, \
                     the {} × {} d box has {cells}: {}",
                scene.lx,
                scene.ly,
                crate::scene::box_bound(key, most as f64 * side * side)
            ),
        ));
    }
    if cells * scene.replicas as u64 > most {
        return Err(Error::input(
            "run.replicas",
            format!(
                "the GPU engine indexes cell slots with 32 bits: at most {most} cells in all, \
                     so at most {} replicas of {cells} cells, got {}",
                most / cells,
                scene.replicas
            ),
        ));
    }
    Ok(())
}
