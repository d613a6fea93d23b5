//! Test fixtures: a deterministic "colony" whose footprint grows exponentially
//! with a rate change at a known time, laid out as rows of sphere chains.
#![allow(dead_code)]

use microcolony_analysis::{footprint_area, render_colony, CellShape, ImageSize, RenderOptions};

/// Sphere radius of the fixture's cells, µm (cells 1 µm wide).
pub const SPHERE_R: f64 = 0.5;
/// Area at t = 0, µm².
pub const A0: f64 = 150.0;
/// Growth rate of the area before invasion, 1/min (doubling 19.8 min).
pub const PRE: f64 = 0.035;
/// Growth rate after invasion, 1/min.
pub const POST: f64 = 0.012;
/// True invasion time, min (between two frames on purpose).
pub const TC: f64 = 20.5;
/// Frames in the series, one a minute.
pub const FRAMES: usize = 40;
/// Pixel edge, µm.
pub const PIXEL: f64 = 0.2;
/// Frame size, px.
pub const SIZE: u32 = 160;

/// Target area of the layout at time `t`.
pub fn target_area(t: f64) -> f64 {
    if t <= TC {
        A0 * (PRE * t).exp()
    } else {
        A0 * (PRE * TC + POST * (t - TC)).exp()
    }
}

/// Cells filling a disc of area about `area` (µm²): concentric rings of
/// spheres 0.9 µm apart (the outer ring's discs reach the target radius),
/// spheres at most 0.4 µm apart along a ring, each ring cut into curved cells
/// of 8 spheres (about 3 µm long), one sphere at the centre. Neighbouring
/// rings overlap, so the footprint has no holes. Centred on the origin, z = 0.5.
pub fn colony(area: f64) -> Vec<Vec<[f64; 3]>> {
    let outer = (area / std::f64::consts::PI).sqrt() - SPHERE_R;
    let mut cells = vec![vec![[0.0, 0.0, 0.5]]];
    let mut rho = outer;
    while rho > 0.05 {
        let n = ((2.0 * std::f64::consts::PI * rho / 0.4).ceil() as usize).max(3);
        let ring: Vec<[f64; 3]> = (0..n)
            .map(|i| {
                let phi = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
                [rho * phi.cos(), rho * phi.sin(), 0.5]
            })
            .collect();
        for c in ring.chunks(8) {
            cells.push(c.to_vec());
        }
        rho -= 0.9;
    }
    cells
}

pub fn shapes(cells: &[Vec<[f64; 3]>]) -> Vec<CellShape<'_>> {
    cells
        .iter()
        .map(|c| CellShape {
            centres: c,
            radius: SPHERE_R,
        })
        .collect()
}

/// Exact footprint of the fixture at time `t`.
pub fn true_area(t: f64) -> f64 {
    let cells = colony(target_area(t));
    footprint_area(&shapes(&cells), SPHERE_R / 200.0)
}

/// Render options of the fixture's frames.
pub fn options(invert: bool, bit_depth: u8, frame: usize) -> RenderOptions {
    RenderOptions {
        pixel_size_um: PIXEL,
        size: ImageSize::Fixed {
            width: SIZE,
            height: SIZE,
        },
        centre_um: Some([0.0, 0.0]),
        background: 0.7,
        cell: 0.3,
        invert,
        blur_sigma_px: 1.0,
        noise_sigma: 0.02,
        bit_depth,
        seed: 1000 + frame as u64,
        supersample: 4,
    }
}

/// Frame `i` (at `t = i` min).
pub fn frame(i: usize, invert: bool, bit_depth: u8) -> microcolony_analysis::GrayFrame {
    let cells = colony(target_area(i as f64));
    render_colony(&shapes(&cells), &options(invert, bit_depth, i)).frame
}
