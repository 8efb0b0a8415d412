//! The exact event-driven engine (CPU), the reference every other part is
//! judged against. Hard disks in free flight between events; events are
//! grain–grain contacts, grain–intruder contacts, Poisson bath kicks and cell
//! crossings. Each grain has exactly one pending event (its earliest) in a
//! calendar queue; a contact event remembers its partner's collision counter
//! and is discarded as stale if the partner has changed course since. Grains
//! carry their own clocks and are only moved when they take part in an event.
//!
//! Which effects a scene has (bath, intruders) is fixed at construction and
//! selects a monomorphised event loop, so absent effects are not tested for
//! in the hot path.

mod cells;
pub mod check;
mod pages;
mod predict;
mod prefetch;
mod queue;

use crate::engine::init;
use crate::engine::{Engine, EventCounts, ReplicaState, Snapshot};
use crate::error::{Error, Result};
use crate::observe::Tally;
use crate::physics::{Vec2, bath, contact, rng::Streams};
use crate::scene::{Bath, Intruder, Scene};
use cells::Cells;
use queue::EventQueue;

/// Times beyond this (internal units) are folded back into the time origin
/// at the next synchronisation, so event times keep their precision over
/// runs of 10¹⁰ events: with |t| < 2⁷ the f64 clock resolves 3·10⁻¹⁴.
const REBASE_AFTER: f64 = 128.0;

/// Smallest cell side, in grain diameters. Measured on elastic-disks and
/// paper-l80: cells of 1.2, 1.5 and 2 d were 15%, 25% and 40% slower (fewer
/// crossings do not pay for the larger neighbour scans).
const MIN_CELL: f64 = 1.0;

/// Engine memory (bytes) above which the next events' memory is
/// prefetched: about four times the second-level cache of the machines it
/// was measured on (2 MiB per core), where a random access starts to miss
/// it. Below, prefetching slowed N = 10³ by 20%; above, it cut the cost
/// per collision at N = 10⁶ by a third (1.8 to 1.2 µs).
const PREFETCH_ABOVE: usize = 8 << 20;

/// Grains per calendar bucket (see `queue`): about 2 × this many live
/// events per bucket. Two keeps the buckets' memory at 32 bytes per grain.
const GRAINS_PER_BUCKET: usize = 2;

/// Grains per calendar bucket when prefetching. Fewer, fuller buckets let the
/// prefetch stages, a bucket apart, run further ahead of the events that
/// need them. Measured at N = 10⁶ per collision, alternating runs: one grain
/// per bucket (7 slots) 0.98–1.09 µs, two 0.97–1.08, four (15 slots)
/// 0.90–0.97, eight (31 slots) 0.97–1.01.
const GRAINS_PER_BUCKET_PREFETCHING: usize = 4;

/// What a grain's pending event is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventKind {
    /// Contact with another grain.
    Collision,
    /// Contact with an intruder.
    Intruder,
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
    /// Where the partner grain was when the event was predicted: its cell's
    /// place in the stencil of the grain's cell (see [`Cells::stencil`]).
    /// A prefetch hint only: the partner may have crossed into another cell
    /// since.
    side: u8,
}

/// One grain's dynamic state.
#[derive(Debug, Clone, Copy, Default)]
struct Grain {
    /// Position at the grain's own clock `t`.
    pos: Vec2,
    /// Velocity.
    vel: Vec2,
    /// The grain's clock: it was at `pos` at time `t`.
    t: f64,
    /// Course changes (wrapping; only compared for equality).
    count: u32,
    /// The next grain in the same cell (see [`cells::Member`]); fills the
    /// record's last four bytes.
    next: u32,
}

impl cells::Member for Grain {
    #[inline(always)]
    fn next(&self) -> u32 {
        self.next
    }
    #[inline(always)]
    fn set_next(&mut self, next: u32) {
        self.next = next;
    }
}

/// A grain's scheduling state: what every event of the grain reads, and
/// the event time the queue checks its entries against. Half a cache line,
/// and aligned to half a line so that a record never straddles two (a large
/// allocation starts 16 bytes into a page, which made every other record
/// straddle). The pending [`Event`] is stored field by field so that the
/// grain's cell fits in what would be padding.
#[derive(Debug, Clone, Copy)]
#[repr(align(32))]
struct Sched {
    /// Pending event time (∞: none).
    t: f64,
    /// Time of the next kick.
    next_kick: f64,
    /// Pending event's partner grain or intruder.
    other: u32,
    /// Partner grain's collision counter when the event was predicted.
    other_count: u32,
    /// The cell the grain is in.
    cell: u32,
    /// Pending event's kind.
    kind: EventKind,
    /// Pending event's partner cell, as [`Event::side`].
    side: u8,
}

impl Sched {
    /// The pending event.
    #[inline(always)]
    fn event(&self) -> Event {
        Event {
            t: self.t,
            kind: self.kind,
            other: self.other,
            other_count: self.other_count,
            side: self.side,
        }
    }

    /// Sets the pending event.
    #[inline(always)]
    fn set_event(&mut self, e: Event) {
        self.t = e.t;
        self.kind = e.kind;
        self.other = e.other;
        self.other_count = e.other_count;
        self.side = e.side;
    }
}

impl queue::EventTimes for [Sched] {
    #[inline(always)]
    fn event_time(&self, id: usize) -> f64 {
        self[id].t
    }
}

const _: () = assert!(std::mem::size_of::<Sched>() == 32);

/// A grain's bath kick stream, read only when it is kicked.
#[derive(Debug, Clone, Copy)]
struct KickStream {
    /// Kicks received so far (the stream's counter).
    count: u64,
    /// Random-stream id: the grain's index in the initial state, offset by
    /// the replica's first stream (see [`EventEngine::replica`]). Grains
    /// are reordered in memory by cell (see `sort_by_cell`); the id keeps
    /// their kicks the same.
    id: u32,
}

/// The exact event-driven engine.
pub struct EventEngine {
    lx: f64,
    ly: f64,
    alpha: f64,
    /// Restitution of grain–intruder contacts.
    alpha_intruder: f64,
    /// Angular bins of the wall profile (0: none). Checked once per
    /// intruder contact, a few per cent of the events, so a run without a
    /// profile pays one well-predicted branch there and nothing elsewhere.
    wall_bins: usize,
    /// Height bins of the plane stress (0: none). Checked once per
    /// grain–grain contact and once per column crossing; a run without it
    /// pays those well-predicted branches and nothing else.
    plane_bins: usize,
    collapse_speed: f64,
    bath: Option<Bath>,
    intruders: Vec<Intruder>,
    streams: Streams,
    /// Clock of the last event, relative to `origin`.
    t: f64,
    /// Absolute time of `t = 0`.
    origin: f64,
    /// The grains' dynamic state, one record each so that a neighbour scan
    /// touches one cache line per neighbour.
    g: Vec<Grain>,
    /// Each grain's own scheduling state, read only when it has an event.
    s: Vec<Sched>,
    /// Each grain's kick stream.
    kick: Vec<KickStream>,
    queue: EventQueue,
    cells: Cells,
    kinetic: f64,
    /// Total grain momentum (changed by kicks and intruders only).
    momentum: Vec2,
    counts: EventCounts,
    /// Whether the arrays outgrow the caches, so that prefetching the next
    /// events' memory pays for its own cost (about 20% of an event in a
    /// system that fits in cache).
    prefetching: bool,
}

impl EventEngine {
    /// The engine in the scene's initial state (its replica 0), after
    /// [`EventEngine::check`].
    pub fn new(scene: &Scene) -> Result<Self> {
        Self::check(scene)?;
        Self::replica(scene, 0)
    }

    /// Checks what the event engine cannot run, naming the key (its 32-bit
    /// indices are checked with the memory, `engine::memory`).
    pub fn check(scene: &Scene) -> Result<()> {
        if scene.lx < 3.0 * MIN_CELL || scene.ly < 3.0 * MIN_CELL {
            return Err(Error::input(
                "box.lx",
                format!(
                    "the event engine needs both sides >= 3 d, got {} × {}",
                    scene.lx, scene.ly
                ),
            ));
        }
        Ok(())
    }

    /// Replica `replica` of a scene that passed [`EventEngine::check`], in
    /// its initial state: the initial state of that replica's stream (as on
    /// the GPU engine) and kick streams of its own, grain i's being stream
    /// `replica · N + i`, so that replica 0 is the run of the scene's seed
    /// and no two replicas share a kick.
    pub fn replica(scene: &Scene, replica: u32) -> Result<Self> {
        let st = init::initial_state(scene, replica)?;
        let n = scene.grains;
        // Stream ids fit 32 bits: `memory::check` refuses more grains in all
        // replicas.
        let first_stream = replica as u64 * n as u64;
        let mut e = EventEngine {
            lx: scene.lx,
            ly: scene.ly,
            alpha: scene.restitution,
            alpha_intruder: scene.intruder_restitution,
            wall_bins: scene.observe.wall_profile.unwrap_or(0),
            plane_bins: scene.observe.plane_stress.unwrap_or(0),
            collapse_speed: scene.collapse_speed,
            bath: scene.bath,
            intruders: scene.intruders.clone(),
            streams: Streams::new(scene.seed),
            t: 0.0,
            origin: 0.0,
            g: pages::build(n, |i| Grain {
                pos: st.positions[i],
                vel: st.velocities[i],
                ..Default::default()
            }),
            s: pages::build(n, |_| Sched {
                t: f64::INFINITY,
                next_kick: f64::INFINITY,
                other: 0,
                other_count: 0,
                cell: 0,
                kind: EventKind::CrossXPlus,
                side: 0,
            }),
            kick: pages::build(n, |i| KickStream {
                count: 0,
                id: (first_stream + i as u64) as u32,
            }),
            // Sized below, once the engine knows whether it prefetches.
            queue: EventQueue::new(0, 1),
            cells: Cells::new(
                scene.lx,
                scene.ly,
                MIN_CELL,
                &scene.intruders,
                scene.observe.plane_stress.is_some(),
            ),
            kinetic: 0.0,
            momentum: Vec2::ZERO,
            counts: EventCounts::default(),
            prefetching: false,
        };
        // Whether to prefetch depends on the engine's memory, the queue's
        // included, and the queue's size on whether it prefetches: decide
        // with the queue it has without, then build the queue once.
        let rest = e.memory_bytes() - e.queue.memory_bytes();
        e.prefetching = rest + EventQueue::bytes_for(n, GRAINS_PER_BUCKET) > PREFETCH_ABOVE;
        e.queue = EventQueue::new(
            n,
            if e.prefetching {
                GRAINS_PER_BUCKET_PREFETCHING
            } else {
                GRAINS_PER_BUCKET
            },
        );
        if let Some(b) = e.bath {
            for i in 0..n {
                e.s[i].next_kick = bath::kick(&e.streams, e.kick[i].id, 0, b.tau, 0.0).wait;
            }
        }
        e.rebuild();
        Ok(e)
    }

    /// Reorders the grains in memory by cell (row-major), so that the
    /// neighbours a prediction scans sit close together in memory. Random
    /// initial positions, and later diffusion, would otherwise make every
    /// neighbour a cache miss: at N = 10⁶ that tripled the cost of a
    /// collision. Grains must be synchronised; events are rebuilt after.
    fn sort_by_cell(&mut self) {
        let key: Vec<u32> = self
            .g
            .iter()
            .map(|g| self.cells.cell_at(g.pos.x, g.pos.y) as u32)
            .collect();
        let mut order: Vec<u32> = (0..self.g.len() as u32).collect();
        order.sort_by_key(|&i| (key[i as usize], self.kick[i as usize].id));
        permute(&mut self.g, &order);
        permute(&mut self.s, &order);
        permute(&mut self.kick, &order);
    }

    /// Rebuilds cells, kinetic energy and every grain's event from the
    /// synchronised state (all grains at time `t`).
    fn rebuild(&mut self) {
        self.sort_by_cell();
        self.cells.clear();
        for i in 0..self.g.len() {
            let c = self.cells.cell_at(self.g[i].pos.x, self.g[i].pos.y);
            self.enter_cell(i, c);
        }
        self.recount();
        // Predict with the calendar as it was, then size its buckets from
        // the predicted events and file them again.
        self.queue.reset(self.t, f64::NAN);
        self.predict_all();
        let (sum, count) = self
            .s
            .iter()
            .map(|s| s.t)
            .filter(|t| t.is_finite())
            .fold((0.0, 0usize), |(s, c), t| (s + (t - self.t), c + 1));
        self.queue.reset(self.t, sum / count.max(1) as f64);
        for (i, s) in self.s.iter().enumerate() {
            self.queue.update(i, s.t);
        }
    }

    /// Recomputes kinetic energy and momentum from the velocities (the
    /// running values drift by rounding).
    fn recount(&mut self) {
        self.kinetic = self.g.iter().map(|g| 0.5 * g.vel.norm2()).sum();
        self.momentum = self.g.iter().fold(Vec2::ZERO, |s, g| s + g.vel);
    }

    fn predict_all(&mut self) {
        for i in 0..self.g.len() {
            self.predict_dispatch(i);
        }
    }

    /// Brings grain `i` to time `t`.
    #[inline]
    fn drift(&mut self, i: usize, t: f64) {
        let g = &mut self.g[i];
        g.pos += g.vel * (t - g.t);
        g.t = t;
    }

    /// Brings every grain to the current time and folds the clock into the
    /// origin; positions are wrapped into the box.
    fn synchronise(&mut self) {
        let t = self.t;
        for i in 0..self.g.len() {
            self.drift(i, t);
            self.g[i].t = 0.0;
            let p = &mut self.g[i].pos;
            p.x = p.x.rem_euclid(self.lx);
            p.y = p.y.rem_euclid(self.ly);
            if p.x >= self.lx {
                p.x = 0.0;
            }
            if p.y >= self.ly {
                p.y = 0.0;
            }
        }
        for s in &mut self.s {
            s.next_kick -= t;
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
        self.g.len()
    }

    /// Grain positions at the current time (d), wrapped into the box.
    pub fn positions_now(&self) -> Vec<Vec2> {
        (0..self.g.len())
            .map(|i| {
                let p = self.g[i].pos + self.g[i].vel * (self.t - self.g[i].t);
                Vec2::new(p.x.rem_euclid(self.lx), p.y.rem_euclid(self.ly))
            })
            .collect()
    }

    /// Bytes the engine holds for its state, cells and queue.
    pub fn memory_bytes(&self) -> usize {
        use std::mem::size_of;
        let n = self.g.capacity();
        n * size_of::<Grain>()
            + self.s.capacity() * size_of::<Sched>()
            + self.kick.capacity() * size_of::<KickStream>()
            + self.queue.memory_bytes()
            + self.cells.memory_bytes()
    }

    /// Grain velocities (internal units).
    pub fn velocities(&self) -> Vec<Vec2> {
        self.g.iter().map(|g| g.vel).collect()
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

    fn event_loop<const BATH: bool, const INTRUDERS: bool>(
        &mut self,
        until: f64,
        tally: &mut Tally,
    ) {
        let mut opened = i64::MIN;
        while let Some((te, i)) = self.queue.top(&self.s[..]) {
            if te > until {
                break;
            }
            if self.prefetching && self.queue.current() != opened {
                opened = self.queue.current();
                self.prefetch_ahead();
            }
            self.process::<BATH, INTRUDERS>(te, i, tally);
        }
        tally.kinetic_time_integral += self.kinetic * (until - self.t);
        tally.momentum2_time_integral += self.momentum.norm2() * (until - self.t);
        tally.duration += until - self.t;
        self.t = until;
    }

    /// Asks for the memory the events of the next buckets will read, in
    /// stages so that each reads only what the one before asked for a bucket
    /// earlier: three buckets ahead the grains' own records; two ahead their
    /// partners' records and the cell-head rows around the cell each event
    /// leads into; one ahead the first grain of each of those nine cells,
    /// and for a collision of the cells its partner's prediction adds (the
    /// partner's place was recorded with the event, [`Event::side`]).
    ///
    /// At N = 10⁶ the stall left is mostly in these stages themselves, so
    /// they are kept lean: the nine heads are read without wrap tests away
    /// from the grid's edge rows, and an empty cell costs no branch.
    /// Measured side by side (alternating runs, ns per collision at 10⁶):
    /// 1 120–1 250 before the partner's cells and the lean stage one,
    /// 1 010–1 150 after; the partner's cells alone gave nothing.
    #[inline]
    fn prefetch_ahead(&self) {
        use prefetch::prefetch;
        self.queue.prefetch_bucket(4);
        for &k in self.queue.upcoming(3) {
            let k = k as usize;
            prefetch(&self.g[k]);
            prefetch(&self.s[k]);
        }
        for &k in self.queue.upcoming(2) {
            let k = k as usize;
            let c = self.destination(k);
            self.cells.prefetch_rows(c);
            if self.s[k].kind == EventKind::Collision {
                let j = self.s[k].other as usize;
                prefetch(&self.g[j]);
                prefetch(&self.s[j]);
                self.cells.prefetch_far_row(c, self.s[k].side);
            }
        }
        for &k in self.queue.upcoming(1) {
            let k = k as usize;
            let c = self.destination(k);
            for h in self.cells.stencil_heads(c) {
                self.prefetch_grain(h, k);
            }
            if self.s[k].kind == EventKind::Collision {
                let (far, count) = self.cells.far_cells(c, self.s[k].side);
                for &cell in &far[..count] {
                    self.prefetch_grain(self.cells.head(cell), k);
                }
            }
        }
    }

    /// Asks for grain `h`'s record, or for grain `k`'s (already asked for)
    /// if `h` is no grain: without a branch, which an empty cell (two in
    /// three) would mispredict.
    #[inline(always)]
    fn prefetch_grain(&self, h: u32, k: usize) {
        let h = if h == cells::NONE { k } else { h as usize };
        prefetch::prefetch(&self.g[h]);
    }

    /// The cell whose neighbours grain `k` will scan after its pending
    /// event: the one it enters if the event is a crossing, else its own (as
    /// a prefetch hint, see [`Cells::near`]).
    #[inline(always)]
    fn destination(&self, k: usize) -> usize {
        let c = self.s[k].cell as usize;
        let nx = self.cells.nx as isize;
        match self.s[k].kind {
            EventKind::CrossXPlus => self.cells.near(c, 1),
            EventKind::CrossXMinus => self.cells.near(c, -1),
            EventKind::CrossYPlus => self.cells.near(c, nx),
            EventKind::CrossYMinus => self.cells.near(c, -nx),
            _ => c,
        }
    }

    /// Executes grain `i`'s pending event at time `te`.
    #[inline]
    fn process<const BATH: bool, const INTRUDERS: bool>(
        &mut self,
        te: f64,
        i: usize,
        tally: &mut Tally,
    ) {
        let ev = self.s[i].event();
        self.counts.total += 1;
        // Kinetic energy and total momentum are constant between events:
        // integrate them piecewise.
        tally.kinetic_time_integral += self.kinetic * (te - self.t);
        tally.momentum2_time_integral += self.momentum.norm2() * (te - self.t);
        tally.duration += te - self.t;
        self.t = te;
        match ev.kind {
            EventKind::Collision => {
                let j = ev.other as usize;
                if self.g[j].count != ev.other_count {
                    self.counts.stale += 1;
                    self.drift(i, te);
                    self.predict::<BATH, INTRUDERS>(i);
                    return;
                }
                self.drift(i, te);
                self.drift(j, te);
                let r = self.min_image(self.g[i].pos - self.g[j].pos);
                let dist = r.norm2().sqrt();
                let n = r * (1.0 / dist);
                if let Some(c) = contact::grain_grain(
                    self.g[i].vel,
                    self.g[j].vel,
                    n,
                    self.alpha,
                    self.collapse_speed,
                ) {
                    let gn = (self.g[i].vel - self.g[j].vel).dot(n);
                    self.g[i].vel += c.impulse;
                    self.g[j].vel -= c.impulse;
                    self.kinetic -= c.dissipated;
                    tally.collisions += 1;
                    tally.normal_speed2 += gn * gn;
                    if c.guarded {
                        tally.guarded_normal_speed2 += gn * gn;
                    }
                    tally.energy_dissipated += c.dissipated;
                    tally.virial += dist * c.impulse.dot(n);
                    if self.plane_bins > 0 {
                        self.add_contact_to_planes(i, r, c.impulse, tally);
                    }
                    tally.guarded_contacts += c.guarded as u64;
                    self.counts.collisions += 1;
                    self.counts.guarded += c.guarded as u64;
                }
                self.g[i].count = self.g[i].count.wrapping_add(1);
                self.g[j].count = self.g[j].count.wrapping_add(1);
                self.predict::<BATH, INTRUDERS>(i);
                self.predict::<BATH, INTRUDERS>(j);
            }
            EventKind::Intruder => {
                let k = ev.other as usize;
                self.drift(i, te);
                let w = self.intruders[k];
                let r = self.min_image(self.g[i].pos - Vec2::new(w.x, w.y));
                let n = r * (1.0 / r.norm2().sqrt());
                if let Some(c) = contact::grain_intruder(
                    self.g[i].vel,
                    n,
                    self.alpha_intruder,
                    self.collapse_speed,
                ) {
                    self.g[i].vel += c.impulse;
                    self.kinetic -= c.dissipated;
                    tally.intruder_collisions += 1;
                    tally.energy_dissipated += c.dissipated;
                    tally.guarded_contacts += c.guarded as u64;
                    self.momentum += c.impulse;
                    let p = &mut tally.intruder_momentum[k];
                    p[0] -= c.impulse.x;
                    p[1] -= c.impulse.y;
                    if self.wall_bins > 0 {
                        tally.add_wall_impulse(k, [n.x, n.y], c.impulse.dot(n), self.wall_bins);
                    }
                    self.counts.intruder_collisions += 1;
                    self.counts.guarded += c.guarded as u64;
                }
                self.g[i].count = self.g[i].count.wrapping_add(1);
                self.predict::<BATH, INTRUDERS>(i);
            }
            EventKind::Kick => {
                let b = self.bath.expect("kicks are only scheduled with a bath");
                self.drift(i, te);
                let k = self.kick[i].count;
                let id = self.kick[i].id;
                let dp = bath::kick(&self.streams, id, k, b.tau, b.kick_variance()).dp;
                let v = self.g[i].vel;
                let de = v.dot(dp) + 0.5 * dp.norm2();
                self.g[i].vel = v + dp;
                self.kinetic += de;
                self.momentum += dp;
                tally.energy_injected += de;
                tally.kicks += 1;
                self.counts.kicks += 1;
                self.kick[i].count = k + 1;
                self.s[i].next_kick = te + bath::kick(&self.streams, id, k + 1, b.tau, 0.0).wait;
                self.g[i].count = self.g[i].count.wrapping_add(1);
                self.predict::<BATH, INTRUDERS>(i);
            }
            cross => {
                self.drift(i, te);
                if self.plane_bins > 0 {
                    self.add_crossing_to_planes(i, cross, tally);
                }
                self.cross(i, cross);
                self.counts.bookkeeping += 1;
                self.predict::<BATH, INTRUDERS>(i);
            }
        }
    }

    /// Adds to the plane stress the x-impulse of a contact whose line of
    /// centres crosses the midline or the edge: grain `i` at its position,
    /// its partner at `pos_i − r`, `impulse` the one grain `i` received.
    /// What the grain on the −x side loses, the one on the +x side gains:
    /// that is the momentum carried in +x.
    fn add_contact_to_planes(&self, i: usize, r: Vec2, impulse: Vec2, tally: &mut Tally) {
        let (xi, yi) = (self.g[i].pos.x, self.g[i].pos.y);
        let (xj, yj) = (xi - r.x, yi - r.y);
        // The x-momentum the −x grain gives the +x one.
        let carried = if xi < xj { -impulse.x } else { impulse.x };
        for (plane, x) in [(0, 0.5 * self.lx), (1, 0.0), (1, self.lx)] {
            if (xi - x) * (xj - x) < 0.0 {
                let y = yi + (x - xi) / (xj - xi) * (yj - yi);
                tally.add_plane_momentum(plane, true, y / self.ly, carried, self.plane_bins);
            }
        }
    }

    /// Adds to the plane stress the momentum m|v_x| of grain `i` crossing
    /// the midline or the edge: with an even number of columns
    /// ([`Cells::new`]) both are column boundaries, so the crossing is the
    /// cell event `kind` out of column 0, nx/2 − 1, nx/2 or nx − 1.
    fn add_crossing_to_planes(&self, i: usize, kind: EventKind, tally: &mut Tally) {
        let nx = self.cells.nx;
        let cx = self.s[i].cell as usize % nx;
        let plane = match kind {
            EventKind::CrossXPlus if cx + 1 == nx => 1,
            EventKind::CrossXPlus if cx + 1 == nx / 2 => 0,
            EventKind::CrossXMinus if cx == 0 => 1,
            EventKind::CrossXMinus if cx == nx / 2 => 0,
            _ => return,
        };
        let g = &self.g[i];
        tally.add_plane_momentum(
            plane,
            false,
            g.pos.y / self.ly,
            g.vel.x.abs(),
            self.plane_bins,
        );
    }

    /// Moves grain `i` into the neighbouring cell, wrapping its position
    /// when it leaves the box.
    fn cross(&mut self, i: usize, kind: EventKind) {
        let (nx, ny) = (self.cells.nx, self.cells.ny);
        let c = self.s[i].cell as usize;
        let (mut cx, mut cy) = (c % nx, c / nx);
        match kind {
            EventKind::CrossXPlus => {
                cx += 1;
                if cx == nx {
                    cx = 0;
                    self.g[i].pos.x -= self.lx;
                }
            }
            EventKind::CrossXMinus => {
                if cx == 0 {
                    cx = nx - 1;
                    self.g[i].pos.x += self.lx;
                } else {
                    cx -= 1;
                }
            }
            EventKind::CrossYPlus => {
                cy += 1;
                if cy == ny {
                    cy = 0;
                    self.g[i].pos.y -= self.ly;
                }
            }
            EventKind::CrossYMinus => {
                if cy == 0 {
                    cy = ny - 1;
                    self.g[i].pos.y += self.ly;
                } else {
                    cy -= 1;
                }
            }
            _ => unreachable!("only crossings move grains between cells"),
        }
        self.cells.remove(&mut self.g, i, c);
        self.enter_cell(i, cy * nx + cx);
    }

    /// Puts grain `i` into cell `c`'s list and records the cell in its
    /// scheduling record, the one place the engine keeps it.
    #[inline]
    fn enter_cell(&mut self, i: usize, c: usize) {
        self.cells.insert(&mut self.g, i, c);
        self.s[i].cell = c as u32;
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
        let n = self.g.len() as f64;
        let mean = self.g.iter().fold(Vec2::ZERO, |s, g| s + g.vel) * (1.0 / n);
        let before = self.kinetic;
        for g in &mut self.g {
            g.vel -= mean;
            g.count = g.count.wrapping_add(1);
        }
        self.recount();
        tally.energy_drift_removed += before - self.kinetic;
    }

    /// Synchronises all grains, rebases the clock and re-predicts every event.
    fn resync(&mut self) {
        self.synchronise();
        self.rebuild();
    }
}

/// Reorders `v` so that its k-th element is the old `v[order[k]]`.
fn permute<T: Copy>(v: &mut Vec<T>, order: &[u32]) {
    *v = pages::build(order.len(), |k| v[order[k] as usize]);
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
        if self.wall_bins > 0 {
            // Every bin present even in an interval no grain touched some
            // intruder in: a window's profile always has all of them.
            tally.size_wall_profile(self.intruders.len() * self.wall_bins);
        }
        if self.plane_bins > 0 {
            tally.size_plane_stress(self.plane_bins);
        }
        self.run_until(until, tally);
        if self.bath.is_some_and(|b| b.remove_drift) {
            self.synchronise();
            self.remove_drift(tally);
            self.rebuild();
        }
        // Exact kinetic energy and momentum at the end; the running values
        // drift by rounding, which would otherwise accumulate over long runs.
        self.recount();
        tally.kinetic_end = self.kinetic;
        debug_assert!(
            check::max_overlap(self) < 1e-8,
            "overlap {} at t = {}",
            check::max_overlap(self),
            self.absolute_time()
        );
        Ok(())
    }

    fn kinetic_energy(&self) -> Vec<f64> {
        vec![self.g.iter().map(|g| 0.5 * g.vel.norm2()).sum()]
    }

    fn counts(&self) -> EventCounts {
        self.counts
    }

    fn velocities(&mut self) -> Vec<Vec<Vec2>> {
        // Velocities change only at events, so no grain needs moving.
        vec![EventEngine::velocities(self)]
    }

    fn positions(&mut self) -> Vec<Vec<Vec2>> {
        // Each grain moved to the current time on its own, read-only: the
        // engine's state (and so the trajectory) is left as it is.
        vec![self.positions_now()]
    }

    fn snapshot(&mut self) -> Snapshot {
        self.resync();
        Snapshot {
            engine: "event".into(),
            time: self.absolute_time(),
            counts: self.counts,
            replicas: vec![ReplicaState {
                positions: self.g.iter().map(|g| g.pos).collect(),
                velocities: EventEngine::velocities(self),
                kick_counts: self.kick.iter().map(|k| k.count).collect(),
                stream_ids: self.kick.iter().map(|k| k.id).collect(),
                next_kick: self.s.iter().map(|s| s.next_kick).collect(),
                step: 0,
            }],
        }
    }

    fn restore(&mut self, s: &Snapshot) -> Result<()> {
        let n = self.g.len();
        let ok = s.engine == "event"
            && s.replicas.len() == 1
            && s.replicas[0].positions.len() == n
            && s.replicas[0].velocities.len() == n
            && s.replicas[0].kick_counts.len() == n
            && s.replicas[0].stream_ids.len() == n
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
        for (g, (&pos, &vel)) in self.g.iter_mut().zip(r.positions.iter().zip(&r.velocities)) {
            *g = Grain {
                pos,
                vel,
                ..Default::default()
            };
        }
        for (k, s) in self.s.iter_mut().enumerate() {
            self.kick[k] = KickStream {
                count: r.kick_counts[k],
                id: r.stream_ids[k],
            };
            s.next_kick = r.next_kick[k];
        }
        self.counts = s.counts;
        self.rebuild();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Override;

    /// Prefetching is only a hint: forced on in a small driven scene with
    /// intruders (where it is normally off), the trajectory is the same bit
    /// for bit as without it.
    #[test]
    fn prefetching_never_changes_a_trajectory() {
        let o: Vec<Override> = ["box.size=30", "intruders.separation=12"]
            .iter()
            .map(|s| s.parse().unwrap())
            .collect();
        let scene = crate::scene::preset("paper-l60", &o).unwrap();
        let run = |on: bool| {
            let mut e = EventEngine::new(&scene).unwrap();
            assert!(!e.prefetching, "a small scene should not prefetch");
            e.prefetching = on;
            let mut t = vec![Tally::start(scene.intruders.len(), 0.0)];
            e.advance(40.0 * scene.units.time, &mut t).unwrap();
            (e.positions_now(), e.velocities(), e.counts().total)
        };
        let (off, on) = (run(false), run(true));
        assert!(off.2 > 100_000, "only {} events", off.2);
        assert_eq!(off, on);
    }
}
