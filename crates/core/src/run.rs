//! A run: the loop of steps, the invasion check, the physical-failure checks (decision 0013)
//! and the observers that receive samples and the invasion.

use crate::measure::{self, Invasion, Sample};
use crate::record::SphereRow;
use crate::simulation::Simulation;

/// Receives what a run produces. Default methods do nothing.
pub trait Observer {
    /// Called every `run.sample_interval_min` of simulated time (and at the start).
    fn on_sample(&mut self, _sim: &Simulation, _sample: &Sample) {}
    /// Called once, at the first invasion.
    fn on_invasion(&mut self, _sim: &Simulation, _invasion: &Invasion) {}
    /// Called after every step, between two iterations of the loop: the point at which a
    /// [`Simulation::snapshot`] restores to a run that goes on bit for bit. [`Control::Stop`]
    /// ends the run there ([`StopReason::Interrupted`]).
    fn after_step(&mut self, _sim: &Simulation) -> Control {
        Control::Continue
    }
}

/// Whether the run loop goes on ([`Observer::after_step`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Control {
    Continue,
    Stop,
}

impl Observer for () {}

/// Why a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    Invasion,
    MaxCells,
    MaxMinutes,
    /// The state left physical bounds ([`Failure`]): a numerical failure, never a result.
    NumericalFailure,
    /// An observer stopped it between two steps ([`Control::Stop`]; the program's interrupt).
    Interrupted,
}

/// A state that left physical bounds: what, where and when (decision 0013).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Failure {
    /// `non_finite`, `centre_below_glass`, `strain`, `speed`, `solver` (the scheme's solve
    /// failed; see `detail`), `neighbour_grid` or `footprint_raster` (the last two: spheres
    /// spread over more bins or pixels than a colony can fill, refused before allocating).
    pub kind: String,
    /// The offending value and the bound it crossed.
    pub value: f64,
    pub bound: f64,
    pub time_min: f64,
    pub cells: usize,
    /// The sphere (index now) where it happened.
    pub sphere: usize,
    /// The scheme's own account, where the failure is a solver's (kind `solver`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub detail: Option<String>,
    /// The id of that sphere's cell (as in cells.csv).
    #[serde(default)]
    pub cell: u64,
}

/// The last state a run checked and found within physical bounds, kept at every sample so that
/// a numerical failure can write it for inspection (`last_good_cells.csv`).
#[derive(Clone, Debug)]
pub struct LastGood {
    pub time_min: f64,
    pub cells: usize,
    /// Every sphere, as in cells.csv.
    pub rows: Vec<SphereRow>,
}

impl Failure {
    /// A sentence for the user: what happened and what to do.
    pub fn message(&self) -> String {
        let at = format!("sphere {} (cell {})", self.sphere, self.cell);
        let what = match self.kind.as_str() {
            "non_finite" => format!("a position or velocity of {at} became non-finite"),
            "centre_below_glass" => format!(
                "{at} sank {:.3} µm below the glass surface (its centre must stay above it)",
                -self.value
            ),
            "strain" => format!(
                "a bond of {at} reached an axial strain of {:.3} (bound ±{}: run.failure_strain)",
                self.value, self.bound
            ),
            "solver" => self.detail.clone().unwrap_or_else(|| "the step's solve failed".into()),
            "speed" => format!(
                "{at} moved at {:.3e} µm/h (bound {:.3e}: run.failure_speed)",
                self.value, self.bound
            ),
            "neighbour_grid" => format!(
                "the spheres spread so far (to {at}) that the neighbour grid would need {:.3e} bins (at most {:.3e} for this many spheres): spheres were flung out",
                self.value, self.bound
            ),
            "footprint_raster" => format!(
                "the spheres spread so far (to {at}) that the colony footprint would need {:.3e} pixels (at most {:.3e} for this many spheres): spheres were flung out",
                self.value, self.bound
            ),
            other => format!("{other} = {} at {at} (bound {})", self.value, self.bound),
        };
        let advice = if self.kind == "solver" {
            "Loosen dynamics.friction_tolerance, raise dynamics.newton_max_iterations or dynamics.cg_max_iterations, or lower dynamics.dt_min, and run again; the state of the last sample within bounds is in last_good_cells.csv"
        } else if self.kind == "strain" {
            "Likely cause: a load or a contact stiffer than the time step resolves, or cells crushed beyond what the bond law describes. Reduce dynamics.dt (or raise cell.sphere_mass) and run again; if the strain still grows, the model is outside its range (decision 0016: the paper's loads crush small colonies, the more so under friction ∝ k·N at low speed); the state of the last sample within bounds is in last_good_cells.csv"
        } else {
            "Likely cause: a force or contact stiffer than the time step resolves (a large agarose load, a stiff modulus, a small mass). Reduce dynamics.dt (or raise cell.sphere_mass, or soften the stiffest contact or load) and run again; the state of the last sample within bounds is in last_good_cells.csv"
        };
        format!(
            "numerical failure at t = {:.2} min with {} cells: {what}. This is not a colony state; no invasion is reported. {advice}",
            self.time_min, self.cells
        )
    }
}

#[derive(Clone, Debug)]
pub struct Outcome {
    pub stop: StopReason,
    pub invasion: Option<Invasion>,
    /// Why the run stopped as a numerical failure.
    pub failure: Option<Failure>,
    /// On a numerical failure: the last sampled state found within bounds.
    pub last_good: Option<LastGood>,
    pub steps: u64,
    pub sphere_steps: u64,
}

impl Simulation {
    /// Runs until invasion (or past it, see `run.stop_at_invasion`) or a limit.
    pub fn run(&mut self, observer: &mut dyn Observer) -> Outcome {
        let sample_h = self.config.run.sample_interval_min / 60.0;
        // A restored simulation goes on with the schedule it was snapshotted with, one whose
        // run an observer stopped (stepping in pieces) with its own; a new one samples now.
        let mut next_sample = self
            .resume_next_sample
            .take()
            .unwrap_or(if self.step_count > 0 {
                self.next_sample_h
            } else {
                self.state.time
            });
        let max_h = self.config.run.max_minutes / 60.0;
        let gap_limit = self.config.run.invasion_gap;
        let check_every = self.config.colony.geometry_interval as u64;
        let mut last_good: Option<LastGood> = None;
        loop {
            // Forces at the current state give its largest gap: invasion is detected on the
            // state the previous step produced, before it is advanced, and only on a state
            // within physical bounds.
            let g = self.compute_forces();
            // (NaN counts as too fast.)
            let speed_bad = self.speed_out_of_bounds();
            let due = g > gap_limit && self.invasion.is_none();
            let solver_failed = self.integrator().solver_failure().is_some();
            // A grid or raster refused as too large (flung-out spheres) is checked at once.
            let refused = self.neighbours.refused().is_some() || self.geometry.refused().is_some();
            if !g.is_finite()
                || speed_bad
                || due
                || solver_failed
                || refused
                || self.step_count.is_multiple_of(check_every)
            {
                if let Some(f) = self.physical_failure() {
                    let sample = measure::sample(self);
                    observer.on_sample(self, &sample);
                    let mut out = self.outcome(StopReason::NumericalFailure);
                    out.failure = Some(f);
                    out.last_good = last_good;
                    return out;
                }
            }
            if due {
                let inv = measure::invasion(self);
                observer.on_invasion(self, &inv);
                self.invasion = Some(inv);
                if self.config.run.stop_at_invasion {
                    let sample = measure::sample(self);
                    observer.on_sample(self, &sample);
                    return self.outcome(StopReason::Invasion);
                }
            }
            if self.state.time + 1e-12 >= next_sample {
                // Observation only: a state within bounds is kept for a failure's report.
                if self.physical_failure().is_none() {
                    last_good = Some(LastGood {
                        time_min: self.minutes(),
                        cells: self.state.cells(),
                        rows: measure::snapshot(self),
                    });
                }
                let sample = measure::sample(self);
                self.max_speed_since_sample = 0.0;
                self.reset_friction_stats();
                observer.on_sample(self, &sample);
                next_sample += sample_h;
            }
            if self.state.cells() >= self.config.run.max_cells {
                return self.outcome(StopReason::MaxCells);
            }
            if self.state.time >= max_h {
                return self.outcome(StopReason::MaxMinutes);
            }
            self.advance();
            self.next_sample_h = next_sample;
            if observer.after_step(self) == Control::Stop {
                return self.outcome(StopReason::Interrupted);
            }
        }
    }

    /// The first physical bound the state crosses now, if any (decision 0013): a non-finite
    /// number, a sphere centre below the glass surface, a bond strained beyond
    /// `run.failure_strain`, a sphere faster than `run.failure_speed` in the last step.
    pub fn physical_failure(&self) -> Option<Failure> {
        let s = &self.state;
        let fail = |kind: &str, value: f64, bound: f64, sphere: usize| Failure {
            kind: kind.into(),
            value,
            bound,
            time_min: self.minutes(),
            cells: s.cells(),
            sphere,
            detail: None,
            cell: s
                .owner
                .get(sphere)
                .and_then(|&c| s.id.get(c as usize))
                .copied()
                .unwrap_or(0),
        };
        if let Some(why) = self.integrator().solver_failure() {
            let mut f = fail("solver", f64::NAN, 0.0, 0);
            f.detail = Some(why);
            return Some(f);
        }
        let finite = |i: usize| {
            [s.x[i], s.y[i], s.z[i], s.vx[i], s.vy[i], s.vz[i]]
                .iter()
                .all(|v| v.is_finite())
        };
        if let Some(i) = (0..s.spheres()).find(|&i| !finite(i)) {
            return Some(fail("non_finite", f64::NAN, 0.0, i));
        }
        let a = self.config.sphere_radius();
        let (low, i_low) = (0..s.spheres())
            .map(|i| (self.glass.gap(s.x[i], s.y[i], s.z[i]) + a, i))
            .fold((f64::INFINITY, 0), |b, x| if x.0 < b.0 { x } else { b });
        if low < 0.0 {
            return Some(fail("centre_below_glass", low, 0.0, i_low));
        }
        let d = self.config.cell.diameter;
        let bound = self.config.run.failure_strain;
        for c in 0..s.cells() {
            let r = s.range(c);
            let s0 = (s.rest_length[c] - d) / (r.len() - 1) as f64;
            for i in r.start..r.end - 1 {
                let e = ((s.position(i + 1) - s.position(i)).length() - s0) / s0;
                if e.abs() > bound {
                    return Some(fail("strain", e, bound, i));
                }
            }
        }
        let vmax = self.config.run.failure_speed;
        if self.speed_out_of_bounds() {
            let (v, i) = (0..s.spheres())
                .map(|i| (s.velocity(i).length(), i))
                .fold((0.0, 0), |b, x| if x.0 > b.0 { x } else { b });
            return Some(fail("speed", v, vmax, i));
        }
        // The sphere farthest from the centre of mass, where a grid or raster was refused.
        let farthest = || {
            let n = s.spheres().max(1) as f64;
            let (cx, cy) = (s.x.iter().sum::<f64>() / n, s.y.iter().sum::<f64>() / n);
            (0..s.spheres())
                .map(|i| ((s.x[i] - cx).hypot(s.y[i] - cy), i))
                .fold((f64::NEG_INFINITY, 0), |b, x| if x.0 > b.0 { x } else { b })
                .1
        };
        if let Some(r) = self.neighbours.refused() {
            return Some(fail("neighbour_grid", r.bins, r.limit as f64, farthest()));
        }
        if let Some(r) = self.geometry.refused() {
            return Some(fail(
                "footprint_raster",
                r.pixels,
                r.limit as f64,
                farthest(),
            ));
        }
        None
    }

    /// The last step's speed is not finite, or (inertial scheme) beyond `run.failure_speed`.
    /// The overdamped scheme's quasi-static jumps are fast by construction (a displacement
    /// taken at once); they are bounded by their displacement instead (decision 0018).
    fn speed_out_of_bounds(&self) -> bool {
        let v = self.last_step_speed;
        v.is_nan()
            || (self.config.dynamics.scheme == crate::config::Scheme::Inertial
                && v > self.config.run.failure_speed)
    }

    fn outcome(&self, stop: StopReason) -> Outcome {
        Outcome {
            stop,
            failure: None,
            last_good: None,
            invasion: self.invasion.clone(),
            steps: self.step_count,
            sphere_steps: self.sphere_steps,
        }
    }
}
