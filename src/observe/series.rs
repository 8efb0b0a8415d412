//! Time series of each replica's interval sums, so that the run-averaged
//! temperature, collision frequency, pressure and energy balance get
//! block-averaged standard errors like the force. The simulation loop
//! records every interval it advances (at most one t0 long); a series that
//! outgrows its share of [`MAX_ENTRIES`] is coarsened by adding neighbours in
//! pairs, which is the first step of block averaging anyway, so memory stays
//! bounded on any run length and no error information is lost.

use super::Tally;
use serde::{Deserialize, Serialize};

/// Most entries kept over all replicas (64 B each).
pub const MAX_ENTRIES: usize = 1 << 18;

/// The sums of one interval that the observables are linear in.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Sums {
    /// Length of the interval.
    pub duration: f64,
    /// ∫ E_kin dt.
    pub kinetic_time_integral: f64,
    /// ∫ |Σp|² dt.
    pub momentum2_time_integral: f64,
    /// Grain–grain collisions.
    pub collisions: f64,
    /// Collisional virial.
    pub virial: f64,
    /// Energy injected.
    pub energy_injected: f64,
    /// Energy dissipated.
    pub energy_dissipated: f64,
    /// Energy-balance residual.
    pub energy_residual: f64,
}

impl Sums {
    fn of(t: &Tally) -> Self {
        Sums {
            duration: t.duration,
            kinetic_time_integral: t.kinetic_time_integral,
            momentum2_time_integral: t.momentum2_time_integral,
            collisions: t.collisions as f64,
            virial: t.virial,
            energy_injected: t.energy_injected,
            energy_dissipated: t.energy_dissipated,
            energy_residual: t.energy_residual(),
        }
    }

    fn add(&mut self, o: &Sums) {
        self.duration += o.duration;
        self.kinetic_time_integral += o.kinetic_time_integral;
        self.momentum2_time_integral += o.momentum2_time_integral;
        self.collisions += o.collisions;
        self.virial += o.virial;
        self.energy_injected += o.energy_injected;
        self.energy_dissipated += o.energy_dissipated;
        self.energy_residual += o.energy_residual;
    }
}

/// One replica's series: entries of `per` intervals each, and the partial
/// entry being filled.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
struct Coarse {
    per: usize,
    filled: usize,
    pending: Sums,
    entries: Vec<Sums>,
}

/// The interval series of all replicas of a run. Serialisable, so that a
/// checkpoint carries it and a resumed run coarsens exactly as the
/// uninterrupted one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IntervalSeries {
    cap: usize,
    replicas: Vec<Coarse>,
}

impl IntervalSeries {
    /// Series for `replicas` replicas, each kept to at most its share of
    /// [`MAX_ENTRIES`] (a power of two, at least 64).
    pub fn new(replicas: u32) -> Self {
        let share = (MAX_ENTRIES / replicas.max(1) as usize).max(64);
        IntervalSeries {
            cap: 1 << share.ilog2(),
            replicas: vec![
                Coarse {
                    per: 1,
                    ..Default::default()
                };
                replicas.max(1) as usize
            ],
        }
    }

    /// Adds one interval of replica `r`.
    pub fn push(&mut self, r: usize, tally: &Tally) {
        if self.replicas.len() <= r {
            self.replicas.resize(
                r + 1,
                Coarse {
                    per: 1,
                    ..Default::default()
                },
            );
        }
        let c = &mut self.replicas[r];
        c.pending.add(&Sums::of(tally));
        c.filled += 1;
        if c.filled < c.per {
            return;
        }
        c.entries.push(std::mem::take(&mut c.pending));
        c.filled = 0;
        if c.entries.len() >= self.cap {
            c.entries = c
                .entries
                .chunks(2)
                .map(|p| {
                    let mut s = p[0];
                    if let Some(b) = p.get(1) {
                        s.add(b);
                    }
                    s
                })
                .collect();
            c.per *= 2;
        }
    }

    /// Per replica, `f` of each complete entry (the partial last one is left
    /// out: it is shorter than the others).
    pub fn map(&self, f: impl Fn(&Sums) -> f64) -> Vec<Vec<f64>> {
        self.replicas
            .iter()
            .map(|c| c.entries.iter().map(&f).collect())
            .collect()
    }

    /// The series of `parts` as the replicas of one run, in order (each
    /// part's replicas after the previous part's).
    pub fn concat(parts: Vec<IntervalSeries>) -> Self {
        let cap = parts.iter().map(|p| p.cap).min().unwrap_or(64);
        IntervalSeries {
            cap,
            replicas: parts.into_iter().flat_map(|p| p.replicas).collect(),
        }
    }

    /// Intervals per entry of replica 0 (for tests).
    pub fn intervals_per_entry(&self) -> usize {
        self.replicas.first().map_or(1, |c| c.per)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tally(k: usize) -> Tally {
        Tally {
            duration: 1.0,
            collisions: k as u64,
            ..Default::default()
        }
    }

    /// Coarsening adds neighbours: after 1000 intervals in a series capped
    /// at 64 entries, every complete entry holds the same number of
    /// intervals and the entries add up to the intervals they hold.
    #[test]
    fn coarsened_entries_are_sums_of_equal_numbers_of_intervals() {
        let mut s = IntervalSeries::new(MAX_ENTRIES as u32);
        for k in 0..1000 {
            s.push(0, &tally(k));
        }
        let per = s.intervals_per_entry();
        let d = s.map(|e| e.duration);
        let c = s.map(|e| e.collisions);
        assert!(
            d[0].len() < 64 && per >= 16,
            "{} entries of {per}",
            d[0].len()
        );
        assert!(d[0].iter().all(|&x| x == per as f64));
        let held = d[0].len() * per;
        let expect: f64 = (0..held).map(|k| k as f64).sum();
        assert_eq!(c[0].iter().sum::<f64>(), expect);
    }
}
