//! The run driver shared by the command line and the Python bindings: one colony run to its
//! stop, collecting what a run reports (the summary of MODEL.md M9, the time series, the
//! spheres at the stop). No file is written here; `microcolony run` writes these as
//! summary.json, timeseries.csv and cells.csv, and `microcolony.run` returns them as arrays, so
//! both give the same numbers for the same seed and configuration.

use microcolony::config::{Config, DynamicsConfig, JumpDrag, Scheme};
use microcolony::measure::{self, Invasion, Sample, SphereRow};
use microcolony::{Control, Failure, Observer, Outcome, Simulation, StopReason};
use serde::Serialize;
use std::time::Instant;

/// What one run produced.
#[derive(Debug, Clone)]
pub struct Finished {
    pub outcome: Outcome,
    /// One row per `run.sample_interval_min` of simulated time (timeseries.csv).
    pub samples: Vec<Sample>,
    /// Every sphere at the first invasion, or at the stop without one (cells.csv).
    pub snapshot: Vec<SphereRow>,
    pub summary: Summary,
}

/// Collects samples and the invasion snapshot, and passes every call on to `inner`.
struct Collector<'a> {
    samples: Vec<Sample>,
    invasion_snapshot: Option<Vec<SphereRow>>,
    inner: &'a mut dyn Observer,
}

impl Observer for Collector<'_> {
    fn on_sample(&mut self, sim: &Simulation, s: &Sample) {
        self.inner.on_sample(sim, s);
        self.samples.push(s.clone());
    }

    fn on_invasion(&mut self, sim: &Simulation, inv: &Invasion) {
        self.invasion_snapshot = Some(measure::snapshot(sim));
        self.inner.on_invasion(sim, inv);
    }

    fn after_step(&mut self, sim: &Simulation) -> Control {
        self.inner.after_step(sim)
    }
}

/// Runs `sim` to its stop (on the caller's rayon pool, of `threads` threads: recorded in the
/// summary, never a cause of different numbers) and collects what it reports. `observer` sees
/// every sample and the invasion as they happen (progress, frames) and may ask to stop.
pub fn run(sim: &mut Simulation, threads: usize, observer: &mut dyn Observer) -> Finished {
    let mut obs = Collector {
        samples: Vec::new(),
        invasion_snapshot: None,
        inner: observer,
    };
    let started = Instant::now();
    let outcome = sim.run(&mut obs);
    let wall = started.elapsed().as_secs_f64();
    let snapshot = obs
        .invasion_snapshot
        .take()
        .unwrap_or_else(|| measure::snapshot(sim));
    let summary = Summary::new(sim, &outcome, &obs.samples, wall, threads);
    Finished {
        outcome,
        samples: obs.samples,
        snapshot,
        summary,
    }
}

#[derive(Serialize, Debug, Clone)]
pub struct Summary {
    pub t_inv_min: Option<f64>,
    pub cells: usize,
    pub area_um2: f64,
    pub d_inv: Option<f64>,
    pub density_per_um2: f64,
    pub invaded: bool,
    pub stop_reason: StopReason,
    /// Why the run stopped as a numerical failure (then nothing here is a result).
    pub failure: Option<Failure>,
    pub failure_message: Option<String>,
    /// The friction solve over the run (decision 0012).
    pub friction_solve: FrictionSummary,
    pub seed: u64,
    /// The low-speed friction law and the other M13 choices that produced this result.
    pub variant: String,
    pub agarose_modulus_kpa: f64,
    pub friction_coefficient: f64,
    pub invasion: Option<Invasion>,
    /// The experimental analysis (two-segment fit of ln area) applied to this run's own
    /// timeseries, only where it can find a transition: the run invaded and grew on for
    /// `MIN_POST_INVASION_SAMPLES` samples (the sweeps' rule, `fit_growth`). Its
    /// `invasion_time` is the fitted break, not the simulated invasion: `curve_fit_meaning`.
    pub curve_fit: Option<microcolony_analysis::CurveFit>,
    pub curve_fit_error: Option<String>,
    /// What each fitted time means (decision 0024).
    pub curve_fit_meaning: String,
    /// The growth fit of the sweeps' run records (`fit_growth`): the doubling time by one rule.
    pub growth_fit: Option<microcolony_analysis::GrowthFit>,
    pub growth_fit_error: Option<String>,
    pub final_time_min: f64,
    pub final_cells: usize,
    pub steps: u64,
    pub sphere_steps: u64,
    pub wall_time_s: f64,
    pub sphere_steps_per_s: f64,
    pub threads: usize,
    pub version: String,
    pub config: Config,
}

/// The friction solves of a run, from the samples' per-interval statistics.
#[derive(Serialize, Debug, Clone, Default)]
pub struct FrictionSummary {
    /// dynamics.friction_tolerance (µm/h) and dynamics.friction_relative_tolerance: a sphere's
    /// solve is converged when its last change is below tolerance + relative_tolerance·|v|.
    pub tolerance: f64,
    pub relative_tolerance: f64,
    /// dynamics.position_tolerance (µm), the overdamped scheme's third part: + this/dt.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub position_tolerance: Option<f64>,
    /// Mean and largest Gauss–Seidel sweeps per step (after the first sweep, only the spheres
    /// still moving by more than the tolerance are swept).
    pub mean_sweeps: f64,
    pub most_sweeps: u32,
    /// The largest final residual of a step (µm/h), and the steps that ended above the
    /// tolerance at dynamics.friction_max_sweeps.
    pub largest_residual: f64,
    pub unconverged_steps: u64,
    /// The run's solver work, every solve's (the retried ones included): Newton iterations
    /// (overdamped) or sweeps (inertial), the overdamped scheme's conjugate-gradient
    /// iterations and evaluations of Φ, its steps retried with a shorter dt and its steps
    /// taken as quasi-static jumps or their substeps (0 for the inertial scheme).
    pub solver_iterations: u64,
    pub cg_iterations: u64,
    pub potential_evaluations: u64,
    pub rejected_steps: u64,
    pub jump_steps: u64,
    /// The simulated minutes the overdamped scheme took in jump substeps, and the largest
    /// drag a substep added (nN·h/µm): motion held by a numerical drag, not the model's.
    pub jump_substep_minutes: f64,
    pub largest_jump_drag: f64,
}

impl FrictionSummary {
    /// The run's solver statistics from its samples, with the tolerances of `d`.
    pub fn of(samples: &[Sample], d: &DynamicsConfig, steps: u64) -> Self {
        let mut f = FrictionSummary {
            tolerance: d.friction_tolerance,
            relative_tolerance: d.friction_relative_tolerance,
            position_tolerance: (d.scheme == Scheme::Overdamped).then_some(d.position_tolerance),
            ..Default::default()
        };
        let mut weighted = 0.0;
        let mut prev_t = 0.0;
        for s in samples {
            f.most_sweeps = f.most_sweeps.max(s.friction_sweeps_max);
            f.largest_residual = f.largest_residual.max(s.friction_residual_max);
            f.unconverged_steps += s.friction_unconverged_steps;
            weighted += s.friction_sweeps_mean * (s.time_min - prev_t);
            prev_t = s.time_min;
            // The samples hold ratios of whole counts: the counts again, to the nearest.
            let iterations = s.steps as f64 * s.solver_iterations_per_step;
            f.solver_iterations += iterations.round() as u64;
            f.cg_iterations += (iterations * s.cg_iterations_mean).round() as u64;
            f.potential_evaluations +=
                (s.steps as f64 * s.potential_evaluations_per_step).round() as u64;
            f.rejected_steps += s.rejected_steps;
            f.jump_steps += s.jump_steps;
            f.jump_substep_minutes += s.jump_substep_minutes;
            f.largest_jump_drag = f.largest_jump_drag.max(s.jump_drag_max);
        }
        if prev_t > 0.0 && steps > 0 {
            f.mean_sweeps = weighted / prev_t;
        }
        f
    }
}

impl Summary {
    pub fn new(
        sim: &Simulation,
        outcome: &Outcome,
        samples: &[Sample],
        wall: f64,
        threads: usize,
    ) -> Self {
        let times: Vec<f64> = samples.iter().map(|s| s.time_min).collect();
        let areas: Vec<f64> = samples.iter().map(|s| s.area_um2).collect();
        let inv = outcome.invasion.clone();
        let t_inv = inv.as_ref().map(|i| i.t_inv_min);
        let (curve_fit, curve_fit_error) = curve_fit_of(&times, &areas, t_inv, sim.config.seed);
        let (growth_fit, growth_fit_error) =
            microcolony_analysis::fit_growth(&times, &areas, t_inv, sim.config.seed);
        let g = {
            let mut g = microcolony::geometry::Geometry::default();
            g.refresh(&sim.state, sim.geometry_params());
            g
        };
        let (cells, area) = match &inv {
            Some(i) => (i.cells, i.area_um2),
            None => (sim.state.cells(), g.area),
        };
        Self {
            t_inv_min: inv.as_ref().map(|i| i.t_inv_min),
            cells,
            area_um2: area,
            d_inv: inv.as_ref().map(|i| i.d_inv),
            density_per_um2: cells as f64 / area,
            invaded: inv.is_some(),
            stop_reason: outcome.stop,
            failure: outcome.failure.clone(),
            failure_message: outcome.failure.as_ref().map(|f| f.message()),
            friction_solve: FrictionSummary::of(samples, &sim.config.dynamics, outcome.steps),
            seed: sim.config.seed,
            variant: sim.config.variant(),
            agarose_modulus_kpa: sim.agarose_modulus(),
            friction_coefficient: sim.friction_coefficient(),
            invasion: inv,
            curve_fit,
            curve_fit_error,
            curve_fit_meaning: CURVE_FIT_MEANING.into(),
            growth_fit,
            growth_fit_error,
            final_time_min: sim.minutes(),
            final_cells: sim.state.cells(),
            steps: outcome.steps,
            sphere_steps: outcome.sphere_steps,
            wall_time_s: wall,
            sphere_steps_per_s: outcome.sphere_steps as f64 / wall.max(1e-9),
            threads,
            version: env!("CARGO_PKG_VERSION").to_string(),
            config: sim.config.clone(),
        }
    }

    pub fn readable(&self) -> String {
        let mut s = String::new();
        let c = &self.config;
        s.push_str(&format!(
            "microcolony: C_a = {} % (E_a = {:.0} kPa, k = {:.3}, α = {}), seed {}\nvariant: {}\n",
            c.agarose.concentration,
            self.agarose_modulus_kpa,
            self.friction_coefficient,
            c.surface_friction.alpha,
            self.seed,
            self.variant
        ));
        if let Some(m) = &self.failure_message {
            s.push_str(&format!("  NUMERICAL FAILURE: {m}\n"));
        }
        match &self.invasion {
            Some(i) => s.push_str(&format!(
                "  invasion        yes, at t_inv = {:.1} min\n  cells           {}\n  area            {:.1} µm²\n  d_inv           {:.3}\n  density         {:.4} cells/µm²\n",
                i.t_inv_min, i.cells, i.area_um2, i.d_inv, i.density_per_um2
            )),
            None => s.push_str(&format!(
                "  invasion        no (stopped: {:?} at {:.1} min)\n  cells           {}\n  area            {:.1} µm²\n  density         {:.4} cells/µm²\n",
                self.stop_reason, self.final_time_min, self.cells, self.area_um2, self.density_per_um2
            )),
        }
        if self.stop_reason == StopReason::NumericalFailure {
            s.push_str("  growth curve    (not fitted: the run failed numerically)\n");
        } else if let Some(f) = &self.curve_fit {
            s.push_str(&format!(
                "  growth curve    {} (two-segment fit of ln area after the invasion; the break is the experiment's estimate, t_inv above is the simulated one)\n",
                f.describe("min")
            ));
        } else if let Some(g) = &self.growth_fit {
            // Without samples after an invasion the best hinge is the start-up kink of ln area,
            // not a transition: no break is reported.
            let why = if self.invaded {
                "stopped at invasion: --continue-after-invasion gives the two-segment fit"
            } else {
                "no invasion, so no break is fitted"
            };
            s.push_str(&format!(
                "  growth curve    doubling time {:.1} min (one line through ln area; {why})\n",
                g.doubling_time_min
            ));
        }
        let f = &self.friction_solve;
        s.push_str(&format!(
            "  friction solve  {:.1} sweeps per step on average, {} at most; largest residual {:.3} µm/h (tolerance {} µm/h + {} % of the sphere's speed{}); {} steps unconverged\n",
            f.mean_sweeps,
            f.most_sweeps,
            f.largest_residual,
            f.tolerance,
            100.0 * f.relative_tolerance,
            f.position_tolerance
                .map(|p| format!(" + {p} µm/dt"))
                .unwrap_or_default(),
            f.unconverged_steps
        ));
        if f.potential_evaluations > 0 {
            s.push_str(&format!(
                "  solver work     {} Newton iterations ({} conjugate-gradient), {} evaluations of the potential; {} steps retried shorter, {} jump steps\n",
                f.solver_iterations,
                f.cg_iterations,
                f.potential_evaluations,
                f.rejected_steps,
                f.jump_steps
            ));
            if f.jump_substep_minutes > 0.0 {
                let on = match c.dynamics.jump_drag {
                    JumpDrag::Global => "every sphere",
                    JumpDrag::Local => {
                        "the jumping cells, or every sphere where a substep fell back"
                    }
                };
                s.push_str(&format!(
                    "  jump substeps   {:.2} simulated min, under an added drag of up to {:.3e} nN·h/µm (it slows {on}: compare the friction laws' drags)\n",
                    f.jump_substep_minutes, f.largest_jump_drag
                ));
            }
        }
        s.push_str(&format!(
            "  wall time       {:.2} s on {} thread(s)\n  speed           {:.3e} sphere-steps/s ({} steps)",
            self.wall_time_s, self.threads, self.sphere_steps_per_s, self.steps
        ));
        s
    }
}

/// What summary.json's fitted times mean.
pub const CURVE_FIT_MEANING: &str = "t_inv_min is the simulated invasion (the first sphere past run.invasion_gap). curve_fit is the experiment's analysis of this run's area curve, made only when the run invaded and grew on for at least 4 samples: curve_fit.invasion_time is where two fitted lines of ln(area) cross, a break only when curve_fit.break_found (the two segments beat one line by delta_bic >= 10, BIC), otherwise the best hinge of a curve without a break; curve_fit.doubling_time is ln 2 over the slope before it, curve_fit.line_doubling_time over one line. growth_fit is the fit of the sweeps' run records (the same rule): its crossover_min is that same fitted break, never the simulated invasion.";

/// The two-segment fit of the run's area curve, only where it can find a transition: after an
/// invasion with samples after it (the rule of `fit_growth`), of an area that grows.
fn curve_fit_of(
    times: &[f64],
    areas: &[f64],
    t_inv: Option<f64>,
    seed: u64,
) -> (Option<microcolony_analysis::CurveFit>, Option<String>) {
    let need = microcolony_analysis::curve::MIN_POST_INVASION_SAMPLES;
    let Some(t) = t_inv else {
        return (None, Some("no invasion: a break of ln(area) would be the start-up kink, not a transition (growth_fit has the doubling time)".into()));
    };
    let post = times.iter().filter(|&&x| x > t).count();
    if post < need {
        return (None, Some(format!("{post} sample(s) after the invasion, the two-segment fit needs {need} (--continue-after-invasion); growth_fit has the doubling time")));
    }
    match microcolony_analysis::fit_series(times, areas, 200, seed)
        .and_then(|f| f.require_growth().map(|_| f))
    {
        Ok(f) => (Some(f), None),
        Err(e) => (None, Some(e.to_string())),
    }
}
