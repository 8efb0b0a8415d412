//! Indexed 4-ary min-heap with exactly one entry per grain (its next event).
//! Updating a grain's event time moves its entry up or down; the earliest
//! event is at the root. Keys sit in the heap array itself so sifting reads
//! contiguous memory.

#[derive(Debug, Clone, Copy)]
struct Entry {
    t: f64,
    id: u32,
}

/// One pending event time per grain, earliest first.
#[derive(Debug, Clone)]
pub struct EventQueue {
    heap: Vec<Entry>,
    slot: Vec<u32>,
}

const ARITY: usize = 4;

impl EventQueue {
    /// A queue for `n` grains, all at time +∞.
    pub fn new(n: usize) -> Self {
        EventQueue {
            heap: (0..n as u32)
                .map(|id| Entry {
                    t: f64::INFINITY,
                    id,
                })
                .collect(),
            slot: (0..n as u32).collect(),
        }
    }

    /// The earliest (time, grain), if any grain exists.
    #[inline]
    pub fn top(&self) -> Option<(f64, usize)> {
        self.heap.first().map(|e| (e.t, e.id as usize))
    }

    /// The event time of grain `id`.
    #[cfg(test)]
    pub fn time_of(&self, id: usize) -> f64 {
        self.heap[self.slot[id] as usize].t
    }

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        self.heap.capacity() * std::mem::size_of::<Entry>() + self.slot.capacity() * 4
    }

    /// Sets grain `id`'s event time.
    #[inline]
    pub fn update(&mut self, id: usize, t: f64) {
        let s = self.slot[id] as usize;
        let old = self.heap[s].t;
        self.heap[s].t = t;
        if t < old {
            self.sift_up(s);
        } else {
            self.sift_down(s);
        }
    }

    #[inline]
    fn place(&mut self, s: usize, e: Entry) {
        self.heap[s] = e;
        self.slot[e.id as usize] = s as u32;
    }

    fn sift_up(&mut self, mut s: usize) {
        let e = self.heap[s];
        while s > 0 {
            let p = (s - 1) / ARITY;
            if self.heap[p].t <= e.t {
                break;
            }
            let pe = self.heap[p];
            self.place(s, pe);
            s = p;
        }
        self.place(s, e);
    }

    fn sift_down(&mut self, mut s: usize) {
        let e = self.heap[s];
        let n = self.heap.len();
        loop {
            let first = ARITY * s + 1;
            if first >= n {
                break;
            }
            let last = (first + ARITY).min(n);
            let mut best = first;
            let mut bt = self.heap[first].t;
            for c in first + 1..last {
                let ct = self.heap[c].t;
                if ct < bt {
                    best = c;
                    bt = ct;
                }
            }
            if bt >= e.t {
                break;
            }
            let be = self.heap[best];
            self.place(s, be);
            s = best;
        }
        self.place(s, e);
    }

    /// Checks the heap property and the slot index (for tests).
    #[cfg(test)]
    pub fn is_consistent(&self) -> bool {
        (1..self.heap.len()).all(|s| self.heap[(s - 1) / ARITY].t <= self.heap[s].t)
            && self
                .heap
                .iter()
                .enumerate()
                .all(|(s, e)| self.slot[e.id as usize] as usize == s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn root_is_always_the_minimum_after_random_updates() {
        let n = 257;
        let mut q = EventQueue::new(n);
        let mut times = vec![f64::INFINITY; n];
        let mut s: u64 = 99;
        for _ in 0..20_000 {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let id = (s >> 33) as usize % n;
            let t = ((s >> 11) & 0xffff) as f64;
            q.update(id, t);
            times[id] = t;
            let (tmin, _) = q.top().unwrap();
            assert_eq!(tmin, times.iter().copied().fold(f64::INFINITY, f64::min));
        }
        assert!(q.is_consistent());
        assert!((0..n).all(|i| q.time_of(i) == times[i]));
    }
}
