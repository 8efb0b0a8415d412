//! The memory a scene needs, estimated from the scene alone before anything
//! large is allocated, so that a scene too large for the machine is refused
//! as bad input (exit status 2, naming the key to change, the bytes needed
//! and the bytes available) instead of aborting in the allocator.
//!
//! The estimate is the peak of what the program holds at once, from the
//! sizes of the engines' records (kept in step with them by the tests
//! below):
//!
//! - the initial state: positions and velocities (16 + 16 B per grain),
//!   with, while it is built, the random insertion's cell grid (a list per
//!   cell of 1 d, 24 B, and a smallest allocation per occupied cell, which
//!   the allocator keeps after) or the lattice's sites (16 B each);
//! - the event engine, built while the initial state is still held: the
//!   grain records (48 + 32 + 16 B per grain), the cell grid (2 × 4 B per
//!   cell of 1 d), the calendar (64 B per bucket, a bucket per 2 grains, or
//!   per 4 when the engine prefetches, as `EventQueue::bytes_for`), and
//!   what the first rebuild adds (the sort keys and one reordered copy of
//!   the grain records, or the queue's lists while every grain is filed at
//!   once, 56 B per grain); about 125–170 B per grain once running, and
//!   210–250 at the peak (measured peak resident memory: 205–236);
//! - the GPU engine, per replica: the buffers of `GpuEngine::build` (per
//!   grain 16 state + 2 × 16 trajectories + 4 + 8 + 4; per cell of
//!   1 + 2·SKIN d 3 × 4 B), counted in host memory (where a software or
//!   integrated adapter keeps them) with the host's copies (the initial
//!   grains, their upload and a readback, 16 + 16 + 32 B per grain), and
//!   one replica's initial state at a time;
//! - the force windows' records, per window and replica, kept for the
//!   whole run.
//!
//! It is compared with `MemAvailable` (Linux; elsewhere nothing is checked),
//! or with `CASIMIR_MAX_MEMORY` (bytes) if that is set and lower. Indices
//! that would overflow 32 bits (the event engine's cells, the GPU engine's
//! cells) are refused the same way, whatever the memory.

use crate::error::{Error, Result};
use crate::scene::{EngineKind, Scene};

/// Environment variable capping the memory a scene may use (bytes).
pub const MAX_MEMORY_VAR: &str = "CASIMIR_MAX_MEMORY";

/// What the program holds besides the scene's arrays: code, libraries, the
/// run's bounded series and small tables.
const BASE_BYTES: f64 = 64.0 * 1024.0 * 1024.0;

// The event engine's records (src/engine/event/): `Grain`, `Sched`,
// `KickStream`; its cells' side (`MIN_CELL`, d); the calendar's bucket
// (`Bucket`), grains per bucket with and without prefetching, and the
// engine size above which it prefetches (`PREFETCH_ABOVE`).
const EVENT_GRAIN: f64 = 48.0;
const EVENT_SCHED: f64 = 32.0;
const EVENT_KICK: f64 = 16.0;
const EVENT_CELL_SIDE: f64 = 1.0;
const EVENT_CELL: f64 = 8.0;
const BUCKET: f64 = 64.0;
const GRAINS_PER_BUCKET: f64 = 2.0;
const GRAINS_PER_BUCKET_PREFETCHING: f64 = 4.0;
const PREFETCH_ABOVE: f64 = (8 << 20) as f64;
/// The first rebuild: sort keys and order (4 + 4 B) and one reordered copy
/// of the largest record, or the queue's lists of (time, grain) entries
/// while all grains are filed (16 B, grown by doubling).
const EVENT_REBUILD: f64 = 56.0;

/// The host's copies per grain of the GPU engine (initial grains, their
/// upload, a readback and its decoded copy); its device buffers per grain
/// and per cell are `gpu::layout`'s, the one place `GpuEngine::build`
/// sizes them from.
const GPU_HOST_GRAIN: f64 = 16.0 + 16.0 + 32.0;

/// Most cells a 32-bit cell index reaches (event engine).
const MAX_EVENT_CELLS: f64 = u32::MAX as f64;
/// Most grains, all replicas together, the event engine's 32-bit kick
/// stream ids number.
const MAX_EVENT_STREAMS: f64 = u32::MAX as f64 + 1.0;

/// The estimate for a scene (bytes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Everything at the peak: what is compared with the memory available.
    pub total: f64,
    /// Of which the force windows' records.
    pub windows: f64,
    /// What `total` would be with one replica.
    pub one_replica: f64,
}

/// The shape of a scene as far as memory goes, so that the estimate can be
/// redone for other grain counts and replicas (to say what would fit).
#[derive(Debug, Clone, Copy)]
struct Shape {
    engine: EngineKind,
    grains: f64,
    lx: f64,
    ly: f64,
    /// Free area over box area (the lattice's sites per grain).
    free_fraction: f64,
    /// Area fraction φ = π n d²/4 (random insertion up to 0.40).
    area_fraction: f64,
    replicas: f64,
    /// Force windows per replica.
    windows: f64,
    /// Bytes per window record.
    window_record: f64,
}

impl Shape {
    fn of(scene: &Scene) -> Self {
        let windows = crate::scene::schedule::window_count(scene.duration, scene.window) as f64;
        // A record and its intruder forces (with the allocator's header),
        // twice for the vector's doubling, and the series the summary draws
        // from them (F12 in x and y and each intruder's force, 8 B each,
        // twice for the block averaging's copies). Measured on paper-l60
        // (two intruders): 310–370 B per window, the run's bounded series
        // included; this gives 352.
        let nint = scene.intruders.len() as f64;
        let heap = if nint > 0.0 { 16.0 * nint + 16.0 } else { 0.0 };
        let record = std::mem::size_of::<crate::observe::WindowRecord>() as f64;
        let series = 16.0 * (2.0 + 2.0 * nint);
        Shape {
            engine: scene.engine,
            grains: scene.grains as f64,
            lx: scene.lx,
            ly: scene.ly,
            free_fraction: scene.free_area() / scene.area(),
            area_fraction: std::f64::consts::PI / 4.0 * scene.density,
            replicas: scene.replicas as f64,
            windows,
            window_record: 2.0 * (record + heap) + series,
        }
    }

    /// Cells of side `side` in the box.
    fn cells(&self, side: f64) -> f64 {
        (self.lx / side).floor().max(1.0) * (self.ly / side).floor().max(1.0)
    }

    /// The initial state of one replica: (peak while built, held after).
    fn initial_state(&self) -> (f64, f64) {
        let n = self.grains;
        let velocities = 16.0 * n;
        if self.area_fraction <= 0.40 {
            // Random insertion: a list per cell of the grid (24 B), a
            // smallest allocation (16 B and its header) per occupied cell;
            // the allocator keeps the latter when the grid is dropped.
            let grid = self.cells(1.0);
            let small = 32.0 * n.min(grid);
            let building = 24.0 * grid + small + 16.0 * n;
            (building, small + 16.0 * n + velocities)
        } else {
            // The lattice's sites (collected: the capacity beyond them is
            // never touched).
            let sites = 16.0 * n / self.free_fraction;
            (sites, sites + velocities)
        }
    }

    /// The event engine's peak, all replicas: each is built (its initial
    /// state included) while the others are held, on several threads at
    /// once, so every replica may be at its own peak together.
    fn event(&self) -> f64 {
        self.replicas * self.event_replica()
    }

    /// One replica of the event engine at its peak, the initial state
    /// included.
    fn event_replica(&self) -> f64 {
        let n = self.grains;
        let (building, held) = self.initial_state();
        let records = (EVENT_GRAIN + EVENT_SCHED + EVENT_KICK) * n;
        let cells = EVENT_CELL * self.cells(EVENT_CELL_SIDE);
        let small_queue = BUCKET * bucket_count(n, GRAINS_PER_BUCKET);
        let queue = if records + cells + small_queue > PREFETCH_ABOVE {
            BUCKET * bucket_count(n, GRAINS_PER_BUCKET_PREFETCHING)
        } else {
            small_queue
        };
        building.max(held + records + cells + queue + EVENT_REBUILD * n)
    }

    /// The GPU engine's device buffers of one replica that grow with the
    /// scene: per grain and per cell of its grid (as `GpuEngine::build`).
    fn gpu_device_replica(&self) -> f64 {
        use crate::engine::gpu::{cell_grid, layout};
        let (nx, ny) = cell_grid(self.lx, self.ly);
        let cap = layout::cell_capacity(self.lx / nx as f64, self.ly / ny as f64);
        layout::DEVICE_BYTES_PER_GRAIN as f64 * self.grains
            + layout::device_bytes_per_cell(cap) as f64 * (nx as f64 * ny as f64)
    }

    /// The GPU engine's peak, all replicas, one initial state at a time.
    fn gpu(&self) -> f64 {
        let n = self.grains;
        let (building, _) = self.initial_state();
        let per_replica = self.gpu_device_replica() + GPU_HOST_GRAIN * n;
        self.replicas * per_replica + building + 16.0 * n
    }

    fn estimate(&self) -> Estimate {
        let total = |s: &Shape| {
            let engine = match s.engine {
                EngineKind::Event => s.event(),
                EngineKind::Gpu => s.gpu(),
            };
            BASE_BYTES + engine + s.replicas * s.windows * s.window_record
        };
        Estimate {
            total: total(self),
            windows: self.replicas * self.windows * self.window_record,
            one_replica: total(&Shape {
                replicas: 1.0,
                ..*self
            }),
        }
    }

    /// The same scene with `grains` grains: in a box grown with them at the
    /// same density if `box_follows`, else in the same box.
    fn with_grains(&self, grains: f64, box_follows: bool) -> Shape {
        let scale = if box_follows {
            (grains / self.grains).sqrt()
        } else {
            1.0
        };
        Shape {
            grains,
            lx: self.lx * scale,
            ly: self.ly * scale,
            ..*self
        }
    }
}

/// Buckets of the event engine's calendar for `n` grains (as
/// `queue::bucket_count`): a power of two within √2 of n / per, at least 16.
fn bucket_count(n: f64, per: f64) -> f64 {
    let want = (n / per).floor();
    let up = 2f64.powf(want.max(1.0).log2().ceil()).max(16.0);
    if up > 16.0 && up > std::f64::consts::SQRT_2 * want {
        up / 2.0
    } else {
        up
    }
}

/// The memory a scene needs at its peak (bytes).
pub fn estimate(scene: &Scene) -> Estimate {
    Shape::of(scene).estimate()
}

/// The device memory the GPU engine's buffers that grow with the scene take
/// for all of `scene`'s replicas (bytes): what the estimate counts of the
/// device (tests/gpu_cost_model.rs holds it against `GpuEngine::device_bytes`).
pub fn gpu_device_bytes(scene: &Scene) -> f64 {
    let s = Shape::of(scene);
    s.replicas * s.gpu_device_replica()
}

/// The memory this machine can give a scene (bytes): `MemAvailable`
/// (Linux), or `CASIMIR_MAX_MEMORY` if set and lower; `None` where neither
/// is known.
pub fn available() -> Result<Option<f64>> {
    let cap = match std::env::var(MAX_MEMORY_VAR) {
        Ok(v) => Some(v.trim().parse::<u64>().map_err(|_| {
            Error::input(
                MAX_MEMORY_VAR,
                format!("must be a number of bytes (an integer >= 0), got `{v}`"),
            )
        })? as f64),
        Err(_) => None,
    };
    Ok(match (mem_available(), cap) {
        (Some(a), Some(c)) => Some(a.min(c)),
        (a, c) => a.or(c),
    })
}

/// `MemAvailable` from /proc/meminfo (bytes).
#[cfg(target_os = "linux")]
fn mem_available() -> Option<f64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0)
}

#[cfg(not(target_os = "linux"))]
fn mem_available() -> Option<f64> {
    None
}

/// Refuses a scene whose indices overflow 32 bits or that does not fit the
/// memory available (see [`available`]).
pub fn check(scene: &Scene) -> Result<()> {
    check_indices(scene)?;
    match available()? {
        Some(bytes) => check_fits(scene, bytes),
        None => Ok(()),
    }
}

/// The 32-bit cell indices of the engines.
fn check_indices(scene: &Scene) -> Result<()> {
    let shape = Shape::of(scene);
    let (cells, side, max, engine) = match scene.engine {
        EngineKind::Event => {
            // Each grain of each replica has a kick stream of its own, with
            // a 32-bit id (`EventEngine::replica`).
            let streams = scene.grains as f64 * shape.replicas;
            if streams > MAX_EVENT_STREAMS {
                return Err(Error::input(
                    "run.replicas",
                    format!(
                        "the event engine numbers kick streams with 32 bits: at most \
                         {MAX_EVENT_STREAMS} grains in all replicas, so at most {} replicas of \
                         {} grains, got {}",
                        (MAX_EVENT_STREAMS / scene.grains as f64).floor(),
                        scene.grains,
                        scene.replicas
                    ),
                ));
            }
            (
                shape.cells(EVENT_CELL_SIDE),
                EVENT_CELL_SIDE,
                MAX_EVENT_CELLS,
                "event",
            )
        }
        // The GPU engine's indices are its own check (GpuEngine::check).
        EngineKind::Gpu => return Ok(()),
    };
    if cells > max {
        let key = scene.box_key();
        return Err(Error::input(
            key,
            format!(
                "the {engine} engine indexes cells with 32 bits: at most {max} cells of {side} d, \
                 the {} × {} d box has {cells:.4e}: {}",
                scene.lx,
                scene.ly,
                crate::scene::box_bound(key, max * side * side)
            ),
        ));
    }
    Ok(())
}

/// Refuses a scene that needs more than `available` bytes, naming what
/// to change: `run.replicas` if one replica would fit, `run.window` if the
/// scene would fit without its windows' records, else the key that set the
/// grain count, with the largest value that fits.
fn check_fits(scene: &Scene, available: f64) -> Result<()> {
    let shape = Shape::of(scene);
    let need = shape.estimate();
    if need.total <= available {
        return Ok(());
    }
    let (key, bound) = if scene.replicas > 1 && need.one_replica <= available {
        let max = largest(1.0, shape.replicas, |k| {
            Shape {
                replicas: k,
                ..shape
            }
            .estimate()
            .total
                <= available
        });
        ("run.replicas", format!("at most {max} replicas fit"))
    } else if need.windows > 0.0 && need.total - need.windows <= available {
        let max = largest(0.0, shape.windows, |w| {
            Shape {
                windows: w,
                ..shape
            }
            .estimate()
            .total
                <= available
        });
        let t0 = scene.units.time;
        let bound = if max >= 1.0 {
            format!(
                "at most {max} windows fit: run.window at least {:.4e} t0",
                scene.duration / t0 / max
            )
        } else {
            "not one window's record fits: remove run.window".to_string()
        };
        ("run.window", bound)
    } else {
        let key = scene.grains_key;
        let box_follows = key != "grains.count";
        let max = largest(0.0, shape.grains, |n| {
            shape.with_grains(n, box_follows).estimate().one_replica <= available
        });
        let bound = if max < 1.0 {
            format!(
                "not one grain fits (the program itself takes about {})",
                bytes(BASE_BYTES)
            )
        } else if box_follows {
            let covered = scene.area() - scene.free_area();
            let area = max / scene.density + covered;
            format!(
                "at most about {max} grains fit: {}",
                crate::scene::box_bound(key, area)
            )
        } else {
            format!("at most about {max} grains fit in this box")
        };
        (key, bound)
    };
    let engine = match scene.engine {
        EngineKind::Event => "event engine",
        EngineKind::Gpu => "GPU engine, buffers and host copies",
    };
    Err(Error::input(
        key,
        format!(
            "the scene needs about {} of memory ({} grains × {} replicas, {engine}{}), more than \
             the {} available ({}): {bound}",
            bytes(need.total),
            scene.grains,
            scene.replicas,
            if need.windows > 0.0 {
                format!(", {} for the force windows", bytes(need.windows))
            } else {
                String::new()
            },
            bytes(available),
            if std::env::var(MAX_MEMORY_VAR).is_ok() {
                format!("MemAvailable or {MAX_MEMORY_VAR}")
            } else {
                "MemAvailable".to_string()
            }
        ),
    ))
}

/// The largest integer in [lo, hi) for which `fits` holds, given that it
/// holds for all smaller ones (`lo` if none).
fn largest(lo: f64, hi: f64, fits: impl Fn(f64) -> bool) -> f64 {
    let (mut ok, mut bad) = (lo, hi);
    if !fits(ok) {
        return lo;
    }
    while bad - ok > 1.0 {
        let mid = (0.5 * (ok + bad)).floor();
        if fits(mid) {
            ok = mid;
        } else {
            bad = mid;
        }
    }
    ok
}

/// Bytes, exactly and in GB or MB.
fn bytes(b: f64) -> String {
    if b >= 1e9 {
        format!("{b:.0} bytes ({:.1} GB)", b / 1e9)
    } else {
        format!("{b:.0} bytes ({:.1} MB)", b / 1e6)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::event::EventEngine;
    use crate::scene::preset;

    fn scene(name: &str, sets: &[&str]) -> Scene {
        let o: Vec<_> = sets.iter().map(|s| s.parse().unwrap()).collect();
        preset(name, &o).unwrap()
    }

    #[test]
    fn bucket_count_is_the_queues() {
        // queue::bucket_count, by hand: n / per rounded to a power of two
        // within √2, at least 16.
        for (n, per, want) in [
            (0.0, 2.0, 16.0),
            (10.0, 2.0, 16.0),
            (1281.0, 2.0, 512.0),
            (2342.0, 2.0, 1024.0),
            (1e6, 4.0, 262_144.0),
            (3.0e6, 4.0, 1_048_576.0),
        ] {
            assert_eq!(bucket_count(n, per), want, "n = {n}, per = {per}");
        }
    }

    /// The estimate covers what a built event engine holds, and not by
    /// much more than its peak accounts for.
    #[test]
    fn estimate_covers_the_event_engines_memory() {
        for (name, sets) in [
            ("elastic-disks", &[][..]),
            ("paper-l60", &[][..]),
            ("elastic-disks", &["box.size=300"][..]),
            ("elastic-disks", &["grains.density=0.8"][..]),
        ] {
            let s = scene(name, sets);
            let held = EventEngine::new(&s).unwrap().memory_bytes() as f64;
            let e = estimate(&s);
            let n = s.grains as f64;
            let engine = e.total - BASE_BYTES - e.windows;
            assert!(engine >= held, "{name} {sets:?}: {engine} < {held}");
            assert!(
                engine <= held + 200.0 * n,
                "{name} {sets:?}: {engine} B for {held} B held"
            );
        }
    }

    #[test]
    fn a_scene_that_fits_passes_and_one_that_does_not_names_the_key() {
        let s = scene("elastic-disks", &[]);
        assert!(check_fits(&s, 1e12).is_ok());
        let e = check_fits(&s, 1e6).unwrap_err().to_string();
        assert!(e.starts_with("box.size: the scene needs about"), "{e}");
        let s = scene("elastic-disks", &["grains.count=1000"]);
        let e = check_fits(&s, 1e6).unwrap_err().to_string();
        assert!(e.starts_with("grains.count: "), "{e}");
        let s = scene(
            "paper-l60",
            &["run.engine=gpu", "run.replicas=1000", "gpu.dt=0.001"],
        );
        let one = estimate(&s).one_replica;
        let e = check_fits(&s, one * 1.5).unwrap_err().to_string();
        assert!(e.starts_with("run.replicas: "), "{e}");
        let s = scene("paper-l60", &["run.window=0.002"]);
        let e = estimate(&s);
        let err = check_fits(&s, e.total - 0.5 * e.windows)
            .unwrap_err()
            .to_string();
        assert!(err.starts_with("run.window: "), "{err}");
    }

    #[test]
    fn the_suggested_bound_fits() {
        // Estimated only: nothing of this size is built.
        let s = scene("elastic-disks", &["box.size=2000"]);
        let avail = 0.5 * estimate(&s).total;
        let shape = Shape::of(&s);
        let max = largest(0.0, shape.grains, |n| {
            shape.with_grains(n, true).estimate().one_replica <= avail
        });
        assert!(max > 0.0 && max < shape.grains);
        assert!(shape.with_grains(max, true).estimate().total <= avail);
        assert!(shape.with_grains(max + 1.0, true).estimate().total > avail);
    }
}
