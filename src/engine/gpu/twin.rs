//! The CPU twin of each GPU kernel: the same f32 arithmetic in the same
//! order, used by the tests. Integer kernels (Philox, cell list,
//! accumulation) must agree with the GPU bit for bit; floating-point kernels
//! agree to rounding (the GPU may fuse multiply-adds and its log, sin, cos
//! and sqrt differ in the last bits).
//!
//! The twins follow the plain sequence of a step ([`step`]: kicks, cell
//! list, two rounds of [`search`] and [`resolve`], [`finish`],
//! [`momentum`]); the fused kernels are compositions of them:
//! shaders/bin.wgsl is [`kick`] and [`cell_list`] ([`bin`]),
//! shaders/search1.wgsl and search2.wgsl are [`search`] from the state and
//! from round 1's lines (search 2 skips grains whose answer cannot have
//! changed, with the same result), shaders/resolve1.wgsl is [`resolve`]
//! (and the previous step's [`momentum`]), and shaders/finish.wgsl is
//! [`end_step`]: round 2's [`resolve`], [`finish`], and the next step's
//! [`kick`] and [`cell_list`].

use super::CellList;
use super::layout::*;
use crate::physics::rng::philox4x32_10;

/// The uniform in (0, 1] of shaders/philox.wgsl `unit24`.
pub fn unit24(w: u32) -> f32 {
    ((w >> 8) as f32 + 1.0) * (1.0 / 16_777_216.0)
}

/// Box–Muller in f32, as shaders/philox.wgsl.
pub fn box_muller(u1: f32, u2: f32) -> [f32; 2] {
    let r = (-2.0 * u1.ln()).sqrt();
    let a = 6.283_185_5 * u2;
    [r * a.cos(), r * a.sin()]
}

/// round(x·2³²) as shaders/accum.wgsl `to_fixed` computes it (exact).
pub fn to_fixed(x: f32) -> i64 {
    (x as f64 * FIXED_SCALE).round_ties_even() as i64
}

/// Minimum image, as shaders/common.wgsl.
pub fn min_image(p: &Params, d: [f32; 2]) -> [f32; 2] {
    [
        d[0] - p.lx * (d[0] / p.lx).round_ties_even(),
        d[1] - p.ly * (d[1] / p.ly).round_ties_even(),
    ]
}

/// Cell coordinates, as shaders/common.wgsl.
pub fn cell_coords(p: &Params, x: [f32; 2]) -> (u32, u32) {
    let cx = ((x[0] * p.cell_x).max(0.0) as u32).min(p.nx - 1);
    let cy = ((x[1] * p.cell_y).max(0.0) as u32).min(p.ny - 1);
    (cx, cy)
}

fn dot(a: [f32; 2], b: [f32; 2]) -> f32 {
    a[0] * b[0] + a[1] * b[1]
}

/// The accumulators of all replicas, as exact integers (`[r][q]`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Accumulators {
    /// Quantities per replica.
    pub quantities: usize,
    /// Values, `r * quantities + q`.
    pub values: Vec<i128>,
}

impl Accumulators {
    /// Zeroed accumulators.
    pub fn new(replicas: usize, quantities: usize) -> Self {
        Accumulators {
            quantities,
            values: vec![0; replicas * quantities],
        }
    }

    /// Adds a fixed-point real.
    pub fn fixed(&mut self, r: usize, q: usize, x: f32) {
        self.values[r * self.quantities + q] += to_fixed(x) as i128;
    }

    /// Adds a count.
    pub fn count(&mut self, r: usize, q: usize, n: u32) {
        self.values[r * self.quantities + q] += n as i128;
    }
}

/// What a scene switches on in the kernels (the override constants).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwinConfig {
    /// Intruders.
    pub intruders: usize,
    /// α = 1.
    pub elastic: bool,
    /// White-noise bath.
    pub white: bool,
    /// The total momentum can change (a bath or intruders).
    pub momentum: bool,
}

/// shaders/kick.wgsl for every grain at step `step`.
pub fn kick(
    p: &Params,
    su: &StepUniform,
    cfg: &TwinConfig,
    step: u64,
    grains: &mut [Grain],
    acc: &mut Accumulators,
) {
    for (g, s) in grains.iter_mut().enumerate() {
        let w = philox4x32_10(
            [2, g as u32, step as u32, (step >> 32) as u32],
            [p.key0, p.key1],
        );
        let kicks = if cfg.white {
            1
        } else {
            poisson_count(su, unit24(w[0]))
        };
        if kicks > 0 {
            let b = box_muller(unit24(w[2]), unit24(w[3]));
            let sigma = su.kick_sigma * (kicks as f32).sqrt();
            let dv = [sigma * b[0], sigma * b[1]];
            let v = [s[2], s[3]];
            s[2] = v[0] + dv[0];
            s[3] = v[1] + dv[1];
            let r = g / p.grains as usize;
            acc.fixed(r, Q_INJECTED, dot(v, dv) + 0.5 * dot(dv, dv));
            acc.count(r, Q_KICKS, kicks);
        }
    }
}

/// Kicks in a step for the uniform `u`, as shaders/kick.wgsl `poisson_count`.
pub fn poisson_count(su: &StepUniform, u: f32) -> u32 {
    let mut k = 0u32;
    let mut survival = su.kick_prob;
    let mut term = 1.0 - su.kick_prob;
    while u <= survival && k < MAX_KICKS {
        k += 1;
        term = term * su.kick_mean / k as f32;
        survival -= term;
    }
    k
}

/// The cell list the bin and finish kernels build (as
/// [`super::GpuEngine::read_cells`] orders it): grains by cell, ascending
/// index within a cell.
pub fn cell_list(p: &Params, grains: &[Grain]) -> CellList {
    let tc = p.total_cells as usize;
    let mut len = vec![0u32; tc];
    let cell: Vec<usize> = grains
        .iter()
        .enumerate()
        .map(|(g, s)| {
            let r = g / p.grains as usize;
            let (cx, cy) = cell_coords(p, [s[0], s[1]]);
            r * p.cells as usize + (cy * p.nx + cx) as usize
        })
        .collect();
    for &c in &cell {
        len[c] += 1;
    }
    let mut start = vec![0u32; tc];
    let mut run = 0u32;
    for c in 0..tc {
        start[c] = run;
        run += len[c];
    }
    let mut fill = start.clone();
    let mut sorted = vec![0u32; grains.len()];
    for (g, &c) in cell.iter().enumerate() {
        sorted[fill[c] as usize] = g as u32;
        fill[c] += 1;
    }
    CellList { start, len, sorted }
}

/// Partner id meaning "no contact in this step" (shaders/contacts.wgsl).
pub const NO_PARTNER: u32 = u32::MAX;
/// Flag marking an intruder as partner (shaders/contacts.wgsl).
pub const INTRUDER_FLAG: u32 = 0x8000_0000;

/// Contact time of shaders/contacts.wgsl, or a negative value.
fn contact_time(r: [f32; 2], v: [f32; 2], sigma2: f32, limit: f32) -> f32 {
    let b = dot(r, v);
    if b >= 0.0 {
        return -1.0;
    }
    let c = dot(r, r) - sigma2;
    if c <= 0.0 {
        return 0.0;
    }
    let disc = b * b - dot(v, v) * c;
    if disc <= 0.0 {
        return -1.0;
    }
    let t = c / (-b + disc.sqrt());
    if t >= limit { -1.0 } else { t }
}

fn restitution(p: &Params, cfg: &TwinConfig, speed: f32) -> (f32, u32) {
    if !cfg.elastic && speed < p.collapse {
        (1.0, 1)
    } else {
        (p.alpha, 0)
    }
}

/// Round 1's lines: each grain's state, local times 0.
pub fn start_trajectories(state: &[Grain]) -> (Vec<Grain>, Vec<f32>) {
    (state.to_vec(), vec![0.0; state.len()])
}

/// shaders/search1.wgsl (from the state) and search2.wgsl (from round 1's
/// lines): each grain's earliest contact (time bits, partner).
#[allow(clippy::too_many_arguments)]
pub fn search(
    p: &Params,
    su: &StepUniform,
    intruder_discs: &IntruderDiscs,
    cfg: &TwinConfig,
    cells: &CellList,
    state: &[Grain],
    traj: &[Grain],
    tloc: &[f32],
) -> Vec<[u32; 2]> {
    let h = su.h;
    (0..traj.len())
        .map(|g| {
            let r = g / p.grains as usize;
            let me = traj[g];
            let ti = tloc[g];
            let (mut best_t, mut best) = (h, NO_PARTNER);
            let (cx0, cy0) = cell_coords(p, [state[g][0], state[g][1]]);
            for oy in 0..3u32 {
                let cy = (cy0 + p.ny + oy - 1) % p.ny;
                for ox in 0..3u32 {
                    let cx = (cx0 + p.nx + ox - 1) % p.nx;
                    let c = r * p.cells as usize + (cy * p.nx + cx) as usize;
                    let begin = cells.start[c] as usize;
                    for &j in &cells.sorted[begin..begin + cells.len[c] as usize] {
                        if j as usize == g {
                            continue;
                        }
                        let other = traj[j as usize];
                        let first = (g as u32) < j;
                        let (a, b) = if first { (me, other) } else { (other, me) };
                        let t0 = ti.max(tloc[j as usize]);
                        let vv = [a[2] - b[2], a[3] - b[3]];
                        let m = min_image(p, [a[0] - b[0], a[1] - b[1]]);
                        let rr = [m[0] + vv[0] * t0, m[1] + vv[1] * t0];
                        let tau = contact_time(rr, vv, 1.0, h - t0);
                        if tau < 0.0 {
                            continue;
                        }
                        let tc = t0 + tau;
                        if tc < best_t || (tc == best_t && j < best) {
                            best_t = tc;
                            best = j;
                        }
                    }
                }
            }
            for (m, w) in intruder_discs.w.iter().enumerate().take(cfg.intruders) {
                let d = min_image(p, [me[0] - w[0], me[1] - w[1]]);
                let rr = [d[0] + me[2] * ti, d[1] + me[3] * ti];
                let tau = contact_time(rr, [me[2], me[3]], w[3], h - ti);
                if tau < 0.0 {
                    continue;
                }
                let tc = ti + tau;
                let id = INTRUDER_FLAG | m as u32;
                if tc < best_t || (tc == best_t && id < best) {
                    best_t = tc;
                    best = id;
                }
            }
            [best_t.to_bits(), best]
        })
        .collect()
}

/// shaders/resolve1.wgsl, and round 2 of shaders/finish.wgsl: mutual
/// earliest contacts and intruder contacts
/// resolved; returns the new trajectories and updates the local times.
pub fn resolve(
    p: &Params,
    intruder_discs: &IntruderDiscs,
    cfg: &TwinConfig,
    traj: &[Grain],
    tloc: &mut [f32],
    earliest: &[[u32; 2]],
    acc: &mut Accumulators,
) -> Vec<Grain> {
    let mut out = traj.to_vec();
    for g in 0..traj.len() {
        let r = g / p.grains as usize;
        let me = traj[g];
        let [tb, partner] = earliest[g];
        let tc = f32::from_bits(tb);
        if partner == NO_PARTNER {
            continue;
        }
        if partner & INTRUDER_FLAG != 0 {
            let m = (partner & 0xFF) as usize;
            let w = intruder_discs.w[m];
            let d = min_image(p, [me[0] - w[0], me[1] - w[1]]);
            let rc = [d[0] + me[2] * tc, d[1] + me[3] * tc];
            let len = dot(rc, rc).sqrt();
            let n = [rc[0] / len, rc[1] / len];
            let vn = dot([me[2], me[3]], n);
            if vn < 0.0 {
                let (e, guarded) = restitution(p, cfg, -vn);
                let j = -(1.0 + e) * vn;
                let imp = [j * n[0], j * n[1]];
                out[g] = [
                    me[0] - imp[0] * tc,
                    me[1] - imp[1] * tc,
                    me[2] + imp[0],
                    me[3] + imp[1],
                ];
                tloc[g] = tc;
                acc.count(r, Q_INTRUDER_HITS, 1);
                acc.fixed(r, Q_MOMENTUM + 2 * m, -imp[0]);
                acc.fixed(r, Q_MOMENTUM + 2 * m + 1, -imp[1]);
                if !cfg.elastic {
                    let lost = 0.5 * (1.0 - e * e) * vn * vn;
                    acc.fixed(r, Q_DISSIPATED, lost);
                    acc.fixed(r, Q_KE_INTEGRAL, lost * tc);
                    acc.count(r, Q_GUARDED, guarded);
                }
            }
        } else if earliest[partner as usize][1] == g as u32 {
            let other = traj[partner as usize];
            let first = (g as u32) < partner;
            let (a, b) = if first { (me, other) } else { (other, me) };
            let vv = [a[2] - b[2], a[3] - b[3]];
            let m = min_image(p, [a[0] - b[0], a[1] - b[1]]);
            let rc = [m[0] + vv[0] * tc, m[1] + vv[1] * tc];
            let dist = dot(rc, rc).sqrt();
            let n = [rc[0] / dist, rc[1] / dist];
            let vn = dot(vv, n);
            if vn < 0.0 {
                let (e, guarded) = restitution(p, cfg, -vn);
                let jn = -0.5 * (1.0 + e) * vn;
                let s = if first { jn } else { -jn };
                let imp = [s * n[0], s * n[1]];
                out[g] = [
                    me[0] - imp[0] * tc,
                    me[1] - imp[1] * tc,
                    me[2] + imp[0],
                    me[3] + imp[1],
                ];
                tloc[g] = tc;
                if first {
                    acc.count(r, Q_COLLISIONS, 1);
                    acc.fixed(r, Q_VIRIAL, dist * jn);
                    acc.fixed(r, Q_NORMAL_SPEED2, vn * vn);
                    if !cfg.elastic {
                        let lost = 0.25 * (1.0 - e * e) * vn * vn;
                        acc.fixed(r, Q_DISSIPATED, lost);
                        acc.fixed(r, Q_KE_INTEGRAL, lost * tc);
                        acc.count(r, Q_GUARDED, guarded);
                        acc.fixed(r, Q_GUARDED_SPEED2, guarded as f32 * vn * vn);
                    }
                }
            }
        }
    }
    out
}

/// The end of a step in shaders/finish.wgsl; returns the number of grains
/// faster than skin/dt.
pub fn finish(
    p: &Params,
    su: &StepUniform,
    cfg: &TwinConfig,
    state: &mut [Grain],
    traj: &[Grain],
    acc: &mut Accumulators,
    last: bool,
) -> u32 {
    let h = su.h;
    let l = [p.lx, p.ly];
    let mut too_fast = 0;
    for (g, (s, t)) in state.iter_mut().zip(traj).enumerate() {
        let r = g / p.grains as usize;
        let v = [t[2], t[3]];
        for k in 0..2 {
            let mut x = t[k] + v[k] * h;
            x -= l[k] * (x / l[k]).floor();
            if x >= l[k] {
                x -= l[k];
            }
            s[k] = x;
        }
        s[2] = v[0];
        s[3] = v[1];
        let ke = 0.5 * dot(v, v);
        acc.fixed(r, Q_KE_INTEGRAL, ke * h);
        if last {
            acc.fixed(r, Q_KE_END, ke);
        }
        if cfg.momentum {
            acc.fixed(r, Q_PX, v[0]);
            acc.fixed(r, Q_PY, v[1]);
        }
        if dot(v, v).sqrt() * p.dt > p.skin {
            too_fast += 1;
        }
    }
    too_fast
}

/// A u32 as f32 with one rounding, as shaders/accum.wgsl.
fn u32_to_f32(w: u32) -> f32 {
    (w >> 16) as f32 * 65536.0 + (w & 0xFFFF) as f32
}

/// A fixed-point accumulator as f32, as shaders/accum.wgsl
/// `fixed_to_f32`: the magnitude's three words, scaled, then the sign.
pub fn fixed_to_f32(v: i128) -> f32 {
    let m = v.unsigned_abs();
    let w = [m as u32, (m >> 32) as u32, (m >> 64) as u32];
    let x = (u32_to_f32(w[2]) * 4_294_967_296.0 + u32_to_f32(w[1]))
        + u32_to_f32(w[0]) * (1.0 / 4_294_967_296.0);
    if v < 0 { -x } else { x }
}

/// shaders/accum.wgsl `fold_momentum` (in shaders/momentum.wgsl and
/// resolve1.wgsl): each replica's |P|²·h/N from the step's Σv
/// scratch into [`Q_P2_INTEGRAL`], and the scratch cleared.
pub fn momentum(p: &Params, su: &StepUniform, acc: &mut Accumulators) {
    let q = acc.quantities;
    for r in 0..p.replicas as usize {
        let px = fixed_to_f32(acc.values[r * q + Q_PX]);
        let py = fixed_to_f32(acc.values[r * q + Q_PY]);
        let p2 = px * px + py * py;
        acc.fixed(r, Q_P2_INTEGRAL, p2 * su.h / p.grains as f32);
        acc.values[r * q + Q_PX] = 0;
        acc.values[r * q + Q_PY] = 0;
    }
}

/// shaders/bin.wgsl: the kicks of step `step` if `bath`, then the cell list.
pub fn bin(
    p: &Params,
    su: &StepUniform,
    cfg: &TwinConfig,
    bath: bool,
    step: u64,
    state: &mut [Grain],
    acc: &mut Accumulators,
) -> CellList {
    if bath {
        kick(p, su, cfg, step, state, acc);
    }
    cell_list(p, state)
}

/// shaders/finish.wgsl: round 2's contacts from `lines` (the lines after
/// round 1, with their local times), the end of the step into `state`, and,
/// if `next`, the kicks of step `step + 1` where `bath`; returns the number
/// of grains faster than skin/dt and, if `next`, the next step's cell list.
#[allow(clippy::too_many_arguments)]
pub fn end_step(
    p: &Params,
    su: &StepUniform,
    intruder_discs: &IntruderDiscs,
    cfg: &TwinConfig,
    bath: bool,
    step: u64,
    lines: &[Grain],
    tloc: &[f32],
    earliest: &[[u32; 2]],
    state: &mut [Grain],
    acc: &mut Accumulators,
    last: bool,
    next: bool,
) -> (u32, Option<CellList>) {
    let mut t = tloc.to_vec();
    let traj = resolve(p, intruder_discs, cfg, lines, &mut t, earliest, acc);
    let too_fast = finish(p, su, cfg, state, &traj, acc, last);
    if !next {
        return (too_fast, None);
    }
    let cells = cell_list(p, state);
    if bath {
        kick(p, su, cfg, step + 1, state, acc);
    }
    (too_fast, Some(cells))
}

/// One whole step of the engine on the CPU (kick if `bath`, cell list,
/// `rounds` contact rounds, finish, and the momentum if `cfg.momentum`).
#[allow(clippy::too_many_arguments)]
pub fn step(
    p: &Params,
    su: &StepUniform,
    intruder_discs: &IntruderDiscs,
    cfg: &TwinConfig,
    bath: bool,
    rounds: usize,
    step: u64,
    state: &mut [Grain],
    acc: &mut Accumulators,
    last: bool,
) -> u32 {
    if bath {
        kick(p, su, cfg, step, state, acc);
    }
    let cells = cell_list(p, state);
    let (mut traj, mut tloc) = start_trajectories(state);
    for _ in 0..rounds {
        let e = search(p, su, intruder_discs, cfg, &cells, state, &traj, &tloc);
        traj = resolve(p, intruder_discs, cfg, &traj, &mut tloc, &e, acc);
    }
    let too_fast = finish(p, su, cfg, state, &traj, acc, last);
    if cfg.momentum {
        momentum(p, su, acc);
    }
    too_fast
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The kick count of Poisson mode is Poisson(λ) distributed: over 10⁶
    /// Philox uniforms its mean and variance are λ and P(0) = e^{−λ}, each
    /// within 5 standard errors (se of the mean √(λ/n), of the variance
    /// √((λ + 2λ²)/n), of P(0) √(p(1−p)/n)), at the λ = h/τ of the default
    /// scene (0.02), of a short τ (0.5) and near the accepted limit (8).
    #[test]
    fn poisson_kick_counts_have_poisson_mean_variance_and_zero_class() {
        let n = 1_000_000u32;
        for lambda in [0.02f64, 0.5, 8.0] {
            let su = StepUniform {
                h: 0.0,
                kick_sigma: 1.0,
                kick_prob: -(-lambda).exp_m1() as f32,
                kick_mean: lambda as f32,
            };
            let (mut s1, mut s2, mut zeros) = (0.0, 0.0, 0u32);
            for i in 0..n {
                let w = philox4x32_10([2, i, 7, 0], [11, 13]);
                let k = poisson_count(&su, unit24(w[0])) as f64;
                s1 += k;
                s2 += k * k;
                zeros += (k == 0.0) as u32;
            }
            let nf = n as f64;
            let mean = s1 / nf;
            let var = s2 / nf - mean * mean;
            let p0 = zeros as f64 / nf;
            let e0 = (-lambda).exp();
            assert!(
                (mean - lambda).abs() < 5.0 * (lambda / nf).sqrt(),
                "λ = {lambda}: mean {mean}"
            );
            assert!(
                (var - lambda).abs() < 5.0 * ((lambda + 2.0 * lambda * lambda) / nf).sqrt(),
                "λ = {lambda}: variance {var}"
            );
            assert!(
                (p0 - e0).abs() < 5.0 * (e0 * (1.0 - e0) / nf).sqrt() + 1e-7,
                "λ = {lambda}: P(0) {p0} vs {e0}"
            );
        }
    }
}
