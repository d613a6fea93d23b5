//! The cells' banded blocks solved eight at a time: the cells of a run are packed in lanes
//! (longest first, so that a pack's cells are of nearly one length), each lane doing the
//! scalar factor, substitutions and band product of its own cell, term by term in the same
//! order. A pack's shorter cells are padded at their end with rows that are 1 on the diagonal
//! and +0 elsewhere, which no earlier row reads: the padding adds only +0 terms that leave
//! every sum as it was (a subtraction of +0, or the product's addition of −0), so each lane
//! gives the scalar kernel's bits (`tests` below hold them against it). The loops over the
//! lanes are independent, which the compiler turns into vector instructions (AVX2 in the
//! entries made here, SSE2 otherwise; the same IEEE operations either way, no fused
//! multiply-adds).

// Index loops read as the linear algebra they are.
#![allow(clippy::needless_range_loop)]

use std::cell::RefCell;
use std::ops::Range;

/// Half-bandwidth of a cell's block: a bending triplet couples spheres two apart, whose
/// unknowns are at most 3·2 + 2 = 8 apart.
pub const BAND: usize = 8;
/// Entries of a band row: the diagonal and `BAND` to its left.
pub const W: usize = BAND + 1;

/// Cells a pack holds: eight, two AVX2 registers a value, so that two independent chains of
/// each substitution overlap (four took the same time within this host's noise).
pub const LANES: usize = 8;
/// One value of each of a pack's cells.
pub type Lane = [f64; LANES];
/// One band row (entry k is column r − k) of each of a pack's cells.
pub type Row = [Lane; W];

const ZERO: Lane = [0.0; LANES];

thread_local! {
    /// Each thread's gathered vectors of one pack (every value is written before it is read),
    /// kept so that a conjugate-gradient iteration allocates nothing.
    static SCRATCH: RefCell<(Vec<Lane>, Vec<Lane>)> = const { RefCell::new((Vec::new(), Vec::new())) };
}
/// No cell in this lane.
const EMPTY: u32 = u32::MAX;

/// Up to [`LANES`] cells solved together.
#[derive(Clone, Copy, Debug)]
pub struct Pack {
    cells: [u32; LANES],
    /// Rows of the pack: its longest cell's unknowns.
    rows: usize,
    /// Its first row among its run's packed rows.
    at: usize,
}

/// The packs of every run of cells, and the factors of their blocks.
#[derive(Clone, Debug, Default)]
pub struct Packed {
    packs: Vec<Pack>,
    /// Per run of cells (the threads' groups), its packs and its packed rows.
    runs: Vec<(Range<usize>, Range<usize>)>,
    /// The packs' band rows (gathered by the factor, read by the product).
    band: Vec<Row>,
    factor: Vec<Row>,
    upper: Vec<Row>,
    inverse_pivot: Vec<Lane>,
    order: Vec<u32>,
}

impl Packed {
    /// Packs the cells of each run in `runs` (`cell_len[c]`: unknowns of cell c), longest
    /// first (ties by index).
    pub fn pack(&mut self, cell_len: &[usize], runs: impl Iterator<Item = Range<usize>>) {
        self.packs.clear();
        self.runs.clear();
        let mut at = 0;
        for cells in runs {
            self.order.clear();
            self.order.extend(cells.map(|c| c as u32));
            self.order
                .sort_by_key(|&c| (std::cmp::Reverse(cell_len[c as usize]), c));
            let first_pack = self.packs.len();
            let first_row = at;
            for chunk in self.order.chunks(LANES) {
                let mut p = Pack {
                    cells: [EMPTY; LANES],
                    rows: cell_len[chunk[0] as usize],
                    at: at - first_row,
                };
                p.cells[..chunk.len()].copy_from_slice(chunk);
                at += p.rows;
                self.packs.push(p);
            }
            self.runs
                .push((first_pack..self.packs.len(), first_row..at));
        }
        self.band.resize(at, [ZERO; W]);
        self.factor.resize(at, [ZERO; W]);
        self.upper.resize(at, [ZERO; W]);
        self.inverse_pivot.resize(at, ZERO);
    }

    /// Gathers a run's packs from the cells' band rows (`band`, `W` per row of all cells;
    /// cell c from row `cell_start[c]`) and factors them; returns the pivots clamped. The
    /// slices are the run's packed rows (see [`Packed::split`]).
    pub fn factor_run(
        avx2: bool,
        packs: &[Pack],
        cells: (&[usize], &[usize]),
        band: &[f64],
        out: RunRows,
    ) -> usize {
        #[cfg(target_arch = "x86_64")]
        {
            if avx2 {
                // SAFETY: `avx2` comes from `Execution::avx2()`, which detected the feature.
                return unsafe { factor_run_avx2(packs, cells, band, out) };
            }
        }
        let _ = avx2;
        factor_run_body(packs, cells, band, out)
    }

    /// Each run's packs and its share of the packed rows, cut apart so that the runs can be
    /// factored at once.
    pub fn split(&mut self) -> Vec<(&[Pack], RunRows<'_>)> {
        let Self {
            packs,
            runs,
            band,
            factor,
            upper,
            inverse_pivot,
            ..
        } = self;
        let (mut bd, mut f, mut u, mut inv) = (
            &mut band[..],
            &mut factor[..],
            &mut upper[..],
            &mut inverse_pivot[..],
        );
        let mut out = Vec::with_capacity(runs.len());
        for (run_packs, rows) in runs.iter() {
            let n = rows.len();
            let (x, y) = std::mem::take(&mut bd).split_at_mut(n);
            bd = y;
            let (a, b) = std::mem::take(&mut f).split_at_mut(n);
            f = b;
            let (c, d) = std::mem::take(&mut u).split_at_mut(n);
            u = d;
            let (e, h) = std::mem::take(&mut inv).split_at_mut(n);
            inv = h;
            out.push((&packs[run_packs.clone()], (x, a, c, e)));
        }
        out
    }

    /// zs = the cells' blocks⁻¹·r for run `g` (zs: the run's unknowns, from unknown `base`).
    pub fn precondition_run(
        &self,
        avx2: bool,
        g: usize,
        cells: (&[usize], &[usize]),
        base: usize,
        r: &[f64],
        zs: &mut [f64],
    ) {
        self.precondition_on(avx2, g, cells, base, r, zs)
    }

    crate::simd::avx2_entry!(
        precondition_on,
        precondition_avx2,
        precondition_body(
            g: usize,
            cells: (&[usize], &[usize]),
            base: usize,
            r: &[f64],
            zs: &mut [f64]
        ) -> ()
    );

    #[inline(always)]
    fn precondition_body(
        &self,
        g: usize,
        (cell_start, cell_len): (&[usize], &[usize]),
        base: usize,
        r: &[f64],
        zs: &mut [f64],
    ) {
        SCRATCH.with_borrow_mut(|(z, _)| {
            let (packs, run_rows) = &self.runs[g];
            for p in &self.packs[packs.clone()] {
                let rows = run_rows.start + p.at..run_rows.start + p.at + p.rows;
                z.resize(p.rows, ZERO);
                gather(p, cell_start, cell_len, r, 0.0, &mut z[..p.rows]);
                substitute(
                    &self.factor[rows.clone()],
                    &self.upper[rows.clone()],
                    &self.inverse_pivot[rows],
                    &mut z[..p.rows],
                );
                scatter(p, cell_start, cell_len, &z[..p.rows], base, zs);
            }
        })
    }

    /// ys = the cells' band part of A·x for run `g`, after its factor (ys: the run's
    /// unknowns, from unknown `base`).
    pub fn apply_run(
        &self,
        avx2: bool,
        g: usize,
        cells: (&[usize], &[usize]),
        base: usize,
        x: &[f64],
        ys: &mut [f64],
    ) {
        self.apply_on(avx2, g, cells, base, x, ys)
    }

    crate::simd::avx2_entry!(
        apply_on,
        apply_avx2,
        apply_body(
            g: usize,
            cells: (&[usize], &[usize]),
            base: usize,
            x: &[f64],
            ys: &mut [f64]
        ) -> ()
    );

    #[inline(always)]
    fn apply_body(
        &self,
        g: usize,
        (cell_start, cell_len): (&[usize], &[usize]),
        base: usize,
        x: &[f64],
        ys: &mut [f64],
    ) {
        SCRATCH.with_borrow_mut(|(xp, yp)| {
            let (packs, run_rows) = &self.runs[g];
            for p in &self.packs[packs.clone()] {
                let rows = &self.band[run_rows.start + p.at..run_rows.start + p.at + p.rows];
                xp.resize(p.rows, ZERO);
                yp.resize(p.rows, ZERO);
                let (xp, yp) = (&mut xp[..p.rows], &mut yp[..p.rows]);
                // Padding of −0: its products with the padding's +0 entries are −0, which
                // added to any sum leaves it as it was.
                gather(p, cell_start, cell_len, x, -0.0, xp);
                product(rows, xp, yp);
                scatter(p, cell_start, cell_len, yp, base, ys);
            }
        })
    }
}

/// The lanes' values of `v` (all cells' unknowns) into `out` (the pack's rows; `pad` in the
/// rows past a lane's cell and in empty lanes).
#[inline(always)]
fn gather(
    p: &Pack,
    cell_start: &[usize],
    cell_len: &[usize],
    v: &[f64],
    pad: f64,
    out: &mut [Lane],
) {
    for (lane, &c) in p.cells.iter().enumerate() {
        let len = if c == EMPTY { 0 } else { cell_len[c as usize] };
        if len > 0 {
            let s = cell_start[c as usize];
            for (o, &x) in out.iter_mut().zip(&v[s..s + len]) {
                o[lane] = x;
            }
        }
        for o in &mut out[len..] {
            o[lane] = pad;
        }
    }
}

/// The lanes' values in `from` back into `v` (unknowns from `base`), each cell's own rows.
#[inline(always)]
fn scatter(
    p: &Pack,
    cell_start: &[usize],
    cell_len: &[usize],
    from: &[Lane],
    base: usize,
    v: &mut [f64],
) {
    for (lane, &c) in p.cells.iter().enumerate() {
        if c == EMPTY {
            continue;
        }
        let (s, len) = (cell_start[c as usize] - base, cell_len[c as usize]);
        for (x, f) in v[s..s + len].iter_mut().zip(from) {
            *x = f[lane];
        }
    }
}

/// The pack's band rows from every cell's (`W` per row), padded: 1 on the diagonal and +0
/// elsewhere past a lane's cell.
#[inline(always)]
fn gather_band(p: &Pack, cell_start: &[usize], cell_len: &[usize], band: &[f64], out: &mut [Row]) {
    let mut pad = [ZERO; W];
    pad[0] = [1.0; LANES];
    out.fill(pad);
    for (lane, &c) in p.cells.iter().enumerate() {
        if c == EMPTY {
            continue;
        }
        let (s, len) = (cell_start[c as usize], cell_len[c as usize]);
        for (r, row) in out[..len].iter_mut().enumerate() {
            let from = &band[W * (s + r)..W * (s + r) + W];
            for k in 0..W {
                row[k][lane] = from[k];
            }
        }
    }
}

/// A run's packed rows: band, factor, its transpose, inverse pivots.
pub type RunRows<'a> = (&'a mut [Row], &'a mut [Row], &'a mut [Row], &'a mut [Lane]);

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn factor_run_avx2(
    packs: &[Pack],
    cells: (&[usize], &[usize]),
    band: &[f64],
    out: RunRows,
) -> usize {
    factor_run_body(packs, cells, band, out)
}

#[inline(always)]
fn factor_run_body(
    packs: &[Pack],
    (cell_start, cell_len): (&[usize], &[usize]),
    band: &[f64],
    (rows, factor, upper, inverse_pivot): RunRows,
) -> usize {
    let mut clamped = 0;
    for p in packs {
        let at = p.at..p.at + p.rows;
        gather_band(p, cell_start, cell_len, band, &mut rows[at.clone()]);
        let n = factor_pack(
            &rows[at.clone()],
            &mut factor[at.clone()],
            &mut upper[at.clone()],
            &mut inverse_pivot[at],
        );
        clamped += n.iter().sum::<usize>();
    }
    clamped
}

/// The banded Cholesky factor of a pack's blocks `band` into `l` (and its transpose's band
/// by rows into `u`, entry (r, r + k) at `u[r][k]`, and the inverse pivots); returns the
/// pivots clamped in each lane (a pivot that is not positive is clamped to a small share of
/// its diagonal).
#[inline(always)]
fn factor_pack(band: &[Row], l: &mut [Row], u: &mut [Row], inv: &mut [Lane]) -> [usize; LANES] {
    let rows = band.len();
    l.copy_from_slice(band);
    u.fill([ZERO; W]);
    let mut clamped = [0; LANES];
    for j in 0..rows {
        // Entries before a cell's first row are +0: their terms subtract +0.
        let mut d = l[j][0];
        for q in (1..W).rev() {
            for v in 0..LANES {
                d[v] -= l[j][q][v] * l[j][q][v];
            }
        }
        let mut piv = ZERO;
        for v in 0..LANES {
            let floor = 1e-12 * band[j][0][v].abs().max(1e-300);
            if d[v] <= floor {
                d[v] = floor.max(1e-300);
                clamped[v] += 1;
            }
            piv[v] = d[v].sqrt();
            inv[j][v] = 1.0 / piv[v];
        }
        l[j][0] = piv;
        u[j][0] = piv;
        let rj = l[j];
        for t in 1..=(j + BAND).min(rows - 1) - j {
            let ri = &mut l[j + t];
            let mut s = ri[t];
            for q in (t + 1..W).rev() {
                for v in 0..LANES {
                    s[v] -= ri[q][v] * rj[q - t][v];
                }
            }
            for v in 0..LANES {
                s[v] /= piv[v];
            }
            ri[t] = s;
            u[j][t] = s;
        }
    }
    clamped
}

/// z ← L⁻ᵀ·L⁻¹·z for a pack's factor `lower`, its transpose by rows `upper` and inverse
/// pivots `inv`.
#[inline(always)]
fn substitute(lower: &[Row], upper: &[Row], inv: &[Lane], z: &mut [Lane]) {
    let rows = z.len();
    // Each substitution waits only for its nearest neighbour's result: the farther terms
    // are summed first, off that chain, and the pivot is a product.
    for i in 0..rows {
        let row = &lower[i];
        let mut far = ZERO;
        for k in 2..=i.min(BAND) {
            for v in 0..LANES {
                far[v] += row[k][v] * z[i - k][v];
            }
        }
        let mut zi = z[i];
        for v in 0..LANES {
            let near = if i > 0 { row[1][v] * z[i - 1][v] } else { 0.0 };
            zi[v] = (zi[v] - far[v] - near) * inv[i][v];
        }
        z[i] = zi;
    }
    for i in (0..rows).rev() {
        let row = &upper[i];
        let hi = (i + W).min(rows);
        let mut far = ZERO;
        for k in 2..hi.saturating_sub(i) {
            for v in 0..LANES {
                far[v] += row[k][v] * z[i + k][v];
            }
        }
        let mut zi = z[i];
        for v in 0..LANES {
            let near = if hi > i + 1 {
                row[1][v] * z[i + 1][v]
            } else {
                0.0
            };
            zi[v] = (zi[v] - far[v] - near) * inv[i][v];
        }
        z[i] = zi;
    }
}

/// y = a pack's band times x (rows of the lower band; the upper by symmetry).
#[inline(always)]
fn product(band: &[Row], x: &[Lane], y: &mut [Lane]) {
    for r in 0..band.len() {
        let row = &band[r];
        let xr = x[r];
        let mut acc = ZERO;
        for v in 0..LANES {
            acc[v] = row[0][v] * xr[v];
        }
        for k in 1..=r.min(BAND) {
            for v in 0..LANES {
                acc[v] += row[k][v] * x[r - k][v];
                y[r - k][v] += row[k][v] * xr[v];
            }
        }
        y[r] = acc;
    }
}
