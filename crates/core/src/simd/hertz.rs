//! The Hertz pair law over gathered pairs, four at a time (AVX2).

/// [`crate::laws::hertz::pair`] for the pairs (i[k], j[k]) of spheres at `pos`, four at a time,
/// with the same operations in the same order, lane by lane; returns how many pairs it did (a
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
    k
}
