//! One colony: the configuration, the state, the integrator, the neighbour list, the colony
//! geometry, the random stream and the growth events. A step is
//! 1. the neighbour list rebuilt when stale or after events,
//! 2. the integrator's evaluation of the forces at the current positions,
//! 3. the integrator's advance of velocities and positions by dt,
//! 4. growth and division events (the integrator's buffers follow the spheres),
//! 5. the geometry refreshed every `colony.geometry_interval` steps.
//!
//! The run loop, its invasion and failure checks and the observers are in [`crate::run`].

use crate::config::{Config, Founders};
use crate::geometry::{Geometry, GeometryParams};
use crate::growth::{self, EventScratch, Events, GrowthParams};
use crate::integrator::inertial::Inertial;
use crate::integrator::{Colony, Integrator, Model};
use crate::laws::cell::CellLoad;
use crate::laws::glass::Glass;
use crate::laws::{hertz, ForceContext};
use crate::neighbour::NeighbourList;
use crate::parallel::{self, Execution};
use crate::profile::Clock;
use crate::state::State;
use glam::DVec3;
use rand::{Rng, SeedableRng};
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
}

/// The founder cells of M10, along random directions, and where they sit.
fn founders(c: &Config, growth: &GrowthParams, rng: &mut ChaCha8Rng) -> (State, Vec<(f64, f64)>) {
    let a = c.sphere_radius();
    let at: Vec<(f64, f64)> = match c.start.founders {
        Founders::One => vec![(0.0, 0.0)],
        Founders::Two => vec![
            (-0.5 * c.start.separation, 0.0),
            (0.5 * c.start.separation, 0.0),
        ],
    };
    let mut state = State::default();
    let nb = c.cell.spheres_at_birth;
    let s0 = (c.cell.birth_length - c.cell.diameter) / (nb - 1) as f64;
    for (k, &(fx, fy)) in at.iter().enumerate() {
        let theta: f64 = rng.gen_range(0.0..std::f64::consts::TAU);
        let dir = DVec3::new(theta.cos(), theta.sin(), 0.0);
        let centre = DVec3::new(fx, fy, a);
        let pts: Vec<DVec3> = (0..nb)
            .map(|j| centre + dir * ((j as f64 - 0.5 * (nb - 1) as f64) * s0))
            .collect();
        let rate = growth.draw_rate(rng);
        let (id, founder) = (k as u64, k as u8);
        let v = vec![DVec3::ZERO; nb];
        state.push_cell(
            &pts,
            &v,
            c.cell.birth_length,
            rate,
            id,
            u64::MAX,
            founder,
            0.0,
        );
    }
    state.next_id = at.len() as u64;
    (state, at)
}

impl Simulation {
    /// Builds the start of M10 from a validated configuration, with today's integrator.
    pub fn new(config: Config) -> Result<Self, crate::config::ConfigError> {
        Self::with_integrator(config, Box::<Inertial>::default())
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
        let (state, at) = founders(c, &growth, &mut rng);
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

    pub fn dt(&self) -> f64 {
        self.dt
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
        let dt = self.dt;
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
        if self
            .step_count
            .is_multiple_of(self.config.colony.geometry_interval as u64)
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

    /// The sphere with the largest gap to the glass: (index, gap).
    pub fn highest_sphere(&self) -> (usize, f64) {
        let s = &self.state;
        let mut best = (0, f64::NEG_INFINITY);
        for i in 0..s.spheres() {
            let g = self.glass.gap(s.x[i], s.y[i], s.z[i]);
            if g > best.1 {
                best = (i, g);
            }
        }
        best
    }

    /// Largest gap to the glass of any sphere (parallel, exact).
    pub fn max_gap(&self) -> f64 {
        let s = &self.state;
        parallel::max(&self.execution, s.spheres(), |i| {
            self.glass.gap(s.x[i], s.y[i], s.z[i])
        })
    }

    /// Lowest sphere centre above the glass surface, z − h(x, y) (µm).
    pub fn min_centre_height(&self) -> f64 {
        let s = &self.state;
        let a = self.config.sphere_radius();
        -parallel::max(&self.execution, s.spheres(), |i| {
            -(self.glass.gap(s.x[i], s.y[i], s.z[i]) + a)
        })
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builders;
    use crate::laws::agarose::{self, Agarose};
    use crate::laws::bending::Bending;
    use crate::laws::stretching::Stretching;
    use crate::laws::ForceTerm;
    use crate::passes::cells::SURFACE_BLOCK;

    /// Uniform numbers in [−1/2, 1/2) from a xorshift stream (independent of the run's RNG).
    fn xorshift(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        }
    }

    /// A jittered dense colony (contacts and glass indentations all different), with random
    /// velocities, advanced a few steps so the Verlet list is older than the positions.
    fn jittered(cells: usize) -> Simulation {
        jittered_with(cells, Config::default())
    }

    fn jittered_with(cells: usize, mut c: Config) -> Simulation {
        c.run.stop_at_invasion = false;
        let mut sim = Simulation::new(c.clone()).unwrap();
        let mut s = builders::dense_colony(&c, cells);
        let mut rnd = xorshift(0x9e37_79b9_7f4a_7c15);
        for i in 0..s.spheres() {
            s.x[i] += 0.06 * rnd();
            s.y[i] += 0.06 * rnd();
            s.z[i] += 0.04 * rnd();
            s.vx[i] = 20.0 * rnd();
            s.vy[i] = 20.0 * rnd();
            s.vz[i] = 5.0 * rnd();
        }
        sim.set_state(s);
        for _ in 0..3 {
            sim.step();
        }
        sim
    }

    /// Brute-force contacts (sweep along x, independent of the neighbour list): per sphere,
    /// (other sphere, unit normal towards it, Hertz force).
    fn brute_contacts(sim: &Simulation) -> Vec<Vec<(u32, DVec3, f64)>> {
        let s = &sim.state;
        let n = s.spheres();
        let a = sim.config.sphere_radius();
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&p, &q| s.x[p].total_cmp(&s.x[q]));
        let mut out = vec![Vec::new(); n];
        for (k, &i) in order.iter().enumerate() {
            for &j in &order[k + 1..] {
                if s.x[j] - s.x[i] >= 2.0 * a {
                    break;
                }
                let d = s.position(i) - s.position(j);
                let r = d.length();
                if s.owner[i] != s.owner[j] && r < 2.0 * a && r > 0.0 {
                    let f = hertz::force(sim.cell_e_star, 0.5 * a, 2.0 * a - r);
                    out[i].push((j as u32, d / r, f));
                    out[j].push((i as u32, -d / r, f));
                }
            }
        }
        out
    }

    /// Cells longer than one block of the force pass's per-block loops (`SURFACE_BLOCK`
    /// spheres): the bonds and triplets carried across block boundaries are right.
    #[test]
    fn force_pass_matches_reference_for_cells_longer_than_a_block() {
        let mut c = Config::default();
        c.cell.spheres_at_birth = 2 * SURFACE_BLOCK - 5;
        // Closer spheres are stiffer bonds: a step below the validated stability limit.
        c.dynamics.dt = 2f64.powi(-21);
        let mut sim = jittered_with(300, c);
        assert!(sim.state.count.iter().all(|&m| m as usize > SURFACE_BLOCK));
        let (_, entries) = check_forces_against_reference(&mut sim);
        assert!(entries > sim.state.spheres(), "{entries} contact entries");
    }

    /// The pair-once force pass gives the per-sphere forces, contacts and caps of a direct
    /// gather over brute-force contacts (libm sin for the glass) to rounding.
    #[test]
    fn force_pass_matches_brute_force_reference() {
        let mut sim = jittered(2000);
        let (in_glass, entries) = check_forces_against_reference(&mut sim);
        // (The stiff glass of M5 is indented by ~10 nm, less than the jitter: about half
        // of the spheres touch it.)
        assert!(
            in_glass > sim.state.spheres() / 4,
            "the glass carries the colony: {in_glass}"
        );
        assert!(
            entries > 2 * sim.state.spheres(),
            "a dense colony: {entries} contact entries"
        );
    }

    /// Crowded spheres (more than 16 contacts each on average) still match the reference.
    #[test]
    fn force_pass_matches_reference_for_crowded_spheres() {
        let mut c = Config::default();
        c.run.stop_at_invasion = false;
        let mut sim = Simulation::new(c).unwrap();
        let mut s = State::default();
        for k in 0..60 {
            let t = k as f64;
            let p = DVec3::new(
                (0.37 * t).sin(),
                (0.23 * t).cos(),
                0.7 + 0.3 * (0.11 * t).sin(),
            );
            let q = p + DVec3::new(0.3, 0.1 * (0.7 * t).cos(), 0.0);
            s.push_cell(&[p, q], &[DVec3::ZERO; 2], 2.0, 0.0, k, u64::MAX, 0, 0.0);
        }
        s.next_id = 60;
        sim.set_state(s);
        let (_, entries) = check_forces_against_reference(&mut sim);
        assert!(
            entries > 16 * sim.state.spheres(),
            "{entries} contact entries"
        );
    }

    /// Runs the force pass and compares it with the brute-force reference; returns (spheres
    /// touching the glass, contact entries).
    fn check_forces_against_reference(sim: &mut Simulation) -> (usize, usize) {
        sim.compute_forces();
        let sim = &*sim;
        let contacts = brute_contacts(sim);
        let ctx = sim.context();
        let s = &sim.state;
        let a = sim.config.sphere_radius();
        let g = sim.glass;
        let mut in_contact = 0;
        for (i, contacts_i) in contacts.iter().enumerate() {
            let terms = [
                Stretching.on_sphere(i, &ctx),
                Bending.on_sphere(i, &ctx),
                Agarose.on_sphere(i, &ctx),
            ];
            let mut f_ref = terms[0] + terms[1] + terms[2];
            let mut scale: f64 = terms.iter().map(|t| t.length()).sum();
            for &(_, n, f) in contacts_i {
                f_ref += f * n;
                scale += f;
            }
            let h = g.amplitude * (g.wavenumber * s.x[i]).sin() * (g.wavenumber * s.y[i]).sin();
            let fg = hertz::force(g.e_star, a, -(s.z[i] - a - h));
            f_ref.z += fg;
            if g.normal {
                let (kx, ky) = (g.wavenumber * s.x[i], g.wavenumber * s.y[i]);
                f_ref.x -= fg * g.amplitude * g.wavenumber * kx.cos() * ky.sin();
                f_ref.y -= fg * g.amplitude * g.wavenumber * kx.sin() * ky.cos();
            }
            scale += fg;
            in_contact += (fg > 0.0) as usize;
            let f = DVec3::new(s.fx[i], s.fy[i], s.fz[i]);
            assert!(
                (f - f_ref).length() <= 1e-12 * scale,
                "sphere {i}: {f:?} vs {f_ref:?} (scale {scale})"
            );
            let mut got: Vec<(u32, [f64; 4])> = sim.contacts_of(i).collect();
            got.sort_by_key(|c| c.0);
            let mut want = contacts_i.clone();
            want.sort_by_key(|c| c.0);
            assert_eq!(got.len(), want.len(), "contacts of sphere {i}");
            for ((j, [nx, ny, nz, fm]), (jr, nr, fr)) in got.into_iter().zip(want) {
                assert_eq!(j, jr);
                assert!((DVec3::new(nx, ny, nz) - nr).length() < 1e-12);
                assert!((fm - fr).abs() <= 1e-12 * fr);
            }
            let aps = ctx.cells[s.owner[i] as usize].area_per_sphere;
            let load = agarose::sphere_load(i, &ctx);
            let alpha = sim.config.surface_friction.alpha;
            let cap = agarose::friction_force(aps, sim.k, load / aps, ctx.agarose_modulus, alpha);
            // The pass computes k·N for α = 1 (the area cancels): equal up to rounding.
            assert!((sim.friction_cap()[i] - cap).abs() <= 4.0 * f64::EPSILON * cap);
        }
        (in_contact, contacts.iter().map(Vec::len).sum())
    }
}
