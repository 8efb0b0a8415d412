//! `summary.json`: the run's results with their units, and the one-screen
//! human summary. Field names are part of the interface other tools read.

use super::RunOutcome;
use crate::engine::EventCounts;
use crate::observe::{Observables, SeriesStats, velocity};
use crate::scene::Scene;
use crate::theory::eos;
use crate::theory::meanfield::HomogeneousState;
use serde::{Deserialize, Serialize};

/// Format version of `summary.json`.
pub const SUMMARY_VERSION: u32 = 1;

/// `summary.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Summary {
    /// Format version.
    pub version: u32,
    /// `"event"` or `"gpu"`.
    pub engine: String,
    /// Random seed.
    pub seed: u64,
    /// Grains per replica.
    pub grains: usize,
    /// Replicas.
    pub replicas: u32,
    /// Box [Lx, Ly] (d).
    #[serde(rename = "box")]
    pub box_: [f64; 2],
    /// Number density over the free area (d⁻²).
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub density: f64,
    /// Restitution α.
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub restitution: f64,
    /// Measured simulated time per replica (t0).
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub duration: f64,
    /// Planned measured time (t0).
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub duration_planned: f64,
    /// Whether the run reached its planned duration.
    pub complete: bool,
    /// Time-averaged temperature (e0).
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub temperature: f64,
    /// Its block-averaged standard error (e0).
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub temperature_stderr: f64,
    /// Kinetic energy per grain of the centre-of-mass motion (e0), not
    /// counted in `temperature`.
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub drift_energy: f64,
    /// Its standard error (e0).
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub drift_energy_stderr: f64,
    /// Mean-field T0 (e0), null without a bath or with α = 1.
    pub temperature_mean_field: Option<f64>,
    /// Relaxation time of the box's slowest shear mode, L²/(4π²ν) with the
    /// Enskog kinematic viscosity (t0): the equilibration a driven box
    /// needs is about twice this. (Absent from the summaries of 0.1: read
    /// back as NaN, as are the other fields added since, so that a scan
    /// begun with 0.1 merges.)
    #[serde(
        default = "not_recorded",
        deserialize_with = "crate::observe::nan_if_null"
    )]
    pub shear_relaxation_time: f64,
    /// Collisions per grain per unit time (1/t0).
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub collision_frequency: f64,
    /// Its standard error (1/t0).
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub collision_frequency_stderr: f64,
    /// Enskog collision frequency at the measured temperature (1/t0).
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub collision_frequency_enskog: f64,
    /// Virial pressure (e0/d²).
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub pressure: f64,
    /// Its standard error (e0/d²).
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub pressure_stderr: f64,
    /// p/(n T).
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub pressure_reduced: f64,
    /// Its standard error.
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub pressure_reduced_stderr: f64,
    /// Henderson's equilibrium value of p/(n T), 1 + 2φχ.
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub pressure_reduced_henderson: f64,
    /// The Enskog value for inelastic disks, 1 + (1 + α)φχ (equal to
    /// Henderson's at α = 1).
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub pressure_reduced_enskog: f64,
    /// The run averages whose block errors reached no plateau: their
    /// `_stderr` is a lower bound (run longer, or use more replicas).
    pub errors_without_plateau: Vec<String>,
    /// Energy balance.
    pub energy: EnergySummary,
    /// Event counts.
    pub events: EventSummary,
    /// F12 statistics; null without two intruders and force windows.
    pub force: Option<ForceSummary>,
    /// Per intruder.
    pub intruders: Vec<IntruderSummary>,
    /// What the configuration samplers took (absent when the scene asks
    /// for none: no snapshots, no `[observe]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sampled: Option<SampledSummary>,
    /// Excess kurtosis of one velocity component in the centre-of-mass
    /// frame (0 for a Maxwellian); null before the first measured interval.
    #[serde(default)]
    pub velocity_kurtosis: Option<ShapeSummary>,
    /// The Sonine coefficient a₂ of the speeds in the same frame.
    #[serde(default)]
    pub a2: Option<ShapeSummary>,
    /// a₂ in the local frames of `observe.local_shape` (absent when not
    /// asked for), the small-cell bias calibrated away.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub a2_local: Option<Vec<crate::observe::local_shape::LocalA2>>,
    /// Simulated times since the start (t0, equilibration included) at
    /// which the run was continued from a checkpoint; empty for a run made
    /// in one go.
    #[serde(default)]
    pub resumed_at: Vec<f64>,
    /// Events (event engine) or grain-steps (GPU engine) this process
    /// computed: all of `events.total` for a run made in one go, the part
    /// after the last resumption otherwise.
    #[serde(default)]
    pub events_this_process: u64,
    /// Wall-clock seconds.
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub wall_seconds: f64,
    /// Grain–grain collisions per wall-clock second.
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub collisions_per_second: f64,
    /// Events (of all kinds) per wall-clock second.
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub events_per_second: f64,
    /// The unit of each field.
    pub units: Units,
}

/// Energy balance (per grain, e0/t0).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct EnergySummary {
    /// Energy injected per grain per unit time.
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub injection_rate: f64,
    /// Energy dissipated per grain per unit time.
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub dissipation_rate: f64,
    /// (ΔE_kin − injected + dissipated) / injected (or / E_kin undriven).
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub balance_relative: f64,
}

/// Event counts.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct EventSummary {
    /// Grain–grain collisions.
    pub collisions: u64,
    /// Grain–intruder collisions.
    pub intruder_collisions: u64,
    /// Bath kicks.
    pub kicks: u64,
    /// Contacts made elastic by the collapse guard.
    pub collapse_guarded: u64,
    /// Cell crossings (event) or steps (GPU).
    pub bookkeeping: u64,
    /// Stale events discarded.
    pub stale: u64,
    /// All events.
    pub total: u64,
}

/// F12 = (P2x − P1x)/(2τ) over windows.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ForceSummary {
    /// Mean F (e0/d).
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub mean: f64,
    /// Block-averaged standard error of the mean (e0/d).
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub stderr: f64,
    /// Standard deviation of F12 over windows (e0/d).
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub std: f64,
    /// Windows used.
    pub windows: usize,
    /// Block length (windows) behind `stderr`.
    pub block: usize,
    /// Whether the block errors reached a plateau (if not, `stderr` is a
    /// lower bound: too few windows for their correlation time).
    pub stderr_reliable: bool,
    /// Mean of the y analogue (e0/d); zero within error.
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub mean_y: f64,
    /// Its standard error (e0/d).
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub stderr_y: f64,
    /// F·D/T0 with the mean-field T0 when defined, else F·D/T with the
    /// measured temperature (`reduced_by` says which).
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub mean_reduced: f64,
    /// `"T0"` (mean field) or `"T"` (measured).
    pub reduced_by: String,
    /// Standard error of F·D/T.
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub stderr_reduced: f64,
    /// σ_F·D/T.
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub std_reduced: f64,
}

/// A shape parameter of the velocity distribution, averaged over the
/// configurations at interval ends (docs/model.md).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ShapeSummary {
    /// The average with the per-configuration estimator's finite-N bias
    /// removed (`raw − finite_n_bias`).
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub value: f64,
    /// Its block-averaged standard error (replicas pooled).
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub stderr: f64,
    /// The average of the per-configuration estimates.
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub raw: f64,
    /// Their mean for Maxwellian velocities of this N (−3/N for the
    /// kurtosis, −1/N for a₂).
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub finite_n_bias: f64,
    /// Configurations averaged (all replicas).
    pub samples: usize,
}

impl ShapeSummary {
    fn of(s: SeriesStats, bias: f64) -> Self {
        ShapeSummary {
            value: s.mean - bias,
            stderr: s.stderr,
            raw: s.mean,
            finite_n_bias: bias,
            samples: s.count,
        }
    }
}

/// Counts of the configuration samplers (`snapshots.extxyz`, `fields.csv`,
/// `structure.csv`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SampledSummary {
    /// Snapshot frames written.
    pub snapshot_frames: u64,
    /// Configurations in the field maps (replicas counted apart), if made.
    pub field_samples: Option<u64>,
    /// Structure-factor samples (replicas averaged in each), if taken.
    pub structure_samples: Option<u64>,
    /// Wavevectors sampled (one of each ±k pair), if any.
    pub structure_modes: Option<usize>,
}

/// One intruder.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct IntruderSummary {
    /// Centre (d).
    pub position: [f64; 2],
    /// Diameter (d).
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub diameter: f64,
    /// Mean force in x (e0/d).
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub force_x: f64,
    /// Its standard error (e0/d).
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub force_x_stderr: f64,
    /// Mean force in y (e0/d).
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub force_y: f64,
    /// Its standard error (e0/d).
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub force_y_stderr: f64,
}

/// Units of the fields.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Units {
    /// Length unit.
    pub length: String,
    /// Time unit.
    pub time: String,
    /// Energy unit.
    pub energy: String,
    /// What sets them.
    pub defined_by: String,
}

/// Mean-field T0 (e0) of a driven inelastic scene.
pub fn mean_field_temperature(scene: &Scene) -> Option<f64> {
    let b = scene.bath?;
    (scene.restitution < 1.0).then(|| {
        HomogeneousState::driven(scene.density, scene.restitution, b.gamma).temperature
            / scene.units.energy
    })
}

impl Summary {
    /// Builds the summary of a run.
    pub fn new(scene: &Scene, out: &RunOutcome) -> Self {
        let o: Observables = out.recorder.observables();
        let c: EventCounts = out.counts;
        let t_mf = mean_field_temperature(scene);
        let t_ref = t_mf.unwrap_or(o.temperature);
        let d = scene.intruders.first().map_or(f64::NAN, |i| i.diameter);
        let force = o
            .force
            .zip(o.force_y)
            .map(|(f, fy): (SeriesStats, SeriesStats)| ForceSummary {
                mean: f.mean,
                stderr: f.stderr,
                std: f.std,
                windows: f.count,
                block: f.block,
                stderr_reliable: f.plateau,
                reduced_by: if t_mf.is_some() { "T0" } else { "T" }.to_string(),
                mean_y: fy.mean,
                stderr_y: fy.stderr,
                mean_reduced: f.mean * d / t_ref,
                stderr_reduced: f.stderr * d / t_ref,
                std_reduced: f.std * d / t_ref,
            });
        let phi = eos::area_fraction(scene.density);
        let wall = out.wall_seconds.max(1e-12);
        Summary {
            version: SUMMARY_VERSION,
            engine: scene.engine.name().into(),
            seed: scene.seed,
            grains: scene.grains,
            replicas: scene.replicas,
            box_: [scene.lx, scene.ly],
            density: scene.density,
            restitution: scene.restitution,
            duration: o.duration,
            duration_planned: scene.duration / scene.units.time,
            complete: out.complete,
            temperature: o.temperature,
            temperature_stderr: o.stderr.temperature,
            drift_energy: o.drift_energy,
            drift_energy_stderr: o.stderr.drift_energy,
            temperature_mean_field: t_mf,
            shear_relaxation_time: scene.shear_relaxation / scene.units.time,
            collision_frequency: o.collision_frequency,
            collision_frequency_stderr: o.stderr.collision_frequency,
            collision_frequency_enskog: eos::collision_frequency(scene.density, o.temperature),
            pressure: o.pressure,
            pressure_stderr: o.stderr.pressure,
            pressure_reduced: o.reduced_pressure,
            pressure_reduced_stderr: o.stderr.reduced_pressure,
            pressure_reduced_henderson: 1.0 + 2.0 * phi * eos::contact_value(phi),
            pressure_reduced_enskog: 1.0
                + (1.0 + scene.restitution) * phi * eos::contact_value(phi),
            errors_without_plateau: o
                .stderr
                .without_plateau
                .iter()
                .map(|s| s.to_string())
                .collect(),
            energy: EnergySummary {
                injection_rate: o.injection_rate,
                dissipation_rate: o.dissipation_rate,
                balance_relative: o.energy_balance_relative,
            },
            events: EventSummary {
                collisions: c.collisions,
                intruder_collisions: c.intruder_collisions,
                kicks: c.kicks,
                collapse_guarded: c.guarded,
                bookkeeping: c.bookkeeping,
                stale: c.stale,
                total: c.total,
            },
            force,
            intruders: scene
                .intruders
                .iter()
                .zip(&o.intruder_force)
                .map(|(i, f)| IntruderSummary {
                    position: [i.x, i.y],
                    diameter: i.diameter,
                    force_x: f[0].mean,
                    force_x_stderr: f[0].stderr,
                    force_y: f[1].mean,
                    force_y_stderr: f[1].stderr,
                })
                .collect(),
            sampled: out.samplers.active().then(|| SampledSummary {
                snapshot_frames: out.samplers.snapshot_frames,
                field_samples: out.samplers.fields.as_ref().map(|f| f.samples()),
                structure_samples: out.samplers.structure.as_ref().map(|s| s.samples()),
                structure_modes: out.samplers.structure.as_ref().map(|s| s.mode_count()),
            }),
            velocity_kurtosis: o
                .velocity_kurtosis
                .map(|k| ShapeSummary::of(k, velocity::KURTOSIS_BIAS / scene.grains as f64)),
            a2: o
                .velocity_a2
                .map(|a| ShapeSummary::of(a, velocity::A2_BIAS / scene.grains as f64)),
            a2_local: out
                .samplers
                .local_shape
                .as_ref()
                .map(|l| l.results(scene.grains)),
            resumed_at: out.resumed_at.clone(),
            events_this_process: out.counts_this_process.total,
            wall_seconds: out.wall_seconds,
            collisions_per_second: c.collisions as f64 / wall,
            events_per_second: c.total as f64 / wall,
            units: Units {
                length: "d (grain diameter)".into(),
                time: "t0".into(),
                energy: "e0".into(),
                defined_by: if scene.bath.is_some() {
                    "bath: t0 = (m d²/Γ)^(1/3), e0 = (m d² Γ²)^(1/3)"
                } else {
                    "initial temperature: e0 = T_init, t0 = d (m/T_init)^(1/2)"
                }
                .into(),
            },
        }
    }

    /// The one-screen human summary.
    pub fn human(&self) -> String {
        let mut s = String::new();
        use std::fmt::Write;
        let _ = writeln!(
            s,
            "casimir {} engine · seed {} · {} grains{} · box {} × {} d · n = {:.4} d⁻² · α = {}",
            self.engine,
            self.seed,
            self.grains,
            if self.replicas > 1 {
                format!(" × {} replicas", self.replicas)
            } else {
                String::new()
            },
            self.box_[0],
            self.box_[1],
            self.density,
            self.restitution
        );
        let _ = writeln!(
            s,
            "measured {:.1} of {:.1} t0{}",
            self.duration,
            self.duration_planned,
            if self.complete {
                ""
            } else {
                "  (INCOMPLETE: stopped early)"
            }
        );
        let _ = writeln!(
            s,
            "temperature          {:>12.5} ± {:.5} e0{}   (centre-of-mass drift {:.3e} e0 per grain, not included)",
            self.temperature,
            self.temperature_stderr,
            self.temperature_mean_field
                .map(|t| format!("   (mean field T0 = {t:.4} e0)"))
                .unwrap_or_default(),
            self.drift_energy
        );
        let _ = writeln!(
            s,
            "collision frequency  {:>12.5} ± {:.5} /t0   (Enskog at this T: {:.4} /t0)",
            self.collision_frequency,
            self.collision_frequency_stderr,
            self.collision_frequency_enskog
        );
        let eos = if self.restitution < 1.0 {
            format!(
                "Enskog inelastic {:.4}, Henderson elastic {:.4}",
                self.pressure_reduced_enskog, self.pressure_reduced_henderson
            )
        } else {
            format!("Henderson {:.4}", self.pressure_reduced_henderson)
        };
        let _ = writeln!(
            s,
            "pressure             {:>12.5} ± {:.5} e0/d²  p/(nT) = {:.4} ± {:.4}  ({eos})",
            self.pressure,
            self.pressure_stderr,
            self.pressure_reduced,
            self.pressure_reduced_stderr
        );
        if !self.errors_without_plateau.is_empty() {
            let _ = writeln!(
                s,
                "  errors without a plateau (lower bounds; run longer): {}",
                self.errors_without_plateau.join(", ")
            );
        }
        let _ = writeln!(
            s,
            "energy per grain     injected {:.5} e0/t0, dissipated {:.5} e0/t0, balance {:.1e}",
            self.energy.injection_rate, self.energy.dissipation_rate, self.energy.balance_relative
        );
        if let Some(f) = &self.force {
            let _ = writeln!(
                s,
                "force F12            {:>+12.5} ± {:.5} e0/d  (σ = {:.4}, {} windows, block {}{})",
                f.mean,
                f.stderr,
                f.std,
                f.windows,
                f.block,
                if f.stderr_reliable {
                    ""
                } else {
                    "; no plateau: the error is a lower bound"
                }
            );
            let _ = writeln!(
                s,
                "  reduced F·D/{:<3}    {:>+12.4} ± {:.4}   y-force {:+.5} ± {:.5} e0/d",
                f.reduced_by, f.mean_reduced, f.stderr_reduced, f.mean_y, f.stderr_y
            );
        }
        for (k, i) in self.intruders.iter().enumerate() {
            let _ = writeln!(
                s,
                "intruder {k} at ({:.2}, {:.2}) D = {}: Fx {:+.5} ± {:.5}, Fy {:+.5} ± {:.5} e0/d",
                i.position[0],
                i.position[1],
                i.diameter,
                i.force_x,
                i.force_x_stderr,
                i.force_y,
                i.force_y_stderr
            );
        }
        if let (Some(k), Some(a)) = (&self.velocity_kurtosis, &self.a2) {
            let _ = writeln!(
                s,
                "velocity shape       kurtosis {:+.4} ± {:.4}, a2 {:+.4} ± {:.4}   (centre-of-mass frame, finite-N bias removed)",
                k.value, k.stderr, a.value, a.stderr
            );
        }
        let _ = writeln!(
            s,
            "events               {} collisions, {} with intruders, {} kicks, {} guarded, {} total",
            self.events.collisions,
            self.events.intruder_collisions,
            self.events.kicks,
            self.events.collapse_guarded,
            self.events.total
        );
        let _ = write!(
            s,
            "speed                {:.3e} collisions/s, {:.3e} events/s, {:.1} s wall",
            self.collisions_per_second, self.events_per_second, self.wall_seconds
        );
        s
    }
}

/// The value read back for a number a summary of an earlier version did
/// not record.
fn not_recorded() -> f64 {
    f64::NAN
}
