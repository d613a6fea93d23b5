//! The linear algebra of a Newton iteration: a sparse symmetric matrix held as one banded
//! block per cell (its bonds, bending triplets, surface terms and the diagonal part of its
//! contacts) plus one 3×3 block per contact between cells, the exact banded Cholesky factor of
//! each cell's block as the preconditioner, and preconditioned conjugate gradients. The
//! factor, the substitutions and the product run on runs of whole cells, one task each, the
//! cells' blocks eight at a time in lanes ([`super::packs`]; the product's contacts sphere by
//! sphere, in the contacts' order); every entry is found by one task in a fixed order, so the
//! result does not depend on the thread count.

// Index loops read as the linear algebra they are.
#![allow(clippy::needless_range_loop)]

use super::packs::{Packed, W};
use crate::parallel::Execution;
use glam::{DMat3, DVec3};
use std::ops::Range;

/// The matrix of one Newton iteration.
#[derive(Clone, Debug, Default)]
pub struct System {
    /// Per cell, the first unknown (3·first sphere) and the unknown count (3·spheres).
    cell_start: Vec<usize>,
    cell_len: Vec<usize>,
    /// Lower band of every cell's block, row-major, `W` per row: entry (r, r − k) at
    /// `band[W·r + k]`; rows of all cells in sequence.
    band: Vec<f64>,
    /// The cells' blocks packed eight at a time, and their Cholesky factors.
    packed: Packed,
    /// Contacts between cells: the spheres and the 3×3 block M (the matrix holds −M off the
    /// diagonal; M itself is already in both spheres' diagonal blocks).
    coupling: Vec<(u32, u32, DMat3)>,
    /// The contacts of each sphere, in the order of `coupling`: for sphere i, entries
    /// `touching_start[i]..touching_start[i + 1]` of `touching` (a contact's index), listed
    /// by [`System::factor`] so that the product's contact part runs sphere by sphere.
    touching_start: Vec<u32>,
    touching: Vec<u32>,
    touching_next: Vec<u32>,
    /// Pivots that were not positive (a direction with no stiffness and no drag), clamped.
    pub clamped_pivots: usize,
    /// Runs of whole cells (and the first sphere of each) that the threads share out, as
    /// the last reset split them.
    groups: Vec<(Range<usize>, usize)>,
}

/// The band rows of a run of whole cells, from unknown `base` on: where a task adds the
/// blocks of its cells.
pub struct Band<'a> {
    rows: &'a mut [f64],
    base: usize,
}

impl Band<'_> {
    /// Adds the 3×3 block `m` at spheres (a, b) of one cell, a ≥ b, a − b ≤ 2 (and its
    /// transpose at (b, a), implied by symmetry).
    #[inline]
    pub fn add_block(&mut self, a: usize, b: usize, m: &DMat3) {
        debug_assert!(a >= b && a - b <= 2);
        let start = W * (3 * a - self.base);
        let rows: &mut [f64; 3 * W] = (&mut self.rows[start..start + 3 * W])
            .try_into()
            .expect("a sphere's three band rows");
        let m = m.to_cols_array();
        // Entry (3a + p, 3b + q) is column offset 3(a − b) + p − q of row p here.
        let d = 3 * (a - b);
        if d == 0 {
            for p in 0..3 {
                for q in 0..=p {
                    rows[W * p + p - q] += m[3 * q + p];
                }
            }
        } else {
            for p in 0..3 {
                for q in 0..3 {
                    rows[W * p + d + p - q] += m[3 * q + p];
                }
            }
        }
    }

    /// Adds `d` to the diagonal of sphere `a`.
    #[inline]
    pub fn add_diagonal(&mut self, a: usize, d: DVec3) {
        for (p, v) in d.to_array().into_iter().enumerate() {
            self.rows[W * (3 * a + p - self.base)] += v;
        }
    }
}

impl System {
    /// Empties the matrix for `first`/`count` (spheres per cell), and splits the cells into
    /// the runs that the threads share out under `ex` (the results do not depend on it).
    pub fn reset(&mut self, first: &[u32], count: &[u32], ex: &Execution) {
        self.cell_start.clear();
        self.cell_len.clear();
        let mut rows = 0;
        for (&f, &n) in first.iter().zip(count) {
            self.cell_start.push(3 * f as usize);
            self.cell_len.push(3 * n as usize);
            rows += 3 * n as usize;
        }
        self.band.resize(W * rows, 0.0);
        self.coupling.clear();
        self.touching_start.clear();
        self.touching.clear();
        self.clamped_pivots = 0;
        self.groups.clear();
        if ex.serial(rows / 3) {
            self.groups.push((0..first.len(), 0));
        } else {
            let mut start = 0;
            for c in 0..first.len() {
                let end = first[c] + count[c];
                if (end - first[start]) as usize >= ex.chunk() || c + 1 == first.len() {
                    self.groups.push((start..c + 1, first[start] as usize));
                    start = c + 1;
                }
            }
        }
        // The old entries are zeroed by the threads, each in its own run of cells.
        let mut band = std::mem::take(&mut self.band);
        let none: &mut [f64] = &mut [];
        run_groups(
            ex,
            &self.groups,
            rows / 3,
            [&mut band],
            none,
            |_, _, _, [b], _| b.fill(0.0),
        );
        self.band = band;
    }

    /// Adds the 3×3 block `m` at spheres (a, b) of one cell ([`Band::add_block`]).
    #[inline]
    pub fn add_block(&mut self, a: usize, b: usize, m: &DMat3) {
        self.whole().add_block(a, b, m);
    }

    /// Adds `d` to the diagonal of sphere `a`.
    #[inline]
    pub fn add_diagonal(&mut self, a: usize, d: DVec3) {
        self.whole().add_diagonal(a, d);
    }

    fn whole(&mut self) -> Band<'_> {
        Band {
            rows: &mut self.band,
            base: 0,
        }
    }

    /// Adds a contact between spheres of two cells: M on both diagonal blocks, −M between.
    #[inline]
    pub fn add_coupling(&mut self, i: usize, j: usize, m: DMat3) {
        self.add_block(i, i, &m);
        self.add_block(j, j, &m);
        self.coupling.push((i as u32, j as u32, m));
    }

    /// Runs `f(cells, first sphere, their items of `per_sphere`, their band)` for every run
    /// of cells of the last reset: one task each, or all on this thread. Each task sees only
    /// its own cells' rows, so what it adds does not depend on the others.
    pub fn for_cells<T: Send, F>(&mut self, ex: &Execution, per_sphere: &mut [T], f: F)
    where
        F: Fn(Range<usize>, usize, &mut [T], Band) + Sync,
    {
        let spheres = self.band.len() / (3 * W);
        let mut band = std::mem::take(&mut self.band);
        run_groups(
            ex,
            &self.groups,
            spheres,
            [&mut band],
            per_sphere,
            |_, c, first, [rows], items| {
                let base = 3 * first;
                f(c, first, items, Band { rows, base })
            },
        );
        self.band = band;
    }

    /// y = A·x, after [`System::factor`] (which lists each sphere's contacts and packs the
    /// cells' band rows).
    pub fn apply(&self, ex: &Execution, x: &[f64], y: &mut [f64]) {
        let none: &mut [f64] = &mut [];
        let spheres = y.len() / 3;
        assert_eq!(
            self.touching_start.len(),
            spheres + 1,
            "the product needs the contacts and packed rows of factor()"
        );
        run_groups(
            ex,
            &self.groups,
            spheres,
            [&mut *y],
            none,
            |g, _, first, [ys], _| {
                self.packed.apply_run(
                    ex.avx2(),
                    g,
                    (&self.cell_start, &self.cell_len),
                    3 * first,
                    x,
                    ys,
                );
                // Each sphere's contacts in the order of `coupling` (the same subtractions in
                // the same order as a loop over the contacts; the tests hold that reference).
                for i in first..first + ys.len() / 3 {
                    let (lo, hi) = (self.touching_start[i], self.touching_start[i + 1]);
                    for &k in &self.touching[lo as usize..hi as usize] {
                        let (a, b, m) = self.coupling[k as usize];
                        let o = if a as usize == i { b } else { a } as usize;
                        let yi = m * DVec3::new(x[3 * o], x[3 * o + 1], x[3 * o + 2]);
                        for p in 0..3 {
                            ys[3 * (i - first) + p] -= yi[p];
                        }
                    }
                }
            },
        );
    }

    /// Factors every cell's block (banded Cholesky); a pivot that is not positive is clamped
    /// to a small share of its diagonal and counted.
    pub fn factor(&mut self, ex: &Execution) {
        let rows = self.band.len() / W;
        self.list_touching(rows / 3);
        let runs = self.groups.iter().map(|(c, _)| c.clone());
        self.packed.pack(&self.cell_len, runs);
        let (avx2, cells, band) = (
            ex.avx2(),
            (&self.cell_start[..], &self.cell_len[..]),
            &self.band[..],
        );
        let split = self.packed.split();
        self.clamped_pivots = if split.len() <= 1 || ex.serial(rows / 3) {
            split
                .into_iter()
                .map(|(packs, out)| Packed::factor_run(avx2, packs, cells, band, out))
                .sum()
        } else {
            let clamped = std::sync::atomic::AtomicUsize::new(0);
            rayon::scope(|scope| {
                for (packs, out) in split {
                    let clamped = &clamped;
                    scope.spawn(move |_| {
                        let n = Packed::factor_run(avx2, packs, cells, band, out);
                        clamped.fetch_add(n, std::sync::atomic::Ordering::Relaxed);
                    });
                }
            });
            clamped.into_inner()
        };
    }

    /// Lists each sphere's contacts (a counting sort of `coupling` by sphere, stable).
    fn list_touching(&mut self, spheres: usize) {
        let start = &mut self.touching_start;
        start.clear();
        start.resize(spheres + 1, 0);
        for &(i, j, _) in &self.coupling {
            start[i as usize + 1] += 1;
            start[j as usize + 1] += 1;
        }
        for i in 0..spheres {
            start[i + 1] += start[i];
        }
        let next = &mut self.touching_next;
        next.clear();
        next.extend_from_slice(&start[..spheres]);
        self.touching.clear();
        self.touching.resize(2 * self.coupling.len(), 0);
        for (k, &(i, j, _)) in self.coupling.iter().enumerate() {
            for s in [i as usize, j as usize] {
                self.touching[next[s] as usize] = k as u32;
                next[s] += 1;
            }
        }
    }

    /// z = M⁻¹·r with M the block-diagonal of the cells' blocks (after [`System::factor`]).
    pub fn precondition(&self, ex: &Execution, r: &[f64], z: &mut [f64]) {
        let none: &mut [f64] = &mut [];
        run_groups(
            ex,
            &self.groups,
            z.len() / 3,
            [z],
            none,
            |g, _, first, [zs], _| {
                self.packed.precondition_run(
                    ex.avx2(),
                    g,
                    (&self.cell_start, &self.cell_len),
                    3 * first,
                    r,
                    zs,
                );
            },
        );
    }
}

/// Runs `f(run, cells, first sphere, pieces)` for every run of cells in `groups`, the slices of
/// `data` and `single` (each a whole number of items per sphere; `single` may be empty) cut
/// to the run's spheres: one task per run, or all on this thread.
fn run_groups<T: Send, const K: usize, F>(
    ex: &Execution,
    groups: &[(Range<usize>, usize)],
    spheres: usize,
    data: [&mut [f64]; K],
    single: &mut [T],
    f: F,
) where
    F: Fn(usize, Range<usize>, usize, [&mut [f64]; K], &mut [T]) + Sync,
{
    if groups.len() <= 1 || ex.serial(spheres) {
        split_groups(groups, spheres, data, single, &f);
    } else {
        rayon::scope(|scope| {
            let f = &f;
            split_groups(groups, spheres, data, single, |g, c, b, d, s| {
                scope.spawn(move |_| f(g, c, b, d, s))
            });
        });
    }
}

/// Cuts each slice of `data` and `single` (a whole number of items per sphere; `single` may
/// be empty) at the runs' first spheres, and hands each run its pieces.
fn split_groups<'a, T, const K: usize>(
    groups: &[(Range<usize>, usize)],
    spheres: usize,
    mut data: [&'a mut [f64]; K],
    mut single: &'a mut [T],
    mut each: impl FnMut(usize, Range<usize>, usize, [&'a mut [f64]; K], &'a mut [T]),
) {
    let per: [usize; K] = std::array::from_fn(|k| data[k].len() / spheres.max(1));
    let per_single = single.len() / spheres.max(1);
    for (g, (cells, first)) in groups.iter().enumerate() {
        let end = groups.get(g + 1).map_or(spheres, |(_, next)| *next);
        let n = end - first;
        let here: [&'a mut [f64]; K] = std::array::from_fn(|k| {
            let (a, b) = std::mem::take(&mut data[k]).split_at_mut(per[k] * n);
            data[k] = b;
            a
        });
        let (one, rest) = std::mem::take(&mut single).split_at_mut(per_single * n);
        single = rest;
        each(g, cells.clone(), *first, here, one);
    }
}

/// What a conjugate-gradient solve did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CgReport {
    pub iterations: u32,
    /// ‖r‖/‖b‖ at the end.
    pub relative_residual: f64,
}

/// Scratch vectors of [`solve`].
#[derive(Clone, Debug, Default)]
pub struct CgScratch {
    r: Vec<f64>,
    z: Vec<f64>,
    p: Vec<f64>,
    q: Vec<f64>,
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Solves A·x = b by conjugate gradients preconditioned with the cells' exact blocks, from
/// x = 0, to ‖r‖ ≤ tolerance·‖b‖ or `max_iterations`. Every iterate is a descent direction of
/// the quadratic model, so a Newton step taken from an early stop still goes downhill.
pub fn solve(
    ex: &Execution,
    a: &System,
    b: &[f64],
    x: &mut [f64],
    tolerance: f64,
    max_iterations: u32,
    s: &mut CgScratch,
) -> CgReport {
    let n = b.len();
    for v in [&mut s.r, &mut s.z, &mut s.p, &mut s.q] {
        v.clear();
        v.resize(n, 0.0);
    }
    x.fill(0.0);
    s.r.copy_from_slice(b);
    let bnorm = dot(b, b).sqrt();
    if bnorm == 0.0 {
        return CgReport::default();
    }
    a.precondition(ex, &s.r, &mut s.z);
    s.p.copy_from_slice(&s.z);
    let mut rz = dot(&s.r, &s.z);
    let mut report = CgReport {
        iterations: 0,
        relative_residual: 1.0,
    };
    while report.iterations < max_iterations {
        a.apply(ex, &s.p, &mut s.q);
        let pq = dot(&s.p, &s.q);
        if pq <= 0.0 {
            break;
        }
        let alpha = rz / pq;
        for k in 0..n {
            x[k] += alpha * s.p[k];
            s.r[k] -= alpha * s.q[k];
        }
        report.iterations += 1;
        report.relative_residual = dot(&s.r, &s.r).sqrt() / bnorm;
        if report.relative_residual <= tolerance {
            break;
        }
        a.precondition(ex, &s.r, &mut s.z);
        let rz_new = dot(&s.r, &s.z);
        let beta = rz_new / rz;
        rz = rz_new;
        for k in 0..n {
            s.p[k] = s.z[k] + beta * s.p[k];
        }
    }
    report
}

#[cfg(test)]
mod tests {
    use super::super::packs::BAND;
    use super::*;

    // The one-cell scalar kernels that each lane of `packs` repeats term by term: the
    // reference its bits are held against.

    /// y = the cells' band part of A·x, for the cells `cells` (y holds their unknowns, from
    /// `base`).
    fn apply_band(
        cell_start: &[usize],
        cell_len: &[usize],
        all: &[f64],
        cells: Range<usize>,
        base: usize,
        x: &[f64],
        y: &mut [f64],
    ) {
        for c in cells {
            let (start, len) = (cell_start[c], cell_len[c]);
            let end = start + len;
            let (xs, ys) = (&x[start..end], &mut y[start - base..end - base]);
            let band = &all[W * start..W * end];
            for (r, row) in band.chunks_exact(W).enumerate() {
                let lo = r.saturating_sub(BAND);
                // Row r of the lower band, and by symmetry column r of the upper one.
                let (mut acc, xr) = (row[0] * xs[r], xs[r]);
                if r >= BAND {
                    // A full band (most rows): fixed bounds, the same terms in the same order.
                    let row: &[f64; W] = row.try_into().expect("a band row");
                    let xw: &[f64; BAND] = xs[r - BAND..r].try_into().expect("BAND values");
                    let yw: &mut [f64; BAND] =
                        (&mut ys[r - BAND..r]).try_into().expect("BAND values");
                    for k in 1..W {
                        acc += row[k] * xw[BAND - k];
                        yw[BAND - k] += row[k] * xr;
                    }
                } else {
                    for ((&a, &xk), yk) in row[1..=r - lo]
                        .iter()
                        .zip(xs[lo..r].iter().rev())
                        .zip(ys[lo..r].iter_mut().rev())
                    {
                        acc += a * xk;
                        *yk += a * xr;
                    }
                }
                ys[r] = acc;
            }
        }
    }

    /// The banded Cholesky factor of the cells `cells` (the factor, its transpose by rows and the
    /// inverse pivots hold their unknowns, from `base`); returns the pivots clamped.
    fn factor_band(
        cell_start: &[usize],
        cell_len: &[usize],
        band: &[f64],
        cells: Range<usize>,
        base: usize,
        (l, u, inverse_pivot): (&mut [f64], &mut [f64], &mut [f64]),
    ) -> usize {
        let mut clamped = 0;
        for c in cells {
            let (start, len) = (cell_start[c], cell_len[c]);
            let (l, u) = (
                &mut l[W * (start - base)..W * (start - base + len)],
                &mut u[W * (start - base)..W * (start - base + len)],
            );
            let inverse_pivot = &mut inverse_pivot[start - base..start - base + len];
            let band = &band[W * start..W * (start + len)];
            l.copy_from_slice(band);
            // The transpose's band is written as each entry of the factor is found.
            u.fill(0.0);
            for j in 0..len {
                let lo = j.saturating_sub(BAND);
                // Past a cell's first rows the band is full: fixed bounds (most rows), the
                // same terms in the same order as the general loops.
                let full = j >= BAND;
                let mut d = l[W * j];
                if full {
                    let row: &[f64; W] = l[W * j..W * j + W].try_into().expect("a band row");
                    for q in (1..W).rev() {
                        d -= row[q] * row[q];
                    }
                } else {
                    for k in lo..j {
                        let v = l[W * j + (j - k)];
                        d -= v * v;
                    }
                }
                let floor = 1e-12 * band[W * j].abs().max(1e-300);
                if d <= floor {
                    d = floor.max(1e-300);
                    clamped += 1;
                }
                let piv = d.sqrt();
                l[W * j] = piv;
                u[W * j] = piv;
                inverse_pivot[j] = 1.0 / piv;
                let hi = (j + BAND).min(len - 1);
                if j + 1 >= BAND {
                    // Every row below reaches back BAND columns within the cell.
                    let rj: [f64; W] = l[W * j..W * j + W].try_into().expect("a band row");
                    for t in 1..=hi - j {
                        let i = j + t;
                        let ri: &mut [f64; W] =
                            (&mut l[W * i..W * i + W]).try_into().expect("a band row");
                        let mut s = ri[t];
                        for q in (t + 1..W).rev() {
                            s -= ri[q] * rj[q - t];
                        }
                        let lij = s / piv;
                        ri[t] = lij;
                        u[W * j + t] = lij;
                    }
                } else {
                    for i in j + 1..=hi {
                        let lo_i = i.saturating_sub(BAND);
                        let mut s = l[W * i + (i - j)];
                        for k in lo_i.max(lo)..j {
                            s -= l[W * i + (i - k)] * l[W * j + (j - k)];
                        }
                        let lij = s / piv;
                        l[W * i + (i - j)] = lij;
                        u[W * j + (i - j)] = lij;
                    }
                }
            }
        }
        clamped
    }

    /// z = L⁻ᵀ·L⁻¹·r for one cell's factor `lower`, its transpose by rows `upper` and inverse
    /// pivots `inv`.
    fn substitute(lower: &[f64], upper: &[f64], inv: &[f64], rs: &[f64], zs: &mut [f64]) {
        let len = zs.len();
        // Each substitution waits only for its nearest neighbour's result: the farther
        // terms are summed first, off that chain, and the pivot is a product.
        // Rows with a full band take fixed bounds: the same terms in the same order.
        for (i, row) in lower.chunks_exact(W).enumerate() {
            let lo = i.saturating_sub(BAND);
            let mut far = 0.0;
            if i >= BAND {
                let row: &[f64; W] = row.try_into().expect("a band row");
                let zw: &[f64; BAND] = zs[i - BAND..i].try_into().expect("BAND values");
                for k in 2..W {
                    far += row[k] * zw[BAND - k];
                }
            } else {
                for (&a, &zk) in row[2.min(i - lo + 1)..=i - lo]
                    .iter()
                    .zip(zs[lo..i.saturating_sub(1).max(lo)].iter().rev())
                {
                    far += a * zk;
                }
            }
            let near = if i > lo { row[1] * zs[i - 1] } else { 0.0 };
            zs[i] = (rs[i] - far - near) * inv[i];
        }
        for (i, row) in upper.chunks_exact(W).enumerate().rev() {
            let hi = (i + W).min(len);
            let mut far = 0.0;
            if hi == i + W {
                let row: &[f64; W] = row.try_into().expect("a band row");
                let zw: &[f64; W] = zs[i..i + W].try_into().expect("W values");
                for k in 2..W {
                    far += row[k] * zw[k];
                }
            } else if hi > i + 2 {
                for (&a, &zk) in row[2..hi - i].iter().zip(&zs[i + 2..hi]) {
                    far += a * zk;
                }
            }
            let near = if hi > i + 1 { row[1] * zs[i + 1] } else { 0.0 };
            zs[i] = (zs[i] - far - near) * inv[i];
        }
    }

    /// The reference product: the cells' bands, then every contact in the order of
    /// `coupling` (what [`System::apply`] reorders sphere by sphere).
    fn apply_by_contacts(a: &System, x: &[f64], y: &mut [f64]) {
        apply_band(
            &a.cell_start,
            &a.cell_len,
            &a.band,
            0..a.cell_start.len(),
            0,
            x,
            y,
        );
        for &(i, j, m) in &a.coupling {
            let (i, j) = (i as usize, j as usize);
            let xi = DVec3::new(x[3 * i], x[3 * i + 1], x[3 * i + 2]);
            let xj = DVec3::new(x[3 * j], x[3 * j + 1], x[3 * j + 2]);
            let (yi, yj) = (m * xj, m * xi);
            for p in 0..3 {
                y[3 * i + p] -= yi[p];
                y[3 * j + p] -= yj[p];
            }
        }
    }

    /// A dense reference of the matrix (for small systems).
    fn dense(a: &System, n: usize) -> Vec<Vec<f64>> {
        let mut m = vec![vec![0.0; n]; n];
        let mut e = vec![0.0; n];
        let mut col = vec![0.0; n];
        for j in 0..n {
            e.fill(0.0);
            e[j] = 1.0;
            a.apply(&Execution::default(), &e, &mut col);
            for i in 0..n {
                m[i][j] = col[i];
            }
        }
        m
    }

    /// A random positive semi-definite 3×3 block.
    fn random_psd(rnd: &mut impl FnMut() -> f64) -> DMat3 {
        let c = DMat3::from_cols_array(&std::array::from_fn(|_| rnd()));
        c * c.transpose()
    }

    /// Fills each cell (`first`/`count`) with `diagonal` on the diagonal and a random PSD pair
    /// term [m, −m; −m, m] between each sphere and its two predecessors (the full band).
    fn random_cells(
        a: &mut System,
        first: &[u32],
        count: &[u32],
        diagonal: f64,
        rnd: &mut impl FnMut() -> f64,
    ) {
        for (&f, &n) in first.iter().zip(count) {
            let (s0, n) = (f as usize, n as usize);
            for i in 0..n {
                a.add_diagonal(s0 + i, DVec3::splat(diagonal));
                for d in 1..=2.min(i) {
                    let m = random_psd(rnd);
                    a.add_block(s0 + i, s0 + i, &m);
                    a.add_block(s0 + i - d, s0 + i - d, &m);
                    a.add_block(s0 + i, s0 + i - d, &(-m));
                }
            }
        }
    }

    /// Two cells of 8 and 3 spheres (rows with the full band and rows near a cell's ends) with
    /// random SPD-making blocks and a contact between them: the matrix is symmetric, the banded
    /// factor solves each cell's block exactly, and CG solves the whole system to its tolerance.
    #[test]
    fn banded_blocks_factor_and_cg_solve() {
        let mut rnd = crate::builders::xorshift(7);
        let mut a = System::default();
        a.reset(&[0, 8], &[8, 3], &Execution::default());
        random_cells(&mut a, &[0, 8], &[8, 3], 2.0, &mut rnd);
        a.add_coupling(2, 9, random_psd(&mut rnd));
        let n = 33;
        let ex = Execution::default();
        a.factor(&ex);
        assert_eq!(a.clamped_pivots, 0);
        let m = dense(&a, n);
        for i in 0..n {
            for j in 0..n {
                assert!((m[i][j] - m[j][i]).abs() < 1e-12, "symmetric");
            }
        }
        // The preconditioner inverts each cell's block: M·(M⁻¹ e) = e restricted to the cell
        // (the coupling's off-diagonal part is not in it).
        let r: Vec<f64> = (0..n).map(|k| (k as f64 * 0.37).sin()).collect();
        let mut z = vec![0.0; n];
        a.precondition(&ex, &r, &mut z);
        for i in 0..n {
            let cell = |k: usize| (k >= 24) as usize;
            let back: f64 = (0..n)
                .filter(|&j| cell(j) == cell(i))
                .map(|j| m[i][j] * z[j])
                .sum();
            assert!((back - r[i]).abs() < 1e-9, "row {i}: {back} vs {}", r[i]);
        }
        let mut x = vec![0.0; n];
        let rep = solve(&ex, &a, &r, &mut x, 1e-12, 100, &mut CgScratch::default());
        assert!(rep.relative_residual <= 1e-12, "{rep:?}");
        for i in 0..n {
            let ax: f64 = (0..n).map(|j| m[i][j] * x[j]).sum();
            assert!((ax - r[i]).abs() < 1e-9);
        }
    }

    /// Each cell's first sphere, for cells of `counts` spheres in sequence.
    fn first_spheres(counts: &[u32]) -> Vec<u32> {
        counts
            .iter()
            .scan(0, |acc, &n| {
                let f = *acc;
                *acc += n;
                Some(f)
            })
            .collect()
    }

    /// Cells of 1 to 17 spheres in a shuffled order (packs of nearly one length, and packs
    /// padded a lot), one with a direction of no stiffness (a clamped pivot): the packed
    /// preconditioner and product give each cell the scalar kernels' bits, on one thread and
    /// on three, with and without the vector paths.
    #[test]
    fn packed_cells_give_the_scalar_kernels_bits() {
        let counts: Vec<u32> = (0..37).map(|c| 1 + (c * 5 % 17) as u32).collect();
        let first = first_spheres(&counts);
        let spheres = (first[36] + counts[36]) as usize;
        let n = 3 * spheres;
        let build = |ex: &Execution| {
            let mut rnd = crate::builders::xorshift(5);
            let mut a = System::default();
            a.reset(&first, &counts, ex);
            random_cells(&mut a, &first, &counts, 0.5, &mut rnd);
            // The one-sphere cell 0 without stiffness in z.
            a.add_diagonal(0, DVec3::new(0.0, 0.0, -0.5));
            a
        };
        let reference = {
            let a = build(&Execution::default());
            let (mut l, mut u, mut inv) = (
                vec![0.0; a.band.len()],
                vec![0.0; a.band.len()],
                vec![0.0; n],
            );
            let clamped = factor_band(
                &a.cell_start,
                &a.cell_len,
                &a.band,
                0..counts.len(),
                0,
                (&mut l, &mut u, &mut inv),
            );
            let r: Vec<f64> = (0..n).map(|k| (k as f64 * 0.43).sin() - 0.2).collect();
            let mut z = vec![0.0; n];
            for (&s, &len) in a.cell_start.iter().zip(&a.cell_len) {
                substitute(
                    &l[W * s..W * (s + len)],
                    &u[W * s..W * (s + len)],
                    &inv[s..s + len],
                    &r[s..s + len],
                    &mut z[s..s + len],
                );
            }
            let mut y = vec![0.0; n];
            apply_by_contacts(&a, &r, &mut y);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            (clamped, bits(&z), bits(&y), r)
        };
        assert_eq!(
            reference.0, 1,
            "the cell without stiffness in z clamps its pivot"
        );
        let r = &reference.3;
        let run = |ex: &Execution| {
            let mut a = build(ex);
            a.factor(ex);
            let (mut z, mut y) = (vec![0.0; n], vec![0.0; n]);
            a.precondition(ex, r, &mut z);
            a.apply(ex, r, &mut y);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            (a.clamped_pivots, bits(&z), bits(&y), a.groups.len())
        };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        for vector in [true, false] {
            let one = Execution {
                vector,
                ..Default::default()
            };
            let three = Execution {
                serial_below: 0,
                chunk: 20,
                ..one
            };
            for got in [run(&one), pool.install(|| run(&three))] {
                assert_eq!(got.0, reference.0, "clamped pivots");
                assert!(
                    got.1 == reference.1,
                    "preconditioner (vector {vector}, {} runs)",
                    got.3
                );
                assert!(
                    got.2 == reference.2,
                    "product (vector {vector}, {} runs)",
                    got.3
                );
            }
        }
    }

    /// A system of many cells (2 to 12 spheres) with random PSD blocks and contacts between
    /// cells: the factor, the preconditioner, the product and CG give the same bits when the
    /// cells are shared out among three threads in small groups as on one.
    #[test]
    fn the_threads_share_cells_without_changing_a_bit() {
        let counts: Vec<u32> = (0..40).map(|c| 2 + (c * 7 % 11) as u32).collect();
        let first = first_spheres(&counts);
        let spheres = (first[39] + counts[39]) as usize;
        let build = |ex: &Execution| {
            let mut rnd = crate::builders::xorshift(11);
            let mut a = System::default();
            a.reset(&first, &counts, ex);
            random_cells(&mut a, &first, &counts, 1.0, &mut rnd);
            for k in 0..60 {
                let (i, j) = ((k * 37) % spheres, (k * 91 + 5) % spheres);
                let cell = |s: usize| first.iter().rposition(|&f| f as usize <= s).unwrap();
                if cell(i) != cell(j) {
                    a.add_coupling(i, j, random_psd(&mut rnd));
                }
            }
            a
        };
        let n = 3 * spheres;
        let r: Vec<f64> = (0..n).map(|k| (k as f64 * 0.61).cos()).collect();
        // The reference product loops over the contacts, the product over each sphere's.
        let before = {
            let mut y = vec![0.0; n];
            apply_by_contacts(&build(&Execution::default()), &r, &mut y);
            y.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        };
        let run = |ex: &Execution| {
            let a = &mut build(ex);
            a.factor(ex);
            let (mut z, mut y, mut x) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            a.precondition(ex, &r, &mut z);
            a.apply(ex, &r, &mut y);
            let rep = solve(ex, a, &r, &mut x, 1e-10, 200, &mut CgScratch::default());
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            (bits(&z), bits(&y), bits(&x), rep.iterations, a.groups.len())
        };
        let one = run(&Execution::default());
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        let ex = Execution {
            serial_below: 0,
            chunk: 5,
            ..Default::default()
        };
        let three = pool.install(|| run(&ex));
        assert_eq!(one.4, 1);
        assert!(three.4 > 10, "{} groups", three.4);
        assert!(one.3 > 3, "CG took {} iterations", one.3);
        assert_eq!(one.0, three.0, "preconditioner");
        assert_eq!(one.1, three.1, "product");
        assert_eq!(before, one.1, "product by contacts and by spheres");
        assert_eq!((one.2, one.3), (three.2, three.3), "CG");
    }
}
