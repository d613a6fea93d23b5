//! The Hertz pair pass: the contact law once per pair of the half list (i < j), as one flat
//! loop over the pairs (no per-row work, so it vectorises), in bands that run in parallel.
//! The per-cell force pass then sums them per sphere.

use crate::laws::hertz::pair;
use crate::neighbour::NeighbourList;
use crate::parallel::{self, Execution};

/// `out[p]` = [unit normal from j to i, Hertz force] of every pair p = (i, j) of the half list
/// of `nl`, for spheres at `pos` = [x, y, z].
pub fn hertz(
    ex: &Execution,
    out: &mut [[f64; 4]],
    nl: &NeighbourList,
    pos: [&[f64]; 3],
    two_a: f64,
    pre: f64,
) {
    let (pi, pj) = (nl.pair_i(), nl.half_j());
    let band = 4 * ex.chunk();
    let work = pi.len() / 4;
    parallel::fold_bands(
        ex,
        out,
        band,
        work,
        (),
        |k, out| {
            let r = k * band..k * band + out.len();
            pairs(ex.avx2(), out, &pi[r.clone()], &pj[r], pos, two_a, pre)
        },
        |_, _| (),
    );
}

/// [`pair`] for every pair (i[k], j[k]) of spheres at `pos` = [x, y, z]: `out[k]`.
///
/// With `avx2` (from `Execution::avx2`) four pairs are evaluated at once
/// (`simd::hertz::pairs`). The arithmetic is IEEE's either way, operation for operation (no
/// fused multiply-adds; square root and division are correctly rounded in both), so the
/// results are the same bits as [`pair`]'s, which the tests check.
///
/// # Panics
/// If the slices differ in length or an index is out of range of `pos`.
pub fn pairs(
    avx2: bool,
    out: &mut [[f64; 4]],
    i: &[u32],
    j: &[u32],
    pos: [&[f64]; 3],
    two_a: f64,
    pre: f64,
) {
    assert!(
        out.len() == i.len() && out.len() == j.len(),
        "one output per pair"
    );
    let mut done = 0;
    #[cfg(target_arch = "x86_64")]
    {
        if avx2 {
            // SAFETY: `avx2` comes from `Execution::avx2`, which detected the feature.
            done = unsafe { crate::simd::hertz::pairs(out, [i, j], pos, two_a, pre) };
        }
    }
    let _ = avx2;
    pairs_scalar(&mut out[done..], [&i[done..], &j[done..]], pos, two_a, pre);
}

fn pairs_scalar(out: &mut [[f64; 4]], ij: [&[u32]; 2], pos: [&[f64]; 3], two_a: f64, pre: f64) {
    let ([i, j], [x, y, z]) = (ij, pos);
    for ((o, &a), &b) in out.iter_mut().zip(i).zip(j) {
        let (a, b) = (a as usize, b as usize);
        *o = pair([x[a], y[a], z[a]], [x[b], y[b], z[b]], two_a, pre);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::laws::hertz::prefactor;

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
            pairs(
                crate::simd::detected(),
                &mut out,
                &i,
                &j,
                [&x, &y, &z],
                two_a,
                pre,
            );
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
        pairs(
            crate::simd::detected(),
            &mut out,
            &i,
            &j,
            [&x, &x, &x],
            1.4,
            1.0,
        );
    }
}
