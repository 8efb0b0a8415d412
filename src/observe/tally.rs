//! The raw sums an engine accumulates over an interval. Both engines fill
//! the same [`Tally`]; every observable is computed from it in one place
//! ([`super::Recorder`]), so the engines cannot disagree on a formula.

use serde::{Deserialize, Serialize};

/// Raw sums over one interval of simulated time (internal units).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Tally {
    /// Length of the interval.
    pub duration: f64,
    /// ∫ E_kin dt over the interval.
    pub kinetic_time_integral: f64,
    /// ∫ |Σ p|² dt: the squared total grain momentum, integrated. The bath's
    /// kicks make the centre of mass random-walk (collisions conserve
    /// momentum, so nothing damps it without intruders); its kinetic energy
    /// |Σp|²/(2Nm) is flow, not heat, and is taken out of the temperature.
    #[serde(default)]
    pub momentum2_time_integral: f64,
    /// Kinetic energy at the start of the interval.
    pub kinetic_start: f64,
    /// Kinetic energy at the end of the interval.
    pub kinetic_end: f64,
    /// Grain–grain collisions.
    pub collisions: u64,
    /// Grain–intruder collisions.
    pub intruder_collisions: u64,
    /// Bath kicks.
    pub kicks: u64,
    /// Contacts made elastic by the collapse guard.
    pub guarded_contacts: u64,
    /// Collisional virial Σ r_ij · Δp_i over grain–grain collisions.
    pub virial: f64,
    /// Σ g_n² over grain–grain collisions, g_n = (v_i − v_j)·n̂ the relative
    /// normal speed just before the contact (guarded contacts included).
    /// The contact rule dissipates (1 − α²) m g_n²/4 per contact
    /// (docs/model.md), so a run's grain–grain dissipation is (1 − α²)/4
    /// times this sum less the guarded contacts' share (they dissipate
    /// nothing); for uncorrelated Maxwellian grains at temperature T the
    /// collision-weighted ⟨g_n²⟩ is 4T/m.
    #[serde(default)]
    pub normal_speed2: f64,
    /// The part of [`Tally::normal_speed2`] from the grain–grain contacts
    /// the collapse guard made elastic (each g_n below the guard speed).
    #[serde(default)]
    pub guarded_normal_speed2: f64,
    /// Energy the bath injected.
    pub energy_injected: f64,
    /// Energy dissipated in contacts.
    pub energy_dissipated: f64,
    /// Energy removed with the centre-of-mass drift (if the scene asks).
    pub energy_drift_removed: f64,
    /// Momentum received by each intruder, [x, y].
    pub intruder_momentum: Vec<[f64; 2]>,
    /// Normal momentum Σ Δp·n̂ the grains took from each intruder's wall,
    /// by contact angle (intruder after intruder, `observe.wall_profile`
    /// bins each; empty when the scene asks for no profile).
    #[serde(default)]
    pub wall_impulse: Vec<f64>,
    /// The x-momentum carried in +x through the planes x = L/2 and x = 0,
    /// by height y (`observe.plane_stress` bins each): [`PLANE_PARTS`]
    /// blocks, plane by plane, each the kinetic part (grains crossing)
    /// then the collisional part (contacts whose line of centres crosses);
    /// empty when the scene asks for none.
    #[serde(default)]
    pub plane_momentum: Vec<f64>,
}

/// Blocks of [`Tally::plane_momentum`]: two planes (x = L/2, then x = 0),
/// two parts each (kinetic, collisional).
pub const PLANE_PARTS: usize = 4;

impl Tally {
    /// An empty tally for `intruders` intruders, starting at kinetic energy `ke`.
    pub fn start(intruders: usize, ke: f64) -> Self {
        Tally {
            kinetic_start: ke,
            kinetic_end: ke,
            intruder_momentum: vec![[0.0; 2]; intruders],
            ..Default::default()
        }
    }

    /// Adds a later interval to this one.
    pub fn merge(&mut self, o: &Tally) {
        self.duration += o.duration;
        self.kinetic_time_integral += o.kinetic_time_integral;
        self.momentum2_time_integral += o.momentum2_time_integral;
        self.kinetic_end = o.kinetic_end;
        self.collisions += o.collisions;
        self.intruder_collisions += o.intruder_collisions;
        self.kicks += o.kicks;
        self.guarded_contacts += o.guarded_contacts;
        self.virial += o.virial;
        self.normal_speed2 += o.normal_speed2;
        self.guarded_normal_speed2 += o.guarded_normal_speed2;
        self.energy_injected += o.energy_injected;
        self.energy_dissipated += o.energy_dissipated;
        self.energy_drift_removed += o.energy_drift_removed;
        if self.intruder_momentum.len() < o.intruder_momentum.len() {
            self.intruder_momentum
                .resize(o.intruder_momentum.len(), [0.0; 2]);
        }
        for (a, b) in self.intruder_momentum.iter_mut().zip(&o.intruder_momentum) {
            a[0] += b[0];
            a[1] += b[1];
        }
        if self.wall_impulse.len() < o.wall_impulse.len() {
            self.wall_impulse.resize(o.wall_impulse.len(), 0.0);
        }
        for (a, b) in self.wall_impulse.iter_mut().zip(&o.wall_impulse) {
            *a += b;
        }
        if self.plane_momentum.len() < o.plane_momentum.len() {
            self.plane_momentum.resize(o.plane_momentum.len(), 0.0);
        }
        for (a, b) in self.plane_momentum.iter_mut().zip(&o.plane_momentum) {
            *a += b;
        }
    }

    /// Gives the plane stress its [`PLANE_PARTS`] blocks of `bins` bins,
    /// zero where nothing was added yet.
    pub fn size_plane_stress(&mut self, bins: usize) {
        if self.plane_momentum.len() < PLANE_PARTS * bins {
            self.plane_momentum.resize(PLANE_PARTS * bins, 0.0);
        }
    }

    /// Adds x-momentum `px` carried in +x through plane `plane` (0: x =
    /// L/2, 1: x = 0) at height fraction `y` ∈ [0, 1) of the box, to the
    /// kinetic (`collisional` false) or collisional part of `bins` bins.
    pub fn add_plane_momentum(
        &mut self,
        plane: usize,
        collisional: bool,
        y: f64,
        px: f64,
        bins: usize,
    ) {
        self.size_plane_stress(bins);
        let b = ((y.rem_euclid(1.0) * bins as f64) as usize).min(bins - 1);
        self.plane_momentum[(2 * plane + collisional as usize) * bins + b] += px;
    }

    /// Gives the wall profile at least `bins` bins (all intruders'), zero
    /// where nothing was added yet.
    pub fn size_wall_profile(&mut self, bins: usize) {
        if self.wall_impulse.len() < bins {
            self.wall_impulse.resize(bins, 0.0);
        }
    }

    /// Adds a contact's normal momentum `jn` at outward normal `n` of
    /// intruder `k` to the wall profile of `bins` bins per intruder (angle
    /// from +x, counter-clockwise, bins from 0).
    pub fn add_wall_impulse(&mut self, k: usize, n: [f64; 2], jn: f64, bins: usize) {
        self.size_wall_profile((k + 1) * bins);
        let turn = n[1].atan2(n[0]).rem_euclid(std::f64::consts::TAU) / std::f64::consts::TAU;
        let b = ((turn * bins as f64) as usize).min(bins - 1);
        self.wall_impulse[k * bins + b] += jn;
    }

    /// Time-averaged temperature of `grains` grains in the centre-of-mass
    /// frame (internal units): (⟨E_kin⟩ − ⟨|Σp|²⟩/(2N m)) / N, which is
    /// docs/model.md's T = (1/N) Σ m v²/2 when the total momentum is zero.
    pub fn temperature(&self, grains: usize) -> f64 {
        let n = grains as f64;
        (self.kinetic_time_integral - 0.5 * self.momentum2_time_integral / n) / (n * self.duration)
    }

    /// Energy balance residual: ΔE_kin − (injected − dissipated − drift removed).
    pub fn energy_residual(&self) -> f64 {
        (self.kinetic_end - self.kinetic_start)
            - (self.energy_injected - self.energy_dissipated - self.energy_drift_removed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Σ g_n² adds up over intervals like every other sum, and a tally
    /// written before the field existed reads back with it zero.
    #[test]
    fn normal_speed_sum_merges_and_defaults_to_zero() {
        let mut a = Tally {
            normal_speed2: 1.5,
            collisions: 2,
            ..Tally::start(2, 1.0)
        };
        let b = Tally {
            normal_speed2: 2.25,
            collisions: 3,
            ..Tally::start(2, 1.0)
        };
        a.merge(&b);
        assert_eq!((a.normal_speed2, a.collisions), (3.75, 5));
        let mut v = serde_json::to_value(&a).unwrap();
        v.as_object_mut().unwrap().remove("normal_speed2");
        let old: Tally = serde_json::from_value(v).unwrap();
        assert_eq!(old.normal_speed2, 0.0);
        assert_eq!(old.collisions, 5);
    }

    /// Each contact lands in the bin of its angle from +x, counter-clockwise:
    /// just above 0 in bin 0, just below 2π in the last, a quarter turn at
    /// the start of the second of four; each intruder has its own bins,
    /// and merging adds them.
    #[test]
    fn wall_impulses_land_in_their_angles_bin() {
        let mut t = Tally::start(2, 1.0);
        let at = |deg: f64| {
            let r = f64::to_radians(deg);
            [r.cos(), r.sin()]
        };
        t.add_wall_impulse(0, at(0.1), 1.0, 4);
        t.add_wall_impulse(0, at(-0.1), 2.0, 4);
        t.add_wall_impulse(0, [0.0, 1.0], 4.0, 4);
        t.add_wall_impulse(1, at(180.5), 8.0, 4);
        assert_eq!(t.wall_impulse, vec![1.0, 4.0, 0.0, 2.0, 0.0, 0.0, 8.0, 0.0]);
        let mut u = Tally::start(2, 1.0);
        u.merge(&t);
        u.merge(&t);
        assert_eq!(u.wall_impulse[6], 16.0);
    }
}
