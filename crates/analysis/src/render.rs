//! Synthetic bright-field frames of a simulated colony, so the image pipeline
//! can be tested (and the simulator's output compared with experiments) on
//! images whose true colony area is known exactly.
//!
//! Cells are chains of overlapping spheres; seen from above between glass and
//! agarose each sphere projects to a disc of the same radius (z is ignored),
//! and the union of a cell's discs is a capsule-like outline. Pixel coverage
//! of the union is computed by supersampling, mixed between the background
//! and cell levels, then blurred (the microscope's point-spread function),
//! noised and quantised.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::frame::GrayFrame;

/// One cell: sphere centres in µm (x, y, z) and the common sphere radius in µm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellShape<'a> {
    /// Sphere centres, µm.
    pub centres: &'a [[f64; 3]],
    /// Sphere radius, µm.
    pub radius: f64,
}

/// Image size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ImageSize {
    /// Exactly this many pixels.
    Fixed {
        /// Width, px.
        width: u32,
        /// Height, px.
        height: u32,
    },
    /// The colony's bounding box plus this margin (µm) on every side.
    Auto {
        /// Margin, µm.
        margin_um: f64,
    },
}

/// How to draw the frame. Levels and noise are fractions of full scale, so
/// 8- and 16-bit renders of one colony look alike.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderOptions {
    /// Pixel edge, µm.
    pub pixel_size_um: f64,
    /// Image size.
    pub size: ImageSize,
    /// World point (µm) at the image centre; `None`: centre of the bounding box.
    pub centre_um: Option<[f64; 2]>,
    /// Background level, 0..1 of full scale.
    pub background: f64,
    /// Cell level, 0..1 of full scale.
    pub cell: f64,
    /// Swap the two levels (light cells on a dark background).
    pub invert: bool,
    /// Gaussian blur sigma, px (0: none).
    pub blur_sigma_px: f64,
    /// Additive Gaussian noise sigma, fraction of full scale (0: none).
    pub noise_sigma: f64,
    /// 8 or 16.
    pub bit_depth: u8,
    /// Noise seed.
    pub seed: u64,
    /// Sub-samples per pixel edge for the coverage (4 gives 16 per pixel).
    pub supersample: u32,
}

impl Default for RenderOptions {
    /// Dark cells (0.3) on a lighter background (0.7), 0.1 µm pixels, 5 µm
    /// margin, blur 1 px, 1 % noise, 8-bit, seed 1.
    fn default() -> Self {
        RenderOptions {
            pixel_size_um: 0.1,
            size: ImageSize::Auto { margin_um: 5.0 },
            centre_um: None,
            background: 0.7,
            cell: 0.3,
            invert: false,
            blur_sigma_px: 1.0,
            noise_sigma: 0.01,
            bit_depth: 8,
            seed: 1,
            supersample: 4,
        }
    }
}

/// A rendered frame and where it sits in the world.
#[derive(Debug, Clone, PartialEq)]
pub struct Rendered {
    /// The image.
    pub frame: GrayFrame,
    /// World coordinates (µm) of the image's top-left corner; pixel `(i, j)`
    /// covers `[x0 + i p, x0 + (i+1) p] x [y0 + j p, y0 + (j+1) p]` (no flip).
    pub origin_um: [f64; 2],
}

fn discs<'a>(cells: &'a [CellShape<'a>]) -> impl Iterator<Item = (f64, f64, f64)> + 'a {
    cells
        .iter()
        .flat_map(|c| c.centres.iter().map(move |p| (p[0], p[1], c.radius)))
}

/// Bounding box `(xmin, ymin, xmax, ymax)` of all discs, µm.
pub fn bounding_box(cells: &[CellShape]) -> Option<[f64; 4]> {
    discs(cells).fold(None, |acc, (x, y, r)| {
        let b = [x - r, y - r, x + r, y + r];
        Some(match acc {
            None => b,
            Some(a) => [
                a[0].min(b[0]),
                a[1].min(b[1]),
                a[2].max(b[2]),
                a[3].max(b[3]),
            ],
        })
    })
}

/// Separable Gaussian blur with clamped edges.
fn blur(img: &mut [f32], w: usize, h: usize, sigma: f64) {
    if sigma <= 0.0 {
        return;
    }
    let rad = (3.0 * sigma).ceil() as isize;
    let mut k: Vec<f32> = (-rad..=rad)
        .map(|i| (-(i * i) as f64 / (2.0 * sigma * sigma)).exp() as f32)
        .collect();
    let s: f32 = k.iter().sum();
    k.iter_mut().for_each(|v| *v /= s);
    let mut tmp = vec![0f32; w * h];
    for y in 0..h {
        let row = &img[y * w..(y + 1) * w];
        for x in 0..w {
            let mut acc = 0f32;
            for (j, kv) in k.iter().enumerate() {
                let xx = (x as isize + j as isize - rad).clamp(0, w as isize - 1) as usize;
                acc += kv * row[xx];
            }
            tmp[y * w + x] = acc;
        }
    }
    for y in 0..h {
        for x in 0..w {
            let mut acc = 0f32;
            for (j, kv) in k.iter().enumerate() {
                let yy = (y as isize + j as isize - rad).clamp(0, h as isize - 1) as usize;
                acc += kv * tmp[yy * w + x];
            }
            img[y * w + x] = acc;
        }
    }
}

/// Draw the colony. See [`RenderOptions`] for the look.
pub fn render_colony(cells: &[CellShape], opts: &RenderOptions) -> Rendered {
    let px = opts.pixel_size_um;
    assert!(px > 0.0, "pixel size must be positive");
    let bbox = bounding_box(cells).unwrap_or([0.0, 0.0, 0.0, 0.0]);
    let (width, height) = match opts.size {
        ImageSize::Fixed { width, height } => (width.max(1), height.max(1)),
        ImageSize::Auto { margin_um } => (
            (((bbox[2] - bbox[0]) + 2.0 * margin_um) / px)
                .ceil()
                .max(1.0) as u32,
            (((bbox[3] - bbox[1]) + 2.0 * margin_um) / px)
                .ceil()
                .max(1.0) as u32,
        ),
    };
    let centre = opts
        .centre_um
        .unwrap_or([(bbox[0] + bbox[2]) / 2.0, (bbox[1] + bbox[3]) / 2.0]);
    let origin = [
        centre[0] - width as f64 * px / 2.0,
        centre[1] - height as f64 * px / 2.0,
    ];
    let (w, h) = (width as usize, height as usize);
    let s = opts.supersample.max(1) as usize;
    let (sw, sh) = (w * s, h * s);
    let sub = px / s as f64;
    // Supersampled union of discs: sample (a, b) sits at the centre of its sub-cell.
    let mut hit = vec![false; sw * sh];
    for (cx, cy, r) in discs(cells) {
        let gx = (cx - origin[0]) / sub - 0.5;
        let gy = (cy - origin[1]) / sub - 0.5;
        let gr = r / sub;
        let y0 = (gy - gr).ceil().max(0.0) as usize;
        let y1 = (gy + gr).floor().min(sh as f64 - 1.0);
        if y1 < 0.0 {
            continue;
        }
        for b in y0..=y1 as usize {
            let dy = b as f64 - gy;
            let half = (gr * gr - dy * dy).max(0.0).sqrt();
            let x0 = (gx - half).ceil().max(0.0) as usize;
            let x1 = (gx + half).floor().min(sw as f64 - 1.0);
            if x1 < 0.0 {
                continue;
            }
            for a in x0..=x1 as usize {
                hit[b * sw + a] = true;
            }
        }
    }
    let (bg, fg) = if opts.invert {
        (opts.cell, opts.background)
    } else {
        (opts.background, opts.cell)
    };
    let inv = 1.0 / (s * s) as f32;
    let mut img = vec![0f32; w * h];
    for y in 0..h {
        for x in 0..w {
            let mut n = 0u32;
            for b in 0..s {
                let row = (y * s + b) * sw + x * s;
                n += hit[row..row + s].iter().filter(|&&v| v).count() as u32;
            }
            let c = n as f32 * inv;
            img[y * w + x] = bg as f32 + (fg - bg) as f32 * c;
        }
    }
    blur(&mut img, w, h, opts.blur_sigma_px);
    let maxv = if opts.bit_depth == 8 { 255.0 } else { 65535.0 };
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let normal = Normal::new(0.0, opts.noise_sigma.max(0.0)).expect("finite sigma");
    let data = img
        .iter()
        .map(|&v| {
            let n = if opts.noise_sigma > 0.0 {
                normal.sample(&mut rng)
            } else {
                0.0
            };
            ((v as f64 + n).clamp(0.0, 1.0) * maxv).round() as u16
        })
        .collect();
    Rendered {
        frame: GrayFrame::new(width, height, opts.bit_depth, data),
        origin_um: origin,
    }
}

/// Exact-in-x, rastered-in-y area (µm²) of the union of all discs: the truth
/// for the segmentation. Each horizontal line at spacing `step_um` (midpoint
/// rule) intersects every disc in an exact interval; the union of the
/// intervals is measured exactly. The error falls like `step^1.5`; `step_um`
/// of 1/200 of the sphere radius gives better than 1e-4 relative.
pub fn footprint_area(cells: &[CellShape], step_um: f64) -> f64 {
    assert!(step_um > 0.0, "step must be positive");
    let mut d: Vec<(f64, f64, f64)> = discs(cells).collect();
    if d.is_empty() {
        return 0.0;
    }
    d.sort_by(|p, q| (p.1 - p.2).total_cmp(&(q.1 - q.2)));
    let ymin = d[0].1 - d[0].2;
    let ymax = d.iter().map(|p| p.1 + p.2).fold(f64::MIN, f64::max);
    let mut active: Vec<(f64, f64, f64)> = Vec::new();
    let mut next = 0usize;
    let mut spans: Vec<(f64, f64)> = Vec::new();
    let mut total = 0.0;
    let lines = ((ymax - ymin) / step_um).ceil() as usize;
    for i in 0..lines {
        let y = ymin + (i as f64 + 0.5) * step_um;
        while next < d.len() && d[next].1 - d[next].2 <= y {
            active.push(d[next]);
            next += 1;
        }
        active.retain(|p| p.1 + p.2 >= y);
        spans.clear();
        for &(cx, cy, r) in &active {
            let dy = y - cy;
            if dy.abs() < r {
                let half = (r * r - dy * dy).sqrt();
                spans.push((cx - half, cx + half));
            }
        }
        spans.sort_by(|p, q| p.0.total_cmp(&q.0));
        let mut cur: Option<(f64, f64)> = None;
        for &(a, b) in &spans {
            cur = match cur {
                Some((ca, cb)) if a <= cb => Some((ca, cb.max(b))),
                Some((ca, cb)) => {
                    total += cb - ca;
                    Some((a, b))
                }
                None => Some((a, b)),
            };
        }
        if let Some((ca, cb)) = cur {
            total += cb - ca;
        }
    }
    total * step_um
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn single_disc_area() {
        let c = [[0.0, 0.0, 0.0]];
        let cells = [CellShape {
            centres: &c,
            radius: 2.0,
        }];
        let a = footprint_area(&cells, 0.002);
        let pa = std::f64::consts::PI * 4.0;
        assert!((a - pa).abs() / pa < 1e-4, "{a} vs {pa}");
    }

    #[test]
    fn overlapping_discs_counted_once() {
        let c = [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [10.0, 0.0, 0.0]];
        let cells = [CellShape {
            centres: &c,
            radius: 1.0,
        }];
        let a = footprint_area(&cells, 0.001);
        assert!((a - 2.0 * std::f64::consts::PI).abs() < 1e-3, "{a}");
    }

    #[test]
    fn render_levels_and_size() {
        let c = [[0.0, 0.0, 0.0]];
        let cells = [CellShape {
            centres: &c,
            radius: 1.0,
        }];
        let opts = RenderOptions {
            blur_sigma_px: 0.0,
            noise_sigma: 0.0,
            ..Default::default()
        };
        let r = render_colony(&cells, &opts);
        assert_eq!(r.frame.width, 120); // (2 + 10) / 0.1
                                        // 0.7 and 0.3 of 255, give or take the rounding of f32 levels.
        assert!(r.frame.get(0, 0).abs_diff(178) <= 1);
        assert!(r.frame.get(60, 60).abs_diff(77) <= 1);
        let dark = r.frame.data.iter().filter(|&&v| v < 128).count() as f64;
        let pa = std::f64::consts::PI / 0.01;
        assert!((dark - pa).abs() / pa < 0.02);
    }
}
