//! One colony: the configuration, the state, the integrator, the neighbour list, the colony
//! geometry, the random stream and the growth events. A step is
//! 1. the neighbour list rebuilt when stale or after events,
//! 2. the integrator's evaluation of the forces at the current positions,
//! 3. the integrator's advance of velocities and positions by dt,
//! 4. growth and division events (the integrator's buffers follow the spheres),
//! 5. the geometry refreshed every `colony.geometry_interval` steps and at least every
//!    `colony.geometry_max_age` of simulated time (decision 0025).
//!
//! The run loop, its invasion and failure checks and the observers are in [`crate::run`].

use crate::builders;
use crate::config::{Config, Scheme};
use crate::geometry::{Geometry, GeometryParams};
use crate::growth::{self, EventScratch, Events, GrowthParams};
use crate::integrator::inertial::Inertial;
use crate::integrator::overdamped::Overdamped;
use crate::integrator::{Colony, Integrator, Model};
use crate::laws::cell::CellLoad;
use crate::laws::glass::Glass;
use crate::laws::{hertz, ForceContext};
use crate::neighbour::NeighbourList;
use crate::parallel::Execution;
use crate::profile::Clock;
use crate::snapshot::{RngState, Snapshot};
use crate::state::State;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

pub use crate::integrator::FrictionStats;
pub use crate::profile::{PhaseTimes, PHASES, PHASE_NEIGHBOURS};

pub struct Simulation {
    pub config: Config,
    pub state: State,
    pub neighbours: NeighbourList,
    pub geometry: Geometry,
    geometry_params: GeometryParams,
    pub glass: Glass,
    growth: GrowthParams,
    events: EventScratch,
    rng: ChaCha8Rng,
    integrator: Box<dyn Integrator>,
    execution: Execution,
    /// New sphere → old sphere of the last growth events (scratch).
    sphere_map: Vec<u32>,
    /// Externally applied load per sphere (nN), through [`Simulation::external_mut`]: none in a
    /// colony run, where the force pass then reads nothing for it.
    external: Vec<[f64; 3]>,
    external_used: bool,
    remap_peripheral: Vec<bool>,
    remap_disk: Vec<u8>,
    // Constants of the run.
    dt: f64,
    mass: f64,
    e_a: f64,
    k: f64,
    cell_e_star: f64,
    pub step_count: u64,
    pub sphere_steps: u64,
    topology_changed: bool,
    /// Some sphere moved more than skin/2 since the neighbour list was built.
    neighbours_stale: bool,
    /// Largest sphere speed since the last sample (µm/h), and of the last step.
    pub max_speed_since_sample: f64,
    pub(crate) last_step_speed: f64,
    pub invasion: Option<crate::record::Invasion>,
    pub founder_positions: Vec<(f64, f64)>,
    /// Wall-clock nanoseconds per phase of [`PHASES`], when enabled.
    profile: Option<Box<PhaseTimes>>,
    /// The run loop's next sample time (h), kept for [`Simulation::snapshot`]; and the one a
    /// restored simulation's run starts from.
    pub(crate) next_sample_h: f64,
    pub(crate) resume_next_sample: Option<f64>,
}

impl Simulation {
    /// Builds the start of M10 from a validated configuration, with today's integrator.
    pub fn new(config: Config) -> Result<Self, crate::config::ConfigError> {
        let integrator: Box<dyn Integrator> = match config.dynamics.scheme {
            Scheme::Inertial => Box::<Inertial>::default(),
            Scheme::Overdamped => Box::<Overdamped>::default(),
        };
        Self::with_integrator(config, integrator)
    }

    /// Builds the start of M10, stepped by `integrator`.
    pub fn with_integrator(
        config: Config,
        integrator: Box<dyn Integrator>,
    ) -> Result<Self, crate::config::ConfigError> {
        config.validate()?;
        let c = &config;
        let growth = GrowthParams::from_config(c);
        let mut rng = ChaCha8Rng::seed_from_u64(c.seed);
        let (state, at) = builders::founders(c, &growth, &mut rng);
        let geometry_params = GeometryParams {
            pixel: c.colony.pixel_size,
            sphere_radius: c.sphere_radius(),
            radius_definition: Some(c.colony.radius),
            min_radius: c.colony.min_radius,
            founder_centres: (at.len() == 2).then(|| [at[0], at[1]]),
        };
        let mut sim = Self {
            glass: Glass::from_config(c),
            neighbours: NeighbourList::new(c.cell.diameter, c.dynamics.neighbour_skin),
            geometry: Geometry::default(),
            geometry_params,
            growth,
            events: EventScratch::default(),
            rng,
            integrator,
            execution: Execution::default(),
            sphere_map: Vec::new(),
            external: Vec::new(),
            external_used: false,
            remap_peripheral: Vec::new(),
            remap_disk: Vec::new(),
            dt: c.dynamics.dt,
            mass: c.cell.sphere_mass,
            e_a: c.agarose_modulus(),
            k: c.friction_coefficient(),
            cell_e_star: hertz::contact_modulus(c.cell.youngs_modulus_kpa, c.cell.poisson_ratio),
            step_count: 0,
            sphere_steps: 0,
            topology_changed: true,
            neighbours_stale: true,
            max_speed_since_sample: 0.0,
            last_step_speed: 0.0,
            invasion: None,
            founder_positions: at,
            profile: None,
            next_sample_h: 0.0,
            resume_next_sample: None,
            config,
            state,
        };
        sim.refresh_geometry();
        sim.resize_buffers();
        Ok(sim)
    }

    /// How the loops run (vector paths, granularity); results never depend on it.
    pub fn set_execution(&mut self, execution: Execution) {
        self.execution = execution;
    }

    pub fn execution(&self) -> &Execution {
        &self.execution
    }

    /// The integrator that steps the colony.
    pub fn integrator(&self) -> &dyn Integrator {
        &*self.integrator
    }

    /// Starts timing each phase of the step ([`PHASES`]; off by default: reading the clock
    /// costs about as much as a small colony's whole step).
    pub fn enable_profile(&mut self) {
        self.profile = Some(Box::new([0; PHASES.len()]));
    }

    /// Wall-clock nanoseconds spent in each phase of [`PHASES`] since `enable_profile`.
    pub fn profile(&self) -> Option<&PhaseTimes> {
        self.profile.as_deref()
    }

    /// Simulated time in minutes.
    pub fn minutes(&self) -> f64 {
        self.state.time * 60.0
    }

    /// The time step: the fixed one, or for the overdamped scheme the one its next step
    /// tries.
    pub fn dt(&self) -> f64 {
        match self.integrator.as_any().downcast_ref::<Overdamped>() {
            Some(o) if o.next_dt() > 0.0 => o.next_dt(),
            _ => self.dt,
        }
    }

    /// E_a the agarose loads use now: E_a, ramped from 0 over `start.load_ramp_min` (all agarose
    /// loads — vertical, radial edge and friction cap — are proportional to it).
    fn loading_modulus(&self) -> f64 {
        let ramp_h = self.config.start.load_ramp_min / 60.0;
        if ramp_h > 0.0 {
            self.e_a * (self.state.time / ramp_h).min(1.0)
        } else {
            self.e_a
        }
    }

    /// E_a of this run (kPa).
    pub fn agarose_modulus(&self) -> f64 {
        self.e_a
    }

    /// k of this run.
    pub fn friction_coefficient(&self) -> f64 {
        self.k
    }

    fn resize_buffers(&mut self) {
        let n = self.state.spheres();
        self.integrator.resize(n, self.state.cells());
        if self.external_used {
            self.external.resize(n, [0.0; 3]);
        }
    }

    fn refresh_geometry(&mut self) {
        let (s, p, ex) = (&self.state, &self.geometry_params, &self.execution);
        self.geometry.refresh_with(s, p, ex);
    }

    /// The view the reference force laws see (valid after `compute_forces`).
    pub fn context(&self) -> ForceContext<'_> {
        ForceContext {
            state: &self.state,
            neighbours: &self.neighbours,
            geometry: &self.geometry,
            cells: self.integrator.cell_loads(),
            radius: self.config.sphere_radius(),
            depth: self.config.cell.diameter,
            agarose_modulus: self.loading_modulus(),
            cell_e_star: self.cell_e_star,
        }
    }

    /// Splits the simulation into the model the integrator sees, the colony view, the state
    /// and the integrator.
    fn parts(&mut self) -> (Model<'_>, Colony<'_>, &mut State, &mut dyn Integrator) {
        let loading_modulus = self.loading_modulus();
        let model = Model {
            config: &self.config,
            glass: &self.glass,
            cell_e_star: self.cell_e_star,
            loading_modulus,
            friction_coefficient: self.k,
            dt: self.dt,
            mass: self.mass,
            external: self.external_used.then_some(&self.external[..]),
            execution: &self.execution,
        };
        let colony = Colony {
            neighbours: &self.neighbours,
            geometry: &self.geometry,
        };
        (model, colony, &mut self.state, &mut *self.integrator)
    }

    /// Evaluates every conservative force at the current positions into state.f{x,y,z} (and
    /// what the integrator takes from them), rebuilding the neighbour list first when stale.
    /// Returns the largest gap to the glass.
    pub fn compute_forces(&mut self) -> f64 {
        let mut clock = Clock::start(self.profile.is_some());
        if self.topology_changed || self.neighbours_stale {
            self.integrator.before_rebuild(&self.neighbours);
            self.neighbours.build(&self.state, &self.execution);
            self.integrator.after_rebuild(&self.neighbours);
            self.topology_changed = false;
            self.neighbours_stale = false;
        }
        clock.lap(PHASE_NEIGHBOURS);
        let (model, colony, state, integrator) = self.parts();
        let gap = integrator.evaluate(&model, &colony, state, &mut clock);
        clock.finish(&mut self.profile);
        gap
    }

    /// The inertial integrator's friction solve alone, from the last `compute_forces` (for
    /// benchmarks and tests).
    ///
    /// # Panics
    /// If the simulation runs another integrator.
    pub fn solve_friction(&mut self) {
        let (model, colony, state, integrator) = self.parts();
        let inertial: &mut Inertial = integrator
            .as_any_mut()
            .downcast_mut()
            .expect("the inertial integrator");
        inertial.solve_friction(&model, &colony, state);
    }

    /// Advances one time step from forces already evaluated at the current positions.
    pub fn advance(&mut self) -> Events {
        let mut clock = Clock::start(self.profile.is_some());
        let (model, colony, state, integrator) = self.parts();
        let motion = integrator.advance(&model, &colony, state, &mut clock);
        let dt = motion.dt;
        let before = self.state.time;
        self.state.time += dt;
        self.step_count += 1;
        self.sphere_steps += self.state.spheres() as u64;
        self.last_step_speed = motion.speed2.sqrt();
        self.max_speed_since_sample = self.max_speed_since_sample.max(self.last_step_speed);
        let skin = self.config.dynamics.neighbour_skin;
        self.neighbours_stale |= motion.displacement2 > 0.25 * skin * skin;
        growth::grow(&mut self.state, dt);
        let ev = growth::apply_events(
            &mut self.state,
            &mut self.events,
            &self.growth,
            &mut self.rng,
        );
        if ev.any() {
            self.follow_events();
        }
        clock.lap(5);
        // Every `geometry_interval` steps, and whenever the step crossed a multiple of
        // `geometry_max_age` in time: the edge loads and the periphery must not grow stale
        // with a long step (a stateless rule, so that a resumed run refreshes where the
        // uninterrupted one does; on the inertial default's step both fall on the same steps).
        let age = self.config.colony.geometry_max_age;
        if self
            .step_count
            .is_multiple_of(self.config.colony.geometry_interval as u64)
            || (self.state.time / age).floor() > (before / age).floor()
        {
            self.refresh_geometry();
        }
        clock.lap(6);
        clock.finish(&mut self.profile);
        ev
    }

    /// After growth events: the integrator's buffers and the per-cell geometry follow the
    /// spheres and cells (daughters inherit the mother's flags), the neighbour list is stale.
    fn follow_events(&mut self) {
        let (next, origin) = (&self.events.next, &self.events.origin);
        growth::sphere_origins(&self.state, next, origin, &mut self.sphere_map);
        self.integrator.remap_spheres(&self.sphere_map);
        let g = &mut self.geometry;
        // Rebuilt into kept scratch vectors, then swapped: no allocation once warm.
        self.remap_peripheral.clear();
        self.remap_peripheral
            .extend(origin.iter().map(|&o| g.peripheral[o as usize]));
        self.remap_disk.clear();
        self.remap_disk
            .extend(origin.iter().map(|&o| g.cell_disk[o as usize]));
        std::mem::swap(&mut g.peripheral, &mut self.remap_peripheral);
        std::mem::swap(&mut g.cell_disk, &mut self.remap_disk);
        self.resize_buffers();
        self.topology_changed = true;
    }

    /// One time step: forces at the current positions, then `advance`.
    pub fn step(&mut self) -> Events {
        self.compute_forces();
        self.advance()
    }

    /// Geometry parameters used for the dynamics (for measurements on a fresh raster).
    pub fn geometry_params(&self) -> &GeometryParams {
        &self.geometry_params
    }

    /// The externally applied load per sphere (nN), zero until set; from the first call on the
    /// force pass adds it.
    pub fn external_mut(&mut self) -> &mut [[f64; 3]] {
        self.external_used = true;
        self.external.resize(self.state.spheres(), [0.0; 3]);
        &mut self.external
    }

    /// Per-cell loads of the last force evaluation.
    pub fn cell_loads(&self) -> &[CellLoad] {
        self.integrator.cell_loads()
    }

    /// Surface-friction cap per sphere of the last force evaluation (nN).
    pub fn friction_cap(&self) -> &[f64] {
        self.integrator.friction_cap()
    }

    /// The friction solves since the last sample.
    pub fn friction_stats(&self) -> &FrictionStats {
        self.integrator.friction_stats()
    }

    pub(crate) fn reset_friction_stats(&mut self) {
        self.integrator.reset_friction_stats();
    }

    /// Contacts of sphere `i` at the last force evaluation: (other sphere, [n_x, n_y, n_z, F_n]),
    /// the normal pointing towards sphere i; first those of its own half row, then the others.
    pub fn contacts_of(&self, i: usize) -> impl Iterator<Item = (u32, [f64; 4])> + '_ {
        let nl = &self.neighbours;
        let nf = self.integrator.pair_contacts();
        let hs = nl.half_start();
        let own = (hs[i] as usize..hs[i + 1] as usize)
            .filter(|&p| nf[p][3] > 0.0)
            .map(move |p| (nl.half_j()[p], nf[p]));
        let others = nl
            .lower_of(i)
            .iter()
            .map(|&p| p as usize)
            .filter(|&p| nf[p][3] > 0.0)
            .map(move |p| {
                let [nx, ny, nz, f] = nf[p];
                (nl.pair(p).0, [-nx, -ny, -nz, f])
            });
        own.chain(others)
    }

    /// The complete state between two steps, as plain data ([`Snapshot`]); taking it changes
    /// nothing.
    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            config: self.config.clone(),
            state: self.state.clone(),
            neighbours: self.neighbours.clone(),
            geometry: self.geometry.clone(),
            rng: RngState::of(&self.rng),
            integrator: self.integrator.carried(),
            external: self.external_used.then(|| self.external.clone()),
            step_count: self.step_count,
            sphere_steps: self.sphere_steps,
            topology_changed: self.topology_changed,
            neighbours_stale: self.neighbours_stale,
            max_speed_since_sample: self.max_speed_since_sample,
            last_step_speed: self.last_step_speed,
            invasion: self.invasion.clone(),
            founder_positions: self.founder_positions.clone(),
            next_sample_h: self.next_sample_h,
        }
    }

    /// The simulation a [`Snapshot`] was taken of, built with the integrator its configuration
    /// names; [`Simulation::run`] continues it exactly as the original run would have gone on.
    /// A snapshot that no run could have produced is an error that says what is wrong.
    pub fn restore(snapshot: Snapshot) -> Result<Self, String> {
        snapshot.check()?;
        let Snapshot {
            config,
            state,
            neighbours,
            geometry,
            rng,
            integrator,
            external,
            step_count,
            sphere_steps,
            topology_changed,
            neighbours_stale,
            max_speed_since_sample,
            last_step_speed,
            invasion,
            founder_positions,
            next_sample_h,
        } = snapshot;
        let mut sim = Simulation::new(config).map_err(|e| e.to_string())?;
        if founder_positions.len() != sim.founder_positions.len() {
            return Err("the founders are not those of the configuration".into());
        }
        sim.state = state;
        sim.neighbours = neighbours;
        sim.geometry = geometry;
        sim.rng = rng.rng();
        sim.external_used = external.is_some();
        sim.external = external.unwrap_or_default();
        sim.step_count = step_count;
        sim.sphere_steps = sphere_steps;
        sim.topology_changed = topology_changed;
        sim.neighbours_stale = neighbours_stale;
        sim.max_speed_since_sample = max_speed_since_sample;
        sim.last_step_speed = last_step_speed;
        sim.invasion = invasion;
        sim.founder_positions = founder_positions;
        sim.next_sample_h = next_sample_h;
        sim.resume_next_sample = Some(next_sample_h);
        sim.restore_buffers(&integrator)?;
        Ok(sim)
    }

    /// The integrator's buffers sized for the restored colony and its carried state taken back.
    fn restore_buffers(&mut self, carried: &crate::integrator::Carried) -> Result<(), String> {
        self.resize_buffers();
        self.integrator.restore_carried(carried, &self.neighbours)
    }

    /// Replaces the state (tests and benchmarks build special configurations).
    pub fn set_state(&mut self, state: State) {
        self.state = state;
        self.integrator.reset();
        self.refresh_geometry();
        self.resize_buffers();
        self.topology_changed = true;
        self.neighbours_stale = true;
    }
}
