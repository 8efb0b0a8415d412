//! The thermal bath (docs/model.md): each grain is kicked at Poisson times of
//! mean τ_bath; each kick adds Δp with components drawn from N(0, P²),
//! P² = m Γ τ_bath. A kick is a pure function of (seed, grain, kick number).

use super::Vec2;
use super::rng::{Stream, Streams, box_muller, unit_open0, unit53};

/// One kick: the waiting time before it and the momentum it adds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kick {
    /// Waiting time since the grain's previous kick (internal time).
    pub wait: f64,
    /// Momentum added (m = 1, so also the velocity change).
    pub dp: Vec2,
}

/// Draws kick number `k` of `grain`: exponential wait of mean `tau`,
/// Gaussian momentum of variance `p2` per component.
#[inline]
pub fn kick(streams: &Streams, grain: u32, k: u64, tau: f64, p2: f64) -> Kick {
    let w = streams.draw(Stream::Kick, grain, k);
    let wait = -tau * unit53(w[0], w[1]).ln();
    let (gx, gy) = box_muller(unit_open0(w[2]), unit_open0(w[3]));
    let s = p2.sqrt();
    Kick {
        wait,
        dp: Vec2::new(gx * s, gy * s),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Mean wait τ and mean injected energy P²/m per kick (two components,
    /// docs/model.md), to 5 standard errors of 10⁵ draws.
    #[test]
    fn kicks_have_mean_wait_tau_and_inject_p2_per_kick() {
        let s = Streams::new(7);
        let (tau, p2, n) = (0.1, 0.1, 100_000u64);
        let (mut w, mut e) = (0.0, 0.0);
        for k in 0..n {
            let kk = kick(&s, 3, k, tau, p2);
            w += kk.wait;
            e += 0.5 * kk.dp.norm2();
        }
        let (w, e) = (w / n as f64, e / n as f64);
        // Exponential: std = mean; energy χ²₂·P²/2 has std = mean.
        assert!((w - tau).abs() < 5.0 * tau / (n as f64).sqrt());
        assert!((e - p2).abs() < 5.0 * p2 / (n as f64).sqrt());
    }
}
