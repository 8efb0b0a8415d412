//! Observables, written once for both engines: an engine fills a [`Tally`]
//! per measurement window (per replica), and the [`Recorder`] turns tallies
//! into temperature, collision frequency, pressure, energy balance and the
//! force on the intruders, with block-averaged errors. Nothing here knows
//! how collisions were found.

pub mod blocks;
pub mod fields;
pub mod histogram;
pub mod ks;
pub mod local_shape;
pub mod plane;
pub mod sampling;
pub mod series;
pub mod structure;
mod tally;
pub mod velocity;
pub mod wall;

pub use blocks::{SeriesStats, pooled_stats, series_stats};
pub use series::IntervalSeries;
pub use tally::Tally;

use crate::physics::Vec2;
use crate::scene::{Intruder, Scene, Units};
use serde::{Deserialize, Serialize};

/// What one window measured (reported units: t0, e0, d).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WindowRecord {
    /// Replica the window belongs to.
    pub replica: u32,
    /// Window number within its replica, from 0.
    pub index: u64,
    /// Simulated time at the window's end, from the start of measurement (t0).
    pub t_end: f64,
    /// Time-averaged temperature (e0).
    pub temperature: f64,
    /// F12 = (P2x − P1x)/(2τ) (e0/d); NaN with fewer than two intruders.
    pub force_x: f64,
    /// The same for y (e0/d).
    pub force_y: f64,
    /// Mean force on each intruder over the window, [x, y] (e0/d).
    pub intruder_force: Vec<[f64; 2]>,
    /// Grain–grain collisions in the window.
    pub collisions: u64,
    /// The wall stress profile over the window, each intruder's bins in
    /// turn (e0/d², `observe::wall`); empty without `observe.wall_profile`.
    #[serde(default)]
    pub wall_stress: Vec<f64>,
    /// P_xx through the midline and the edge over the window, by height
    /// (e0/d², `observe::plane`); empty without `observe.plane_stress`.
    #[serde(default)]
    pub plane_stress: Vec<f64>,
}

/// Accumulates tallies of a run and computes its observables.
#[derive(Debug, Clone)]
pub struct Recorder {
    grains: usize,
    free_area: f64,
    /// The box (d), for the intruders' minimum-image directions.
    size: [f64; 2],
    units: Units,
    intruders: Vec<Intruder>,
    replicas: u32,
    /// Per replica, the sum over its measured intervals.
    pub totals: Vec<Tally>,
    /// Every completed window, in order of completion.
    pub windows: Vec<WindowRecord>,
    /// Completed windows per replica (the next window's index).
    window_counts: Vec<u64>,
    /// Every measured interval's sums, for the errors of the run averages.
    pub intervals: IntervalSeries,
    /// Per replica, the excess kurtosis of a velocity component at each
    /// interval end (the per-configuration estimate, finite-N bias included).
    pub velocity_kurtosis: Vec<Vec<f64>>,
    /// Per replica, the Sonine coefficient a₂ at each interval end (the
    /// same).
    pub velocity_a2: Vec<Vec<f64>>,
}

/// Everything a [`Recorder`] has accumulated, as data: what a checkpoint
/// saves so that a resumed run continues the same sums, windows, interval
/// series and velocity samples (the scene gives the rest back).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RecorderState {
    /// Replicas (more than the scene's after [`Recorder::pool`]).
    pub replicas: u32,
    /// Per replica, the sum over its measured intervals.
    pub totals: Vec<Tally>,
    /// Every completed window, in order of completion.
    pub windows: Vec<WindowRecord>,
    /// Completed windows per replica.
    pub window_counts: Vec<u64>,
    /// Every measured interval's sums.
    pub intervals: IntervalSeries,
    /// Per replica, the velocity kurtosis samples.
    pub velocity_kurtosis: Vec<Vec<f64>>,
    /// Per replica, the a₂ samples.
    pub velocity_a2: Vec<Vec<f64>>,
}

/// Standard errors of the run averages in [`Observables`] (same units), from
/// block averaging of the interval series (pooled over replicas); NaN where
/// there are too few intervals.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObservableErrors {
    /// Of the temperature (e0).
    pub temperature: f64,
    /// Of the drift energy (e0).
    pub drift_energy: f64,
    /// Of the collision frequency (1/t0).
    pub collision_frequency: f64,
    /// Of the virial pressure (e0/d²).
    pub pressure: f64,
    /// Of p/(nT).
    pub reduced_pressure: f64,
    /// Of the relative energy-balance residual.
    pub energy_balance_relative: f64,
    /// The fields above whose block errors reached no plateau (the error is
    /// then a lower bound: the run is short for its correlation time, or,
    /// for the drift energy without intruders, the series is a random walk
    /// and only the spread of many replicas measures it).
    pub without_plateau: Vec<&'static str>,
}

impl ObservableErrors {
    /// Whether the error of `field` reached its plateau.
    pub fn reliable(&self, field: &str) -> bool {
        !self.without_plateau.contains(&field)
    }
}

/// The observables of a run (reported units).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Observables {
    /// Measured simulated time per replica (t0).
    pub duration: f64,
    /// Time-averaged temperature in the centre-of-mass frame (e0).
    pub temperature: f64,
    /// Time-averaged kinetic energy of the centre-of-mass motion per grain (e0).
    pub drift_energy: f64,
    /// Collisions per grain per unit time (1/t0).
    pub collision_frequency: f64,
    /// Virial pressure, kinetic plus collisional (e0/d²), over the free area.
    pub pressure: f64,
    /// p/(n T).
    pub reduced_pressure: f64,
    /// Energy injected by kicks per grain per unit time (e0/t0).
    pub injection_rate: f64,
    /// Energy dissipated per grain per unit time (e0/t0).
    pub dissipation_rate: f64,
    /// Energy balance residual relative to the energy injected (or to the
    /// kinetic energy in an undriven run).
    pub energy_balance_relative: f64,
    /// F12 statistics over windows (e0/d), if there are two intruders and windows.
    pub force: Option<SeriesStats>,
    /// Statistics of the y analogue of F12 (e0/d).
    pub force_y: Option<SeriesStats>,
    /// Per intruder: statistics of the window force in x and y (e0/d).
    pub intruder_force: Vec<[SeriesStats; 2]>,
    /// Standard errors of the run averages above.
    pub stderr: ObservableErrors,
    /// Excess kurtosis ⟨c⁴⟩/⟨c²⟩² − 3 of one velocity component in the
    /// centre-of-mass frame (0 for a Maxwellian), the mean of the
    /// per-configuration estimates (their finite-N bias,
    /// [`velocity::KURTOSIS_BIAS`]/N, included), if any were taken.
    pub velocity_kurtosis: Option<SeriesStats>,
    /// The Sonine coefficient a₂ of the speeds in the same frame, likewise
    /// (bias [`velocity::A2_BIAS`]/N).
    pub velocity_a2: Option<SeriesStats>,
}

impl Recorder {
    /// A recorder for `scene`.
    pub fn new(scene: &Scene) -> Self {
        Recorder {
            grains: scene.grains,
            free_area: scene.free_area(),
            size: [scene.lx, scene.ly],
            units: scene.units,
            intruders: scene.intruders.clone(),
            replicas: scene.replicas,
            totals: Vec::new(),
            windows: Vec::new(),
            window_counts: Vec::new(),
            intervals: IntervalSeries::new(scene.replicas),
            velocity_kurtosis: Vec::new(),
            velocity_a2: Vec::new(),
        }
    }

    /// Its accumulated state, to save (see [`RecorderState`]).
    pub fn state(&self) -> RecorderState {
        RecorderState {
            replicas: self.replicas,
            totals: self.totals.clone(),
            windows: self.windows.clone(),
            window_counts: self.window_counts.clone(),
            intervals: self.intervals.clone(),
            velocity_kurtosis: self.velocity_kurtosis.clone(),
            velocity_a2: self.velocity_a2.clone(),
        }
    }

    /// A recorder for `scene` that continues from a saved state: it then
    /// computes exactly what the recorder that saved it would have.
    pub fn restored(scene: &Scene, state: RecorderState) -> Self {
        Recorder {
            replicas: state.replicas,
            totals: state.totals,
            windows: state.windows,
            window_counts: state.window_counts,
            intervals: state.intervals,
            velocity_kurtosis: state.velocity_kurtosis,
            velocity_a2: state.velocity_a2,
            ..Recorder::new(scene)
        }
    }

    /// The recorders of independent runs of one scene (seeds of the event
    /// engine, say) as the replicas of one run, in the given order.
    pub fn pool(parts: Vec<Recorder>) -> Recorder {
        let mut it = parts.into_iter();
        let mut out = it.next().expect("at least one recorder to pool");
        let mut series = vec![std::mem::replace(
            &mut out.intervals,
            IntervalSeries::new(1),
        )];
        for p in it {
            let offset = out.replicas;
            out.window_counts.resize(offset as usize, 0);
            out.window_counts.extend(p.window_counts);
            out.totals.extend(p.totals);
            out.windows.extend(p.windows.into_iter().map(|mut w| {
                w.replica += offset;
                w
            }));
            if !p.velocity_kurtosis.is_empty() {
                out.velocity_kurtosis.resize(offset as usize, Vec::new());
                out.velocity_kurtosis.extend(p.velocity_kurtosis);
                out.velocity_a2.resize(offset as usize, Vec::new());
                out.velocity_a2.extend(p.velocity_a2);
            }
            series.push(p.intervals);
            out.replicas += p.replicas;
        }
        out.intervals = IntervalSeries::concat(series);
        out
    }

    /// Adds one measured interval of replica `replica` to the series behind
    /// the errors (every interval the run advances, windows or not).
    pub fn sample(&mut self, replica: u32, tally: &Tally) {
        self.intervals.push(replica as usize, tally);
    }

    /// Adds a sample of replica `replica`'s grain velocities.
    pub fn sample_velocities(&mut self, replica: u32, velocities: &[Vec2]) {
        let r = replica as usize;
        if self.velocity_kurtosis.len() <= r {
            self.velocity_kurtosis.resize(r + 1, Vec::new());
            self.velocity_a2.resize(r + 1, Vec::new());
        }
        self.velocity_kurtosis[r].push(velocity::excess_kurtosis(velocities));
        self.velocity_a2[r].push(velocity::sonine_a2(velocities));
    }

    /// Adds an interval of replica `replica`; `is_window` says it is a whole
    /// force window (a trailing partial interval still counts in the totals).
    pub fn record(&mut self, replica: u32, tally: &Tally, is_window: bool) {
        let r = replica as usize;
        if self.totals.len() <= r {
            self.totals.resize_with(r + 1, || Tally {
                kinetic_start: f64::NAN,
                ..Default::default()
            });
        }
        if self.totals[r].kinetic_start.is_nan() {
            self.totals[r] = tally.clone();
        } else {
            self.totals[r].merge(tally);
        }
        if is_window {
            if self.window_counts.len() <= r {
                self.window_counts.resize(r + 1, 0);
            }
            let index = self.window_counts[r];
            self.window_counts[r] += 1;
            self.windows.push(self.window_record(replica, index, tally));
        }
    }

    fn window_record(&self, replica: u32, index: u64, t: &Tally) -> WindowRecord {
        let tau = t.duration;
        let f = self.units.force();
        let per: Vec<[f64; 2]> = t
            .intruder_momentum
            .iter()
            .map(|p| [p[0] / tau / f, p[1] / tau / f])
            .collect();
        let (fx, fy) = if per.len() >= 2 {
            // F12 = (P2 − P1)/(2τ): positive is repulsion (docs/model.md).
            (0.5 * (per[1][0] - per[0][0]), 0.5 * (per[1][1] - per[0][1]))
        } else {
            (f64::NAN, f64::NAN)
        };
        WindowRecord {
            replica,
            index,
            t_end: self.totals[replica as usize].duration / self.units.time,
            temperature: t.temperature(self.grains) / self.units.energy,
            force_x: fx,
            force_y: fy,
            intruder_force: per,
            collisions: t.collisions,
            wall_stress: wall::window_stress(&t.wall_impulse, &self.intruders, tau, self.units),
            plane_stress: plane::window_stress(&t.plane_momentum, self.size[1], tau, self.units),
        }
    }

    /// Per-replica series of a window quantity.
    fn series(&self, f: impl Fn(&WindowRecord) -> f64) -> Vec<Vec<f64>> {
        let mut out = vec![Vec::new(); self.replicas as usize];
        for w in &self.windows {
            out[w.replica as usize].push(f(w));
        }
        out
    }

    /// All replicas' totals pooled: sums of every quantity, kinetic
    /// energies included (so the pooled energy balance is the sum of each).
    pub fn total(&self) -> Tally {
        let mut p = Tally::start(self.intruders.len(), 0.0);
        for t in &self.totals {
            let (ks, ke) = (p.kinetic_start, p.kinetic_end);
            let dur = p.duration;
            p.merge(t);
            p.kinetic_start = ks + t.kinetic_start;
            p.kinetic_end = ke + t.kinetic_end;
            p.duration = dur + t.duration;
        }
        p
    }

    /// The run's observables so far.
    pub fn observables(&self) -> Observables {
        let total = self.total();
        let t = &total;
        let u = self.units;
        // Pooled sums over R replicas: N·R grains, each for the per-replica
        // duration (the pooled duration is R times it).
        let ng = self.grains as f64 * self.replicas as f64;
        // Nothing measured (a run stopped during equilibration): every
        // average is NaN, which summary.json writes as null, not 0.
        let dur = if t.duration > 0.0 {
            t.duration / self.replicas as f64
        } else {
            f64::NAN
        };
        // Replicas pool by summing their integrals; each has N grains.
        let temp_int = (t.kinetic_time_integral
            - 0.5 * t.momentum2_time_integral / self.grains as f64)
            / (ng * dur);
        let drift_int = 0.5 * t.momentum2_time_integral / self.grains as f64 / (ng * dur);
        // Virial pressure in 2D: p V = N T + (1/(2 t)) Σ r_ij·Δp_i
        // (Allen and Tildesley, Computer Simulation of Liquids, §2.4 and
        // §5.2 for hard bodies), V the area open to grains.
        let p_int =
            (ng * temp_int + t.virial / (2.0 * dur)) / (self.free_area * self.replicas as f64);
        let n = self.grains as f64 / self.free_area;
        let scale = if t.energy_injected > 0.0 {
            t.energy_injected
        } else {
            t.kinetic_start
                .abs()
                .max(t.kinetic_end.abs())
                .max(f64::MIN_POSITIVE)
        };
        let two = self.intruders.len() >= 2 && !self.windows.is_empty();
        let intruder_force = (0..self.intruders.len())
            .map(|k| {
                [
                    pooled_stats(&self.series(|w| w.intruder_force[k][0])),
                    pooled_stats(&self.series(|w| w.intruder_force[k][1])),
                ]
            })
            .collect();
        Observables {
            duration: t.duration / self.replicas as f64 / u.time,
            temperature: temp_int / u.energy,
            drift_energy: drift_int / u.energy,
            collision_frequency: 2.0 * t.collisions as f64 / (ng * dur) * u.time,
            pressure: p_int / u.energy,
            reduced_pressure: p_int / (n * temp_int),
            injection_rate: t.energy_injected / (ng * dur) / u.energy * u.time,
            dissipation_rate: t.energy_dissipated / (ng * dur) / u.energy * u.time,
            energy_balance_relative: t.energy_residual() / scale,
            force: two.then(|| pooled_stats(&self.series(|w| w.force_x))),
            force_y: two.then(|| pooled_stats(&self.series(|w| w.force_y))),
            intruder_force,
            stderr: self.errors(temp_int, scale / (ng * dur)),
            velocity_kurtosis: (!self.velocity_kurtosis.is_empty())
                .then(|| pooled_stats(&self.velocity_kurtosis)),
            velocity_a2: (!self.velocity_a2.is_empty()).then(|| pooled_stats(&self.velocity_a2)),
        }
    }

    /// Block-averaged errors of the run averages from the interval series,
    /// in reported units; `temperature` is the pooled temperature and
    /// `scale` the per-grain rate the energy residual is reported against.
    fn errors(&self, temperature: f64, scale: f64) -> ObservableErrors {
        let u = self.units;
        let n = self.grains as f64;
        let area = self.free_area;
        let dens = n / area;
        let temp = |s: &series::Sums| {
            (s.kinetic_time_integral - 0.5 * s.momentum2_time_integral / n) / (n * s.duration)
        };
        let stats = |f: &dyn Fn(&series::Sums) -> f64| pooled_stats(&self.intervals.map(f));
        let t = stats(&temp);
        let drift = stats(&|s| 0.5 * s.momentum2_time_integral / n / (n * s.duration));
        let nu = stats(&|s| 2.0 * s.collisions / (n * s.duration));
        let p = stats(&|s| (n * temp(s) + s.virial / (2.0 * s.duration)) / area);
        // p/(nT) as a ratio of run averages: its error from those of p and T
        // (first order; their covariance is left out, which overstates it).
        let p_mean = p.mean;
        let reduced = (p_mean / (dens * temperature))
            * ((p.stderr / p_mean).powi(2) + (t.stderr / temperature).powi(2)).sqrt();
        let res = stats(&|s| s.energy_residual / (n * s.duration));
        let without_plateau = [
            ("temperature", t.plateau),
            ("drift_energy", drift.plateau),
            ("collision_frequency", nu.plateau),
            ("pressure", p.plateau),
            ("reduced_pressure", p.plateau && t.plateau),
            ("energy_balance_relative", res.plateau),
        ]
        .iter()
        .filter(|f| !f.1)
        .map(|f| f.0)
        .collect();
        ObservableErrors {
            temperature: t.stderr / u.energy,
            drift_energy: drift.stderr / u.energy,
            collision_frequency: nu.stderr * u.time,
            pressure: p.stderr / u.energy,
            reduced_pressure: reduced,
            energy_balance_relative: res.stderr / scale,
            without_plateau,
        }
    }

    /// Per replica, the F12 of each window in order (e0/d).
    pub fn force_series(&self) -> Vec<Vec<f64>> {
        self.series(|w| w.force_x)
    }

    /// The intruders' wall stress profile over the windows (empty when the
    /// scene asks for none).
    pub fn wall_profile(&self) -> Vec<wall::WallBin> {
        wall::profile(&self.wall_series(), self.intruders.len())
    }

    /// Each intruder's push from the half of its wall facing its nearest
    /// neighbour and from the far half (empty without a wall profile or a
    /// second intruder; `observe::wall::WallHalves`), in e0/d.
    pub fn wall_halves(&self) -> Vec<wall::WallHalves> {
        wall::halves(&self.wall_series(), &self.intruders, self.size)
    }

    /// Per replica, each window's wall stress bins.
    fn wall_series(&self) -> Vec<Vec<&[f64]>> {
        self.bins_series(|w| &w.wall_stress)
    }

    /// P_xx through the midline and the edge by height, over the windows
    /// (empty when the scene asks for none).
    pub fn plane_profile(&self) -> Vec<plane::PlaneBin> {
        plane::profile(&self.bins_series(|w| &w.plane_stress), self.size[1])
    }

    /// F12 as the planes carry it, by part (`None` without plane bins).
    pub fn plane_force(&self) -> Option<plane::PlaneForce> {
        plane::force(&self.bins_series(|w| &w.plane_stress), self.size[1])
    }

    /// Per replica, each window's bins of one binned observable (windows
    /// without them left out).
    fn bins_series<'a>(
        &'a self,
        bins: impl Fn(&'a WindowRecord) -> &'a Vec<f64>,
    ) -> Vec<Vec<&'a [f64]>> {
        let mut per: Vec<Vec<&[f64]>> = vec![Vec::new(); self.replicas as usize];
        for w in self.windows.iter().filter(|w| !bins(w).is_empty()) {
            per[w.replica as usize].push(bins(w));
        }
        per
    }

    /// The F12 values of all windows (e0/d).
    pub fn force_samples(&self) -> Vec<f64> {
        self.windows
            .iter()
            .map(|w| w.force_x)
            .filter(|f| f.is_finite())
            .collect()
    }
}

/// An f64 that was written as null (JSON has no NaN or infinity: a mean
/// of no samples, the error of one window) reads back as NaN.
pub fn nan_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> std::result::Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}
