//! Intensity threshold that separates colony from background. Otsu's method
//! picks the level that maximises the between-class variance of the
//! histogram; bright-field colonies are darker than the agarose, but
//! phase-contrast or inverted set-ups are not, hence the polarity choice.

use serde::{Deserialize, Serialize};

use crate::frame::GrayFrame;
use crate::segment::Mask;

/// Which side of the threshold is colony.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Polarity {
    /// Colony is darker than the background (bright-field default).
    Dark,
    /// Colony is brighter than the background.
    Bright,
    /// Decide per series: the background is the class that touches the
    /// image border more, so the colony is the class that touches it less.
    Auto,
}

/// How the level is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ThresholdMethod {
    /// Otsu's method on the clearest frame of the series (largest separability, see
    /// [`otsu_with_separability`]), that level used for every frame (decision 0024: Otsu on
    /// each frame fails on the first, tiny colonies and cuts their background noise instead).
    Otsu,
    /// A fixed level for every frame (samples `<= level` are the dark class).
    Fixed(u16),
}

/// Most histogram bins; 16-bit data spanning more levels than this is rebinned.
pub const MAX_BINS: usize = 4096;

/// Otsu level: samples `<= level` form the dark class, `> level` the bright one.
///
/// The histogram spans the data's own range `[min, max]` with one bin per
/// level if that range has at most [`MAX_BINS`] levels (always for 8-bit),
/// else [`MAX_BINS`] equal bins. When several cuts tie (a histogram with empty
/// bins between the classes), the middle of the tied run is taken, so a clean
/// two-level image is cut half-way between the levels.
pub fn otsu_level(samples: &[u16]) -> u16 {
    let Some(&lo) = samples.iter().min() else {
        return 0;
    };
    let hi = *samples.iter().max().unwrap_or(&lo);
    if lo == hi {
        return lo;
    }
    let range = (hi - lo) as usize + 1;
    let bins = range.min(MAX_BINS);
    let width = range.div_ceil(bins);
    let bins = range.div_ceil(width);
    let mut hist = vec![0u64; bins];
    for &v in samples {
        hist[(v - lo) as usize / width] += 1;
    }
    let total = samples.len() as f64;
    let sum_all: f64 = hist
        .iter()
        .enumerate()
        .map(|(i, &c)| i as f64 * c as f64)
        .sum();
    let (mut w0, mut sum0) = (0.0f64, 0.0f64);
    let mut between = vec![f64::NEG_INFINITY; bins];
    for k in 0..bins - 1 {
        w0 += hist[k] as f64;
        sum0 += k as f64 * hist[k] as f64;
        let w1 = total - w0;
        if w0 == 0.0 || w1 == 0.0 {
            continue;
        }
        let m0 = sum0 / w0;
        let m1 = (sum_all - sum0) / w1;
        between[k] = w0 * w1 * (m0 - m1).powi(2);
    }
    let best = between.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let tied = |k: &usize| between[*k] >= best - best.abs() * 1e-12;
    let first = (0..bins).find(tied).unwrap_or(0);
    let last = (first..bins).take_while(tied).last().unwrap_or(first);
    let k = (first + last) / 2;
    // Upper sample value of bin k.
    (lo as usize + (k + 1) * width - 1).min(hi as usize - 1) as u16
}

/// Otsu's level and its separability η = σ²_between / σ²_total in [0, 1] (Otsu 1979): near 1
/// when the histogram has two clear classes, small when the cut only splits noise (a frame with
/// a colony of a few pixels, or none). The clearest frame of a series is the one of largest η.
pub fn otsu_with_separability(samples: &[u16]) -> (u16, f64) {
    let level = otsu_level(samples);
    let n = samples.len() as f64;
    if samples.is_empty() {
        return (level, 0.0);
    }
    let (mut n0, mut s0, mut s1, mut sq) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for &v in samples {
        let x = v as f64;
        sq += x * x;
        if v <= level {
            n0 += 1.0;
            s0 += x;
        } else {
            s1 += x;
        }
    }
    let n1 = n - n0;
    let mean = (s0 + s1) / n;
    let total = sq / n - mean * mean;
    if n0 == 0.0 || n1 == 0.0 || total <= 0.0 {
        return (level, 0.0);
    }
    let between = (n0 / n) * (n1 / n) * (s0 / n0 - s1 / n1).powi(2);
    (level, (between / total).clamp(0.0, 1.0))
}

/// The level for a frame under a method.
pub fn level_for(frame: &GrayFrame, method: ThresholdMethod) -> u16 {
    match method {
        ThresholdMethod::Otsu => otsu_level(&frame.data),
        ThresholdMethod::Fixed(l) => l,
    }
}

/// Turn `Auto` into `Dark` or `Bright` for this frame and level: the colony is
/// the class that covers less of the one-pixel image border (ties: `Dark`).
pub fn resolve_polarity(frame: &GrayFrame, level: u16, polarity: Polarity) -> Polarity {
    if polarity != Polarity::Auto {
        return polarity;
    }
    let (w, h) = (frame.width, frame.height);
    let mut dark = 0usize;
    let mut total = 0usize;
    let mut visit = |x: u32, y: u32| {
        total += 1;
        if frame.get(x, y) <= level {
            dark += 1;
        }
    };
    for x in 0..w {
        visit(x, 0);
        if h > 1 {
            visit(x, h - 1);
        }
    }
    for y in 1..h.saturating_sub(1) {
        visit(0, y);
        if w > 1 {
            visit(w - 1, y);
        }
    }
    if 2 * dark <= total {
        Polarity::Dark
    } else {
        Polarity::Bright
    }
}

/// Colony mask of a frame: `Dark` keeps samples `<= level`, `Bright` keeps
/// samples `> level`; `Auto` is resolved first with [`resolve_polarity`].
pub fn binarize(frame: &GrayFrame, level: u16, polarity: Polarity) -> Mask {
    let p = resolve_polarity(frame, level, polarity);
    let data = frame
        .data
        .iter()
        .map(|&v| match p {
            Polarity::Bright => v > level,
            _ => v <= level,
        })
        .collect();
    Mask::new(frame.width, frame.height, data)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_levels_cut_in_the_middle() {
        let mut v = vec![200u16; 1000];
        v.extend(std::iter::repeat_n(100u16, 300));
        let l = otsu_level(&v);
        assert!((140..=160).contains(&l), "level {l}");
    }

    #[test]
    fn sixteen_bit_rebinned() {
        let mut v = vec![60000u16; 1000];
        v.extend(std::iter::repeat_n(1000u16, 300));
        let l = otsu_level(&v);
        assert!(l > 20000 && l < 40000, "level {l}");
    }

    #[test]
    fn constant_image() {
        assert_eq!(otsu_level(&[7, 7, 7]), 7);
        assert_eq!(otsu_level(&[]), 0);
    }

    #[test]
    fn auto_polarity_uses_border() {
        // Bright square in a dark frame: the colony is bright.
        let mut d = vec![10u16; 100];
        for y in 3..7 {
            for x in 3..7 {
                d[y * 10 + x] = 200;
            }
        }
        let f = GrayFrame::new(10, 10, 8, d);
        let l = otsu_level(&f.data);
        assert_eq!(resolve_polarity(&f, l, Polarity::Auto), Polarity::Bright);
        let m = binarize(&f, l, Polarity::Auto);
        assert_eq!(m.count(), 16);
    }
}
