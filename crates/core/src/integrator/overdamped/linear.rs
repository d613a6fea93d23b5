//! The linear algebra of a Newton iteration: a sparse symmetric matrix held as one banded
//! block per cell (its bonds, bending triplets, surface terms and the diagonal part of its
//! contacts) plus one 3×3 block per contact between cells, the exact banded Cholesky factor of
//! each cell's block as the preconditioner, and preconditioned conjugate gradients. All loops
//! run in a fixed order, so the result does not depend on the thread count.

// Index loops read as the linear algebra they are.
#![allow(clippy::needless_range_loop)]

use glam::{DMat3, DVec3};

/// Half-bandwidth of a cell's block: a bending triplet couples spheres two apart, whose
/// unknowns are at most 3·2 + 2 = 8 apart.
pub const BAND: usize = 8;
const W: usize = BAND + 1;

/// The matrix of one Newton iteration.
#[derive(Clone, Debug, Default)]
pub struct System {
    /// Per cell, the first unknown (3·first sphere) and the unknown count (3·spheres).
    cell_start: Vec<usize>,
    cell_len: Vec<usize>,
    /// Lower band of every cell's block, row-major, `W` per row: entry (r, r − k) at
    /// `band[W·r + k]`; rows of all cells in sequence.
    band: Vec<f64>,
    /// The Cholesky factor of each cell's band (same layout), and its transpose's band by
    /// rows (entry (r, r + k) at `upper[W·r + k]`) for the backward substitution.
    factor: Vec<f64>,
    upper: Vec<f64>,
    inverse_pivot: Vec<f64>,
    /// Contacts between cells: the spheres and the 3×3 block M (the matrix holds −M off the
    /// diagonal; M itself is already in both spheres' diagonal blocks).
    coupling: Vec<(u32, u32, DMat3)>,
    /// Pivots that were not positive (a direction with no stiffness and no drag), clamped.
    pub clamped_pivots: usize,
}

impl System {
    /// Empties the matrix for `first`/`count` (spheres per cell).
    pub fn reset(&mut self, first: &[u32], count: &[u32]) {
        self.cell_start.clear();
        self.cell_len.clear();
        let mut rows = 0;
        for (&f, &n) in first.iter().zip(count) {
            self.cell_start.push(3 * f as usize);
            self.cell_len.push(3 * n as usize);
            rows += 3 * n as usize;
        }
        self.band.clear();
        self.band.resize(W * rows, 0.0);
        self.coupling.clear();
        self.clamped_pivots = 0;
    }

    /// Adds the 3×3 block `m` at spheres (a, b) of one cell, a ≥ b, a − b ≤ 2 (and its
    /// transpose at (b, a), implied by symmetry).
    #[inline]
    pub fn add_block(&mut self, a: usize, b: usize, m: &DMat3) {
        debug_assert!(a >= b && a - b <= 2);
        for p in 0..3 {
            let row = 3 * a + p;
            for q in 0..3 {
                let col = 3 * b + q;
                if col <= row {
                    self.band[W * row + (row - col)] += m.col(q)[p];
                }
            }
        }
    }

    /// Adds `d` to the diagonal of sphere `a`.
    #[inline]
    pub fn add_diagonal(&mut self, a: usize, d: DVec3) {
        for (p, v) in d.to_array().into_iter().enumerate() {
            self.band[W * (3 * a + p)] += v;
        }
    }

    /// Adds a contact between spheres of two cells: M on both diagonal blocks, −M between.
    #[inline]
    pub fn add_coupling(&mut self, i: usize, j: usize, m: DMat3) {
        self.add_block(i, i, &m);
        self.add_block(j, j, &m);
        self.coupling.push((i as u32, j as u32, m));
    }

    /// y = A·x.
    pub fn apply(&self, x: &[f64], y: &mut [f64]) {
        for (&start, &len) in self.cell_start.iter().zip(&self.cell_len) {
            let end = start + len;
            let (xs, ys) = (&x[start..end], &mut y[start..end]);
            let band = &self.band[W * start..W * end];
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
        for &(i, j, m) in &self.coupling {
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

    /// Factors every cell's block (banded Cholesky); a pivot that is not positive is clamped
    /// to a small share of its diagonal and counted.
    pub fn factor(&mut self) {
        self.factor.clear();
        self.factor.extend_from_slice(&self.band);
        // The transpose's band is written as each entry of the factor is found.
        self.upper.clear();
        self.upper.resize(self.factor.len(), 0.0);
        self.inverse_pivot.clear();
        self.inverse_pivot.resize(self.factor.len() / W, 0.0);
        let (l, u) = (&mut self.factor, &mut self.upper);
        let mut clamped = 0;
        for (&start, &len) in self.cell_start.iter().zip(&self.cell_len) {
            for j in start..start + len {
                let lo = j.saturating_sub(BAND).max(start);
                // Past a cell's first rows the band is full: fixed bounds (most rows), the
                // same terms in the same order as the general loops.
                let full = j - start >= BAND;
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
                let floor = 1e-12 * self.band[W * j].abs().max(1e-300);
                if d <= floor {
                    d = floor.max(1e-300);
                    clamped += 1;
                }
                let piv = d.sqrt();
                l[W * j] = piv;
                u[W * j] = piv;
                self.inverse_pivot[j] = 1.0 / piv;
                let hi = (j + BAND).min(start + len - 1);
                if j + 1 >= start + BAND {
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
                        let lo_i = i.saturating_sub(BAND).max(start);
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
        self.clamped_pivots = clamped;
    }

    /// z = M⁻¹·r with M the block-diagonal of the cells' blocks (after [`System::factor`]).
    pub fn precondition(&self, r: &[f64], z: &mut [f64]) {
        for (&start, &len) in self.cell_start.iter().zip(&self.cell_len) {
            let end = start + len;
            let (rs, zs) = (&r[start..end], &mut z[start..end]);
            let inv = &self.inverse_pivot[start..end];
            // Each substitution waits only for its nearest neighbour's result: the farther
            // terms are summed first, off that chain, and the pivot is a product.
            let lower = &self.factor[W * start..W * end];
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
            let upper = &self.upper[W * start..W * end];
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
    a.precondition(&s.r, &mut s.z);
    s.p.copy_from_slice(&s.z);
    let mut rz = dot(&s.r, &s.z);
    let mut report = CgReport {
        iterations: 0,
        relative_residual: 1.0,
    };
    while report.iterations < max_iterations {
        a.apply(&s.p, &mut s.q);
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
        a.precondition(&s.r, &mut s.z);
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
    use super::*;

    /// A dense reference of the matrix (for small systems).
    fn dense(a: &System, n: usize) -> Vec<Vec<f64>> {
        let mut m = vec![vec![0.0; n]; n];
        let mut e = vec![0.0; n];
        let mut col = vec![0.0; n];
        for j in 0..n {
            e.fill(0.0);
            e[j] = 1.0;
            a.apply(&e, &mut col);
            for i in 0..n {
                m[i][j] = col[i];
            }
        }
        m
    }

    /// Two cells of 8 and 3 spheres (rows with the full band and rows near a cell's ends) with
    /// random SPD-making blocks and a contact between them: the matrix is symmetric, the banded
    /// factor solves each cell's block exactly, and CG solves the whole system to its tolerance.
    #[test]
    fn banded_blocks_factor_and_cg_solve() {
        let mut rnd = crate::builders::xorshift(7);
        let mut a = System::default();
        a.reset(&[0, 8], &[8, 3]);
        let mut block = || {
            let c = DMat3::from_cols_array(&std::array::from_fn(|_| rnd()));
            c * c.transpose()
        };
        for (s0, n) in [(0usize, 8usize), (8, 3)] {
            for i in 0..n {
                a.add_diagonal(s0 + i, DVec3::splat(2.0));
                for d in 1..=2.min(i) {
                    let m = block();
                    // A PSD pair term [m, −m; −m, m] between spheres i and i − d.
                    a.add_block(s0 + i, s0 + i, &m);
                    a.add_block(s0 + i - d, s0 + i - d, &m);
                    a.add_block(s0 + i, s0 + i - d, &(-m));
                }
            }
        }
        a.add_coupling(2, 9, block());
        let n = 33;
        let m = dense(&a, n);
        for i in 0..n {
            for j in 0..n {
                assert!((m[i][j] - m[j][i]).abs() < 1e-12, "symmetric");
            }
        }
        a.factor();
        assert_eq!(a.clamped_pivots, 0);
        // The preconditioner inverts each cell's block: M·(M⁻¹ e) = e restricted to the cell
        // (the coupling's off-diagonal part is not in it).
        let r: Vec<f64> = (0..n).map(|k| (k as f64 * 0.37).sin()).collect();
        let mut z = vec![0.0; n];
        a.precondition(&r, &mut z);
        for i in 0..n {
            let cell = |k: usize| (k >= 24) as usize;
            let back: f64 = (0..n)
                .filter(|&j| cell(j) == cell(i))
                .map(|j| m[i][j] * z[j])
                .sum();
            assert!((back - r[i]).abs() < 1e-9, "row {i}: {back} vs {}", r[i]);
        }
        let mut x = vec![0.0; n];
        let rep = solve(&a, &r, &mut x, 1e-12, 100, &mut CgScratch::default());
        assert!(rep.relative_residual <= 1e-12, "{rep:?}");
        for i in 0..n {
            let ax: f64 = (0..n).map(|j| m[i][j] * x[j]).sum();
            assert!((ax - r[i]).abs() < 1e-9);
        }
    }
}
