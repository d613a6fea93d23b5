//! `microcolony bench`: standard workloads, timed as whole runs (never as tests).

use anyhow::Result;
use clap::Args;

#[derive(Args, Debug, Clone)]
pub struct BenchArgs {
    /// Run one workload alone (W1, W2, W3).
    #[arg(long)]
    pub workload: Option<String>,
    /// Print a JSON array instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Worker threads.
    #[arg(long)]
    pub threads: Option<usize>,
}

pub fn bench(_args: &BenchArgs) -> Result<()> {
    anyhow::bail!("not yet")
}
