//! Today's scheme (MODEL.md M7, decision 0012): symplectic Euler with the friction solved
//! implicitly. One step is
//! 1. the Hertz pair pass over the half list (`passes::pairs`),
//! 2. the per-cell force pass (`passes::cells`), which takes the kick u = v + (dt/m)·F and the
//!    surface-friction caps while F is at hand,
//! 3. the friction of the step (surface, cell–cell, vertical drag) solved to convergence from u
//!    ([`friction_solve`]) into the new velocities,
//! 4. the drift x ← x + dt·v (`passes::drift`).

pub mod friction_solve;

use super::forces::ForceBuffers;
use super::{Carried, Colony, FrictionStats, Integrator, Model, Motion};
use crate::config::{Config, FrictionDirection};
use crate::laws::friction::LawParams;
use crate::neighbour::NeighbourList;
use crate::passes;
use crate::profile::Clock;
use crate::state::State;
use friction_solve::{FrictionSolver, Inputs, Report, Settings};
use glam::DVec3;

/// The inertial integrator and the buffers of its passes.
#[derive(Clone, Debug, Default)]
pub struct Inertial {
    /// The force pass's buffers; its kicked velocities u = v + (dt/m)·F are read by the
    /// friction solve.
    forces: ForceBuffers,
    /// The friction solve's output velocities (swapped into the state).
    wx: Vec<f64>,
    wy: Vec<f64>,
    wz: Vec<f64>,
    /// The friction solve, with the forces it carries from step to step.
    friction: FrictionSolver,
    /// Its reports summed since the last reset, and the last one.
    friction_stats: FrictionStats,
    last_friction: Report,
}

/// The scheme's name in [`Carried`], and its carried arrays: the friction force of each pair
/// of the half list and of each sphere at the last solve (the next solve's warm start), and
/// the growth events' sphere map that the next rebuild carries the pair forces through.
const SCHEME: &str = "inertial";
const PAIR_FRICTION: &str = "pair_friction_force";
const SURFACE_FRICTION: &str = "surface_friction_force";
const PENDING_MAP: &str = "pending_sphere_map";

/// The friction solve's laws and numerics (decision 0012), at the step dt and sphere mass
/// the integrator is given.
pub fn settings(c: &Config, dt: f64, mass: f64) -> Settings {
    let (sf, cf) = (&c.surface_friction, &c.cell_friction);
    Settings {
        surface: LawParams {
            scheme: sf.scheme,
            drag: sf.drag,
            stokes_speed: sf.stokes_reference_speed,
            creep_speed: sf.creep_speed,
        },
        full: sf.direction == FrictionDirection::Full,
        contact: LawParams {
            scheme: cf.scheme,
            drag: cf.drag,
            stokes_speed: cf.stokes_reference_speed,
            creep_speed: cf.creep_speed,
        },
        mu: cf.mu,
        vertical_drag: c.dynamics.vertical_drag,
        horizontal_drag: c.dynamics.horizontal_drag,
        mass,
        dt,
        tolerance: c.dynamics.friction_tolerance,
        relative_tolerance: c.dynamics.friction_relative_tolerance,
        max_sweeps: c.dynamics.friction_max_sweeps,
        relaxation: c.dynamics.friction_relaxation,
    }
}

impl Inertial {
    /// Solves the step's friction (surface, cell–cell, vertical drag) from the kicked
    /// velocities of the last evaluation into the state's velocities (the first half of
    /// [`Integrator::advance`]; public for benchmarks).
    pub fn solve_friction(&mut self, m: &Model, c: &Colony, s: &mut State) {
        let settings = settings(m.config, m.dt, m.mass);
        let n = s.spheres();
        for w in [&mut self.wx, &mut self.wy, &mut self.wz] {
            w.resize(n, 0.0);
        }
        let inputs = Inputs {
            neighbours: c.neighbours,
            pair_nf: &self.forces.pair_nf,
            u: [&self.forces.ux, &self.forces.uy, &self.forces.uz],
            v_old: [&s.vx, &s.vy, &s.vz],
            caps: &self.forces.friction_cap,
        };
        let r = self.friction.solve(
            &settings,
            &inputs,
            [&mut self.wx, &mut self.wy, &mut self.wz],
        );
        std::mem::swap(&mut s.vx, &mut self.wx);
        std::mem::swap(&mut s.vy, &mut self.wy);
        std::mem::swap(&mut s.vz, &mut self.wz);
        self.friction_stats.add(&r);
        self.last_friction = r;
    }
}

impl Integrator for Inertial {
    fn evaluate(&mut self, m: &Model, c: &Colony, s: &mut State, clock: &mut Clock) -> f64 {
        let gap = self.forces.evaluate(m, c, s, clock, m.dt / m.mass);
        clock.lap(2);
        gap
    }

    fn advance(&mut self, m: &Model, c: &Colony, s: &mut State, clock: &mut Clock) -> Motion {
        self.solve_friction(m, c, s);
        self.friction_stats.simulated_h += m.dt;
        clock.lap(3);
        let refs = c.neighbours.reference_positions();
        let (speed2, displacement2) = passes::drift::drift(m.execution, s, refs, m.dt);
        clock.lap(4);
        Motion {
            speed2,
            displacement2,
            dt: m.dt,
        }
    }

    fn resize(&mut self, spheres: usize, cells: usize) {
        self.forces.resize(spheres, cells);
    }

    fn reset(&mut self) {
        self.friction.reset();
    }

    fn before_rebuild(&mut self, nl: &NeighbourList) {
        self.friction.before_rebuild(nl);
    }

    fn after_rebuild(&mut self, nl: &NeighbourList) {
        self.friction.after_rebuild(nl);
        // The pair arrays follow the list (resize keeps the capacity: it allocates only when
        // the list outgrows every earlier one).
        self.forces.pair_nf.resize(nl.pairs(), [0.0; 4]);
    }

    fn remap_spheres(&mut self, map: &[u32]) {
        // The friction forces follow the spheres (the warm start of the next solve).
        self.friction.remap_spheres(map);
    }

    fn forces(&self) -> &ForceBuffers {
        &self.forces
    }

    fn friction_stats(&self) -> &FrictionStats {
        &self.friction_stats
    }

    fn reset_friction_stats(&mut self) {
        self.friction_stats = FrictionStats::default();
    }

    fn last_friction(&self) -> Report {
        self.last_friction
    }

    fn carried(&self) -> Carried {
        let (pair, surface, map) = self.friction.carried();
        let flat = |v: &[DVec3]| v.iter().flat_map(|f| [f.x, f.y, f.z]).collect::<Vec<_>>();
        let mut c = Carried {
            scheme: SCHEME.into(),
            friction_stats: self.friction_stats,
            last_friction: self.last_friction,
            ..Carried::default()
        };
        c.reals.insert(PAIR_FRICTION.into(), flat(pair));
        c.reals.insert(SURFACE_FRICTION.into(), flat(surface));
        if let Some(m) = map {
            c.indices.insert(PENDING_MAP.into(), m.to_vec());
        }
        c
    }

    fn restore_carried(&mut self, c: &Carried, nl: &NeighbourList) -> Result<(), String> {
        c.check(SCHEME, &[PAIR_FRICTION, SURFACE_FRICTION], &[PENDING_MAP])?;
        let spheres = self.forces.friction_cap.len();
        // Empty is the state after a reset (the next solve starts from zero).
        let vectors = |name: &str, items: usize| -> Result<Vec<DVec3>, String> {
            let v = c
                .reals
                .get(name)
                .ok_or_else(|| format!("the integrator array `{name}` is missing"))?;
            if !v.is_empty() && v.len() != 3 * items {
                return Err(format!(
                    "the integrator array `{name}` has {} values, not 3 × {items}",
                    v.len()
                ));
            }
            Ok(v.chunks_exact(3)
                .map(|f| DVec3::new(f[0], f[1], f[2]))
                .collect())
        };
        let pair = vectors(PAIR_FRICTION, nl.pairs())?;
        let surface = vectors(SURFACE_FRICTION, spheres)?;
        let map = c.indices.get(PENDING_MAP).cloned();
        if let Some(m) = &map {
            if m.len() != spheres {
                return Err(format!(
                    "the integrator array `{PENDING_MAP}` has {} entries for {spheres} spheres",
                    m.len()
                ));
            }
        }
        self.friction.restore_carried(pair, surface, map);
        self.forces.pair_nf.resize(nl.pairs(), [0.0; 4]);
        self.friction_stats = c.friction_stats;
        self.last_friction = c.last_friction;
        Ok(())
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }

    fn as_any_mut(&mut self) -> &mut dyn std::any::Any {
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builders;
    use crate::builders::xorshift;
    use crate::config::FrictionScheme;
    use crate::laws::friction;
    use crate::simulation::Simulation;
    use glam::DVec3;

    fn inertial_of(sim: &Simulation) -> &Inertial {
        sim.integrator()
            .as_any()
            .downcast_ref()
            .expect("the inertial integrator")
    }

    /// The friction solve's oracle in the many-body case: in a dense jittered colony (every
    /// sphere with several contacts, sliding and sticking ones), after one solve every contact
    /// and every sphere satisfies its own law to the stated bound: a further exact update of
    /// any one constraint would change a velocity by at most twice the tolerance (each
    /// update is a proximal map; its inputs moved by at most the two spheres' staleness).
    #[test]
    fn friction_solve_satisfies_every_law_in_a_dense_colony() {
        for scheme in [FrictionScheme::Coulomb, FrictionScheme::RegularizedAmontons] {
            let mut c = Config::default();
            c.surface_friction.scheme = scheme;
            c.dynamics.friction_tolerance = 1e-3;
            c.dynamics.friction_relative_tolerance = 0.0;
            c.dynamics.friction_max_sweeps = 100_000;
            // The dense colony a little jittered (a few nN of elastic force per sphere, of the
            // order of the contacts' caps), moving slowly: some contacts stick, others slide.
            c.run.stop_at_invasion = false;
            let mut sim = Simulation::new(c.clone()).unwrap();
            let mut st = builders::dense_colony(&c, 300);
            let mut rnd = xorshift(0x2545_f491_4f6c_dd1d);
            for i in 0..st.spheres() {
                st.x[i] += 0.002 * rnd();
                st.y[i] += 0.002 * rnd();
                st.vx[i] = 4.0 * rnd();
                st.vy[i] = 4.0 * rnd();
            }
            sim.set_state(st);
            sim.compute_forces();
            let v_old = [
                sim.state.vx.clone(),
                sim.state.vy.clone(),
                sim.state.vz.clone(),
            ];
            sim.solve_friction();
            let r = sim.integrator().last_friction();
            let inertial = inertial_of(&sim);
            assert!(r.converged, "{r:?}");
            assert!(r.contacts > sim.state.spheres(), "{r:?}");
            assert!(
                r.stuck > 0 && r.stuck < r.contacts,
                "stick and slide both present: {r:?}"
            );
            let settings = settings(&sim.config, sim.dt(), sim.config.cell.sphere_mass);
            let (dt, m) = (sim.dt(), sim.config.cell.sphere_mass);
            let dtm = dt / m;
            let tol = 2.0 * settings.tolerance * (1.0 + 1e-9);
            let contact = friction::Prepared::new(&settings.contact, 0.5 * m, dt);
            let surface = friction::Prepared::new(&settings.surface, m, dt);
            let w = |k: usize| sim.state.velocity(k);
            let vo = |k: usize| DVec3::new(v_old[0][k], v_old[1][k], v_old[2][k]);
            let nl = &sim.neighbours;
            let forces = inertial.friction.pair_forces();
            let mut checked = 0;
            for (p, &f) in forces.iter().enumerate().take(nl.pairs()) {
                let [nx, ny, nz, fnm] = inertial.forces.pair_nf[p];
                if fnm <= 0.0 {
                    assert_eq!(f, DVec3::ZERO);
                    continue;
                }
                let (i, j) = nl.pair(p);
                let (i, j) = (i as usize, j as usize);
                let n = DVec3::new(nx, ny, nz);
                let cap = settings.mu * fnm;
                assert!(f.dot(n).abs() < 1e-9 * cap.max(1.0), "tangential");
                assert!(f.length() <= cap * (1.0 + 1e-9), "within its cone");
                let d = w(i) - w(j);
                let vt = d - d.dot(n) * n;
                let again = contact.force(cap, vt - 2.0 * dtm * f, || {
                    let dv = vo(i) - vo(j);
                    dv - dv.dot(n) * n
                });
                let change = 2.0 * dtm * (again - f).length();
                assert!(change <= tol, "contact {i}-{j}: {change} µm/h");
                checked += 1;
            }
            assert_eq!(checked, r.contacts);
            let g = inertial.friction.surface_forces();
            for (i, &gi) in g.iter().enumerate().take(sim.state.spheres()) {
                let wo = w(i) - dtm * gi;
                let h = surface.force(
                    inertial.forces.friction_cap[i],
                    DVec3::new(wo.x, wo.y, 0.0),
                    || vo(i),
                );
                let wz = wo.z / (1.0 + dtm * settings.vertical_drag);
                let again = DVec3::new(wo.x + dtm * h.x, wo.y + dtm * h.y, wz);
                let change = (again - w(i)).length();
                assert!(change <= tol, "sphere {i}: {change} µm/h");
            }
        }
    }
}
