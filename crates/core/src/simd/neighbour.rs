//! The neighbour scan's candidate test and compress, four candidates at a time (AVX2), and
//! the layout of what it scans (shared with the scalar scan in `neighbour.rs`, which imports it
//! from here so that the two files do not import each other).

/// Entries past the end of the sorted arrays, and past every run of candidates in them.
pub(crate) const PAD: usize = 3;

/// A contiguous range of `len` candidates in the sorted order: positions, owning cells,
/// indices; each slice runs on for at least [`PAD`] entries more, which are not candidates.
pub(crate) struct Candidates<'a> {
    pub(crate) xyz: [&'a [f64]; 3],
    pub(crate) owner: &'a [u32],
    pub(crate) index: &'a [u32],
    pub(crate) len: usize,
}

/// The sphere i whose row a scan fills: its position, its cell, and the squared range.
#[derive(Clone, Copy)]
pub(crate) struct Probe {
    pub(crate) p: [f64; 3],
    pub(crate) own: u32,
    pub(crate) i: usize,
    pub(crate) range2: f64,
}

/// For each mask of four kept lanes, the byte shuffle that moves those 32-bit lanes, in order,
/// to the front.
#[cfg(target_arch = "x86_64")]
const COMPRESS: [[u8; 16]; 16] = {
    let mut t = [[0x80u8; 16]; 16];
    let mut m = 0;
    while m < 16 {
        let mut out = 0;
        let mut l = 0;
        while l < 4 {
            if m >> l & 1 == 1 {
                let mut b = 0;
                while b < 4 {
                    t[m][4 * out + b] = (4 * l + b) as u8;
                    b += 1;
                }
                out += 1;
            }
            l += 1;
        }
        m += 1;
    }
    t
};

/// The neighbour scan's `scan_scalar`, four candidates at a time: the same tests, the kept
/// lanes compressed to the front of the row.
///
/// # Safety
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
pub(crate) unsafe fn scan(
    c: &Candidates,
    probe: &Probe,
    row: &mut [u32],
    mut count: usize,
) -> usize {
    use std::arch::x86_64::*;
    let Probe { p, own, i, range2 } = *probe;
    let n = c.len;
    let [x, y, z] = c.xyz;
    let padded = n + PAD;
    assert!(
        x.len() >= padded
            && y.len() >= padded
            && z.len() >= padded
            && c.owner.len() >= padded
            && c.index.len() >= padded
    );
    let last = row.len() - 1;
    let (px, py, pz) = (
        _mm256_set1_pd(p[0]),
        _mm256_set1_pd(p[1]),
        _mm256_set1_pd(p[2]),
    );
    let r2 = _mm256_set1_pd(range2);
    let own_v = _mm_set1_epi32(own as i32);
    // j > i as signed 32-bit lanes after flipping the sign bit (an unsigned comparison).
    let flip = _mm_set1_epi32(i32::MIN);
    let i_v = _mm_xor_si128(_mm_set1_epi32(i.min(u32::MAX as usize) as u32 as i32), flip);
    let mut q = 0;
    while q < n {
        // SAFETY: q < n, so q + 4 ≤ n + PAD, the length of every candidate slice.
        let (keep, js) = unsafe {
            let ld = |a: &[f64]| _mm256_loadu_pd(a.as_ptr().add(q));
            let dx = _mm256_sub_pd(px, ld(x));
            let dy = _mm256_sub_pd(py, ld(y));
            let dz = _mm256_sub_pd(pz, ld(z));
            let d2 = _mm256_add_pd(
                _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)),
                _mm256_mul_pd(dz, dz),
            );
            let near = _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(d2, r2));
            let o = _mm_loadu_si128(c.owner.as_ptr().add(q) as *const __m128i);
            let js = _mm_loadu_si128(c.index.as_ptr().add(q) as *const __m128i);
            let other = _mm_xor_si128(_mm_cmpeq_epi32(o, own_v), _mm_set1_epi32(-1));
            let after = _mm_cmpgt_epi32(_mm_xor_si128(js, flip), i_v);
            let ok = _mm_movemask_ps(_mm_castsi128_ps(_mm_and_si128(other, after)));
            // The last group's lanes past the run are not candidates.
            let valid = 0xf >> (4 - (n - q).min(4));
            ((near & ok & valid) as usize, js)
        };
        if count + 4 <= row.len() {
            // The kept lanes moved to the front and stored at once; the slots after them are
            // scratch, as in the scalar scan.
            // SAFETY: count + 4 ≤ row.len(); COMPRESS has 16 entries and keep < 16.
            unsafe {
                let packed = _mm_shuffle_epi8(js, _mm_loadu_si128(COMPRESS[keep].as_ptr() as _));
                _mm_storeu_si128(row.as_mut_ptr().add(count) as *mut __m128i, packed);
            }
            count += keep.count_ones() as usize;
        } else {
            let mut lanes = [0u32; 4];
            // SAFETY: lanes holds four u32.
            unsafe { _mm_storeu_si128(lanes.as_mut_ptr() as *mut __m128i, js) };
            for (l, &j) in lanes.iter().enumerate() {
                row[count.min(last)] = j;
                count += (keep >> l) & 1;
            }
        }
        q += 4;
    }
    count
}
