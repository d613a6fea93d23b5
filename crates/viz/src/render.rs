//! Top and side views of [`Frame`]s as images.
//!
//! Cells are drawn as capsules (the union of their spheres' discs swept along the centre line),
//! shaded like tubes so that touching cells stay apart, the higher surface in front (a depth
//! buffer). Every frame of a series shares one field of view and one colour scale, so a movie
//! does not jump. The top view carries a time stamp, a scale bar in µm, the colour scale and a
//! red ring around the invading sphere; the side view (x–z, looking along +y) draws heights
//! above the glass exaggerated by a stated factor, the spheres at their true size.

use crate::frame::{Frame, NO_PARENT};
use anyhow::{anyhow, Result};
use image::{Rgb, RgbImage};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// What colours the cells.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Colour {
    /// Height of the sphere's bottom above the glass (µm).
    Height,
    /// Time since the cell's birth (min).
    Age,
    /// The clone: the cell's ancestor of generation 3 (8 per founder), one hue each.
    Lineage,
    /// Direction of the cell's axis in the plane, 0–180°, a cyclic hue.
    Orientation,
    /// The agarose's vertical load on the sphere (nN).
    Load,
}

impl Colour {
    pub const ALL: [Colour; 5] = [
        Colour::Height,
        Colour::Age,
        Colour::Lineage,
        Colour::Orientation,
        Colour::Load,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Colour::Height => "height",
            Colour::Age => "age",
            Colour::Lineage => "lineage",
            Colour::Orientation => "orientation",
            Colour::Load => "load",
        }
    }

    pub fn parse(s: &str) -> Result<Colour, String> {
        Colour::ALL
            .into_iter()
            .find(|c| c.name() == s)
            .ok_or_else(|| {
                format!("unknown colour `{s}`: use height, age, lineage, orientation or load")
            })
    }

    fn legend(self) -> &'static str {
        match self {
            Colour::Height => "height above glass (µm)",
            Colour::Age => "cell age (min)",
            Colour::Lineage => "clone (generation-3 ancestor)",
            Colour::Orientation => "cell axis (°)",
            Colour::Load => "agarose vertical load (nN)",
        }
    }
}

/// How to draw.
#[derive(Clone, Copy, Debug)]
pub struct Style {
    pub colour: Colour,
    /// Side view: heights above the glass are multiplied by this.
    pub exaggeration: f64,
    /// Width and height of the top view's field (px).
    pub field_px: u32,
}

impl Default for Style {
    fn default() -> Self {
        Self {
            colour: Colour::Height,
            exaggeration: 5.0,
            field_px: 720,
        }
    }
}

/// The field of view and colour scale shared by a series of frames.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Field {
    /// Centre of the field (µm).
    pub cx: f64,
    pub cy: f64,
    /// Side of the square field (µm).
    pub span: f64,
    /// µm per pixel.
    pub pixel: f64,
    /// Largest exaggerated height of a sphere top in the series (µm).
    pub side_top: f64,
    /// Colour scale (for the continuous colourings).
    pub lo: f64,
    pub hi: f64,
}

/// Layout of the top view around its square field (px).
pub const MARGIN_LEFT: u32 = 10;
pub const MARGIN_TOP: u32 = 44;
pub const MARGIN_RIGHT: u32 = 110;
pub const MARGIN_BOTTOM: u32 = 46;

const BACKGROUND: Rgb<u8> = Rgb([255, 255, 255]);
const INVADER: Rgb<u8> = Rgb([220, 20, 30]);

impl Field {
    /// One field for all `frames`: their extent with a margin, and the range of the colouring.
    pub fn of(frames: &[Frame], style: &Style) -> Field {
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        let mut a: f64 = 0.0;
        let mut top: f64 = 0.0;
        let (mut lo, mut hi) = (f64::MAX, f64::MIN);
        for f in frames {
            a = a.max(f.sphere_radius);
            for i in 0..f.spheres() {
                let (x, y) = (f.x[i] as f64, f.y[i] as f64);
                if x.is_finite() && y.is_finite() {
                    x0 = x0.min(x);
                    x1 = x1.max(x);
                    y0 = y0.min(y);
                    y1 = y1.max(y);
                }
                let g = f.gap[i] as f64;
                if g.is_finite() {
                    top = top.max(g.max(0.0) * style.exaggeration + 2.0 * f.sphere_radius);
                }
            }
            for v in values(f, style.colour) {
                if v.is_finite() {
                    lo = lo.min(v);
                    hi = hi.max(v);
                }
            }
        }
        if x0 > x1 {
            (x0, x1, y0, y1) = (0.0, 0.0, 0.0, 0.0);
        }
        let span = (x1 - x0).max(y1 - y0) + 2.0 * a + 2.0;
        // Heights and loads start at 0; a flat colony shows one colour, not noise stretched.
        match style.colour {
            Colour::Height => {
                lo = 0.0;
                hi = hi.max(0.1);
            }
            Colour::Age | Colour::Load => {
                lo = 0.0;
                hi = hi.max(lo + 1e-9);
            }
            Colour::Orientation => {
                lo = 0.0;
                hi = 180.0;
            }
            Colour::Lineage => {
                lo = 0.0;
                hi = 1.0;
            }
        }
        Field {
            cx: 0.5 * (x0 + x1),
            cy: 0.5 * (y0 + y1),
            span,
            pixel: span / style.field_px as f64,
            side_top: top.max(0.15 * span),
            lo,
            hi,
        }
    }
}

/// The colouring's value per sphere.
fn values(f: &Frame, colour: Colour) -> Vec<f64> {
    let owner = f.owner();
    (0..f.spheres())
        .map(|i| {
            let c = &f.cells[owner[i] as usize];
            match colour {
                Colour::Height => f.gap[i] as f64,
                Colour::Age => f.time_min - c.birth_min,
                Colour::Load => f.load[i] as f64,
                Colour::Lineage => 0.0,
                Colour::Orientation => {
                    let (a, b) = (c.first as usize, (c.first + c.count - 1) as usize);
                    let dx = (f.x[b] - f.x[a]) as f64;
                    let dy = (f.y[b] - f.y[a]) as f64;
                    dy.atan2(dx).to_degrees().rem_euclid(180.0)
                }
            }
        })
        .collect()
}

/// Viridis, sampled at 7 stops.
fn viridis(t: f64) -> [f64; 3] {
    const S: [[f64; 3]; 7] = [
        [68.0, 1.0, 84.0],
        [68.0, 57.0, 131.0],
        [49.0, 104.0, 142.0],
        [33.0, 145.0, 140.0],
        [53.0, 183.0, 121.0],
        [143.0, 215.0, 68.0],
        [253.0, 231.0, 37.0],
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * 6.0;
    let k = (x.floor() as usize).min(5);
    let u = x - k as f64;
    [0, 1, 2].map(|j| S[k][j] + u * (S[k + 1][j] - S[k][j]))
}

/// A hue of the colour wheel (t in [0, 1)), fully saturated, medium light.
fn hue(t: f64) -> [f64; 3] {
    let h = t.rem_euclid(1.0) * 6.0;
    let x = 1.0 - (h % 2.0 - 1.0).abs();
    let (r, g, b) = match h as u32 {
        0 => (1.0, x, 0.0),
        1 => (x, 1.0, 0.0),
        2 => (0.0, 1.0, x),
        3 => (0.0, x, 1.0),
        4 => (x, 0.0, 1.0),
        _ => (1.0, 0.0, x),
    };
    [r, g, b].map(|c| 40.0 + 190.0 * c)
}

/// The base colour of sphere `i`.
fn base_colour(f: &Frame, colour: Colour, field: &Field, cell: usize, value: f64) -> [f64; 3] {
    match colour {
        Colour::Lineage => {
            let clone = f.cells[cell].clone;
            if clone == NO_PARENT {
                [150.0, 150.0, 150.0]
            } else {
                // Golden-ratio steps of hue: neighbouring ids get distant colours.
                hue(clone as f64 * 0.618_033_988_75)
            }
        }
        Colour::Orientation => hue(value / 180.0),
        _ => viridis((value - field.lo) / (field.hi - field.lo)),
    }
}

/// A sphere as the rasteriser sees it: centre (px), depth (larger is nearer the eye), colour.
#[derive(Clone, Copy)]
struct Dot {
    u: f64,
    v: f64,
    depth: f64,
    rgb: [f64; 3],
}

/// Each cell's spheres as dots: `place` gives a sphere's pixel position and depth in the view.
fn dots(
    f: &Frame,
    style: &Style,
    field: &Field,
    place: impl Fn(usize) -> (f64, f64, f64),
) -> Vec<Vec<Dot>> {
    let vals = values(f, style.colour);
    f.cells
        .iter()
        .enumerate()
        .map(|(c, cell)| {
            (cell.first..cell.first + cell.count)
                .map(|k| {
                    let i = k as usize;
                    let (u, v, depth) = place(i);
                    Dot {
                        u,
                        v,
                        depth,
                        rgb: base_colour(f, style.colour, field, c, vals[i]),
                    }
                })
                .collect()
        })
        .collect()
}

/// Capsules of consecutive dots of each cell, radius `r` px, into `img` inside `clip`
/// (x0, y0, x1, y1), nearer surfaces in front.
fn rasterise(img: &mut RgbImage, clip: (u32, u32, u32, u32), cells: &[Vec<Dot>], r: f64) {
    let (w, h) = img.dimensions();
    let mut zbuf = vec![f64::NEG_INFINITY; (w * h) as usize];
    for dots in cells {
        let segs: Vec<(Dot, Dot)> = if dots.len() == 1 {
            vec![(dots[0], dots[0])]
        } else {
            dots.windows(2).map(|p| (p[0], p[1])).collect()
        };
        for (a, b) in segs {
            if ![a.u, a.v, b.u, b.v].iter().all(|c| c.is_finite()) {
                continue;
            }
            let lo_u = (a.u.min(b.u) - r).floor().max(clip.0 as f64) as u32;
            let hi_u = (a.u.max(b.u) + r).ceil().min(clip.2 as f64 - 1.0);
            let lo_v = (a.v.min(b.v) - r).floor().max(clip.1 as f64) as u32;
            let hi_v = (a.v.max(b.v) + r).ceil().min(clip.3 as f64 - 1.0);
            if hi_u < lo_u as f64 || hi_v < lo_v as f64 {
                continue;
            }
            let (du, dv) = (b.u - a.u, b.v - a.v);
            let len2 = du * du + dv * dv;
            for py in lo_v..=hi_v as u32 {
                for px in lo_u..=hi_u as u32 {
                    // Pixel centres.
                    let (qu, qv) = (px as f64 + 0.5 - a.u, py as f64 + 0.5 - a.v);
                    let t = if len2 > 0.0 {
                        ((qu * du + qv * dv) / len2).clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    let (eu, ev) = (qu - t * du, qv - t * dv);
                    let d2 = eu * eu + ev * ev;
                    if d2 > r * r {
                        continue;
                    }
                    let bulge = (1.0 - d2 / (r * r)).sqrt();
                    let depth = a.depth + t * (b.depth - a.depth) + bulge * r;
                    let k = (py * w + px) as usize;
                    if depth <= zbuf[k] {
                        continue;
                    }
                    zbuf[k] = depth;
                    let shade = 0.5 + 0.5 * bulge;
                    let c = [0, 1, 2]
                        .map(|j| ((a.rgb[j] + t * (b.rgb[j] - a.rgb[j])) * shade).round() as u8);
                    img.put_pixel(px, py, Rgb(c));
                }
            }
        }
    }
}

/// A ring around (u, v) (px).
fn ring(img: &mut RgbImage, u: f64, v: f64, radius: f64, width: f64) {
    let (w, h) = img.dimensions();
    let outer = radius + width;
    let (x0, x1) = (
        (u - outer).floor().max(0.0),
        (u + outer).ceil().min(w as f64 - 1.0),
    );
    let (y0, y1) = (
        (v - outer).floor().max(0.0),
        (v + outer).ceil().min(h as f64 - 1.0),
    );
    if !(x0 <= x1 && y0 <= y1) {
        return;
    }
    for py in y0 as u32..=y1 as u32 {
        for px in x0 as u32..=x1 as u32 {
            let d = ((px as f64 + 0.5 - u).powi(2) + (py as f64 + 0.5 - v).powi(2)).sqrt();
            if d >= radius && d <= outer {
                img.put_pixel(px, py, INVADER);
            }
        }
    }
}

/// The top view's size (px).
pub fn top_size(style: &Style) -> (u32, u32) {
    (
        MARGIN_LEFT + style.field_px + MARGIN_RIGHT,
        MARGIN_TOP + style.field_px + MARGIN_BOTTOM,
    )
}

/// The top view's field in the image: (x0, y0, x1, y1) px.
pub fn top_field_rect(style: &Style) -> (u32, u32, u32, u32) {
    (
        MARGIN_LEFT,
        MARGIN_TOP,
        MARGIN_LEFT + style.field_px,
        MARGIN_TOP + style.field_px,
    )
}

/// The top view of `f`.
pub fn top_view(f: &Frame, field: &Field, style: &Style) -> Result<RgbImage> {
    let (w, h) = top_size(style);
    let mut img = RgbImage::from_pixel(w, h, BACKGROUND);
    let half = 0.5 * style.field_px as f64;
    let to_px = |x: f64, y: f64| {
        (
            MARGIN_LEFT as f64 + half + (x - field.cx) / field.pixel,
            // y up.
            MARGIN_TOP as f64 + half - (y - field.cy) / field.pixel,
        )
    };
    let cells = dots(f, style, field, |i| {
        let (u, v) = to_px(f.x[i] as f64, f.y[i] as f64);
        (u, v, f.z[i] as f64 / field.pixel)
    });
    let r = f.sphere_radius / field.pixel;
    rasterise(&mut img, top_field_rect(style), &cells, r);
    let invader = f
        .invader_sphere()
        .map(|i| to_px(f.x[i] as f64, f.y[i] as f64));
    if let Some((u, v)) = invader {
        ring(&mut img, u, v, r + 2.0, 3.0);
    }
    let n = f.cells.len();
    let title = format!(
        "top view · t = {:.1} min · {n} {}",
        f.time_min,
        if n == 1 { "cell" } else { "cells" }
    );
    annotate(
        &mut img,
        style,
        field,
        &title,
        invader.map(|(u, v)| (u, v, r)),
    )?;
    Ok(img)
}

/// The side view (x–z) of `f`: heights above the glass × `style.exaggeration`.
pub fn side_view(f: &Frame, field: &Field, style: &Style) -> Result<RgbImage> {
    let field_h = (field.side_top / field.pixel).ceil() as u32 + 4;
    let glass_px = 12;
    let (w, h) = (
        MARGIN_LEFT + style.field_px + MARGIN_RIGHT,
        MARGIN_TOP + field_h + glass_px + MARGIN_BOTTOM,
    );
    let mut img = RgbImage::from_pixel(w, h, BACKGROUND);
    let glass_top = (MARGIN_TOP + field_h) as f64;
    for py in glass_top as u32..glass_top as u32 + glass_px {
        for px in MARGIN_LEFT..MARGIN_LEFT + style.field_px {
            img.put_pixel(px, py, Rgb([200, 210, 220]));
        }
    }
    let half = 0.5 * style.field_px as f64;
    let a = f.sphere_radius;
    let e = style.exaggeration;
    let to_px = |x: f64, gap: f64| {
        // The sphere's bottom at gap·e above the glass, its centre a higher.
        (
            MARGIN_LEFT as f64 + half + (x - field.cx) / field.pixel,
            glass_top - (gap.max(0.0) * e + a) / field.pixel,
        )
    };
    let cells = dots(f, style, field, |i| {
        let (u, v) = to_px(f.x[i] as f64, f.gap[i] as f64);
        // Looking along +y: smaller y is nearer.
        (u, v, -(f.y[i] as f64) / field.pixel)
    });
    let r = a / field.pixel;
    let clip = (
        MARGIN_LEFT,
        MARGIN_TOP,
        MARGIN_LEFT + style.field_px,
        glass_top as u32,
    );
    rasterise(&mut img, clip, &cells, r);
    let invader = f
        .invader_sphere()
        .map(|i| to_px(f.x[i] as f64, f.gap[i] as f64));
    if let Some((u, v)) = invader {
        ring(&mut img, u, v, r + 2.0, 3.0);
    }
    let title = format!(
        "side view (x–z) · heights above the glass × {e} · t = {:.1} min",
        f.time_min
    );
    annotate(
        &mut img,
        style,
        field,
        &title,
        invader.map(|(u, v)| (u, v, r)),
    )?;
    Ok(img)
}

/// A length for the scale bar near a fifth of the field: 1, 2 or 5 × 10ⁿ µm.
pub fn scale_bar_um(span: f64) -> f64 {
    let target = span / 5.0;
    let p = 10f64.powf(target.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * p)
        .rfind(|&l| l <= target)
        .unwrap_or(p)
}

/// Title, scale bar, colour scale and the invader's label, drawn over `img`.
fn annotate(
    img: &mut RgbImage,
    style: &Style,
    field: &Field,
    title: &str,
    invader: Option<(f64, f64, f64)>,
) -> Result<()> {
    let (w, h) = img.dimensions();
    let e = |e: DrawingAreaErrorKind<_>| anyhow!("drawing the labels failed: {e}");
    let root = BitMapBackend::with_buffer(img.as_mut(), (w, h)).into_drawing_area();
    let font = ("sans-serif", 16).into_font().color(&BLACK);
    let small = ("sans-serif", 14).into_font().color(&BLACK);
    let title = format!("{title} · colour: {}", style.colour.legend());
    root.draw(&Text::new(title, (MARGIN_LEFT as i32, 12), font.clone()))
        .map_err(e)?;
    // Scale bar, bottom left.
    let len = scale_bar_um(field.span);
    let len_px = (len / field.pixel).round() as i32;
    let y = h as i32 - 30;
    let x = MARGIN_LEFT as i32 + 10;
    root.draw(&Rectangle::new(
        [(x, y), (x + len_px, y + 6)],
        BLACK.filled(),
    ))
    .map_err(e)?;
    root.draw(&Text::new(
        format!("{len} µm"),
        (x + len_px + 8, y - 5),
        small.clone(),
    ))
    .map_err(e)?;
    // Colour scale, right.
    let bx = (MARGIN_LEFT + style.field_px + 14) as i32;
    let by0 = MARGIN_TOP as i32 + 4;
    let by1 = (by0 + 200).min(h as i32 - MARGIN_BOTTOM as i32);
    if style.colour != Colour::Lineage && by1 > by0 + 30 {
        for yy in by0..by1 {
            let t = (by1 - yy) as f64 / (by1 - by0) as f64;
            let c = match style.colour {
                Colour::Orientation => hue(t),
                _ => viridis(t),
            };
            let c = RGBColor(c[0] as u8, c[1] as u8, c[2] as u8);
            root.draw(&Rectangle::new([(bx, yy), (bx + 16, yy + 1)], c.filled()))
                .map_err(e)?;
        }
        let label = |v: f64| {
            if v.abs() >= 100.0 || v == 0.0 {
                format!("{v:.0}")
            } else {
                format!("{v:.2}")
            }
        };
        root.draw(&Text::new(label(field.hi), (bx + 22, by0), small.clone()))
            .map_err(e)?;
        root.draw(&Text::new(
            label(field.lo),
            (bx + 22, by1 - 14),
            small.clone(),
        ))
        .map_err(e)?;
    }
    if let Some((u, v, r)) = invader {
        let style = ("sans-serif", 16)
            .into_font()
            .color(&RGBColor(220, 20, 30))
            .pos(Pos::new(HPos::Left, VPos::Center));
        root.draw(&Text::new(
            "invader",
            ((u + r + 8.0) as i32, v as i32),
            style,
        ))
        .map_err(e)?;
    }
    root.present().map_err(e)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scale_bars_are_round_numbers_near_a_fifth_of_the_field() {
        assert_eq!(scale_bar_um(100.0), 20.0);
        assert_eq!(scale_bar_um(30.0), 5.0);
        assert_eq!(scale_bar_um(8.0), 1.0);
        assert_eq!(scale_bar_um(600.0), 100.0);
    }

    #[test]
    fn colours_parse_by_name() {
        for c in Colour::ALL {
            assert_eq!(Colour::parse(c.name()), Ok(c));
        }
        assert!(Colour::parse("blue").unwrap_err().contains("lineage"));
    }
}
