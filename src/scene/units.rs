//! Units. The engines work with d = m = 1 and a time unit in which the bath
//! intensity Γ has the numerical value the scene gives. The reported units
//! are t0 = (m d²/Γ)^(1/3) and e0 = (m d² Γ²)^(1/3) (docs/model.md); without a
//! bath the initial temperature T_init is the energy unit, t0 = d √(m/T_init).

use serde::Serialize;

/// The reported units expressed in the engines' internal units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Units {
    /// t0 in internal time units.
    pub time: f64,
    /// e0 in internal energy units.
    pub energy: f64,
}

impl Units {
    /// Units set by a bath of intensity `gamma` (internal units).
    pub fn from_gamma(gamma: f64) -> Self {
        Units {
            time: gamma.powf(-1.0 / 3.0),
            energy: gamma.powf(2.0 / 3.0),
        }
    }

    /// Units set by a temperature (no bath): e0 = T, t0 = √(m d²/T).
    pub fn from_temperature(temperature: f64) -> Self {
        Units {
            time: 1.0 / temperature.sqrt(),
            energy: temperature,
        }
    }

    /// Force unit e0/d in internal units.
    pub fn force(&self) -> f64 {
        self.energy
    }

    /// Speed unit √(e0/m) in internal units.
    pub fn speed(&self) -> f64 {
        self.energy.sqrt()
    }
}
