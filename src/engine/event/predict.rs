//! Event prediction: a grain's earliest event among leaving its cell, its
//! next kick, and contacts with the grains of the 3 × 3 cells around it and
//! the intruders its cell can reach. Contacts later than the cell crossing
//! are not looked for: the grain is re-predicted when it crosses.

use super::{Event, EventEngine, EventKind};
use crate::physics::{Vec2, contact::contact_time};

impl EventEngine {
    /// Predicts with the loop that matches the scene's effects.
    pub(super) fn predict_dispatch(&mut self, i: usize) {
        match (self.bath.is_some(), !self.intruders.is_empty()) {
            (false, false) => self.predict::<false, false>(i),
            (false, true) => self.predict::<false, true>(i),
            (true, false) => self.predict::<true, false>(i),
            (true, true) => self.predict::<true, true>(i),
        }
    }

    /// Computes grain `i`'s earliest event and files it in the queue. Grain
    /// `i` must be at the current time.
    #[inline]
    pub(super) fn predict<const BATH: bool, const INTRUDERS: bool>(&mut self, i: usize) {
        let t = self.t;
        debug_assert_eq!(self.g[i].t, t);
        let p = self.g[i].pos;
        let v = self.g[i].vel;
        let c = self.s[i].cell as usize;
        let mut best = self.crossing(i, c, p, v);
        if BATH && self.s[i].next_kick < best.t {
            best = Event {
                t: self.s[i].next_kick,
                kind: EventKind::Kick,
                other: 0,
                other_count: 0,
                side: 0,
            };
        }
        for (side, (cell, shift)) in self.cells.stencil(c).into_iter().enumerate() {
            let mut j = self.cells.head(cell as usize);
            while j != super::cells::NONE {
                let ju = j as usize;
                if ju != i {
                    let gj = self.g[ju];
                    let r = p - (gj.pos + gj.vel * (t - gj.t) + shift);
                    let dv = v - gj.vel;
                    // Cheap rejections before the root: receding pairs, and
                    // pairs whose contact time is bounded below by
                    // c/(−2b) ≥ the best time so far (the root is
                    // c/(−b + √disc) with √disc ≤ −b).
                    let b = r.dot(dv);
                    if b < 0.0 {
                        let cc = r.norm2() - 1.0;
                        if (cc <= 0.0 || t + cc / (-2.0 * b) < best.t)
                            && let Some(dt) = contact_time(r, dv, 1.0)
                            && t + dt < best.t
                        {
                            best = Event {
                                t: t + dt,
                                kind: EventKind::Collision,
                                other: j,
                                other_count: gj.count,
                                side: side as u8,
                            };
                        }
                    }
                }
                j = self.g[ju].next;
            }
        }
        if INTRUDERS {
            for &wi in self.cells.intruders(c) {
                let k = wi.id;
                let w = self.intruders[k as usize];
                let r = p - (Vec2::new(w.x, w.y) + wi.shift);
                if let Some(dt) = contact_time(r, v, 0.5 * (w.diameter + 1.0))
                    && t + dt < best.t
                {
                    best = Event {
                        t: t + dt,
                        kind: EventKind::Intruder,
                        other: k as u32,
                        other_count: 0,
                        side: 0,
                    };
                }
            }
        }
        self.s[i].set_event(best);
        self.queue.update(i, best.t);
    }

    /// When grain `i` (in cell `c`, at `p` moving with `v`) leaves its cell.
    #[inline]
    fn crossing(&self, _i: usize, c: usize, p: Vec2, v: Vec2) -> Event {
        let nx = self.cells.nx;
        let (cx, cy) = ((c % nx) as f64, (c / nx) as f64);
        let (wx, wy) = (self.cells.wx, self.cells.wy);
        let (tx, kx) = if v.x > 0.0 {
            (((cx + 1.0) * wx - p.x) / v.x, EventKind::CrossXPlus)
        } else if v.x < 0.0 {
            ((cx * wx - p.x) / v.x, EventKind::CrossXMinus)
        } else {
            (f64::INFINITY, EventKind::CrossXPlus)
        };
        let (ty, ky) = if v.y > 0.0 {
            (((cy + 1.0) * wy - p.y) / v.y, EventKind::CrossYPlus)
        } else if v.y < 0.0 {
            ((cy * wy - p.y) / v.y, EventKind::CrossYMinus)
        } else {
            (f64::INFINITY, EventKind::CrossYPlus)
        };
        let (dt, kind) = if tx <= ty { (tx, kx) } else { (ty, ky) };
        Event {
            t: self.t + dt.max(0.0),
            kind,
            other: 0,
            other_count: 0,
            side: 0,
        }
    }
}
