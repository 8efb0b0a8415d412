//! The exact event-driven engine (CPU), the reference every other part is
//! judged against. Hard disks in free flight between events; events are
//! grain–grain contacts, grain–intruder contacts, Poisson bath kicks and cell
//! crossings. Each grain has exactly one pending event (its earliest) in an
//! indexed heap; a contact event remembers its partner's collision counter
//! and is discarded as stale if the partner has changed course since. Grains
//! carry their own clocks and are only moved when they take part in an event.
//!
//! Which effects a scene has (bath, intruders) is fixed at construction and
//! selects a monomorphised event loop, so absent effects are not tested for
//! in the hot path.

mod cells;
pub mod check;
mod predict;
mod queue;

use crate::engine::{Engine, EventCounts, ReplicaState, Snapshot};
use crate::error::{Error, Result};
use crate::observe::Tally;
use crate::physics::{Vec2, bath, contact, init, rng::Streams};
use crate::scene::{Bath, Intruder, Scene};
use cells::Cells;
use queue::EventQueue;

/// Times beyond this (internal units) are folded back into the time origin
/// at the next synchronisation, so event times keep their precision over
/// runs of 10¹⁰ events: with |t| < 2⁷ the f64 clock resolves 3·10⁻¹⁴.
const REBASE_AFTER: f64 = 128.0;

/// Smallest cell side, in grain diameters.
const MIN_CELL: f64 = 1.0;

/// What a grain's pending event is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventKind {
    /// Contact with another grain.
    Collision,
    /// Contact with an intruder.
    Wall,
    /// A bath kick.
    Kick,
    /// Leaving its cell through the +x side.
    CrossXPlus,
    /// Leaving through −x.
    CrossXMinus,
    /// Leaving through +y.
    CrossYPlus,
    /// Leaving through −y.
    CrossYMinus,
}

/// A grain's pending event.
#[derive(Debug, Clone, Copy)]
struct Event {
    t: f64,
    kind: EventKind,
    /// Partner grain or intruder.
    other: u32,
    /// Partner grain's collision counter when the event was predicted.
    other_count: u32,
}

/// The exact event-driven engine.
pub struct EventEngine {
    lx: f64,
    ly: f64,
    alpha: f64,
    collapse_speed: f64,
    bath: Option<Bath>,
    intruders: Vec<Intruder>,
    streams: Streams,
    /// Clock of the last event, relative to `origin`.
    t: f64,
    /// Absolute time of `t = 0`.
    origin: f64,
    pos: Vec<Vec2>,
    vel: Vec<Vec2>,
    /// Each grain's own clock: its position is `pos` at time `tloc`.
    tloc: Vec<f64>,
    /// Course changes of each grain (wrapping; only compared for equality).
    count: Vec<u32>,
    kick_count: Vec<u64>,
    next_kick: Vec<f64>,
    events: Vec<Event>,
    queue: EventQueue,
    cells: Cells,
    kinetic: f64,
    counts: EventCounts,
}

impl EventEngine {
    /// The engine in the scene's initial state.
    pub fn new(scene: &Scene) -> Result<Self> {
        if scene.lx < 3.0 * MIN_CELL || scene.ly < 3.0 * MIN_CELL {
            return Err(Error::input(
                "box.lx",
                format!(
                    "the event engine needs both sides >= 3 d, got {} × {}",
                    scene.lx, scene.ly
                ),
            ));
        }
        let st = init::initial_state(scene, 0)?;
        let n = scene.grains;
        let mut e = EventEngine {
            lx: scene.lx,
            ly: scene.ly,
            alpha: scene.restitution,
            collapse_speed: scene.collapse_speed,
            bath: scene.bath,
            intruders: scene.intruders.clone(),
            streams: Streams::new(scene.seed),
            t: 0.0,
            origin: 0.0,
            pos: st.positions,
            vel: st.velocities,
            tloc: vec![0.0; n],
            count: vec![0; n],
            kick_count: vec![0; n],
            next_kick: vec![f64::INFINITY; n],
            events: vec![
                Event {
                    t: f64::INFINITY,
                    kind: EventKind::CrossXPlus,
                    other: 0,
                    other_count: 0,
                };
                n
            ],
            queue: EventQueue::new(n),
            cells: Cells::new(scene.lx, scene.ly, MIN_CELL, n, &scene.intruders),
            kinetic: 0.0,
            counts: EventCounts::default(),
        };
        if let Some(b) = e.bath {
            for i in 0..n {
                e.next_kick[i] = bath::kick(&e.streams, i as u32, 0, b.tau, 0.0).wait;
            }
        }
        e.rebuild();
        Ok(e)
    }

    /// Rebuilds cells, kinetic energy and every grain's event from the
    /// synchronised state (all grains at time `t`).
    fn rebuild(&mut self) {
        self.cells.clear();
        for i in 0..self.pos.len() {
            let c = self.cells.cell_at(self.pos[i].x, self.pos[i].y);
            self.cells.insert(i, c);
        }
        self.kinetic = self.vel.iter().map(|v| 0.5 * v.norm2()).sum();
        self.predict_all();
    }

    fn predict_all(&mut self) {
        for i in 0..self.pos.len() {
            self.predict_dispatch(i);
        }
    }

    /// Brings grain `i` to time `t`.
    #[inline]
    fn drift(&mut self, i: usize, t: f64) {
        let dt = t - self.tloc[i];
        self.pos[i] += self.vel[i] * dt;
        self.tloc[i] = t;
    }

    /// Brings every grain to the current time and folds the clock into the
    /// origin; positions are wrapped into the box.
    fn synchronise(&mut self) {
        let t = self.t;
        for i in 0..self.pos.len() {
            self.drift(i, t);
            self.tloc[i] = 0.0;
            let p = &mut self.pos[i];
            p.x = p.x.rem_euclid(self.lx);
            p.y = p.y.rem_euclid(self.ly);
            if p.x >= self.lx {
                p.x = 0.0;
            }
            if p.y >= self.ly {
                p.y = 0.0;
            }
        }
        for k in &mut self.next_kick {
            *k -= t;
        }
        self.origin += t;
        self.t = 0.0;
    }

    /// Absolute simulated time.
    pub fn absolute_time(&self) -> f64 {
        self.origin + self.t
    }

    /// Number of grains.
    pub fn grains(&self) -> usize {
        self.pos.len()
    }

    /// Grain positions at the current time (d), wrapped into the box.
    pub fn positions_now(&self) -> Vec<Vec2> {
        (0..self.pos.len())
            .map(|i| {
                let p = self.pos[i] + self.vel[i] * (self.t - self.tloc[i]);
                Vec2::new(p.x.rem_euclid(self.lx), p.y.rem_euclid(self.ly))
            })
            .collect()
    }

    /// Bytes the engine holds for its state, cells and queue.
    pub fn memory_bytes(&self) -> usize {
        use std::mem::size_of;
        let n = self.pos.capacity();
        n * (2 * size_of::<Vec2>() + 2 * size_of::<f64>() + size_of::<u32>() + size_of::<u64>())
            + self.events.capacity() * size_of::<Event>()
            + self.queue.memory_bytes()
            + self.cells.memory_bytes()
    }

    /// Grain velocities (internal units).
    pub fn velocities(&self) -> &[Vec2] {
        &self.vel
    }

    /// Processes events up to absolute time `until`.
    fn run_until(&mut self, until: f64, tally: &mut Tally) {
        let local_until = until - self.origin;
        match (self.bath.is_some(), !self.intruders.is_empty()) {
            (false, false) => self.event_loop::<false, false>(local_until, tally),
            (false, true) => self.event_loop::<false, true>(local_until, tally),
            (true, false) => self.event_loop::<true, false>(local_until, tally),
            (true, true) => self.event_loop::<true, true>(local_until, tally),
        }
    }

    fn event_loop<const BATH: bool, const WALLS: bool>(&mut self, until: f64, tally: &mut Tally) {
        while let Some((te, i)) = self.queue.top() {
            if te > until {
                break;
            }
            self.process::<BATH, WALLS>(te, i, tally);
        }
        tally.kinetic_time_integral += self.kinetic * (until - self.t);
        tally.duration += until - self.t;
        self.t = until;
    }

    /// Executes grain `i`'s pending event at time `te`.
    #[inline]
    fn process<const BATH: bool, const WALLS: bool>(
        &mut self,
        te: f64,
        i: usize,
        tally: &mut Tally,
    ) {
        let ev = self.events[i];
        self.counts.total += 1;
        // Kinetic energy is constant between events: integrate it piecewise.
        tally.kinetic_time_integral += self.kinetic * (te - self.t);
        tally.duration += te - self.t;
        self.t = te;
        match ev.kind {
            EventKind::Collision => {
                let j = ev.other as usize;
                if self.count[j] != ev.other_count {
                    self.counts.stale += 1;
                    self.drift(i, te);
                    self.predict::<BATH, WALLS>(i);
                    return;
                }
                self.drift(i, te);
                self.drift(j, te);
                let r = self.min_image(self.pos[i] - self.pos[j]);
                let dist = r.norm2().sqrt();
                let n = r * (1.0 / dist);
                if let Some(c) = contact::grain_grain(
                    self.vel[i],
                    self.vel[j],
                    n,
                    self.alpha,
                    self.collapse_speed,
                ) {
                    self.vel[i] += c.impulse;
                    self.vel[j] -= c.impulse;
                    self.kinetic -= c.dissipated;
                    tally.collisions += 1;
                    tally.energy_dissipated += c.dissipated;
                    tally.virial += dist * c.impulse.dot(n);
                    tally.guarded_contacts += c.guarded as u64;
                    self.counts.collisions += 1;
                    self.counts.guarded += c.guarded as u64;
                }
                self.count[i] = self.count[i].wrapping_add(1);
                self.count[j] = self.count[j].wrapping_add(1);
                self.predict::<BATH, WALLS>(i);
                self.predict::<BATH, WALLS>(j);
            }
            EventKind::Wall => {
                let k = ev.other as usize;
                self.drift(i, te);
                let w = self.intruders[k];
                let r = self.min_image(self.pos[i] - Vec2::new(w.x, w.y));
                let n = r * (1.0 / r.norm2().sqrt());
                if let Some(c) =
                    contact::grain_wall(self.vel[i], n, self.alpha, self.collapse_speed)
                {
                    self.vel[i] += c.impulse;
                    self.kinetic -= c.dissipated;
                    tally.intruder_collisions += 1;
                    tally.energy_dissipated += c.dissipated;
                    tally.guarded_contacts += c.guarded as u64;
                    let p = &mut tally.intruder_momentum[k];
                    p[0] -= c.impulse.x;
                    p[1] -= c.impulse.y;
                    self.counts.intruder_collisions += 1;
                    self.counts.guarded += c.guarded as u64;
                }
                self.count[i] = self.count[i].wrapping_add(1);
                self.predict::<BATH, WALLS>(i);
            }
            EventKind::Kick => {
                let b = self.bath.expect("kicks are only scheduled with a bath");
                self.drift(i, te);
                let k = self.kick_count[i];
                let dp = bath::kick(&self.streams, i as u32, k, b.tau, b.kick_variance()).dp;
                let v = self.vel[i];
                let de = v.dot(dp) + 0.5 * dp.norm2();
                self.vel[i] = v + dp;
                self.kinetic += de;
                tally.energy_injected += de;
                tally.kicks += 1;
                self.counts.kicks += 1;
                self.kick_count[i] = k + 1;
                self.next_kick[i] =
                    te + bath::kick(&self.streams, i as u32, k + 1, b.tau, 0.0).wait;
                self.count[i] = self.count[i].wrapping_add(1);
                self.predict::<BATH, WALLS>(i);
            }
            cross => {
                self.drift(i, te);
                self.cross(i, cross);
                self.counts.bookkeeping += 1;
                self.predict::<BATH, WALLS>(i);
            }
        }
    }

    /// Moves grain `i` into the neighbouring cell, wrapping its position
    /// when it leaves the box.
    fn cross(&mut self, i: usize, kind: EventKind) {
        let (nx, ny) = (self.cells.nx, self.cells.ny);
        let c = self.cells.cell_of[i] as usize;
        let (mut cx, mut cy) = (c % nx, c / nx);
        match kind {
            EventKind::CrossXPlus => {
                cx += 1;
                if cx == nx {
                    cx = 0;
                    self.pos[i].x -= self.lx;
                }
            }
            EventKind::CrossXMinus => {
                if cx == 0 {
                    cx = nx - 1;
                    self.pos[i].x += self.lx;
                } else {
                    cx -= 1;
                }
            }
            EventKind::CrossYPlus => {
                cy += 1;
                if cy == ny {
                    cy = 0;
                    self.pos[i].y -= self.ly;
                }
            }
            EventKind::CrossYMinus => {
                if cy == 0 {
                    cy = ny - 1;
                    self.pos[i].y += self.ly;
                } else {
                    cy -= 1;
                }
            }
            _ => unreachable!("only crossings move grains between cells"),
        }
        self.cells.remove(i);
        self.cells.insert(i, cy * nx + cx);
    }

    /// Minimum-image vector for a separation whose components are within
    /// 1.5 box lengths (true for any two grains extrapolated within their cells).
    #[inline]
    fn min_image(&self, mut r: Vec2) -> Vec2 {
        if r.x > 0.5 * self.lx {
            r.x -= self.lx;
        } else if r.x < -0.5 * self.lx {
            r.x += self.lx;
        }
        if r.y > 0.5 * self.ly {
            r.y -= self.ly;
        } else if r.y < -0.5 * self.ly {
            r.y += self.ly;
        }
        r
    }

    /// Removes the centre-of-mass velocity (the scene's `bath.remove_drift`),
    /// recording the kinetic energy it takes away. Done at synchronisation
    /// points, where every grain is at the current time.
    fn remove_drift(&mut self, tally: &mut Tally) {
        let n = self.vel.len() as f64;
        let mean = self.vel.iter().fold(Vec2::ZERO, |s, &v| s + v) * (1.0 / n);
        let before = self.kinetic;
        for v in &mut self.vel {
            *v -= mean;
        }
        for c in &mut self.count {
            *c = c.wrapping_add(1);
        }
        self.kinetic = self.vel.iter().map(|v| 0.5 * v.norm2()).sum();
        tally.energy_drift_removed += before - self.kinetic;
    }

    /// Synchronises all grains, rebases the clock and re-predicts every event.
    fn resync(&mut self) {
        self.synchronise();
        self.rebuild();
    }
}

impl Engine for EventEngine {
    fn name(&self) -> &'static str {
        "event"
    }

    fn time(&self) -> f64 {
        self.absolute_time()
    }

    fn advance(&mut self, until: f64, tallies: &mut [Tally]) -> Result<()> {
        let tally = &mut tallies[0];
        if self.t > REBASE_AFTER {
            self.resync();
        }
        self.run_until(until, tally);
        if self.bath.is_some_and(|b| b.remove_drift) {
            self.synchronise();
            self.remove_drift(tally);
            self.rebuild();
        }
        // Exact kinetic energy at the end; the running value only drifts by
        // rounding, which would otherwise accumulate over long runs.
        let exact: f64 = self.vel.iter().map(|v| 0.5 * v.norm2()).sum();
        tally.kinetic_end = exact;
        self.kinetic = exact;
        debug_assert!(
            check::max_overlap(self) < 1e-8,
            "overlap {} at t = {}",
            check::max_overlap(self),
            self.absolute_time()
        );
        Ok(())
    }

    fn kinetic_energy(&self) -> Vec<f64> {
        vec![self.vel.iter().map(|v| 0.5 * v.norm2()).sum()]
    }

    fn counts(&self) -> EventCounts {
        self.counts
    }

    fn snapshot(&mut self) -> Snapshot {
        self.resync();
        Snapshot {
            engine: "event".into(),
            time: self.absolute_time(),
            counts: self.counts,
            replicas: vec![ReplicaState {
                positions: self.pos.clone(),
                velocities: self.vel.clone(),
                kick_counts: self.kick_count.clone(),
                next_kick: self.next_kick.clone(),
                step: 0,
            }],
        }
    }

    fn restore(&mut self, s: &Snapshot) -> Result<()> {
        let n = self.pos.len();
        let ok = s.engine == "event"
            && s.replicas.len() == 1
            && s.replicas[0].positions.len() == n
            && s.replicas[0].velocities.len() == n
            && s.replicas[0].kick_counts.len() == n
            && s.replicas[0].next_kick.len() == n;
        if !ok {
            return Err(Error::input(
                "snapshot",
                format!("does not match this scene's event engine with {n} grains"),
            ));
        }
        let r = &s.replicas[0];
        self.origin = s.time;
        self.t = 0.0;
        self.pos.clone_from(&r.positions);
        self.vel.clone_from(&r.velocities);
        self.tloc.fill(0.0);
        self.count.fill(0);
        self.kick_count.clone_from(&r.kick_counts);
        self.next_kick.clone_from(&r.next_kick);
        self.counts = s.counts;
        self.rebuild();
        Ok(())
    }
}
