//! Stand-alone front end for trying the sweep commands before the `microcolony` CLI mounts them:
//! `cargo run --release -p microcolony-sweep --example sweep_cli -- sweep --print fig4`.

use clap::{Parser, Subcommand};
use microcolony_sweep::{
    run_aggregate_cmd, run_reproduce_cmd, run_sweep_cmd, AggregateArgs, ReproduceArgs, SweepArgs,
};

#[derive(Parser)]
#[command(name = "sweep_cli")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a sweep (resumable).
    Sweep(SweepArgs),
    /// Aggregate a sweep folder into points.csv and figures.
    Aggregate(AggregateArgs),
    /// Run every row of MODEL.md M11 and write report/REPORT.md.
    Reproduce(ReproduceArgs),
}

fn main() {
    let cli = Cli::parse();
    let r = match &cli.command {
        Command::Sweep(a) => run_sweep_cmd(a),
        Command::Aggregate(a) => run_aggregate_cmd(a),
        Command::Reproduce(a) => run_reproduce_cmd(a),
    };
    if let Err(e) = r {
        eprintln!("error: {e:#}");
        std::process::exit(2);
    }
}
