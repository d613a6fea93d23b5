//! `microcolony`: the command-line front end. Thin: it reads configuration, runs the core
//! library, the sweep engine, the paper's experiments and the analysis, and writes files people
//! already use (JSON, CSV, PNG). Every command-line struct (clap) of the workspace lives here.

mod analyze;
mod bench;
mod checkpoint;
mod exit;
mod output;
mod render;
mod run;
mod snapshot;
mod sweep;
mod synchrony;
mod values;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "microcolony",
    version,
    about = "E. coli microcolonies between glass and agarose, grown to the planar-to-bulk (2d→3d) invasion (Grant et al. 2014)",
    after_help = exit::HELP
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Grow one colony (or two colliding ones) to invasion and write summary, time series, snapshot and figure.
    Run(run::RunArgs),
    /// Continue an interrupted run from the newest usable checkpoint in its output folder (bit for bit the uninterrupted run).
    Resume(run::ResumeArgs),
    /// Print the complete default configuration as TOML, every key with its unit and meaning.
    Config(run::ConfigArgs),
    /// How fast the growth-rate noise erases the division rounds (decision 0014).
    Synchrony(synchrony::SynchronyArgs),
    /// Standard speed workloads: spheres, steps, ns per sphere-step.
    Bench(bench::BenchArgs),
    /// Run a set of runs (a sweep file or a built-in set: fig4, figA1, figA2, fig3, fig2) in parallel, resumable.
    Sweep(sweep::SweepArgs),
    /// Aggregate a sweep folder into points.csv (mean, SEM, SD, n, failures) and figures.
    Aggregate(sweep::AggregateArgs),
    /// Run every experiment of the paper (MODEL.md M11) and write report/REPORT.md.
    Reproduce(sweep::ReproduceArgs),
    /// Fit free parameters (e.g. E_b, k0) to targets at one concentration: grid, then refinement.
    Calibrate(sweep::CalibrateArgs),
    /// The experimental side: colony area from bright-field frames, invasion time from the growth curve.
    #[command(subcommand)]
    Analyze(analyze::AnalyzeCommand),
    /// Draw a run's saved frames (run --frames-every) as top and side views, and a movie.
    Render(render::RenderArgs),
}

fn main() {
    // A sweep runs each run in a child process of this program (decision 0022).
    microcolony_sweep::serve_child_if_asked();
    let cli = Cli::parse();
    let result = match cli.command.unwrap_or(Command::Run(run::RunArgs::default())) {
        Command::Run(args) => run::run(&args),
        Command::Resume(args) => run::resume(&args),
        Command::Config(args) => run::print_config(&args),
        Command::Bench(args) => bench::bench(&args),
        Command::Synchrony(args) => synchrony::synchrony(&args),
        Command::Sweep(args) => sweep::run_sweep_cmd(&args),
        Command::Aggregate(args) => sweep::run_aggregate_cmd(&args),
        Command::Reproduce(args) => sweep::run_reproduce_cmd(&args),
        Command::Calibrate(args) => sweep::run_calibrate_cmd(&args),
        Command::Analyze(cmd) => analyze::run(&cmd).map_err(anyhow::Error::from),
        Command::Render(args) => render::render(&args),
    };
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(exit::status_of(&e));
    }
}
