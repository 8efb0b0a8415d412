//! The shape of the velocity distribution in local frames
//! (`observe.local_shape = [ℓ, …]`): the Sonine coefficient a₂ of the
//! velocities relative to the flow of square cells of side about ℓ, and
//! relative to the flow and in units of the temperature of those cells.
//! The homogeneous kinetic theory's a₂ (van Noije and Ernst, Granular
//! Matter 1, 57 (1998)) describes the distribution about the local flow at
//! the local temperature; the centre-of-mass frame of the whole box
//! (summary.json's `a2`) adds the flow and temperature fluctuations of
//! every mode, whose mixture of Maxwellians has a positive a₂ of its own
//! (docs/model.md, "The shape of the velocity distribution").
//!
//! Small cells remove the fluctuations but bias the estimate: a cell of
//! n grains loses its mean (and, normalised, its temperature) to the
//! estimate. The bias is calibrated at every sample by the same estimators
//! on Maxwellian velocities drawn at the same positions (so with the same
//! cell occupancies), and reported values are measured minus calibration.
//! The draws come from the counter-based generator keyed by the run's seed
//! and the sample's number, so a resumed run draws the same.
//!
//! Per cell with n ≥ 2 grains, c = v − ū_cell; over all such grains,
//! a₂(flow) = N Σ|c|⁴ / (2 (Σ|c|²)²) − 1 and, with w = |c|²/⟨|c|²⟩_cell,
//! a₂(local) = ⟨w²⟩/2 − 1.

use serde::{Deserialize, Serialize};

use super::blocks::{SeriesStats, series_stats};
use crate::physics::Vec2;
use crate::physics::rng::{Stream, Streams, box_muller, unit_open0};

/// The sampled series of one cell size: per configuration, the measured
/// and the Maxwellian (calibration) a₂ in both frames.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShapeSeries {
    /// Cell side asked for (d).
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub side: f64,
    /// Per configuration: [a₂ flow, Maxwellian a₂ flow, a₂ local,
    /// Maxwellian a₂ local].
    pub samples: Vec<[f64; 4]>,
}

/// What a checkpoint keeps of the local-shape sampler.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LocalShapeState {
    /// Configurations sampled (replicas counted apart); the calibration
    /// draws' counter.
    pub configurations: u64,
    /// One series per cell size.
    pub series: Vec<ShapeSeries>,
}

/// a₂ in local frames of several cell sizes.
#[derive(Debug, Clone)]
pub struct LocalShape {
    lx: f64,
    ly: f64,
    streams: Streams,
    state: LocalShapeState,
}

/// One cell size's result (a₂, measured minus calibration).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LocalA2 {
    /// Cell side asked for (d).
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub cell: f64,
    /// Mean grains per cell.
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub grains_per_cell: f64,
    /// a₂ about the cells' flow.
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub flow: f64,
    /// Its standard error (block-averaged over configurations).
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub flow_stderr: f64,
    /// The calibration subtracted (the estimator's mean on Maxwellian
    /// velocities at the same positions).
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub flow_bias: f64,
    /// a₂ about the cells' flow, in units of their temperature.
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub local: f64,
    /// Its standard error.
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub local_stderr: f64,
    /// The calibration subtracted.
    #[serde(deserialize_with = "crate::observe::nan_if_null")]
    pub local_bias: f64,
}

/// Stream index of the calibration draws (apart from the kicks' grains).
const CALIBRATION_STREAM: u32 = u32::MAX;

impl LocalShape {
    /// The sampler of a `lx` × `ly` box with cells of the `sides` (d),
    /// calibration draws keyed by `seed`.
    pub fn new(lx: f64, ly: f64, sides: &[f64], seed: u64) -> Self {
        LocalShape {
            lx,
            ly,
            streams: Streams::new(seed),
            state: LocalShapeState {
                configurations: 0,
                series: sides
                    .iter()
                    .map(|&side| ShapeSeries {
                        side,
                        samples: Vec::new(),
                    })
                    .collect(),
            },
        }
    }

    /// The sampler continuing from a saved state, if it fits `sides`.
    pub fn restored(
        lx: f64,
        ly: f64,
        sides: &[f64],
        seed: u64,
        state: LocalShapeState,
    ) -> Option<Self> {
        let fits = state.series.len() == sides.len()
            && state.series.iter().zip(sides).all(|(s, &l)| s.side == l);
        fits.then(|| LocalShape {
            state,
            ..LocalShape::new(lx, ly, sides, seed)
        })
    }

    /// What a checkpoint saves.
    pub fn state(&self) -> &LocalShapeState {
        &self.state
    }

    /// Cells per side for a cell of side about `side`.
    fn grid(&self, side: f64) -> (usize, usize) {
        let n = |l: f64| ((l / side).floor() as usize).max(1);
        (n(self.lx), n(self.ly))
    }

    /// Adds each replica's configuration (positions d, velocities).
    pub fn sample(&mut self, positions: &[Vec<Vec2>], velocities: &[Vec<Vec2>]) {
        for (p, v) in positions.iter().zip(velocities) {
            let k = self.state.configurations;
            self.state.configurations += 1;
            let maxwell: Vec<Vec2> = (0..v.len())
                .map(|i| {
                    let w = self.streams.draw(
                        Stream::Kick,
                        CALIBRATION_STREAM,
                        k * v.len() as u64 + i as u64,
                    );
                    let (x, y) = box_muller(unit_open0(w[0]), unit_open0(w[1]));
                    Vec2::new(x, y)
                })
                .collect();
            for s in 0..self.state.series.len() {
                let (nx, ny) = self.grid(self.state.series[s].side);
                let cells: Vec<usize> = p
                    .iter()
                    .map(|q| {
                        let cx = ((q.x / self.lx * nx as f64) as usize).min(nx - 1);
                        let cy = ((q.y / self.ly * ny as f64) as usize).min(ny - 1);
                        cy * nx + cx
                    })
                    .collect();
                let (f, l) = estimates(&cells, nx * ny, v);
                let (fm, lm) = estimates(&cells, nx * ny, &maxwell);
                self.state.series[s].samples.push([f, fm, l, lm]);
            }
        }
    }

    /// The results so far, one per cell size (NaN before any sample).
    pub fn results(&self, grains: usize) -> Vec<LocalA2> {
        self.state
            .series
            .iter()
            .map(|s| {
                let (nx, ny) = self.grid(s.side);
                let col = |k: usize| -> SeriesStats {
                    series_stats(&s.samples.iter().map(|x| x[k]).collect::<Vec<_>>())
                };
                let diff = |a: usize, b: usize| -> SeriesStats {
                    series_stats(&s.samples.iter().map(|x| x[a] - x[b]).collect::<Vec<_>>())
                };
                let (f, l) = (diff(0, 1), diff(2, 3));
                LocalA2 {
                    cell: s.side,
                    grains_per_cell: grains as f64 / (nx * ny) as f64,
                    flow: f.mean,
                    flow_stderr: f.stderr,
                    flow_bias: col(1).mean,
                    local: l.mean,
                    local_stderr: l.stderr,
                    local_bias: col(3).mean,
                }
            })
            .collect()
    }

    /// Configurations sampled.
    pub fn samples(&self) -> u64 {
        self.state.configurations
    }
}

/// a₂ about the cells' flow and in units of their temperature, over the
/// grains of cells with at least two (`cells[i]`: grain i's cell).
fn estimates(cells: &[usize], count: usize, v: &[Vec2]) -> (f64, f64) {
    let mut n = vec![0usize; count];
    let mut sum = vec![Vec2::ZERO; count];
    for (&c, &w) in cells.iter().zip(v) {
        n[c] += 1;
        sum[c] += w;
    }
    let mean: Vec<Vec2> = sum
        .iter()
        .zip(&n)
        .map(|(&s, &k)| s * (1.0 / k.max(1) as f64))
        .collect();
    let mut c2_cell = vec![0.0; count];
    for (&c, &w) in cells.iter().zip(v) {
        c2_cell[c] += (w - mean[c]).norm2();
    }
    let (mut grains, mut m2, mut m4, mut w2) = (0.0, 0.0, 0.0, 0.0);
    for (&c, &w) in cells.iter().zip(v) {
        if n[c] < 2 {
            continue;
        }
        let c2 = (w - mean[c]).norm2();
        grains += 1.0;
        m2 += c2;
        m4 += c2 * c2;
        let x = c2 / (c2_cell[c] / n[c] as f64);
        w2 += x * x;
    }
    (
        grains * m4 / (2.0 * m2 * m2) - 1.0,
        w2 / (2.0 * grains) - 1.0,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Maxwellian velocities at random positions: the calibrated estimates
    /// are zero within 4 standard errors in both frames at every cell size
    /// (the calibration removes the small-cell bias, which at cells of 4
    /// grains is large: −1/4 and more); an a₂ put in by hand (velocities
    /// all of one speed: a₂ = −1/2) is found in the flow frame of large
    /// cells.
    #[test]
    fn calibrated_a2_of_maxwellian_velocities_is_zero() {
        let s = Streams::new(99);
        let n = 400;
        let frames = 300;
        let mut shape = LocalShape::new(20.0, 20.0, &[1.0, 2.0, 5.0, 20.0], 7);
        for f in 0..frames {
            let (mut p, mut v) = (Vec::new(), Vec::new());
            for i in 0..n {
                let w = s.draw(Stream::StepKick, i, f);
                p.push(Vec2::new(
                    20.0 * unit_open0(w[0]) - 1e-9,
                    20.0 * unit_open0(w[1]) - 1e-9,
                ));
                let (x, y) = box_muller(unit_open0(w[2]), unit_open0(w[3]));
                v.push(Vec2::new(1.5 * x + 0.2, 1.5 * y));
            }
            shape.sample(&[p], &[v]);
        }
        let r = shape.results(n as usize);
        for x in &r {
            assert!(x.flow.abs() < 4.0 * x.flow_stderr, "{x:?}");
            assert!(x.local.abs() < 4.0 * x.local_stderr, "{x:?}");
        }
        assert!(r[0].local_bias < -0.25, "{:?}", r[0]);
        let mut ring = LocalShape::new(20.0, 20.0, &[20.0], 7);
        let p: Vec<Vec2> = (0..n).map(|i| Vec2::new(i as f64 / 20.0, 10.0)).collect();
        let v: Vec<Vec2> = (0..n)
            .map(|i| {
                let t = i as f64 * 0.7;
                Vec2::new(t.cos(), t.sin())
            })
            .collect();
        ring.sample(&[p], &[v]);
        let a = ring.state.series[0].samples[0][0];
        assert!((a + 0.5).abs() < 0.01, "{a}");
    }
}
