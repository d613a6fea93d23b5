//! How a step advances the colony: the boundary between the model and a time-stepping scheme
//! (in the spirit of OpenMM's System / Integrator / Context). The simulation owns the state,
//! the neighbour list and the geometry; an [`Integrator`] owns its passes' buffers and sees
//! the model through the laws' constants ([`Model`]), the state and a read-only view of the
//! colony ([`Colony`]). Two schemes implement it, each in its own folder, chosen by
//! `dynamics.scheme`: [`inertial`] (symplectic Euler, the kick taken in the force pass, the
//! friction solved to convergence, then the drift) and [`overdamped`] (the m → 0 limit:
//! backward Euler, a convex potential minimised by Newton's method, an adaptive step).

pub mod forces;
pub mod inertial;
pub mod overdamped;

use crate::config::Config;
use crate::geometry::Geometry;
use crate::laws::cell::CellLoad;
use crate::laws::glass::Glass;
use crate::neighbour::NeighbourList;
use crate::parallel::Execution;
use crate::profile::Clock;
use crate::state::State;
use std::collections::BTreeMap;

/// The friction solve's report.
pub use inertial::friction_solve::Report;

/// The model an integrator sees for one step: the run's laws and their constants now.
pub struct Model<'a> {
    pub config: &'a Config,
    pub glass: &'a Glass,
    /// E* of two cells' spheres (kPa).
    pub cell_e_star: f64,
    /// E_a the agarose loads use now (ramped from 0 over `start.load_ramp_min`).
    pub loading_modulus: f64,
    /// k of the surface friction law.
    pub friction_coefficient: f64,
    pub dt: f64,
    pub mass: f64,
    /// The externally applied load per sphere (nN), if any.
    pub external: Option<&'a [[f64; 3]]>,
    pub execution: &'a Execution,
}

/// What an integrator reads of the colony besides the state.
pub struct Colony<'a> {
    pub neighbours: &'a NeighbourList,
    pub geometry: &'a Geometry,
}

/// What a step's motion measured: the largest speed² and the largest displacement² since the
/// neighbour list was built (infinite for a sphere added since).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motion {
    pub speed2: f64,
    pub displacement2: f64,
    /// The step taken (h): the model's dt, or the scheme's own where it adapts it.
    pub dt: f64,
}

/// A time-stepping scheme. The simulation calls, each step, [`Integrator::evaluate`] (forces at
/// the current positions; the neighbour list is fresh) and then [`Integrator::advance`]; and
/// around them the hooks that keep the integrator's per-sphere and per-pair buffers in step
/// with the colony.
pub trait Integrator: Send + Sync {
    /// Forces at the current positions into the state's `f`, the per-cell loads, and what the
    /// scheme takes from them. Returns the largest gap to the glass.
    fn evaluate(&mut self, m: &Model, c: &Colony, s: &mut State, clock: &mut Clock) -> f64;
    /// Velocities and positions advanced by dt from the last [`Integrator::evaluate`].
    fn advance(&mut self, m: &Model, c: &Colony, s: &mut State, clock: &mut Clock) -> Motion;
    /// The colony now has `spheres` spheres in `cells` cells.
    fn resize(&mut self, spheres: usize, cells: usize);
    /// The state was replaced: forget what was carried from step to step.
    fn reset(&mut self);
    /// The neighbour list is about to be rebuilt, and has been.
    fn before_rebuild(&mut self, nl: &NeighbourList);
    fn after_rebuild(&mut self, nl: &NeighbourList);
    /// Growth events renumbered the spheres: new sphere → old sphere.
    fn remap_spheres(&mut self, map: &[u32]);
    /// The buffers of the last force evaluation ([`forces::ForceBuffers`]).
    fn forces(&self) -> &forces::ForceBuffers;
    /// Per pair of the half list at the last evaluation: [unit normal from j to i, Hertz force].
    fn pair_contacts(&self) -> &[[f64; 4]] {
        &self.forces().pair_nf
    }
    /// Per-cell loads of the last evaluation.
    fn cell_loads(&self) -> &[CellLoad] {
        &self.forces().cell_loads
    }
    /// Surface-friction cap per sphere of the last evaluation (nN).
    fn friction_cap(&self) -> &[f64] {
        &self.forces().friction_cap
    }
    /// The friction solves since the last [`Integrator::reset_friction_stats`].
    fn friction_stats(&self) -> &FrictionStats;
    fn reset_friction_stats(&mut self);
    /// The last friction solve's report.
    fn last_friction(&self) -> Report;
    /// Why the last step could not be taken as the scheme requires, if it could not (a solve
    /// that did not converge at the smallest step): the run stops as a numerical failure.
    fn solver_failure(&self) -> Option<String> {
        None
    }
    /// What the scheme carries from one step to the next besides the state, the neighbour list
    /// and the geometry (warm starts, maps pending for the next rebuild, the statistics since
    /// the last sample), as plain data for a checkpoint. Buffers that every evaluation fills
    /// whole are not carried.
    fn carried(&self) -> Carried;
    /// Takes back what [`Integrator::carried`] gave, after [`Integrator::resize`] to the
    /// restored colony, whose neighbour list is `nl`; so that the next step is bit for bit the
    /// one the scheme would have taken. An error names what does not fit (another scheme, a
    /// missing array, a wrong length).
    fn restore_carried(&mut self, carried: &Carried, nl: &NeighbourList) -> Result<(), String>;
    /// For tests and benchmarks that reach into one scheme.
    fn as_any(&self) -> &dyn std::any::Any;
    fn as_any_mut(&mut self) -> &mut dyn std::any::Any;
}

/// What a scheme carries from step to step ([`Integrator::carried`]): its name, named arrays
/// and the friction statistics every scheme reports. Plain data (a checkpoint stores it).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Carried {
    /// The scheme that wrote it (a checkpoint of one scheme does not restore another).
    pub scheme: String,
    /// Named arrays of reals (vectors flattened as x, y, z per item).
    pub reals: BTreeMap<String, Vec<f64>>,
    /// Named arrays of indices.
    pub indices: BTreeMap<String, Vec<u32>>,
    /// The friction solves since the last sample, and the last one.
    pub friction_stats: FrictionStats,
    pub last_friction: Report,
}

impl Carried {
    /// Whether this was written by `scheme` and holds arrays of the given names only: an error
    /// names the other scheme or the unknown array.
    pub fn check(&self, scheme: &str, reals: &[&str], indices: &[&str]) -> Result<(), String> {
        if self.scheme != scheme {
            return Err(format!(
                "the integrator state is of the scheme `{}`, this run steps with `{scheme}`",
                self.scheme
            ));
        }
        fn unknown<V>(arrays: &BTreeMap<String, V>, known: &[&str]) -> Result<(), String> {
            match arrays.keys().find(|k| !known.contains(&k.as_str())) {
                Some(k) => Err(format!("unknown integrator array `{k}`")),
                None => Ok(()),
            }
        }
        unknown(&self.reals, reals)?;
        unknown(&self.indices, indices)
    }
}

/// The friction solves of a stretch of steps, summed.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FrictionStats {
    pub steps: u64,
    pub sweeps: u64,
    pub most_sweeps: u32,
    /// The largest final residual (µm/h).
    pub largest_residual: f64,
    /// Steps that stopped at `dynamics.friction_max_sweeps` above the tolerance.
    pub unconverged: u64,
    /// Touching contacts and those that stuck, summed over the steps.
    pub contacts: u64,
    pub stuck: u64,
    /// Inner (conjugate-gradient) iterations summed, steps retried with a shorter dt, and
    /// the simulated time of the steps (h): the overdamped scheme's; 0 for the inertial one.
    pub inner_iterations: u64,
    pub rejected_steps: u64,
    pub simulated_h: f64,
    /// Overdamped steps accepted as quasi-static jumps (a displacement that a shorter step
    /// did not shrink: the forces exceeded the friction caps).
    pub jumps: u64,
    /// Newton iterations of the solves whose result was not kept (steps retried with a
    /// shorter dt, jump substeps retried with a larger drag): the overdamped scheme's; 0 for
    /// the inertial one, which keeps every solve. `sweeps` counts the kept ones.
    pub discarded_sweeps: u64,
    /// Evaluations of Φ with its gradient and Newton matrix, every solve's (one per Newton
    /// iteration, and the line search's backtracking and extension trials and the jump
    /// drags' force imbalance at rest): the overdamped scheme's; 0 for the inertial one.
    pub evaluations: u64,
    /// The simulated time of the steps taken as quasi-static jumps' substeps (h) and the
    /// largest drag a substep added (nN·h/µm): the overdamped scheme's; 0 for the inertial one.
    /// A substep's drag holds every sphere, so time spent in substeps under a drag near the
    /// friction laws' own is motion slowed by a numerical device, not by the model.
    pub substep_h: f64,
    pub largest_jump_drag: f64,
}

impl FrictionStats {
    pub fn add(&mut self, r: &Report) {
        self.steps += 1;
        self.sweeps += r.sweeps as u64;
        self.most_sweeps = self.most_sweeps.max(r.sweeps);
        self.largest_residual = self.largest_residual.max(r.residual);
        self.unconverged += (!r.converged) as u64;
        self.contacts += r.contacts as u64;
        self.stuck += r.stuck as u64;
    }

    /// Mean sweeps per step (0 without steps).
    pub fn mean_sweeps(&self) -> f64 {
        if self.steps == 0 {
            0.0
        } else {
            self.sweeps as f64 / self.steps as f64
        }
    }
}
