//! The per-cell force pass: cell by cell, the cell's loads, then per block of
//! [`SURFACE_BLOCK`] spheres their bonds, bending triplets, agarose and glass terms (a block
//! reaches two spheres back, whose bonds it evaluates again), then per sphere its contacts
//! (its own half row of the Hertz pair pass, then the pairs in which it is the larger index),
//! the external load, the friction cap and the kick u = v + (dt/m)·F. Each bond and triplet is
//! evaluated once per block, each cell's constants read once; every sphere sums the same terms
//! in the same order as the reference gather form (`laws::ForceTerm`).

use crate::geometry::Disk;
use crate::laws::cell::{CellLoad, CellLoadParams};
use crate::laws::glass::Glass;
use crate::laws::{agarose, bending, motion, stretching, ForceContext};
use crate::parallel::Execution;
use glam::DVec3;

/// The force pass over every cell: cell c's loads into `loads[c]`, its spheres' forces, caps,
/// and kicked velocities into `out`. Returns the largest gap to the glass (thread-independent).
pub fn force_pass(
    ex: &Execution,
    kernel: &ForceKernel,
    loads: &mut [CellLoad],
    out: SphereOut,
) -> PassSummary {
    let s = kernel.ctx.state;
    let avx2 = ex.avx2();
    cell_pass(
        ex,
        &s.first,
        &s.count,
        loads,
        out,
        SurfaceBlock::default,
        |c: usize, cl: &mut CellLoad, out: &mut SphereOut, sb: &mut SurfaceBlock| {
            kernel.cell_on(avx2, c, cl, out, sb)
        },
    )
}

/// Spheres per block of [`surface_terms`].
pub const SURFACE_BLOCK: usize = 16;

/// The per-cell constants of the terms that depend on a sphere's position alone.
struct SurfaceParams {
    disk: Disk,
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
/// AVX2 the compiler evaluates four at once. The operations are IEEE's either way, in the same
/// order, so the bits do not depend on which. Kept out of line, in an AVX2 entry of its own,
/// although the kernel that calls it is compiled for AVX2 too: inlined there, the force pass
/// ran fewer instructions but took longer.
fn surface_terms(
    avx2: bool,
    pos: [&[f64]; 3],
    lead: usize,
    spheres: usize,
    p: &SurfaceParams,
    out: &mut SurfaceBlock,
) {
    #[cfg(target_arch = "x86_64")]
    {
        if avx2 {
            // SAFETY: `avx2` comes from `Execution::avx2`, which detected the feature.
            unsafe { surface_terms_avx2(pos, lead, spheres, p, out) };
            return;
        }
    }
    let _ = avx2;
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

/// The force pass's kernel for one cell and its spheres ([`force_pass`]): what it reads, and
/// its body, always inlined into the entry that is compiled for AVX2 where the CPU has it
/// (decision 0010: as a closure it was compiled for AVX2 only when the optimiser chose to
/// inline it).
pub struct ForceKernel<'a> {
    pub ctx: ForceContext<'a>,
    pub load_params: CellLoadParams,
    pub glass: Glass,
    /// The externally applied load per sphere, if any.
    pub ext: Option<&'a [[f64; 3]]>,
    /// The Hertz pair pass's output ([`super::pairs::hertz`]).
    pub pair_nf: &'a [[f64; 4]],
    /// α of the surface friction law, its k, and dt/m of the kick.
    pub alpha: f64,
    pub k: f64,
    pub dtm: f64,
    /// Whether the surface terms take their AVX2 entry (`Execution::avx2`).
    pub avx2: bool,
}

impl ForceKernel<'_> {
    crate::simd::avx2_entry!(
        cell_on,
        cell_avx2,
        cell(
            c: usize,
            cl_out: &mut CellLoad,
            out: &mut SphereOut,
            sb: &mut SurfaceBlock
        ) -> PassSummary
    );

    /// Cell c: its loads into `cl_out`, and the forces, caps and kicked velocities of its
    /// spheres into `out`. Cell by cell: each bond and each bending triplet is
    /// evaluated once, as the walk along the cell reaches it, and the per-cell constants are
    /// read once. Every sphere sums the same terms in the same order as
    /// Stretching + Bending + Agarose + contacts + glass seen sphere by sphere.
    #[inline(always)]
    fn cell(
        &self,
        c: usize,
        cl_out: &mut CellLoad,
        out: &mut SphereOut,
        sb: &mut SurfaceBlock,
    ) -> PassSummary {
        let ForceKernel {
            ref ctx,
            ref load_params,
            glass,
            ext,
            pair_nf,
            alpha,
            k,
            dtm,
            avx2,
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
        let mut sum = PassSummary::EMPTY;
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
                surface_terms(avx2, pos, lead, spheres, &sp, sb);
            }
            let load = sb.load[b];
            let elastic = DVec3::new(sb.elastic[0][b], sb.elastic[1][b], sb.elastic[2][b]);
            let mut f = elastic + DVec3::new(sb.ax[b], sb.ay[b], -load);
            // Contacts: the sum over the own half row, then the pairs in which i is
            // the larger index, with the opposite sign; a pair that does not touch
            // adds ±0, which leaves the sum's bits as they are (f is never −0).
            let mut own = [0.0; 3];
            let row = &pair_nf[half_start[i] as usize..half_start[i + 1] as usize];
            for &[nx, ny, nz, fmag] in row {
                own[0] += fmag * nx;
                own[1] += fmag * ny;
                own[2] += fmag * nz;
            }
            f += DVec3::from_array(own);
            for &p in ctx.neighbours.lower_of(i) {
                let [nx, ny, nz, fmag] = pair_nf[p as usize];
                f -= DVec3::new(fmag * nx, fmag * ny, fmag * nz);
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
            let cap = agarose::friction_cap(aps, k, load, e_a, alpha);
            out.fx[kk] = f.x;
            out.fy[kk] = f.y;
            out.fz[kk] = f.z;
            out.caps[kk] = cap;
            // The conservative kick, while F is at hand (the friction passes
            // start from it).
            let u = motion::kick(s.velocity(i), f, dtm);
            out.ux[kk] = u.x;
            out.uy[kk] = u.y;
            out.uz[kk] = u.z;
            sum = sum.join(PassSummary { gap });
        }
        sum
    }
}

/// The per-sphere outputs of the force pass for a run of consecutive spheres.
pub struct SphereOut<'a> {
    pub fx: &'a mut [f64],
    pub fy: &'a mut [f64],
    pub fz: &'a mut [f64],
    pub caps: &'a mut [f64],
    /// The conservative kick u = v + (dt/m)·F, taken while F is at hand.
    pub ux: &'a mut [f64],
    pub uy: &'a mut [f64],
    pub uz: &'a mut [f64],
}

impl<'a> SphereOut<'a> {
    /// The first `k` spheres and the rest.
    fn split_at(self, k: usize) -> (SphereOut<'a>, SphereOut<'a>) {
        let (fx, fx2) = self.fx.split_at_mut(k);
        let (fy, fy2) = self.fy.split_at_mut(k);
        let (fz, fz2) = self.fz.split_at_mut(k);
        let (caps, caps2) = self.caps.split_at_mut(k);
        let (ux, ux2) = self.ux.split_at_mut(k);
        let (uy, uy2) = self.uy.split_at_mut(k);
        let (uz, uz2) = self.uz.split_at_mut(k);
        (
            SphereOut {
                fx,
                fy,
                fz,
                caps,
                ux,
                uy,
                uz,
            },
            SphereOut {
                fx: fx2,
                fy: fy2,
                fz: fz2,
                caps: caps2,
                ux: ux2,
                uy: uy2,
                uz: uz2,
            },
        )
    }
}

/// What the force pass reports about a run of spheres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PassSummary {
    /// Largest gap to the glass.
    pub gap: f64,
}

impl PassSummary {
    pub const EMPTY: Self = Self {
        gap: f64::NEG_INFINITY,
    };

    /// Both runs together (maxima: exact and associative).
    #[inline]
    pub fn join(self, b: Self) -> Self {
        Self {
            gap: self.gap.max(b.gap),
        }
    }
}

/// The force pass, cell by cell: `f(c, cell c's output, out, scratch)` fills the outputs of
/// cell c and of its spheres (`out` holds exactly them, in order) and returns its
/// [`PassSummary`]; `scratch()` is made once per task, not per cell. Returns their combination
/// over all cells (maxima and an `or`, all exact, so thread-independent). Cell c's spheres are
/// `first[c]..first[c] + count[c]`, consecutive cells being consecutive runs of spheres.
pub fn cell_pass<C, S, I, F>(
    ex: &Execution,
    first: &[u32],
    count: &[u32],
    cells_out: &mut [C],
    out: SphereOut,
    scratch: I,
    f: F,
) -> PassSummary
where
    C: Send,
    I: Fn() -> S + Sync,
    F: Fn(usize, &mut C, &mut SphereOut, &mut S) -> PassSummary + Sync,
{
    #[allow(clippy::too_many_arguments)]
    fn rec<C, S, I, F>(
        lo: usize,
        hi: usize,
        first: &[u32],
        count: &[u32],
        cells_out: &mut [C],
        out: SphereOut,
        grain: usize,
        scratch: &I,
        f: &F,
    ) -> PassSummary
    where
        C: Send,
        I: Fn() -> S + Sync,
        F: Fn(usize, &mut C, &mut SphereOut, &mut S) -> PassSummary + Sync,
    {
        if hi - lo <= grain {
            let mut acc = PassSummary::EMPTY;
            let mut rest = out;
            let mut work = scratch();
            for ((c, &m), co) in (lo..hi).zip(&count[lo..hi]).zip(cells_out.iter_mut()) {
                let (mut head, tail) = rest.split_at(m as usize);
                acc = acc.join(f(c, co, &mut head, &mut work));
                rest = tail;
            }
            acc
        } else {
            let mid = lo + (hi - lo) / 2;
            let (left, right) = out.split_at((first[mid] - first[lo]) as usize);
            let (cl, cr) = cells_out.split_at_mut(mid - lo);
            let (a, b) = rayon::join(
                || rec(lo, mid, first, count, cl, left, grain, scratch, f),
                || rec(mid, hi, first, count, cr, right, grain, scratch, f),
            );
            a.join(b)
        }
    }
    let cells = first.len();
    if cells == 0 {
        return PassSummary::EMPTY;
    }
    assert_eq!(cells_out.len(), cells, "one output per cell");
    // About a chunk of spheres per task (cells hold 8–16 spheres).
    let grain = if ex.serial(out.fx.len()) {
        cells
    } else {
        (ex.chunk() / 12).max(1)
    };
    rec(0, cells, first, count, cells_out, out, grain, &scratch, &f)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builders;
    use crate::builders::xorshift;
    use crate::config::Config;
    use crate::laws::agarose::{self, Agarose};
    use crate::laws::bending::Bending;
    use crate::laws::hertz;
    use crate::laws::stretching::Stretching;
    use crate::laws::ForceTerm;
    use crate::simulation::Simulation;
    use crate::state::State;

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
        let e_star = sim.context().cell_e_star;
        let mut out = vec![Vec::new(); n];
        for (k, &i) in order.iter().enumerate() {
            for &j in &order[k + 1..] {
                if s.x[j] - s.x[i] >= 2.0 * a {
                    break;
                }
                let d = s.position(i) - s.position(j);
                let r = d.length();
                if s.owner[i] != s.owner[j] && r < 2.0 * a && r > 0.0 {
                    let f = hertz::force(e_star, 0.5 * a, 2.0 * a - r);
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
            let cap = agarose::friction_force(
                aps,
                sim.friction_coefficient(),
                load / aps,
                ctx.agarose_modulus,
                alpha,
            );
            // The pass computes k·N for α = 1 (the area cancels): equal up to rounding.
            assert!((sim.friction_cap()[i] - cap).abs() <= 4.0 * f64::EPSILON * cap);
        }
        (in_contact, contacts.iter().map(Vec::len).sum())
    }
}
