//! Growth and division as events on the state (MODEL.md M3). Rest lengths grow linearly with a
//! per-cell noisy rate; when a cell's length calls for another sphere its centres are re-sampled
//! evenly by arc length along its centre-line (`cell.resampling`); at twice the birth length it
//! divides into two daughters on the two halves of the mother's centre-line, their facing end
//! spheres just touching (M3; `cell.division = "keep_strain"` is accepted by the configuration
//! but not implemented here: it divides the same way). The division
//! synchrony of lineage trees ([`synchrony`]) calibrates the growth noise (decision 0014).
//! Events are applied in cell order in one pass that rebuilds the arrays into a
//! scratch state (no allocation once capacities have grown), so random draws happen in a fixed
//! order and a run is reproducible from its seed.

use crate::state::State;
use glam::DVec3;
use rand::Rng;

/// The distribution of the growth-rate noise.
pub use crate::config::NoiseDistribution;
/// How new sphere centres are placed at insertion and division.
pub use crate::config::Resampling;

#[derive(Clone, Copy, Debug)]
pub struct GrowthParams {
    pub resampling: Resampling,
    pub birth_length: f64,
    pub diameter: f64,
    pub spheres_at_birth: usize,
    /// Doubling time τ (h).
    pub doubling_time: f64,
    /// Width of ξ: the half-width of U[−noise, noise], or the standard deviation of the
    /// Gaussian truncated at ±3·noise.
    pub noise: f64,
    pub distribution: NoiseDistribution,
}

impl GrowthParams {
    /// The growth law of a configuration.
    pub fn from_config(c: &crate::config::Config) -> Self {
        Self {
            resampling: c.cell.resampling,
            birth_length: c.cell.birth_length,
            diameter: c.cell.diameter,
            spheres_at_birth: c.cell.spheres_at_birth,
            doubling_time: c.cell.doubling_time_min / 60.0,
            noise: c.cell.growth_noise,
            distribution: c.cell.growth_noise_distribution,
        }
    }

    /// Number of spheres for rest length ℓ: n_b + ⌊n_b(ℓ − ℓ_b)/ℓ_b⌋, at most 2n_b − 1.
    pub fn spheres_for(&self, length: f64) -> usize {
        let nb = self.spheres_at_birth;
        let extra = (nb as f64 * (length - self.birth_length) / self.birth_length).floor();
        (nb as i64 + extra as i64).clamp(nb as i64, 2 * nb as i64 - 1) as usize
    }

    /// A newborn cell's growth rate dℓ/dt = ℓ_b(1+ξ)/τ (µm/h).
    pub fn draw_rate<R: Rng>(&self, rng: &mut R) -> f64 {
        self.birth_length * (1.0 + self.draw_noise(rng)) / self.doubling_time
    }

    /// One draw of ξ.
    pub fn draw_noise<R: Rng>(&self, rng: &mut R) -> f64 {
        if self.noise <= 0.0 {
            return 0.0;
        }
        match self.distribution {
            NoiseDistribution::Uniform => rng.gen_range(-self.noise..=self.noise),
            NoiseDistribution::Gaussian => loop {
                let z: f64 = rng.sample(rand_distr::StandardNormal);
                if z.abs() <= 3.0 {
                    break self.noise * z;
                }
            },
        }
    }
}

/// What one event pass did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Events {
    pub insertions: usize,
    pub divisions: usize,
}

impl Events {
    pub fn any(&self) -> bool {
        self.insertions + self.divisions > 0
    }
}

/// Advances every rest length by dt.
pub fn grow(s: &mut State, dt: f64) {
    for (l, r) in s.rest_length.iter_mut().zip(&s.growth_rate) {
        *l += r * dt;
    }
}

/// Places `out.len()` points evenly by arc length on [s_a, s_b] of the polyline `pts`,
/// interpolating `vals` (e.g. velocities) the same way.
pub fn resample(
    pts: &[DVec3],
    vals: &[DVec3],
    s_a: f64,
    s_b: f64,
    out: &mut [DVec3],
    out_vals: &mut [DVec3],
) {
    let m = out.len();
    let mut seg = 0usize;
    let mut seg_start = 0.0;
    let mut seg_len = if pts.len() > 1 {
        (pts[1] - pts[0]).length()
    } else {
        0.0
    };
    for k in 0..m {
        let t = if m == 1 {
            0.5
        } else {
            k as f64 / (m - 1) as f64
        };
        let target = s_a + t * (s_b - s_a);
        while seg + 2 < pts.len() && target > seg_start + seg_len {
            seg_start += seg_len;
            seg += 1;
            seg_len = (pts[seg + 1] - pts[seg]).length();
        }
        if pts.len() == 1 {
            out[k] = pts[0];
            out_vals[k] = vals[0];
            continue;
        }
        let u = if seg_len > 0.0 {
            ((target - seg_start) / seg_len).clamp(0.0, 1.0)
        } else {
            0.0
        };
        out[k] = pts[seg].lerp(pts[seg + 1], u);
        out_vals[k] = vals[seg].lerp(vals[seg + 1], u);
    }
}

/// Places `out.len()` points evenly in the *material* coordinate u ∈ [u_a, u_b] of the chain
/// `pts` (sphere j sits at u = j/(n−1)), interpolating linearly between neighbouring spheres:
/// the local strain of the chain is carried over to the new bonds, so a non-uniformly compressed
/// cell keeps its force profile (see docs/decisions/0003-resampling.md).
pub fn resample_material(
    pts: &[DVec3],
    vals: &[DVec3],
    u_a: f64,
    u_b: f64,
    out: &mut [DVec3],
    out_vals: &mut [DVec3],
) {
    let m = out.len();
    let last = pts.len() - 1;
    for k in 0..m {
        let t = if m == 1 {
            0.5
        } else {
            k as f64 / (m - 1) as f64
        };
        let u = (u_a + t * (u_b - u_a)).clamp(0.0, 1.0) * last as f64;
        let j = (u.floor() as usize).min(last.saturating_sub(1));
        let f = u - j as f64;
        if last == 0 {
            out[k] = pts[0];
            out_vals[k] = vals[0];
        } else {
            out[k] = pts[j].lerp(pts[j + 1], f);
            out_vals[k] = vals[j].lerp(vals[j + 1], f);
        }
    }
}

/// Material coordinate u ∈ [0, 1] of the point at arc length `s` along the chain `pts`.
pub fn material_at_arc_length(pts: &[DVec3], s: f64) -> f64 {
    let last = pts.len() - 1;
    if last == 0 {
        return 0.0;
    }
    let mut acc = 0.0;
    for j in 0..last {
        let l = (pts[j + 1] - pts[j]).length();
        if acc + l >= s {
            let f = if l > 0.0 { (s - acc) / l } else { 0.0 };
            return (j as f64 + f.clamp(0.0, 1.0)) / last as f64;
        }
        acc += l;
    }
    1.0
}

/// Length of the polyline through `pts`.
pub fn polyline_length(pts: &[DVec3]) -> f64 {
    pts.windows(2).map(|w| (w[1] - w[0]).length()).sum()
}

/// Scratch buffers for the event pass.
#[derive(Clone, Debug, Default)]
pub struct EventScratch {
    pub next: State,
    /// For each cell of the new state, the index of the cell it came from.
    pub origin: Vec<u32>,
    pts: Vec<DVec3>,
    vels: Vec<DVec3>,
    out: Vec<DVec3>,
    out_v: Vec<DVec3>,
    /// (Morton key, id, cell) of each cell, for the spatial order.
    keys: Vec<(u64, u64, u32)>,
    sorted: State,
    sorted_origin: Vec<u32>,
}

/// Side of the grid on which cell centres are quantised for the spatial order (µm): about a
/// cell's width, so that neighbouring cells get nearby keys.
pub const SORT_GRID: f64 = 1.0;

/// Interleaves the bits of two 32-bit integers (Z-order).
fn morton(x: u32, y: u32) -> u64 {
    fn spread(v: u32) -> u64 {
        let mut v = v as u64;
        v = (v | (v << 16)) & 0x0000_FFFF_0000_FFFF;
        v = (v | (v << 8)) & 0x00FF_00FF_00FF_00FF;
        v = (v | (v << 4)) & 0x0F0F_0F0F_0F0F_0F0F;
        v = (v | (v << 2)) & 0x3333_3333_3333_3333;
        v = (v | (v << 1)) & 0x5555_5555_5555_5555;
        v
    }
    spread(x) | (spread(y) << 1)
}

/// The Z-order key of a point (x, y), quantised on [`SORT_GRID`].
pub fn spatial_key(x: f64, y: f64) -> u64 {
    // Offset so that any colony of less than ±2·10⁹ µm maps to non-negative cells.
    let q = |v: f64| ((v / SORT_GRID).floor() + 2.0e9).clamp(0.0, u32::MAX as f64) as u32;
    morton(q(x), q(y))
}

/// Writes into `out` the cells of `s` in Z-order of their centres (ties by id), and into
/// `order` the old index of each new cell. Neighbours in space become neighbours in memory, so
/// the pair passes touch fewer cache lines; the order depends on the state alone, so it is the
/// same for any number of threads.
pub fn sort_cells_spatially(
    s: &State,
    keys: &mut Vec<(u64, u64, u32)>,
    order: &mut Vec<u32>,
    out: &mut State,
) {
    keys.clear();
    keys.extend((0..s.cells()).map(|c| {
        let (x, y) = s.cell_centre(c);
        (spatial_key(x, y), s.id[c], c as u32)
    }));
    keys.sort_unstable();
    out.clear();
    out.time = s.time;
    out.next_id = s.next_id;
    order.clear();
    for &(_, _, c) in keys.iter() {
        let c = c as usize;
        let (f, n) = (s.first[c] as usize, s.count[c] as usize);
        let nc = out.first.len() as u32;
        out.first.push(out.x.len() as u32);
        out.count.push(n as u32);
        out.rest_length.push(s.rest_length[c]);
        out.growth_rate.push(s.growth_rate[c]);
        out.id.push(s.id[c]);
        out.parent.push(s.parent[c]);
        out.founder.push(s.founder[c]);
        out.birth_time.push(s.birth_time[c]);
        for (dst, src) in [
            (&mut out.x, &s.x),
            (&mut out.y, &s.y),
            (&mut out.z, &s.z),
            (&mut out.vx, &s.vx),
            (&mut out.vy, &s.vy),
            (&mut out.vz, &s.vz),
            (&mut out.fx, &s.fx),
            (&mut out.fy, &s.fy),
            (&mut out.fz, &s.fz),
        ] {
            dst.extend_from_slice(&src[f..f + n]);
        }
        out.owner.extend(std::iter::repeat_n(nc, n));
        order.push(c as u32);
    }
}

/// Applies insertions and divisions due at the current rest lengths. Returns what happened;
/// when something did, `s` is replaced by the rebuilt state and `scratch.origin` maps new cells
/// to old ones.
pub fn apply_events<R: Rng>(
    s: &mut State,
    scratch: &mut EventScratch,
    p: &GrowthParams,
    rng: &mut R,
) -> Events {
    let due = (0..s.cells()).any(|c| {
        s.rest_length[c] >= 2.0 * p.birth_length
            || p.spheres_for(s.rest_length[c]) > s.count[c] as usize
    });
    if !due {
        return Events::default();
    }
    let mut ev = Events::default();
    let EventScratch {
        next,
        origin,
        pts,
        vels,
        out,
        out_v,
        keys,
        sorted,
        sorted_origin,
    } = scratch;
    next.clear();
    next.time = s.time;
    next.next_id = s.next_id;
    origin.clear();
    for c in 0..s.cells() {
        pts.clear();
        vels.clear();
        for i in s.range(c) {
            pts.push(s.position(i));
            vels.push(s.velocity(i));
        }
        let l = s.rest_length[c];
        if l >= 2.0 * p.birth_length {
            ev.divisions += 1;
            push_daughters(s, c, pts, vels, p, rng, next, out, out_v);
            origin.extend([c as u32; 2]);
        } else {
            ev.insertions += push_grown(s, c, pts, vels, p, next, out, out_v) as usize;
            origin.push(c as u32);
        }
    }
    if ev.divisions > 0 {
        // New cells: restore the spatial order (cells drift slowly, so the order kept between
        // divisions stays nearly spatial).
        sort_cells_spatially(next, keys, sorted_origin, sorted);
        for o in sorted_origin.iter_mut() {
            *o = origin[*o as usize];
        }
        std::mem::swap(next, sorted);
        std::mem::swap(origin, sorted_origin);
    }
    std::mem::swap(s, next);
    ev
}

/// The two daughters of cell `c` of `s` (its spheres `pts`, `vels`), pushed onto `next`.
#[allow(clippy::too_many_arguments)]
fn push_daughters<R: Rng>(
    s: &State,
    c: usize,
    pts: &[DVec3],
    vels: &[DVec3],
    p: &GrowthParams,
    rng: &mut R,
    next: &mut State,
    out: &mut Vec<DVec3>,
    out_v: &mut Vec<DVec3>,
) {
    let a = 0.5 * p.diameter;
    let lc = polyline_length(pts);
    let half = 0.5 * lc;
    // Facing end spheres just touch: a gap of 2a between the daughters' end centres.
    let mid_lo = (half - a).max(0.25 * lc);
    let mid_hi = (half + a).min(0.75 * lc);
    let nb = p.spheres_at_birth;
    // Half the mother's rest length each: she passed 2ℓ_b within the last step, and the
    // growth beyond it (up to one step's) is kept, so that the colony's growth does not
    // depend on the step (at the overdamped scheme's longest steps it lost ~0.15 % of a cell a
    // generation, decision 0030).
    let length = 0.5 * s.rest_length[c];
    for (sa, sb) in [(0.0, mid_lo), (mid_hi, lc)] {
        out.resize(nb, DVec3::ZERO);
        out_v.resize(nb, DVec3::ZERO);
        // Daughters are placed evenly by arc length (MODEL.md M3) whatever the insertion
        // rule: they are new cells with their own rest length, and the material rule would
        // concentrate the removed 2a of centre-line in the mother's most compressed middle (a
        // force spike several times the load).
        resample(pts, vels, sa, sb, out, out_v);
        let rate = p.draw_rate(rng);
        let id = next.next_id;
        next.next_id += 1;
        next.push_cell(out, out_v, length, rate, id, s.id[c], s.founder[c], s.time);
    }
}

/// Cell `c` of `s` as it continues, pushed onto `next`: with one more sphere, re-sampled by
/// `cell.resampling`, when its length calls for it (returns true), else as it is.
#[allow(clippy::too_many_arguments)]
fn push_grown(
    s: &State,
    c: usize,
    pts: &[DVec3],
    vels: &[DVec3],
    p: &GrowthParams,
    next: &mut State,
    out: &mut Vec<DVec3>,
    out_v: &mut Vec<DVec3>,
) -> bool {
    let l = s.rest_length[c];
    let n_new = p.spheres_for(l);
    let grows = n_new > s.count[c] as usize;
    let (x, v) = if grows {
        let lc = polyline_length(pts);
        out.resize(n_new, DVec3::ZERO);
        out_v.resize(n_new, DVec3::ZERO);
        match p.resampling {
            Resampling::ArcLength => resample(pts, vels, 0.0, lc, out, out_v),
            Resampling::Material => resample_material(pts, vels, 0.0, 1.0, out, out_v),
        }
        (&out[..], &out_v[..])
    } else {
        (pts, vels)
    };
    next.push_cell(
        x,
        v,
        l,
        s.growth_rate[c],
        s.id[c],
        s.parent[c],
        s.founder[c],
        s.birth_time[c],
    );
    grows
}

/// After [`apply_events`]: for every sphere of the new state `new`, the sphere of the old
/// state `old` it came from (`origin` maps new cells to old ones), into `out`. A cell that kept
/// its spheres maps one to one; a cell that gained a sphere, or a daughter, maps each new
/// sphere to the nearest sphere of the old cell. Used to carry per-sphere and per-contact
/// quantities (the friction solve's warm start) across the renumbering.
pub fn sphere_origins(new: &State, old: &State, origin: &[u32], out: &mut Vec<u32>) {
    out.clear();
    for (c, &o) in origin.iter().enumerate().take(new.cells()) {
        let o = o as usize;
        let r_old = old.range(o);
        let r_new = new.range(c);
        if new.id[c] == old.id[o] && r_new.len() == r_old.len() {
            out.extend(r_old.start as u32..r_old.end as u32);
            continue;
        }
        for i in r_new {
            let p = new.position(i);
            let mut best = (f64::INFINITY, r_old.start);
            for j in r_old.clone() {
                let d = (old.position(j) - p).length_squared();
                if d < best.0 {
                    best = (d, j);
                }
            }
            out.push(best.1 as u32);
        }
    }
}

/// The spread of one division round of a lineage ([`synchrony`]).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct RoundSpread {
    /// Generation g: the divisions of the cells g − 1 divisions away from the founder.
    pub generation: usize,
    /// Divisions in the round (per colony) and colonies averaged.
    pub divisions: usize,
    pub colonies: usize,
    /// Mean division time of the round (min) and its standard deviation within a colony,
    /// averaged over the colonies (min).
    pub mean_min: f64,
    pub sd_min: f64,
    /// The division rate's modulation at the cycle frequency, |⟨exp(2πi·t/T)⟩| with T the
    /// round's mean time over g: 1 for a sharp round, 0 once rounds have merged (for a
    /// Gaussian spread σ it is exp(−2π²σ²/T²)).
    pub modulation: f64,
}

/// Division synchrony of `colonies` lineage trees grown from one founder at birth (t = 0) by
/// the growth law alone, to `generations` rounds. In this model a cell's cycle time is
/// ℓ_b/rate = τ/(1 + ξ) whatever the mechanics, so these are the division times of a
/// simulated colony in distribution (MODEL.md M3: the paper says its noise "lost synchrony in
/// cell division after about 10 generations"; decision 0014 chooses the noise by this).
pub fn synchrony<R: Rng>(
    p: &GrowthParams,
    generations: usize,
    colonies: usize,
    rng: &mut R,
) -> Vec<RoundSpread> {
    let g_max = generations.clamp(1, 20);
    let mut sums = vec![(0.0f64, 0.0f64, 0.0f64); g_max];
    for _ in 0..colonies {
        // Division times of the current generation's cells (min).
        let mut births = vec![0.0f64];
        for sum in sums.iter_mut() {
            let divisions: Vec<f64> = births
                .iter()
                .map(|&b| b + 60.0 * p.birth_length / p.draw_rate(rng))
                .collect();
            let n = divisions.len() as f64;
            let mean = divisions.iter().sum::<f64>() / n;
            let var = divisions.iter().map(|t| (t - mean).powi(2)).sum::<f64>() / n;
            sum.0 += mean;
            sum.1 += var.sqrt();
            sum.2 += var;
            births = divisions.iter().flat_map(|&t| [t, t]).collect();
        }
    }
    let k = colonies.max(1) as f64;
    let mut out = Vec::with_capacity(g_max);
    for (g, &(m, sd, _)) in sums.iter().enumerate() {
        let mean = m / k;
        let sd = sd / k;
        let period = mean / (g + 1) as f64;
        out.push(RoundSpread {
            generation: g + 1,
            divisions: 1 << g,
            colonies,
            mean_min: mean,
            sd_min: sd,
            modulation: (-2.0 * std::f64::consts::PI.powi(2) * (sd / period).powi(2)).exp(),
        });
    }
    out
}

/// [`synchrony`] with the run's random stream (ChaCha8) from `seed`.
pub fn synchrony_from_seed(
    p: &GrowthParams,
    generations: usize,
    colonies: usize,
    seed: u64,
) -> Vec<RoundSpread> {
    use rand::SeedableRng;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    synchrony(p, generations, colonies, &mut rng)
}

/// The first generation whose round's modulation falls below `threshold` (none within
/// `rounds`).
pub fn synchrony_lost_at(rounds: &[RoundSpread], threshold: f64) -> Option<usize> {
    rounds
        .iter()
        .find(|r| r.modulation < threshold)
        .map(|r| r.generation)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn params() -> GrowthParams {
        GrowthParams {
            resampling: Resampling::Material,
            birth_length: 3.47,
            diameter: 1.4,
            spheres_at_birth: 8,
            doubling_time: 1.0 / 3.0,
            noise: 0.1,
            distribution: NoiseDistribution::Uniform,
        }
    }

    #[test]
    fn sphere_count_law() {
        let p = params();
        assert_eq!(p.spheres_for(3.47), 8);
        assert_eq!(p.spheres_for(3.47 * (1.0 + 1.0 / 8.0) + 1e-9), 9);
        assert_eq!(p.spheres_for(2.0 * 3.47 - 1e-9), 15);
        assert_eq!(p.spheres_for(2.0 * 3.47), 15);
    }

    #[test]
    fn resample_keeps_ends_and_spacing() {
        let pts: Vec<DVec3> = (0..8)
            .map(|k| DVec3::new(k as f64 * 0.3, 0.0, 0.7))
            .collect();
        let v = pts.clone();
        let mut out = vec![DVec3::ZERO; 9];
        let mut ov = vec![DVec3::ZERO; 9];
        resample(&pts, &v, 0.0, 2.1, &mut out, &mut ov);
        assert!((out[0] - pts[0]).length() < 1e-12);
        assert!((out[8] - pts[7]).length() < 1e-12);
        for w in out.windows(2) {
            assert!(((w[1] - w[0]).length() - 2.1 / 8.0).abs() < 1e-12);
        }
        // Velocities interpolated like positions.
        assert!((ov[4] - out[4]).length() < 1e-12);
    }

    #[test]
    fn material_resampling_keeps_the_strain_profile() {
        // Bonds 0.3, 0.3, 0.2, 0.2 (compressed second half): the new chain of 9 spheres on the
        // same material range has bonds in the same 3:2 proportion where they fall.
        let mut pts = vec![DVec3::ZERO];
        for b in [0.3, 0.3, 0.3, 0.3, 0.2, 0.2, 0.2, 0.2] {
            let last = *pts.last().unwrap();
            pts.push(last + DVec3::new(b, 0.0, 0.0));
        }
        let v = pts.clone();
        let mut out = vec![DVec3::ZERO; 5];
        let mut ov = vec![DVec3::ZERO; 5];
        resample_material(&pts, &v, 0.0, 1.0, &mut out, &mut ov);
        let bonds: Vec<f64> = out.windows(2).map(|w| (w[1] - w[0]).length()).collect();
        assert!(
            (bonds[0] - 0.6).abs() < 1e-12 && (bonds[3] - 0.4).abs() < 1e-12,
            "{bonds:?}"
        );
        assert!((material_at_arc_length(&pts, 1.2) - 0.5).abs() < 1e-12);
    }

    /// One unstrained straight cell of rest length `l` and 15 spheres, on the glass.
    fn straight_mother(p: &GrowthParams, l: f64) -> State {
        let mut s = State::default();
        let n = 15;
        let s0 = (l - p.diameter) / (n - 1) as f64;
        let pts: Vec<DVec3> = (0..n)
            .map(|k| DVec3::new(k as f64 * s0, 0.0, 0.7))
            .collect();
        s.push_cell(&pts, &vec![DVec3::ZERO; n], l, 1.0, 0, u64::MAX, 0, 0.0);
        s
    }

    /// A mother that passed 2ℓ_b within a step keeps the excess: her daughters share her rest
    /// length, so that no growth is lost at a division whatever the step.
    #[test]
    fn a_division_keeps_the_growth_past_the_division_length() {
        let p = params();
        let l = 2.0 * p.birth_length + 0.02;
        let mut s = straight_mother(&p, l);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        apply_events(&mut s, &mut EventScratch::default(), &p, &mut rng);
        assert_eq!(s.cells(), 2);
        for c in 0..2 {
            assert_eq!(s.rest_length[c], 0.5 * l);
        }
        assert!((s.rest_length.iter().sum::<f64>() - l).abs() < 1e-15);
    }

    #[test]
    fn division_makes_two_unstrained_touching_daughters() {
        let p = params();
        let l = 2.0 * p.birth_length;
        let mut s = straight_mother(&p, l);
        s.next_id = 1;
        let mut scratch = EventScratch::default();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let ev = apply_events(&mut s, &mut scratch, &p, &mut rng);
        assert_eq!(
            ev,
            Events {
                insertions: 0,
                divisions: 1
            }
        );
        assert_eq!(s.cells(), 2);
        assert_eq!(s.spheres(), 16);
        let rest = (p.birth_length - p.diameter) / 7.0;
        for c in 0..2 {
            let r = s.range(c);
            for i in r.start..r.end - 1 {
                assert!(((s.position(i + 1) - s.position(i)).length() - rest).abs() < 1e-9);
            }
        }
        let gap = (s.position(8) - s.position(7)).length();
        assert!(
            (gap - p.diameter).abs() < 1e-9,
            "facing spheres just touch: {gap}"
        );
        assert_eq!(s.parent, vec![0, 0]);
        assert_eq!(s.id, vec![1, 2]);
        // Total rest length conserved: 2ℓ_b → ℓ_b + ℓ_b.
        assert!((s.rest_length.iter().sum::<f64>() - l).abs() < 1e-12);
        // Daughters draw new rates within the noise band.
        for &g in &s.growth_rate {
            assert!(g >= p.birth_length * 0.9 / p.doubling_time - 1e-12);
            assert!(g <= p.birth_length * 1.1 / p.doubling_time + 1e-12);
        }
    }

    #[test]
    fn morton_interleaves_x_in_even_bits() {
        assert_eq!(morton(0, 0), 0);
        assert_eq!(morton(1, 0), 1);
        assert_eq!(morton(0, 1), 2);
        assert_eq!(morton(3, 3), 15);
        assert_eq!(morton(u32::MAX, 0), 0x5555_5555_5555_5555);
    }

    #[test]
    fn spatial_sort_is_a_permutation_along_the_curve() {
        // 30 two-sphere cells scattered by a fixed linear congruential sequence.
        let mut s = State::default();
        let mut r = 12345u64;
        let mut next = || {
            r = r
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (r >> 11) as f64 / (1u64 << 53) as f64 * 40.0 - 20.0
        };
        for c in 0..30u64 {
            let (x, y) = (next(), next());
            let p = [DVec3::new(x, y, 0.7), DVec3::new(x + 0.5, y, 0.7)];
            let v = [DVec3::new(c as f64, 0.0, 0.0), DVec3::ZERO];
            s.push_cell(&p, &v, 1.9 + c as f64 * 0.01, 0.1, 100 + c, c, 0, 0.5);
        }
        let (mut keys, mut order, mut out) = (Vec::new(), Vec::new(), State::default());
        sort_cells_spatially(&s, &mut keys, &mut order, &mut out);
        assert_eq!(out.cells(), s.cells());
        assert_eq!(out.spheres(), s.spheres());
        let mut seen = order.clone();
        seen.sort();
        assert_eq!(
            seen,
            (0..30).collect::<Vec<u32>>(),
            "every cell exactly once"
        );
        let mut last = 0;
        for (new, &old) in order.iter().enumerate() {
            let old = old as usize;
            // Every per-cell and per-sphere datum travels with its cell.
            assert_eq!(out.id[new], s.id[old]);
            assert_eq!(out.parent[new], s.parent[old]);
            assert_eq!(out.rest_length[new], s.rest_length[old]);
            for (i, j) in out.range(new).zip(s.range(old)) {
                assert_eq!(out.position(i), s.position(j));
                assert_eq!(out.velocity(i), s.velocity(j));
                assert_eq!(out.owner[i] as usize, new);
            }
            // Keys never decrease along the new order.
            let (x, y) = out.cell_centre(new);
            let k = spatial_key(x, y);
            assert!(k >= last);
            last = k;
        }
    }

    #[test]
    fn origin_follows_the_cells_through_the_spatial_sort() {
        let p = params();
        let mut s = State::default();
        let n = 15;
        for (k, (x0, l)) in [
            (30.0, p.birth_length),
            (0.0, 2.0 * p.birth_length),
            (-30.0, p.birth_length),
        ]
        .into_iter()
        .enumerate()
        {
            let m = if l > p.birth_length { n } else { 8 };
            let s0 = (l - p.diameter) / (m - 1) as f64;
            let pts: Vec<DVec3> = (0..m)
                .map(|j| DVec3::new(x0 + j as f64 * s0, x0, 0.7))
                .collect();
            s.push_cell(
                &pts,
                &vec![DVec3::ZERO; m],
                l,
                1.0,
                10 + k as u64,
                u64::MAX,
                0,
                0.0,
            );
        }
        s.next_id = 20;
        let old = s.clone();
        let mut scratch = EventScratch::default();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let ev = apply_events(&mut s, &mut scratch, &p, &mut rng);
        assert_eq!(ev.divisions, 1);
        assert_eq!(s.cells(), 4);
        // The sort moved the cell at (−30, −30) to the front.
        assert_eq!(s.id[0], 12);
        for (c, &o) in scratch.origin.iter().enumerate() {
            let o = o as usize;
            assert!(
                s.id[c] == old.id[o] || s.parent[c] == old.id[o],
                "cell {c} (id {}) does not come from cell {o} (id {})",
                s.id[c],
                old.id[o]
            );
        }
    }

    /// The spread of round g within a colony is τ·SD(ξ)·√(g − 2 + 2^(1−g)) to first order
    /// (two cells of round g share the cycles of their common ancestors: the founder's is
    /// shared by all, the next by halves, …): checked for both distributions, and the
    /// paper's "lost synchrony after about 10 generations" picks the Gaussian.
    #[test]
    fn synchrony_spread_grows_as_the_square_root_of_the_generation() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for (dist, sd_xi) in [
            (NoiseDistribution::Uniform, 0.1 / 3f64.sqrt()),
            (NoiseDistribution::Gaussian, 0.1),
        ] {
            let p = GrowthParams {
                distribution: dist,
                ..params()
            };
            let r = synchrony(&p, 16, 40, &mut rng);
            let tau = 60.0 * p.doubling_time;
            for g in [4usize, 8, 12, 16] {
                let gf = g as f64;
                let want = tau * sd_xi * (gf - 2.0 + 2f64.powf(1.0 - gf)).sqrt();
                let got = r[g - 1].sd_min;
                assert!(
                    (got - want).abs() < 0.15 * want,
                    "{dist:?} g {g}: {got} vs {want}"
                );
            }
            let lost = synchrony_lost_at(&r, 0.1);
            match dist {
                NoiseDistribution::Uniform => assert_eq!(lost, None, "uniform ±10 %"),
                NoiseDistribution::Gaussian => {
                    let g = lost.expect("gaussian SD 10 % loses synchrony");
                    assert!((11..=16).contains(&g), "lost at {g}");
                }
            }
        }
    }
}
