//! The command line: parse, call the library, print. Bad input exits with
//! status 2 and a one-line message naming the key; nothing is written.

pub mod bench;
pub mod compare;
pub mod drift;
pub mod layers;
pub mod merge;
pub mod render;
pub mod run;
pub mod scan;
pub mod table;
pub mod theory;

use crate::error::Result;
use clap::{Parser, Subcommand};

/// Simulation of driven granular fluids and the fluctuation-induced force
/// between intruders.
#[derive(Parser, Debug)]
#[command(name = "casimir", version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run a scene and write summary.json, force.csv, force_histogram.csv and scene.toml.
    Run(run::RunArgs),
    /// Run a scan (a scan file or a built-in): a folder per point, resumable, shardable.
    Scan(scan::ScanArgs),
    /// Collect a scan's points into one CSV and figures.
    Merge(merge::MergeArgs),
    /// Print a built-in scene (TOML), or a scene file resolved with every default.
    Scene(run::SceneArgs),
    /// Run a scene on both engines and compare every observable (exit 0 only if all agree).
    Validate(compare::ValidateArgs),
    /// Sweep the GPU time step against the event engine: error against cost.
    Accuracy(compare::AccuracyArgs),
    /// Measure engine throughput.
    Bench(bench::BenchArgs),
    /// Mean-field state, structure factors and the predicted force.
    Theory(theory::TheoryArgs),
    /// Draw a snapshot frame (PNG), or a movie of frames (GIF, or a folder of PNGs).
    Render(render::RenderArgs),
}

/// Runs the command line; returns the process exit status.
pub fn main() -> i32 {
    let cli = Cli::parse();
    let result: Result<()> = match &cli.command {
        Command::Run(a) => run::run(a),
        Command::Scan(a) => scan::run(a),
        Command::Merge(a) => merge::run(a),
        Command::Scene(a) => run::scene(a),
        Command::Validate(a) => compare::validate(a),
        Command::Accuracy(a) => compare::accuracy(a),
        Command::Bench(a) => bench::run(a),
        Command::Theory(a) => theory::run(a),
        Command::Render(a) => render::run(a),
    };
    match result {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {e}");
            e.exit_code()
        }
    }
}
