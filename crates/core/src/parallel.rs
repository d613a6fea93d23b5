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

/// Variable-length rows: `f(i, row i, &mut per_row[i])` for every i, where row i is
/// `data[offsets[i] - offsets[0]..offsets[i + 1] - offsets[0]]`. Each row is written from the
/// inputs alone (thread-independent); the split is a recursive `join`, so nothing is allocated.
pub fn for_rows<T: Send, R: Send, F: Fn(usize, &mut [T], &mut R) + Sync>(
    offsets: &[u32],
    data: &mut [T],
    per_row: &mut [R],
    f: F,
) {
    for_row_runs(offsets, data, per_row, |rows, data, per_row| {
        let base = offsets[rows.start] as usize;
        for (i, r) in rows.zip(per_row.iter_mut()) {
            let (a, b) = (offsets[i] as usize - base, offsets[i + 1] as usize - base);
            f(i, &mut data[a..b], r);
        }
    })
}

/// [`for_rows`]'s split: `f(rows, their data, their per_row)` for runs of consecutive rows,
/// the data of `rows` starting at `offsets[rows.start]`.
fn for_row_runs<T: Send, R: Send, F>(offsets: &[u32], data: &mut [T], per_row: &mut [R], f: F)
where
    F: Fn(std::ops::Range<usize>, &mut [T], &mut [R]) + Sync,
{
    fn rec<T: Send, R: Send, F>(
        lo: usize,
        hi: usize,
        offsets: &[u32],
        data: &mut [T],
        per_row: &mut [R],
        grain: usize,
        f: &F,
    ) where
        F: Fn(std::ops::Range<usize>, &mut [T], &mut [R]) + Sync,
    {
        if hi - lo <= grain {
            f(lo..hi, data, per_row);
        } else {
            let mid = lo + (hi - lo) / 2;
            let (left, right) = data.split_at_mut((offsets[mid] - offsets[lo]) as usize);
            let (rl, rr) = per_row.split_at_mut(mid - lo);
            rayon::join(
                || rec(lo, mid, offsets, left, rl, grain, f),
                || rec(mid, hi, offsets, right, rr, grain, f),
            );
        }
    }
    let n = offsets.len().saturating_sub(1);
    if n == 0 {
        return;
    }
    let grain = if serial(n) { n.max(1) } else { chunk() };
    let data_len = (offsets[n] - offsets[0]) as usize;
    rec(
        0,
        n,
        offsets,
        &mut data[..data_len],
        &mut per_row[..n],
        grain,
        &f,
    );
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
