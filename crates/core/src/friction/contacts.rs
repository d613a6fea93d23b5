//! Cell–cell friction of every candidate pair of the half neighbour list, as one flat loop
//! over the pairs (as `hertz::pairs`), not a loop per row over each sphere's 0–5 contacts
//! (measured faster: W2's friction pass 20.6 → 17.9 ns per sphere-step). A pair that touches
//! (F_n > 0) gets the law of [`Prepared::force`] on the relative tangential kicked velocity,
//! exactly (the tests compare the bits); one that does not gets +0, which the drift's gather
//! adds without changing its sum.
//!
//! For the Coulomb law (the default) on x86-64 with AVX2 (decision 0010), each block of 64
//! pairs is scanned for those that touch (about half), and those are evaluated four per
//! instruction: the operations are IEEE's in the scalar law's order, without fused
//! multiply-adds, the stick-or-slide choice a select with both candidates computed.

use super::Prepared;
use crate::config::FrictionScheme;
use glam::DVec3;

/// Pairs per block of the vector kernel (the touching ones are listed, then evaluated).
#[cfg(target_arch = "x86_64")]
const BLOCK: usize = 64;

/// What the pairs read: for pair p its spheres `i[p] < j[p]` and the record [unit normal,
/// normal force] `nf[p]`; per sphere the kicked velocity `u` = [x, y, z], the start-of-step
/// velocity `v` (the explicit law only) and its contact count; per sum n of two counts the
/// law `laws[n]`; μ (the cap is μ·F_n).
pub struct Inputs<'a> {
    pub i: &'a [u32],
    pub j: &'a [u32],
    pub nf: &'a [[f64; 4]],
    pub u: [&'a [f64]; 3],
    pub v: [&'a [f64]; 3],
    pub count: &'a [u32],
    pub laws: &'a [Prepared],
    pub mu: f64,
}

/// The friction force on i of pairs `first..first + out.len()` into `out` (the force on j is
/// its negative); +0 for a pair that does not touch.
///
/// # Panics
/// If a pair or sphere index is out of range, or two counts sum past the laws.
pub fn pairs(out: &mut [[f64; 3]], first: usize, inputs: &Inputs) {
    let scheme = inputs.laws.first().map(|l| l.scheme());
    #[cfg(target_arch = "x86_64")]
    {
        // (At most 64 laws, i.e. 31 contacts per sphere, fit the vector path's table.)
        if scheme == Some(FrictionScheme::Coulomb) && inputs.laws.len() <= 64 && crate::simd::avx2()
        {
            // SAFETY: the CPU has AVX2 (`simd::avx2` detected it).
            unsafe { coulomb_avx2(out, first, inputs) };
            return;
        }
    }
    let _ = scheme;
    pairs_scalar(out, first, inputs);
}

/// The reference: pair by pair through [`Prepared::force`]; pairs that do not touch get 0.
fn pairs_scalar(out: &mut [[f64; 3]], first: usize, inputs: &Inputs) {
    let [ux, uy, uz] = inputs.u;
    let [vx, vy, vz] = inputs.v;
    let u = |k: usize| DVec3::new(ux[k], uy[k], uz[k]);
    let v = |k: usize| DVec3::new(vx[k], vy[k], vz[k]);
    for (o, p) in out.iter_mut().zip(first..) {
        let [nx, ny, nz, fn_] = inputs.nf[p];
        if fn_ <= 0.0 {
            *o = [0.0; 3];
            continue;
        }
        let (i, j) = (inputs.i[p] as usize, inputs.j[p] as usize);
        let nrm = DVec3::new(nx, ny, nz);
        let du = u(i) - u(j);
        let ut = du - du.dot(nrm) * nrm;
        // Only the explicit law reads the start-of-step velocity.
        let vt = || {
            let dv = v(i) - v(j);
            dv - dv.dot(nrm) * nrm
        };
        let law = &inputs.laws[(inputs.count[i] + inputs.count[j]) as usize];
        *o = law.force(inputs.mu * fn_, ut, vt).to_array();
    }
}

/// [`pairs_scalar`] for the Coulomb law: per block of [`BLOCK`] pairs, every record zeroed
/// and the touching pairs listed, then those evaluated four per instruction (the last group
/// padded with its last pair); the last `len % 4` pairs through the scalar law (the same
/// bits).
///
/// # Safety
/// The CPU must have AVX2. (Every index is checked before it is used.)
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn coulomb_avx2(out: &mut [[f64; 3]], first: usize, inputs: &Inputs) {
    use std::arch::x86_64::*;
    let n = out.len();
    assert!(
        first + n <= inputs.nf.len().min(inputs.i.len()).min(inputs.j.len()),
        "pair index out of range"
    );
    let [ux, uy, uz] = inputs.u;
    let spheres = ux.len().min(uy.len()).min(uz.len()).min(inputs.count.len());
    // The m/dt of every law, gathered by the lanes (at most 2·(most contacts) + 1 of them).
    let mut m_dt = [0.0f64; 64];
    let laws = inputs.laws.len();
    assert!(laws <= m_dt.len(), "at most 64 laws");
    for (m, l) in m_dt.iter_mut().zip(inputs.laws) {
        *m = l.m_dt();
    }
    // The largest index allowed (compared as unsigned, lane by lane).
    let top_sphere = _mm_set1_epi32(spheres.saturating_sub(1).min(u32::MAX as usize) as u32 as i32);
    let top_law = _mm_set1_epi32(laws.saturating_sub(1) as i32);
    let mu = _mm256_set1_pd(inputs.mu);
    let sign = _mm256_set1_pd(-0.0);
    let zero = _mm256_setzero_pd();
    let o = out.as_mut_ptr() as *mut f64;
    let nf = inputs.nf.as_ptr() as *const f64;
    let mut listed = [0u32; BLOCK + 3];
    let mut start = 0;
    while start + 4 <= n {
        let block = (n - start).min(BLOCK) & !3;
        // The pairs that touch, listed without branches; every record zeroed (those that do
        // not touch are read as +0 by the drift's gather).
        let mut count = 0usize;
        let mut k = 0;
        while k < block {
            // SAFETY: first + start + k + 4 ≤ first + n ≤ nf.len(); out[start + k..][..4] is
            // 12 f64; count + 4 ≤ BLOCK.
            unsafe {
                let r = nf.add(4 * (first + start + k));
                let f01 = _mm256_unpackhi_pd(_mm256_loadu_pd(r), _mm256_loadu_pd(r.add(4)));
                let f23 = _mm256_unpackhi_pd(_mm256_loadu_pd(r.add(8)), _mm256_loadu_pd(r.add(12)));
                let fs = _mm256_permute2f128_pd::<0x31>(f01, f23);
                let touch = _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_GT_OQ>(fs, zero)) as usize;
                let q = o.add(3 * (start + k));
                _mm256_storeu_pd(q, zero);
                _mm256_storeu_pd(q.add(4), zero);
                _mm256_storeu_pd(q.add(8), zero);
                for l in 0..4 {
                    *listed.get_unchecked_mut(count) = (start + k + l) as u32;
                    count += (touch >> l) & 1;
                }
            }
            k += 4;
        }
        // The last group padded with its last pair (evaluated twice, stored twice).
        if count > 0 {
            for q in count..(count + 3) & !3 {
                listed[q] = listed[count - 1];
            }
        }
        let mut g = 0;
        while g < count {
            // SAFETY: g + 4 ≤ the padded count ≤ BLOCK + 3; every listed index k < n, so
            // first + k < nf.len(), i.len(), j.len() and out[k] exists; the gathered sphere
            // and law indices are checked below before they are used.
            unsafe {
                let l = [
                    listed[g] as usize,
                    listed[g + 1] as usize,
                    listed[g + 2] as usize,
                    listed[g + 3] as usize,
                ];
                let pi = |q: usize| *inputs.i.get_unchecked(first + l[q]) as i32;
                let pj = |q: usize| *inputs.j.get_unchecked(first + l[q]) as i32;
                let vi = _mm_set_epi32(pi(3), pi(2), pi(1), pi(0));
                let vj = _mm_set_epi32(pj(3), pj(2), pj(1), pj(0));
                let ok_i = _mm_cmpeq_epi32(_mm_min_epu32(vi, top_sphere), vi);
                let ok_j = _mm_cmpeq_epi32(_mm_min_epu32(vj, top_sphere), vj);
                assert!(
                    spheres > 0 && _mm_movemask_epi8(_mm_and_si128(ok_i, ok_j)) == 0xffff,
                    "sphere index out of range"
                );
                let cnt = inputs.count.as_ptr() as *const i32;
                let vn = _mm_add_epi32(
                    _mm_i32gather_epi32::<4>(cnt, vi),
                    _mm_i32gather_epi32::<4>(cnt, vj),
                );
                let ok_n = _mm_cmpeq_epi32(_mm_min_epu32(vn, top_law), vn);
                assert!(
                    laws > 0 && _mm_movemask_epi8(ok_n) == 0xffff,
                    "contact counts past the prepared laws"
                );
                // Records [nx, ny, nz, F_n] of the four pairs, transposed to lanes.
                let rec = |q: usize| _mm256_loadu_pd(nf.add(4 * (first + l[q])));
                let (r0, r1, r2, r3) = (rec(0), rec(1), rec(2), rec(3));
                let t0 = _mm256_unpacklo_pd(r0, r1);
                let t1 = _mm256_unpackhi_pd(r0, r1);
                let t2 = _mm256_unpacklo_pd(r2, r3);
                let t3 = _mm256_unpackhi_pd(r2, r3);
                let nx = _mm256_permute2f128_pd::<0x20>(t0, t2);
                let nz = _mm256_permute2f128_pd::<0x31>(t0, t2);
                let ny = _mm256_permute2f128_pd::<0x20>(t1, t3);
                let fn_ = _mm256_permute2f128_pd::<0x31>(t1, t3);
                let dux = _mm256_sub_pd(
                    _mm256_i32gather_pd::<8>(ux.as_ptr(), vi),
                    _mm256_i32gather_pd::<8>(ux.as_ptr(), vj),
                );
                let duy = _mm256_sub_pd(
                    _mm256_i32gather_pd::<8>(uy.as_ptr(), vi),
                    _mm256_i32gather_pd::<8>(uy.as_ptr(), vj),
                );
                let duz = _mm256_sub_pd(
                    _mm256_i32gather_pd::<8>(uz.as_ptr(), vi),
                    _mm256_i32gather_pd::<8>(uz.as_ptr(), vj),
                );
                let m = _mm256_i32gather_pd::<8>(m_dt.as_ptr(), vn);
                // u_t = du − (du·n)·n, the dot product summed x, y, z as glam does.
                let d = _mm256_add_pd(
                    _mm256_add_pd(_mm256_mul_pd(dux, nx), _mm256_mul_pd(duy, ny)),
                    _mm256_mul_pd(duz, nz),
                );
                let tx = _mm256_sub_pd(dux, _mm256_mul_pd(d, nx));
                let ty = _mm256_sub_pd(duy, _mm256_mul_pd(d, ny));
                let tz = _mm256_sub_pd(duz, _mm256_mul_pd(d, nz));
                let s2 = _mm256_add_pd(
                    _mm256_add_pd(_mm256_mul_pd(tx, tx), _mm256_mul_pd(ty, ty)),
                    _mm256_mul_pd(tz, tz),
                );
                // Stick when (m/dt)²·s² ≤ cap²: m/dt; slide: cap/|u_t|. A NaN compares false
                // (slide), as in the scalar law.
                let cap = _mm256_mul_pd(mu, fn_);
                let stick = _mm256_cmp_pd::<_CMP_LE_OQ>(
                    _mm256_mul_pd(_mm256_mul_pd(m, m), s2),
                    _mm256_mul_pd(cap, cap),
                );
                let slide = _mm256_div_pd(cap, _mm256_sqrt_pd(s2));
                let neg = _mm256_xor_pd(_mm256_blendv_pd(slide, m, stick), sign);
                let fx = _mm256_mul_pd(neg, tx);
                let fy = _mm256_mul_pd(neg, ty);
                let fz = _mm256_mul_pd(neg, tz);
                // Lanes back to the records [fx, fy, fz] of the four pairs.
                let xy02 = _mm256_unpacklo_pd(fx, fy);
                let xy13 = _mm256_unpackhi_pd(fx, fy);
                let z01 = _mm256_castpd256_pd128(fz);
                let z23 = _mm256_extractf128_pd::<1>(fz);
                let at = |q: usize| o.add(3 * l[q]);
                _mm_storeu_pd(at(0), _mm256_castpd256_pd128(xy02));
                _mm_storel_pd(at(0).add(2), z01);
                _mm_storeu_pd(at(1), _mm256_castpd256_pd128(xy13));
                _mm_storeh_pd(at(1).add(2), z01);
                _mm_storeu_pd(at(2), _mm256_extractf128_pd::<1>(xy02));
                _mm_storel_pd(at(2).add(2), z23);
                _mm_storeu_pd(at(3), _mm256_extractf128_pd::<1>(xy13));
                _mm_storeh_pd(at(3).add(2), z23);
            }
            g += 4;
        }
        start += block;
    }
    let k = start;
    pairs_scalar(&mut out[k..], first + k, inputs);
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn laws(scheme: FrictionScheme) -> Vec<Prepared> {
        (0..13)
            .map(|n| Prepared::new(scheme, 0.13, 10.0, 3e-4 / (n as f64).max(1.0), 7.6e-6))
            .collect()
    }

    /// Every touching pair of random lists gets the bits of the scalar law, sticking and
    /// sliding, at rest (u_t = 0), for any length and start; every pair that does not touch
    /// gets +0.
    #[test]
    fn flat_kernel_gives_the_scalar_law_bits() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let (spheres, pairs_n) = (60usize, 400usize);
        let laws = laws(FrictionScheme::Coulomb);
        let (mut sliding, mut sticking) = (0, 0);
        for round in 0..30 {
            // Velocities on a scale where both sides of the stick test occur.
            let scale = 10f64.powf(rng.gen_range(-3.0..3.0));
            let mut u: [Vec<f64>; 3] = std::array::from_fn(|_| {
                (0..spheres)
                    .map(|_| scale * rng.gen_range(-1.0..1.0))
                    .collect()
            });
            for c in &mut u {
                c[1] = c[0];
            }
            let v = u.clone();
            let count: Vec<u32> = (0..spheres).map(|_| rng.gen_range(0..7)).collect();
            let i: Vec<u32> = (0..pairs_n)
                .map(|_| rng.gen_range(0..spheres as u32))
                .collect();
            let mut j: Vec<u32> = (0..pairs_n)
                .map(|_| rng.gen_range(0..spheres as u32))
                .collect();
            j[0] = 1;
            let mut i = i;
            i[0] = 0;
            let nf: Vec<[f64; 4]> = (0..pairs_n)
                .map(|k| {
                    let n = DVec3::new(
                        rng.gen_range(-1.0..1.0),
                        rng.gen_range(-1.0..1.0),
                        rng.gen_range(-0.2..0.2),
                    )
                    .normalize();
                    let f = if k % 3 == 1 {
                        0.0
                    } else {
                        rng.gen_range(0.0..5.0)
                    };
                    [n.x, n.y, n.z, f]
                })
                .collect();
            let inputs = Inputs {
                i: &i,
                j: &j,
                nf: &nf,
                u: [&u[0], &u[1], &u[2]],
                v: [&v[0], &v[1], &v[2]],
                count: &count,
                laws: &laws,
                mu: 0.3,
            };
            let first = round % 5;
            let len = [0, 1, 3, 4, 5, 63, 64, 395][round % 8];
            let mut fast = vec![[f64::NAN; 3]; len];
            let mut slow = vec![[f64::NAN; 3]; len];
            pairs(&mut fast, first, &inputs);
            pairs_scalar(&mut slow, first, &inputs);
            for k in 0..len {
                let fn_ = nf[first + k][3];
                if fn_ <= 0.0 {
                    // The drift's gather adds these: exactly +0.
                    assert_eq!(fast[k].map(f64::to_bits), [0; 3], "round {round}, pair {k}");
                    assert_eq!(slow[k].map(f64::to_bits), [0; 3], "round {round}, pair {k}");
                    continue;
                }
                assert_eq!(
                    fast[k].map(f64::to_bits),
                    slow[k].map(f64::to_bits),
                    "round {round}, pair {k}"
                );
                let f = DVec3::from_array(slow[k]).length();
                if (f - 0.3 * fn_).abs() < 1e-9 * fn_ {
                    sliding += 1;
                } else {
                    sticking += 1;
                }
            }
        }
        assert!(
            sliding > 50 && sticking > 50,
            "both sides tested: {sliding} sliding, {sticking} sticking"
        );
    }

    #[test]
    #[should_panic]
    fn a_sphere_out_of_range_is_refused() {
        let laws = laws(FrictionScheme::Coulomb);
        let (nf, u) = (vec![[0.0, 0.0, 1.0, 1.0]; 4], vec![0.0; 2]);
        let inputs = Inputs {
            i: &[0, 0, 0, 0],
            j: &[1, 1, 2, 1],
            nf: &nf,
            u: [&u, &u, &u],
            v: [&u, &u, &u],
            count: &[0, 0],
            laws: &laws,
            mu: 0.3,
        };
        pairs(&mut [[0.0; 3]; 4], 0, &inputs);
    }
}
