//! One colony run: the system (config, state), the integrator step, growth events, the colony
//! geometry schedule and the observers. The step is
//! 1. neighbour list refresh when stale,
//! 2. Hertz once per pair of the half list,
//! 3. the force pass cell by cell: the cell's loads (rest spacing, stiffnesses, a_cell, agarose
//!    edge load), per block of 16 spheres their bonds, bending triplets, agarose and glass
//!    terms (a block reaches two spheres back, whose bonds it evaluates again), the
//!    sphere's contacts (its own half row, then the pairs in which it is the larger index), the
//!    friction caps, and the kick u = v + (dt/m)·F,
//! 4. the friction of the step solved to convergence (surface, cell–cell and vertical drag,
//!    `friction::solve`), 5. the drift, 6. invasion and failure checks, 7. growth and events,
//!    8. geometry refresh every `geometry_interval` steps.

use crate::config::{Config, Founders, FrictionDirection};
use crate::forces::agarose;
use crate::forces::bending;
use crate::forces::glass::Glass;
use crate::forces::hertz;
use crate::forces::stretching;
use crate::friction;
use crate::geometry::{Geometry, GeometryParams};
use crate::growth::{self, EventScratch, Events, GrowthParams};
use crate::integrator;
use crate::measure::{self, Invasion, Sample};
use crate::neighbour::NeighbourList;
use crate::parallel;
use crate::simd;
use crate::state::State;
use glam::DVec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The phases of a step the optional wall-clock profile separates
/// ([`Simulation::enable_profile`]).
pub const PHASES: [&str; 7] = [
    "neighbour search",
    "hertz pairs",
    "cell loads, force pass, kick",
    "friction solve",
    "drift",
    "growth + events",
    "geometry",
];
/// Index of the neighbour search in [`PHASES`].
pub const PHASE_NEIGHBOURS: usize = 0;
/// Wall-clock nanoseconds per phase of [`PHASES`].
pub type PhaseTimes = [u64; PHASES.len()];

/// Adds the time since `*t` to phase `k` and restarts `*t` (nothing when not profiling).
#[inline]
fn lap(profile: &mut Option<Box<PhaseTimes>>, k: usize, t: &mut Option<std::time::Instant>) {
    if let (Some(p), Some(t0)) = (profile.as_mut(), t.as_mut()) {
        let now = std::time::Instant::now();
        p[k] += (now - *t0).as_nanos() as u64;
        *t0 = now;
    }
}

/// Per-cell quantities of the current step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CellLoad {
    /// Rest spacing s₀ = (ℓ − d)/(n − 1) (µm).
    pub rest_spacing: f64,
    /// k_s = E_b·πa²/s₀ (nN/µm).
    pub bond_stiffness: f64,
    /// κ = E_b·I/s₀ (nN·µm).
    pub bending_stiffness: f64,
    /// a_cell/n (µm²).
    pub area_per_sphere: f64,
    /// Radial edge load per sphere (nN), applied when the cell is peripheral.
    pub edge_load: f64,
}

/// The constants of the per-cell loads.
struct CellLoadParams {
    radius: f64,
    diameter: f64,
    youngs_modulus: f64,
    /// E_b·I.
    bending_modulus: f64,
    radial_multiplier: f64,
    /// E_a the loads use now (ramped).
    agarose_modulus: f64,
}

impl CellLoadParams {
    /// Per-cell quantities of cell `cell` that depend on its rest length and current shape.
    #[inline]
    fn of(&self, s: &State, g: &Geometry, cell: usize) -> CellLoad {
        let (a, d, eb) = (self.radius, self.diameter, self.youngs_modulus);
        let n = s.count[cell] as usize;
        let s0 = (s.rest_length[cell] - d) / (n - 1) as f64;
        let aps = agarose::capsule_area(d + s.projected_centreline(cell), d) / n as f64;
        let disk = g.disk_of(g.cell_disk[cell]);
        CellLoad {
            rest_spacing: s0,
            bond_stiffness: stretching::stiffness(eb, a, s0),
            bending_stiffness: self.bending_modulus / s0,
            area_per_sphere: aps,
            edge_load: aps
                * agarose::edge_stress(self.agarose_modulus, d, disk.radius)
                * self.radial_multiplier,
        }
    }
}

/// Spheres per block of [`surface_terms`].
const SURFACE_BLOCK: usize = 16;

/// The per-cell constants of the terms that depend on a sphere's position alone.
struct SurfaceParams {
    disk: crate::geometry::Disk,
    /// The radial edge load per sphere when the cell is peripheral.
    edge: Option<f64>,
    aps: f64,
    e_a: f64,
    depth: f64,
    glass: Glass,
    /// Bending stiffness κ of the cell.
    kappa: f64,
    /// Bond stiffness k_s and rest spacing s₀ of the cell.
    ks: f64,
    s0: f64,
}

/// For a block of up to [`SURFACE_BLOCK`] consecutive spheres of one cell: agarose load and
/// force, glass gap and lift, and the sum of the stretching and bending forces, per sphere.
struct SurfaceBlock {
    load: [f64; SURFACE_BLOCK],
    ax: [f64; SURFACE_BLOCK],
    ay: [f64; SURFACE_BLOCK],
    gap: [f64; SURFACE_BLOCK],
    lift: [f64; SURFACE_BLOCK],
    /// The glass force's horizontal part (its `normal` form only).
    lift_xy: [[f64; 2]; SURFACE_BLOCK],
    /// Stretching + bending force: x, y, z.
    elastic: [[f64; SURFACE_BLOCK]; 3],
    /// Scratch: the bonds from two spheres before the block to two after it, their pulls and
    /// the forces of the bending triplets of consecutive bonds.
    bonds: [[f64; 4]; SURFACE_BLOCK + 3],
    pulls: [DVec3; SURFACE_BLOCK + 3],
    triplets: [[DVec3; 3]; SURFACE_BLOCK + 2],
}

impl Default for SurfaceBlock {
    fn default() -> Self {
        Self {
            load: [0.0; SURFACE_BLOCK],
            ax: [0.0; SURFACE_BLOCK],
            ay: [0.0; SURFACE_BLOCK],
            gap: [0.0; SURFACE_BLOCK],
            lift: [0.0; SURFACE_BLOCK],
            lift_xy: [[0.0; 2]; SURFACE_BLOCK],
            elastic: [[0.0; SURFACE_BLOCK]; 3],
            bonds: [[0.0; 4]; SURFACE_BLOCK + 3],
            pulls: [DVec3::ZERO; SURFACE_BLOCK + 3],
            triplets: [[DVec3::ZERO; 3]; SURFACE_BLOCK + 2],
        }
    }
}

/// The terms of a block of a cell's spheres that depend on positions alone: `spheres` spheres
/// from `lead` on in `pos` = [x, y, z], which holds the cell's spheres from two before the
/// block (`lead` = 2, or fewer at the cell's start) to two past it (or to the cell's end), for
/// the bonds and triplets that reach the block. Each sphere's elastic force is summed in the
/// order of the walk along the cell that it replaces (−pull of the bond before, +pull of the
/// bond after, then the triplets centred at the sphere before, at it and after it); a term
/// that does not exist adds +0, which leaves the sums' bits as they are (they start at +0 and
/// are never −0). Long chains of dependent operations (the glass height's
/// sines, square roots, divisions); in loops of their own the spheres are independent, and with
/// AVX2 (detected at run time) the compiler evaluates four at once. The operations are IEEE's
/// either way, in the same order, so the bits do not depend on which. Kept out of line although
/// the force kernel that calls it is itself compiled for AVX2: inlined there, W2 ran 50 fewer
/// instructions per sphere-step but its force pass took 46–51 ns instead of 42–44 (alternated).
fn surface_terms(
    pos: [&[f64]; 3],
    lead: usize,
    spheres: usize,
    p: &SurfaceParams,
    out: &mut SurfaceBlock,
) {
    #[cfg(target_arch = "x86_64")]
    {
        if crate::simd::avx2() {
            // SAFETY: the CPU has AVX2 (`simd::avx2` detected it).
            unsafe { surface_terms_avx2(pos, lead, spheres, p, out) };
            return;
        }
    }
    surface_terms_loop(pos, lead, spheres, p, out);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn surface_terms_avx2(
    pos: [&[f64]; 3],
    lead: usize,
    spheres: usize,
    p: &SurfaceParams,
    out: &mut SurfaceBlock,
) {
    surface_terms_loop(pos, lead, spheres, p, out);
}

#[inline(always)]
fn surface_terms_loop(
    pos: [&[f64]; 3],
    lead: usize,
    spheres: usize,
    p: &SurfaceParams,
    out: &mut SurfaceBlock,
) {
    let [x, y, z] = pos;
    let len = x.len().min(y.len()).min(z.len()).min(SURFACE_BLOCK + 4);
    let (x, y, z) = (&x[..len], &y[..len], &z[..len]);
    let lead = lead.min(2).min(len);
    let n = spheres.min(len - lead).min(SURFACE_BLOCK);
    let (xs, ys, zs) = (&x[lead..], &y[lead..], &z[lead..]);
    for q in 0..n {
        let load = agarose::load_at(xs[q], ys[q], &p.disk, p.aps, p.e_a, p.depth);
        let a = agarose::force_at(xs[q], ys[q], load, &p.disk, p.edge);
        let gap = p.glass.gap(xs[q], ys[q], zs[q]);
        out.load[q] = load;
        out.ax[q] = a.x;
        out.ay[q] = a.y;
        out.gap[q] = gap;
        out.lift[q] = p.glass.force(gap);
    }
    if p.glass.normal {
        for q in 0..n {
            let (hx, hy) = p.glass.slope(xs[q], ys[q]);
            out.lift_xy[q] = [-out.lift[q] * hx, -out.lift[q] * hy];
        }
    }
    // Bond j joins spheres j and j + 1 of `pos`; triplet t joins bonds t and t + 1.
    let bonds = len.saturating_sub(1);
    for j in 0..bonds {
        out.bonds[j] = stretching::bond_of(x[j + 1] - x[j], y[j + 1] - y[j], z[j + 1] - z[j]);
        out.pulls[j] = stretching::pull(out.bonds[j], p.ks, p.s0);
    }
    for t in 0..bonds.saturating_sub(1) {
        out.triplets[t] =
            bending::triplet_forces_from_bonds(out.bonds[t], out.bonds[t + 1], p.kappa);
    }
    let pick = |on: bool, v: DVec3| if on { v } else { DVec3::ZERO };
    for q in 0..n {
        // Sphere j of `pos`, and which of its terms exist.
        let j = q + lead;
        let before = pick(j >= 1, out.pulls[j.saturating_sub(1)]);
        let after = pick(j + 1 < len, out.pulls[j]);
        let fs = DVec3::ZERO - before + after;
        let t_before = pick(j >= 2, out.triplets[j.saturating_sub(2)][2]);
        let t_at = pick(j >= 1 && j + 1 < len, out.triplets[j.saturating_sub(1)][1]);
        let t_after = pick(j + 2 < len, out.triplets[j][0]);
        let f = fs + (DVec3::ZERO + t_before + t_at + t_after);
        out.elastic[0][q] = f.x;
        out.elastic[1][q] = f.y;
        out.elastic[2][q] = f.z;
    }
}

/// The force pass's kernel for one cell and its spheres ([`Simulation::compute_forces`]): what
/// it reads, and its body, always inlined into the entry that is compiled for AVX2 where the
/// CPU has it. (As a closure handed to a function compiled for AVX2, the kernel was compiled
/// for AVX2 only when the optimiser chose to inline it, which an unrelated change elsewhere in
/// the crate could undo: measured, about +5 ns per sphere-step on W2 with the kernel in SSE2.)
struct ForceKernel<'a> {
    ctx: ForceContext<'a>,
    load_params: CellLoadParams,
    glass: Glass,
    ext: Option<&'a [[f64; 3]]>,
    pair_nf: &'a [[f64; 4]],
    /// α of the surface friction law, its k, and dt/m.
    alpha: f64,
    k: f64,
    dtm: f64,
}

impl ForceKernel<'_> {
    crate::simd::avx2_entry!(
        cell_on,
        cell_avx2,
        cell(
            c: usize,
            cl_out: &mut CellLoad,
            out: &mut parallel::SphereOut,
            sb: &mut SurfaceBlock
        ) -> parallel::PassSummary
    );

    /// Cell c: its loads into `cl_out`, and the forces, caps, kicked velocities and contact
    /// counts of its spheres into `out`. Cell by cell: each bond and each bending triplet is
    /// evaluated once, as the walk along the cell reaches it, and the per-cell constants are
    /// read once. Every sphere sums the same terms in the same order as
    /// Stretching + Bending + Agarose + contacts + glass seen sphere by sphere.
    #[inline(always)]
    fn cell(
        &self,
        c: usize,
        cl_out: &mut CellLoad,
        out: &mut parallel::SphereOut,
        sb: &mut SurfaceBlock,
    ) -> parallel::PassSummary {
        let ForceKernel {
            ref ctx,
            ref load_params,
            glass,
            ext,
            pair_nf,
            alpha,
            k,
            dtm,
        } = *self;
        let e_a = ctx.agarose_modulus;
        let half_start = ctx.neighbours.half_start();
        let s = ctx.state;
        let i0 = s.first[c] as usize;
        let m = s.count[c] as usize;
        // The cell's loads (rest spacing, stiffnesses, area per sphere, edge load).
        let cl = load_params.of(s, ctx.geometry, c);
        *cl_out = cl;
        let (ks, s0, kappa) = (cl.bond_stiffness, cl.rest_spacing, cl.bending_stiffness);
        let aps = cl.area_per_sphere;
        let mut sum = parallel::PassSummary::EMPTY;
        // The cell's constants of the agarose and elastic terms.
        let g = ctx.geometry;
        let sp = SurfaceParams {
            disk: *g.disk_of(g.cell_disk[c]),
            edge: g.peripheral[c].then_some(cl.edge_load),
            aps,
            e_a: ctx.agarose_modulus,
            depth: ctx.depth,
            glass,
            kappa,
            ks,
            s0,
        };
        for kk in 0..m {
            let i = i0 + kk;
            let b = kk % SURFACE_BLOCK;
            if b == 0 {
                let spheres = SURFACE_BLOCK.min(m - kk);
                let lead = kk.min(2);
                let r = i - lead..i + (spheres + 2).min(m - kk);
                let pos = [&s.x[r.clone()], &s.y[r.clone()], &s.z[r]];
                surface_terms(pos, lead, spheres, &sp, sb);
            }
            let load = sb.load[b];
            let elastic = DVec3::new(sb.elastic[0][b], sb.elastic[1][b], sb.elastic[2][b]);
            let mut f = elastic + DVec3::new(sb.ax[b], sb.ay[b], -load);
            // Contacts: the sum over the own half row, then the pairs in which i is
            // the larger index, with the opposite sign; a pair that does not touch
            // adds ±0, which leaves the sum's bits as they are (f is never −0).
            let mut own = [0.0; 3];
            let mut n_own = 0usize;
            let row = &pair_nf[half_start[i] as usize..half_start[i + 1] as usize];
            for &[nx, ny, nz, fmag] in row {
                own[0] += fmag * nx;
                own[1] += fmag * ny;
                own[2] += fmag * nz;
                n_own += (fmag > 0.0) as usize;
            }
            f += DVec3::from_array(own);
            let mut n_low = 0usize;
            for &p in ctx.neighbours.lower_of(i) {
                let [nx, ny, nz, fmag] = pair_nf[p as usize];
                f -= DVec3::new(fmag * nx, fmag * ny, fmag * nz);
                n_low += (fmag > 0.0) as usize;
            }
            let gap = sb.gap[b];
            f.z += sb.lift[b];
            if glass.normal {
                f.x += sb.lift_xy[b][0];
                f.y += sb.lift_xy[b][1];
            }
            if let Some(ext) = ext {
                f += DVec3::from_array(ext[i]);
            }
            // k·N for α = 1 (the area cancels), without the division.
            let cap = if alpha == 1.0 {
                k * load
            } else {
                agarose::friction_force(aps, k, load / aps, e_a, alpha)
            };
            out.fx[kk] = f.x;
            out.fy[kk] = f.y;
            out.fz[kk] = f.z;
            out.caps[kk] = cap;
            // The conservative kick, while F is at hand (the friction passes
            // start from it).
            let u = integrator::kick(s.velocity(i), f, dtm);
            out.ux[kk] = u.x;
            out.uy[kk] = u.y;
            out.uz[kk] = u.z;
            // All of i's contacts (they share its mass in the friction pass).
            let n_all = (n_own + n_low) as u32;
            out.counts[kk] = n_all;
            sum = sum.join(parallel::PassSummary {
                gap,
                most_contacts: n_all,
            });
        }
        sum
    }
}

/// Read-only view of the system that force terms see.
pub struct ForceContext<'a> {
    pub state: &'a State,
    pub neighbours: &'a NeighbourList,
    pub geometry: &'a Geometry,
    pub cells: &'a [CellLoad],
    pub radius: f64,
    pub depth: f64,
    pub agarose_modulus: f64,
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
    /// The state left physical bounds ([`Failure`]): a numerical failure, never a result.
    NumericalFailure,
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

/// The friction solves of a stretch of steps, summed ([`Simulation::friction_stats`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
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
}

impl FrictionStats {
    pub fn add(&mut self, r: &friction::solve::Report) {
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
    cell_loads: Vec<CellLoad>,
    // Per sphere.
    friction_cap: Vec<f64>,
    /// Per pair of the half list: [unit normal from j to i, Hertz force] (force 0: no contact).
    pair_nf: Vec<[f64; 4]>,
    /// All contacts of each sphere this step (own half row and lower list): the friction
    /// pass shares the mass among them.
    contact_count: Vec<u32>,
    /// The largest `contact_count` of the last force pass.
    most_contacts: u32,
    /// Kicked velocities u = v + (dt/m)·F (force pass), read by the friction solve.
    ux: Vec<f64>,
    uy: Vec<f64>,
    uz: Vec<f64>,
    /// The friction solve's output velocities (swapped into the state).
    wx: Vec<f64>,
    wy: Vec<f64>,
    wz: Vec<f64>,
    /// The friction solve, with the forces it carries from step to step.
    friction: friction::solve::FrictionSolver,
    /// Its reports summed since the last sample, and the last one.
    pub friction_stats: FrictionStats,
    pub last_friction: friction::solve::Report,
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
    /// Largest gap to the glass at the last force evaluation (µm).
    gap_at_forces: f64,
    /// Largest sphere speed since the last sample (µm/h), and of the last step.
    pub max_speed_since_sample: f64,
    last_step_speed: f64,
    pub invasion: Option<Invasion>,
    pub founder_positions: Vec<(f64, f64)>,
    pub last_events: Events,
    /// Wall-clock nanoseconds per phase of [`PHASES`], when enabled.
    profile: Option<Box<PhaseTimes>>,
}

impl Simulation {
    /// Builds the start of M10 from a validated configuration.
    pub fn new(config: Config) -> Result<Self, crate::config::ConfigError> {
        config.validate()?;
        let c = &config;
        let a = c.sphere_radius();
        let growth = GrowthParams::from_config(c);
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
            cell_loads: Vec::new(),
            friction_cap: Vec::new(),
            pair_nf: Vec::new(),
            contact_count: Vec::new(),
            most_contacts: 0,
            ux: Vec::new(),
            uy: Vec::new(),
            uz: Vec::new(),
            wx: Vec::new(),
            wy: Vec::new(),
            wz: Vec::new(),
            friction: Default::default(),
            friction_stats: FrictionStats::default(),
            last_friction: Default::default(),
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
            gap_at_forces: f64::NEG_INFINITY,
            max_speed_since_sample: 0.0,
            last_step_speed: 0.0,
            invasion: None,
            founder_positions: founders,
            last_events: Events::default(),
            profile: None,
            config,
            state,
        };
        sim.geometry.refresh(&sim.state, &sim.geometry_params);
        sim.resize_buffers();
        Ok(sim)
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
        for v in [
            &mut self.friction_cap,
            &mut self.ux,
            &mut self.uy,
            &mut self.uz,
        ] {
            v.resize(n, 0.0);
        }
        self.contact_count.resize(n, 0);
        if self.external_used {
            self.external.resize(n, [0.0; 3]);
        }
        self.cell_loads
            .resize(self.state.cells(), CellLoad::default());
    }

    /// The constants of [`CellLoadParams::of`] now.
    fn cell_load_params(&self) -> CellLoadParams {
        let c = &self.config;
        let a = c.sphere_radius();
        let eb = c.cell.youngs_modulus_kpa;
        CellLoadParams {
            radius: a,
            diameter: c.cell.diameter,
            youngs_modulus: eb,
            bending_modulus: eb * bending::second_moment(a),
            radial_multiplier: c.agarose.radial_multiplier,
            agarose_modulus: self.loading_modulus(),
        }
    }

    /// The view force terms see (valid after `compute_forces`).
    pub fn context(&self) -> ForceContext<'_> {
        ForceContext {
            state: &self.state,
            neighbours: &self.neighbours,
            geometry: &self.geometry,
            cells: &self.cell_loads,
            radius: self.config.sphere_radius(),
            depth: self.config.cell.diameter,
            agarose_modulus: self.loading_modulus(),
            cell_e_star: self.cell_e_star,
        }
    }

    /// Evaluates every conservative force at the current positions into state.f{x,y,z}, the
    /// surface-friction caps and the contact list of this step, in one pass over the spheres
    /// (one scan of the neighbour list). Returns the largest gap to the glass.
    pub fn compute_forces(&mut self) -> f64 {
        let mut t = self.profile.as_ref().map(|_| std::time::Instant::now());
        if self.topology_changed || self.neighbours_stale {
            self.friction.before_rebuild(&self.neighbours);
            self.neighbours.build(&self.state);
            self.friction.after_rebuild(&self.neighbours);
            self.topology_changed = false;
            self.neighbours_stale = false;
            // The pair arrays follow the list (resize keeps the capacity: it allocates only
            // when the list outgrows every earlier one).
            self.pair_nf.resize(self.neighbours.pairs(), [0.0; 4]);
        }
        lap(&mut self.profile, 0, &mut t);
        // Hertz contacts, once per pair (i < j), as one flat loop over the half list (no
        // per-row work, so it vectorises); the force pass sums them per sphere.
        {
            let s = &self.state;
            let nl = &self.neighbours;
            let two_a = 2.0 * self.config.sphere_radius();
            let pre = hertz::prefactor(self.cell_e_star, self.config.sphere_radius());
            let (pi, pj) = (nl.pair_i(), nl.half_j());
            let band = 4 * parallel::chunk();
            let work = pi.len() / 4;
            parallel::fold_bands(
                &mut self.pair_nf,
                band,
                work,
                (),
                |k, out| {
                    let r = k * band..k * band + out.len();
                    hertz::pairs(out, &pi[r.clone()], &pj[r], [&s.x, &s.y, &s.z], two_a, pre)
                },
                |_, _| (),
            );
        }
        lap(&mut self.profile, 1, &mut t);
        let mut fx = std::mem::take(&mut self.state.fx);
        let mut fy = std::mem::take(&mut self.state.fy);
        let mut fz = std::mem::take(&mut self.state.fz);
        let mut cnt = std::mem::take(&mut self.contact_count);
        let mut caps = std::mem::take(&mut self.friction_cap);
        let mut ux = std::mem::take(&mut self.ux);
        let mut uy = std::mem::take(&mut self.uy);
        let mut uz = std::mem::take(&mut self.uz);
        // The kernel computes each cell's loads (`load_params`) and writes them here; the
        // context's `cells` is empty meanwhile and is not read.
        let mut loads = std::mem::take(&mut self.cell_loads);
        let load_params = self.cell_load_params();
        let summary = {
            let kernel = ForceKernel {
                ctx: self.context(),
                load_params,
                glass: self.glass,
                ext: self.external_used.then_some(&self.external[..]),
                pair_nf: &self.pair_nf,
                alpha: self.config.surface_friction.alpha,
                k: self.k,
                dtm: self.dt / self.mass,
            };
            let ctx = &kernel.ctx;
            let avx2 = simd::avx2();
            let out = parallel::SphereOut {
                fx: &mut fx,
                fy: &mut fy,
                fz: &mut fz,
                caps: &mut caps,
                ux: &mut ux,
                uy: &mut uy,
                uz: &mut uz,
                counts: &mut cnt,
            };
            parallel::cell_pass(
                &ctx.state.first,
                &ctx.state.count,
                &mut loads,
                out,
                SurfaceBlock::default,
                |c: usize,
                 cl: &mut CellLoad,
                 out: &mut parallel::SphereOut,
                 sb: &mut SurfaceBlock| kernel.cell_on(avx2, c, cl, out, sb),
            )
        };
        self.contact_count = cnt;
        self.friction_cap = caps;
        (self.ux, self.uy, self.uz) = (ux, uy, uz);
        self.cell_loads = loads;
        self.state.fx = fx;
        self.state.fy = fy;
        self.state.fz = fz;
        lap(&mut self.profile, 2, &mut t);
        self.gap_at_forces = summary.gap;
        self.most_contacts = summary.most_contacts;
        summary.gap
    }

    /// The friction solve's laws and numerics (decision 0012).
    fn friction_settings(&self) -> friction::solve::Settings {
        let c = &self.config;
        let (sf, cf) = (&c.surface_friction, &c.cell_friction);
        friction::solve::Settings {
            surface: friction::LawParams {
                scheme: sf.scheme,
                drag: sf.drag,
                stokes_speed: sf.stokes_reference_speed,
                creep_speed: sf.creep_speed,
            },
            full: sf.direction == FrictionDirection::Full,
            contact: friction::LawParams {
                scheme: cf.scheme,
                drag: cf.drag,
                stokes_speed: cf.stokes_reference_speed,
                creep_speed: cf.creep_speed,
            },
            mu: cf.mu,
            vertical_drag: c.dynamics.vertical_drag,
            mass: self.mass,
            dt: self.dt,
            tolerance: c.dynamics.friction_tolerance,
            relative_tolerance: c.dynamics.friction_relative_tolerance,
            max_sweeps: c.dynamics.friction_max_sweeps,
            relaxation: c.dynamics.friction_relaxation,
        }
    }

    /// Solves the step's friction (surface, cell–cell, vertical drag) from the kicked
    /// velocities of the last [`Simulation::compute_forces`] into the state's velocities (the
    /// first half of [`Simulation::advance`]; public for benchmarks).
    pub fn solve_friction(&mut self) {
        let settings = self.friction_settings();
        let n = self.state.spheres();
        for w in [&mut self.wx, &mut self.wy, &mut self.wz] {
            w.resize(n, 0.0);
        }
        let s = &self.state;
        let inputs = friction::solve::Inputs {
            neighbours: &self.neighbours,
            pair_nf: &self.pair_nf,
            u: [&self.ux, &self.uy, &self.uz],
            v_old: [&s.vx, &s.vy, &s.vz],
            caps: &self.friction_cap,
        };
        let r = self.friction.solve(
            &settings,
            &inputs,
            [&mut self.wx, &mut self.wy, &mut self.wz],
        );
        std::mem::swap(&mut self.state.vx, &mut self.wx);
        std::mem::swap(&mut self.state.vy, &mut self.wy);
        std::mem::swap(&mut self.state.vz, &mut self.wz);
        self.friction_stats.add(&r);
        self.last_friction = r;
    }

    /// x ← x + dt·v for every sphere. Returns (largest speed², largest displacement² since the
    /// last neighbour build; infinite for a sphere added since).
    fn drift(&mut self) -> (f64, f64) {
        let dt = self.dt;
        let mut s = std::mem::take(&mut self.state);
        let refs = self.neighbours.reference_positions();
        let r = parallel::drift_pass(
            [&mut s.x, &mut s.y, &mut s.z],
            [&mut s.vx, &mut s.vy, &mut s.vz],
            |first, pos, vel| {
                let [x, y, z] = pos;
                let [vx, vy, vz] = vel;
                let mut most = (0.0f64, 0.0f64);
                for k in 0..x.len() {
                    let v = DVec3::new(vx[k], vy[k], vz[k]);
                    let xn = integrator::drift(DVec3::new(x[k], y[k], z[k]), v, dt);
                    (x[k], y[k], z[k]) = (xn.x, xn.y, xn.z);
                    most.0 = most.0.max(v.length_squared());
                    let i = first + k;
                    let d2 = if i < refs[0].len() {
                        (xn.x - refs[0][i]).powi(2)
                            + (xn.y - refs[1][i]).powi(2)
                            + (xn.z - refs[2][i]).powi(2)
                    } else {
                        f64::INFINITY
                    };
                    most.1 = most.1.max(d2);
                }
                most
            },
        );
        self.state = s;
        r
    }

    /// Advances one time step from forces already evaluated at the current positions.
    pub fn advance(&mut self) -> Events {
        let mut t = self.profile.as_ref().map(|_| std::time::Instant::now());
        self.solve_friction();
        lap(&mut self.profile, 3, &mut t);
        let (v2, disp2) = self.drift();
        lap(&mut self.profile, 4, &mut t);
        let dt = self.dt;
        self.state.time += dt;
        self.step_count += 1;
        self.sphere_steps += self.state.spheres() as u64;
        self.last_step_speed = v2.sqrt();
        self.max_speed_since_sample = self.max_speed_since_sample.max(self.last_step_speed);
        let skin = self.config.dynamics.neighbour_skin;
        self.neighbours_stale |= disp2 > 0.25 * skin * skin;
        growth::grow(&mut self.state, dt);
        let ev = growth::apply_events(
            &mut self.state,
            &mut self.events,
            &self.growth,
            &mut self.rng,
        );
        if ev.any() {
            // The friction forces follow the spheres (the warm start of the next solve).
            growth::sphere_origins(
                &self.state,
                &self.events.next,
                &self.events.origin,
                &mut self.sphere_map,
            );
            self.friction.remap_spheres(&self.sphere_map);
            // Per-cell geometry follows the cells: daughters inherit the mother's flags.
            let origin = &self.events.origin;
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
        lap(&mut self.profile, 5, &mut t);
        self.last_events = ev;
        if self
            .step_count
            .is_multiple_of(self.config.colony.geometry_interval as u64)
        {
            self.geometry.refresh(&self.state, &self.geometry_params);
        }
        lap(&mut self.profile, 6, &mut t);
        ev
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
        parallel::max(s.spheres(), |i| self.glass.gap(s.x[i], s.y[i], s.z[i]))
    }

    /// Lowest sphere centre above the glass surface, z − h(x, y) (µm).
    pub fn min_centre_height(&self) -> f64 {
        let s = &self.state;
        let a = self.config.sphere_radius();
        -parallel::max(s.spheres(), |i| {
            -(self.glass.gap(s.x[i], s.y[i], s.z[i]) + a)
        })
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
                self.friction_stats = FrictionStats::default();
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

    /// The externally applied load per sphere (nN), zero until set; from the first call on the
    /// force pass adds it.
    pub fn external_mut(&mut self) -> &mut [[f64; 3]] {
        self.external_used = true;
        self.external.resize(self.state.spheres(), [0.0; 3]);
        &mut self.external
    }

    /// Per-cell loads of the last force evaluation.
    pub fn cell_loads(&self) -> &[CellLoad] {
        &self.cell_loads
    }

    /// Surface-friction cap per sphere of the last force evaluation (nN).
    pub fn friction_cap(&self) -> &[f64] {
        &self.friction_cap
    }

    /// Contacts of sphere `i` at the last force evaluation: (other sphere, [n_x, n_y, n_z, F_n]),
    /// the normal pointing towards sphere i; first those of its own half row, then the others.
    pub fn contacts_of(&self, i: usize) -> impl Iterator<Item = (u32, [f64; 4])> + '_ {
        let nl = &self.neighbours;
        let hs = nl.half_start();
        let own = (hs[i] as usize..hs[i + 1] as usize)
            .filter(|&p| self.pair_nf[p][3] > 0.0)
            .map(move |p| (nl.half_j()[p], self.pair_nf[p]));
        let others = nl
            .lower_of(i)
            .iter()
            .map(|&p| p as usize)
            .filter(|&p| self.pair_nf[p][3] > 0.0)
            .map(move |p| {
                let [nx, ny, nz, f] = self.pair_nf[p];
                (nl.pair(p).0, [-nx, -ny, -nz, f])
            });
        own.chain(others)
    }

    /// Replaces the state (tests and benchmarks build special configurations).
    pub fn set_state(&mut self, state: State) {
        self.state = state;
        self.friction.reset();
        self.geometry.refresh(&self.state, &self.geometry_params);
        self.resize_buffers();
        self.topology_changed = true;
        self.neighbours_stale = true;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builders;
    use crate::config::FrictionScheme;
    use crate::forces::agarose::Agarose;
    use crate::forces::bending::Bending;
    use crate::forces::stretching::Stretching;
    use crate::forces::ForceTerm;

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
            assert!((sim.friction_cap[i] - cap).abs() <= 4.0 * f64::EPSILON * cap);
        }
        (in_contact, contacts.iter().map(Vec::len).sum())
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
            let r = sim.last_friction;
            assert!(r.converged, "{r:?}");
            assert!(r.contacts > sim.state.spheres(), "{r:?}");
            assert!(
                r.stuck > 0 && r.stuck < r.contacts,
                "stick and slide both present: {r:?}"
            );
            let settings = sim.friction_settings();
            let (dt, m) = (sim.dt, sim.mass);
            let dtm = dt / m;
            let tol = 2.0 * settings.tolerance * (1.0 + 1e-9);
            let contact = friction::Prepared::new(&settings.contact, 0.5 * m, dt);
            let surface = friction::Prepared::new(&settings.surface, m, dt);
            let w = |k: usize| sim.state.velocity(k);
            let vo = |k: usize| DVec3::new(v_old[0][k], v_old[1][k], v_old[2][k]);
            let nl = &sim.neighbours;
            let forces = sim.friction.pair_forces();
            let mut checked = 0;
            for (p, &f) in forces.iter().enumerate().take(nl.pairs()) {
                let [nx, ny, nz, fnm] = sim.pair_nf[p];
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
            let g = sim.friction.surface_forces();
            for (i, &gi) in g.iter().enumerate().take(sim.state.spheres()) {
                let wo = w(i) - dtm * gi;
                let h = surface.force(sim.friction_cap[i], DVec3::new(wo.x, wo.y, 0.0), || vo(i));
                let wz = wo.z / (1.0 + dtm * settings.vertical_drag);
                let again = DVec3::new(wo.x + dtm * h.x, wo.y + dtm * h.y, wz);
                let change = (again - w(i)).length();
                assert!(change <= tol, "sphere {i}: {change} µm/h");
            }
        }
    }
}
