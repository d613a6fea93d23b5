//! Small deterministic parallel helpers over sphere indices. Each output element is computed
//! from the inputs alone, so results are identical for any number of threads; small systems run
//! serially, where rayon's task overhead would cost more than it saves.

use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Default: below this many items loops run on the calling thread.
pub const SERIAL_BELOW: usize = 4096;
static SERIAL: AtomicUsize = AtomicUsize::new(SERIAL_BELOW);
static CHUNK: AtomicUsize = AtomicUsize::new(1024);

/// Sets the serial threshold and the smallest parallel chunk (tests use tiny values so that
/// small systems exercise the parallel paths; results never depend on these).
pub fn set_granularity(serial_below: usize, min_chunk: usize) {
    SERIAL.store(serial_below, Ordering::Relaxed);
    CHUNK.store(min_chunk.max(1), Ordering::Relaxed);
}

#[inline]
pub fn serial(n: usize) -> bool {
    n < SERIAL.load(Ordering::Relaxed)
}

#[inline]
fn chunk() -> usize {
    CHUNK.load(Ordering::Relaxed)
}

/// out[i] = f(i).
pub fn map<T: Send, F: Fn(usize) -> T + Sync>(out: &mut [T], f: F) {
    if serial(out.len()) {
        out.iter_mut().enumerate().for_each(|(i, o)| *o = f(i));
    } else {
        out.par_iter_mut()
            .with_min_len(chunk())
            .enumerate()
            .for_each(|(i, o)| *o = f(i));
    }
}

/// (a[i], b[i], c[i]) = f(i).
pub fn map3<F: Fn(usize) -> [f64; 3] + Sync>(a: &mut [f64], b: &mut [f64], c: &mut [f64], f: F) {
    let n = a.len();
    if serial(n) {
        for i in 0..n {
            let r = f(i);
            a[i] = r[0];
            b[i] = r[1];
            c[i] = r[2];
        }
    } else {
        a.par_iter_mut()
            .zip(b.par_iter_mut())
            .zip(c.par_iter_mut())
            .with_min_len(chunk())
            .enumerate()
            .for_each(|(i, ((a, b), c))| {
                let r = f(i);
                *a = r[0];
                *b = r[1];
                *c = r[2];
            });
    }
}

/// Fills row i (`cap` slots of `rows`) and counts[i] from f(i, row) → (count, overflowed);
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

/// Whether f(i) holds for some i.
pub fn any<F: Fn(usize) -> bool + Sync>(n: usize, f: F) -> bool {
    if serial(n) {
        (0..n).any(f)
    } else {
        (0..n).into_par_iter().with_min_len(chunk()).any(&f)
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
