//! The friction of one step, solved together and to convergence (decision 0012): the surface
//! (agarose and glass) friction and the vertical drag of every sphere, and the cell–cell
//! friction of every touching contact, as one implicit velocity problem.
//!
//! Given the kicked velocities u = v + (dt/m)·F of the conservative forces, the solve finds the
//! friction forces g_i (per sphere) and f_c (per contact, tangential, on the smaller index i,
//! −f_c on j) such that every law holds at the new velocities
//! w_i = u_i + (dt/m)·(g_i + Σ_c ±f_c): Coulomb contacts whose relative tangential velocity
//! can be stopped by less than μ_cc·F_n stick exactly, the others slide at μ_cc·F_n against
//! it, and so on for each law of [`Prepared`]. Projected Gauss–Seidel: each update
//! solves one constraint exactly with the others held (a contact with the reduced mass m/2,
//! a sphere's surface law with its mass m), sweeping the spheres in index order (each sphere's
//! contacts of its half row, then its surface law), alternately forwards and backwards, until
//! no update of a sweep changes a velocity by more than `tolerance` (µm/h). A single sweep
//! with the mass shared among the contacts (the earlier scheme) left a sphere with n contacts
//! creeping at ≈ (n − 2)·dt·F/m under a load it should hold (FINDINGS.md, 2026-12-17).
//!
//! The forces of a step are the warm start of the next, carried through neighbour-list
//! rebuilds and growth events by [`FrictionSolver::after_rebuild`] and
//! [`FrictionSolver::remap_spheres`]. Serial and in a fixed order of the touching contacts
//! (spheres ascending, each row by ascending partner), so the result depends neither on the
//! number of threads nor on the neighbour skin.

use crate::laws::friction::{LawParams, Prepared};
use crate::neighbour::NeighbourList;
use glam::DVec3;

/// A sphere without origin in a remap.
pub const NO_ORIGIN: u32 = u32::MAX;

/// The laws and numerics of the friction solve, fixed for a run.
#[derive(Clone, Copy, Debug)]
pub struct Settings {
    /// The surface friction law (its cap per sphere comes with the inputs).
    pub surface: LawParams,
    /// Surface friction against the full velocity (true) or its horizontal part.
    pub full: bool,
    /// The cell–cell friction law and μ_cc (its cap is μ_cc·F_n).
    pub contact: LawParams,
    pub mu: f64,
    /// Vertical drag γ_n per sphere (nN·h/µm), applied implicitly after the surface law.
    pub vertical_drag: f64,
    /// Horizontal drag η per sphere (nN·h/µm), solved with the surface law (which then acts on
    /// the horizontal velocity only).
    pub horizontal_drag: f64,
    /// Sphere mass and time step.
    pub mass: f64,
    pub dt: f64,
    /// Converged when no sphere's velocity has moved by more than tolerance +
    /// relative_tolerance·|w| since its constraints were last solved (µm/h).
    pub tolerance: f64,
    pub relative_tolerance: f64,
    /// Sweeps at most; a step that needs more is counted as not converged.
    pub max_sweeps: u32,
    /// Over-relaxation ω of the contact updates (1: Gauss–Seidel), in (0, 2).
    pub relaxation: f64,
}

impl Settings {
    /// The tolerance of a sphere moving at w (µm/h).
    #[inline]
    pub fn tolerance_of(&self, w: DVec3) -> f64 {
        self.tolerance + self.relative_tolerance * w.length()
    }
}

/// What one solve did.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Report {
    /// Gauss–Seidel sweeps done.
    pub sweeps: u32,
    /// The largest velocity change of the last sweep (µm/h).
    pub residual: f64,
    /// Touching contacts, and how many of them stick (|f| below μ_cc·F_n) at the end.
    pub contacts: usize,
    pub stuck: usize,
    pub converged: bool,
}

/// The per-step inputs of [`FrictionSolver::solve`].
pub struct Inputs<'a> {
    pub neighbours: &'a NeighbourList,
    /// Per pair of the half list: [unit normal from j to i, Hertz force F_n] (F_n = 0: apart).
    pub pair_nf: &'a [[f64; 4]],
    /// Kicked velocities u, start-of-step velocities v (the explicit law only), and the
    /// surface friction cap k·N of every sphere.
    pub u: [&'a [f64]; 3],
    pub v_old: [&'a [f64]; 3],
    pub caps: &'a [f64],
}

#[derive(Clone, Copy, Debug, Default)]
struct Contact {
    i: u32,
    j: u32,
    /// The half-list pair it is.
    pair: u32,
    n: DVec3,
    cap: f64,
    /// Friction force on i (−f on j), tangential (nN).
    f: DVec3,
}

#[derive(Clone, Copy, Debug, Default)]
struct Sphere {
    w: DVec3,
    /// Surface friction + vertical drag on the sphere (nN).
    g: DVec3,
    cap: f64,
    /// Velocity change since the sphere's constraints were last solved (µm/h).
    stale: f64,
}

/// A sphere's surface update, prepared once per solve: the surface law with the horizontal
/// drag η and the vertical drag's factor. The minimiser of (m/2dt)|w − w₀|² + Ψ(w) + η|w|²/2
/// is the law's implicit update with the mass m' = m + η·dt from `share`·w₀, share = m/m'
/// (with η = 0, the law's own update, bit for bit).
struct SurfaceStep {
    law: Prepared,
    share: f64,
    /// dt/m'.
    dt_m: f64,
    /// 1/(1 + (dt/m)·γ_n): the implicit vertical drag.
    damp: f64,
}

impl SurfaceStep {
    fn new(s: &Settings) -> Self {
        let mass = s.mass + s.horizontal_drag * s.dt;
        Self {
            law: Prepared::new(&s.surface, mass, s.dt),
            share: s.mass / mass,
            dt_m: s.dt / mass,
            damp: 1.0 / (1.0 + s.dt / s.mass * s.vertical_drag),
        }
    }
}

/// The friction solve and the forces it carries from step to step.
#[derive(Clone, Debug, Default)]
pub struct FrictionSolver {
    contacts: Vec<Contact>,
    /// Per sphere, its first contact in `contacts` (length spheres + 1).
    row: Vec<u32>,
    spheres: Vec<Sphere>,
    /// Warm start: the friction force of each pair of the half list at the last step (zero
    /// where it did not touch), and each sphere's surface force.
    pair_force: Vec<DVec3>,
    surface_force: Vec<DVec3>,
    /// The half list and its forces before a rebuild, for [`Self::after_rebuild`].
    old_start: Vec<u32>,
    old_j: Vec<u32>,
    old_force: Vec<DVec3>,
    /// New sphere → old sphere of the last growth events, until the next rebuild uses it.
    pending_map: Option<Vec<u32>>,
    /// Every contact of each sphere (CSR over `contacts`), and the worklist of the sweeps.
    adj_start: Vec<u32>,
    adj: Vec<u32>,
    dirty: Vec<u32>,
    touched: Vec<u32>,
    marked: Vec<bool>,
}

impl FrictionSolver {
    /// Forgets every carried force (a new state).
    pub fn reset(&mut self) {
        self.pair_force.clear();
        self.surface_force.clear();
        self.old_start.clear();
        self.old_j.clear();
        self.old_force.clear();
        self.pending_map = None;
    }

    /// The friction force on the smaller sphere of each pair of the half list at the last
    /// solve (nN; −it on the other; zero for a pair that did not touch).
    pub fn pair_forces(&self) -> &[DVec3] {
        &self.pair_force
    }

    /// The surface friction and vertical drag force on each sphere at the last solve (nN).
    pub fn surface_forces(&self) -> &[DVec3] {
        &self.surface_force
    }

    /// What the solve carries to the next step (for a checkpoint): the warm start per pair of
    /// the half list and per sphere, and the growth events' sphere map that the next rebuild
    /// has not used yet. The rest is scratch that every solve or rebuild fills whole.
    pub fn carried(&self) -> (&[DVec3], &[DVec3], Option<&[u32]>) {
        (
            &self.pair_force,
            &self.surface_force,
            self.pending_map.as_deref(),
        )
    }

    /// Takes back what [`Self::carried`] gave (the caller checked the lengths).
    pub fn restore_carried(
        &mut self,
        pair_force: Vec<DVec3>,
        surface_force: Vec<DVec3>,
        pending_map: Option<Vec<u32>>,
    ) {
        self.reset();
        self.pair_force = pair_force;
        self.surface_force = surface_force;
        self.pending_map = pending_map;
    }

    /// Keeps the half list and its forces that a rebuild of `nl` is about to replace.
    pub fn before_rebuild(&mut self, nl: &NeighbourList) {
        self.old_start.clear();
        self.old_j.clear();
        if self.pair_force.len() == nl.pairs() {
            self.old_start.extend_from_slice(nl.half_start());
            self.old_j.extend_from_slice(nl.half_j());
            std::mem::swap(&mut self.old_force, &mut self.pair_force);
        }
    }

    /// After a rebuild of `nl`: each new pair starts from the force of the same two spheres in
    /// the old list (through the growth events' sphere map, if any), zero if they were apart.
    pub fn after_rebuild(&mut self, nl: &NeighbourList) {
        let map = self.pending_map.take();
        self.pair_force.clear();
        self.pair_force.resize(nl.pairs(), DVec3::ZERO);
        let old_rows = self.old_start.len().saturating_sub(1);
        if old_rows == 0 {
            return;
        }
        let (hs, hj) = (nl.half_start(), nl.half_j());
        for i in 0..hs.len().saturating_sub(1) {
            let row = hs[i] as usize..hs[i + 1] as usize;
            for (p, &j) in row.clone().zip(&hj[row]) {
                let j = j as usize;
                let (oi, oj) = match &map {
                    Some(m) => (m[i], m[j]),
                    None => (i as u32, j as u32),
                };
                if oi == NO_ORIGIN || oj == NO_ORIGIN || oi == oj {
                    continue;
                }
                let (lo, hi, sign) = if oi < oj {
                    (oi, oj, 1.0)
                } else {
                    (oj, oi, -1.0)
                };
                let lo = lo as usize;
                if lo >= old_rows {
                    continue;
                }
                let r = self.old_start[lo] as usize..self.old_start[lo + 1] as usize;
                if let Ok(q) = self.old_j[r.clone()].binary_search(&hi) {
                    self.pair_force[p] = sign * self.old_force[r.start + q];
                }
            }
        }
    }

    /// After growth events renumbered the spheres: `map[i]` is the old sphere new sphere i
    /// came from ([`NO_ORIGIN`]: none). Surface forces follow now, pair forces at the next
    /// rebuild (which the events force).
    pub fn remap_spheres(&mut self, map: &[u32]) {
        let old = std::mem::take(&mut self.surface_force);
        self.surface_force = map
            .iter()
            .map(|&o| old.get(o as usize).copied().unwrap_or(DVec3::ZERO))
            .collect();
        self.pending_map = Some(map.to_vec());
    }

    /// Solves the friction of one step; writes the new velocities into `out`. In four phases:
    /// the touching contacts with their carried forces, one sweep over every sphere, sweeps
    /// over the worklist of spheres still above the tolerance, and the forces carried to the
    /// next step.
    pub fn solve(&mut self, s: &Settings, inp: &Inputs, out: [&mut [f64]; 3]) -> Report {
        let n = inp.caps.len();
        let dtm = s.dt / s.mass;
        let surface = SurfaceStep::new(s);
        let contact = Prepared::new(&s.contact, 0.5 * s.mass, s.dt);
        let [vx, vy, vz] = inp.v_old;
        let v_old = |k: usize| DVec3::new(vx[k], vy[k], vz[k]);
        self.gather(s, inp, dtm);
        let mut report = Report {
            contacts: self.contacts.len(),
            ..Report::default()
        };
        // Sweep 1: every sphere, its half row and then its surface law.
        for i in 0..n {
            for c in self.row[i] as usize..self.row[i + 1] as usize {
                self.contact_update(c, &contact, dtm, s.relaxation, &v_old);
            }
            self.surface_update(i, s, &surface, dtm, &v_old);
        }
        report.sweeps = 1;
        report.sweeps += self.worklist_sweeps(s, &surface, &contact, dtm, &v_old);
        report.converged = self.dirty.is_empty();
        // The bound on every law's violation: the largest velocity change of a sphere since
        // its constraints were last solved (sweep 1 solved each contact once, from its
        // smaller index: without a worklist sweep, every sphere's change counts).
        report.residual = if self.contacts.is_empty() {
            0.0
        } else {
            self.spheres.iter().map(|sp| sp.stale).fold(0.0, f64::max)
        };
        self.dirty.clear();
        report.stuck = self.carry(out);
        report
    }

    /// The touching contacts in the fixed order, their carried forces made tangential, and
    /// each sphere's velocity before friction plus the carried forces' kick (the warm start).
    fn gather(&mut self, s: &Settings, inp: &Inputs, dtm: f64) {
        let n = inp.caps.len();
        let [ux, uy, uz] = inp.u;
        if self.surface_force.len() != n {
            self.surface_force.resize(n, DVec3::ZERO);
        }
        let nl = inp.neighbours;
        if self.pair_force.len() != nl.pairs() {
            self.pair_force.clear();
            self.pair_force.resize(nl.pairs(), DVec3::ZERO);
        }
        self.contacts.clear();
        self.row.clear();
        let with_contacts = s.mu > 0.0;
        let (hs, hj) = (nl.half_start(), nl.half_j());
        for i in 0..n {
            self.row.push(self.contacts.len() as u32);
            if !with_contacts {
                continue;
            }
            let row = hs[i] as usize..hs[i + 1] as usize;
            for (p, &j) in row.clone().zip(&hj[row]) {
                let [nx, ny, nz, fn_] = inp.pair_nf[p];
                if fn_ <= 0.0 {
                    continue;
                }
                let nrm = DVec3::new(nx, ny, nz);
                let f = self.pair_force[p];
                self.contacts.push(Contact {
                    i: i as u32,
                    j,
                    pair: p as u32,
                    n: nrm,
                    cap: s.mu * fn_,
                    f: f - f.dot(nrm) * nrm,
                });
            }
        }
        self.row.push(self.contacts.len() as u32);
        self.spheres.clear();
        self.spheres.extend((0..n).map(|i| {
            let g = self.surface_force[i];
            Sphere {
                w: DVec3::new(ux[i], uy[i], uz[i]) + dtm * g,
                g,
                cap: inp.caps[i],
                stale: 0.0,
            }
        }));
        for c in &self.contacts {
            self.spheres[c.i as usize].w += dtm * c.f;
            self.spheres[c.j as usize].w -= dtm * c.f;
        }
    }

    /// After sweep 1, only the spheres whose velocity moved by more than the tolerance since
    /// their constraints were last solved: each update is a proximal map, which cannot move a
    /// velocity by more than its inputs moved, so a sphere that moved less than the tolerance
    /// has every one of its constraints within it. In index order, alternately up and down.
    /// (Almost every sphere settles in one or two sweeps; a few near a division or a sliding
    /// junction need tens.) Returns the sweeps made; `self.dirty` is left empty if converged.
    fn worklist_sweeps(
        &mut self,
        s: &Settings,
        surface: &SurfaceStep,
        contact: &Prepared,
        dtm: f64,
        v_old: &impl Fn(usize) -> DVec3,
    ) -> u32 {
        let n = self.spheres.len();
        if !self.contacts.is_empty() {
            self.build_adjacency(n);
            self.dirty.clear();
            // (A sphere without contacts has its one law solved exactly.)
            for i in 0..n {
                let touches = self.adj_start[i + 1] > self.adj_start[i];
                if !touches {
                    self.spheres[i].stale = 0.0;
                } else if self.spheres[i].stale > s.tolerance_of(self.spheres[i].w) {
                    self.dirty.push(i as u32);
                }
            }
        }
        let max_sweeps = s.max_sweeps.max(1);
        let mut sweeps = 1;
        while !self.dirty.is_empty() && sweeps < max_sweeps {
            let up = sweeps.is_multiple_of(2);
            let list = std::mem::take(&mut self.dirty);
            let mut touched = std::mem::take(&mut self.touched);
            touched.clear();
            for &i in &list {
                self.marked[i as usize] = true;
            }
            for q in 0..list.len() {
                let i = list[if up { q } else { list.len() - 1 - q }] as usize;
                // Its staleness from now on: every change its own updates make to it (a later
                // one leaves the earlier ones of this pass stale by at most that much).
                self.spheres[i].stale = 0.0;
                for k in self.adj_start[i] as usize..self.adj_start[i + 1] as usize {
                    let c = self.adj[k] as usize;
                    self.contact_update(c, contact, dtm, s.relaxation, v_old);
                    let other = self.contacts[c].i as usize + self.contacts[c].j as usize - i;
                    if !self.marked[other] {
                        self.marked[other] = true;
                        touched.push(other as u32);
                    }
                }
                self.surface_update(i, s, surface, dtm, v_old);
            }
            // Next: those of this list and their partners that moved past the tolerance since.
            for &i in list.iter().chain(touched.iter()) {
                let i = i as usize;
                self.marked[i] = false;
                if self.spheres[i].stale > s.tolerance_of(self.spheres[i].w) {
                    self.dirty.push(i as u32);
                }
            }
            self.dirty.sort_unstable();
            self.touched = touched;
            sweeps += 1;
        }
        sweeps - 1
    }

    /// Carries the forces to the next step and writes the velocities; returns how many
    /// contacts stuck (their force inside the cone).
    fn carry(&mut self, out: [&mut [f64]; 3]) -> usize {
        for f in self.pair_force.iter_mut() {
            *f = DVec3::ZERO;
        }
        let mut stuck = 0;
        for c in &self.contacts {
            self.pair_force[c.pair as usize] = c.f;
            stuck += (c.f.length() < c.cap * (1.0 - 1e-9)) as usize;
        }
        let [ox, oy, oz] = out;
        for (i, sp) in self.spheres.iter().enumerate() {
            self.surface_force[i] = sp.g;
            (ox[i], oy[i], oz[i]) = (sp.w.x, sp.w.y, sp.w.z);
        }
        stuck
    }

    /// Every contact of each sphere, both ends, in contact order.
    fn build_adjacency(&mut self, n: usize) {
        self.adj_start.clear();
        self.adj_start.resize(n + 1, 0);
        for c in &self.contacts {
            self.adj_start[c.i as usize + 1] += 1;
            self.adj_start[c.j as usize + 1] += 1;
        }
        for i in 0..n {
            self.adj_start[i + 1] += self.adj_start[i];
        }
        self.adj.clear();
        self.adj.resize(2 * self.contacts.len(), 0);
        let mut fill: Vec<u32> = self.adj_start[..n].to_vec();
        for (k, c) in self.contacts.iter().enumerate() {
            for e in [c.i as usize, c.j as usize] {
                self.adj[fill[e] as usize] = k as u32;
                fill[e] += 1;
            }
        }
        self.marked.clear();
        self.marked.resize(n, false);
    }

    /// Contact c solved with the others held; both spheres' staleness grows by their change.
    #[inline]
    fn contact_update(
        &mut self,
        c: usize,
        law: &Prepared,
        dtm: f64,
        relaxation: f64,
        v_old: &impl Fn(usize) -> DVec3,
    ) {
        let Contact {
            i, j, n, cap, f, ..
        } = self.contacts[c];
        let (i, j) = (i as usize, j as usize);
        let d = self.spheres[i].w - self.spheres[j].w;
        // The relative tangential velocity without this contact's friction.
        let vt = d - d.dot(n) * n - (2.0 * dtm) * f;
        let mut f_new = law.force(cap, vt, || {
            let dv = v_old(i) - v_old(j);
            dv - dv.dot(n) * n
        });
        if relaxation != 1.0 {
            // Over-relaxed, then back onto the friction disk (every law but Stokes has one).
            f_new = f + relaxation * (f_new - f);
            let l2 = f_new.length_squared();
            if l2 > cap * cap && law.scheme() != crate::config::FrictionScheme::Stokes {
                f_new *= cap / l2.sqrt();
            }
        }
        let delta = f_new - f;
        self.spheres[i].w += dtm * delta;
        self.spheres[j].w -= dtm * delta;
        let dl = dtm * delta.length();
        self.spheres[i].stale += dl;
        self.spheres[j].stale += dl;
        self.contacts[c].f = f_new;
    }

    /// Sphere i's surface law and vertical drag with everything else held; its staleness grows
    /// by the change (its contacts were solved before it).
    #[inline]
    fn surface_update(
        &mut self,
        i: usize,
        s: &Settings,
        surface: &SurfaceStep,
        dtm: f64,
        v_old: &impl Fn(usize) -> DVec3,
    ) {
        let SurfaceStep {
            law,
            share,
            dt_m,
            damp,
        } = surface;
        let sp = self.spheres[i];
        // The velocity without the surface forces.
        let wo = sp.w - dtm * sp.g;
        let w = if s.full {
            let friction = law.force(sp.cap, wo, || v_old(i));
            // The vertical drag on the z-velocity the friction leaves.
            let wz = (wo.z + dtm * friction.z) * damp;
            DVec3::new(wo.x + dtm * friction.x, wo.y + dtm * friction.y, wz)
        } else {
            // The horizontal law and drag together, the vertical drag apart.
            let wh = DVec3::new(share * wo.x, share * wo.y, 0.0);
            let h = law.force(sp.cap, wh, || {
                let v = v_old(i);
                DVec3::new(v.x, v.y, 0.0)
            });
            DVec3::new(wh.x + dt_m * h.x, wh.y + dt_m * h.y, wo.z * damp)
        };
        let g = (w - wo) / dtm;
        self.spheres[i].stale += (w - sp.w).length();
        self.spheres[i].w = w;
        self.spheres[i].g = g;
    }
}
