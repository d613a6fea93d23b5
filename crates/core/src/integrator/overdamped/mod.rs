//! The mass-free scheme (`dynamics.scheme = "overdamped"`, decision 0018): the m → 0 limit of
//! the paper's model, in which friction balances the elastic and agarose forces at every
//! instant. A step of length dt takes the sphere velocities v that minimise the convex
//! incremental potential (backward Euler)
//!
//! Φ(v) = Ψ(v) + E(xⁿ + dt·v)/dt − F_frozen·v,
//!
//! with Ψ the dissipation potential of every friction law (surface, cell–cell on the
//! contacts' tangential relative velocity, the vertical regulariser; `laws::friction::
//! Dissipation`), E the energy of the conservative forces (stretching, bending, Hertz between
//! cells, the glass, and the agarose's inward edge load f toward its disk's centre c, whose
//! potential is the cone f·|x − c|_horizontal) and F_frozen the vertical agarose load (and any
//! external load) at the start of the step, as are the friction caps k·N and μ_cc·F_n, the
//! contact normals and each edge load's magnitude and centre; E reads the cells' rest lengths
//! at the end of the step, ℓ + r·dt, where the forces balance (decision 0031). Then
//! x ← xⁿ + dt·v. With the edge load in E (not frozen), Φ is bounded below: a cell whose edge
//! loads exceed its friction caps slides to the centre, not without end.
//!
//! ∇Φ = 0 is force balance. It is solved by Newton's method with each friction law's own
//! Hessian (its zero curvature along a sliding velocity floored), the elastic Hessians
//! projected onto the positive semidefinite cone (Gauss–Newton for bending), a
//! backtracking line search on Φ (a full step that leaves Φ falling steeply is extended, decision
//! 0026), and conjugate gradients (to a tolerance that follows the
//! gradient's decrease, Eisenstat–Walker) preconditioned with the exact banded
//! factor of each cell's block ([`linear`]). The step is accepted when no sphere's velocity
//! changed by more than `dynamics.friction_tolerance` + `friction_relative_tolerance`·|v|
//! (+ `position_tolerance`/dt) in the last Newton iteration and no sphere moved more than `dynamics.step_displacement`·a;
//! otherwise it is retried with a shorter dt. dt grows again by at most ×2 per step, between
//! `dynamics.dt_min` and `dynamics.dt_max`.
//!
//! A displacement that a shorter step no longer shrinks is a quasi-static jump (the forces
//! exceed the friction caps). It is taken whole if no sphere ends it beyond half the neighbour
//! skin from where the list was built; else, and where Newton cannot finish a slide at dt_min,
//! it is taken in substeps at the step where it showed, each with an added isotropic drag (a
//! proximal step along the jump's viscous path) sized so that it stays within the list's reach,
//! the list rebuilt between them; so is a solve that does not converge with an iterate beyond
//! twice the bound. The drag acts on every sphere, or (`dynamics.jump_drag = "local"`, decision
//! 0028) on the cells that jump, those with a sphere moving beyond the step bound, while the
//! others take a plain step in the same solve. The drag is lowered from substep to substep; the
//! jump has ended when lowering it no longer speeds the motion up. A plain step beyond the bound
//! right after a jump ended is that jump going on: its substeps resume at that step and drag. A
//! substep that cannot be taken is a numerical failure with a message.

// Index loops read as the linear algebra they are.
#![allow(clippy::needless_range_loop)]

pub mod linear;
mod packs;

use super::forces::ForceBuffers;
use super::inertial::friction_solve::Report;
use super::{Carried, Colony, FrictionStats, Integrator, Model, Motion};
use crate::config::{Config, FrictionDirection, GlassForce, JumpDrag};
use crate::laws::friction::{Dissipation, LawParams};
use crate::laws::{agarose, bending, hertz, stretching, ForceContext};
use crate::neighbour::NeighbourList;
use crate::passes;
use crate::profile::Clock;
use crate::state::State;
use glam::{DMat3, DVec3};
use linear::{CgScratch, System};
use rayon::prelude::*;

/// The curvature kept along a sliding velocity on a friction law's Coulomb plateau (where it
/// is 0), as a share of the curvature across it: keeps each Newton matrix definite. A Newton
/// model only (the converged velocities do not depend on it): at 1 % a sphere or contact just
/// past its threshold overshoots, the line search halves every sphere's step and contacts
/// cycle across the threshold; 30 % took 0.66× the time to 230 cells (decision 0018).
const PLATEAU_FLOOR: f64 = 0.3;

/// The laws and numerics of the scheme, read from the configuration once per step.
#[derive(Clone, Copy, Debug)]
pub struct Settings {
    pub surface: LawParams,
    /// The surface friction opposes the full velocity (else the horizontal one).
    pub full: bool,
    pub contact: LawParams,
    pub mu: f64,
    pub vertical_drag: f64,
    /// The regulariser η·|v_h|²/2 on every sphere's horizontal velocity.
    pub horizontal_drag: f64,
    /// A jump substep drags only the cells that jump (else every sphere).
    pub local_jump: bool,
    pub dt_min: f64,
    pub dt_max: f64,
    /// The largest displacement of a sphere in one step (µm).
    pub max_displacement: f64,
    pub tolerance: f64,
    pub relative_tolerance: f64,
    pub position_tolerance: f64,
    pub newton_max_iterations: u32,
    pub cg_tolerance: f64,
    pub cg_max_iterations: u32,
}

impl Settings {
    pub fn of(c: &Config) -> Self {
        let (sf, cf, d) = (&c.surface_friction, &c.cell_friction, &c.dynamics);
        Self {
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
            vertical_drag: d.vertical_drag,
            horizontal_drag: d.horizontal_drag,
            local_jump: d.jump_drag == JumpDrag::Local,
            dt_min: d.dt_min,
            dt_max: d.dt_max,
            max_displacement: d.step_displacement * c.sphere_radius(),
            tolerance: d.friction_tolerance,
            relative_tolerance: d.friction_relative_tolerance,
            position_tolerance: d.position_tolerance,
            newton_max_iterations: d.newton_max_iterations,
            cg_tolerance: d.cg_tolerance,
            cg_max_iterations: d.cg_max_iterations,
        }
    }
}

/// The most substeps one quasi-static jump may take (each up to half the neighbour skin).
const MAX_JUMP_SUBSTEPS: u32 = 10_000;
/// The drags a jump substep tries (each ×4 the last) before the step is a failure.
const JUMP_DRAG_TRIES: u32 = 12;
/// The substeps in a row whose lowered drag did not speed them up that end a jump.
const QUIET_SUBSTEPS: u32 = 2;

/// The scheme's name in [`Carried`], and what it carries: the step the next advance tries and
/// the substeps of a jump under way (the warm start is the state's velocities, which the
/// snapshot holds).
const SCHEME: &str = "overdamped";
const NEXT_DT: &str = "next_dt";
const JUMP_SUBSTEPS: &str = "jump_substeps";
const JUMP_DRAG: &str = "jump_drag";
const JUMP_MOVED: &str = "jump_moved";
const JUMP_QUIET: &str = "jump_quiet";
const JUMP_ENDED_DRAG: &str = "jump_ended_drag";

/// The mass-free integrator and its buffers.
#[derive(Clone, Debug, Default)]
pub struct Overdamped {
    /// The force pass's buffers at the start of the step (run with no kick).
    forces: ForceBuffers,
    /// Per sphere: the vertical agarose (and external) force, the inward edge load's
    /// magnitude (0 for a cell inside the colony) and centre, and the glass height under it,
    /// at the start of the step.
    frozen: Vec<DVec3>,
    edge: Vec<(f64, f64, f64)>,
    height: Vec<f64>,
    /// Start-of-step positions, the velocities of the solve (3 per sphere), the gradient, the
    /// Newton step and a trial point.
    x0: Vec<DVec3>,
    /// Scratch of an evaluation of Φ: each sphere's and each touching pair's terms (by runs
    /// of [`PAIR_RUN`] listed pairs) before they are summed.
    terms: Vec<SphereTerms>,
    pair_runs: Vec<Vec<(u32, PairTerms)>>,
    v: Vec<f64>,
    grad: Vec<f64>,
    step: Vec<f64>,
    trial: Vec<f64>,
    trial_grad: Vec<f64>,
    /// The Newton system's right-hand side (−gradient), kept to spare an allocation per
    /// Newton iteration.
    rhs: Vec<f64>,
    system: System,
    trial_system: System,
    /// A point beyond an accepted full Newton step, its gradient and matrix.
    ahead: Vec<f64>,
    ahead_grad: Vec<f64>,
    ahead_system: System,
    cg: CgScratch,
    /// The step the next advance tries (0: not started).
    next_dt: f64,
    /// The drag of the jump substep under way (nN·h/µm; 0: none) and the substeps taken
    /// in a row (a jump that does not end is a failure).
    jump_drag: f64,
    jump_substeps: u32,
    /// Per sphere, the share of the jump drag it feels in a substep (1 or 0; all 1 unless
    /// `dynamics.jump_drag = "local"`). Found afresh for every substep, not carried.
    jump_share: Vec<f64>,
    /// The largest displacement of the last jump substep (µm), and how many substeps in a
    /// row the lowered drag did not speed up.
    jump_moved: f64,
    jump_quiet: u32,
    /// The drag of the substep that ended a jump, until the next step (0: the last step did
    /// not end one): a displacement beyond the bound right after is the same jump going on.
    jump_ended_drag: f64,
    /// The Newton and CG iterations of every solve of the step under way.
    work: Work,
    stats: FrictionStats,
    last: Report,
    failure: Option<String>,
}

/// A sphere's share of Φ and its gradient, before the sums: its own terms (friction and
/// loads; the glass; the edge load's cone), the bond to the next sphere and the bending
/// triplet centred on it; and that bond (unit vector, length).
#[derive(Clone, Copy, Debug, Default)]
struct SphereTerms {
    /// The trial position (read by the sphere's bonds and every listed pair).
    x: DVec3,
    phi: [f64; 5],
    g: DVec3,
    bond: [f64; 4],
}

/// A listed pair's share of Φ (Hertz, friction: `None` where the pair has none), of the
/// first sphere's gradient (the second's is its negative) and its matrix block.
#[derive(Clone, Copy, Debug)]
struct PairTerms {
    hertz: Option<f64>,
    friction: Option<f64>,
    g: DVec3,
    block: DMat3,
}

impl Default for PairTerms {
    // Not derived: glam's default matrix is the identity.
    fn default() -> Self {
        Self {
            hertz: None,
            friction: None,
            g: DVec3::ZERO,
            block: DMat3::ZERO,
        }
    }
}

/// The listed pairs one task of an evaluation of Φ takes (fixed: the sums do not depend on it).
const PAIR_RUN: usize = 1024;

/// Newton and conjugate-gradient iterations and evaluations of Φ, summed.
#[derive(Clone, Copy, Debug, Default)]
struct Work {
    newton: u64,
    cg: u64,
    evaluations: u64,
}

/// A full Newton step is extended while the slope of Φ along it is still below this share of
/// the slope at its start (a quadratic model that fits leaves a slope of 0 there).
const EXTEND_SLOPE: f64 = 0.5;
/// The longest extended step, in Newton steps.
const MAX_EXTENSION: f64 = 1024.0;

/// What one backward-Euler solve did.
#[derive(Clone, Copy, Debug, Default)]
struct Solve {
    report: Report,
    /// The largest speed of the solution (µm/h).
    max_speed: f64,
}

impl Overdamped {
    /// The step the next advance will try (h).
    pub fn next_dt(&self) -> f64 {
        self.next_dt
    }

    /// Φ at velocities `v` (3 per sphere) for a step `dt`, its gradient into `g` and its
    /// Newton matrix into `sys`. The spheres' and cells' terms are found cell by cell and the
    /// pairs' pair by pair, on any number of threads; Φ and the pairs' shares of the gradient
    /// and matrix are then summed on this thread in one fixed order.
    #[allow(clippy::too_many_arguments)]
    fn evaluate_potential(
        &mut self,
        m: &Model,
        nl: &NeighbourList,
        s: &State,
        set: &Settings,
        dt: f64,
        v: &[f64],
        (g, sys): (&mut [f64], &mut System),
    ) -> f64 {
        self.work.evaluations += 1;
        let ex = m.execution;
        let a = m.config.sphere_radius();
        let glass = m.glass;
        let vertical = glass_vertical(m.config);
        let n = s.spheres();
        let vel = |i: usize| DVec3::new(v[3 * i], v[3 * i + 1], v[3 * i + 2]);
        let (mut terms, mut pair_runs) = (
            std::mem::take(&mut self.terms),
            std::mem::take(&mut self.pair_runs),
        );
        sys.reset(&s.first, &s.count, ex);
        terms.resize(n, SphereTerms::default());
        let inv_dt = 1.0 / dt;
        let (zeta, eta, eta_h) = (set.vertical_drag, self.jump_drag, set.horizontal_drag);
        // The surface friction acts in the plane, or in full 3D.
        let plane = if set.full {
            DMat3::IDENTITY
        } else {
            DMat3::from_diagonal(DVec3::new(1.0, 1.0, 0.0))
        };
        let this = &*self;
        // Each cell: its spheres' surface friction, vertical regulariser, frozen loads and
        // glass, then its bonds and bending triplets at the trial positions.
        sys.for_cells(ex, &mut terms, |cells, first, t, mut band| {
            for (k, ti) in t.iter_mut().enumerate() {
                let i = first + k;
                *ti = SphereTerms {
                    x: this.x0[i] + dt * vel(i),
                    ..SphereTerms::default()
                };
            }
            for c in cells {
                let r = s.range(c);
                for i in r.clone() {
                    let vi = vel(i);
                    let xi = t[i - first].x;
                    let vh = if set.full {
                        vi
                    } else {
                        DVec3::new(vi.x, vi.y, 0.0)
                    };
                    let law = Dissipation::of(&set.surface, this.forces.friction_cap[i])
                        .expect("the configuration admits only laws with a dissipation potential");
                    let (psi, w) = law.at(vh.length());
                    let (gap, normal) = if vertical {
                        (xi.z - a - this.height[i], DVec3::Z)
                    } else {
                        let (hx, hy) = glass.slope(xi.x, xi.y);
                        (glass.gap(xi.x, xi.y, xi.z), DVec3::new(-hx, -hy, 1.0))
                    };
                    let (f_edge, cx, cy) = this.edge[i];
                    let cone = (f_edge > 0.0)
                        .then(|| agarose::edge_potential(f_edge, xi.x - cx, xi.y - cy));
                    let ti = &mut t[i - first];
                    let eta = if eta > 0.0 {
                        eta * this.jump_share[i]
                    } else {
                        0.0
                    };
                    ti.phi[0] = psi
                        + 0.5 * zeta * vi.z * vi.z
                        + 0.5 * eta * vi.length_squared()
                        + 0.5 * eta_h * (vi.x * vi.x + vi.y * vi.y)
                        - this.frozen[i].dot(vi);
                    ti.phi[1] = glass.energy(gap) * inv_dt;
                    let mut gi =
                        w * vh + DVec3::new(eta_h * vi.x, eta_h * vi.y, zeta * vi.z) + eta * vi
                            - this.frozen[i]
                            - glass.force(gap) * normal;
                    if let Some((u, grad, hess)) = cone {
                        ti.phi[2] = u * inv_dt;
                        gi += grad;
                        band.add_block(i, i, &(dt * hess));
                    }
                    ti.g += gi;
                    band.add_block(i, i, &law.hessian(vh, plane, PLATEAU_FLOOR));
                    band.add_diagonal(i, DVec3::new(eta + eta_h, eta + eta_h, zeta + eta));
                    let k = glass.stiffness(gap);
                    if k > 0.0 {
                        band.add_block(i, i, &(dt * k * stretching::outer(normal, normal)));
                    }
                }
                // The rest length at the end of the step, where the forces balance.
                let (s0, ks, kappa) =
                    this.forces.cell_loads[c].grown(dt * s.growth_rate[c], r.len());
                // Each bond once (each is read by two bending triplets and itself).
                for b in r.start..r.end - 1 {
                    let d = t[b + 1 - first].x - t[b - first].x;
                    let bd = stretching::bond_of(d.x, d.y, d.z);
                    t[b - first].bond = bd;
                    t[b - first].phi[3] = stretching::energy(bd[3], ks, s0) * inv_dt;
                    let pull = stretching::pull(bd, ks, s0);
                    t[b - first].g -= pull;
                    t[b + 1 - first].g += pull;
                    let h = dt * stretching::hessian(bd, ks, s0);
                    band.add_block(b, b, &h);
                    band.add_block(b + 1, b + 1, &h);
                    band.add_block(b + 1, b, &(-h));
                }
                for j in r.start + 1..r.end - 1 {
                    let (u, w) = (t[j - 1 - first].bond, t[j - first].bond);
                    let cos = u[0] * w[0] + u[1] * w[1] + u[2] * w[2];
                    t[j - first].phi[4] = kappa * (1.0 - cos) * inv_dt;
                    let f = bending::triplet_forces_from_bonds(u, w, kappa);
                    let h = bending::triplet_gauss_newton(u, w, kappa);
                    for p in 0..3 {
                        t[j - 1 + p - first].g -= f[p];
                        for q in 0..=p {
                            band.add_block(j - 1 + p, j - 1 + q, &(dt * h[p][q]));
                        }
                    }
                }
            }
        });
        // Each listed pair: Hertz at the trial positions, the cell–cell friction of the
        // contacts at the start of the step.
        let two_a = 2.0 * a;
        // Beyond this squared distance a pair surely does not touch (no square root then).
        let apart = two_a * two_a * (1.0 + 1e-9);
        let pre = hertz::prefactor(m.cell_e_star, a);
        let pos = |i: usize| terms[i].x;
        let term = |p: usize| -> Option<PairTerms> {
            let (i, j) = nl.pair(p);
            let (i, j) = (i as usize, j as usize);
            let d = pos(i) - pos(j);
            let r2 = d.dot(d);
            let [nx, ny, nz, fn0] = this.forces.pair_nf[p];
            let friction = fn0 > 0.0 && set.mu > 0.0;
            let mut t = PairTerms::default();
            if r2 > apart && !friction {
                return None;
            }
            let r = r2.sqrt();
            let overlap = two_a - r;
            if overlap > 0.0 && r > 0.0 {
                let nrm = d / r;
                t.hertz = Some(hertz::energy_of(pre, overlap) * inv_dt);
                t.g -= hertz::magnitude(pre, overlap) * nrm;
                t.block += dt * hertz::stiffness(pre, overlap) * stretching::outer(nrm, nrm);
            }
            if friction {
                let n0 = DVec3::new(nx, ny, nz);
                let dv = vel(i) - vel(j);
                let vt = dv - dv.dot(n0) * n0;
                let law = Dissipation::of(&set.contact, set.mu * fn0)
                    .expect("the configuration admits only laws with a dissipation potential");
                let (psi, w) = law.at(vt.length());
                t.friction = Some(psi);
                t.g += w * vt;
                let plane = DMat3::IDENTITY - stretching::outer(n0, n0);
                t.block += law.hessian(vt, plane, PLATEAU_FLOOR);
            }
            (t.hertz.is_some() || t.friction.is_some()).then_some(t)
        };
        // The pairs in fixed runs (whatever the threads), each keeping only its touching ones.
        let pairs = nl.pairs();
        let runs = pairs.div_ceil(PAIR_RUN);
        if pair_runs.len() < runs {
            pair_runs.resize_with(runs, Vec::new);
        }
        let fill = |(k, out): (usize, &mut Vec<(u32, PairTerms)>)| {
            out.clear();
            for p in k * PAIR_RUN..((k + 1) * PAIR_RUN).min(pairs) {
                if let Some(t) = term(p) {
                    out.push((p as u32, t));
                }
            }
        };
        if ex.serial(pairs) {
            pair_runs[..runs].iter_mut().enumerate().for_each(fill);
        } else {
            pair_runs[..runs].par_iter_mut().enumerate().for_each(fill);
        }
        // The sums, in the order of the spheres, the cells' bonds and triplets, the pairs.
        let mut phi = 0.0;
        for (i, t) in terms.iter().enumerate() {
            phi += t.phi[0];
            phi += t.phi[1];
            if self.edge[i].0 > 0.0 {
                phi += t.phi[2];
            }
            // The first term of each gradient (`g` is not zeroed first: 0 + x = x for every
            // sum of terms that started at +0).
            g[3 * i..3 * i + 3].copy_from_slice(&t.g.to_array());
        }
        for c in 0..s.cells() {
            let r = s.range(c);
            for b in r.start..r.end - 1 {
                phi += terms[b].phi[3];
            }
            for j in r.start + 1..r.end - 1 {
                phi += terms[j].phi[4];
            }
        }
        for &(p, t) in pair_runs[..runs].iter().flatten() {
            if let Some(e) = t.hertz {
                phi += e;
            }
            if let Some(psi) = t.friction {
                phi += psi;
            }
            if t.block != DMat3::ZERO {
                let (i, j) = nl.pair(p as usize);
                let (i, j) = (i as usize, j as usize);
                add3(g, i, t.g);
                add3(g, j, -t.g);
                sys.add_coupling(i, j, t.block);
            }
        }
        (self.terms, self.pair_runs) = (terms, pair_runs);
        phi
    }

    /// One backward-Euler solve for the step `dt`, from the velocities in `self.v`.
    fn solve(
        &mut self,
        m: &Model,
        nl: &NeighbourList,
        s: &State,
        set: &Settings,
        dt: f64,
    ) -> Solve {
        let n3 = 3 * s.spheres();
        for b in [
            &mut self.grad,
            &mut self.step,
            &mut self.trial,
            &mut self.trial_grad,
        ] {
            b.clear();
            b.resize(n3, 0.0);
        }
        let mut out = Solve::default();
        let mut phi = self.evaluate_at_own_velocities(m, nl, s, set, dt);
        let (mut grad, mut sys) = (
            std::mem::take(&mut self.grad),
            std::mem::take(&mut self.system),
        );
        let mut converged = false;
        let mut residual = f64::INFINITY;
        let mut iterations = 0;
        // Inexact Newton (Eisenstat–Walker, choice 2): the inner tolerance follows the
        // gradient's decrease, loose far from the solution, down to `cg_tolerance` near it.
        let norm = |g: &[f64]| g.iter().map(|x| x * x).sum::<f64>().sqrt();
        let mut forcing = 0.1f64.max(set.cg_tolerance);
        let mut last_norm = norm(&grad);
        while iterations < set.newton_max_iterations {
            iterations += 1;
            sys.factor(m.execution);
            let mut rhs = std::mem::take(&mut self.rhs);
            rhs.clear();
            rhs.extend(grad.iter().map(|g| -g));
            let mut step = std::mem::take(&mut self.step);
            let cg = linear::solve(
                m.execution,
                &sys,
                &rhs,
                &mut step,
                forcing,
                set.cg_max_iterations,
                &mut self.cg,
            );
            self.rhs = rhs;
            self.work.cg += cg.iterations as u64;
            let slope: f64 = grad.iter().zip(&step).map(|(g, d)| g * d).sum();
            // Backtracking on Φ (Armijo); the trial point's gradient and matrix are kept
            // for the next iteration when it is accepted.
            let mut alpha = 1.0;
            let ctx = (m, nl, s, set, dt);
            let mut trial = std::mem::take(&mut self.trial);
            let mut tgrad = std::mem::take(&mut self.trial_grad);
            let mut tsys = std::mem::take(&mut self.trial_system);
            let mut accepted;
            loop {
                let phi_t =
                    self.evaluate_along(ctx, alpha, &step, (&mut trial, &mut tgrad, &mut tsys));
                accepted = phi_t <= phi + 1e-4 * alpha * slope;
                if accepted || alpha < 1e-4 || slope >= 0.0 {
                    phi = phi_t;
                    break;
                }
                alpha *= 0.5;
            }
            // A full step that leaves Φ still falling steeply along it was too short: the
            // floored plateau curvature holds back a sphere or cell sliding to a far balance
            // (ten-odd Newton iterations creeping up its speed). The step is then extended,
            // doubling while Φ keeps falling (Armijo from the last point).
            if accepted && alpha == 1.0 && slope < 0.0 {
                let mut ahead = std::mem::take(&mut self.ahead);
                let mut agrad = std::mem::take(&mut self.ahead_grad);
                let mut asys = std::mem::take(&mut self.ahead_system);
                let mut slope_here: f64 = tgrad.iter().zip(&step).map(|(g, d)| g * d).sum();
                while slope_here < EXTEND_SLOPE * slope && alpha < MAX_EXTENSION {
                    let next = 2.0 * alpha;
                    let phi_a =
                        self.evaluate_along(ctx, next, &step, (&mut ahead, &mut agrad, &mut asys));
                    if phi_a > phi + 1e-4 * (next - alpha) * slope_here {
                        break;
                    }
                    alpha = next;
                    phi = phi_a;
                    std::mem::swap(&mut trial, &mut ahead);
                    std::mem::swap(&mut tgrad, &mut agrad);
                    std::mem::swap(&mut tsys, &mut asys);
                    slope_here = tgrad.iter().zip(&step).map(|(g, d)| g * d).sum();
                }
                (self.ahead, self.ahead_grad, self.ahead_system) = (ahead, agrad, asys);
            }
            // The largest velocity change of this iteration against the tolerance.
            residual = 0.0;
            let mut within = true;
            for i in 0..s.spheres() {
                let dv = alpha * DVec3::new(step[3 * i], step[3 * i + 1], step[3 * i + 2]).length();
                let vi = DVec3::new(trial[3 * i], trial[3 * i + 1], trial[3 * i + 2]).length();
                residual = f64::max(residual, dv);
                within &=
                    dv <= set.tolerance + set.relative_tolerance * vi + set.position_tolerance / dt;
            }
            std::mem::swap(&mut self.v, &mut trial);
            std::mem::swap(&mut grad, &mut tgrad);
            let now = norm(&grad);
            forcing = (0.9 * (now / last_norm).powi(2)).clamp(set.cg_tolerance, 0.1);
            last_norm = now;
            std::mem::swap(&mut sys, &mut tsys);
            self.trial = trial;
            self.trial_grad = tgrad;
            self.trial_system = tsys;
            self.step = step;
            if within {
                converged = true;
                break;
            }
        }
        self.grad = grad;
        self.system = sys;
        self.work.newton += iterations as u64;
        let (mut contacts, mut stuck) = (0, 0);
        for p in 0..nl.pairs() {
            let [nx, ny, nz, fn0] = self.forces.pair_nf[p];
            if fn0 <= 0.0 {
                continue;
            }
            contacts += 1;
            let (i, j) = nl.pair(p);
            let (i, j) = (i as usize, j as usize);
            let n0 = DVec3::new(nx, ny, nz);
            let dv = DVec3::new(
                self.v[3 * i] - self.v[3 * j],
                self.v[3 * i + 1] - self.v[3 * j + 1],
                self.v[3 * i + 2] - self.v[3 * j + 2],
            );
            let vt = (dv - dv.dot(n0) * n0).length();
            if let Some(law) = Dissipation::of(&set.contact, set.mu * fn0) {
                stuck += (vt <= law.threshold) as usize;
            }
        }
        out.max_speed = (0..s.spheres())
            .map(|i| DVec3::new(self.v[3 * i], self.v[3 * i + 1], self.v[3 * i + 2]).length())
            .fold(0.0, f64::max);
        out.report = Report {
            sweeps: iterations,
            residual,
            contacts,
            stuck,
            converged,
        };
        out
    }

    /// Φ at the point `v + alpha·step` of the solve (written into `point`), with its gradient
    /// and Newton matrix.
    fn evaluate_along(
        &mut self,
        (m, nl, s, set, dt): (&Model, &NeighbourList, &State, &Settings, f64),
        alpha: f64,
        step: &[f64],
        (point, grad, sys): (&mut Vec<f64>, &mut Vec<f64>, &mut System),
    ) -> f64 {
        point.clear();
        point.extend(self.v.iter().zip(step).map(|(v, d)| v + alpha * d));
        grad.resize(point.len(), 0.0);
        self.evaluate_potential(m, nl, s, set, dt, point, (grad, sys))
    }

    /// The largest distance of a sphere at the end of a step `dt` with the velocities of the
    /// solve from `refs`, the positions at the last neighbour build.
    fn farthest(&self, refs: [&[f64]; 3], dt: f64) -> f64 {
        let mut most = 0.0f64;
        for (i, x0) in self.x0.iter().enumerate() {
            let d = if i < refs[0].len() {
                let x = *x0 + dt * DVec3::new(self.v[3 * i], self.v[3 * i + 1], self.v[3 * i + 2]);
                (x - DVec3::new(refs[0][i], refs[1][i], refs[2][i])).length()
            } else {
                f64::INFINITY
            };
            most = most.max(d);
        }
        most
    }

    /// One substep of a quasi-static jump: the step `dt` with an added isotropic drag η on
    /// every sphere (or on the cells that jump, [`Self::mark_jumping`]), Φ + η·|v|²/2 (a
    /// proximal step along the jump's viscous path, so the jump follows the vanishing-viscosity
    /// path of the rate-independent friction, not the straight line to a far minimum). η starts
    /// from the force imbalance at rest (so that the largest displacement is about `reach`/2),
    /// or half the last substep's, and rises ×4 until the solve converges within `reach`
    /// (a cell the drag does not hold that moved beyond the step bound is dragged first, then
    /// every sphere, at the same η). `known`: the velocities in `self.v` are a converged solve's. Returns the solve
    /// and its CG iterations, or why no substep could be taken.
    #[allow(clippy::too_many_arguments)]
    fn jump_substep(
        &mut self,
        m: &Model,
        nl: &NeighbourList,
        s: &State,
        set: &Settings,
        dt: f64,
        refs: [&[f64]; 3],
        reach: f64,
        last_drag: f64,
        known: bool,
    ) -> Result<Solve, (Solve, String)> {
        // A drag-limited substep moves ∝ 1/η: aim the next one at half the reach, lowering η
        // by 2 to 16 per substep (so that a drag no longer limiting anything shows).
        let going_on = last_drag > 0.0;
        // Before the drag at rest is found (it sets the velocities to 0). An unconverged
        // solve's velocities say nothing of which cells jump: every sphere is dragged then,
        // and the substep is solved again with the cells its result shows jumping.
        self.mark_jumping(s, set, dt, known);
        let mut provisional = set.local_jump && !known;
        let mut drag = if going_on {
            let aim = (self.jump_moved / (0.5 * reach)).clamp(1.0 / 16.0, 0.5);
            aim * last_drag
        } else {
            self.jump_quiet = 0;
            self.drag_at_rest(m, nl, s, set, dt, reach)
        };
        self.jump_substeps += 1;
        let mut last = Solve::default();
        let mut attempt = 0;
        while attempt < JUMP_DRAG_TRIES {
            self.jump_drag = drag;
            self.warm_start(s);
            let r = self.solve(m, nl, s, set, dt);
            last = r;
            let within = r.report.converged && self.farthest(refs, dt) <= reach;
            // A cell that the drag does not hold and that moved beyond the step bound in a
            // substep that failed is jumping too: it is dragged, at the same drag.
            if !within && self.more_jumping(s, set, dt) {
                continue;
            }
            // A solve that does not converge whatever the jumping cells' drag (half the tries
            // spent) is the undragged cells' (a slide's onset): every sphere is dragged then,
            // as with the global drag.
            if !within
                && !r.report.converged
                && attempt + 1 >= JUMP_DRAG_TRIES / 2
                && set.local_jump
                && self.jump_share.contains(&0.0)
            {
                self.jump_share.fill(1.0);
                continue;
            }
            if within && std::mem::take(&mut provisional) {
                self.mark_jumping(s, set, dt, true);
                if self.jump_share.contains(&0.0) {
                    continue;
                }
            }
            if within {
                // The jump has ended when, in two substeps in a row, lowering the drag r-fold
                // no longer sped it up (drag-limited motion would grow r-fold; √r splits the
                // two) and the substep moved less than a plain step may. (One such substep
                // ended many jumps early: the next plain step found them again at a shorter
                // step, down to dt_min.)
                let moved = dt * r.max_speed;
                let lowered = last_drag / drag;
                let quiet = going_on
                    && lowered >= 2.0
                    && moved <= set.max_displacement
                    && moved <= lowered.sqrt() * self.jump_moved;
                self.jump_quiet = if quiet { self.jump_quiet + 1 } else { 0 };
                if self.jump_quiet >= QUIET_SUBSTEPS {
                    self.jump_ended_drag = drag;
                    self.jump_drag = 0.0;
                    self.jump_quiet = 0;
                }
                self.jump_moved = moved;
                if self.jump_substeps > MAX_JUMP_SUBSTEPS {
                    return Err((r, format!(
                        "a quasi-static jump went on for {MAX_JUMP_SUBSTEPS} substeps of up to dynamics.neighbour_skin/2 = {reach:.3e} µm each without reaching a balance (the forces exceed the friction caps with nothing to stop them)"
                    )));
                }
                return Ok(r);
            }
            // A lowered drag that fails may have fallen far below any that limits the motion
            // (lowered substep after substep): half-way through the tries it is raised to at
            // least the drag at rest (at once, it would alternate with the next lowering).
            drag = if going_on && attempt + 1 == JUMP_DRAG_TRIES / 2 {
                (4.0 * drag).max(self.drag_at_rest(m, nl, s, set, dt, reach))
            } else {
                4.0 * drag
            };
            attempt += 1;
        }
        Err((last, format!(
            "a quasi-static jump's substep did not converge within dynamics.neighbour_skin/2 = {reach:.3e} µm of the neighbour list's positions even with a drag of {drag:.3e} nN·h/µm (last velocity change {:.3e} µm/h against the tolerance {} + {}·|v|, {} Newton iterations at dt = {dt:.3e} h)",
            last.report.residual, set.tolerance, set.relative_tolerance, last.report.sweeps
        )))
    }

    /// Which spheres the jump's substep drags (`jump_share`), from the velocities in `self.v`
    /// (the solve at `dt` where the jump showed, or the last substep's; `known`: they are a
    /// converged solve's): with a local jump drag and known velocities, every sphere of each
    /// cell that has a sphere moving beyond the step bound in `dt` (every sphere if none
    /// does); else every sphere.
    fn mark_jumping(&mut self, s: &State, set: &Settings, dt: f64, known: bool) {
        let n = s.spheres();
        let local = set.local_jump && known;
        self.jump_share.clear();
        self.jump_share.resize(n, if local { 0.0 } else { 1.0 });
        if local && !self.more_jumping(s, set, dt) {
            self.jump_share.fill(1.0);
        }
    }

    /// Marks in `jump_share` every sphere of each cell not yet dragged that has a sphere
    /// moving beyond the step bound at the velocities in `self.v`; whether any was.
    fn more_jumping(&mut self, s: &State, set: &Settings, dt: f64) -> bool {
        if !set.local_jump {
            return false;
        }
        let mut any = false;
        for c in 0..s.cells() {
            let r = s.range(c);
            if self.jump_share[r.start] > 0.0 {
                continue;
            }
            let jumps = r.clone().any(|i| {
                let v = DVec3::new(self.v[3 * i], self.v[3 * i + 1], self.v[3 * i + 2]);
                dt * v.length() > set.max_displacement
            });
            if jumps {
                self.jump_share[r].fill(1.0);
                any = true;
            }
        }
        any
    }

    /// The drag that would hold every sphere within about `reach`/2 of its place for the step
    /// `dt` under the force imbalance at rest (the largest gradient of Φ at v = 0).
    fn drag_at_rest(
        &mut self,
        m: &Model,
        nl: &NeighbourList,
        s: &State,
        set: &Settings,
        dt: f64,
        reach: f64,
    ) -> f64 {
        let n3 = 3 * s.spheres();
        // The added drag adds nothing at v = 0.
        self.v.clear();
        self.v.resize(n3, 0.0);
        self.grad.clear();
        self.grad.resize(n3, 0.0);
        self.evaluate_at_own_velocities(m, nl, s, set, dt);
        let g = &self.grad;
        let imbalance = (0..s.spheres())
            .map(|i| DVec3::new(g[3 * i], g[3 * i + 1], g[3 * i + 2]).length())
            .fold(0.0, f64::max);
        (2.0 * dt * imbalance / reach).max(f64::MIN_POSITIVE)
    }

    /// Φ at the velocities in `self.v`, its gradient into `self.grad` (sized 3 per sphere)
    /// and its Newton matrix into `self.system`.
    fn evaluate_at_own_velocities(
        &mut self,
        m: &Model,
        nl: &NeighbourList,
        s: &State,
        set: &Settings,
        dt: f64,
    ) -> f64 {
        let (v, mut g, mut sys) = (
            std::mem::take(&mut self.v),
            std::mem::take(&mut self.grad),
            std::mem::take(&mut self.system),
        );
        let phi = self.evaluate_potential(m, nl, s, set, dt, &v, (&mut g, &mut sys));
        (self.v, self.grad, self.system) = (v, g, sys);
        phi
    }

    fn warm_start(&mut self, s: &State) {
        let n = s.spheres();
        self.v.clear();
        self.v.reserve(3 * n);
        for i in 0..n {
            self.v.extend_from_slice(&[s.vx[i], s.vy[i], s.vz[i]]);
        }
    }
}

/// The one finite real ≥ 0 (a `what`) of the carried array `name`; `absent` if it may be missing.
fn one_real(c: &Carried, name: &str, what: &str, absent: Option<f64>) -> Result<f64, String> {
    match (c.reals.get(name).map(|v| v.as_slice()), absent) {
        (Some(&[x]), _) if x.is_finite() && x >= 0.0 => Ok(x),
        (None, Some(x)) => Ok(x),
        (None, None) => Err(format!("the integrator array `{name}` is missing")),
        (Some(v), _) => Err(format!(
            "the integrator array `{name}` must hold one {what} ≥ 0, not {v:?}"
        )),
    }
}

/// The one count of the carried array `name`; `absent` if it may be missing.
fn one_count(c: &Carried, name: &str, absent: Option<u32>) -> Result<u32, String> {
    match (c.indices.get(name).map(|v| v.as_slice()), absent) {
        (Some(&[n]), _) => Ok(n),
        (None, Some(n)) => Ok(n),
        (None, None) => Err(format!("the integrator array `{name}` is missing")),
        (Some(v), _) => Err(format!(
            "the integrator array `{name}` must hold one count, not {v:?}"
        )),
    }
}

/// Whether the glass force acts along +z only (the gap then uses the glass height under the
/// sphere at the start of the step, so that the force is a potential's within the step).
fn glass_vertical(c: &Config) -> bool {
    c.glass.force == GlassForce::Vertical
}

#[inline]
fn add3(g: &mut [f64], i: usize, v: DVec3) {
    g[3 * i] += v.x;
    g[3 * i + 1] += v.y;
    g[3 * i + 2] += v.z;
}

impl Integrator for Overdamped {
    fn evaluate(&mut self, m: &Model, c: &Colony, s: &mut State, clock: &mut Clock) -> f64 {
        // No mass: the pass's kick is not used.
        let gap = self.forces.evaluate(m, c, s, clock, 0.0);
        let a = m.config.sphere_radius();
        // The loads that stay fixed within the step.
        let ctx = ForceContext {
            state: s,
            neighbours: c.neighbours,
            geometry: c.geometry,
            cells: &self.forces.cell_loads,
            radius: a,
            depth: m.config.cell.diameter,
            agarose_modulus: m.loading_modulus,
            cell_e_star: m.cell_e_star,
        };
        let n = s.spheres();
        self.frozen.clear();
        self.edge.clear();
        self.height.clear();
        self.x0.clear();
        let g = c.geometry;
        for i in 0..n {
            let load = agarose::sphere_load(i, &ctx);
            let mut f = DVec3::new(0.0, 0.0, -load);
            if let Some(ext) = m.external {
                f += DVec3::from_array(ext[i]);
            }
            self.frozen.push(f);
            let cell = s.owner[i] as usize;
            let disk = g.disk_of(g.cell_disk[cell]);
            let f_edge = if g.peripheral[cell] {
                self.forces.cell_loads[cell].edge_load
            } else {
                0.0
            };
            self.edge.push((f_edge, disk.cx, disk.cy));
            self.height.push(m.glass.height(s.x[i], s.y[i]));
            self.x0.push(s.position(i));
        }
        clock.lap(2);
        gap
    }

    fn advance(&mut self, m: &Model, c: &Colony, s: &mut State, clock: &mut Clock) -> Motion {
        let set = Settings::of(m.config);
        let mut dt = if self.next_dt > 0.0 {
            self.next_dt
        } else {
            set.dt_min
        }
        .clamp(set.dt_min, set.dt_max);
        let first_dt = dt;
        let mut rejected = 0u64;
        self.work = Work::default();
        let mut previous: Option<(f64, f64)> = None;
        let refs = c.neighbours.reference_positions();
        // No sphere may end a step beyond skin/2 of where the neighbour list was built: no
        // contact is then missed within the step.
        let reach = 0.5 * m.config.dynamics.neighbour_skin;
        let last_drag = std::mem::take(&mut self.jump_drag);
        let ended_drag = std::mem::take(&mut self.jump_ended_drag);
        let mut jump;
        let mut substep = false;
        let result = loop {
            // A jump under way goes on in substeps at the step it started with.
            let go_on = last_drag > 0.0;
            // A jump going on starts from the last substep's velocities (the state's, carried
            // through any division); a plain solve is warm-started from them.
            self.warm_start(s);
            let r = if go_on {
                Solve::default()
            } else {
                self.solve(m, c.neighbours, s, &set, dt)
            };
            let displacement = dt * r.max_speed;
            // A quasi-static jump: where the elastic forces exceed the friction's Coulomb
            // caps, the massless spheres slide to a new balance at once, by a displacement
            // that a shorter step no longer shrinks (smooth motion shrinks with dt).
            // At the smallest step, a converged displacement beyond the bound is taken as
            // a jump too (there is no shorter step to compare it with).
            jump = r.report.converged
                && (previous.is_some_and(|(d0, f)| displacement > 0.5 * (1.0 + f) * d0)
                    || (dt <= set.dt_min && displacement > set.max_displacement));
            let ok = r.report.converged && (displacement <= set.max_displacement || jump);
            if ok && (!jump || self.farthest(refs, dt) <= reach) {
                self.jump_substeps = 0;
                break r;
            }
            // An unconverged solve whose iterate moves a sphere by twice the bound is a jump
            // too (a slide the friction caps cannot hold; a shorter step would not end it).
            let sliding = !r.report.converged && displacement > 2.0 * set.max_displacement;
            // Right after a jump ended, a plain step beyond the bound is that jump going on
            // (its end was premature): its substeps resume at this step and drag, rather than
            // showing it again by a tenfold shorter step, and again, down to dt_min.
            let resumed = ended_drag > 0.0
                && rejected == 0
                && (sliding || (r.report.converged && displacement > set.max_displacement));
            if go_on || ok || sliding || resumed || dt <= set.dt_min {
                // A jump beyond the list's reach, or a slide Newton cannot finish at dt_min:
                // the jump is taken in substeps along its viscous path.
                jump = true;
                substep = true;
                let from = if resumed { ended_drag } else { last_drag };
                // The velocities are the last substep's, or this step's converged solve's.
                let known = go_on || r.report.converged;
                match self.jump_substep(m, c.neighbours, s, &set, dt, refs, reach, from, known) {
                    Ok(r) => break r,
                    Err((r, why)) => {
                        self.failure = Some(why);
                        break r;
                    }
                }
            }
            rejected += 1;
            let shrink = if r.report.converged {
                (0.9 * set.max_displacement / displacement).clamp(0.1, 0.5)
            } else {
                0.5
            };
            previous = r.report.converged.then_some((displacement, shrink));
            dt = (dt * shrink).max(set.dt_min);
        };
        self.stats.jumps += jump as u64;
        for i in 0..s.spheres() {
            s.vx[i] = self.v[3 * i];
            s.vy[i] = self.v[3 * i + 1];
            s.vz[i] = self.v[3 * i + 2];
        }
        clock.lap(3);
        let (speed2, displacement2) = passes::drift::drift(m.execution, s, refs, dt);
        clock.lap(4);
        let displacement = dt * result.max_speed;
        let grow = if displacement > 0.0 {
            (0.9 * set.max_displacement / displacement).min(2.0)
        } else {
            2.0
        };
        // A jump under way goes on at the step it started with. A jump's displacement says
        // nothing of the smooth motion's speed: after one the step tried first is tried again.
        self.next_dt = if self.jump_drag > 0.0 {
            dt
        } else if jump {
            first_dt.max(dt * grow).clamp(set.dt_min, set.dt_max)
        } else {
            (dt * grow).clamp(set.dt_min, set.dt_max)
        };
        self.stats.add(&result.report);
        let work = std::mem::take(&mut self.work);
        self.stats.inner_iterations += work.cg;
        self.stats.evaluations += work.evaluations;
        self.stats.discarded_sweeps += work.newton - result.report.sweeps as u64;
        self.stats.rejected_steps += rejected;
        self.stats.simulated_h += dt;
        if substep {
            // The substep's drag: still the jump's if it goes on, else the one that ended it
            // (both were taken at the start of the step).
            let drag = self.jump_drag.max(self.jump_ended_drag);
            self.stats.substep_h += dt;
            self.stats.largest_jump_drag = self.stats.largest_jump_drag.max(drag);
        }
        self.last = result.report;
        Motion {
            speed2,
            // The next step may move a sphere by up to the displacement bound more: report the
            // displacement it may reach, so the neighbour list is rebuilt before a contact
            // can be missed within a step (and after a jump substep, so that the next one
            // has the whole skin).
            displacement2: if substep {
                f64::INFINITY
            } else {
                (displacement2.sqrt() + set.max_displacement).powi(2)
            },
            dt,
        }
    }

    fn resize(&mut self, spheres: usize, cells: usize) {
        self.forces.resize(spheres, cells);
    }

    fn reset(&mut self) {
        self.next_dt = 0.0;
        self.jump_drag = 0.0;
        self.jump_substeps = 0;
        self.jump_moved = 0.0;
        self.jump_quiet = 0;
        self.jump_ended_drag = 0.0;
        self.failure = None;
    }

    fn before_rebuild(&mut self, _nl: &NeighbourList) {}

    fn after_rebuild(&mut self, nl: &NeighbourList) {
        self.forces.pair_nf.resize(nl.pairs(), [0.0; 4]);
    }

    fn remap_spheres(&mut self, _map: &[u32]) {
        // Nothing carried per sphere: the warm start is the state's velocities.
    }

    fn forces(&self) -> &ForceBuffers {
        &self.forces
    }

    fn friction_stats(&self) -> &FrictionStats {
        &self.stats
    }

    fn reset_friction_stats(&mut self) {
        self.stats = FrictionStats::default();
    }

    fn last_friction(&self) -> Report {
        self.last
    }

    fn solver_failure(&self) -> Option<String> {
        self.failure.clone()
    }

    fn carried(&self) -> Carried {
        let mut c = Carried {
            scheme: SCHEME.into(),
            friction_stats: self.stats,
            last_friction: self.last,
            ..Carried::default()
        };
        c.reals.insert(NEXT_DT.into(), vec![self.next_dt]);
        c.reals.insert(JUMP_DRAG.into(), vec![self.jump_drag]);
        c.reals.insert(JUMP_MOVED.into(), vec![self.jump_moved]);
        c.reals
            .insert(JUMP_ENDED_DRAG.into(), vec![self.jump_ended_drag]);
        c.indices
            .insert(JUMP_SUBSTEPS.into(), vec![self.jump_substeps]);
        c.indices.insert(JUMP_QUIET.into(), vec![self.jump_quiet]);
        c
    }

    fn restore_carried(&mut self, c: &Carried, nl: &NeighbourList) -> Result<(), String> {
        // Filled whole by every evaluation; sized for the restored list.
        self.forces.pair_nf.resize(nl.pairs(), [0.0; 4]);
        c.check(
            SCHEME,
            &[NEXT_DT, JUMP_DRAG, JUMP_MOVED, JUMP_ENDED_DRAG],
            &[JUMP_SUBSTEPS, JUMP_QUIET],
        )?;
        self.next_dt = one_real(c, NEXT_DT, "step", None)?;
        self.jump_drag = one_real(c, JUMP_DRAG, "drag", None)?;
        // These three are absent from checkpoints written before they were carried: the next
        // substep then lowers the drag by the most it may, and needs two quiet substeps; a
        // jump that had just ended is found again as a new one.
        self.jump_moved = one_real(c, JUMP_MOVED, "displacement", Some(0.0))?;
        self.jump_quiet = one_count(c, JUMP_QUIET, Some(0))?;
        self.jump_ended_drag = one_real(c, JUMP_ENDED_DRAG, "drag", Some(0.0))?;
        self.jump_substeps = one_count(c, JUMP_SUBSTEPS, None)?;
        self.stats = c.friction_stats;
        self.last = c.last_friction;
        self.failure = None;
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

    /// What a checkpoint carries comes back; the arrays added later may be missing (older
    /// checkpoints), the others may not; a bad value is refused with the array's name.
    #[test]
    fn the_carried_state_restores_and_bad_arrays_are_named() {
        let nl = NeighbourList::new(1.0, 0.2);
        let mut a = Overdamped {
            next_dt: 1e-3,
            jump_drag: 2e-4,
            jump_moved: 0.03,
            jump_quiet: 1,
            jump_substeps: 7,
            jump_ended_drag: 5e-3,
            ..Overdamped::default()
        };
        let carried = a.carried();
        let mut b = Overdamped::default();
        b.restore_carried(&carried, &nl).unwrap();
        assert_eq!(
            (
                b.next_dt,
                b.jump_drag,
                b.jump_moved,
                b.jump_quiet,
                b.jump_substeps,
                b.jump_ended_drag
            ),
            (1e-3, 2e-4, 0.03, 1, 7, 5e-3)
        );
        let mut older = carried.clone();
        older.reals.remove(JUMP_MOVED);
        older.indices.remove(JUMP_QUIET);
        older.reals.remove(JUMP_ENDED_DRAG);
        b.restore_carried(&older, &nl).unwrap();
        assert_eq!(
            (b.jump_moved, b.jump_quiet, b.jump_ended_drag, b.jump_drag),
            (0.0, 0, 0.0, 2e-4)
        );
        let mut missing = carried.clone();
        missing.reals.remove(NEXT_DT);
        let e = b.restore_carried(&missing, &nl).unwrap_err();
        assert!(e.contains(NEXT_DT) && e.contains("missing"), "{e}");
        let mut bad = carried.clone();
        bad.reals.insert(JUMP_DRAG.into(), vec![-1.0]);
        let e = b.restore_carried(&bad, &nl).unwrap_err();
        assert!(e.contains(JUMP_DRAG) && e.contains("≥ 0"), "{e}");
        let mut two = carried;
        two.indices.insert(JUMP_SUBSTEPS.into(), vec![1, 2]);
        let e = b.restore_carried(&two, &nl).unwrap_err();
        assert!(e.contains(JUMP_SUBSTEPS) && e.contains("one count"), "{e}");
        a.reset();
        assert_eq!(
            (a.jump_moved, a.jump_quiet, a.jump_ended_drag),
            (0.0, 0, 0.0)
        );
    }
}
