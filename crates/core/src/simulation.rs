//! One colony run: the system (config, state), the integrator step, growth events, the colony
//! geometry schedule and the observers. The step is
//! 1. per-cell and per-sphere loads (rest spacing, stiffnesses, a_cell, agarose loads, friction caps),
//! 2. neighbour list refresh when stale, 3. conservative forces (gather per sphere),
//! 4. kick, 5. cell–cell friction, 6. surface friction, 7. drift, 8. invasion check,
//! 9. growth and events, 10. geometry refresh every `geometry_interval` steps.

use crate::config::{Config, Founders, FrictionDirection};
use crate::forces::agarose::{self, Agarose};
use crate::forces::bending::{self, Bending};
use crate::forces::glass::Glass;
use crate::forces::hertz::{self, Hertz};
use crate::forces::stretching::{self, Stretching};
use crate::forces::ForceTerm;
use crate::friction::{self, Law};
use crate::geometry::{Geometry, GeometryParams};
use crate::growth::{self, EventScratch, Events, GrowthParams};
use crate::integrator;
use crate::measure::{self, Invasion, Sample};
use crate::neighbour::NeighbourList;
use crate::parallel;
use crate::state::State;
use glam::DVec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Read-only view of the system that force terms see.
pub struct ForceContext<'a> {
    pub state: &'a State,
    pub neighbours: &'a NeighbourList,
    pub geometry: &'a Geometry,
    pub rest_spacing: &'a [f64],
    pub bond_stiffness: &'a [f64],
    pub bending_stiffness: &'a [f64],
    /// Agarose vertical load N per sphere (nN).
    pub normal_load: &'a [f64],
    /// Radial edge load per sphere of each cell (nN), applied when the cell is peripheral.
    pub edge_load: &'a [f64],
    pub radius: f64,
    pub cell_e_star: f64,
}

/// Receives what a run produces. Default methods do nothing.
pub trait Observer {
    /// Called every `run.sample_interval_min` of simulated time (and at the start).
    fn on_sample(&mut self, _sim: &Simulation, _sample: &Sample) {}
    /// Called once, at the first invasion.
    fn on_invasion(&mut self, _sim: &Simulation, _invasion: &Invasion) {}
}

impl Observer for () {}

/// Why a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    Invasion,
    MaxCells,
    MaxMinutes,
    NonFinite,
}

#[derive(Clone, Debug)]
pub struct Outcome {
    pub stop: StopReason,
    pub invasion: Option<Invasion>,
    pub steps: u64,
    pub sphere_steps: u64,
}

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
    // Per cell.
    rest_spacing: Vec<f64>,
    bond_stiffness: Vec<f64>,
    bending_stiffness: Vec<f64>,
    area_per_sphere: Vec<f64>,
    edge_load: Vec<f64>,
    // Per sphere.
    normal_load: Vec<f64>,
    friction_cap: Vec<f64>,
    contacts: Vec<u32>,
    /// Externally applied load per sphere (nN): zero in a colony run; tests and users may set it.
    pub external: Vec<[f64; 3]>,
    ux: Vec<f64>,
    uy: Vec<f64>,
    uz: Vec<f64>,
    wx: Vec<f64>,
    wy: Vec<f64>,
    wz: Vec<f64>,
    // Constants of the run.
    dt: f64,
    mass: f64,
    e_a: f64,
    k: f64,
    cell_e_star: f64,
    pub step_count: u64,
    pub sphere_steps: u64,
    topology_changed: bool,
    /// Largest sphere speed since the last sample (µm/h).
    pub max_speed_since_sample: f64,
    pub invasion: Option<Invasion>,
    pub founder_positions: Vec<(f64, f64)>,
    pub last_events: Events,
}

impl Simulation {
    /// Builds the start of M10 from a validated configuration.
    pub fn new(config: Config) -> Result<Self, crate::config::ConfigError> {
        config.validate()?;
        let c = &config;
        let a = c.sphere_radius();
        let growth = GrowthParams {
            resampling: c.cell.resampling,
            birth_length: c.cell.birth_length,
            diameter: c.cell.diameter,
            spheres_at_birth: c.cell.spheres_at_birth,
            doubling_time: c.cell.doubling_time_min / 60.0,
            noise: c.cell.growth_noise,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(c.seed);
        let founders: Vec<(f64, f64)> = match c.start.founders {
            Founders::One => vec![(0.0, 0.0)],
            Founders::Two => vec![
                (-0.5 * c.start.separation, 0.0),
                (0.5 * c.start.separation, 0.0),
            ],
        };
        let mut state = State::default();
        let nb = c.cell.spheres_at_birth;
        let s0 = (c.cell.birth_length - c.cell.diameter) / (nb - 1) as f64;
        for (k, &(fx, fy)) in founders.iter().enumerate() {
            let theta: f64 = rng.gen_range(0.0..std::f64::consts::TAU);
            let dir = DVec3::new(theta.cos(), theta.sin(), 0.0);
            let centre = DVec3::new(fx, fy, a);
            let pts: Vec<DVec3> = (0..nb)
                .map(|j| centre + dir * ((j as f64 - 0.5 * (nb - 1) as f64) * s0))
                .collect();
            let rate = growth.draw_rate(&mut rng);
            state.push_cell(
                &pts,
                &vec![DVec3::ZERO; nb],
                c.cell.birth_length,
                rate,
                k as u64,
                u64::MAX,
                k as u8,
                0.0,
            );
        }
        state.next_id = founders.len() as u64;
        let geometry_params = GeometryParams {
            pixel: c.colony.pixel_size,
            sphere_radius: a,
            radius_definition: Some(c.colony.radius),
            min_radius: c.colony.min_radius,
            founder_centres: match c.start.founders {
                Founders::One => None,
                Founders::Two => Some([founders[0], founders[1]]),
            },
        };
        let mut sim = Self {
            glass: Glass::from_config(c),
            neighbours: NeighbourList::new(c.cell.diameter, c.dynamics.neighbour_skin),
            geometry: Geometry::default(),
            geometry_params,
            growth,
            events: EventScratch::default(),
            rng,
            rest_spacing: Vec::new(),
            bond_stiffness: Vec::new(),
            bending_stiffness: Vec::new(),
            area_per_sphere: Vec::new(),
            edge_load: Vec::new(),
            normal_load: Vec::new(),
            friction_cap: Vec::new(),
            contacts: Vec::new(),
            external: Vec::new(),
            ux: Vec::new(),
            uy: Vec::new(),
            uz: Vec::new(),
            wx: Vec::new(),
            wy: Vec::new(),
            wz: Vec::new(),
            dt: c.dynamics.dt,
            mass: c.cell.sphere_mass,
            e_a: c.agarose_modulus(),
            k: c.friction_coefficient(),
            cell_e_star: hertz::contact_modulus(c.cell.youngs_modulus_kpa, c.cell.poisson_ratio),
            step_count: 0,
            sphere_steps: 0,
            topology_changed: true,
            max_speed_since_sample: 0.0,
            invasion: None,
            founder_positions: founders,
            last_events: Events::default(),
            config,
            state,
        };
        sim.geometry.refresh(&sim.state, &sim.geometry_params);
        sim.resize_buffers();
        Ok(sim)
    }

    /// Simulated time in minutes.
    pub fn minutes(&self) -> f64 {
        self.state.time * 60.0
    }

    pub fn dt(&self) -> f64 {
        self.dt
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
        let nc = self.state.cells();
        for v in [
            &mut self.normal_load,
            &mut self.friction_cap,
            &mut self.ux,
            &mut self.uy,
            &mut self.uz,
            &mut self.wx,
            &mut self.wy,
            &mut self.wz,
        ] {
            v.resize(n, 0.0);
        }
        self.contacts.resize(n, 0);
        self.external.resize(n, [0.0; 3]);
        for v in [
            &mut self.rest_spacing,
            &mut self.bond_stiffness,
            &mut self.bending_stiffness,
            &mut self.area_per_sphere,
            &mut self.edge_load,
        ] {
            v.resize(nc, 0.0);
        }
    }

    /// Per-cell quantities that depend on the rest length and the current shape.
    fn update_cell_loads(&mut self) {
        let c = &self.config;
        let s = &self.state;
        let a = c.sphere_radius();
        let d = c.cell.diameter;
        let eb = c.cell.youngs_modulus_kpa;
        let ei = eb * bending::second_moment(a);
        let lambda = c.agarose.radial_multiplier;
        let e_a = self.e_a;
        let g = &self.geometry;
        for cell in 0..s.cells() {
            let r = s.range(cell);
            let n = r.len();
            let s0 = (s.rest_length[cell] - d) / (n - 1) as f64;
            self.rest_spacing[cell] = s0;
            self.bond_stiffness[cell] = stretching::stiffness(eb, a, s0);
            self.bending_stiffness[cell] = ei / s0;
            let mut proj = d;
            for i in r.start..r.end - 1 {
                proj += ((s.x[i + 1] - s.x[i]).powi(2) + (s.y[i + 1] - s.y[i]).powi(2)).sqrt();
            }
            let aps = agarose::capsule_area(proj, d) / n as f64;
            self.area_per_sphere[cell] = aps;
            let disk = g.disk_of(g.cell_disk[cell]);
            self.edge_load[cell] = aps * agarose::edge_stress(e_a, d, disk.radius) * lambda;
        }
    }

    /// Agarose vertical load and surface-friction cap of every sphere.
    fn update_sphere_loads(&mut self) {
        let s = &self.state;
        let g = &self.geometry;
        let d = self.config.cell.diameter;
        let alpha = self.config.surface_friction.alpha;
        let (e_a, k) = (self.e_a, self.k);
        let aps = &self.area_per_sphere;
        let n = s.spheres();
        let mut both = std::mem::take(&mut self.normal_load);
        let mut caps = std::mem::take(&mut self.friction_cap);
        parallel::map(&mut both, |i| {
            let c = s.owner[i] as usize;
            let disk = g.disk_of(g.cell_disk[c]);
            let r = ((s.x[i] - disk.cx).powi(2) + (s.y[i] - disk.cy).powi(2)).sqrt();
            aps[c] * agarose::vertical_stress(e_a, d, disk.radius, r)
        });
        let loads = &both;
        parallel::map(&mut caps, |i| {
            let c = s.owner[i] as usize;
            let f_z = loads[i] / aps[c];
            agarose::friction_force(aps[c], k, f_z, e_a, alpha)
        });
        debug_assert_eq!(both.len(), n);
        self.normal_load = both;
        self.friction_cap = caps;
    }

    /// The view force terms see (valid after `compute_forces`).
    pub fn context(&self) -> ForceContext<'_> {
        ForceContext {
            state: &self.state,
            neighbours: &self.neighbours,
            geometry: &self.geometry,
            rest_spacing: &self.rest_spacing,
            bond_stiffness: &self.bond_stiffness,
            bending_stiffness: &self.bending_stiffness,
            normal_load: &self.normal_load,
            edge_load: &self.edge_load,
            radius: self.config.sphere_radius(),
            cell_e_star: self.cell_e_star,
        }
    }

    /// Computes all conservative forces into state.f{x,y,z}.
    pub fn compute_forces(&mut self) {
        self.update_cell_loads();
        self.update_sphere_loads();
        if self.topology_changed || self.neighbours.is_stale(&self.state) {
            self.neighbours.build(&self.state);
            self.topology_changed = false;
        }
        let mut fx = std::mem::take(&mut self.state.fx);
        let mut fy = std::mem::take(&mut self.state.fy);
        let mut fz = std::mem::take(&mut self.state.fz);
        {
            let ctx = self.context();
            let glass = self.glass;
            let ext = &self.external;
            parallel::map3(&mut fx, &mut fy, &mut fz, |i| {
                let f = Stretching.on_sphere(i, &ctx)
                    + Bending.on_sphere(i, &ctx)
                    + Hertz.on_sphere(i, &ctx)
                    + glass.on_sphere(i, &ctx)
                    + Agarose.on_sphere(i, &ctx)
                    + DVec3::from_array(ext[i]);
                [f.x, f.y, f.z]
            });
        }
        self.state.fx = fx;
        self.state.fy = fy;
        self.state.fz = fz;
    }

    /// Cell–cell friction: w = u + (dt/m)·Σ_j F_ij, each contact's force from the friction law
    /// on the relative tangential velocity, with the mass shared among the spheres' contacts
    /// (a Jacobi step that cannot reverse any relative velocity).
    fn cell_friction(&mut self) {
        let cf = &self.config.cell_friction;
        let s = &self.state;
        let nl = &self.neighbours;
        let two_a = self.config.cell.diameter;
        let r_eff = 0.25 * two_a;
        let e_star = self.cell_e_star;
        let (dt, m) = (self.dt, self.mass);
        let (ux, uy, uz) = (&self.ux, &self.uy, &self.uz);
        let contacts = &mut self.contacts;
        parallel::map(contacts, |i| {
            let p = s.position(i);
            nl.of(i)
                .iter()
                .filter(|&&j| (p - s.position(j as usize)).length_squared() < two_a * two_a)
                .count() as u32
        });
        let contacts = &self.contacts;
        let (mu, scheme, drag, vref) = (cf.mu, cf.scheme, cf.drag, cf.stokes_reference_speed);
        parallel::map3(&mut self.wx, &mut self.wy, &mut self.wz, |i| {
            let pi = s.position(i);
            let ui = DVec3::new(ux[i], uy[i], uz[i]);
            let vi = s.velocity(i);
            let mut f = DVec3::ZERO;
            for &j in nl.of(i) {
                let j = j as usize;
                let dvec = pi - s.position(j);
                let r2 = dvec.length_squared();
                if r2 >= two_a * two_a || r2 == 0.0 {
                    continue;
                }
                let r = r2.sqrt();
                let nrm = dvec / r;
                let fn_ = hertz::force(e_star, r_eff, two_a - r);
                let du = ui - DVec3::new(ux[j], uy[j], uz[j]);
                let dv = vi - s.velocity(j);
                let ut = du - du.dot(nrm) * nrm;
                let vt = dv - dv.dot(nrm) * nrm;
                let m_eff = m / (contacts[i] + contacts[j]) as f64;
                let law = Law {
                    scheme,
                    cap: mu * fn_,
                    drag,
                    stokes_speed: vref,
                };
                f += friction::force(&law, ut, vt, m_eff, dt);
            }
            [
                ui.x + dt / m * f.x,
                ui.y + dt / m * f.y,
                ui.z + dt / m * f.z,
            ]
        });
    }

    /// Surface (agarose and glass) friction: v_new = w + (dt/m)·F_s, F_s from the friction law
    /// opposing the horizontal or the full velocity.
    fn surface_friction(&mut self) {
        let sf = &self.config.surface_friction;
        let (scheme, drag, vref) = (sf.scheme, sf.drag, sf.stokes_reference_speed);
        let full = sf.direction == FrictionDirection::Full;
        let (dt, m) = (self.dt, self.mass);
        let s = &self.state;
        let caps = &self.friction_cap;
        let (wx, wy, wz) = (&self.wx, &self.wy, &self.wz);
        parallel::map3(&mut self.ux, &mut self.uy, &mut self.uz, |i| {
            let w = DVec3::new(wx[i], wy[i], wz[i]);
            let v = s.velocity(i);
            let (wf, vf) = if full {
                (w, v)
            } else {
                (DVec3::new(w.x, w.y, 0.0), DVec3::new(v.x, v.y, 0.0))
            };
            let law = Law {
                scheme,
                cap: caps[i],
                drag,
                stokes_speed: vref,
            };
            let f = friction::force(&law, wf, vf, m, dt);
            [w.x + dt / m * f.x, w.y + dt / m * f.y, w.z + dt / m * f.z]
        });
    }

    /// One time step. Returns the events that happened in it.
    pub fn step(&mut self) -> Events {
        self.compute_forces();
        let dtm = self.dt / self.mass;
        {
            let s = &self.state;
            integrator::kick(
                &s.vx,
                &s.vy,
                &s.vz,
                &s.fx,
                &s.fy,
                &s.fz,
                dtm,
                &mut self.ux,
                &mut self.uy,
                &mut self.uz,
            );
        }
        if self.config.cell_friction.mu > 0.0 {
            self.cell_friction();
        } else {
            self.wx.copy_from_slice(&self.ux);
            self.wy.copy_from_slice(&self.uy);
            self.wz.copy_from_slice(&self.uz);
        }
        self.surface_friction();
        std::mem::swap(&mut self.state.vx, &mut self.ux);
        std::mem::swap(&mut self.state.vy, &mut self.uy);
        std::mem::swap(&mut self.state.vz, &mut self.uz);
        let dt = self.dt;
        integrator::drift(&mut self.state.x, &self.state.vx, dt);
        integrator::drift(&mut self.state.y, &self.state.vy, dt);
        integrator::drift(&mut self.state.z, &self.state.vz, dt);
        self.state.time += dt;
        self.step_count += 1;
        self.sphere_steps += self.state.spheres() as u64;
        {
            let s = &self.state;
            let vmax2 = parallel::max(s.spheres(), |i| {
                s.vx[i] * s.vx[i] + s.vy[i] * s.vy[i] + s.vz[i] * s.vz[i]
            });
            self.max_speed_since_sample = self.max_speed_since_sample.max(vmax2.sqrt());
        }
        growth::grow(&mut self.state, dt);
        let ev = growth::apply_events(
            &mut self.state,
            &mut self.events,
            &self.growth,
            &mut self.rng,
        );
        if ev.any() {
            // Per-cell geometry follows the cells: daughters inherit the mother's flags.
            let origin = &self.events.origin;
            let g = &mut self.geometry;
            let old_p = std::mem::take(&mut g.peripheral);
            let old_d = std::mem::take(&mut g.cell_disk);
            g.peripheral
                .extend(origin.iter().map(|&o| old_p[o as usize]));
            g.cell_disk
                .extend(origin.iter().map(|&o| old_d[o as usize]));
            self.resize_buffers();
            self.topology_changed = true;
        }
        self.last_events = ev;
        if self
            .step_count
            .is_multiple_of(self.config.colony.geometry_interval as u64)
        {
            self.geometry.refresh(&self.state, &self.geometry_params);
        }
        ev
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
        parallel::max(s.spheres(), |i| self.glass.gap(s.x[i], s.y[i], s.z[i]))
    }

    /// Geometry parameters used for the dynamics (for measurements on a fresh raster).
    pub fn geometry_params(&self) -> &GeometryParams {
        &self.geometry_params
    }

    /// Runs until invasion (or past it, see `run.stop_at_invasion`) or a limit.
    pub fn run(&mut self, observer: &mut dyn Observer) -> Outcome {
        let sample_h = self.config.run.sample_interval_min / 60.0;
        let mut next_sample = self.state.time;
        let max_h = self.config.run.max_minutes / 60.0;
        let gap_limit = self.config.run.invasion_gap;
        loop {
            if self.state.time + 1e-12 >= next_sample {
                let sample = measure::sample(self);
                self.max_speed_since_sample = 0.0;
                observer.on_sample(self, &sample);
                next_sample += sample_h;
            }
            if self.state.cells() >= self.config.run.max_cells {
                return self.outcome(StopReason::MaxCells);
            }
            if self.state.time >= max_h {
                return self.outcome(StopReason::MaxMinutes);
            }
            self.step();
            let g = self.max_gap();
            if !g.is_finite() {
                return self.outcome(StopReason::NonFinite);
            }
            if g > gap_limit && self.invasion.is_none() {
                let inv = measure::invasion(self);
                observer.on_invasion(self, &inv);
                self.invasion = Some(inv);
                if self.config.run.stop_at_invasion {
                    let sample = measure::sample(self);
                    observer.on_sample(self, &sample);
                    return self.outcome(StopReason::Invasion);
                }
            }
        }
    }

    fn outcome(&self, stop: StopReason) -> Outcome {
        Outcome {
            stop,
            invasion: self.invasion.clone(),
            steps: self.step_count,
            sphere_steps: self.sphere_steps,
        }
    }

    /// Per-cell rest spacing s₀ of the last step (µm).
    pub fn rest_spacing(&self) -> &[f64] {
        &self.rest_spacing
    }

    /// Per-cell bond stiffness of the last step (nN/µm).
    pub fn bond_stiffness(&self) -> &[f64] {
        &self.bond_stiffness
    }

    /// Agarose vertical load per sphere of the last step (nN).
    pub fn normal_load(&self) -> &[f64] {
        &self.normal_load
    }

    /// Surface-friction cap per sphere of the last step (nN).
    pub fn friction_cap(&self) -> &[f64] {
        &self.friction_cap
    }

    /// Replaces the state (tests and benchmarks build special configurations).
    pub fn set_state(&mut self, state: State) {
        self.state = state;
        self.geometry.refresh(&self.state, &self.geometry_params);
        self.resize_buffers();
        self.topology_changed = true;
    }
}
