//! Worker threads: how many this process may use, and running independent
//! pieces of work (the replicas of an engine, the points of a scan, the
//! seeds of a comparison) on them. Results never depend on the thread
//! count: each piece owns its state and its random streams, and results
//! are kept in the pieces' order, not in the order they finish.

use crate::error::{Error, Result};
use std::sync::Mutex;

/// Environment variable of Slurm giving the cores of a job's task.
pub const SLURM_CPUS_VAR: &str = "SLURM_CPUS_PER_TASK";

/// Threads the process may use: Slurm's `SLURM_CPUS_PER_TASK` inside a
/// Slurm job, else the cores the operating system lets this process run
/// on (its affinity mask and cgroup quota on Linux), at least 1.
pub fn default_threads() -> usize {
    slurm_threads(std::env::var(SLURM_CPUS_VAR).ok().as_deref()).unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    })
}

/// The thread count a `SLURM_CPUS_PER_TASK` value gives, if it is a
/// positive integer (Slurm writes nothing else there).
fn slurm_threads(value: Option<&str>) -> Option<usize> {
    value?.trim().parse::<usize>().ok().filter(|&n| n > 0)
}

/// A `--threads` flag: `None` means [`default_threads`]; 0 is bad input.
pub fn threads_flag(value: Option<usize>, key: &str) -> Result<usize> {
    match value {
        None => Ok(default_threads()),
        Some(0) => Err(Error::input(
            key,
            "must be at least 1 (leave it out to use every core)",
        )),
        Some(n) => Ok(n),
    }
}

/// Calls `f(k, &mut items[k])` for every item on up to `threads` threads
/// (the calling thread is one of them), each thread taking the next item
/// not yet taken. Returns the first error in item order, after every item
/// has been tried. With one thread, or one item, nothing is spawned.
pub fn for_each<T, F>(threads: usize, items: &mut [T], f: F) -> Result<()>
where
    T: Send,
    F: Fn(usize, &mut T) -> Result<()> + Sync,
{
    let workers = threads.max(1).min(items.len());
    if workers <= 1 {
        // Every item is tried, as on several threads.
        let results: Vec<Result<()>> = items.iter_mut().enumerate().map(|(k, x)| f(k, x)).collect();
        return results.into_iter().collect();
    }
    let next = Mutex::new(items.iter_mut().enumerate());
    let results: Mutex<Vec<(usize, Result<()>)>> = Mutex::new(Vec::new());
    let work = || {
        loop {
            let item = next
                .lock()
                .expect("no thread panics holding the lock")
                .next();
            let Some((k, x)) = item else { break };
            let r = f(k, x);
            results
                .lock()
                .expect("no thread panics holding the lock")
                .push((k, r));
        }
    };
    std::thread::scope(|s| {
        for _ in 1..workers {
            s.spawn(work);
        }
        work();
    });
    let mut results = results.into_inner().expect("the workers are done");
    results.sort_by_key(|r| r.0);
    results.into_iter().try_for_each(|r| r.1)
}

/// Runs `f(k)` for k in 0..n on up to `threads` threads and returns the
/// results in order of k.
pub fn map<R, F>(threads: usize, n: usize, f: F) -> Vec<R>
where
    R: Send,
    F: Fn(usize) -> R + Sync,
{
    let mut slots: Vec<Option<R>> = (0..n).map(|_| None).collect();
    let filled = for_each(threads, &mut slots, |k, slot| {
        *slot = Some(f(k));
        Ok(())
    });
    debug_assert!(filled.is_ok());
    slots
        .into_iter()
        .map(|s| s.expect("every slot is filled"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// Every item is visited exactly once, whatever the thread count, and
    /// the results come back in item order.
    #[test]
    fn every_item_once_in_order_on_any_thread_count() {
        for threads in [1, 2, 3, 8] {
            let mut items: Vec<u64> = (0..37).collect();
            let calls = AtomicUsize::new(0);
            for_each(threads, &mut items, |k, x| {
                calls.fetch_add(1, Ordering::Relaxed);
                assert_eq!(*x, k as u64);
                *x *= 10;
                Ok(())
            })
            .unwrap();
            assert_eq!(calls.into_inner(), 37);
            assert_eq!(items, (0..37).map(|k| 10 * k).collect::<Vec<u64>>());
            assert_eq!(map(threads, 5, |k| k * k), vec![0, 1, 4, 9, 16]);
        }
    }

    /// The error reported is the first in item order, and every item is
    /// still tried (a failing replica does not leave others half-done).
    #[test]
    fn first_error_in_item_order_after_all_items() {
        for threads in [1, 4] {
            let mut items = vec![0u32; 6];
            let r = for_each(threads, &mut items, |k, x| {
                *x = 1;
                if k == 2 || k == 4 {
                    Err(Error::Runtime(format!("item {k}")))
                } else {
                    Ok(())
                }
            });
            assert_eq!(r.unwrap_err().to_string(), "item 2");
            assert_eq!(items, vec![1; 6]);
        }
    }

    /// Slurm's variable wins when it is a positive integer, and is ignored
    /// otherwise; 0 threads is refused naming the flag.
    #[test]
    fn slurm_cpus_per_task_sets_the_default() {
        assert_eq!(slurm_threads(Some("16")), Some(16));
        assert_eq!(slurm_threads(Some(" 4\n")), Some(4));
        assert_eq!(slurm_threads(Some("0")), None);
        assert_eq!(slurm_threads(Some("many")), None);
        assert_eq!(slurm_threads(None), None);
        let e = threads_flag(Some(0), "--threads").unwrap_err();
        assert!(e.to_string().starts_with("--threads: "));
        assert_eq!(threads_flag(Some(3), "--threads").unwrap(), 3);
    }
}
