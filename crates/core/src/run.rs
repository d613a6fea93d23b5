//! A run: the loop of steps, the invasion check, the physical-failure checks (decision 0013)
//! and the observers that receive samples and the invasion.

use crate::measure::{self, Invasion, Sample};
use crate::simulation::Simulation;

/// Receives what a run produces. Default methods do nothing.
pub trait Observer {
    /// Called every `run.sample_interval_min` of simulated time (and at the start).
    fn on_sample(&mut self, _sim: &Simulation, _sample: &Sample) {}
    /// Called once, at the first invasion.
    fn on_invasion(&mut self, _sim: &Simulation, _invasion: &Invasion) {}
    /// Asked before every step; `true` ends the run with [`StopReason::Interrupted`] on the
    /// state reached (a caller's Ctrl-C, or a stepping caller's target). Observation only: it
    /// never changes the trajectory, only where it ends.
    fn stop_requested(&mut self, _sim: &Simulation) -> bool {
        false
    }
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
    /// The observer asked to stop ([`Observer::stop_requested`]).
    Interrupted,
}

/// A state that left physical bounds: what, where and when (decision 0013).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Failure {
    /// `non_finite`, `centre_below_glass`, `strain` or `speed`.
    pub kind: String,
    /// The offending value and the bound it crossed.
    pub value: f64,
    pub bound: f64,
    pub time_min: f64,
    pub cells: usize,
    /// The sphere (index now) where it happened.
    pub sphere: usize,
}

impl Failure {
    /// A sentence for the user: what happened and what to do.
    pub fn message(&self) -> String {
        let what = match self.kind.as_str() {
            "non_finite" => "a position or velocity became non-finite".to_string(),
            "centre_below_glass" => format!(
                "sphere {} sank {:.3} µm below the glass surface (its centre must stay above it)",
                self.sphere, -self.value
            ),
            "strain" => format!(
                "a bond of sphere {} reached an axial strain of {:.3} (bound ±{}: run.failure_strain)",
                self.sphere, self.value, self.bound
            ),
            "speed" => format!(
                "sphere {} moved at {:.3e} µm/h (bound {:.3e}: run.failure_speed)",
                self.sphere, self.value, self.bound
            ),
            other => format!("{other} = {} (bound {})", self.value, self.bound),
        };
        let advice = if self.kind == "strain" {
            "Reduce dynamics.dt (or raise cell.sphere_mass) and run again; if the strain still grows, the cells are being crushed beyond what the bond law describes and the model is outside its range (decision 0016: the paper's loads crush small colonies, the more so under friction ∝ k·N at low speed)"
        } else {
            "Reduce dynamics.dt (or raise cell.sphere_mass, or soften the stiffest contact) and run again"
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
    pub steps: u64,
    pub sphere_steps: u64,
}

impl Simulation {
    /// Runs until invasion (or past it, see `run.stop_at_invasion`) or a limit.
    pub fn run(&mut self, observer: &mut dyn Observer) -> Outcome {
        let sample_h = self.config.run.sample_interval_min / 60.0;
        let mut next_sample = self.state.time;
        let max_h = self.config.run.max_minutes / 60.0;
        let gap_limit = self.config.run.invasion_gap;
        let check_every = self.config.colony.geometry_interval as u64;
        loop {
            // Forces at the current state give its largest gap: invasion is detected on the
            // state the previous step produced, before it is advanced, and only on a state
            // within physical bounds.
            let g = self.compute_forces();
            // (NaN counts as too fast.)
            let speed_bad = self.last_step_speed.is_nan()
                || self.last_step_speed > self.config.run.failure_speed;
            let due = g > gap_limit && self.invasion.is_none();
            if !g.is_finite() || speed_bad || due || self.step_count.is_multiple_of(check_every) {
                if let Some(f) = self.physical_failure() {
                    let sample = measure::sample(self);
                    observer.on_sample(self, &sample);
                    let mut out = self.outcome(StopReason::NumericalFailure);
                    out.failure = Some(f);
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
            if observer.stop_requested(self) {
                return self.outcome(StopReason::Interrupted);
            }
            self.advance();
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
        };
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
        if self.last_step_speed.is_nan() || self.last_step_speed > vmax {
            let (v, i) = (0..s.spheres())
                .map(|i| (s.velocity(i).length(), i))
                .fold((0.0, 0), |b, x| if x.0 > b.0 { x } else { b });
            return Some(fail("speed", v, vmax, i));
        }
        None
    }

    fn outcome(&self, stop: StopReason) -> Outcome {
        Outcome {
            stop,
            failure: None,
            invasion: self.invasion.clone(),
            steps: self.step_count,
            sphere_steps: self.sphere_steps,
        }
    }
}
