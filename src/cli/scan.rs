//! `casimir scan`: runs a scan file or a built-in scan, each point in its
//! own folder, resumable and shardable (see [`crate::scan`]).

use crate::error::{Error, Result};
use crate::output::Progress;
use crate::parallel;
use crate::scan::{self, PointState, ScanOptions, Shard};
use crate::scene::Override;
use crate::simulation::RunOptions;
use clap::Args;
use std::path::PathBuf;

/// `casimir scan`.
#[derive(Args, Debug, Clone)]
pub struct ScanArgs {
    /// Scan file (TOML, `version = 1`).
    #[arg(value_name = "SCAN.toml", conflicts_with = "builtin")]
    pub file: Option<PathBuf>,
    /// A built-in scan: paper-force, size-scan, density-scan.
    #[arg(long, value_name = "NAME")]
    pub builtin: Option<String>,
    /// The scan's folder: a folder per point under DIR/points/, and DIR/scan.json.
    #[arg(long, value_name = "DIR", required_unless_present = "list")]
    pub out: Option<PathBuf>,
    /// Run only shard I of N (points I, I + N, I + 2N, …; I from 0). Under
    /// Slurm, SLURM_ARRAY_TASK_ID/SLURM_ARRAY_TASK_COUNT set it when absent.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Override a scene key of every point, after the scan's [set] (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Least wall-clock time between two checkpoints of a point (s).
    #[arg(long, value_name = "SECONDS", default_value_t = crate::simulation::CHECKPOINT_EVERY.as_secs_f64())]
    pub checkpoint_every: f64,
    /// List the points (and, with --out, their state) without running any.
    #[arg(long)]
    pub list: bool,
    /// No progress bars and no lines per point.
    #[arg(long)]
    pub quiet: bool,
    /// Threads the scan may use in all (default: every core this process
    /// may use; under Slurm, SLURM_CPUS_PER_TASK). The results do not
    /// depend on it.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Points run at once (default: one per thread, or fewer when points
    /// have several replicas to spread over threads); each point gets
    /// threads / jobs threads. Combines with --shard.
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
}

/// The scan the arguments name, resolved.
pub fn load(a: &ScanArgs) -> Result<scan::Scan> {
    let spec = match (&a.file, &a.builtin) {
        (Some(f), None) => scan::load_scan(f)?,
        (None, Some(b)) => scan::builtin(b).ok_or_else(|| {
            Error::input(
                "--builtin",
                format!(
                    "unknown built-in scan `{b}`; known: {}",
                    scan::BUILTIN_NAMES.join(", ")
                ),
            )
        })?,
        _ => {
            return Err(Error::input(
                "SCAN",
                format!(
                    "give a scan file or --builtin NAME ({})",
                    scan::BUILTIN_NAMES.join(", ")
                ),
            ));
        }
    };
    let extra = a
        .set
        .iter()
        .map(|s| s.parse::<Override>())
        .collect::<Result<Vec<_>>>()?;
    spec.resolve(&extra)
}

/// The shard: --shard, else Slurm's job array, else everything.
pub fn shard(a: &ScanArgs) -> Result<Shard> {
    match &a.shard {
        Some(s) => Shard::parse(s, "--shard"),
        None => Ok(Shard::from_slurm(|k| std::env::var(k).ok())?.unwrap_or(Shard::ALL)),
    }
}

/// Runs `casimir scan`.
pub fn run(a: &ScanArgs) -> Result<()> {
    let every = super::run::checkpoint_interval(a.checkpoint_every)?;
    let scan = load(a)?;
    let shard = shard(a)?;
    if a.list {
        let states = match &a.out {
            Some(dir) => Some(scan::prepare(&scan, dir, shard)?),
            None => None,
        };
        for p in scan.points.iter().filter(|p| shard.owns(p.index)) {
            let state = states
                .as_ref()
                .and_then(|s| s.iter().find(|x| x.0 == p.index))
                .map_or("", |x| match x.1 {
                    PointState::Done => "  done",
                    PointState::Extend => "  to extend",
                    PointState::Resume => "  to resume",
                    PointState::Fresh => "  to start",
                });
            println!(
                "{:>4}  {}  {} grains, {} t0{state}",
                p.index,
                p.name,
                p.scene.grains,
                p.scene.duration / p.scene.units.time
            );
        }
        return Ok(());
    }
    let dir = a.out.clone().expect("clap requires --out without --list");
    let threads = parallel::threads_flag(a.threads, "--threads")?;
    let jobs = match a.jobs {
        Some(0) => return Err(Error::input("--jobs", "must be at least 1")),
        Some(j) => j,
        None => scan::default_jobs(&scan, threads),
    };
    let planned: f64 = scan
        .points
        .iter()
        .filter(|p| shard.owns(p.index))
        .map(|p| p.scene.planned_t0())
        .sum();
    let progress = (!a.quiet).then(|| Progress::new(planned));
    let opts = ScanOptions {
        dir: dir.clone(),
        shard,
        run: RunOptions {
            progress: progress.clone(),
            threads: Some((threads / jobs).max(1)),
            stop: Some(super::run::stop_on_ctrl_c()),
        },
        jobs,
        checkpoint_every: every,
        verbose: !a.quiet,
    };
    let r = scan::run(&scan, &opts);
    if let Some(p) = &progress {
        p.finish();
    }
    let r = r?;
    if !a.quiet {
        eprintln!(
            "shard {}/{}: {} points ({jobs} at a time), {} already finished, {} finished now{}",
            shard.index,
            shard.count,
            r.owned,
            r.skipped,
            r.finished,
            if r.stopped {
                "; stopped: rerun the same command to continue"
            } else {
                ""
            }
        );
        eprintln!("merge with `casimir merge {}`", dir.display());
    }
    Ok(())
}
