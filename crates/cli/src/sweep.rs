//! `microcolony sweep`, `aggregate`, `reproduce` and `calibrate`: the argument structs and the
//! glue that drives the sweep engine (microcolony-sweep) and the paper's experiments
//! (microcolony-paper).

use anyhow::{bail, Result};
use microcolony::{Config, Preset};
use microcolony_paper::{builtin, load_spec, reproduce, ReproduceOptions, BUILTIN_NAMES};
use microcolony_sweep::runner::{effective_jobs, run_sweep_with, SweepOptions};
use std::path::PathBuf;

#[derive(clap::Args, Debug, Clone, Default)]
pub struct SweepArgs {
    /// Sweep file (TOML, format in crates/sweep/README.md) or the name of a built-in set:
    /// fig4, figA1, figA2, fig3, fig2.
    #[arg(value_name = "FILE|NAME")]
    pub file: Option<String>,
    /// Print the sweep (a built-in set or a file, after --set and --replicates) as TOML and exit.
    #[arg(long, value_name = "FILE|NAME", conflicts_with = "file")]
    pub print: Option<String>,
    /// List the built-in sets and exit.
    #[arg(long)]
    pub list: bool,
    /// Output folder (default: sweeps/<name>). Rerunning into the same folder does only the
    /// missing runs.
    #[arg(long, short = 'o')]
    pub out: Option<PathBuf>,
    /// Runs at once, each on one thread (default: one per core).
    #[arg(long, short = 'j', allow_negative_numbers = true, value_parser = crate::values::at_least_one)]
    pub jobs: Option<usize>,
    /// Replicates per point (overrides the file).
    #[arg(long, allow_negative_numbers = true, value_parser = crate::values::at_least_one)]
    pub replicates: Option<usize>,
    /// Sweep seed (overrides the file).
    #[arg(long, allow_negative_numbers = true, value_parser = crate::values::seed)]
    pub seed: Option<u64>,
    /// Starting point of the base configuration: `regularized` (default) or `literal`.
    #[arg(long, value_parser = Preset::parse, value_name = "NAME")]
    pub preset: Option<Preset>,
    /// Change the base configuration of every point, e.g. --set surface_friction.scheme=explicit
    /// (repeatable; axes and variants still override it).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Redo runs that are recorded as failed.
    #[arg(long)]
    pub retry_failed: bool,
    /// Redo runs whose stored result came from a different configuration.
    #[arg(long)]
    pub rerun_changed: bool,
    /// Do not draw figures.
    #[arg(long)]
    pub no_figures: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

#[derive(clap::Args, Debug, Clone, Default)]
pub struct AggregateArgs {
    /// The folder a sweep wrote to (contains runs/ and sweep.toml).
    #[arg(value_name = "OUT")]
    pub out: PathBuf,
    /// Do not draw figures.
    #[arg(long)]
    pub no_figures: bool,
}

#[derive(clap::Args, Debug, Clone, Default)]
pub struct ReproduceArgs {
    /// Starting point of every set's configuration: `regularized` (default) or `literal`.
    #[arg(long, value_parser = Preset::parse, value_name = "NAME")]
    pub preset: Option<Preset>,
    /// Replicates per point for every set (default: the paper's, 10 and 50 for Fig. 3).
    #[arg(long, allow_negative_numbers = true, value_parser = crate::values::at_least_one)]
    pub replicates: Option<usize>,
    /// A smaller check: 2 replicates (6 for fig3), C_a in {1.5, 2.5, 3, 4},
    /// run.max_cells = 300 (32 for fig2), run.max_minutes = 200 (≈ 1 min on 2 cores with
    /// --preset literal, whose colonies invade at a few cells; tens of minutes with the default).
    #[arg(long)]
    pub quick: bool,
    /// Output folder (default: reproduce, or reproduce-quick with --quick).
    #[arg(long, short = 'o')]
    pub out: Option<PathBuf>,
    /// Runs at once, each on one thread (default: one per core).
    #[arg(long, short = 'j', allow_negative_numbers = true, value_parser = crate::values::at_least_one)]
    pub jobs: Option<usize>,
    /// Change the base configuration of every set, e.g. --set surface_friction.scheme=explicit
    /// (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Run only these sets (repeatable): fig4, figA1, figA2, fig3, fig2.
    #[arg(long, value_name = "NAME")]
    pub only: Vec<String>,
    /// Redo runs that are recorded as failed.
    #[arg(long)]
    pub retry_failed: bool,
    /// Redo runs whose stored result came from a different configuration.
    #[arg(long)]
    pub rerun_changed: bool,
    /// No progress bars.
    #[arg(long)]
    pub quiet: bool,
}

/// `microcolony sweep`.
pub fn run_sweep_cmd(args: &SweepArgs) -> Result<()> {
    if args.list {
        for name in BUILTIN_NAMES {
            let s = builtin(name)?;
            println!(
                "{name:6} {} points x {} replicates: {}",
                s.points().len(),
                s.replicates,
                s.description
            );
        }
        return Ok(());
    }
    if let Some(what) = &args.print {
        let spec = load_spec(what, args.preset, &args.set, args.replicates, args.seed)?;
        print!("{}", spec.to_toml_string());
        return Ok(());
    }
    let Some(what) = &args.file else {
        bail!(
            "give a sweep file or a built-in set, e.g. `microcolony sweep fig4` or `microcolony sweep my-sweep.toml`; `microcolony sweep --print fig4` shows the format"
        );
    };
    let spec = load_spec(what, args.preset, &args.set, args.replicates, args.seed)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("sweeps").join(&spec.name));
    let jobs = effective_jobs(args.jobs.unwrap_or(0));
    if !args.quiet {
        eprintln!(
            "sweep {}: {} points x {} replicates = {} runs into {} on {jobs} job(s)",
            spec.name,
            spec.points().len(),
            spec.replicates,
            spec.run_count(),
            out.display()
        );
    }
    let summary = run_sweep_with(
        &spec,
        &out,
        &SweepOptions {
            jobs,
            progress: !args.quiet,
            retry_failed: args.retry_failed,
            rerun_changed: args.rerun_changed,
            aggregate: true,
            figures: if args.no_figures {
                None
            } else {
                Some(microcolony_paper::figures::draw_all)
            },
        },
    )?;
    println!(
        "{}: {} runs, {} already done, {} run now ({} failed) in {:.1} s; results in {}",
        summary.name,
        summary.total,
        summary.skipped,
        summary.ran.len(),
        summary.failed.len(),
        summary.wall_time_s,
        out.join("points.csv").display()
    );
    for (id, msg) in summary.failed.iter().take(5) {
        println!("  failed {id}: {msg}");
    }
    if summary.failed.len() > 5 {
        println!("  ... and {} more (see runs.csv)", summary.failed.len() - 5);
    }
    Ok(())
}

/// `microcolony aggregate`.
pub fn run_aggregate_cmd(args: &AggregateArgs) -> Result<()> {
    let points = microcolony_sweep::aggregate(&args.out)?;
    if points.is_empty() {
        bail!(
            "{} holds no run results; run a sweep into it first (`microcolony sweep FILE --out {}`)",
            args.out.display(),
            args.out.display()
        );
    }
    println!(
        "{} points from {} -> {}",
        points.len(),
        args.out.join("runs").display(),
        args.out.join("points.csv").display()
    );
    if !args.no_figures {
        let files = microcolony_paper::figures::draw_all(&args.out)?;
        for f in files {
            println!("  {}", f.display());
        }
    }
    Ok(())
}

/// `microcolony reproduce`.
pub fn run_reproduce_cmd(args: &ReproduceArgs) -> Result<()> {
    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from(if args.quick {
            "reproduce-quick"
        } else {
            "reproduce"
        })
    });
    let report = reproduce(&ReproduceOptions {
        replicates: args.replicates,
        quick: args.quick,
        out,
        jobs: args.jobs.unwrap_or(0),
        preset: args.preset.unwrap_or(Preset::Regularized),
        set: args.set.clone(),
        only: args.only.clone(),
        progress: !args.quiet,
        retry_failed: args.retry_failed,
        rerun_changed: args.rerun_changed,
    })?;
    println!("report: {}", report.display());
    Ok(())
}

#[derive(clap::Args, Debug, Clone)]
pub struct CalibrateArgs {
    /// Starting point of the configuration: `regularized` (default) or `literal`.
    #[arg(long, value_parser = Preset::parse, value_name = "NAME")]
    pub preset: Option<Preset>,
    /// A quantity to match at the calibration concentration, MEASURE=VALUE with MEASURE one of
    /// cells, density (cells/µm²), area (µm²), d_inv (repeatable), e.g. --target cells=250.
    #[arg(long = "target", value_name = "MEASURE=VALUE", required = true)]
    pub targets: Vec<String>,
    /// A free parameter and its range, KEY=LO:HI (repeatable), e.g. --param surface_friction.k0=0.3:1.2.
    #[arg(long = "param", value_name = "KEY=LO:HI", required = true)]
    pub params: Vec<String>,
    /// Agarose concentration of the calibration (%wt; the paper calibrated at 1.5 %).
    #[arg(long, default_value_t = 1.5, allow_negative_numbers = true, value_parser = crate::values::finite)]
    pub agarose: f64,
    /// Grid points per parameter in each stage.
    #[arg(long, default_value_t = 4, allow_negative_numbers = true, value_parser = crate::values::grid)]
    pub grid: usize,
    /// Seeds per point.
    #[arg(long, default_value_t = 3, allow_negative_numbers = true, value_parser = crate::values::at_least_one)]
    pub replicates: usize,
    /// Rounds of local refinement around the best point.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, value_parser = crate::values::count)]
    pub refine: usize,
    /// Change the base configuration, e.g. --set surface_friction.scheme=regularized (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Output folder.
    #[arg(short, long, default_value = "calibration")]
    pub out: PathBuf,
    /// Runs at once, each on one thread (default: one per core).
    #[arg(short, long, allow_negative_numbers = true, value_parser = crate::values::at_least_one)]
    pub jobs: Option<usize>,
    /// No progress bars.
    #[arg(long)]
    pub quiet: bool,
}

/// `microcolony calibrate`.
pub fn run_calibrate_cmd(args: &CalibrateArgs) -> Result<()> {
    let concentration = format!("[agarose]\nconcentration = {:?}\n", args.agarose);
    let base = Config::layered(args.preset, Some(("--agarose", &concentration)), &args.set)
        .map_err(anyhow::Error::msg)?;
    base.validate()?;
    let targets = args
        .targets
        .iter()
        .map(|t| microcolony_paper::calibrate::parse_target(t))
        .collect::<Result<Vec<_>>>()?;
    let params = args
        .params
        .iter()
        .map(|p| microcolony_paper::calibrate::parse_param(p))
        .collect::<Result<Vec<_>>>()?;
    let jobs = args.jobs.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    let cal = microcolony_paper::calibrate::calibrate(
        &base,
        &targets,
        &params,
        args.grid,
        args.replicates,
        args.refine,
        &args.out,
        jobs,
        !args.quiet,
    )?;
    println!(
        "calibration at C_a = {} % ({:.0} s):",
        args.agarose, cal.wall_time_s
    );
    for (p, (b, lo, hi)) in cal.params.iter().zip(&cal.uncertainty) {
        println!("  {:<40} {b:.4}   (compatible {lo:.4} – {hi:.4})", p.key);
    }
    println!(
        "  objective J = {:.4} ± {:.4}",
        cal.best.objective, cal.best.objective_sd
    );
    println!(
        "wrote {}/calibration.md, calibration.json, landscape.png/.svg",
        args.out.display()
    );
    Ok(())
}
