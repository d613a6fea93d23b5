//! Small deterministic parallel helpers over sphere indices, and the [`Execution`] settings
//! they run under. Each output element is computed from the inputs alone, so results are
//! identical for any number of threads; small systems run serially, where rayon's task
//! overhead would cost more than it saves.

use rayon::prelude::*;

/// Default: below this many items loops run on the calling thread.
pub const SERIAL_BELOW: usize = 512;
/// Default smallest parallel task, in spheres: small enough that a worker that starts late
/// still finds work to steal on two cores.
pub const MIN_CHUNK: usize = 256;

/// How the loops run: whether the vector paths are taken (where the CPU has AVX2), below how
/// many items a loop stays on the calling thread, and the smallest parallel task. Results
/// never depend on it (decisions 0005, 0010): it is passed in, never global, so tests run two
/// settings side by side and compare their bits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Execution {
    /// Take the AVX2 paths where the CPU has them (false: the scalar paths everywhere).
    pub vector: bool,
    /// Loops over fewer items than this run serially.
    pub serial_below: usize,
    /// The smallest parallel task, in spheres (at least 1).
    pub chunk: usize,
}

impl Default for Execution {
    fn default() -> Self {
        Self {
            vector: true,
            serial_below: SERIAL_BELOW,
            chunk: MIN_CHUNK,
        }
    }
}

impl Execution {
    /// Whether the AVX2 paths are taken: asked for, and the CPU has them.
    #[inline]
    pub fn avx2(&self) -> bool {
        self.vector && crate::simd::detected()
    }

    /// Whether a loop over n items runs on the calling thread: a small loop, or a pool of one
    /// thread (where rayon's splitting would cost without gaining).
    #[inline]
    pub fn serial(&self, n: usize) -> bool {
        n < self.serial_below || rayon::current_num_threads() == 1
    }

    /// The smallest parallel task, in spheres.
    #[inline]
    pub fn chunk(&self) -> usize {
        self.chunk.max(1)
    }
}

/// `out[i] = f(i)`.
pub fn map<T: Send, F: Fn(usize) -> T + Sync>(ex: &Execution, out: &mut [T], f: F) {
    map_weighted(ex, out, 1, f)
}

/// `out[i] = f(i)` for items that each stand for about `weight` spheres of work (a cell's
/// loop over its spheres): the serial threshold and the chunks are scaled accordingly.
pub fn map_weighted<T: Send, F: Fn(usize) -> T + Sync>(
    ex: &Execution,
    out: &mut [T],
    weight: usize,
    f: F,
) {
    let w = weight.max(1);
    if ex.serial(out.len() * w) {
        out.iter_mut().enumerate().for_each(|(i, o)| *o = f(i));
    } else {
        out.par_iter_mut()
            .with_min_len((ex.chunk() / w).max(1))
            .enumerate()
            .for_each(|(i, o)| *o = f(i));
    }
}

/// `(a[·][k], b[k]) = f(k)`: three f64 arrays and one u32 array filled in one pass (one
/// parallel dispatch, not four).
pub fn map4<F: Fn(usize) -> ([f64; 3], u32) + Sync>(
    ex: &Execution,
    a: [&mut [f64]; 3],
    b: &mut [u32],
    f: F,
) {
    let [a0, a1, a2] = a;
    let n = b.len();
    assert!(
        a0.len() == n && a1.len() == n && a2.len() == n,
        "equal lengths"
    );
    let run = |first: usize, a0: &mut [f64], a1: &mut [f64], a2: &mut [f64], b: &mut [u32]| {
        for (k, (((o0, o1), o2), ob)) in a0.iter_mut().zip(a1).zip(a2).zip(b).enumerate() {
            let ([v0, v1, v2], w) = f(first + k);
            (*o0, *o1, *o2, *ob) = (v0, v1, v2, w);
        }
    };
    if ex.serial(n) {
        run(0, a0, a1, a2, b);
    } else {
        let c = ex.chunk() * 4;
        a0.par_chunks_mut(c)
            .zip(a1.par_chunks_mut(c))
            .zip(a2.par_chunks_mut(c))
            .zip(b.par_chunks_mut(c))
            .enumerate()
            .for_each(|(q, (((a0, a1), a2), b))| run(q * c, a0, a1, a2, b));
    }
}

/// Fills row i (`cap` slots of `rows`) and `counts[i]` from `f(i, row)` → (count, overflowed);
/// returns whether any row overflowed.
pub fn fill_rows<F: Fn(usize, &mut [u32]) -> (u32, bool) + Sync>(
    ex: &Execution,
    rows: &mut [u32],
    counts: &mut [u32],
    cap: usize,
    f: F,
) -> bool {
    if ex.serial(counts.len()) {
        let mut over = false;
        for (i, (row, c)) in rows.chunks_mut(cap).zip(counts.iter_mut()).enumerate() {
            let (n, o) = f(i, row);
            *c = n;
            over |= o;
        }
        over
    } else {
        rows.par_chunks_mut(cap)
            .zip(counts.par_iter_mut())
            .with_min_len((ex.chunk() / 8).max(1))
            .enumerate()
            .map(|(i, (row, c))| {
                let (n, o) = f(i, row);
                *c = n;
                o
            })
            .reduce(|| false, |a, b| a || b)
    }
}

/// max over i of f(i) (max is exact and associative, so the result is thread-independent).
pub fn max<F: Fn(usize) -> f64 + Sync>(ex: &Execution, n: usize, f: F) -> f64 {
    if ex.serial(n) {
        (0..n).map(f).fold(f64::NEG_INFINITY, f64::max)
    } else {
        (0..n)
            .into_par_iter()
            .with_min_len(ex.chunk())
            .map(&f)
            .reduce(|| f64::NEG_INFINITY, f64::max)
    }
}

/// Splits `data` into consecutive bands of `band` elements (the last may be shorter) and folds
/// `f(k, band k)` over them with `add`, which must be exact and associative (integer sums, or
/// `()`), so the result is thread-independent. `work` (in spheres) decides whether it runs
/// serially.
pub fn fold_bands<T, R, F, A>(
    ex: &Execution,
    data: &mut [T],
    band: usize,
    work: usize,
    id: R,
    f: F,
    add: A,
) -> R
where
    T: Send,
    R: Send + Sync + Copy,
    F: Fn(usize, &mut [T]) -> R + Sync,
    A: Fn(R, R) -> R + Sync + Send,
{
    let band = band.max(1);
    if ex.serial(work) {
        data.chunks_mut(band)
            .enumerate()
            .fold(id, |acc, (k, b)| add(acc, f(k, b)))
    } else {
        data.par_chunks_mut(band)
            .enumerate()
            .map(|(k, b)| f(k, b))
            .reduce(|| id, &add)
    }
}

/// Variable-length rows over two arrays that share them: `f(i, row i of a, row i of b)` for
/// every i, where row i is `[offsets[i] - offsets[0]..offsets[i + 1] - offsets[0]]` of each.
/// Each row is written from the inputs alone (thread-independent); runs of consecutive rows
/// are split by a recursive `join`, so nothing is allocated.
pub fn for_rows<T: Send, U: Send, F: Fn(usize, &mut [T], &mut [U]) + Sync>(
    ex: &Execution,
    offsets: &[u32],
    a: &mut [T],
    b: &mut [U],
    f: F,
) {
    fn rec<T: Send, U: Send, F>(
        rows: std::ops::Range<usize>,
        offsets: &[u32],
        a: &mut [T],
        b: &mut [U],
        grain: usize,
        f: &F,
    ) where
        F: Fn(usize, &mut [T], &mut [U]) + Sync,
    {
        let (lo, hi) = (rows.start, rows.end);
        if hi - lo <= grain {
            let base = offsets[lo] as usize;
            for i in rows {
                let r = offsets[i] as usize - base..offsets[i + 1] as usize - base;
                f(i, &mut a[r.clone()], &mut b[r]);
            }
        } else {
            let mid = lo + (hi - lo) / 2;
            let k = (offsets[mid] - offsets[lo]) as usize;
            let ((a1, a2), (b1, b2)) = (a.split_at_mut(k), b.split_at_mut(k));
            rayon::join(
                || rec(lo..mid, offsets, a1, b1, grain, f),
                || rec(mid..hi, offsets, a2, b2, grain, f),
            );
        }
    }
    let n = offsets.len().saturating_sub(1);
    if n == 0 {
        return;
    }
    let grain = if ex.serial(offsets[n] as usize - offsets[0] as usize) {
        n
    } else {
        ex.chunk()
    };
    let len = (offsets[n] - offsets[0]) as usize;
    rec(0..n, offsets, &mut a[..len], &mut b[..len], grain, &f);
}

/// (min x, max x, min y, max y) over the points (exact: min and max are associative, so the
/// result is thread-independent); (+∞, −∞, +∞, −∞) for none.
pub fn bounds_xy(ex: &Execution, x: &[f64], y: &[f64]) -> [f64; 4] {
    let n = x.len().min(y.len());
    let (x, y) = (&x[..n], &y[..n]);
    let run = |x: &[f64], y: &[f64]| {
        let mut b = [
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for (&xi, &yi) in x.iter().zip(y) {
            b = [b[0].min(xi), b[1].max(xi), b[2].min(yi), b[3].max(yi)];
        }
        b
    };
    let join = |a: [f64; 4], b: [f64; 4]| {
        [
            a[0].min(b[0]),
            a[1].max(b[1]),
            a[2].min(b[2]),
            a[3].max(b[3]),
        ]
    };
    if ex.serial(n) {
        run(x, y)
    } else {
        x.par_chunks(ex.chunk() * 4)
            .zip(y.par_chunks(ex.chunk() * 4))
            .map(|(x, y)| run(x, y))
            .reduce(|| run(&[], &[]), join)
    }
}
