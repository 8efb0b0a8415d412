//! `casimir merge`: a scan's points as one CSV and figures (see
//! [`crate::scan::merge`]).

use crate::error::Result;
use crate::scan::{self, merge};
use clap::Args;
use std::path::PathBuf;

/// `casimir merge`.
#[derive(Args, Debug, Clone)]
pub struct MergeArgs {
    /// The scan's folder (the --out of `casimir scan`).
    #[arg(value_name = "DIR")]
    pub dir: PathBuf,
    /// The table to write (default DIR/merged.csv); the figures go beside it.
    #[arg(long, value_name = "FILE.csv")]
    pub out: Option<PathBuf>,
    /// Index of the point whose F12 histogram is drawn (default: the first finished one with windows).
    #[arg(long, value_name = "INDEX")]
    pub histogram: Option<usize>,
    /// Print nothing.
    #[arg(long)]
    pub quiet: bool,
}

/// Runs `casimir merge`.
pub fn run(a: &MergeArgs) -> Result<()> {
    let varied = scan::read_manifest(&a.dir)?.varied;
    let r = merge::merge(&a.dir, a.out.as_deref(), a.histogram)?;
    if !a.quiet {
        print!("{}", merge::report_text(&varied, &r));
    }
    Ok(())
}
