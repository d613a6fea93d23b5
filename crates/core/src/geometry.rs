//! The colony as a disk (MODEL.md M8): the projected sphere discs are rasterised on a grid of
//! `pixel_size`, interior holes are filled, and the footprint gives the area A, the centre (mean
//! of the sphere centres) and the radius R. A cell is peripheral if one of its sphere discs covers
//! a boundary pixel of the filled footprint. For two colliding colonies (paper Appendix C) the
//! footprint is split between two disks centred at the founders' initial positions.

use crate::config::RadiusDefinition;
use crate::parallel::{self, Execution};
use crate::state::State;

/// One disk of the agarose model.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Disk {
    pub cx: f64,
    pub cy: f64,
    /// R_eff = max(R, R₀), the radius the agarose forces use (µm).
    pub radius: f64,
    /// Footprint area assigned to this disk (µm²).
    pub area: f64,
}

#[derive(Clone, Debug, Default)]
pub struct GeometryParams {
    pub pixel: f64,
    pub sphere_radius: f64,
    pub radius_definition: Option<RadiusDefinition>,
    pub min_radius: f64,
    /// Fixed disk centres for two founders; None for a single colony.
    pub founder_centres: Option<[(f64, f64); 2]>,
}

/// (A checkpoint keeps what the dynamics and the raster's readers see between refreshes; the
/// `serde(skip)` fields are scratch that every refresh recomputes whole.)
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct Geometry {
    /// Filled footprint area A (µm²).
    pub area: f64,
    /// Mean of the sphere centres (x, y).
    pub centre: (f64, f64),
    /// √(A/π) of the whole footprint (µm), used for d_inv.
    pub area_radius: f64,
    pub disks: Vec<Disk>,
    /// Per cell: covers a boundary pixel of the footprint.
    pub peripheral: Vec<bool>,
    /// Per cell: index of its disk.
    pub cell_disk: Vec<u8>,
    // Raster scratch (kept to avoid allocation).
    raster: Vec<u8>,
    /// Per pixel: 1 where the footprint borders the outside.
    #[serde(skip)]
    boundary: Vec<u8>,
    /// Per tile of TILE × TILE pixels: 1 where it holds a boundary pixel (most discs lie in
    /// tiles without one, which the periphery test then skips).
    #[serde(skip)]
    tiles: Vec<u8>,
    #[serde(skip)]
    tiles_x: usize,
    /// Per sphere: the pixel box of its disc (x from, x to, y from, y to; inclusive).
    #[serde(skip)]
    boxes: Vec<[u32; 4]>,
    /// Per cell: (disk, peripheral, reach from the disk centre), filled in parallel.
    #[serde(skip)]
    cell_scratch: Vec<(u8, bool, f64)>,
    #[serde(skip)]
    queue: Vec<u32>,
    /// The pixel centres' x of the raster's columns and y of its rows.
    #[serde(skip)]
    pixel_x: Vec<f64>,
    #[serde(skip)]
    pixel_y: Vec<f64>,
    nx: usize,
    ny: usize,
    x0: f64,
    y0: f64,
    pixel: f64,
    /// The raster the last refresh would have needed, when it was refused as too large.
    refused: Option<RasterRefusal>,
}

/// A footprint raster refused before allocating or flooding it: the spheres spread over far
/// more pixels than a colony covers (flung out by a numerical explosion), or their extent is
/// not finite. The refresh then keeps the previous geometry; the run reports a numerical failure.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RasterRefusal {
    /// The spheres' extent in x and y (µm).
    pub extent: (f64, f64),
    /// The pixels it would have needed (f64: it may exceed any integer).
    pub pixels: f64,
    /// The most pixels allowed for this many spheres.
    pub limit: usize,
}

/// The most raster pixels for `n` spheres of radius `a` at pixel `px`: 2^24 plus 256 discs'
/// boxes per sphere. A colony lying on the glass covers fewer pixels than its spheres' discs;
/// two founders far apart stay far below this. Above it, spheres were flung out.
pub fn max_pixels(n: usize, a: f64, px: f64) -> usize {
    let disc = (2.0 * a / px).ceil().powi(2);
    (1usize << 24).saturating_add((256.0 * disc * n as f64).min(1e15) as usize)
}

/// Side of the boundary mask's tiles, in pixels (a tile row is one u64).
const TILE: usize = 8;

const EMPTY: u8 = 0;
const COVERED: u8 = 1;
const OUTSIDE: u8 = 2;
// The stamp ORs the pixel test into EMPTY pixels.
const _: () = assert!(EMPTY == 0 && COVERED == 1);

impl Geometry {
    #[inline]
    pub fn disk_of(&self, k: u8) -> &Disk {
        &self.disks[k as usize]
    }

    /// Pixel of the raster at (ix, iy): covered by a disc, outside, or an enclosed hole.
    pub fn is_footprint(&self, ix: usize, iy: usize) -> bool {
        self.raster[ix + self.nx * iy] != OUTSIDE
    }

    /// Raster size (nx, ny), origin and pixel size, for drawing the footprint.
    pub fn raster_frame(&self) -> (usize, usize, f64, f64, f64) {
        (self.nx, self.ny, self.x0, self.y0, self.pixel)
    }

    /// Whether a geometry read back (a checkpoint) fits a colony of `cells` cells: one flag
    /// and one disk index per cell, every index naming a disk, a raster of its frame's size.
    pub fn check(&self, cells: usize) -> Result<(), String> {
        if self.peripheral.len() != cells || self.cell_disk.len() != cells {
            return Err(format!("the geometry is not one of {cells} cells"));
        }
        if self
            .cell_disk
            .iter()
            .any(|&k| k as usize >= self.disks.len())
        {
            return Err("the geometry names a disk it does not have".into());
        }
        if self.nx.checked_mul(self.ny) != Some(self.raster.len()) {
            return Err("the geometry's raster does not fit its frame".into());
        }
        Ok(())
    }

    /// Recomputes everything from the sphere positions (default [`Execution`]).
    pub fn refresh(&mut self, s: &State, p: &GeometryParams) {
        self.refresh_with(s, p, &Execution::default());
    }

    /// Recomputes everything from the sphere positions, run as `ex` says: the raster's frame,
    /// the discs stamped, the background flooded from the border, the footprint counted per
    /// disk with its boundary mask, then the cells' disks and periphery and the disks.
    pub fn refresh_with(&mut self, s: &State, p: &GeometryParams, ex: &Execution) {
        if !self.frame(s, p) {
            return;
        }
        self.stamp_discs(s, p.sphere_radius, ex);
        // Flood the background from the border; what stays EMPTY is an enclosed hole.
        self.flood_outside();
        // Footprint area, split between the disks.
        // One or two disks; fixed-size arrays so that a refresh allocates nothing.
        let (centre_buf, n_disks) = match p.founder_centres {
            Some(c) => (c, 2),
            None => ([self.centre, self.centre], 1),
        };
        let centres = &centre_buf[..n_disks];
        let pix = self.count_footprint(centres, s.spheres(), ex);
        let total: usize = pix.iter().sum();
        self.area = total as f64 * p.pixel * p.pixel;
        self.area_radius = (self.area / std::f64::consts::PI).sqrt();
        self.classify_cells(s, p, centres, pix, ex);
    }

    /// The raster the last refresh refused (keeping the geometry before it), if it did.
    pub fn refused(&self) -> Option<RasterRefusal> {
        self.refused
    }

    /// The centre of mass, and the raster's frame around the spheres (cleared); false, with
    /// the refusal recorded and nothing allocated, when the frame would be too large.
    fn frame(&mut self, s: &State, p: &GeometryParams) -> bool {
        let n = s.spheres();
        let a = p.sphere_radius;
        let px = p.pixel;
        let (mut xmin, mut xmax, mut ymin, mut ymax) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        let (mut sx, mut sy) = (0.0, 0.0);
        for i in 0..n {
            xmin = xmin.min(s.x[i]);
            xmax = xmax.max(s.x[i]);
            ymin = ymin.min(s.y[i]);
            ymax = ymax.max(s.y[i]);
            sx += s.x[i];
            sy += s.y[i];
        }
        // Two empty pixels of margin so that the border is background.
        let margin = a + 2.0 * px;
        let (wx, wy) = (xmax - xmin + 2.0 * margin, ymax - ymin + 2.0 * margin);
        let pixels = ((wx / px).ceil() + 1.0) * ((wy / px).ceil() + 1.0);
        let limit = max_pixels(n, a, px);
        if !(pixels.is_finite() && pixels <= limit as f64) {
            self.refused = Some(RasterRefusal {
                extent: (wx, wy),
                pixels,
                limit,
            });
            return false;
        }
        self.refused = None;
        self.centre = (sx / n as f64, sy / n as f64);
        self.x0 = xmin - margin;
        self.y0 = ymin - margin;
        self.pixel = px;
        self.nx = ((xmax + margin - self.x0) / px).ceil() as usize + 1;
        self.ny = ((ymax + margin - self.y0) / px).ceil() as usize + 1;
        self.raster.clear();
        self.raster.resize(self.nx * self.ny, EMPTY);
        true
    }

    /// Bands of rows for the parallel raster passes (a few per thread, for balance).
    fn band_rows(&self) -> usize {
        self.ny.div_ceil(4 * rayon::current_num_threads()).max(1)
    }

    /// Every sphere's disc of radius `a` stamped COVERED on the raster.
    fn stamp_discs(&mut self, s: &State, a: f64, ex: &Execution) {
        let n = s.spheres();
        let (nx, ny, px) = (self.nx, self.ny, self.pixel);
        // Stamp the discs, in bands of rows (in parallel: a pixel ends COVERED if any disc
        // covers it, whichever band or order stamps it). Each band scans the discs' row ranges.
        let mut boxes = std::mem::take(&mut self.boxes);
        boxes.resize(n, [0; 4]);
        {
            let this = &*self;
            parallel::map(ex, &mut boxes, |i| {
                let (lo_x, hi_x, lo_y, hi_y) = this.disc_box(s.x[i], s.y[i], a);
                [lo_x as u32, hi_x as u32, lo_y as u32, hi_y as u32]
            });
        }
        let rows = self.band_rows();
        let (x0, y0) = (self.x0, self.y0);
        // The centres, as the pixel test computes them.
        self.pixel_x.clear();
        self.pixel_x
            .extend((0..nx).map(|ix| x0 + (ix as f64 + 0.5) * px));
        self.pixel_y.clear();
        self.pixel_y
            .extend((0..ny).map(|iy| y0 + (iy as f64 + 0.5) * px));
        let stamp = Stamp {
            boxes: &boxes,
            x: &s.x,
            y: &s.y,
            pixel_x: &self.pixel_x,
            pixel_y: &self.pixel_y,
            a2: a * a,
            nx,
            rows,
        };
        let avx2 = ex.avx2();
        parallel::fold_bands(
            ex,
            &mut self.raster,
            rows * nx,
            n,
            (),
            |k, band| stamp.band_on(avx2, k, band),
            |_, _| (),
        );
        self.boxes = boxes;
    }

    /// The footprint's pixels nearest each of `centres` (integer sums: thread-independent),
    /// and the boundary mask with its tiles.
    fn count_footprint(&mut self, centres: &[(f64, f64)], n: usize, ex: &Execution) -> [usize; 2] {
        let (nx, ny, rows) = (self.nx, self.ny, self.band_rows());
        // Pixels of the footprint nearest each disk centre, counted in bands of rows (integer
        // sums: thread-independent), and the mask of the footprint's boundary pixels (those
        // with an outside pixel beside them), which the periphery test reads.
        // (Every pixel of the mask is written below.)
        self.boundary.resize(nx * ny, 0);
        let (raster, pixel_x, pixel_y) = (&self.raster, &self.pixel_x, &self.pixel_y);
        let pix = parallel::fold_bands(
            ex,
            &mut self.boundary,
            rows * nx,
            n,
            [0usize; 2],
            |k, band| {
                let mut pix = [0usize; 2];
                for (j, mask) in band.chunks_mut(nx).enumerate() {
                    let iy = k * rows + j;
                    let row = &raster[iy * nx..(iy + 1) * nx];
                    if centres.len() == 1 {
                        pix[0] += row.iter().filter(|&&v| v != OUTSIDE).count();
                    } else {
                        for (ix, &v) in row.iter().enumerate() {
                            if v != OUTSIDE {
                                pix[nearest(centres, pixel_x[ix], pixel_y[iy])] += 1;
                            }
                        }
                    }
                    boundary_row(raster, nx, ny, iy, mask);
                }
                pix
            },
            |p, q| [p[0] + q[0], p[1] + q[1]],
        );
        // The tiles of the boundary mask.
        self.tiles_x = nx.div_ceil(TILE);
        let (tiles_x, boundary) = (self.tiles_x, &self.boundary);
        self.tiles.resize(tiles_x * ny.div_ceil(TILE), 0);
        parallel::map(ex, &mut self.tiles, |t| {
            let (tx, ty) = (t % tiles_x * TILE, t / tiles_x * TILE);
            let (wx, wy) = (TILE.min(nx - tx), TILE.min(ny - ty));
            (ty..ty + wy).fold(0, |acc, iy| {
                let row = &boundary[iy * nx + tx..iy * nx + tx + wx];
                // A whole tile row as one word.
                let bits = match <[u8; TILE]>::try_from(row) {
                    Ok(w) => u64::from_ne_bytes(w),
                    Err(_) => row.iter().fold(0, |acc, &m| acc | m as u64),
                };
                acc | (bits != 0) as u8
            })
        });
        pix
    }

    /// Each cell's disk (by centre of mass) and periphery, and the disks with their radii.
    fn classify_cells(
        &mut self,
        s: &State,
        p: &GeometryParams,
        centres: &[(f64, f64)],
        pix: [usize; 2],
        ex: &Execution,
    ) {
        let (n, a, px) = (s.spheres(), p.sphere_radius, p.pixel);
        // Cells: disk membership (by centre of mass) and periphery.
        let cells = s.cells();
        self.cell_disk.resize(cells, 0);
        self.peripheral.resize(cells, false);
        // Per cell (in parallel: the raster is only read): its disk, whether it is peripheral,
        // and how far its spheres reach from the disk's centre.
        let mut per_cell = std::mem::take(&mut self.cell_scratch);
        per_cell.resize(cells, (0, false, 0.0));
        // The reach is read only for the extent radius.
        let extent_radius = p.radius_definition == Some(RadiusDefinition::Extent);
        {
            let this = &*self;
            parallel::map_weighted(ex, &mut per_cell, n / cells.max(1), |c| {
                let (cx, cy) = s.cell_centre(c);
                let k = nearest(centres, cx, cy);
                let mut edge = false;
                let mut reach = 0.0f64;
                for i in s.range(c) {
                    if extent_radius {
                        let (dx, dy) = (s.x[i] - centres[k].0, s.y[i] - centres[k].1);
                        reach = reach.max((dx * dx + dy * dy).sqrt() + a);
                    } else if edge {
                        break;
                    }
                    if !edge && this.covers_boundary(this.boxes[i], s.x[i], s.y[i], a) {
                        edge = true;
                    }
                }
                (k as u8, edge, reach)
            });
        }
        let mut extent = [0.0f64; 2];
        for (c, &(k, edge, reach)) in per_cell.iter().enumerate() {
            self.cell_disk[c] = k;
            self.peripheral[c] = edge;
            extent[k as usize] = extent[k as usize].max(reach);
        }
        self.cell_scratch = per_cell;
        self.disks.clear();
        for (k, &(cx, cy)) in centres.iter().enumerate() {
            let area = pix[k] as f64 * px * px;
            let r = match p.radius_definition.unwrap_or(RadiusDefinition::Area) {
                RadiusDefinition::Area => (area / std::f64::consts::PI).sqrt(),
                RadiusDefinition::Extent => extent[k],
            };
            // A disk that owns no cells yet still needs a finite radius.
            let r = r.max(a);
            self.disks.push(Disk {
                cx,
                cy,
                radius: r.max(p.min_radius),
                area,
            });
        }
    }

    /// The pixels of a disc's box, clipped to the raster: from the pixel holding its lowest x
    /// (y) to one past the pixel holding its highest. A covered pixel's centre lies within
    /// the disc, so it is inside the box with half a pixel to spare against the rounding.
    fn disc_box(&self, x: f64, y: f64, a: f64) -> (usize, usize, usize, usize) {
        let inv = 1.0 / self.pixel;
        // Truncation is floor for the non-negative values kept by `max`, and `1 +` it is past
        // the ceiling: no libm call (floor and ceil are calls on baseline x86-64).
        let lo = |v: f64| v.max(0.0) as usize;
        let hi = |v: f64| v.max(0.0) as usize + 1;
        (
            lo((x - a - self.x0) * inv),
            hi((x + a - self.x0) * inv).min(self.nx - 1),
            lo((y - a - self.y0) * inv),
            hi((y + a - self.y0) * inv).min(self.ny - 1),
        )
    }

    /// Marks OUTSIDE every EMPTY pixel joined to the raster's border through EMPTY pixels
    /// (4-neighbourhood), run by run: a popped seed is widened to its whole EMPTY run of the
    /// row, and the rows above and below get one seed per EMPTY run beside it. (Pixel by pixel,
    /// with four neighbours pushed each, it took twice as long.)
    fn flood_outside(&mut self) {
        let (nx, ny) = (self.nx, self.ny);
        let raster = &mut self.raster;
        let queue = &mut self.queue;
        queue.clear();
        for iy in 0..ny {
            queue.push((iy * nx) as u32);
            queue.push((iy * nx + nx - 1) as u32);
        }
        for ix in 0..nx {
            queue.push(ix as u32);
            queue.push(((ny - 1) * nx + ix) as u32);
        }
        while let Some(k) = queue.pop() {
            let k = k as usize;
            if raster[k] != EMPTY {
                continue;
            }
            let (row0, iy) = (k - k % nx, k / nx);
            let (mut l, mut r) = (k, k);
            while l > row0 && raster[l - 1] == EMPTY {
                l -= 1;
            }
            while r + 1 < row0 + nx && raster[r + 1] == EMPTY {
                r += 1;
            }
            raster[l..=r].fill(OUTSIDE);
            for other in [iy.checked_sub(1), (iy + 1 < ny).then_some(iy + 1)]
                .into_iter()
                .flatten()
            {
                let d = other * nx;
                let mut run = false;
                for j in l - row0..=r - row0 {
                    let empty = raster[d + j] == EMPTY;
                    if empty && !run {
                        queue.push((d + j) as u32);
                    }
                    run = empty;
                }
            }
        }
    }

    /// Whether the disc of radius `a` at (x, y), with its pixel box, covers a boundary pixel
    /// (valid after the boundary mask and its tiles of `refresh`).
    fn covers_boundary(&self, disc_box: [u32; 4], x: f64, y: f64, a: f64) -> bool {
        let [lo_x, hi_x, lo_y, hi_y] = disc_box.map(|v| v as usize);
        let tiles = |lo: usize, hi: usize| lo / TILE..=hi / TILE;
        let near = tiles(lo_y, hi_y)
            .any(|ty| tiles(lo_x, hi_x).any(|tx| self.tiles[ty * self.tiles_x + tx] != 0));
        if !near {
            return false;
        }
        for iy in lo_y..=hi_y {
            let yc = self.pixel_y[iy] - y;
            let mask = &self.boundary[iy * self.nx + lo_x..=iy * self.nx + hi_x];
            // Most rows of most discs hold no boundary pixel: one test for the row, without
            // a branch per pixel.
            if mask.iter().fold(0, |acc, &m| acc | m) == 0 {
                continue;
            }
            for (ix, &m) in (lo_x..=hi_x).zip(mask) {
                if m != 0 {
                    let xc = self.pixel_x[ix] - x;
                    if xc * xc + yc * yc <= a * a {
                        return true;
                    }
                }
            }
        }
        false
    }
}

/// The stamping of the discs into one band of raster rows ([`Geometry::refresh`]): what it
/// reads, and its body, always inlined into an entry compiled for AVX2 where the CPU has it
/// (the pixel tests of a row then run four at a time; the same IEEE operations either way).
struct Stamp<'a> {
    /// Per sphere: its pixel box (x from, x to, y from, y to; inclusive).
    boxes: &'a [[u32; 4]],
    x: &'a [f64],
    y: &'a [f64],
    pixel_x: &'a [f64],
    pixel_y: &'a [f64],
    a2: f64,
    nx: usize,
    /// Rows per band.
    rows: usize,
}

impl Stamp<'_> {
    crate::simd::avx2_entry!(band_on, band_avx2, band(k: usize, band: &mut [u8]) -> ());

    /// Band k (rows `k·rows..`, which `band` holds): every disc's pixels in it marked COVERED.
    #[inline(always)]
    fn band(&self, k: usize, band: &mut [u8]) {
        let nx = self.nx;
        let (r0, r1) = (k * self.rows, k * self.rows + band.len() / nx);
        for (i, &[lo_x, hi_x, lo_y, hi_y]) in self.boxes.iter().enumerate() {
            let (lo_y, hi_y) = ((lo_y as usize).max(r0), (hi_y as usize + 1).min(r1));
            let (lo, hi) = (lo_x as usize, hi_x as usize);
            let (xs, ys) = (self.x[i], self.y[i]);
            for iy in lo_y..hi_y {
                let yc = self.pixel_y[iy] - ys;
                let yc2 = yc * yc;
                let row = &mut band[(iy - r0) * nx + lo..=(iy - r0) * nx + hi];
                // Every pixel of the box's row tested, without a branch: where a run of
                // covered pixels starts and ends is not predictable, and finding its ends by
                // the test from both sides costs a mispredicted branch each.
                // EMPTY is 0 and COVERED 1, so a pixel ends COVERED if any disc covers it,
                // whichever band or order stamps it.
                for (p, &cx) in row.iter_mut().zip(&self.pixel_x[lo..=hi]) {
                    let xc = cx - xs;
                    *p |= (xc * xc + yc2 <= self.a2) as u8;
                }
            }
        }
    }
}

/// Row iy of the boundary mask: [`boundary_at`] for every pixel, branch-free (byte compares
/// that the compiler vectorises) in the row's interior. A missing row above or below is
/// stood in for by the row itself, whose pixels are not OUTSIDE wherever it matters.
fn boundary_row(raster: &[u8], nx: usize, ny: usize, iy: usize, mask: &mut [u8]) {
    let row = &raster[iy * nx..(iy + 1) * nx];
    let up = if iy > 0 {
        &raster[(iy - 1) * nx..iy * nx]
    } else {
        row
    };
    let down = if iy + 1 < ny {
        &raster[(iy + 1) * nx..(iy + 2) * nx]
    } else {
        row
    };
    let mask = &mut mask[..nx];
    if nx > 2 {
        for ix in 1..nx - 1 {
            let near = (row[ix - 1] == OUTSIDE)
                | (row[ix + 1] == OUTSIDE)
                | (up[ix] == OUTSIDE)
                | (down[ix] == OUTSIDE);
            mask[ix] = ((row[ix] != OUTSIDE) & near) as u8;
        }
    }
    for ix in [0, nx - 1] {
        mask[ix] = boundary_at(raster, nx, ny, ix, iy) as u8;
    }
}

/// A pixel of the footprint with an outside pixel beside it (4-neighbourhood).
#[inline]
fn boundary_at(raster: &[u8], nx: usize, ny: usize, ix: usize, iy: usize) -> bool {
    let k = ix + nx * iy;
    if raster[k] == OUTSIDE {
        return false;
    }
    (ix > 0 && raster[k - 1] == OUTSIDE)
        || (ix + 1 < nx && raster[k + 1] == OUTSIDE)
        || (iy > 0 && raster[k - nx] == OUTSIDE)
        || (iy + 1 < ny && raster[k + nx] == OUTSIDE)
}

#[inline]
fn nearest(centres: &[(f64, f64)], x: f64, y: f64) -> usize {
    // One disk: every point is its own (no distances needed).
    if centres.len() == 1 {
        return 0;
    }
    let mut best = 0;
    let mut bd = f64::MAX;
    for (k, &(cx, cy)) in centres.iter().enumerate() {
        let d = (x - cx).powi(2) + (y - cy).powi(2);
        if d < bd {
            bd = d;
            best = k;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    fn ring_state(radius: f64, count: usize) -> State {
        let mut s = State::default();
        for k in 0..count {
            let t = k as f64 / count as f64 * std::f64::consts::TAU;
            let p = [DVec3::new(radius * t.cos(), radius * t.sin(), 0.7)];
            s.push_cell(&p, &[DVec3::ZERO], 1.4, 0.0, k as u64, u64::MAX, 0, 0.0);
        }
        s
    }

    fn params() -> GeometryParams {
        GeometryParams {
            pixel: 0.05,
            sphere_radius: 0.7,
            ..Default::default()
        }
    }

    #[test]
    fn single_disc_area_and_periphery() {
        let s = ring_state(0.0, 1);
        let mut g = Geometry::default();
        g.refresh(&s, &params());
        let exact = std::f64::consts::PI * 0.49;
        assert!((g.area - exact).abs() / exact < 0.02, "{}", g.area);
        assert!(g.peripheral[0]);
        assert!((g.disks[0].radius - 0.7).abs() < 0.02);
    }

    #[test]
    fn ring_holes_are_filled_and_only_the_ring_is_peripheral() {
        // A closed ring of discs around an empty middle, plus one disc in the middle.
        let mut s = ring_state(5.0, 60);
        s.push_cell(
            &[DVec3::new(0.0, 0.0, 0.7)],
            &[DVec3::ZERO],
            1.4,
            0.0,
            99,
            u64::MAX,
            0,
            0.0,
        );
        let mut g = Geometry::default();
        g.refresh(&s, &params());
        let outer = std::f64::consts::PI * 5.7f64.powi(2);
        assert!(
            (g.area - outer).abs() / outer < 0.03,
            "{} vs {}",
            g.area,
            outer
        );
        assert!(g.peripheral[..60].iter().all(|&p| p));
        assert!(!g.peripheral[60], "the enclosed disc is interior");
        let mut p = params();
        p.radius_definition = Some(RadiusDefinition::Extent);
        p.min_radius = 10.0;
        g.refresh(&s, &p);
        assert_eq!(g.disks[0].radius, 10.0);
        p.min_radius = 0.0;
        g.refresh(&s, &p);
        assert!((g.disks[0].radius - 5.7).abs() < 1e-9);
    }

    /// Every pixel of the raster against every disc (the definition, with the pixel test's own
    /// arithmetic): the covered pixels and the peripheral cells are exactly those, for discs
    /// scattered with gaps and holes, on a coarse and a fine grid.
    #[test]
    fn raster_and_periphery_match_every_pixel_tested() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut s = State::default();
        for k in 0..160 {
            let (x, y) = (rng.gen_range(-6.0..6.0), rng.gen_range(-6.0..6.0));
            let q = [DVec3::new(x, y, 0.7), DVec3::new(x + 0.35, y + 0.1, 0.7)];
            s.push_cell(&q, &[DVec3::ZERO; 2], 2.0, 0.0, k, u64::MAX, 0, 0.0);
        }
        for pixel in [0.2, 0.05, 0.13] {
            let p = GeometryParams { pixel, ..params() };
            let mut g = Geometry::default();
            g.refresh(&s, &p);
            let (nx, ny, x0, y0, px) = g.raster_frame();
            let a2 = 0.7 * 0.7;
            let covers = |i: usize, ix: usize, iy: usize| {
                let xc = x0 + (ix as f64 + 0.5) * px - s.x[i];
                let yc = y0 + (iy as f64 + 0.5) * px - s.y[i];
                xc * xc + yc * yc <= a2
            };
            let mut covered = 0;
            for iy in 0..ny {
                for ix in 0..nx {
                    let want = (0..s.spheres()).any(|i| covers(i, ix, iy));
                    assert_eq!(
                        g.raster[ix + nx * iy] == COVERED,
                        want,
                        "pixel ({ix}, {iy})"
                    );
                    covered += want as usize;
                }
            }
            assert!(covered > 1000, "{covered} pixels covered");
            let mut edge = 0;
            for c in 0..s.cells() {
                let want = s.range(c).any(|i| {
                    (0..ny).any(|iy| {
                        (0..nx)
                            .any(|ix| covers(i, ix, iy) && boundary_at(&g.raster, nx, ny, ix, iy))
                    })
                });
                assert_eq!(g.peripheral[c], want, "cell {c}");
                edge += want as usize;
            }
            assert!(edge > 10 && edge < s.cells(), "{edge} peripheral cells");
        }
    }

    /// The flood marks OUTSIDE exactly the uncovered pixels that a breadth-first search from
    /// the border reaches, and leaves the enclosed holes EMPTY.
    #[test]
    fn flood_reaches_exactly_the_uncovered_pixels_joined_to_the_border() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(8);
        let mut holes = 0;
        for (cells, pixel) in [(300, 0.2), (200, 0.13), (500, 0.1)] {
            let mut s = State::default();
            for k in 0..cells {
                let (x, y) = (rng.gen_range(-7.0..7.0), rng.gen_range(-7.0..7.0));
                let q = [DVec3::new(x, y, 0.7), DVec3::new(x + 0.5, y - 0.2, 0.7)];
                s.push_cell(&q, &[DVec3::ZERO; 2], 2.0, 0.0, k, u64::MAX, 0, 0.0);
            }
            let mut g = Geometry::default();
            g.refresh(&s, &GeometryParams { pixel, ..params() });
            let (nx, ny, ..) = g.raster_frame();
            let mut want: Vec<u8> = g
                .raster
                .iter()
                .map(|&v| if v == COVERED { COVERED } else { EMPTY })
                .collect();
            let mut queue = std::collections::VecDeque::new();
            for iy in 0..ny {
                for ix in 0..nx {
                    if (ix == 0 || iy == 0 || ix == nx - 1 || iy == ny - 1)
                        && want[ix + nx * iy] == EMPTY
                    {
                        want[ix + nx * iy] = OUTSIDE;
                        queue.push_back((ix, iy));
                    }
                }
            }
            while let Some((ix, iy)) = queue.pop_front() {
                let next = [
                    (ix.wrapping_sub(1), iy),
                    (ix + 1, iy),
                    (ix, iy.wrapping_sub(1)),
                    (ix, iy + 1),
                ];
                for (jx, jy) in next {
                    if jx < nx && jy < ny && want[jx + nx * jy] == EMPTY {
                        want[jx + nx * jy] = OUTSIDE;
                        queue.push_back((jx, jy));
                    }
                }
            }
            assert!(g.raster == want, "pixel {pixel}");
            for iy in 0..ny {
                for ix in 0..nx {
                    let b = boundary_at(&g.raster, nx, ny, ix, iy);
                    assert_eq!(g.boundary[ix + nx * iy] == 1, b, "boundary ({ix}, {iy})");
                }
            }
            holes += want.iter().filter(|&&v| v == EMPTY).count();
        }
        assert!(holes > 20, "{holes} hole pixels");
    }

    #[test]
    fn two_disks_split_the_footprint() {
        let mut s = State::default();
        for (k, x) in [-5.0, 5.0].iter().enumerate() {
            s.push_cell(
                &[DVec3::new(*x, 0.0, 0.7)],
                &[DVec3::ZERO],
                1.4,
                0.0,
                k as u64,
                u64::MAX,
                k as u8,
                0.0,
            );
        }
        let mut p = params();
        p.founder_centres = Some([(-5.0, 0.0), (5.0, 0.0)]);
        let mut g = Geometry::default();
        g.refresh(&s, &p);
        assert_eq!(g.disks.len(), 2);
        assert_eq!(g.cell_disk, vec![0, 1]);
        assert!((g.disks[0].area - g.disks[1].area).abs() < 1e-9);
        assert!((g.disks[1].cx - 5.0).abs() < 1e-12);
    }
}
