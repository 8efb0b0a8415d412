//! The collisions, the bath and the initial state (`[collisions]`,
//! `[bath]`, `[initial]`), and the units they set.

use super::*;

// ---------------------------------------------------------------- [collisions]

/// The contact rule; the collapse guard in √(e0/m).
pub(super) struct Collisions {
    pub(super) restitution: f64,
    pub(super) collapse_speed: f64,
}

pub(super) fn resolve_collisions(c: &CollisionsSection) -> Result<Collisions> {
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
    pub(super) fn section(&self) -> CollisionsSection {
        CollisionsSection {
            restitution: Some(self.restitution),
            collapse_speed: Some(self.collapse_speed),
        }
    }
}

// ---------------------------------------------------------------- [bath]

/// The bath in the file's units: Γ (e0/t0), τ (t0).
pub(super) struct BathE0 {
    pub(super) gamma: f64,
    pub(super) tau: f64,
    pub(super) remove_drift: bool,
}

pub(super) fn resolve_bath(b: Option<&BathSection>) -> Result<Option<BathE0>> {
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
    pub(super) fn section(&self) -> BathSection {
        BathSection {
            gamma: Some(self.gamma),
            tau: Some(self.tau),
            remove_drift: Some(self.remove_drift),
        }
    }
}

// ---------------------------------------------------------------- [initial]

/// The initial state: its temperature (e0).
pub(super) struct Initial {
    pub(super) temperature: f64,
}

pub(super) fn resolve_initial(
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
    pub(super) fn section(&self) -> InitialSection {
        InitialSection {
            temperature: Some(self.temperature),
        }
    }
}

/// The engines' units, and the initial temperature in them: Γ sets the
/// units with a bath; without, the initial temperature is the energy unit,
/// so the engines start at T = 1 internally and report in units of it.
pub(super) fn units(bath: Option<&BathE0>, initial: &Initial) -> (Units, f64) {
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
