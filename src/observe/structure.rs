//! Measured structure factors of the grains' hydrodynamic fields, in the
//! normalisation of the theory (`src/theory/hydro.rs`, docs/model.md §6 and
//! §3): for each wavevector k = 2π(i/Lx, j/Ly) ≠ 0 of the periodic box with
//! |k| ≤ kmax, and each sample (an interval end of the measurement),
//!
//! - δn_k = Σ_i e^{−ik·r_i} (k ≠ 0: the mean density drops out);
//! - δT_k = (e_k − T_s δn_k)/n0 with e_k = Σ_i (m/2)|v_i − V|² e^{−ik·r_i},
//!   V the centre-of-mass velocity and T_s = Σ_i (m/2)|v_i − V|²/N the
//!   sample's temperature (the linearised kinetic-energy density
//!   δe = T0 δn + n0 δT, with the flow energy of second order);
//! - u_k = Σ_i (v_i − V) e^{−ik·r_i}/n0, split along k̂ (u_l) and across it
//!   (u_t, along k̂⊥ = (−k̂y, k̂x));
//!
//! and S_AB(k) = ⟨A_k B_k*⟩/V (real part), with V = A_free the grains' area
//! and n0 = N/V. Velocities are taken in the centre-of-mass frame, like the
//! run's temperature: the kicks make the centre of mass random-walk, and
//! V e^{−ik·r} summed would add |V|² S_nn. For the elastic gas these give
//! S_nn = n T/(∂p/∂n)_T at k → 0, S_nT = 0, S_TT = T²/n and
//! S_ll = S_tt = T/(m n), the theory's equilibrium limit.
//!
//! Only one wavevector of each ±k pair is sampled (δA_{−k} = δA_k*, so the
//! pair carries one value): the half plane j > 0, or j = 0 and i > 0.
//! Wavevectors of equal |k| form a shell; each sample's value of a shell is
//! the mean over its modes (and over replicas), and its error comes from
//! block averaging of those values over the run ([`BlockedSeries`]).

use serde::{Deserialize, Serialize};

use super::blocks::{SeriesStats, series_stats};
use crate::physics::Vec2;
use crate::physics::lattice::modes;
use crate::scene::Scene;

/// Most complete blocks a [`BlockedSeries`] keeps before it merges them in
/// pairs.
pub const MAX_BLOCKS: usize = 256;

/// A series kept as the means of consecutive blocks of equal length,
/// doubled (neighbours merged in pairs) whenever [`MAX_BLOCKS`] are full,
/// so that its memory stays bounded over any run. The stored block means
/// are the series' Flyvbjerg–Petersen level of that block length, so the
/// error analysis of [`series_stats`] on them continues the one of the full
/// series from that level on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BlockedSeries {
    /// Samples added.
    pub count: u64,
    /// Their sum.
    pub sum: f64,
    /// Samples per stored block.
    pub block: u64,
    /// Means of the complete blocks, in order.
    pub blocks: Vec<f64>,
    /// Sum and count of the block being filled.
    pub partial: (f64, u64),
}

impl Default for BlockedSeries {
    fn default() -> Self {
        BlockedSeries {
            count: 0,
            sum: 0.0,
            block: 1,
            blocks: Vec::new(),
            partial: (0.0, 0),
        }
    }
}

impl BlockedSeries {
    /// Adds a sample.
    pub fn push(&mut self, x: f64) {
        self.count += 1;
        self.sum += x;
        self.partial.0 += x;
        self.partial.1 += 1;
        if self.partial.1 == self.block {
            self.blocks.push(self.partial.0 / self.block as f64);
            self.partial = (0.0, 0);
            if self.blocks.len() == MAX_BLOCKS {
                self.blocks = self
                    .blocks
                    .chunks_exact(2)
                    .map(|p| 0.5 * (p[0] + p[1]))
                    .collect();
                self.block *= 2;
            }
        }
    }

    /// The mean of every sample, and the block-averaged standard error from
    /// the stored blocks (the block length in samples).
    pub fn stats(&self) -> SeriesStats {
        let mut s = series_stats(&self.blocks);
        s.count = self.count as usize;
        s.block *= self.block as usize;
        s.mean = if self.count > 0 {
            self.sum / self.count as f64
        } else {
            f64::NAN
        };
        s
    }
}

/// The five structure factors, in the order of [`StructureShell::values`].
pub const NAMES: [&str; 5] = ["S_nn", "S_nT", "S_TT", "S_ll", "S_tt"];

/// What a checkpoint keeps of the structure-factor sampling: per shell, the
/// blocked series of S_nn, S_nT, S_TT, S_ll, S_tt (internal units).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StructureState {
    /// Samples taken (interval ends; replicas averaged within each).
    pub samples: u64,
    /// Per shell, the five series.
    pub shells: Vec<[BlockedSeries; 5]>,
}

/// One shell of the measured structure factors (reported units: k in d⁻¹,
/// S_nn in d⁻², S_nT in e0, S_TT in e0² d², S_ll and S_tt in e0 d²/m).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StructureShell {
    /// |k| (d⁻¹).
    pub k: f64,
    /// Wavevectors in the shell (one of each ±k pair).
    pub modes: usize,
    /// S_nn, S_nT, S_TT, S_ll, S_tt: mean and block-averaged error.
    pub values: [SeriesStats; 5],
}

/// Samples the structure factors of a scene's grains.
#[derive(Debug, Clone)]
pub struct StructureSampler {
    lx: f64,
    ly: f64,
    /// The sampled wavevectors (i, j), by shell.
    modes: Vec<(i32, i32)>,
    /// Each shell's range in `modes`, and its |k| (d⁻¹).
    shells: Vec<(std::ops::Range<usize>, f64)>,
    /// V = A_free (d²).
    volume: f64,
    /// Reported energy unit in internal units.
    energy: f64,
    state: StructureState,
}

impl StructureSampler {
    /// A sampler of the wavevectors up to `kmax` (d⁻¹) of `scene`'s box.
    pub fn new(scene: &Scene, kmax: f64) -> Self {
        let modes = modes(scene.lx, scene.ly, kmax);
        let q =
            |&(i, j): &(i32, i32)| (i as f64 / scene.lx).powi(2) + (j as f64 / scene.ly).powi(2);
        let mut shells: Vec<(std::ops::Range<usize>, f64)> = Vec::new();
        for (m, mode) in modes.iter().enumerate() {
            let qm = q(mode);
            match shells.last_mut() {
                Some((r, q0)) if (qm - *q0).abs() <= 1e-9 * *q0 => r.end = m + 1,
                _ => shells.push((m..m + 1, qm)),
            }
        }
        let shells: Vec<(std::ops::Range<usize>, f64)> = shells
            .into_iter()
            .map(|(r, q)| (r, std::f64::consts::TAU * q.sqrt()))
            .collect();
        let state = StructureState {
            samples: 0,
            shells: vec![Default::default(); shells.len()],
        };
        StructureSampler {
            lx: scene.lx,
            ly: scene.ly,
            modes,
            shells,
            volume: scene.free_area(),
            energy: scene.units.energy,
            state,
        }
    }

    /// The sampler continuing from a saved state; `None` if the state does
    /// not fit this scene's shells.
    pub fn restored(scene: &Scene, kmax: f64, state: StructureState) -> Option<Self> {
        let mut s = Self::new(scene, kmax);
        (state.shells.len() == s.shells.len()).then(|| {
            s.state = state;
            s
        })
    }

    /// What a checkpoint saves.
    pub fn state(&self) -> &StructureState {
        &self.state
    }

    /// Wavevectors sampled (one of each ±k pair).
    pub fn mode_count(&self) -> usize {
        self.modes.len()
    }

    /// Adds one sample: each replica's grain positions (d) and velocities
    /// (internal units); the shells' values are averaged over replicas.
    pub fn sample(&mut self, positions: &[Vec<Vec2>], velocities: &[Vec<Vec2>]) {
        let replicas = positions.len().min(velocities.len());
        if replicas == 0 {
            return;
        }
        let mut shell_sums = vec![[0.0f64; 5]; self.shells.len()];
        for (pos, vel) in positions.iter().zip(velocities).take(replicas) {
            let per_mode = self.mode_values(pos, vel);
            for (sum, (range, _)) in shell_sums.iter_mut().zip(&self.shells) {
                for v in &per_mode[range.clone()] {
                    for (s, x) in sum.iter_mut().zip(v) {
                        *s += x;
                    }
                }
            }
        }
        for (series, (sum, (range, _))) in self
            .state
            .shells
            .iter_mut()
            .zip(shell_sums.iter().zip(&self.shells))
        {
            let w = 1.0 / (range.len() * replicas) as f64;
            for (s, x) in series.iter_mut().zip(sum) {
                s.push(x * w);
            }
        }
        self.state.samples += 1;
    }

    /// S_nn, S_nT, S_TT, S_ll, S_tt of each mode in one configuration
    /// (internal units).
    fn mode_values(&self, pos: &[Vec2], vel: &[Vec2]) -> Vec<[f64; 5]> {
        let n = pos.len().min(vel.len());
        if n == 0 {
            return vec![[0.0; 5]; self.modes.len()];
        }
        let vcm = vel[..n].iter().fold(Vec2::ZERO, |s, &v| s + v) * (1.0 / n as f64);
        let energy: Vec<f64> = vel[..n].iter().map(|&v| 0.5 * (v - vcm).norm2()).collect();
        let t_sample = energy.iter().sum::<f64>() / n as f64;
        let imax = self.modes.iter().map(|m| m.0.abs()).max().unwrap_or(0) as usize;
        let jmax = self.modes.iter().map(|m| m.1).max().unwrap_or(0) as usize;
        // Per mode: δn, e, gx, gy, each complex (re, im).
        let mut acc = vec![[0.0f64; 8]; self.modes.len()];
        let mut ex = vec![(0.0, 0.0); 2 * imax + 1];
        let mut ey = vec![(0.0, 0.0); jmax + 1];
        let tau = std::f64::consts::TAU;
        for g in 0..n {
            let (p, v, e) = (pos[g], vel[g] - vcm, energy[g]);
            // e^{−i 2π x/Lx} and e^{−i 2π y/Ly}, and their powers.
            let ax = (-(tau * p.x / self.lx)).sin_cos();
            let ay = (-(tau * p.y / self.ly)).sin_cos();
            let (ax, ay) = ((ax.1, ax.0), (ay.1, ay.0));
            ex[imax] = (1.0, 0.0);
            for i in 1..=imax {
                let w = cmul(ex[imax + i - 1], ax);
                ex[imax + i] = w;
                ex[imax - i] = (w.0, -w.1);
            }
            ey[0] = (1.0, 0.0);
            for j in 1..=jmax {
                ey[j] = cmul(ey[j - 1], ay);
            }
            for (a, &(i, j)) in acc.iter_mut().zip(&self.modes) {
                let w = cmul(ex[(imax as i32 + i) as usize], ey[j as usize]);
                a[0] += w.0;
                a[1] += w.1;
                a[2] += e * w.0;
                a[3] += e * w.1;
                a[4] += v.x * w.0;
                a[5] += v.x * w.1;
                a[6] += v.y * w.0;
                a[7] += v.y * w.1;
            }
        }
        let vol = self.volume;
        let n0 = n as f64 / vol;
        acc.iter()
            .zip(&self.modes)
            .map(|(a, &(i, j))| {
                let (kx, ky) = (i as f64 / self.lx, j as f64 / self.ly);
                let norm = (kx * kx + ky * ky).sqrt();
                let (hx, hy) = (kx / norm, ky / norm);
                let dn = (a[0], a[1]);
                let dt = ((a[2] - t_sample * a[0]) / n0, (a[3] - t_sample * a[1]) / n0);
                let l = ((hx * a[4] + hy * a[6]) / n0, (hx * a[5] + hy * a[7]) / n0);
                let t = ((-hy * a[4] + hx * a[6]) / n0, (-hy * a[5] + hx * a[7]) / n0);
                [
                    (dn.0 * dn.0 + dn.1 * dn.1) / vol,
                    (dn.0 * dt.0 + dn.1 * dt.1) / vol,
                    (dt.0 * dt.0 + dt.1 * dt.1) / vol,
                    (l.0 * l.0 + l.1 * l.1) / vol,
                    (t.0 * t.0 + t.1 * t.1) / vol,
                ]
            })
            .collect()
    }

    /// The shells' time-averaged structure factors with their errors, in
    /// reported units.
    pub fn results(&self) -> Vec<StructureShell> {
        let e = self.energy;
        // S_nn (d⁻²), S_nT (e0), S_TT (e0² d²), S_ll and S_tt (e0 d²/m).
        let scale = [1.0, 1.0 / e, 1.0 / (e * e), 1.0 / e, 1.0 / e];
        self.shells
            .iter()
            .zip(&self.state.shells)
            .map(|((range, k), series)| {
                let values = std::array::from_fn(|q| {
                    let mut s = series[q].stats();
                    s.mean *= scale[q];
                    s.std *= scale[q];
                    s.stderr *= scale[q];
                    s
                });
                StructureShell {
                    k: *k,
                    modes: range.len(),
                    values,
                }
            })
            .collect()
    }

    /// Samples taken.
    pub fn samples(&self) -> u64 {
        self.state.samples
    }
}

fn cmul(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The half plane holds one of each ±k pair: with its mirror images it
    /// is every lattice point of the disc but 0, counted by brute force.
    #[test]
    fn modes_are_half_of_the_disc() {
        for (lx, ly, kmax) in [(60.0, 60.0, 1.0), (30.0, 45.0, 2.5), (10.0, 10.0, 0.628)] {
            let m = modes(lx, ly, kmax);
            let tau = std::f64::consts::TAU;
            let mut all = 0;
            for i in -200i32..=200 {
                for j in -200i32..=200 {
                    let k = tau * ((i as f64 / lx).powi(2) + (j as f64 / ly).powi(2)).sqrt();
                    if (i, j) != (0, 0) && k <= kmax {
                        all += 1;
                    }
                }
            }
            assert_eq!(2 * m.len(), all, "{lx} {ly} {kmax}");
            assert!(m.iter().all(|&(i, j)| j > 0 || (j == 0 && i > 0)));
        }
    }

    /// The stored blocks are the Flyvbjerg–Petersen level of their length:
    /// the same means as pairing the full series, so the error analysis on
    /// them is that of the full series from that level on.
    #[test]
    fn blocked_series_keeps_the_block_level() {
        let x: Vec<f64> = (0..1000).map(|i| ((i * 7919) % 101) as f64).collect();
        let mut b = BlockedSeries::default();
        x.iter().for_each(|&v| b.push(v));
        assert_eq!(b.block, 4);
        assert_eq!(b.blocks.len(), 250);
        for (k, m) in b.blocks.iter().enumerate() {
            let direct = x[4 * k..4 * k + 4].iter().sum::<f64>() / 4.0;
            assert!((m - direct).abs() < 1e-12);
        }
        let s = b.stats();
        assert_eq!(s.count, 1000);
        assert!((s.mean - x.iter().sum::<f64>() / 1000.0).abs() < 1e-12);
    }
}
