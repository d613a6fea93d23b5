//! `microcolony bench`: standard workloads, timed as whole runs (never as tests).
//! W1: the real job (one default colony from one cell to 500 cells);
//! W2: a dense 2,000-cell colony (24,000 spheres) advanced 2,000 steps;
//! W3: dense colonies of 1,000 / 10,000 / 100,000 cells advanced a fixed number of steps, in
//! timed windows after one untimed step (the median window is reported).

use anyhow::{bail, Result};
use clap::Args;
use microcolony::simulation::{PHASES, PHASE_NEIGHBOURS};
use microcolony::{builders, Config, Execution, Preset, Simulation};
use serde::Serialize;
use std::time::Instant;

#[derive(Args, Debug, Clone)]
pub struct BenchArgs {
    /// Run one workload alone (W1, W2, W3).
    #[arg(long)]
    pub workload: Option<String>,
    /// Print a JSON array instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Worker threads (default: all cores).
    #[arg(long, allow_negative_numbers = true, value_parser = crate::values::at_least_one)]
    pub threads: Option<usize>,
    /// Steps of W2 (default 2000).
    #[arg(long, default_value_t = 2000, allow_negative_numbers = true, value_parser = crate::values::at_least_one64)]
    pub w2_steps: u64,
    /// Cells at which W1 stops (default 500, the paper's size at invasion).
    #[arg(long, default_value_t = 500, allow_negative_numbers = true, value_parser = crate::values::at_least_one)]
    pub w1_cells: usize,
    /// Cells of W2's colony (default 2000; smaller colonies show the cache effects).
    #[arg(long, default_value_t = 2000, allow_negative_numbers = true, value_parser = crate::values::at_least_one)]
    pub w2_cells: usize,
    /// Steps of each timed window of a W3 colony.
    #[arg(long, default_value_t = 50, allow_negative_numbers = true, value_parser = crate::values::at_least_one64)]
    pub w3_steps: u64,
    /// Cells of the W3 colonies (comma-separated; smaller ones make a quick check).
    #[arg(long, value_delimiter = ',', default_values_t = [1_000usize, 10_000, 100_000])]
    pub w3_cells: Vec<usize>,
    /// Timed windows per W3 colony, after one untimed step (the first neighbour build and the
    /// growth of the rows); the median window is reported. Five, because a window of the 1k
    /// colony lasts 20–30 ms and this host's noise comes in bursts longer than that.
    #[arg(long, default_value_t = 5, allow_negative_numbers = true, value_parser = crate::values::at_least_one64)]
    pub w3_repeats: u64,
    /// Also print where the time goes, per phase of the step (ns per sphere-step).
    #[arg(long)]
    pub profile: bool,
    /// Benchmark this preset instead of the default (`regularized`, `literal` or `overdamped`).
    #[arg(long, value_parser = Preset::parse, value_name = "NAME")]
    pub preset: Option<Preset>,
    /// Override a configuration key, as in `run` (repeatable): times a variant of the model.
    #[arg(long, value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Loops over fewer spheres than this run on one thread (granularity experiments; results
    /// never depend on it).
    #[arg(long, value_name = "SPHERES", default_value_t = microcolony::parallel::SERIAL_BELOW, allow_negative_numbers = true, value_parser = crate::values::count)]
    pub serial_below: usize,
    /// Smallest parallel task, in spheres (granularity experiments).
    #[arg(long, value_name = "SPHERES", default_value_t = microcolony::parallel::MIN_CHUNK, allow_negative_numbers = true, value_parser = crate::values::at_least_one)]
    pub chunk: usize,
}

/// The configuration the workloads start from: the preset, then every --set.
fn base_config(args: &BenchArgs) -> Result<Config> {
    Config::layered(args.preset, None, &args.set).map_err(anyhow::Error::msg)
}

#[derive(Serialize, Debug)]
struct Row {
    workload: String,
    spheres: usize,
    steps: u64,
    threads: usize,
    wall_s: f64,
    ns_per_sphere_step: f64,
    /// The same without the neighbour search: how often the list is rebuilt depends on how
    /// fast a colony moves, so colonies of different sizes compare on the rest of the step.
    ns_per_sphere_step_without_neighbour_search: f64,
    sphere_steps_per_s: f64,
    /// Simulated time of the timed stretch (h), its mean step (h) and the wall time per
    /// simulated hour (s/h): the cost that compares two schemes, whose steps differ.
    simulated_h: f64,
    mean_dt_h: f64,
    wall_s_per_simulated_h: f64,
    /// Per step: the friction solve's sweeps (inertial) or Newton iterations (overdamped),
    /// and the overdamped scheme's conjugate-gradient iterations; W2/W3 only (W1's run
    /// resets the counts at every sample).
    #[serde(skip_serializing_if = "Option::is_none")]
    solver_iterations_per_step: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    inner_iterations_per_step: Option<f64>,
    /// Overdamped only: evaluations of Φ per step (each Newton iteration's, the line search's
    /// trials, the jumps' force imbalance at rest), and the share of the simulated time taken
    /// in quasi-static jump substeps (motion under a numerical drag, decision 0018).
    #[serde(skip_serializing_if = "Option::is_none")]
    potential_evaluations_per_step: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    jump_substep_share: Option<f64>,
    neighbour_builds: u64,
    /// Share of the wall time spent building the neighbour list.
    neighbour_share: f64,
    /// Half-list pairs and touching pairs per sphere at the end (contact density, to compare
    /// with other codes).
    pairs_per_sphere: f64,
    contacts_per_sphere: f64,
    peak_rss_mib: f64,
    /// ns per sphere-step in each phase of the step (`microcolony::simulation::PHASES`).
    phases: Vec<(String, f64)>,
    /// W3 only: ns per sphere-step of every timed window, in order (the row reports their
    /// median; `steps` and `wall_s` are the median window's).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    windows_ns_per_sphere_step: Vec<f64>,
    /// W3 only: the neighbour build of the untimed first step, in ns per sphere (the windows
    /// of a large, slowly moving colony may need no build at all).
    #[serde(skip_serializing_if = "Option::is_none")]
    first_build_ns_per_sphere: Option<f64>,
}

fn peak_rss_mib() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .map(|l| l.to_string())
        })
        .and_then(|l| {
            l.split_whitespace()
                .nth(1)
                .and_then(|v| v.parse::<f64>().ok())
        })
        .map(|kb| kb / 1024.0)
        .unwrap_or(f64::NAN)
}

fn dense_sim(base: &Config, cells: usize, ex: Execution) -> Result<Simulation> {
    let mut c = base.clone();
    c.run.stop_at_invasion = false;
    let mut sim = Simulation::new(c.clone())?;
    sim.set_execution(ex);
    sim.set_state(builders::dense_colony(&c, cells));
    Ok(sim)
}

fn dense(
    base: &Config,
    name: &str,
    cells: usize,
    steps: u64,
    threads: usize,
    ex: Execution,
) -> Result<Row> {
    let mut sim = dense_sim(base, cells, ex)?;
    sim.enable_profile();
    let since = Mark::now(&sim);
    let start = Instant::now();
    for _ in 0..steps {
        sim.step();
    }
    let wall = start.elapsed().as_secs_f64();
    Ok(with_solver(
        row(name, &sim, since, wall, threads),
        &sim,
        since,
    ))
}

/// The row with the solver's iterations per step since `since` (stepped, never sampled:
/// the counts were not reset in between).
fn with_solver(mut r: Row, sim: &Simulation, since: Mark) -> Row {
    let fs = sim.friction_stats();
    let steps = (fs.steps - since.solves).max(1) as f64;
    // Every solve's iterations, the retried ones included: what the steps cost.
    r.solver_iterations_per_step =
        Some((fs.sweeps + fs.discarded_sweeps - since.sweeps) as f64 / steps);
    r.inner_iterations_per_step = Some((fs.inner_iterations - since.inner) as f64 / steps);
    let evaluations = fs.evaluations - since.evaluations;
    if evaluations > 0 {
        r.potential_evaluations_per_step = Some(evaluations as f64 / steps);
        r.jump_substep_share = Some((fs.substep_h - since.substep_h) / r.simulated_h);
    }
    r
}

/// A W3 colony: one untimed step, then `repeats` timed windows of `steps` steps each; the row
/// of the median window (its phases, builds and wall time), with every window's cost listed.
/// The host's noise comes in bursts of seconds, which one short window of a small colony
/// cannot tell from its own cost.
fn scaling(
    base: &Config,
    name: &str,
    cells: usize,
    steps: u64,
    repeats: u64,
    threads: usize,
    ex: Execution,
) -> Result<Row> {
    let mut sim = dense_sim(base, cells, ex)?;
    sim.enable_profile();
    sim.step();
    let first_build = sim
        .profile()
        .map(|p| p[PHASE_NEIGHBOURS] as f64)
        .unwrap_or(f64::NAN)
        / sim.state.spheres().max(1) as f64;
    let mut rows = Vec::new();
    for _ in 0..repeats.max(1) {
        let since = Mark::now(&sim);
        sim.enable_profile();
        let start = Instant::now();
        for _ in 0..steps {
            sim.step();
        }
        let wall = start.elapsed().as_secs_f64();
        rows.push(with_solver(
            row(name, &sim, since, wall, threads),
            &sim,
            since,
        ));
    }
    let windows: Vec<f64> = rows.iter().map(|r| r.ns_per_sphere_step).collect();
    rows.sort_by(|a, b| a.ns_per_sphere_step.total_cmp(&b.ns_per_sphere_step));
    let mut median = rows.swap_remove(rows.len() / 2);
    median.windows_ns_per_sphere_step = windows;
    median.first_build_ns_per_sphere = Some(first_build);
    Ok(median)
}

/// A run's counters where a timed stretch starts (all zero for a whole run).
#[derive(Clone, Copy, Default)]
struct Mark {
    steps: u64,
    sphere_steps: u64,
    builds: u64,
    time_h: f64,
    solves: u64,
    sweeps: u64,
    inner: u64,
    evaluations: u64,
    substep_h: f64,
}

impl Mark {
    fn now(sim: &Simulation) -> Self {
        let fs = sim.friction_stats();
        Self {
            steps: sim.step_count,
            sphere_steps: sim.sphere_steps,
            builds: sim.neighbours.builds,
            time_h: sim.state.time,
            solves: fs.steps,
            sweeps: fs.sweeps + fs.discarded_sweeps,
            inner: fs.inner_iterations,
            evaluations: fs.evaluations,
            substep_h: fs.substep_h,
        }
    }
}

/// The row of the stretch from `since` to now, which took `wall` seconds (the profile must
/// have been enabled at `since`).
fn row(name: &str, sim: &Simulation, since: Mark, wall: f64, threads: usize) -> Row {
    let ss = (sim.sphere_steps - since.sphere_steps) as f64;
    let n = sim.state.spheres().max(1) as f64;
    let contacts: usize = (0..sim.state.spheres())
        .map(|i| sim.contacts_of(i).count())
        .sum();
    let prof = sim.profile().copied().unwrap_or_default();
    let simulated_h = sim.state.time - since.time_h;
    let steps = sim.step_count - since.steps;
    Row {
        simulated_h,
        mean_dt_h: simulated_h / steps.max(1) as f64,
        wall_s_per_simulated_h: wall / simulated_h,
        solver_iterations_per_step: None,
        inner_iterations_per_step: None,
        potential_evaluations_per_step: None,
        jump_substep_share: None,
        neighbour_share: prof[PHASE_NEIGHBOURS] as f64 * 1e-9 / wall,
        pairs_per_sphere: sim.neighbours.pairs() as f64 / n,
        contacts_per_sphere: contacts as f64 / n,
        phases: PHASES
            .iter()
            .zip(prof)
            .map(|(p, t)| (p.to_string(), t as f64 / ss))
            .collect(),
        workload: name.into(),
        spheres: sim.state.spheres(),
        steps,
        threads,
        wall_s: wall,
        ns_per_sphere_step: wall * 1e9 / ss,
        ns_per_sphere_step_without_neighbour_search: (wall * 1e9 - prof[PHASE_NEIGHBOURS] as f64)
            / ss,
        sphere_steps_per_s: ss / wall,
        neighbour_builds: sim.neighbours.builds - since.builds,
        peak_rss_mib: peak_rss_mib(),
        windows_ns_per_sphere_step: Vec::new(),
        first_build_ns_per_sphere: None,
    }
}

fn w1(base: &Config, cells: usize, threads: usize, ex: Execution) -> Result<Row> {
    let mut c = base.clone();
    c.run.stop_at_invasion = false;
    c.run.max_cells = cells;
    let mut sim = Simulation::new(c)?;
    sim.set_execution(ex);
    sim.enable_profile();
    let start = Instant::now();
    sim.run(&mut ());
    let wall = start.elapsed().as_secs_f64();
    Ok(row("W1", &sim, Mark::default(), wall, threads))
}

pub fn bench(args: &BenchArgs) -> Result<()> {
    let threads = args.threads.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    let which = args.workload.as_deref().map(|w| w.to_uppercase());
    if let Some(w) = &which {
        if !["W1", "W2", "W3"].contains(&w.as_str()) {
            bail!("unknown workload `{w}`; choose W1, W2 or W3");
        }
    }
    let base = base_config(args)?;
    let ex = Execution {
        serial_below: args.serial_below,
        chunk: args.chunk,
        ..Execution::default()
    };
    let wants = |w: &str| which.as_deref().is_none_or(|x| x == w);
    let rows = pool.install(|| -> Result<Vec<Row>> {
        let mut rows = Vec::new();
        if wants("W1") {
            rows.push(w1(&base, args.w1_cells, threads, ex)?);
        }
        if wants("W2") {
            rows.push(dense(
                &base,
                "W2",
                args.w2_cells,
                args.w2_steps,
                threads,
                ex,
            )?);
        }
        if wants("W3") {
            for &cells in &args.w3_cells {
                rows.push(scaling(
                    &base,
                    &format!("W3-{cells}"),
                    cells,
                    args.w3_steps,
                    args.w3_repeats,
                    threads,
                    ex,
                )?);
            }
        }
        Ok(rows)
    })?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
    } else {
        print_table(&rows, args.profile);
    }
    Ok(())
}

/// The rows as the text table, W1–W3 ratios and (with `profile`) the phases.
fn print_table(rows: &[Row], profile: bool) {
    println!(
        "{:<10} {:>9} {:>8} {:>4} {:>9} {:>10} {:>12} {:>9} {:>10} {:>11} {:>9} {:>5} {:>9} {:>9}",
        "workload",
        "spheres",
        "steps",
        "thr",
        "wall s",
        "ns/sph-st",
        "sph-steps/s",
        "mean dt h",
        "wall s/sim h",
        "iter/step",
        "nl builds",
        "nl %",
        "cont/sph",
        "peak MiB"
    );
    for r in rows {
        println!(
            "{:<10} {:>9} {:>8} {:>4} {:>9.2} {:>10.1} {:>12.3e} {:>9.2e} {:>11.1} {:>9} {:>9} {:>5.1} {:>9.2} {:>9.0}",
            r.workload,
            r.spheres,
            r.steps,
            r.threads,
            r.wall_s,
            r.ns_per_sphere_step,
            r.sphere_steps_per_s,
            r.mean_dt_h,
            r.wall_s_per_simulated_h,
            match (r.solver_iterations_per_step, r.inner_iterations_per_step) {
                (Some(s), Some(i)) if i > 0.0 => format!("{s:.1}+{i:.0}"),
                (Some(s), _) => format!("{s:.1}"),
                _ => "–".into(),
            },
            r.neighbour_builds,
            100.0 * r.neighbour_share,
            r.contacts_per_sphere,
            r.peak_rss_mib
        );
    }
    println!("(iter/step: friction sweeps per step, inertial; Newton + conjugate-gradient iterations per step, overdamped. Compare schemes by wall s/sim h: their steps differ.)");
    for r in rows {
        if let (Some(e), Some(j)) = (r.potential_evaluations_per_step, r.jump_substep_share) {
            println!(
                "{}: {e:.1} evaluations of the potential per step; {:.1} % of the simulated time in jump substeps",
                r.workload,
                100.0 * j
            );
        }
    }
    for r in rows
        .iter()
        .filter(|r| !r.windows_ns_per_sphere_step.is_empty())
    {
        let w: Vec<String> = r
            .windows_ns_per_sphere_step
            .iter()
            .map(|x| format!("{x:.1}"))
            .collect();
        println!(
            "{}: ns/sphere-step of each window: {}; first neighbour build {:.0} ns/sphere",
            r.workload,
            w.join(" / "),
            r.first_build_ns_per_sphere.unwrap_or(f64::NAN)
        );
    }
    let w3: Vec<&Row> = rows
        .iter()
        .filter(|r| r.workload.starts_with("W3-"))
        .collect();
    if let Some((first, rest)) = w3.split_first() {
        for r in rest {
            println!(
                "{} against {}: {:.2}x ({:.1} / {:.1} ns); without the neighbour search {:.2}x ({:.1} / {:.1} ns)",
                r.workload,
                first.workload,
                r.ns_per_sphere_step / first.ns_per_sphere_step,
                r.ns_per_sphere_step,
                first.ns_per_sphere_step,
                r.ns_per_sphere_step_without_neighbour_search
                    / first.ns_per_sphere_step_without_neighbour_search,
                r.ns_per_sphere_step_without_neighbour_search,
                first.ns_per_sphere_step_without_neighbour_search,
            );
        }
    }
    if profile {
        for r in rows {
            println!("\n{}: ns per sphere-step by phase", r.workload);
            for (p, t) in &r.phases {
                println!("  {p:<26} {t:>8.1}");
            }
        }
    }
}
