//! Hertzian contact between spheres of different cells (MODEL.md M5):
//! F = (4/3)·E*·√(a/2)·δ^(3/2), δ = 2a − r, E* = E_b / (2(1 − ν²)).

use super::{ForceContext, ForceTerm};
use glam::DVec3;

/// Contact modulus of two identical materials, E* = E / (2(1 − ν²)).
pub fn contact_modulus(youngs_modulus: f64, poisson: f64) -> f64 {
    youngs_modulus / (2.0 * (1.0 - poisson * poisson))
}

/// Hertz force magnitude for overlap δ ≥ 0 and effective radius R_eff (nN).
#[inline]
pub fn force(e_star: f64, r_eff: f64, overlap: f64) -> f64 {
    if overlap <= 0.0 {
        0.0
    } else {
        4.0 / 3.0 * e_star * r_eff.sqrt() * overlap * overlap.sqrt()
    }
}

/// Hertz energy (2/5)·(4/3)·E*·√R·δ^(5/2), for the collision test.
pub fn energy(e_star: f64, r_eff: f64, overlap: f64) -> f64 {
    if overlap <= 0.0 {
        0.0
    } else {
        8.0 / 15.0 * e_star * r_eff.sqrt() * overlap.powf(2.5)
    }
}

/// (4/3)·E*·√(a/2) for sphere radius a, so that F = pre·δ^(3/2).
#[inline]
pub fn prefactor(e_star: f64, radius: f64) -> f64 {
    4.0 / 3.0 * e_star * (0.5 * radius).sqrt()
}

/// The contact of sphere i (at pi) with sphere j (at pj): [unit normal from j to i, Hertz force
/// magnitude]. The force is > 0 for every overlap (δ ≥ one ulp of 2a gives ≥ 1e-22 nN), so
/// `[3] > 0` marks a contact; a pair that does not touch has force 0 and a finite normal
/// (zeros for coincident centres) that no caller reads. Swapping i and j negates the normal
/// exactly and keeps the magnitude bit for bit, which lets each pair be evaluated once.
///
/// Evaluated without a branch: about half the candidate pairs of a colony touch, so a branch on
/// the overlap is mispredicted about half the time, which cost more than the square roots and
/// the division it saved (measured).
#[inline]
pub fn pair(pi: [f64; 3], pj: [f64; 3], two_a: f64, pre: f64) -> [f64; 4] {
    let (dx, dy, dz) = (pi[0] - pj[0], pi[1] - pj[1], pi[2] - pj[2]);
    let r2 = dx * dx + dy * dy + dz * dz;
    let r = r2.sqrt();
    // Zero beyond contact; δ and so the force are the same bits as a branch on r < 2a gives.
    let overlap = (two_a - r).max(0.0);
    let apart = r2 > 0.0;
    let inv = if apart { 1.0 / r } else { 0.0 };
    let f = pre * overlap * overlap.sqrt();
    [dx * inv, dy * inv, dz * inv, if apart { f } else { 0.0 }]
}

/// [`pair`] for every pair (i[k], j[k]) of spheres at `pos` = [x, y, z]: `out[k]`.
///
/// On x86-64 with AVX2 (detected at run time) four pairs are evaluated at once. The arithmetic
/// is IEEE's either way, operation for operation (no fused multiply-adds; square root and
/// division are correctly rounded in both), so the results are the same bits as [`pair`]'s,
/// which the tests check.
///
/// # Panics
/// If the slices differ in length or an index is out of range of `pos`.
pub fn pairs(out: &mut [[f64; 4]], i: &[u32], j: &[u32], pos: [&[f64]; 3], two_a: f64, pre: f64) {
    assert!(
        out.len() == i.len() && out.len() == j.len(),
        "one output per pair"
    );
    #[cfg(target_arch = "x86_64")]
    {
        if crate::simd::avx2() {
            // SAFETY: the CPU has AVX2 (`simd::avx2` detected it).
            unsafe { pairs_avx2(out, [i, j], pos, two_a, pre) };
            return;
        }
    }
    pairs_scalar(out, [i, j], pos, two_a, pre);
}

fn pairs_scalar(out: &mut [[f64; 4]], ij: [&[u32]; 2], pos: [&[f64]; 3], two_a: f64, pre: f64) {
    let ([i, j], [x, y, z]) = (ij, pos);
    for ((o, &a), &b) in out.iter_mut().zip(i).zip(j) {
        let (a, b) = (a as usize, b as usize);
        *o = pair([x[a], y[a], z[a]], [x[b], y[b], z[b]], two_a, pre);
    }
}

/// [`pair`], four pairs at a time: the same operations in the same order, lane by lane.
///
/// # Safety
/// The CPU must have AVX2. (Every index is checked against the position arrays before it is
/// gathered.)
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn pairs_avx2(
    out: &mut [[f64; 4]],
    ij: [&[u32]; 2],
    pos: [&[f64]; 3],
    two_a: f64,
    pre: f64,
) {
    use std::arch::x86_64::*;
    let ([i, j], [x, y, z]) = (ij, pos);
    let n = out.len();
    let two = _mm256_set1_pd(two_a);
    let pre_v = _mm256_set1_pd(pre);
    let zero = _mm256_setzero_pd();
    let one = _mm256_set1_pd(1.0);
    let len = x.len().min(y.len()).min(z.len());
    // The largest index that may be gathered (indices are compared as unsigned).
    let top = _mm_set1_epi32(len.saturating_sub(1).min(u32::MAX as usize) as u32 as i32);
    let mut k = 0;
    while k + 4 <= n {
        // SAFETY: k + 4 ≤ n = len of out, i and j.
        let (vi, vj) = unsafe {
            (
                _mm_loadu_si128(i.as_ptr().add(k) as *const __m128i),
                _mm_loadu_si128(j.as_ptr().add(k) as *const __m128i),
            )
        };
        // Each index ≤ top, i.e. min(v, top) = v, lane by lane (unsigned).
        let ok_i = _mm_cmpeq_epi32(_mm_min_epu32(vi, top), vi);
        let ok_j = _mm_cmpeq_epi32(_mm_min_epu32(vj, top), vj);
        assert!(
            len > 0 && _mm_movemask_epi8(_mm_and_si128(ok_i, ok_j)) == 0xffff,
            "sphere index out of range"
        );
        // SAFETY: every gathered index is below the length of x, y and z (checked above).
        let (xi, yi, zi, xj, yj, zj) = unsafe {
            (
                _mm256_i32gather_pd::<8>(x.as_ptr(), vi),
                _mm256_i32gather_pd::<8>(y.as_ptr(), vi),
                _mm256_i32gather_pd::<8>(z.as_ptr(), vi),
                _mm256_i32gather_pd::<8>(x.as_ptr(), vj),
                _mm256_i32gather_pd::<8>(y.as_ptr(), vj),
                _mm256_i32gather_pd::<8>(z.as_ptr(), vj),
            )
        };
        let dx = _mm256_sub_pd(xi, xj);
        let dy = _mm256_sub_pd(yi, yj);
        let dz = _mm256_sub_pd(zi, zj);
        let r2 = _mm256_add_pd(
            _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)),
            _mm256_mul_pd(dz, dz),
        );
        let r = _mm256_sqrt_pd(r2);
        // max(2a − r, 0): maxpd returns its second operand (0) for a NaN, as f64::max does.
        let overlap = _mm256_max_pd(_mm256_sub_pd(two, r), zero);
        let apart = _mm256_cmp_pd::<_CMP_GT_OQ>(r2, zero);
        let inv = _mm256_and_pd(apart, _mm256_div_pd(one, r));
        let f = _mm256_mul_pd(_mm256_mul_pd(pre_v, overlap), _mm256_sqrt_pd(overlap));
        let f = _mm256_and_pd(apart, f);
        let nx = _mm256_mul_pd(dx, inv);
        let ny = _mm256_mul_pd(dy, inv);
        let nz = _mm256_mul_pd(dz, inv);
        // Lanes to records: [nx, ny, nz, f] of pairs k … k + 3.
        let t0 = _mm256_unpacklo_pd(nx, ny);
        let t1 = _mm256_unpackhi_pd(nx, ny);
        let t2 = _mm256_unpacklo_pd(nz, f);
        let t3 = _mm256_unpackhi_pd(nz, f);
        // SAFETY: out[k..k + 4] is 16 consecutive f64.
        unsafe {
            let o = out.as_mut_ptr().add(k) as *mut f64;
            _mm256_storeu_pd(o, _mm256_permute2f128_pd::<0x20>(t0, t2));
            _mm256_storeu_pd(o.add(4), _mm256_permute2f128_pd::<0x20>(t1, t3));
            _mm256_storeu_pd(o.add(8), _mm256_permute2f128_pd::<0x31>(t0, t2));
            _mm256_storeu_pd(o.add(12), _mm256_permute2f128_pd::<0x31>(t1, t3));
        }
        k += 4;
    }
    pairs_scalar(&mut out[k..], [&i[k..], &j[k..]], pos, two_a, pre);
}

/// Calls `visit(j, unit normal from j to i, Hertz force magnitude)` for every sphere j of another
/// cell that overlaps sphere `i` (from the full neighbour rows: the reference form of the pass
/// the simulation evaluates pair by pair).
#[inline]
pub fn for_each_contact(i: usize, ctx: &ForceContext, mut visit: impl FnMut(u32, DVec3, f64)) {
    let s = ctx.state;
    let pi = [s.x[i], s.y[i], s.z[i]];
    let two_a = 2.0 * ctx.radius;
    let pre = prefactor(ctx.cell_e_star, ctx.radius);
    for j in ctx.neighbours.of(i) {
        let ju = j as usize;
        let [nx, ny, nz, fmag] = pair(pi, [s.x[ju], s.y[ju], s.z[ju]], two_a, pre);
        if fmag > 0.0 {
            visit(j, DVec3::new(nx, ny, nz), fmag);
        }
    }
}

pub struct Hertz;

impl ForceTerm for Hertz {
    fn name(&self) -> &'static str {
        "hertz"
    }

    #[inline]
    fn on_sphere(&self, i: usize, ctx: &ForceContext) -> DVec3 {
        let mut f = DVec3::ZERO;
        for_each_contact(i, ctx, |_, n, fmag| f += fmag * n);
        f
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The batched kernel (AVX2 where the CPU has it) gives [`pair`]'s bits for every pair:
    /// apart, touching, at exactly 2a, coincident, in random order and any remainder length.
    #[test]
    fn batched_pairs_are_the_scalar_bits() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let (two_a, pre) = (1.4, prefactor(250.0, 0.7));
        let n = 300;
        let mut x: Vec<f64> = (0..n).map(|_| rng.gen_range(-3.0..3.0)).collect();
        let mut y: Vec<f64> = (0..n).map(|_| rng.gen_range(-3.0..3.0)).collect();
        let z: Vec<f64> = (0..n).map(|_| rng.gen_range(0.3..1.1)).collect();
        // Exactly touching along x, and two coincident centres.
        (x[1], y[1]) = (x[0] + two_a, y[0]);
        (x[3], y[3]) = (x[2], y[2]);
        let mut z = z;
        (z[1], z[3]) = (z[0], z[2]);
        for len in [0, 1, 3, 4, 5, 8, 1001] {
            let mut i: Vec<u32> = (0..len).map(|_| rng.gen_range(0..n as u32)).collect();
            let mut j: Vec<u32> = (0..len).map(|_| rng.gen_range(0..n as u32)).collect();
            if len >= 4 {
                (i[0], j[0], i[1], j[1], i[2], j[2]) = (0, 1, 2, 3, 5, 5);
            }
            let mut out = vec![[7.0; 4]; len];
            pairs(&mut out, &i, &j, [&x, &y, &z], two_a, pre);
            let touching = out.iter().filter(|o| o[3] > 0.0).count();
            for k in 0..len {
                let (a, b) = (i[k] as usize, j[k] as usize);
                let want = pair([x[a], y[a], z[a]], [x[b], y[b], z[b]], two_a, pre);
                assert_eq!(out[k].map(f64::to_bits), want.map(f64::to_bits), "pair {k}");
            }
            if len == 1001 {
                assert!(
                    touching > 50 && touching < 950,
                    "both kinds tested: {touching}"
                );
            }
        }
    }

    /// An index past the positions is refused before anything is read (the AVX2 kernel
    /// gathers without bounds checks of its own).
    #[test]
    #[should_panic(expected = "out of")]
    fn batched_pairs_refuse_an_index_out_of_range() {
        let x = vec![0.0; 8];
        let mut out = vec![[0.0; 4]; 8];
        let i: Vec<u32> = (0..8).collect();
        let mut j: Vec<u32> = (0..8).rev().collect();
        j[2] = 8;
        pairs(&mut out, &i, &j, [&x, &x, &x], 1.4, 1.0);
    }

    #[test]
    fn force_matches_formula() {
        let e = contact_modulus(375.0, 0.5);
        assert!((e - 250.0).abs() < 1e-12);
        let f = force(e, 0.35, 0.1);
        let expected = 4.0 / 3.0 * 250.0 * 0.35f64.sqrt() * 0.1f64.powf(1.5);
        assert!((f - expected).abs() < 1e-12);
        assert_eq!(force(e, 0.35, -0.1), 0.0);
        // F = −dU/dr = dU/dδ
        let h = 1e-7;
        let num = (energy(e, 0.35, 0.1 + h) - energy(e, 0.35, 0.1 - h)) / (2.0 * h);
        assert!((num - f).abs() < 1e-6);
    }

    /// Head-on collision of two free spheres: momentum and energy conserved, they separate with
    /// the approach speed, and the largest overlap is Hertz's δ_max = (15 m* v² / (16 E* √R))^(2/5).
    #[test]
    fn head_on_collision() {
        let e = 250.0;
        let a = 0.7;
        let m = 1e-6;
        let v0 = 200.0; // µm/h each, approaching
        let mut x = [-0.75, 0.75];
        let mut v = [v0, -v0];
        let dt = 2e-8;
        let mut max_overlap: f64 = 0.0;
        for _ in 0..2_000_000 {
            let overlap = 2.0 * a - (x[1] - x[0]);
            let f = force(e, 0.5 * a, overlap);
            v[0] -= dt * f / m;
            v[1] += dt * f / m;
            x[0] += dt * v[0];
            x[1] += dt * v[1];
            max_overlap = max_overlap.max(overlap);
            if overlap < 0.0 && v[0] < 0.0 {
                break;
            }
        }
        assert!((v[0] + v[1]).abs() < 1e-9, "momentum");
        assert!((v[1] - v0).abs() / v0 < 1e-3, "elastic rebound: {}", v[1]);
        let m_red = m / 2.0;
        let rel = 2.0 * v0;
        let expected = (15.0 * m_red * rel * rel / (16.0 * e * (0.5 * a).sqrt())).powf(0.4);
        assert!(
            (max_overlap - expected).abs() / expected < 1e-3,
            "{max_overlap} vs {expected}"
        );
    }
}
