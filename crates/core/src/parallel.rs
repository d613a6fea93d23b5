//! Small deterministic parallel helpers over sphere indices. Each output element is computed
//! from the inputs alone, so results are identical for any number of threads; small systems run
//! serially, where rayon's task overhead would cost more than it saves.

use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Default: below this many items loops run on the calling thread.
pub const SERIAL_BELOW: usize = 512;
/// Default smallest parallel task, in spheres: small enough that a worker that starts late
/// still finds work to steal (measured on 2 cores: 256 beats 1,024 from 1,200 to 24,000
/// spheres, and a 3,600-sphere pass split in two halves ran no faster than serially).
pub const MIN_CHUNK: usize = 256;
static SERIAL: AtomicUsize = AtomicUsize::new(SERIAL_BELOW);
static CHUNK: AtomicUsize = AtomicUsize::new(MIN_CHUNK);

/// Sets the serial threshold and the smallest parallel chunk (tests use tiny values so that
/// small systems exercise the parallel paths; results never depend on these).
pub fn set_granularity(serial_below: usize, min_chunk: usize) {
    SERIAL.store(serial_below, Ordering::Relaxed);
    CHUNK.store(min_chunk.max(1), Ordering::Relaxed);
}

/// Whether a loop over n items runs on the calling thread: a small loop, or a pool of one
/// thread (where rayon's splitting would cost without gaining).
#[inline]
pub fn serial(n: usize) -> bool {
    n < SERIAL.load(Ordering::Relaxed) || rayon::current_num_threads() == 1
}

/// The smallest parallel task, in spheres.
#[inline]
pub fn chunk() -> usize {
    CHUNK.load(Ordering::Relaxed)
}

/// `out[i] = f(i)`.
pub fn map<T: Send, F: Fn(usize) -> T + Sync>(out: &mut [T], f: F) {
    map_weighted(out, 1, f)
}

/// `out[i] = f(i)` for items that each stand for about `weight` spheres of work (a cell's
/// loop over its spheres): the serial threshold and the chunks are scaled accordingly.
pub fn map_weighted<T: Send, F: Fn(usize) -> T + Sync>(out: &mut [T], weight: usize, f: F) {
    let w = weight.max(1);
    if serial(out.len() * w) {
        out.iter_mut().enumerate().for_each(|(i, o)| *o = f(i));
    } else {
        out.par_iter_mut()
            .with_min_len((chunk() / w).max(1))
            .enumerate()
            .for_each(|(i, o)| *o = f(i));
    }
}

/// `(a[·][k], b[k]) = f(k)`: three f64 arrays and one u32 array filled in one pass (one
/// parallel dispatch, not four).
pub fn map4<F: Fn(usize) -> ([f64; 3], u32) + Sync>(a: [&mut [f64]; 3], b: &mut [u32], f: F) {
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
    if serial(n) {
        run(0, a0, a1, a2, b);
    } else {
        let c = chunk() * 4;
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
    rows: &mut [u32],
    counts: &mut [u32],
    cap: usize,
    f: F,
) -> bool {
    if serial(counts.len()) {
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
            .with_min_len((chunk() / 8).max(1))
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
pub fn max<F: Fn(usize) -> f64 + Sync>(n: usize, f: F) -> f64 {
    if serial(n) {
        (0..n).map(f).fold(f64::NEG_INFINITY, f64::max)
    } else {
        (0..n)
            .into_par_iter()
            .with_min_len(chunk())
            .map(&f)
            .reduce(|| f64::NEG_INFINITY, f64::max)
    }
}

/// Splits `data` into consecutive bands of `band` elements (the last may be shorter) and folds
/// `f(k, band k)` over them with `add`, which must be exact and associative (integer sums, or
/// `()`), so the result is thread-independent. `work` (in spheres) decides whether it runs
/// serially.
pub fn fold_bands<T, R, F, A>(data: &mut [T], band: usize, work: usize, id: R, f: F, add: A) -> R
where
    T: Send,
    R: Send + Sync + Copy,
    F: Fn(usize, &mut [T]) -> R + Sync,
    A: Fn(R, R) -> R + Sync + Send,
{
    let band = band.max(1);
    if serial(work) {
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
    let grain = if serial(offsets[n] as usize - offsets[0] as usize) {
        n
    } else {
        chunk()
    };
    let len = (offsets[n] - offsets[0]) as usize;
    rec(0..n, offsets, &mut a[..len], &mut b[..len], grain, &f);
}

/// (min x, max x, min y, max y) over the points (exact: min and max are associative, so the
/// result is thread-independent); (+∞, −∞, +∞, −∞) for none.
pub fn bounds_xy(x: &[f64], y: &[f64]) -> [f64; 4] {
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
    if serial(n) {
        run(x, y)
    } else {
        x.par_chunks(chunk() * 4)
            .zip(y.par_chunks(chunk() * 4))
            .map(|(x, y)| run(x, y))
            .reduce(|| run(&[], &[]), join)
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
    /// The sphere's number of contacts.
    pub counts: &'a mut [u32],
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
        let (counts, counts2) = self.counts.split_at_mut(k);
        (
            SphereOut {
                fx,
                fy,
                fz,
                caps,
                ux,
                uy,
                uz,
                counts,
            },
            SphereOut {
                fx: fx2,
                fy: fy2,
                fz: fz2,
                caps: caps2,
                ux: ux2,
                uy: uy2,
                uz: uz2,
                counts: counts2,
            },
        )
    }
}

/// What the force pass reports about a run of spheres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PassSummary {
    /// Largest gap to the glass.
    pub gap: f64,
    /// Largest number of contacts of a sphere.
    pub most_contacts: u32,
}

impl PassSummary {
    pub const EMPTY: Self = Self {
        gap: f64::NEG_INFINITY,
        most_contacts: 0,
    };

    /// Both runs together (maxima: exact and associative).
    #[inline]
    pub fn join(self, b: Self) -> Self {
        Self {
            gap: self.gap.max(b.gap),
            most_contacts: self.most_contacts.max(b.most_contacts),
        }
    }
}

/// The force pass, cell by cell: `f(c, cell c's output, out, scratch)` fills the outputs of
/// cell c and of its spheres (`out` holds exactly them, in order) and returns its
/// [`PassSummary`]; `scratch()` is made once per task, not per cell. Returns their combination
/// over all cells (maxima and an `or`, all exact, so thread-independent). Cell c's spheres are
/// `first[c]..first[c] + count[c]`, consecutive cells being consecutive runs of spheres.
pub fn cell_pass<C, S, I, F>(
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
    let grain = if serial(out.fx.len()) {
        cells
    } else {
        (chunk() / 12).max(1)
    };
    rec(0, cells, first, count, cells_out, out, grain, &scratch, &f)
}

/// The drift pass over runs of consecutive spheres: `f(first, [x, y, z], [vx, vy, vz])` updates
/// spheres `first..first + x.len()` (the slices hold exactly them) and returns two values whose
/// maxima over all spheres are returned. The kernel loops over its run itself, so nothing is
/// called per sphere.
pub fn drift_pass<F>(pos: [&mut [f64]; 3], vel: [&mut [f64]; 3], f: F) -> (f64, f64)
where
    F: Fn(usize, [&mut [f64]; 3], [&mut [f64]; 3]) -> (f64, f64) + Sync,
{
    fn rec<F>(
        first: usize,
        pos: [&mut [f64]; 3],
        vel: [&mut [f64]; 3],
        grain: usize,
        f: &F,
    ) -> (f64, f64)
    where
        F: Fn(usize, [&mut [f64]; 3], [&mut [f64]; 3]) -> (f64, f64) + Sync,
    {
        let n = pos[0].len();
        if n <= grain {
            return f(first, pos, vel);
        }
        let mid = n / 2;
        let [x, y, z] = pos;
        let [vx, vy, vz] = vel;
        let ((x, x2), (y, y2), (z, z2)) = (
            x.split_at_mut(mid),
            y.split_at_mut(mid),
            z.split_at_mut(mid),
        );
        let ((vx, vx2), (vy, vy2), (vz, vz2)) = (
            vx.split_at_mut(mid),
            vy.split_at_mut(mid),
            vz.split_at_mut(mid),
        );
        let (a, b) = rayon::join(
            || rec(first, [x, y, z], [vx, vy, vz], grain, f),
            || rec(first + mid, [x2, y2, z2], [vx2, vy2, vz2], grain, f),
        );
        (a.0.max(b.0), a.1.max(b.1))
    }
    let n = pos[0].len();
    assert!(
        pos.iter().chain(vel.iter()).all(|a| a.len() == n),
        "one position and one velocity per sphere"
    );
    let grain = if serial(n) { n.max(1) } else { chunk() };
    rec(0, pos, vel, grain, &f)
}
