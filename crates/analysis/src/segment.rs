//! From a thresholded mask to one colony and its shape numbers.
//!
//! Connectivity: the colony is the largest **8-connected** foreground
//! component (cells touching only at a corner still belong to one colony),
//! and holes are found with **4-connected** background flood fill from the
//! border; this 8/4 pair is the one for which inside and outside of a digital
//! curve are well defined. Filling holes matters because gaps between cells
//! inside a colony are colony area for the purpose of invasion.
//!
//! Perimeter: counting pixel edges overestimates the length of a smooth
//! boundary by up to 4/pi. Instead the boundary is traced by marching squares
//! between pixel centres (straight steps of 1 px, diagonal half-steps of
//! sqrt(2)/2 px) and the steps are weighted with Kulpa's (1977) unbiased
//! factors for straight and diagonal moves, 0.948 and 1.343. For a digital
//! disc this lands within about 1 % of 2 pi r.

/// Binary image, row-major, `true` = colony.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Mask {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Pixels, row-major.
    pub data: Vec<bool>,
}

impl Mask {
    /// Wrap a buffer of `width * height` pixels.
    pub fn new(width: u32, height: u32, data: Vec<bool>) -> Self {
        assert_eq!(data.len(), width as usize * height as usize, "mask size");
        Mask {
            width,
            height,
            data,
        }
    }

    /// Pixel at `(x, y)`; outside the image is background.
    pub fn at(&self, x: i64, y: i64) -> bool {
        x >= 0
            && y >= 0
            && x < self.width as i64
            && y < self.height as i64
            && self.data[y as usize * self.width as usize + x as usize]
    }

    /// Number of colony pixels.
    pub fn count(&self) -> usize {
        self.data.iter().filter(|&&b| b).count()
    }
}

/// Largest 8-connected component of `mask` (first in scan order on ties), or
/// `None` if the mask is empty.
pub fn largest_component(mask: &Mask) -> Option<Mask> {
    let (w, h) = (mask.width as usize, mask.height as usize);
    let mut label = vec![0u32; w * h];
    let mut stack = Vec::new();
    let (mut best_label, mut best_size, mut next) = (0u32, 0usize, 0u32);
    for start in 0..w * h {
        if !mask.data[start] || label[start] != 0 {
            continue;
        }
        next += 1;
        label[start] = next;
        stack.push(start);
        let mut size = 0usize;
        while let Some(p) = stack.pop() {
            size += 1;
            let (x, y) = ((p % w) as i64, (p / w) as i64);
            for dy in -1..=1i64 {
                for dx in -1..=1i64 {
                    let (nx, ny) = (x + dx, y + dy);
                    if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                        continue;
                    }
                    let q = ny as usize * w + nx as usize;
                    if mask.data[q] && label[q] == 0 {
                        label[q] = next;
                        stack.push(q);
                    }
                }
            }
        }
        if size > best_size {
            best_size = size;
            best_label = next;
        }
    }
    (best_size > 0).then(|| {
        Mask::new(
            mask.width,
            mask.height,
            label.iter().map(|&l| l == best_label).collect(),
        )
    })
}

/// Fill holes: background pixels not 4-connected to the image border become
/// foreground.
pub fn fill_holes(mask: &Mask) -> Mask {
    let (w, h) = (mask.width as usize, mask.height as usize);
    let mut outside = vec![false; w * h];
    let mut stack: Vec<usize> = Vec::new();
    let seed = |p: usize, outside: &mut Vec<bool>, stack: &mut Vec<usize>| {
        if !mask.data[p] && !outside[p] {
            outside[p] = true;
            stack.push(p);
        }
    };
    for x in 0..w {
        seed(x, &mut outside, &mut stack);
        seed((h - 1) * w + x, &mut outside, &mut stack);
    }
    for y in 0..h {
        seed(y * w, &mut outside, &mut stack);
        seed(y * w + w - 1, &mut outside, &mut stack);
    }
    while let Some(p) = stack.pop() {
        let (x, y) = (p % w, p / w);
        let mut push = |q: usize| {
            if !mask.data[q] && !outside[q] {
                outside[q] = true;
                stack.push(q);
            }
        };
        if x > 0 {
            push(p - 1);
        }
        if x + 1 < w {
            push(p + 1);
        }
        if y > 0 {
            push(p - w);
        }
        if y + 1 < h {
            push(p + w);
        }
    }
    Mask::new(
        mask.width,
        mask.height,
        outside.iter().map(|&o| !o).collect(),
    )
}

/// Kulpa's weight of a straight (axis-parallel) unit step.
pub const KULPA_EVEN: f64 = 0.948;
/// Kulpa's weight of a diagonal step (sqrt 2 long).
pub const KULPA_ODD: f64 = 1.343;

/// Boundary length in pixels (marching squares with Kulpa weights; see the
/// module doc). The image border counts as background.
pub fn perimeter(mask: &Mask) -> f64 {
    let (w, h) = (mask.width as i64, mask.height as i64);
    let (mut straight, mut half_diag) = (0u64, 0u64);
    for y in -1..h {
        for x in -1..w {
            let a = mask.at(x, y);
            let b = mask.at(x + 1, y);
            let c = mask.at(x, y + 1);
            let d = mask.at(x + 1, y + 1);
            match (a as u8) + (b as u8) + (c as u8) + (d as u8) {
                1 | 3 => half_diag += 1,
                2 if a == d => half_diag += 2, // the two diagonal corners
                2 => straight += 1,
                _ => {}
            }
        }
    }
    KULPA_EVEN * straight as f64 + KULPA_ODD * 0.5 * half_diag as f64
}

/// Colony pixels with a 4-neighbour outside the colony (for overlays).
pub fn boundary_pixels(mask: &Mask) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    for y in 0..mask.height as i64 {
        for x in 0..mask.width as i64 {
            if mask.at(x, y)
                && !(mask.at(x - 1, y)
                    && mask.at(x + 1, y)
                    && mask.at(x, y - 1)
                    && mask.at(x, y + 1))
            {
                out.push((x as u32, y as u32));
            }
        }
    }
    out
}

/// Shape of the segmented colony, in pixel units.
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    /// Filled colony mask.
    pub mask: Mask,
    /// Area in pixels.
    pub area_px: usize,
    /// Centroid `(x, y)` in pixels, origin at the top-left image corner, so
    /// the centre of pixel `(i, j)` is `(i + 0.5, j + 0.5)`; y grows downward.
    pub centroid_px: (f64, f64),
    /// Perimeter in pixels.
    pub perimeter_px: f64,
    /// `4 pi A / P^2`: 1 for a disc, smaller for ragged or elongated shapes.
    pub circularity: f64,
}

/// Largest 8-connected component, holes filled, then measured; `None` if the
/// mask has no colony pixel.
pub fn measure(mask: &Mask) -> Option<Region> {
    let filled = fill_holes(&largest_component(mask)?);
    let w = filled.width as usize;
    let (mut n, mut sx, mut sy) = (0usize, 0.0f64, 0.0f64);
    for (i, _) in filled.data.iter().enumerate().filter(|(_, &b)| b) {
        n += 1;
        sx += (i % w) as f64;
        sy += (i / w) as f64;
    }
    let perimeter_px = perimeter(&filled);
    let area = n as f64;
    Some(Region {
        area_px: n,
        centroid_px: (sx / area + 0.5, sy / area + 0.5),
        perimeter_px,
        circularity: 4.0 * std::f64::consts::PI * area / (perimeter_px * perimeter_px),
        mask: filled,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn disc(w: u32, cx: f64, cy: f64, r: f64) -> Mask {
        let data = (0..w * w)
            .map(|i| {
                let (x, y) = ((i % w) as f64 + 0.5, (i / w) as f64 + 0.5);
                (x - cx).powi(2) + (y - cy).powi(2) <= r * r
            })
            .collect();
        Mask::new(w, w, data)
    }

    #[test]
    fn disc_measures() {
        let r = 30.0;
        let reg = measure(&disc(100, 50.3, 47.8, r)).unwrap();
        let pa = std::f64::consts::PI * r * r;
        assert!((reg.area_px as f64 - pa).abs() / pa < 0.01);
        let pp = 2.0 * std::f64::consts::PI * r;
        assert!(
            (reg.perimeter_px - pp).abs() / pp < 0.02,
            "perimeter {} vs {pp}",
            reg.perimeter_px
        );
        assert!((reg.circularity - 1.0).abs() < 0.04, "{}", reg.circularity);
        assert!((reg.centroid_px.0 - 50.3).abs() < 0.05);
        assert!((reg.centroid_px.1 - 47.8).abs() < 0.05);
    }

    #[test]
    fn square_perimeter() {
        // A 10x10 axis-aligned square: 9 straight cells per side and one
        // half-diagonal at each corner, so 36 * 0.948 + 4 * 1.343 / 2.
        let mut m = Mask::new(20, 20, vec![false; 400]);
        for y in 5..15 {
            for x in 5..15 {
                m.data[y * 20 + x] = true;
            }
        }
        let p = perimeter(&m);
        let expect = 36.0 * KULPA_EVEN + 2.0 * KULPA_ODD;
        assert!((p - expect).abs() < 1e-9, "{p} vs {expect}");
    }

    #[test]
    fn largest_8_connected_and_holes() {
        // Two diagonal pixels form one 8-component; a ring gets filled.
        let mut m = Mask::new(12, 12, vec![false; 144]);
        for (x, y) in [(0, 0), (1, 1)] {
            m.data[y * 12 + x] = true;
        }
        for y in 4..9 {
            for x in 4..9 {
                m.data[y * 12 + x] = !(x == 6 && y == 6);
            }
        }
        let big = largest_component(&m).unwrap();
        assert_eq!(big.count(), 24);
        let filled = fill_holes(&big);
        assert_eq!(filled.count(), 25);
        let small = Mask::new(
            3,
            3,
            vec![true, false, false, false, true, false, false, false, false],
        );
        assert_eq!(largest_component(&small).unwrap().count(), 2);
        assert!(largest_component(&Mask::new(2, 2, vec![false; 4])).is_none());
    }
}
