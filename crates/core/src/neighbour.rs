//! O(N) neighbour search: a uniform 2-d grid (cell list) over x, y with bins of the interaction
//! range plus a Verlet skin, giving for each sphere the spheres of *other* cells within
//! 2a + skin. The list is rebuilt only when some sphere has moved more than skin/2 since the last
//! build (the drift pass measures the largest displacement from
//! [`NeighbourList::reference_positions`]),
//! or when spheres were inserted or renumbered (growth events), so between builds every
//! overlapping pair is guaranteed to be in the list.
//!
//! Besides the full rows the build makes a half list: pair p = (i, j) with i < j lives in row i
//! of `half_j` (CSR by `half_start`, ascending j), and each sphere j has the list of the pairs
//! in which it is the larger index (`lower_of(j)`, ordered by the smaller index). Pair terms
//! are evaluated once, along the half rows; a sphere sums those of its own row there, then
//! gathers those of its lower list, always in the same order, which keeps the sums
//! thread-independent (decision 0005). The order is that of the indices, so the sums do not
//! depend on the skin or the grid either (decision 0011).

use crate::parallel::{self, Execution};
use crate::simd::neighbour::{Candidates, Probe, PAD};
use crate::state::State;

/// (A checkpoint keeps the lists and the positions they were built at; the `serde(skip)`
/// fields are the build's scratch, recomputed whole by every build.)
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct NeighbourList {
    /// Interaction range 2a (µm).
    pub contact: f64,
    /// Verlet skin (µm).
    pub skin: f64,
    /// Slots per sphere in `list` (grown when a sphere has more neighbours; one slot is the
    /// scratch of the branch-free fill).
    capacity: usize,
    /// Per sphere i: the number of its neighbours j > i, and them, `capacity` slots per sphere
    /// (the scan's output, compacted into `half_j`).
    counts: Vec<u32>,
    #[serde(skip)]
    list: Vec<u32>,
    // Grid (counting sort of spheres by bin).
    #[serde(skip)]
    bin_start: Vec<u32>,
    #[serde(skip)]
    sorted: Vec<u32>,
    #[serde(skip)]
    bin_of: Vec<u32>,
    /// Positions and owners in bin order, so the search scans memory sequentially.
    /// Positions in the sorted order, one array per coordinate.
    #[serde(skip)]
    sorted_xyz: [Vec<f64>; 3],
    #[serde(skip)]
    sorted_owner: Vec<u32>,
    /// The counting sorts' scratch.
    #[serde(skip)]
    fill: Vec<u32>,
    nx: usize,
    ny: usize,
    x_min: f64,
    y_min: f64,
    /// Half list: pairs (i, j > i) of row i are `half_start[i]..half_start[i + 1]`.
    half_start: Vec<u32>,
    half_j: Vec<u32>,
    /// The smaller index i of each pair.
    pair_i: Vec<u32>,
    /// Per sphere j: the pairs (i, j) with i < j, CSR by `lower_start`, ordered by i.
    lower_start: Vec<u32>,
    lower_p: Vec<u32>,
    // Positions at the last build.
    x0: Vec<f64>,
    y0: Vec<f64>,
    z0: Vec<f64>,
    /// Number of builds so far (diagnostic).
    pub builds: u64,
    /// The grid the last build would have needed, when it was refused as too large.
    refused: Option<GridRefusal>,
}

/// A neighbour grid refused before allocating: the spheres spread over far more bins than a
/// colony can fill (some were flung out by a numerical explosion), or their extent is not
/// finite. The build then leaves every list empty; the run reports a numerical failure.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GridRefusal {
    /// The spheres' extent in x and y (µm).
    pub extent: (f64, f64),
    /// The bins it would have needed (f64: it may exceed any integer).
    pub bins: f64,
    /// The most bins allowed for this many spheres.
    pub limit: usize,
}

/// The most bins a grid may have for `n` spheres: 2^20 plus 64 per sphere. A colony packed on
/// the glass has about one sphere per bin (bins are ≈ 1.6 µm wide, spheres 1.4 µm); even two
/// founders far apart stay far below this. Above it, spheres were flung out.
pub fn max_bins(n: usize) -> usize {
    (1 << 20) + 64 * n
}

impl NeighbourList {
    pub fn new(contact: f64, skin: f64) -> Self {
        Self {
            contact,
            skin,
            capacity: 16,
            counts: Vec::new(),
            list: Vec::new(),
            bin_start: Vec::new(),
            sorted: Vec::new(),
            bin_of: Vec::new(),
            sorted_xyz: [Vec::new(), Vec::new(), Vec::new()],
            sorted_owner: Vec::new(),
            fill: Vec::new(),
            half_start: Vec::new(),
            half_j: Vec::new(),
            pair_i: Vec::new(),
            lower_start: Vec::new(),
            lower_p: Vec::new(),
            nx: 0,
            ny: 0,
            x_min: 0.0,
            y_min: 0.0,
            x0: Vec::new(),
            y0: Vec::new(),
            z0: Vec::new(),
            builds: 0,
            refused: None,
        }
    }

    /// The grid the last build refused (and left the lists empty), if it did.
    pub fn refused(&self) -> Option<GridRefusal> {
        self.refused
    }

    /// Spheres of other cells within 2a + skin of sphere `i` at the last build: those of smaller
    /// index (ascending), then those of larger index (ascending).
    #[inline]
    pub fn of(&self, i: usize) -> impl Iterator<Item = u32> + '_ {
        let lower = self.lower_of(i).iter().map(|&p| self.pair_i[p as usize]);
        let hs = &self.half_start;
        lower.chain(
            self.half_j[hs[i] as usize..hs[i + 1] as usize]
                .iter()
                .copied(),
        )
    }

    /// The pairs (i, j) in which sphere `j` is the larger index, ordered by i: their terms act
    /// on j with the opposite sign.
    #[inline]
    pub fn lower_of(&self, j: usize) -> &[u32] {
        &self.lower_p[self.lower_start[j] as usize..self.lower_start[j + 1] as usize]
    }

    /// Offsets of the half list: row i holds pairs `half_start()[i]..half_start()[i + 1]`.
    #[inline]
    pub fn half_start(&self) -> &[u32] {
        &self.half_start
    }

    /// The larger index j of every pair, row by row (pairs of row i have i < j).
    #[inline]
    pub fn half_j(&self) -> &[u32] {
        &self.half_j
    }

    /// The smaller index i of every pair, in pair order.
    #[inline]
    pub fn pair_i(&self) -> &[u32] {
        &self.pair_i
    }

    /// Number of pairs in the half list.
    pub fn pairs(&self) -> usize {
        self.half_j.len()
    }

    /// The two spheres (i < j) of pair `p`.
    #[inline]
    pub fn pair(&self, p: usize) -> (u32, u32) {
        (self.pair_i[p], self.half_j[p])
    }

    /// Number of spheres the list was built for.
    pub fn of_len(&self) -> usize {
        self.counts.len()
    }

    /// The sphere positions at the last build, [x, y, z] (one entry per sphere then).
    pub fn reference_positions(&self) -> [&[f64]; 3] {
        [&self.x0, &self.y0, &self.z0]
    }

    /// Whether a list read back (a checkpoint) is one a build could have made: offsets that
    /// rise to the arrays' ends, pairs (i, j > i) within the spheres it was built for, lower
    /// lists that name pairs. An error says what is wrong.
    pub fn check(&self) -> Result<(), String> {
        let n = self.counts.len();
        let csr = |name: &str, start: &[u32], len: usize| -> Result<(), String> {
            let ok = start.len() == n + 1
                && start[0] == 0
                && start.windows(2).all(|w| w[0] <= w[1])
                && start[n] as usize == len;
            ok.then_some(())
                .ok_or_else(|| format!("the neighbour list's {name} offsets are inconsistent"))
        };
        if self.half_start.is_empty() && self.half_j.is_empty() && n == 0 {
            // Never built.
        } else {
            csr("half-list", &self.half_start, self.half_j.len())?;
            csr("lower-list", &self.lower_start, self.lower_p.len())?;
        }
        let pairs = self.half_j.len();
        if self.pair_i.len() != pairs || self.lower_p.len() != pairs {
            return Err("the neighbour list's pair arrays differ in length".into());
        }
        for i in 0..self.half_start.len().saturating_sub(1) {
            for p in self.half_start[i] as usize..self.half_start[i + 1] as usize {
                let j = self.half_j[p] as usize;
                if self.pair_i[p] as usize != i || j <= i || j >= n {
                    return Err(format!(
                        "the neighbour list's pair {p} is not a pair of row {i}"
                    ));
                }
            }
        }
        if self.lower_p.iter().any(|&p| p as usize >= pairs) {
            return Err("the neighbour list's lower lists name pairs it does not have".into());
        }
        if [&self.x0, &self.y0, &self.z0].iter().any(|v| v.len() != n) {
            return Err("the neighbour list's reference positions are not one per sphere".into());
        }
        // One slot is the branch-free fill's scratch; a build doubles it when a row overflows.
        if !(2..=1 << 20).contains(&self.capacity) {
            return Err(format!(
                "the neighbour list's row capacity {} is out of range",
                self.capacity
            ));
        }
        Ok(())
    }

    /// Rebuilds the grid and the lists from the current positions.
    pub fn build(&mut self, s: &State, ex: &Execution) {
        let n = s.spheres();
        let range = self.contact + self.skin;
        let [mut x_min, mut x_max, mut y_min, mut y_max] = parallel::bounds_xy(ex, &s.x, &s.y);
        if n == 0 {
            (x_min, x_max, y_min, y_max) = (0.0, 0.0, 0.0, 0.0);
        }
        self.x_min = x_min;
        self.y_min = y_min;
        // Bins a little wider than the range (by far more than the rounding of the bin
        // coordinates), so that two spheres within range are never two bins apart; found by a
        // product, not a division per coordinate.
        let inv = 1.0 / (range * (1.0 + BIN_MARGIN));
        // The grid's size is checked before anything is allocated for it (a flung-out sphere
        // would otherwise ask for terabytes in the counting sort).
        let (wx, wy) = (x_max - x_min, y_max - y_min);
        let bins_f = ((wx * inv).floor() + 1.0) * ((wy * inv).floor() + 1.0);
        let limit = max_bins(n);
        if !(bins_f.is_finite() && bins_f <= limit as f64) {
            self.refused = Some(GridRefusal {
                extent: (wx, wy),
                bins: bins_f,
                limit,
            });
            self.build_empty(s);
            return;
        }
        self.refused = None;
        self.nx = ((x_max - x_min) * inv).floor() as usize + 1;
        self.ny = ((y_max - y_min) * inv).floor() as usize + 1;
        let (nx, ny) = (self.nx, self.ny);
        let bins = nx * ny;
        self.bin_of.resize(n, 0);
        parallel::map(ex, &mut self.bin_of, |i| {
            let bx = (((s.x[i] - x_min) * inv) as usize).min(nx - 1);
            let by = (((s.y[i] - y_min) * inv) as usize).min(ny - 1);
            (bx + nx * by) as u32
        });
        // Stable: the spheres of a bin stay in index order (determinism).
        self.sorted.resize(n + PAD, 0);
        counting_sort(
            &self.bin_of,
            bins,
            &mut self.bin_start,
            &mut self.sorted,
            &mut self.fill,
        );
        // Positions and owners in bin order, then padding, so that the vector scan reads whole
        // groups of four past a run's end (the lanes past it are masked off).
        for v in self.sorted_xyz.iter_mut() {
            v.resize(n + PAD, 0.0);
        }
        self.sorted_owner.resize(n + PAD, 0);
        {
            let sorted = &self.sorted;
            let [sx, sy, sz] = &mut self.sorted_xyz;
            parallel::map4(
                ex,
                [&mut sx[..n], &mut sy[..n], &mut sz[..n]],
                &mut self.sorted_owner[..n],
                |k| {
                    let i = sorted[k] as usize;
                    ([s.x[i], s.y[i], s.z[i]], s.owner[i])
                },
            );
        }
        for v in &mut self.sorted_xyz {
            v[n..].fill(0.0);
        }
        self.sorted_owner[n..].fill(0);
        self.sorted[n..].fill(0);
        loop {
            self.counts.resize(n, 0);
            self.list.resize(n * self.capacity, 0);
            let cap = self.capacity;
            let grid = RowScan {
                s,
                cap,
                range2: range * range,
                nx: self.nx,
                ny: self.ny,
                bin_start: &self.bin_start,
                sorted: &self.sorted,
                sorted_xyz: &self.sorted_xyz,
                sorted_owner: &self.sorted_owner,
                bin_of: &self.bin_of,
            };
            let avx2 = ex.avx2();
            let overflow =
                parallel::fill_rows(ex, &mut self.list, &mut self.counts, cap, |i, row| {
                    grid.row_on(avx2, i, row)
                });
            if !overflow {
                break;
            }
            self.capacity *= 2;
        }
        self.build_half(n, ex);
        self.x0.clear();
        self.x0.extend_from_slice(&s.x);
        self.y0.clear();
        self.y0.extend_from_slice(&s.y);
        self.z0.clear();
        self.z0.extend_from_slice(&s.z);
        self.builds += 1;
    }

    /// Every list empty for the spheres of `s` (a refused grid): no pairs, reference positions
    /// set, so that what reads the lists sees a consistent, contact-free list.
    fn build_empty(&mut self, s: &State) {
        let n = s.spheres();
        self.nx = 1;
        self.ny = 1;
        self.counts.clear();
        self.counts.resize(n, 0);
        self.half_start.clear();
        self.half_start.resize(n + 1, 0);
        self.half_j.clear();
        self.pair_i.clear();
        self.lower_p.clear();
        self.lower_start.clear();
        self.lower_start.resize(n + 1, 0);
        self.x0.clear();
        self.x0.extend_from_slice(&s.x);
        self.y0.clear();
        self.y0.extend_from_slice(&s.y);
        self.z0.clear();
        self.z0.extend_from_slice(&s.z);
        self.builds += 1;
    }

    /// The half list (CSR) from the scan's rows, and the lower lists by a transpose: pairs are
    /// visited in order, so each sphere's lower list comes out ordered by pair (that is, by i).
    fn build_half(&mut self, n: usize, ex: &Execution) {
        let cap = self.capacity;
        let (list, counts) = (&self.list, &self.counts);
        self.half_start.clear();
        self.half_start.push(0);
        let mut total = 0u32;
        for &c in counts {
            total += c;
            self.half_start.push(total);
        }
        let pairs = total as usize;
        assert!(pairs < u32::MAX as usize, "too many pairs");
        self.half_j.resize(pairs, 0);
        self.pair_i.resize(pairs, 0);
        // One loop per row writing both arrays (rows hold about three pairs: a copy call per
        // row cost more than the copy).
        parallel::for_rows(
            ex,
            &self.half_start,
            &mut self.half_j,
            &mut self.pair_i,
            |i, js, is| {
                for ((j, o), &v) in js.iter_mut().zip(is.iter_mut()).zip(&list[i * cap..]) {
                    *j = v;
                    *o = i as u32;
                }
            },
        );
        // Lower lists: a stable counting sort of the pairs by their larger index j (so each
        // list is ordered by pair, that is by i).
        self.lower_p.resize(pairs, 0);
        counting_sort(
            &self.half_j,
            n,
            &mut self.lower_start,
            &mut self.lower_p,
            &mut self.fill,
        );
    }
}

/// Stable counting sort of the items 0..keys.len() by key (each < `buckets`): `start` gets
/// the buckets' offsets (length `buckets + 1`) and `order[start[b]..start[b + 1]]` the items
/// of bucket b, ascending. Serial: the second thread's wake-up would cost more than half of
/// this loop.
fn counting_sort(
    keys: &[u32],
    buckets: usize,
    start: &mut Vec<u32>,
    order: &mut [u32],
    fill: &mut Vec<u32>,
) {
    assert!(keys.len() < u32::MAX as usize, "too many items");
    start.clear();
    start.resize(buckets + 1, 0);
    for &k in keys {
        start[k as usize + 1] += 1;
    }
    for b in 0..buckets {
        start[b + 1] += start[b];
    }
    fill.clear();
    fill.extend_from_slice(&start[..buckets]);
    for (i, &k) in keys.iter().enumerate() {
        let slot = &mut fill[k as usize];
        order[*slot as usize] = i as u32;
        *slot += 1;
    }
}

/// The scan of one sphere's row from the grid ([`NeighbourList::build`]): what it reads, and
/// the row's three scans always inlined into one entry that is compiled for AVX2 where the CPU
/// has it (as a call per run, three per sphere, a fifth of the vector scan's samples fell on
/// its entry; and as a closure the body was compiled for AVX2 only when the optimiser chose
/// to inline it).
struct RowScan<'a> {
    s: &'a State,
    /// Slots per row (the last is scratch).
    cap: usize,
    range2: f64,
    nx: usize,
    ny: usize,
    bin_start: &'a [u32],
    sorted: &'a [u32],
    sorted_xyz: &'a [Vec<f64>; 3],
    sorted_owner: &'a [u32],
    bin_of: &'a [u32],
}

impl RowScan<'_> {
    crate::simd::avx2_entry!(flag row_on, row_avx2, row(i: usize, row: &mut [u32]) -> (u32, bool));

    /// Row i: its neighbours j > i of other cells within range, ascending, in `row`; returns
    /// (their number, whether the row overflowed).
    #[inline(always)]
    fn row(&self, avx2: bool, i: usize, row: &mut [u32]) -> (u32, bool) {
        let RowScan {
            s,
            cap,
            range2,
            nx,
            ny,
            bin_start,
            sorted,
            sorted_xyz: sxyz,
            sorted_owner: sown,
            bin_of,
        } = *self;
        let b = bin_of[i] as usize;
        let (bx, by) = (b % nx, b / nx);
        let own = s.owner[i];
        let (xi, yi, zi) = (s.x[i], s.y[i], s.z[i]);
        let last = cap - 1;
        let mut count = 0usize;
        for yy in by.saturating_sub(1)..=(by + 1).min(ny - 1) {
            // Bins xx − 1 ..= xx + 1 of a row are consecutive in the sorted order: one scan, in
            // the same order as bin by bin.
            let lo = bin_start[bx.saturating_sub(1) + nx * yy] as usize;
            let hi = bin_start[(bx + 1).min(nx - 1) + nx * yy + 1] as usize;
            let r = lo..hi + PAD;
            let cand = Candidates {
                xyz: [
                    &sxyz[0][r.clone()],
                    &sxyz[1][r.clone()],
                    &sxyz[2][r.clone()],
                ],
                owner: &sown[r.clone()],
                index: &sorted[r],
                len: hi - lo,
            };
            let probe = Probe {
                p: [xi, yi, zi],
                own,
                i,
                range2,
            };
            count = scan(avx2, &cand, &probe, row, count);
        }
        // Ascending j: the order of a sphere's contact sums is then that of the indices,
        // whatever the skin, the grid or the positions at the build (decision 0011).
        if count < cap {
            row[..count].sort_unstable();
        }
        // A full row (no scratch slot left) counts as overflow.
        (count.min(last) as u32, count >= cap)
    }
}

/// How much wider than the range a bin is, relatively: a bin coordinate's rounding (about
/// 1e-16 times the coordinate, far fewer than 1e6 bins a side) can then never put two spheres
/// within range two bins apart (defensive: with bins of exactly the range nothing would
/// guarantee it).
const BIN_MARGIN: f64 = 1e-9;

/// Appends to `row` (from `count` on) every candidate j within the probe's range of its
/// position that belongs to another cell and has j > i, in order, and returns the new count. Without a
/// branch: about a third of the candidates pass, unpredictably; the slot at `count` is scratch
/// until a neighbour is kept there (`row`'s last slot is scratch too: a count past it is
/// overflow). With AVX2 four candidates are tested at once, with the same operations.
#[inline(always)]
fn scan(avx2: bool, c: &Candidates, probe: &Probe, row: &mut [u32], count: usize) -> usize {
    #[cfg(target_arch = "x86_64")]
    {
        if avx2 {
            // SAFETY: `avx2` comes from `Execution::avx2()`, which detected the feature.
            return unsafe { crate::simd::neighbour::scan(c, probe, row, count) };
        }
    }
    let _ = avx2;
    scan_scalar(c, probe, row, count)
}

#[inline(always)]
fn scan_scalar(c: &Candidates, probe: &Probe, row: &mut [u32], mut count: usize) -> usize {
    let Probe { p, own, i, range2 } = *probe;
    let last = row.len() - 1;
    let [x, y, z] = c.xyz;
    for q in 0..c.len {
        let (dx, dy, dz) = (p[0] - x[q], p[1] - y[q], p[2] - z[q]);
        let j = c.index[q];
        let keep = (dx * dx + dy * dy + dz * dz < range2) & (c.owner[q] != own) & (j as usize > i);
        row[count.min(last)] = j;
        count += keep as usize;
    }
    count
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;
    use proptest::prelude::*;

    fn random_state(points: &[(f64, f64, f64)], per_cell: usize) -> State {
        let mut s = State::default();
        for (c, chunk) in points.chunks(per_cell).enumerate() {
            let p: Vec<DVec3> = chunk.iter().map(|&(x, y, z)| DVec3::new(x, y, z)).collect();
            let v = vec![DVec3::ZERO; p.len()];
            s.push_cell(&p, &v, 1.0, 0.0, c as u64, u64::MAX, 0, 0.0);
        }
        s
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]
        #[test]
        fn finds_exactly_the_brute_force_pairs(
            pts in prop::collection::vec((-15.0f64..15.0, -15.0f64..15.0, 0.0f64..2.0), 2..400),
            per_cell in 1usize..6,
            skin in 0.05f64..0.6,
        ) {
            let s = random_state(&pts, per_cell);
            let mut nl = NeighbourList::new(1.4, skin);
            nl.build(&s, &Execution::default());
            let n = s.spheres();
            for i in 0..n {
                let mut found: Vec<u32> = nl.of(i)
                    .filter(|&j| (s.position(i) - s.position(j as usize)).length() < 1.4)
                    .collect();
                found.sort();
                let brute: Vec<u32> = (0..n as u32)
                    .filter(|&j| s.owner[j as usize] != s.owner[i]
                        && (s.position(i) - s.position(j as usize)).length() < 1.4)
                    .collect();
                prop_assert_eq!(found, brute);
                // Every pair of i is in i's half row or in its lower list, exactly once.
                let hs = nl.half_start();
                let mut pairs: Vec<u32> = nl.half_j()[hs[i] as usize..hs[i + 1] as usize].to_vec();
                for &p in nl.lower_of(i) {
                    let (a, b) = nl.pair(p as usize);
                    prop_assert_eq!(b as usize, i);
                    pairs.push(a);
                }
                pairs.sort();
                let mut all: Vec<u32> = nl.of(i).collect();
                all.sort();
                prop_assert_eq!(pairs, all);
            }
        }
    }

    /// The vector scan keeps the same candidates in the same order as the scalar one, for
    /// every remainder length, with the scratch slot and an overflowing row.
    #[test]
    fn vector_scan_is_the_scalar_scan() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        for len in [0usize, 1, 2, 3, 4, 5, 6, 7, 64, 203] {
            // The padding would pass every test (at the probe, another cell, j > i): the mask
            // must drop it.
            let mut xyz: [Vec<f64>; 3] =
                std::array::from_fn(|_| (0..len).map(|_| rng.gen_range(-2.0..2.0)).collect());
            for (v, p) in xyz.iter_mut().zip([0.1, -0.2, 0.3]) {
                v.extend([p; PAD]);
            }
            let mut owner: Vec<u32> = (0..len).map(|_| rng.gen_range(0..4)).collect();
            owner.extend([0; PAD]);
            let mut index: Vec<u32> = (0..len).map(|_| rng.gen_range(0..300)).collect();
            index.extend([299; PAD]);
            let c = Candidates {
                xyz: [&xyz[0], &xyz[1], &xyz[2]],
                owner: &owner,
                index: &index,
                len,
            };
            for cap in [4usize, 256] {
                let (mut a, mut b) = (vec![7u32; cap], vec![7u32; cap]);
                let probe = Probe {
                    p: [0.1, -0.2, 0.3],
                    own: 2,
                    i: 150,
                    range2: 1.7 * 1.7,
                };
                let na = scan(crate::simd::detected(), &c, &probe, &mut a, 1);
                let nb = scan_scalar(&c, &probe, &mut b, 1);
                assert_eq!(na, nb, "len {len}, cap {cap}");
                // The last slot is scratch (what it holds after an overflow is not kept).
                let kept = na.min(cap - 1);
                assert_eq!(a[..kept], b[..kept], "len {len}, cap {cap}");
                if len == 203 && cap == 256 {
                    assert!(nb > 10 && nb < 150, "both kinds tested: {nb} kept");
                }
            }
        }
    }

    #[test]
    fn dense_packing_overflows_capacity_gracefully() {
        // 400 single-sphere cells in a 3×3 µm square: far more neighbours each than the initial
        // slots of a row (16), so the rows must grow.
        let pts: Vec<(f64, f64, f64)> = (0..400)
            .map(|k| ((k % 20) as f64 * 0.15, (k / 20) as f64 * 0.15, 0.7))
            .collect();
        let s = random_state(&pts, 1);
        let mut nl = NeighbourList::new(1.4, 0.3);
        nl.build(&s, &Execution::default());
        let i = 210;
        let brute = (0..400)
            .filter(|&j| j != i && (s.position(i) - s.position(j)).length() < 1.7)
            .count();
        assert_eq!(nl.of(i).count(), brute);
        assert!(brute > 48);
    }
}
