//! The event queue: exactly one pending event time per grain, earliest
//! first, in O(1) amortised time per update. A calendar of time buckets
//! (Brown, Commun. ACM 31, 1220 (1988); as used for event-driven MD by
//! Paul, J. Comput. Phys. 221, 615 (2007)) holds the future, and only the
//! current bucket's few events sit in a small binary heap.
//!
//! Buckets have width `w` and there are `M` of them (one lap covers M·w);
//! an event whose bucket number b = ⌊(t − origin)/w⌋ is at most the current
//! bucket goes to the heap, one within the next lap to bucket b mod M, a
//! later one to an overflow list that is refiled once per lap.
//!
//! Deletion is lazy: rescheduling a grain only files a new entry; the old
//! entry stays where it is and is recognised as stale when its bucket is
//! opened (its grain's event time no longer falls in the bucket) or when it
//! reaches the top of the heap (its time is no longer the grain's). The
//! event times themselves are the engine's ([`EventTimes`]): the queue
//! keeps no copy, so checking an entry reads the record the event will read
//! anyway. So an update writes one time and appends one id to one bucket,
//! instead of unlinking the grain from a list — at N = 10⁶ each of those
//! list neighbours was a cache miss. Buckets are fixed arrays of grain ids,
//! one per cache line, so the grains of the next buckets can be read
//! ahead of time (see `upcoming`) for prefetching; a full bucket spills into
//! a small heap ordered by bucket number.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// One lap of the calendar spans this many mean waits between a grain's
/// events, so that few events lie beyond it (in the overflow). With one
/// bucket per g grains that is about 2g live events per bucket.
const LAP_WAITS: f64 = 2.0;
/// Entries deferred at most (a bucket holds a few events, so this is
/// reached only when many grains are filed at once, as in a rebuild).
const DEFER_AT_MOST: usize = 64;
/// Entries a bucket holds before it spills (live ones and stale ones).
const SLOTS: usize = 15;

/// One time bucket: the grains filed in it, some of them stale.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
struct Bucket {
    len: u32,
    ids: [u32; SLOTS],
}

const EMPTY: Bucket = Bucket {
    len: 0,
    ids: [0; SLOTS],
};

/// Each grain's pending event time (∞: none), which every entry is checked
/// against.
pub trait EventTimes {
    /// Grain `id`'s event time.
    fn event_time(&self, id: usize) -> f64;
}

/// One pending event time per grain, earliest first.
#[derive(Debug, Clone)]
pub struct EventQueue {
    buckets: Vec<Bucket>,
    /// Entries of full buckets: (bucket number, grain).
    spill: BinaryHeap<Reverse<(i64, u32)>>,
    /// Entries beyond the current lap: (time, grain).
    overflow: Vec<(f64, u32)>,
    /// Entries for later buckets of this lap not yet written into them:
    /// (bucket number, grain). Filing waits until the next bucket opens, so
    /// that the bucket's cache line, asked for when the entry was made, has
    /// arrived by then.
    deferred: Vec<(i64, u32)>,
    /// The current bucket's entries, a binary min-heap on (time, grain).
    heap: Vec<(f64, u32)>,
    origin: f64,
    inv_width: f64,
    cur: i64,
    /// Entries filed and not yet dropped, live or stale: when none is
    /// left, no grain has an event.
    entries: usize,
}

impl EventQueue {
    /// A queue for `n` grains, none with an event, with a bucket per
    /// `grains_per_bucket` grains (about; see [`LAP_WAITS`]).
    pub fn new(n: usize, grains_per_bucket: usize) -> Self {
        let m = bucket_count(n, grains_per_bucket);
        EventQueue {
            buckets: super::pages::build(m, |_| EMPTY),
            spill: BinaryHeap::new(),
            overflow: Vec::new(),
            deferred: Vec::new(),
            heap: Vec::new(),
            origin: 0.0,
            inv_width: 1.0,
            cur: 0,
            entries: 0,
        }
    }

    /// Bytes that `EventQueue::new(n, grains_per_bucket)` holds, without
    /// building it.
    pub fn bytes_for(n: usize, grains_per_bucket: usize) -> usize {
        bucket_count(n, grains_per_bucket) * std::mem::size_of::<Bucket>()
    }

    /// Empties the queue and restarts the calendar at time `now`, with
    /// buckets sized for events `mean_wait` apart per grain on average.
    pub fn reset(&mut self, now: f64, mean_wait: f64) {
        let m = self.buckets.len() as f64;
        let width = if mean_wait.is_finite() && mean_wait > 0.0 {
            LAP_WAITS * mean_wait / m
        } else {
            1.0
        };
        self.buckets.fill(EMPTY);
        // Fresh lists, so that what a filing of all grains at once left in
        // them (the first pass of a rebuild) does not stay allocated.
        self.spill = BinaryHeap::new();
        self.overflow = Vec::new();
        self.deferred = Vec::new();
        self.heap = Vec::new();
        self.origin = now;
        self.inv_width = 1.0 / width;
        self.cur = 0;
        self.entries = 0;
    }

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        use std::mem::size_of;
        self.buckets.capacity() * size_of::<Bucket>()
            + self.spill.capacity() * 16
            + self.overflow.capacity() * 16
            + self.deferred.capacity() * 16
            + self.heap.capacity() * 16
    }

    /// The earliest (time, grain) of `times`, or `None` if no grain has an
    /// event.
    #[inline]
    pub fn top<T: EventTimes + ?Sized>(&mut self, times: &T) -> Option<(f64, usize)> {
        loop {
            while self.heap.is_empty() {
                if self.entries == 0 {
                    return None;
                }
                self.advance_bucket(times);
            }
            let (t, id) = self.heap[0];
            if times.event_time(id as usize) == t {
                return Some((t, id as usize));
            }
            self.heap_pop();
            self.entries -= 1;
        }
    }

    /// The current bucket's number: it changes when the next bucket opens.
    #[inline]
    pub fn current(&self) -> i64 {
        self.cur
    }

    /// The grains filed so far in the bucket `ahead` buckets after the
    /// current one (some may be stale): those whose events come next.
    #[inline]
    pub fn upcoming(&self, ahead: i64) -> &[u32] {
        let b = &self.buckets[self.slot(self.cur + ahead)];
        &b.ids[..b.len as usize]
    }

    /// Asks for the cache line of the bucket `ahead` buckets on.
    #[inline(always)]
    pub fn prefetch_bucket(&self, ahead: i64) {
        super::prefetch::prefetch(&self.buckets[self.slot(self.cur + ahead)]);
    }

    /// Files grain `id`'s new event time `t` (already the grain's in the
    /// engine's [`EventTimes`]); its earlier entries become stale.
    #[inline]
    pub fn update(&mut self, id: usize, t: f64) {
        if !t.is_finite() {
            return;
        }
        self.entries += 1;
        let b = self.bucket_of(t);
        if b > self.cur + 1 && b < self.cur + self.buckets.len() as i64 {
            if self.deferred.len() == DEFER_AT_MOST {
                self.file_deferred();
            }
            super::prefetch::prefetch(&self.buckets[self.slot(b)]);
            self.deferred.push((b, id as u32));
        } else {
            self.file(id, t);
        }
    }

    /// Files an entry for grain `id` at time `t`.
    #[inline]
    fn file(&mut self, id: usize, t: f64) {
        let b = self.bucket_of(t);
        if b <= self.cur {
            self.heap_push((t, id as u32));
        } else if b < self.cur + self.buckets.len() as i64 {
            self.put(b, id as u32);
        } else {
            self.overflow.push((t, id as u32));
        }
    }

    /// Writes the deferred entries into their buckets.
    fn file_deferred(&mut self) {
        for k in 0..self.deferred.len() {
            let (b, id) = self.deferred[k];
            self.put(b, id);
        }
        self.deferred.clear();
    }

    /// Writes an entry for grain `id` into bucket `b` of this lap.
    #[inline]
    fn put(&mut self, b: i64, id: u32) {
        let slot = self.slot(b);
        let bk = &mut self.buckets[slot];
        if (bk.len as usize) < SLOTS {
            bk.ids[bk.len as usize] = id;
            bk.len += 1;
        } else {
            self.spill.push(Reverse((b, id)));
        }
    }

    #[inline]
    fn slot(&self, b: i64) -> usize {
        (b as usize) & (self.buckets.len() - 1)
    }

    #[inline]
    fn bucket_of(&self, t: f64) -> i64 {
        ((t - self.origin) * self.inv_width)
            .floor()
            .max(-1.0)
            .min(i64::MAX as f64 / 2.0) as i64
    }

    /// Whether grain `id` has an event in bucket `b`, and its time.
    #[inline]
    fn live_in<T: EventTimes + ?Sized>(&self, times: &T, id: u32, b: i64) -> Option<f64> {
        let t = times.event_time(id as usize);
        (t.is_finite() && self.bucket_of(t) == b).then_some(t)
    }

    /// Moves to the next bucket and puts its live entries into the heap; at
    /// the start of each lap, overflow entries within the lap are filed.
    fn advance_bucket<T: EventTimes + ?Sized>(&mut self, times: &T) {
        self.file_deferred();
        self.cur += 1;
        let m = self.buckets.len() as i64;
        if self.cur % m == 0 {
            let mut over = std::mem::take(&mut self.overflow);
            over.retain(|&(t, id)| {
                if times.event_time(id as usize) != t {
                    self.entries -= 1;
                    return false;
                }
                if self.bucket_of(t) < self.cur + m {
                    self.file(id as usize, t);
                    return false;
                }
                true
            });
            self.overflow = over;
        }
        let slot = self.slot(self.cur);
        let bk = std::mem::replace(&mut self.buckets[slot], EMPTY);
        for &id in &bk.ids[..bk.len as usize] {
            match self.live_in(times, id, self.cur) {
                Some(t) => self.heap_push((t, id)),
                None => self.entries -= 1,
            }
        }
        while let Some(&Reverse((b, id))) = self.spill.peek() {
            if b > self.cur {
                break;
            }
            self.spill.pop();
            match self.live_in(times, id, b) {
                Some(t) => self.heap_push((t, id)),
                None => self.entries -= 1,
            }
        }
    }

    #[inline]
    fn heap_push(&mut self, e: (f64, u32)) {
        self.heap.push(e);
        let mut s = self.heap.len() - 1;
        while s > 0 {
            let p = (s - 1) / 2;
            if !less(e, self.heap[p]) {
                break;
            }
            self.heap[s] = self.heap[p];
            s = p;
        }
        self.heap[s] = e;
    }

    #[inline]
    fn heap_pop(&mut self) {
        let last = self.heap.pop().expect("a non-empty heap");
        let n = self.heap.len();
        if n == 0 {
            return;
        }
        let mut s = 0;
        loop {
            let l = 2 * s + 1;
            if l >= n {
                break;
            }
            let c = if l + 1 < n && less(self.heap[l + 1], self.heap[l]) {
                l + 1
            } else {
                l
            };
            if !less(self.heap[c], last) {
                break;
            }
            self.heap[s] = self.heap[c];
            s = c;
        }
        self.heap[s] = last;
    }
}

/// Buckets for `n` grains, `grains_per_bucket` to a bucket: the power of
/// two nearest to n / grains_per_bucket (0.71 … 1.41 times it), since
/// rounding always up could double the buckets' memory.
fn bucket_count(n: usize, grains_per_bucket: usize) -> usize {
    let want = n / grains_per_bucket.max(1);
    let up = want.next_power_of_two().max(16);
    if up > 16 && (up as f64) > std::f64::consts::SQRT_2 * want as f64 {
        up / 2
    } else {
        up
    }
}

/// Heap order: earlier time first, ties by grain index (so the order of
/// simultaneous events does not depend on the heap's history).
#[inline]
fn less(a: (f64, u32), b: (f64, u32)) -> bool {
    a.0 < b.0 || (a.0 == b.0 && a.1 < b.1)
}

#[cfg(test)]
mod tests {
    use super::*;

    impl EventTimes for [f64] {
        fn event_time(&self, id: usize) -> f64 {
            self[id]
        }
    }

    /// Drives a queue of `n` grains against a brute-force minimum over all
    /// grains, rescheduling with waits drawn by `wait` (given a uniform
    /// draw), while the clock moves forward as a simulation's would.
    /// Returns the largest spill seen.
    fn against_brute_force(
        n: usize,
        mut wait: impl FnMut(&mut dyn FnMut() -> f64) -> f64,
    ) -> usize {
        let mut q = EventQueue::new(n, 1);
        q.reset(0.0, 1.0);
        let mut times = vec![f64::INFINITY; n];
        let mut s: u64 = 99;
        let mut rnd = move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        for (i, t) in times.iter_mut().enumerate() {
            *t = 3.0 * rnd();
            q.update(i, *t);
        }
        let mut now = 0.0;
        let mut spilled = 0;
        for step in 0..50_000 {
            let want = times.iter().copied().fold(f64::INFINITY, f64::min);
            let (t, id) = q.top(&times[..]).expect("events pending");
            assert_eq!(t, want, "step {step}");
            assert_eq!(times[id], t);
            assert!(t >= now);
            now = t;
            let dt = wait(&mut rnd);
            times[id] = now + dt;
            q.update(id, now + dt);
            if rnd() < 0.3 {
                let j = (rnd() * n as f64) as usize % n;
                let t = now + wait(&mut rnd).min(5.0);
                times[j] = t;
                q.update(j, t);
            }
            spilled = spilled.max(q.spill.len());
        }
        // Drained, the queue yields every remaining event once, in order.
        let mut last = now;
        while let Some((t, id)) = q.top(&times[..]) {
            assert!(t >= last);
            last = t;
            times[id] = f64::INFINITY;
        }
        assert!(times.iter().all(|t| t.is_infinite()));
        spilled
    }

    /// The size a queue is planned with is the size it is built with.
    #[test]
    fn bytes_for_is_what_a_new_queue_holds() {
        for n in [0, 1, 17, 1000, 1 << 14, 300_000] {
            for g in [1, 2, 4] {
                assert_eq!(
                    EventQueue::bytes_for(n, g),
                    EventQueue::new(n, g).memory_bytes(),
                    "n = {n}, {g} grains per bucket"
                );
            }
        }
    }

    /// Rescheduled events land in the heap, the buckets, the overflow and
    /// ∞, and stale entries pile up behind them.
    #[test]
    fn top_is_always_the_earliest_time_through_random_updates() {
        against_brute_force(257, |rnd| {
            let u = rnd();
            if u < 0.02 {
                f64::INFINITY
            } else if u < 0.1 {
                400.0 * rnd()
            } else {
                2.0 * rnd()
            }
        });
    }

    /// Events crowded onto a few exact times overfill their buckets (the
    /// spill path) and tie (the order by grain).
    #[test]
    fn top_is_the_earliest_time_when_buckets_overfill_and_times_tie() {
        let spilled = against_brute_force(257, |rnd| 0.25 * (1.0 + (4.0 * rnd()).floor()));
        assert!(spilled > 0, "the spill path was not exercised");
    }
}
