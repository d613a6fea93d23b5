//! `microcolony sweep`, `aggregate`, `reproduce` and `calibrate`: the argument structs and the
//! glue that drives the sweep engine (microcolony-sweep) and the paper's experiments
//! (microcolony-paper).

use anyhow::{bail, Result};
use microcolony::{Config, Preset};
use microcolony_paper::{builtin, load_spec, reproduce, ReproduceOptions, BUILTIN_NAMES};
use microcolony_sweep::runner::{effective_jobs, run_sweep_with, SweepOptions};
use microcolony_sweep::slurm::{self, SlurmOptions};
use microcolony_sweep::{Isolation, Shard};
use std::path::PathBuf;

#[derive(clap::Args, Debug, Clone, Default)]
pub struct SweepArgs {
    /// Sweep file (TOML, format in crates/sweep/README.md) or the name of a built-in set:
    /// fig4, figA1, figA2, fig3, fig2.
    /// `status OUT` instead shows where the sweep in OUT stands.
    #[arg(value_name = "FILE|NAME")]
    pub file: Option<String>,
    /// With `status`: the sweep's output folder (`microcolony sweep status OUT`): done, failed,
    /// running and missing runs per point, and why runs failed.
    #[arg(value_name = "OUT")]
    pub status_out: Option<PathBuf>,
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
    /// Run only shard I of N (1 <= I <= N) of the runs, e.g. --shard 3/10: a fixed, balanced
    /// partition; shards may run at once on any machines that share --out, and never do a run
    /// twice. Shards do not aggregate (run `microcolony aggregate OUT` after the last one).
    #[arg(long, value_name = "I/N", value_parser = Shard::parse)]
    pub shard: Option<Shard>,
    /// Address-space limit of each run in GiB (default: 90 % of the machine's or the job's
    /// memory shared by --jobs, at least 1; 0: none). A run beyond it fails alone.
    #[arg(long, value_name = "GIB")]
    pub run_memory: Option<f64>,
    /// Run the runs inside this process instead of one child process each (an abort or running
    /// out of memory then stops the whole sweep).
    #[arg(long)]
    pub in_process: bool,
    /// Write Slurm scripts instead of running: <out>/slurm/sweep.sbatch (a job array, one task
    /// per shard) and <out>/slurm/aggregate.sbatch, and print the sbatch commands. Again after
    /// failures or cancellations: only shards with missing runs are in the new array.
    #[arg(long)]
    pub slurm: bool,
    /// With --slurm: submit both jobs (the aggregation after the array) and print their ids.
    #[arg(long, requires = "slurm")]
    pub submit: bool,
    /// With --slurm: the partition (queue).
    #[arg(long, requires = "slurm", value_name = "P")]
    pub partition: Option<String>,
    /// With --slurm: time limit of each array task, HH:MM:SS or D-HH:MM:SS.
    #[arg(long, requires = "slurm", value_name = "HH:MM:SS")]
    pub time: Option<String>,
    /// With --slurm: CPUs per array task = runs at once in each shard.
    #[arg(long, requires = "slurm", value_name = "C", default_value_t = 1)]
    pub cpus_per_task: usize,
    /// With --slurm: at most K array tasks at once.
    #[arg(long, requires = "slurm", value_name = "K")]
    pub array_max: Option<usize>,
    /// With --slurm: number of shards (array tasks); default one per C runs, at most 1000.
    #[arg(long, requires = "slurm", value_name = "N")]
    pub shards: Option<usize>,
    /// With --slurm: Slurm's warning this many seconds before the time limit (USR1): the task
    /// then starts no new run and is requeued for the rest.
    #[arg(
        long,
        requires = "slurm",
        value_name = "SECONDS",
        default_value_t = 300
    )]
    pub warn_before: u64,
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
    if args.file.as_deref() == Some("status") {
        let Some(out) = &args.status_out else {
            bail!("give the sweep's output folder: `microcolony sweep status OUT`");
        };
        let st = microcolony_sweep::status::status(out)?;
        println!("sweep {} in {}:", st.name, out.display());
        print!("{}", st.to_table());
        return Ok(());
    }
    if let Some(extra) = &args.status_out {
        bail!(
            "unexpected argument {}: only `microcolony sweep status OUT` takes a second one",
            extra.display()
        );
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
    let run_memory = match args.run_memory {
        Some(g) if !(g.is_finite() && g >= 0.0) => {
            bail!("--run-memory {g} is not a size in GiB (a number >= 0; 0 means no limit)")
        }
        Some(g) => Some((g * (1u64 << 30) as f64) as u64),
        None => None,
    };
    if args.slurm {
        return slurm_cmd(args, &spec, &out);
    }
    let jobs = effective_jobs(args.jobs.unwrap_or(0));
    if !args.quiet {
        eprintln!(
            "sweep {}: {} points x {} replicates = {} runs{} into {} on {jobs} job(s)",
            spec.name,
            spec.points().len(),
            spec.replicates,
            spec.run_count(),
            args.shard
                .map(|s| format!(
                    " (shard {s}: {} of them)",
                    slurm::sizes(&spec, s.count)[s.index - 1]
                ))
                .unwrap_or_default(),
            out.display()
        );
    }
    let sharded = args.shard.is_some();
    let summary = run_sweep_with(
        &spec,
        &out,
        &SweepOptions {
            jobs,
            progress: !args.quiet,
            retry_failed: args.retry_failed,
            rerun_changed: args.rerun_changed,
            // The last shard cannot tell it is the last: aggregation is a step of its own.
            aggregate: !sharded,
            figures: if args.no_figures || sharded {
                None
            } else {
                Some(microcolony_paper::figures::draw_all)
            },
            isolation: if args.in_process {
                Isolation::InProcess
            } else {
                Isolation::Auto
            },
            run_memory,
            shard: args.shard,
            stop: Some(slurm::stop_on_signal()?),
            log_runs: sharded,
        },
    )?;
    println!(
        "{}{}: {} runs, {} already done, {} run now ({} failed){} in {:.1} s; {}",
        summary.name,
        args.shard
            .map(|s| format!(" shard {s}"))
            .unwrap_or_default(),
        summary.total,
        summary.skipped,
        summary.ran.len(),
        summary.failed.len(),
        if summary.elsewhere > 0 {
            format!(", {} done or running elsewhere", summary.elsewhere)
        } else {
            String::new()
        },
        summary.wall_time_s,
        if sharded {
            format!(
                "aggregate with `microcolony aggregate {}` when every shard is done",
                out.display()
            )
        } else {
            format!("results in {}", out.join("points.csv").display())
        }
    );
    if summary.not_started > 0 {
        println!(
            "  stopped on a signal (USR1): {} run(s) not started; rerun the same command (or let Slurm requeue the task) to do them",
            summary.not_started
        );
    }
    for (id, msg) in summary.failed.iter().take(5) {
        println!("  failed {id}: {msg}");
    }
    if summary.failed.len() > 5 {
        println!("  ... and {} more (see runs.csv)", summary.failed.len() - 5);
    }
    Ok(())
}

/// `microcolony sweep … --slurm`: writes the job scripts, prints or submits them.
fn slurm_cmd(
    args: &SweepArgs,
    spec: &microcolony_sweep::SweepSpec,
    out: &std::path::Path,
) -> Result<()> {
    if args.shard.is_some() {
        bail!("--slurm makes its own shards (--shards N); leave out --shard");
    }
    std::fs::create_dir_all(out).map_err(|e| {
        anyhow::anyhow!(
            "could not create {}: {e}; choose another --out",
            out.display()
        )
    })?;
    let out = std::fs::canonicalize(out)?;
    let program = std::fs::canonicalize(std::env::current_exe()?)?;
    let mut sweep_args = Vec::new();
    if let Some(g) = args.run_memory {
        sweep_args.extend(["--run-memory".to_string(), g.to_string()]);
    }
    if args.in_process {
        sweep_args.push("--in-process".into());
    }
    let plan = slurm::write_scripts(
        spec,
        &SlurmOptions {
            program,
            out: out.clone(),
            shards: args.shards.unwrap_or(0),
            partition: args.partition.clone(),
            time: args.time.clone(),
            cpus_per_task: args.cpus_per_task,
            array_max: args.array_max,
            warn_before_s: args.warn_before,
            retry_failed: args.retry_failed,
            sweep_args,
        },
    )?;
    let sizes = slurm::sizes(spec, plan.shards);
    let (lo, hi) = (
        *sizes.iter().min().unwrap_or(&0),
        *sizes.iter().max().unwrap_or(&0),
    );
    let count = |n: usize| sizes.iter().filter(|&&s| s == n).count();
    println!(
        "sweep {}: {} runs in {} shards ({}), {} at once in each task",
        spec.name,
        spec.run_count(),
        plan.shards,
        if lo == hi {
            format!("{hi} runs each")
        } else {
            format!("{} of {hi} runs, {} of {lo}", count(hi), count(lo))
        },
        args.cpus_per_task
    );
    println!(
        "wrote {} and {}",
        plan.sweep_script.display(),
        plan.aggregate_script.display()
    );
    if plan.running > 0 {
        println!(
            "{} run(s) are running now (claimed by live processes); they are left to them",
            plan.running
        );
    }
    if plan.array.is_empty() {
        println!(
            "nothing to submit: no run is missing{}. Aggregate with: {} aggregate {}",
            if args.retry_failed {
                ""
            } else {
                " (failed runs count as done; --retry-failed redoes them)"
            },
            std::env::current_exe()?.display(),
            out.display()
        );
        return Ok(());
    }
    println!(
        "{} missing run(s) in {} of {} shards (array {})",
        plan.missing,
        plan.array.len(),
        plan.shards,
        slurm::array_ranges(&plan.array)
    );
    if args.submit {
        let (array, agg) = plan.submit()?;
        println!("submitted array job {array} and aggregation job {agg} (after the array)");
        println!(
            "watch: squeue -j {array},{agg}   |   microcolony sweep status {}",
            out.display()
        );
    } else {
        println!(
            "submit with:
{}",
            plan.commands()
        );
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
