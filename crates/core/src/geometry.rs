//! The colony as a disk (MODEL.md M8): the projected sphere discs are rasterised on a grid of
//! `pixel_size`, interior holes are filled, and the footprint gives the area A, the centre (mean
//! of the sphere centres) and the radius R. A cell is peripheral if one of its sphere discs covers
//! a boundary pixel of the filled footprint. For two colliding colonies (paper Appendix C) the
//! footprint is split between two disks centred at the founders' initial positions.

use crate::config::RadiusDefinition;
use crate::parallel;
use crate::state::State;

/// One disk of the agarose model.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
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

#[derive(Clone, Debug, Default)]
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
    boundary: Vec<u8>,
    /// Per sphere: the pixel box of its disc (x from, x to, y from, y to; inclusive).
    boxes: Vec<[u32; 4]>,
    /// Per cell: (disk, peripheral, reach from the disk centre), filled in parallel.
    cell_scratch: Vec<(u8, bool, f64)>,
    queue: Vec<u32>,
    nx: usize,
    ny: usize,
    x0: f64,
    y0: f64,
    pixel: f64,
}

const EMPTY: u8 = 0;
const COVERED: u8 = 1;
const OUTSIDE: u8 = 2;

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

    /// Recomputes everything from the sphere positions.
    pub fn refresh(&mut self, s: &State, p: &GeometryParams) {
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
        self.centre = (sx / n as f64, sy / n as f64);
        // Two empty pixels of margin so that the border is background.
        let margin = a + 2.0 * px;
        self.x0 = xmin - margin;
        self.y0 = ymin - margin;
        self.pixel = px;
        self.nx = ((xmax + margin - self.x0) / px).ceil() as usize + 1;
        self.ny = ((ymax + margin - self.y0) / px).ceil() as usize + 1;
        let (nx, ny) = (self.nx, self.ny);
        self.raster.clear();
        self.raster.resize(nx * ny, EMPTY);
        // Stamp the discs, in bands of rows (in parallel: a pixel ends COVERED if any disc
        // covers it, whichever band or order stamps it). Each band scans the discs' row ranges.
        let mut boxes = std::mem::take(&mut self.boxes);
        boxes.resize(n, [0; 4]);
        {
            let this = &*self;
            parallel::map(&mut boxes, |i| {
                let (lo_x, hi_x, lo_y, hi_y) = this.disc_box(s.x[i], s.y[i], a);
                [lo_x as u32, hi_x as u32, lo_y as u32, hi_y as u32]
            });
        }
        // Bands of rows for the parallel raster passes (a few per thread, for balance).
        let rows = ny.div_ceil(4 * rayon::current_num_threads()).max(1);
        let (x0, y0) = (self.x0, self.y0);
        let a2 = a * a;
        parallel::fold_bands(
            &mut self.raster,
            rows * nx,
            n,
            (),
            |k, band| {
                let (r0, r1) = (k * rows, k * rows + band.len() / nx);
                for (i, &[lo_x, hi_x, lo_y, hi_y]) in boxes.iter().enumerate() {
                    let (lo_y, hi_y) = ((lo_y as usize).max(r0), (hi_y as usize + 1).min(r1));
                    let (lo, hi) = (lo_x as usize, hi_x as usize);
                    for iy in lo_y..hi_y {
                        let yc = y0 + (iy as f64 + 0.5) * px - s.y[i];
                        // xc grows with ix, so the covered pixels of a row are one run: found
                        // from both ends with the pixel test itself, then filled. (Estimating
                        // the ends from √(a² − yc²) and settling them with the test was slower:
                        // geometry 4.9 → 7.1 ns per sphere-step on W2.)
                        let inside = |ix: usize| {
                            let xc = x0 + (ix as f64 + 0.5) * px - s.x[i];
                            xc * xc + yc * yc <= a2
                        };
                        let mut l = lo;
                        while l <= hi && !inside(l) {
                            l += 1;
                        }
                        let mut r = hi;
                        while r > l && !inside(r) {
                            r -= 1;
                        }
                        if l <= r {
                            band[(iy - r0) * nx + l..=(iy - r0) * nx + r].fill(COVERED);
                        }
                    }
                }
            },
            |_, _| (),
        );
        self.boxes = boxes;
        // Flood the background from the border; what stays EMPTY is an enclosed hole.
        self.queue.clear();
        for ix in 0..nx {
            for iy in [0, ny - 1] {
                self.seed_outside(ix, iy);
            }
        }
        for iy in 0..ny {
            for ix in [0, nx - 1] {
                self.seed_outside(ix, iy);
            }
        }
        while let Some(k) = self.queue.pop() {
            let k = k as usize;
            let (ix, iy) = (k % nx, k / nx);
            if ix > 0 {
                self.seed_outside(ix - 1, iy);
            }
            if ix + 1 < nx {
                self.seed_outside(ix + 1, iy);
            }
            if iy > 0 {
                self.seed_outside(ix, iy - 1);
            }
            if iy + 1 < ny {
                self.seed_outside(ix, iy + 1);
            }
        }
        // Footprint area, split between the disks.
        // One or two disks; fixed-size arrays so that a refresh allocates nothing.
        let (centre_buf, n_disks) = match p.founder_centres {
            Some(c) => (c, 2),
            None => ([self.centre, self.centre], 1),
        };
        let centres = &centre_buf[..n_disks];
        // Pixels of the footprint nearest each disk centre, counted in bands of rows (integer
        // sums: thread-independent), and the mask of the footprint's boundary pixels (those
        // with an outside pixel beside them), which the periphery test reads.
        self.boundary.clear();
        self.boundary.resize(nx * ny, 0);
        let raster = &self.raster;
        let pix = parallel::fold_bands(
            &mut self.boundary,
            rows * nx,
            n,
            [0usize; 2],
            |k, band| {
                let mut pix = [0usize; 2];
                for (j, mask) in band.chunks_mut(nx).enumerate() {
                    let iy = k * rows + j;
                    let y = y0 + (iy as f64 + 0.5) * px;
                    let row = &raster[iy * nx..(iy + 1) * nx];
                    for (ix, (&v, m)) in row.iter().zip(mask.iter_mut()).enumerate() {
                        if v != OUTSIDE {
                            pix[nearest(centres, x0 + (ix as f64 + 0.5) * px, y)] += 1;
                            *m = boundary_at(raster, nx, ny, ix, iy) as u8;
                        }
                    }
                }
                pix
            },
            |p, q| [p[0] + q[0], p[1] + q[1]],
        );
        let total: usize = pix.iter().sum();
        self.area = total as f64 * px * px;
        self.area_radius = (self.area / std::f64::consts::PI).sqrt();
        // Cells: disk membership (by centre of mass) and periphery.
        let cells = s.cells();
        self.cell_disk.resize(cells, 0);
        self.peripheral.resize(cells, false);
        // Per cell (in parallel: the raster is only read): its disk, whether it is peripheral,
        // and how far its spheres reach from the disk's centre.
        let mut per_cell = std::mem::take(&mut self.cell_scratch);
        per_cell.resize(cells, (0, false, 0.0));
        {
            let this = &*self;
            parallel::map_weighted(&mut per_cell, n / cells.max(1), |c| {
                let (cx, cy) = s.cell_centre(c);
                let k = nearest(centres, cx, cy);
                let mut edge = false;
                let mut reach = 0.0f64;
                for i in s.range(c) {
                    let (dx, dy) = (s.x[i] - centres[k].0, s.y[i] - centres[k].1);
                    reach = reach.max((dx * dx + dy * dy).sqrt() + a);
                    if !edge && this.covers_boundary(s.x[i], s.y[i], a) {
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

    fn disc_box(&self, x: f64, y: f64, a: f64) -> (usize, usize, usize, usize) {
        let px = self.pixel;
        let lo_x = ((x - a - self.x0) / px).floor().max(0.0) as usize;
        let hi_x = (((x + a - self.x0) / px).ceil() as usize).min(self.nx - 1);
        let lo_y = ((y - a - self.y0) / px).floor().max(0.0) as usize;
        let hi_y = (((y + a - self.y0) / px).ceil() as usize).min(self.ny - 1);
        (lo_x, hi_x, lo_y, hi_y)
    }

    fn seed_outside(&mut self, ix: usize, iy: usize) {
        let k = ix + self.nx * iy;
        if self.raster[k] == EMPTY {
            self.raster[k] = OUTSIDE;
            self.queue.push(k as u32);
        }
    }

    /// Whether the disc of radius `a` at (x, y) covers a boundary pixel (valid after the
    /// boundary mask of `refresh`).
    fn covers_boundary(&self, x: f64, y: f64, a: f64) -> bool {
        let px = self.pixel;
        let (lo_x, hi_x, lo_y, hi_y) = self.disc_box(x, y, a);
        for iy in lo_y..=hi_y {
            let yc = self.y0 + (iy as f64 + 0.5) * px - y;
            let mask = &self.boundary[iy * self.nx + lo_x..=iy * self.nx + hi_x];
            // Most rows of most discs hold no boundary pixel: one test for the row, without
            // a branch per pixel.
            if mask.iter().fold(0, |acc, &m| acc | m) == 0 {
                continue;
            }
            for (ix, &m) in (lo_x..=hi_x).zip(mask) {
                if m != 0 {
                    let xc = self.x0 + (ix as f64 + 0.5) * px - x;
                    if xc * xc + yc * yc <= a * a {
                        return true;
                    }
                }
            }
        }
        false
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
