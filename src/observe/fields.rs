//! Coarse-grained field maps averaged over a run: the box cut into nx × ny
//! equal cells, and at each sample (every interval end of the measurement)
//! each grain's count, velocity and kinetic energy added to its cell.
//! Velocities are taken in the sample's centre-of-mass frame, like the
//! run's temperature (docs/model.md §3). Over the run, per cell,
//!
//! - density n = ⟨N_cell⟩ / (A_cell f_free), f_free the fraction of the
//!   cell that grain centres can reach (outside the discs of radius
//!   (D + d)/2 about the intruders): the number density of grain centres
//!   where they can be, so that a cell cut by an intruder's edge is not
//!   thinned by the part no grain can enter;
//! - flow u = Σ (v − V) / Σ 1 over the grains the cell held;
//! - temperature T = Σ m|v − V|²/2 / Σ 1 − m|u|²/2: the mean kinetic energy
//!   per grain in the cell's own frame (two degrees of freedom, T/2 each);
//! - kinetic stress P_ij = n m (⟨w_i w_j⟩ − u_i u_j), w = v − V: the
//!   momentum the grains carry across a line per unit length and time, in
//!   the cell's frame, so (P_xx + P_yy)/2 = n T. Its anisotropy is what a
//!   wall's Knudsen layer leaves (docs/model.md §11); the collisional part
//!   of the stress is not in it.
//!
//! Cells entirely inside intruders, or that no grain ever visited, have no
//! value (NaN).

use serde::{Deserialize, Serialize};

use crate::physics::Vec2;
use crate::physics::lattice::min_image_x;
use crate::scene::{Intruder, Scene};

/// What a checkpoint keeps of the field maps: the sums per cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FieldSums {
    /// Configurations summed (each replica's sample counts once).
    pub samples: u64,
    /// Per cell (row by row from y = 0, x fastest): grains, Σ vx, Σ vy and
    /// Σ |v|²/2 (internal units, centre-of-mass frame).
    pub cells: Vec<[f64; 4]>,
    /// Per cell: Σ vx², Σ vy² and Σ vx vy (the same frame and units).
    pub stress: Vec<[f64; 3]>,
}

/// One cell of the maps (reported units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FieldCell {
    /// Column (x) and row (y) of the cell.
    pub ix: usize,
    /// Row.
    pub iy: usize,
    /// Centre (d).
    pub x: f64,
    /// Centre (d).
    pub y: f64,
    /// Fraction of the cell grain centres can reach (outside the discs of
    /// radius (D + d)/2 about the intruders).
    pub free_fraction: f64,
    /// Mean number of grain centres in the cell.
    pub grains: f64,
    /// Number density over the cell's free area (d⁻²).
    pub density: f64,
    /// Temperature (e0).
    pub temperature: f64,
    /// Flow velocity x (√(e0/m)).
    pub ux: f64,
    /// Flow velocity y (√(e0/m)).
    pub uy: f64,
    /// Kinetic stress P_xx in the cell's frame (e0/d²).
    pub pxx: f64,
    /// Kinetic stress P_yy (e0/d²).
    pub pyy: f64,
    /// Kinetic stress P_xy (e0/d²).
    pub pxy: f64,
}

/// Accumulates the field maps of a scene.
#[derive(Debug, Clone)]
pub struct FieldMaps {
    nx: usize,
    ny: usize,
    lx: f64,
    ly: f64,
    intruders: Vec<Intruder>,
    energy: f64,
    sums: FieldSums,
}

impl FieldMaps {
    /// Empty maps of `grid` = [nx, ny] cells over `scene`'s box.
    pub fn new(scene: &Scene, grid: [usize; 2]) -> Self {
        FieldMaps {
            nx: grid[0],
            ny: grid[1],
            lx: scene.lx,
            ly: scene.ly,
            intruders: scene.intruders.clone(),
            energy: scene.units.energy,
            sums: FieldSums {
                samples: 0,
                cells: vec![[0.0; 4]; grid[0] * grid[1]],
                stress: vec![[0.0; 3]; grid[0] * grid[1]],
            },
        }
    }

    /// The maps continuing from saved sums; `None` if they do not fit the grid.
    pub fn restored(scene: &Scene, grid: [usize; 2], sums: FieldSums) -> Option<Self> {
        let mut m = Self::new(scene, grid);
        (sums.cells.len() == m.sums.cells.len() && sums.stress.len() == m.sums.cells.len()).then(
            || {
                m.sums = sums;
                m
            },
        )
    }

    /// What a checkpoint saves.
    pub fn sums(&self) -> &FieldSums {
        &self.sums
    }

    /// The grid [nx, ny].
    pub fn grid(&self) -> [usize; 2] {
        [self.nx, self.ny]
    }

    /// The box (d).
    pub fn size(&self) -> [f64; 2] {
        [self.lx, self.ly]
    }

    /// The intruders (drawn on the maps).
    pub fn intruders(&self) -> &[Intruder] {
        &self.intruders
    }

    /// The cell holding a point of the box.
    fn cell(&self, p: Vec2) -> usize {
        let ix = ((p.x / self.lx * self.nx as f64).floor().max(0.0) as usize).min(self.nx - 1);
        let iy = ((p.y / self.ly * self.ny as f64).floor().max(0.0) as usize).min(self.ny - 1);
        iy * self.nx + ix
    }

    /// Adds one sample of each replica's grain positions (d) and velocities
    /// (internal units).
    pub fn sample(&mut self, positions: &[Vec<Vec2>], velocities: &[Vec<Vec2>]) {
        for (pos, vel) in positions.iter().zip(velocities) {
            let n = pos.len().min(vel.len());
            if n == 0 {
                continue;
            }
            let vcm = vel[..n].iter().fold(Vec2::ZERO, |s, &v| s + v) * (1.0 / n as f64);
            for (&p, &v) in pos[..n].iter().zip(&vel[..n]) {
                let c = self.cell(p);
                let w = v - vcm;
                let s = &mut self.sums.cells[c];
                s[0] += 1.0;
                s[1] += w.x;
                s[2] += w.y;
                s[3] += 0.5 * w.norm2();
                let q = &mut self.sums.stress[c];
                q[0] += w.x * w.x;
                q[1] += w.y * w.y;
                q[2] += w.x * w.y;
            }
            self.sums.samples += 1;
        }
    }

    /// Fraction of cell (ix, iy) that grain centres can reach, outside the
    /// discs of radius (D + d)/2 about the intruders, from 16 × 16 points
    /// (exactly 1 for cells no such disc reaches).
    pub fn free_fraction(&self, ix: usize, iy: usize) -> f64 {
        let (wx, wy) = (self.lx / self.nx as f64, self.ly / self.ny as f64);
        let (cx, cy) = ((ix as f64 + 0.5) * wx, (iy as f64 + 0.5) * wy);
        let half_diag = 0.5 * (wx * wx + wy * wy).sqrt();
        let near: Vec<&Intruder> = self
            .intruders
            .iter()
            .filter(|i| {
                let dx = min_image_x(cx - i.x, self.lx);
                let dy = min_image_x(cy - i.y, self.ly);
                (dx * dx + dy * dy).sqrt() < 0.5 * (i.diameter + 1.0) + half_diag
            })
            .collect();
        if near.is_empty() {
            return 1.0;
        }
        const SUB: usize = 16;
        let mut free = 0;
        for a in 0..SUB {
            for b in 0..SUB {
                let x = (ix as f64 + (a as f64 + 0.5) / SUB as f64) * wx;
                let y = (iy as f64 + (b as f64 + 0.5) / SUB as f64) * wy;
                let inside = near.iter().any(|i| {
                    let dx = min_image_x(x - i.x, self.lx);
                    let dy = min_image_x(y - i.y, self.ly);
                    dx * dx + dy * dy < 0.25 * (i.diameter + 1.0) * (i.diameter + 1.0)
                });
                if !inside {
                    free += 1;
                }
            }
        }
        free as f64 / (SUB * SUB) as f64
    }

    /// The maps so far, cell by cell (rows from y = 0, x fastest), in
    /// reported units.
    pub fn results(&self) -> Vec<FieldCell> {
        let (wx, wy) = (self.lx / self.nx as f64, self.ly / self.ny as f64);
        let speed = self.energy.sqrt();
        let samples = self.sums.samples as f64;
        let mut out = Vec::with_capacity(self.nx * self.ny);
        for iy in 0..self.ny {
            for ix in 0..self.nx {
                let s = &self.sums.cells[iy * self.nx + ix];
                let free = self.free_fraction(ix, iy);
                let grains = s[0] / samples;
                let density = if free > 0.0 && samples > 0.0 {
                    grains / (wx * wy * free)
                } else {
                    f64::NAN
                };
                let (ux, uy, temperature) = if s[0] > 0.0 {
                    let (ux, uy) = (s[1] / s[0], s[2] / s[0]);
                    (ux, uy, s[3] / s[0] - 0.5 * (ux * ux + uy * uy))
                } else {
                    (f64::NAN, f64::NAN, f64::NAN)
                };
                // n m (⟨w_i w_j⟩ − u_i u_j), NaN where no grain was.
                let q = &self.sums.stress[iy * self.nx + ix];
                let kinetic = |sum: f64, ui: f64, uj: f64| {
                    if s[0] > 0.0 {
                        density * (sum / s[0] - ui * uj) / self.energy
                    } else {
                        f64::NAN
                    }
                };
                out.push(FieldCell {
                    ix,
                    iy,
                    x: (ix as f64 + 0.5) * wx,
                    y: (iy as f64 + 0.5) * wy,
                    free_fraction: free,
                    grains,
                    density,
                    temperature: temperature / self.energy,
                    ux: ux / speed,
                    uy: uy / speed,
                    pxx: kinetic(q[0], ux, ux),
                    pyy: kinetic(q[1], uy, uy),
                    pxy: kinetic(q[2], ux, uy),
                });
            }
        }
        out
    }

    /// Configurations summed.
    pub fn samples(&self) -> u64 {
        self.sums.samples
    }
}
