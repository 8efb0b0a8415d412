//! Independent replicas of a one-replica engine advanced together on worker
//! threads: the event engine's `run.replicas`. Each replica owns its grains
//! and random streams, and every call moves all replicas to the same time
//! before it returns, so the run loop sees one engine of R replicas (as on
//! the GPU engine) and the results do not depend on the thread count.
//!
//! Replica r lives on thread r mod T for the whole run (thread 0 is the
//! caller's): a replica handed to whichever thread is free at each interval
//! finds its grains in another core's cache, which costs more than the
//! threads gain (measured in the README, "Using every core").

use super::{Engine, EventCounts, Snapshot};
use crate::error::{Error, Result};
use crate::observe::Tally;
use crate::physics::Vec2;
use std::sync::Arc;
use std::sync::mpsc::{Receiver, Sender, channel};
use std::thread::JoinHandle;

/// Work for a thread's replicas; it sends its own answer.
type Job<E> = Box<dyn FnOnce(&mut Vec<E>) + Send>;

/// A thread that owns replicas w, w + T, w + 2T, … and runs jobs on them.
struct Worker<E> {
    jobs: Option<Sender<Job<E>>>,
    handle: Option<JoinHandle<()>>,
}

impl<E> Drop for Worker<E> {
    fn drop(&mut self) {
        // Closing the channel ends the thread's loop.
        self.jobs = None;
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

/// R copies of an engine of one replica on up to T threads.
pub struct Replicas<E: Engine + Send + 'static> {
    /// Replicas 0, T, 2T, …: run on the calling thread.
    own: Vec<E>,
    /// Thread w (from 1) holds replicas w, w + T, ….
    workers: Vec<Worker<E>>,
    count: usize,
    /// Engine time of every replica (they move together).
    time: f64,
    /// Each replica's counts after the latest call that changed them.
    counts: Vec<EventCounts>,
    /// Counts restored from a snapshot: the snapshot holds the sum over
    /// replicas, which is what [`Engine::counts`] reports, so the copies
    /// restart their own counts from zero and this is added back.
    restored: EventCounts,
}

impl<E: Engine + Send + 'static> Replicas<E> {
    /// Builds replica r with `build(r)` for r in 0..count, each on the
    /// thread that will run it (so that its memory is first touched
    /// there), on up to `threads` threads.
    pub fn new(
        count: u32,
        threads: usize,
        build: impl Fn(u32) -> Result<E> + Send + Sync + 'static,
    ) -> Result<Self> {
        let count = count.max(1) as usize;
        let threads = threads.clamp(1, count);
        let build = Arc::new(build);
        let mut workers = Vec::with_capacity(threads - 1);
        let mut built: Vec<Receiver<Result<()>>> = Vec::new();
        for w in 1..threads {
            let (jobs, inbox) = channel::<Job<E>>();
            let (ready, answer) = channel();
            let build = build.clone();
            let handle = std::thread::Builder::new()
                .name(format!("replicas-{w}"))
                .spawn(move || {
                    let mine: Result<Vec<E>> = (w..count)
                        .step_by(threads)
                        .map(|r| build(r as u32))
                        .collect();
                    let mut mine = match mine {
                        Ok(m) => {
                            let _ = ready.send(Ok(()));
                            m
                        }
                        Err(e) => {
                            let _ = ready.send(Err(e));
                            return;
                        }
                    };
                    for job in inbox {
                        job(&mut mine);
                    }
                })
                .map_err(|e| Error::Runtime(format!("cannot start a replica thread: {e}")))?;
            workers.push(Worker {
                jobs: Some(jobs),
                handle: Some(handle),
            });
            built.push(answer);
        }
        let own: Result<Vec<E>> = (0..count)
            .step_by(threads)
            .map(|r| build(r as u32))
            .collect();
        for answer in built {
            answer
                .recv()
                .map_err(|_| Error::Runtime("a replica thread stopped while building".into()))??;
        }
        let own = own?;
        let mut r = Replicas {
            time: own[0].time(),
            own,
            workers,
            count,
            counts: vec![EventCounts::default(); count],
            restored: EventCounts::default(),
        };
        r.counts = r.on_all(|_, e| e.counts());
        Ok(r)
    }

    fn threads(&self) -> usize {
        self.workers.len() + 1
    }

    /// `f(r, replica r)` for every replica, each on its thread; the results
    /// in replica order.
    fn on_all<R, F>(&mut self, f: F) -> Vec<R>
    where
        R: Send + 'static,
        F: Fn(usize, &mut E) -> R + Send + Sync + 'static,
    {
        let t = self.threads();
        let f = Arc::new(f);
        let mut answers = Vec::with_capacity(self.workers.len());
        for (k, w) in self.workers.iter().enumerate() {
            let (tx, rx) = channel::<Vec<R>>();
            let f = f.clone();
            let first = k + 1;
            let job: Job<E> = Box::new(move |mine: &mut Vec<E>| {
                let out = mine
                    .iter_mut()
                    .enumerate()
                    .map(|(j, e)| f(first + j * t, e))
                    .collect();
                let _ = tx.send(out);
            });
            w.jobs
                .as_ref()
                .expect("a worker's channel is open while it lives")
                .send(job)
                .expect("a replica thread ended early");
            answers.push(rx);
        }
        let mine: Vec<R> = self
            .own
            .iter_mut()
            .enumerate()
            .map(|(j, e)| f(j * t, e))
            .collect();
        let mut per_thread: Vec<std::vec::IntoIter<R>> = vec![mine.into_iter()];
        for rx in answers {
            per_thread.push(
                rx.recv()
                    .expect("a replica thread panicked (see its message above)")
                    .into_iter(),
            );
        }
        (0..self.count)
            .map(|r| per_thread[r % t].next().expect("one answer per replica"))
            .collect()
    }

    /// Like [`Replicas::on_all`] for `&self`-only work: asks the threads
    /// for each replica's answer.
    fn ask<R, F>(&self, f: F) -> Vec<R>
    where
        R: Send + 'static,
        F: Fn(&E) -> R + Send + Sync + 'static,
    {
        let t = self.threads();
        let f = Arc::new(f);
        let answers: Vec<Receiver<Vec<R>>> = self
            .workers
            .iter()
            .map(|w| {
                let (tx, rx) = channel::<Vec<R>>();
                let f = f.clone();
                let job: Job<E> = Box::new(move |mine: &mut Vec<E>| {
                    let _ = tx.send(mine.iter().map(|e| f(e)).collect());
                });
                w.jobs
                    .as_ref()
                    .expect("a worker's channel is open while it lives")
                    .send(job)
                    .expect("a replica thread ended early");
                rx
            })
            .collect();
        let mut per_thread: Vec<std::vec::IntoIter<R>> = vec![
            self.own
                .iter()
                .map(|e| f(e))
                .collect::<Vec<R>>()
                .into_iter(),
        ];
        for rx in answers {
            per_thread.push(
                rx.recv()
                    .expect("a replica thread panicked (see its message above)")
                    .into_iter(),
            );
        }
        (0..self.count)
            .map(|r| per_thread[r % t].next().expect("one answer per replica"))
            .collect()
    }
}

impl<E: Engine + Send + 'static> Engine for Replicas<E> {
    fn name(&self) -> &'static str {
        self.own[0].name()
    }

    fn time(&self) -> f64 {
        self.time
    }

    fn replicas(&self) -> u32 {
        self.count as u32
    }

    fn advance(&mut self, until: f64, tallies: &mut [Tally]) -> Result<()> {
        if tallies.len() < self.count {
            return Err(Error::Runtime(format!(
                "{} tallies for {} replicas",
                tallies.len(),
                self.count
            )));
        }
        // Each thread gets its replicas' tallies and hands them back filled.
        let start: Arc<Vec<Tally>> = Arc::new(tallies[..self.count].to_vec());
        let done = self.on_all(move |r, e| {
            let mut t = [start[r].clone()];
            e.advance(until, &mut t)
                .map(|()| (t.into_iter().next().expect("one tally"), e.counts()))
        });
        let mut first_error = None;
        for (r, d) in done.into_iter().enumerate() {
            match d {
                Ok((t, c)) => {
                    tallies[r] = t;
                    self.counts[r] = c;
                }
                Err(e) => {
                    first_error.get_or_insert(e);
                }
            }
        }
        self.time = self.own[0].time();
        first_error.map_or(Ok(()), Err)
    }

    fn kinetic_energy(&self) -> Vec<f64> {
        self.ask(|e| e.kinetic_energy())
            .into_iter()
            .flatten()
            .collect()
    }

    fn velocities(&mut self) -> Vec<Vec<Vec2>> {
        self.on_all(|_, e| e.velocities())
            .into_iter()
            .flatten()
            .collect()
    }

    fn positions(&mut self) -> Vec<Vec<Vec2>> {
        self.on_all(|_, e| e.positions())
            .into_iter()
            .flatten()
            .collect()
    }

    fn counts(&self) -> EventCounts {
        self.counts.iter().fold(self.restored, |sum, c| sum.plus(c))
    }

    fn snapshot(&mut self) -> Snapshot {
        // Each replica resynchronises its grains (a sort and a prediction of
        // every event) on its own thread.
        let parts = self.on_all(|_, e| e.snapshot());
        Snapshot {
            engine: parts[0].engine.clone(),
            time: parts[0].time,
            counts: self.counts(),
            replicas: parts.into_iter().flat_map(|s| s.replicas).collect(),
        }
    }

    fn restore(&mut self, s: &Snapshot) -> Result<()> {
        if s.replicas.len() != self.count {
            return Err(Error::input(
                "snapshot",
                format!(
                    "holds {} replicas, this scene runs {}",
                    s.replicas.len(),
                    self.count
                ),
            ));
        }
        let parts: Arc<Vec<Snapshot>> = Arc::new(
            s.replicas
                .iter()
                .map(|r| Snapshot {
                    engine: s.engine.clone(),
                    time: s.time,
                    counts: EventCounts::default(),
                    replicas: vec![r.clone()],
                })
                .collect(),
        );
        let done = self.on_all(move |r, e| e.restore(&parts[r]).map(|()| e.counts()));
        for (r, d) in done.into_iter().enumerate() {
            self.counts[r] = d?;
        }
        self.restored = s.counts;
        self.time = self.own[0].time();
        Ok(())
    }
}
