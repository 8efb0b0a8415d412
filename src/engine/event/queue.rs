//! The event queue: exactly one pending event time per grain, earliest
//! first, in O(1) amortised time per update. A calendar of time buckets
//! (Brown, Commun. ACM 31, 1220 (1988); as used for event-driven MD by
//! Paul, J. Comput. Phys. 221, 615 (2007)) holds the future, and only the
//! current bucket's few events sit in a small binary heap. A plain heap over
//! all grains costs log N cache misses per update, which at N = 10⁶ was half
//! of the engine's time.
//!
//! Buckets have width `w` and there are `M` of them (one lap covers M·w);
//! a grain whose bucket number b = ⌊(t − origin)/w⌋ is at most the current
//! bucket is in the heap, one within the next lap is in bucket b mod M, a
//! later one in an overflow list that is redistributed once per lap, and a
//! grain with no event (t = ∞) is parked apart. The width is chosen from the
//! events themselves at each [`EventQueue::reset`] so that a bucket holds a
//! few events.

const NONE: u32 = u32::MAX;
/// Average number of events per bucket aimed for.
const PER_BUCKET: f64 = 4.0;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Place {
    Heap,
    Bucket,
    Overflow,
    Never,
}

/// A grain's entry: all it needs on one cache line.
#[derive(Debug, Clone, Copy)]
struct Node {
    time: f64,
    /// Heap position (in the heap) or bucket slot (in a bucket).
    pos: u32,
    prev: u32,
    next: u32,
    place: Place,
}

/// One pending event time per grain, earliest first.
#[derive(Debug, Clone)]
pub struct EventQueue {
    node: Vec<Node>,
    heads: Vec<u32>,
    overflow: u32,
    heap: Vec<(f64, u32)>,
    origin: f64,
    inv_width: f64,
    cur: i64,
    pending: usize,
}

impl EventQueue {
    /// A queue for `n` grains, none with an event.
    pub fn new(n: usize) -> Self {
        let m = (n / 2).next_power_of_two().max(16);
        EventQueue {
            node: vec![
                Node {
                    time: f64::INFINITY,
                    pos: 0,
                    prev: NONE,
                    next: NONE,
                    place: Place::Never,
                };
                n
            ],
            heads: vec![NONE; m],
            overflow: NONE,
            heap: Vec::new(),
            origin: 0.0,
            inv_width: 1.0,
            cur: 0,
            pending: 0,
        }
    }

    /// Empties the queue and restarts the calendar at time `now`, with
    /// buckets sized for events `mean_wait` apart per grain on average.
    pub fn reset(&mut self, now: f64, mean_wait: f64) {
        let n = self.node.len().max(1) as f64;
        let width = if mean_wait.is_finite() && mean_wait > 0.0 {
            PER_BUCKET * mean_wait / n
        } else {
            1.0
        };
        for node in &mut self.node {
            node.time = f64::INFINITY;
            node.place = Place::Never;
        }
        self.heads.fill(NONE);
        self.overflow = NONE;
        self.heap.clear();
        self.origin = now;
        self.inv_width = 1.0 / width;
        self.cur = 0;
        self.pending = 0;
    }

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        self.node.capacity() * std::mem::size_of::<Node>()
            + 4 * self.heads.capacity()
            + 16 * self.heap.capacity()
    }

    /// The earliest (time, grain), or `None` if no grain has an event.
    #[inline]
    pub fn top(&mut self) -> Option<(f64, usize)> {
        while self.heap.is_empty() {
            if self.pending == 0 {
                return None;
            }
            self.advance_bucket();
        }
        let (t, id) = self.heap[0];
        Some((t, id as usize))
    }

    /// The event time of grain `id`.
    #[cfg(test)]
    pub fn time_of(&self, id: usize) -> f64 {
        self.node[id].time
    }

    /// Sets grain `id`'s event time.
    #[inline]
    pub fn update(&mut self, id: usize, t: f64) {
        self.remove(id);
        self.node[id].time = t;
        if !t.is_finite() {
            return;
        }
        self.pending += 1;
        let b = self.bucket_of(t);
        if b <= self.cur {
            self.heap_push(id, t);
        } else if b < self.cur + self.heads.len() as i64 {
            self.list_push(id, Place::Bucket, (b as usize) & (self.heads.len() - 1));
        } else {
            self.list_push(id, Place::Overflow, 0);
        }
    }

    #[inline]
    fn bucket_of(&self, t: f64) -> i64 {
        ((t - self.origin) * self.inv_width)
            .floor()
            .max(-1.0)
            .min(i64::MAX as f64 / 2.0) as i64
    }

    /// Moves to the next bucket and puts its grains into the heap; at the
    /// start of each lap, overflow grains within the lap go to their buckets.
    fn advance_bucket(&mut self) {
        self.cur += 1;
        let m = self.heads.len() as i64;
        if self.cur % m == 0 {
            let mut i = self.overflow;
            while i != NONE {
                let nxt = self.node[i as usize].next;
                let b = self.bucket_of(self.node[i as usize].time);
                if b < self.cur + m {
                    let t = self.node[i as usize].time;
                    self.update(i as usize, t);
                }
                i = nxt;
            }
        }
        let slot = (self.cur as usize) & (self.heads.len() - 1);
        let mut i = self.heads[slot];
        self.heads[slot] = NONE;
        while i != NONE {
            let nxt = self.node[i as usize].next;
            let t = self.node[i as usize].time;
            self.heap_push(i as usize, t);
            i = nxt;
        }
    }

    /// Takes grain `id` out of wherever it is.
    #[inline]
    fn remove(&mut self, id: usize) {
        match self.node[id].place {
            Place::Never => return,
            Place::Heap => self.heap_remove(id),
            Place::Bucket | Place::Overflow => {
                let (p, n) = (self.node[id].prev, self.node[id].next);
                if p != NONE {
                    self.node[p as usize].next = n;
                } else if self.node[id].place == Place::Bucket {
                    self.heads[self.node[id].pos as usize] = n;
                } else {
                    self.overflow = n;
                }
                if n != NONE {
                    self.node[n as usize].prev = p;
                }
            }
        }
        self.node[id].place = Place::Never;
        self.pending -= 1;
    }

    #[inline]
    fn list_push(&mut self, id: usize, place: Place, slot: usize) {
        let head = if place == Place::Bucket {
            &mut self.heads[slot]
        } else {
            &mut self.overflow
        };
        let h = *head;
        *head = id as u32;
        self.node[id].prev = NONE;
        self.node[id].next = h;
        if h != NONE {
            self.node[h as usize].prev = id as u32;
        }
        self.node[id].place = place;
        self.node[id].pos = slot as u32;
    }

    #[inline]
    fn heap_push(&mut self, id: usize, t: f64) {
        self.node[id].place = Place::Heap;
        self.heap.push((t, id as u32));
        let s = self.heap.len() - 1;
        self.node[id].pos = s as u32;
        self.sift_up(s);
    }

    #[inline]
    fn heap_remove(&mut self, id: usize) {
        let s = self.node[id].pos as usize;
        let last = self.heap.pop().expect("a grain in the heap");
        if s < self.heap.len() {
            self.heap[s] = last;
            self.node[last.1 as usize].pos = s as u32;
            self.sift_up(s);
            let s = self.node[last.1 as usize].pos as usize;
            self.sift_down(s);
        }
    }

    #[inline]
    fn place_at(&mut self, s: usize, e: (f64, u32)) {
        self.heap[s] = e;
        self.node[e.1 as usize].pos = s as u32;
    }

    fn sift_up(&mut self, mut s: usize) {
        let e = self.heap[s];
        while s > 0 {
            let p = (s - 1) / 2;
            if self.heap[p].0 <= e.0 {
                break;
            }
            let pe = self.heap[p];
            self.place_at(s, pe);
            s = p;
        }
        self.place_at(s, e);
    }

    fn sift_down(&mut self, mut s: usize) {
        let e = self.heap[s];
        let n = self.heap.len();
        loop {
            let l = 2 * s + 1;
            if l >= n {
                break;
            }
            let c = if l + 1 < n && self.heap[l + 1].0 < self.heap[l].0 {
                l + 1
            } else {
                l
            };
            if self.heap[c].0 >= e.0 {
                break;
            }
            let ce = self.heap[c];
            self.place_at(s, ce);
            s = c;
        }
        self.place_at(s, e);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against a brute-force minimum over all grains, through random
    /// updates that land in the heap, the buckets, the overflow and ∞,
    /// while the clock moves forward as a simulation's would.
    #[test]
    fn top_is_always_the_earliest_time_through_random_updates() {
        let n = 257;
        let mut q = EventQueue::new(n);
        q.reset(0.0, 1.0);
        let mut times = vec![f64::INFINITY; n];
        let mut s: u64 = 99;
        let mut rnd = move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        for (i, slot) in times.iter_mut().enumerate() {
            let t = 3.0 * rnd();
            q.update(i, t);
            *slot = t;
        }
        let mut now = 0.0;
        for step in 0..50_000 {
            let want = times.iter().copied().fold(f64::INFINITY, f64::min);
            let (t, id) = q.top().expect("events pending");
            assert_eq!(t, want, "step {step}");
            assert_eq!(times[id], t);
            assert!(t >= now);
            now = t;
            // Reschedule the earliest grain (and sometimes another one) at a
            // later time: near, far (overflow), or never.
            let u = rnd();
            let dt = if u < 0.02 {
                f64::INFINITY
            } else if u < 0.1 {
                400.0 * rnd()
            } else {
                2.0 * rnd()
            };
            q.update(id, now + dt);
            times[id] = now + dt;
            if rnd() < 0.3 {
                let j = (rnd() * n as f64) as usize % n;
                let t = now + 5.0 * rnd();
                q.update(j, t);
                times[j] = t;
            }
        }
        assert!((0..n).all(|i| q.time_of(i) == times[i]));
    }
}
