//! The sampled solution: the grid's stochastic equations integrated in
//! time ([`super::langevin`]), moments read off the fields. The twin of
//! the adjoint solution that tests the walls; too noisy for the force
//! itself (docs/model.md, section 11).

use super::grid::Grid;
use super::langevin::{Coefficients, Integrator};
use super::{Cost, Settings, map_on_threads};
use crate::error::{Error, Result};
use crate::theory::hydro::{self, Hydrodynamics};

/// A mean and its standard error.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Estimate {
    /// Mean.
    pub mean: f64,
    /// Standard error.
    pub stderr: f64,
}

impl Estimate {
    /// Mean and standard error of independent values.
    pub fn of(values: &[f64]) -> Self {
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
        Estimate {
            mean,
            stderr: (var / n).sqrt(),
        }
    }

    /// The sum of this estimate and `other`, whose errors are independent:
    /// the means added, the errors in quadrature.
    pub fn plus(self, other: Estimate) -> Self {
        Estimate {
            mean: self.mean + other.mean,
            stderr: self.stderr.hypot(other.stderr),
        }
    }
}

/// What one batch of samples averaged.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Batch {
    /// h Σ sign δn² over the wall faces, right intruder minus left, halved.
    pub wall_nn: f64,
    /// The same of δn δT.
    pub wall_nt: f64,
    /// ⟨δn²⟩ over the fluid cells.
    pub cell_nn: f64,
    /// ⟨δn δT⟩ over the fluid cells.
    pub cell_nt: f64,
    /// |δn_k|²/V of the box's mode k = (2π/lx, 0), averaged with (0, 2π/ly).
    pub lowest_mode_nn: f64,
}

impl Batch {
    /// The fields in declaration order.
    fn values(&self) -> [f64; 5] {
        [
            self.wall_nn,
            self.wall_nt,
            self.cell_nn,
            self.cell_nt,
            self.lowest_mode_nn,
        ]
    }

    /// A batch from [`Batch::values`].
    fn from_values([wall_nn, wall_nt, cell_nn, cell_nt, lowest_mode_nn]: [f64; 5]) -> Self {
        Batch {
            wall_nn,
            wall_nt,
            cell_nn,
            cell_nt,
            lowest_mode_nn,
        }
    }
}

/// The batches of every replica of one grid, and the cost.
#[derive(Debug, Clone, PartialEq)]
pub struct Samples {
    /// Batch means, replica by replica.
    pub batches: Vec<Batch>,
    /// What it cost.
    pub cost: Cost,
}

/// The steps of a sampled solution: time step, equilibration, sampling
/// interval and samples per batch, checked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Schedule {
    /// Time step (t0).
    pub dt: f64,
    /// Steps of equilibration from rest.
    pub warm: usize,
    /// Steps between samples.
    pub every: usize,
    /// Samples in all, per replica.
    pub samples: usize,
    /// Samples per batch.
    pub per_batch: usize,
}

impl Schedule {
    /// The schedule of `settings` on `grid` for the coefficients `coef`.
    pub(super) fn of(
        hydro: &Hydrodynamics,
        grid: &Grid,
        coef: &Coefficients,
        settings: &Settings,
    ) -> Result<Self> {
        let dt = settings
            .time_step
            .unwrap_or_else(|| coef.stable_time_step(grid.h));
        let (lx, ly) = (grid.nx as f64 * grid.h, grid.ny as f64 * grid.h);
        let equilibration = settings
            .equilibration
            .unwrap_or_else(|| 4.0 * hydro::shear_relaxation_time(&hydro.state, lx.max(ly)));
        for (key, v) in [
            ("duration", settings.duration),
            ("sample_every", settings.sample_every),
            ("time_step", dt),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(Error::input(key, format!("must be in (0, ∞) t0, got {v}")));
            }
        }
        if settings.replicas == 0
            || settings.batches == 0
            || settings.replicas * settings.batches < 2
        {
            return Err(Error::input(
                "replicas",
                "replicas × batches must be at least 2 (the error needs two batches)",
            ));
        }
        let every = (settings.sample_every / dt).round().max(1.0) as usize;
        let samples = (settings.duration / (every as f64 * dt)).round() as usize;
        let per_batch = samples / settings.batches;
        if per_batch == 0 {
            return Err(Error::input(
                "duration",
                format!(
                    "{} t0 holds fewer samples than the {} batches",
                    settings.duration, settings.batches
                ),
            ));
        }
        Ok(Schedule {
            dt,
            warm: (equilibration / dt).round() as usize,
            every,
            samples,
            per_batch,
        })
    }
}

/// Runs `settings.replicas` replicas on `grid` for the box lx × ly.
pub fn simulate(hydro: &Hydrodynamics, grid: &Grid, settings: &Settings) -> Result<Samples> {
    let start = std::time::Instant::now();
    let coef = Coefficients::of(hydro, settings.wall);
    let Schedule {
        dt,
        warm,
        every,
        samples,
        per_batch,
    } = Schedule::of(hydro, grid, &coef, settings)?;
    let (lx, ly) = (grid.nx as f64 * grid.h, grid.ny as f64 * grid.h);
    let replica = |r: usize| -> Result<Vec<Batch>> {
        let mut it = Integrator::new(grid.clone(), coef, dt, settings.seed, r as u64);
        for _ in 0..warm {
            it.step();
        }
        let mut out = Vec::with_capacity(settings.batches);
        for _ in 0..settings.batches {
            let mut sum = [0.0; 5];
            for _ in 0..per_batch {
                for _ in 0..every {
                    it.step();
                }
                let b = sample(&it, lx, ly).values();
                sum.iter_mut().zip(b).for_each(|(s, v)| *s += v);
            }
            let mean = Batch::from_values(sum.map(|s| s / per_batch as f64));
            if ![mean.wall_nn, mean.cell_nn, mean.cell_nt]
                .iter()
                .all(|v| v.is_finite())
            {
                return Err(Error::Runtime(format!(
                    "the grid equations diverged at dt = {dt} t0, h = {} d: take a smaller time step",
                    grid.h
                )));
            }
            out.push(mean);
        }
        Ok(out)
    };
    let replicas: Vec<usize> = (0..settings.replicas).collect();
    let results = map_on_threads(settings.threads, &replicas, |_, &r| Some(replica(r)));
    let mut batches = Vec::new();
    for r in results.into_iter().flatten() {
        batches.extend(r?);
    }
    Ok(Samples {
        batches,
        cost: Cost {
            cells: grid.cells(),
            time_step: dt,
            steps: warm + samples * every,
            seconds: start.elapsed().as_secs_f64(),
        },
    })
}

/// One sample of the present fields.
fn sample(it: &Integrator, lx: f64, ly: f64) -> Batch {
    let g = &it.grid;
    let f = &it.fields;
    let mut b = Batch::default();
    for w in &g.walls {
        // Obstacle 1 is the right intruder; F12 = (F2 − F1)/2.
        let side = if w.obstacle == 1 { 0.5 } else { -0.5 };
        let x = side * w.sign as f64 * g.h;
        b.wall_nn += x * f.n[w.cell] * f.n[w.cell];
        b.wall_nt += x * f.n[w.cell] * f.t[w.cell];
    }
    let fluid = g.fluid_cells() as f64;
    let (mut cos_x, mut sin_x, mut cos_y, mut sin_y) = (0.0, 0.0, 0.0, 0.0);
    let (kx, ky) = (std::f64::consts::TAU / lx, std::f64::consts::TAU / ly);
    for c in 0..g.cells() {
        if g.is_fluid(c) {
            let n = f.n[c];
            b.cell_nn += n * n;
            b.cell_nt += n * f.t[c];
            let (x, y) = g.centre(c);
            let (s, co) = (kx * x).sin_cos();
            cos_x += n * co;
            sin_x += n * s;
            let (s, co) = (ky * y).sin_cos();
            cos_y += n * co;
            sin_y += n * s;
        }
    }
    b.cell_nn /= fluid;
    b.cell_nt /= fluid;
    let area = g.h * g.h;
    let v = lx * ly;
    b.lowest_mode_nn =
        0.5 * area * area * (cos_x * cos_x + sin_x * sin_x + cos_y * cos_y + sin_y * sin_y) / v;
    b
}
