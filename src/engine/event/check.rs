//! Whole-system checks of the event engine, independent of its scheduler:
//! the deepest overlap (run after every advance in debug builds) and a
//! brute-force search for the next physical event over all pairs, against
//! which the scheduler is tested.

use super::{EventEngine, EventKind};
use crate::observe::Tally;
use crate::physics::{Vec2, contact::contact_time};

/// A physical event: something that changes a velocity.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Physical {
    /// Grains i < j touch.
    Collision(usize, usize),
    /// Grain i touches intruder k.
    Intruder(usize, usize),
    /// Grain i is kicked.
    Kick(usize),
}

/// Deepest overlap between two grains or a grain and an intruder (d; 0 if
/// none), over all pairs. O(N²) for grains, so for tests and debug builds of
/// small systems; above 4000 grains only grains in the same or adjacent
/// cells are compared.
pub fn max_overlap(e: &EventEngine) -> f64 {
    let p = e.positions_now();
    let n = p.len();
    let mut worst: f64 = 0.0;
    let pair = |a: Vec2, b: Vec2, s: f64| -> f64 {
        let r = e.min_image(a - b);
        (s - r.norm2().sqrt()).max(0.0)
    };
    if n <= 4000 {
        for i in 0..n {
            for j in i + 1..n {
                worst = worst.max(pair(p[i], p[j], 1.0));
            }
        }
    } else {
        for i in 0..n {
            let c = e.s[i].cell as usize;
            for (cell, _) in e.cells.stencil(c) {
                let mut j = e.cells.head(cell as usize);
                while j != super::cells::NONE {
                    if (j as usize) > i {
                        worst = worst.max(pair(p[i], p[j as usize], 1.0));
                    }
                    j = e.g[j as usize].next;
                }
            }
        }
    }
    for q in &p {
        for w in &e.intruders {
            worst = worst.max(pair(*q, Vec2::new(w.x, w.y), 0.5 * (w.diameter + 1.0)));
        }
    }
    worst
}

/// The next physical event found by brute force over all pairs, all
/// grain–intruder pairs and all kicks, as (absolute time, event). Every
/// periodic image is tried, not only the nearest: in a small box a pair can
/// approach through an image that is not the nearest one yet.
pub fn brute_force_next(e: &EventEngine) -> Option<(f64, Physical)> {
    let p = e.positions_now();
    let n = p.len();
    let mut best: Option<(f64, Physical)> = None;
    let mut offer = |t: f64, ev: Physical| {
        if best.is_none_or(|(bt, _)| t < bt) {
            best = Some((t, ev));
        }
    };
    let images: Vec<Vec2> = [-1.0, 0.0, 1.0]
        .iter()
        .flat_map(|&a| [-1.0, 0.0, 1.0].map(|b| Vec2::new(a * e.lx, b * e.ly)))
        .collect();
    let earliest = |r: Vec2, v: Vec2, sigma: f64| {
        images
            .iter()
            .filter_map(|&s| contact_time(r + s, v, sigma))
            .fold(None, |m: Option<f64>, t| Some(m.map_or(t, |m| m.min(t))))
    };
    for i in 0..n {
        for j in i + 1..n {
            if let Some(dt) = earliest(p[i] - p[j], e.g[i].vel - e.g[j].vel, 1.0) {
                offer(e.t + dt, Physical::Collision(i, j));
            }
        }
        for (k, w) in e.intruders.iter().enumerate() {
            let r = p[i] - Vec2::new(w.x, w.y);
            if let Some(dt) = earliest(r, e.g[i].vel, 0.5 * (w.diameter + 1.0)) {
                offer(e.t + dt, Physical::Intruder(i, k));
            }
        }
        if e.bath.is_some() {
            offer(e.s[i].next_kick, Physical::Kick(i));
        }
    }
    best.map(|(t, ev)| (t + e.origin, ev))
}

impl EventEngine {
    /// Processes cell crossings and stale events until the queue's top is a
    /// valid physical event, and returns it (absolute time) without
    /// executing it.
    pub fn next_physical(&mut self, tally: &mut Tally) -> Option<(f64, Physical)> {
        loop {
            let (te, i) = self.queue.top(&self.s[..])?;
            if !te.is_finite() {
                return None;
            }
            let ev = self.s[i].event();
            let found = match ev.kind {
                EventKind::Collision if self.g[ev.other as usize].count == ev.other_count => {
                    let j = ev.other as usize;
                    Some(Physical::Collision(i.min(j), i.max(j)))
                }
                EventKind::Intruder => Some(Physical::Intruder(i, ev.other as usize)),
                EventKind::Kick => Some(Physical::Kick(i)),
                _ => None,
            };
            match found {
                Some(p) => return Some((te + self.origin, p)),
                None => self.step(tally),
            }
        }
    }

    /// Executes exactly one pending event (of any kind).
    pub fn step(&mut self, tally: &mut Tally) {
        if let Some((te, i)) = self.queue.top(&self.s[..]) {
            match (self.bath.is_some(), !self.intruders.is_empty()) {
                (false, false) => self.process::<false, false>(te, i, tally),
                (false, true) => self.process::<false, true>(te, i, tally),
                (true, false) => self.process::<true, false>(te, i, tally),
                (true, true) => self.process::<true, true>(te, i, tally),
            }
        }
    }
}
