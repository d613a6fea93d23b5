//! The Hertz pair law over gathered pairs, four at a time (AVX2): the gathers and the
//! transposes here, the law itself `laws::hertz::pair_of` over `F64x4` lanes.

use crate::laws::hertz::pair_of;
use crate::simd::lane::F64x4;

/// [`crate::laws::hertz::pair`] for the pairs (i[k], j[k]) of spheres at `pos`, four at a time,
/// the law written once over lanes, so the same operations in the same order; returns how many pairs it did (a
/// multiple of four: the caller does the rest with the scalar law).
///
/// # Safety
/// The CPU must have AVX2. (Every index is checked against the position arrays before it is
/// gathered.)
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
pub unsafe fn pairs(
    out: &mut [[f64; 4]],
    ij: [&[u32]; 2],
    pos: [&[f64]; 3],
    two_a: f64,
    pre: f64,
) -> usize {
    use std::arch::x86_64::*;
    let ([i, j], [x, y, z]) = (ij, pos);
    let n = out.len();
    let two = _mm256_set1_pd(two_a);
    let pre_v = _mm256_set1_pd(pre);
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
        // SAFETY: the CPU has AVX2 (this function's contract).
        let v = |x| unsafe { F64x4::new(x) };
        let d = [v(xi) - v(xj), v(yi) - v(yj), v(zi) - v(zj)];
        let [nx, ny, nz, f] = pair_of(d, v(two), v(pre_v)).map(F64x4::get);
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
    k
}
