//! From bright-field frames to a growth curve: read a folder of frames or a
//! multi-page TIFF, threshold and segment every frame, measure the colony in
//! µm, and write `areas.csv` (plus overlays and the fit) into an output
//! folder.
//!
//! Frames are decoded one at a time, so long series do not have to fit in
//! memory. Outputs go to a hidden staging folder inside the output folder and
//! are moved into place only once every frame has been read and measured:
//! bad input never leaves a partial `areas.csv` behind.

use std::cmp::Ordering;
use std::fs;
use std::io::BufReader;
use std::path::{Path, PathBuf};

use image::{ImageReader, Rgb, RgbImage};
use serde::{Deserialize, Serialize};

use crate::curve::{fit_curve, CurveFit, FitOptions, MIN_POINTS};
use crate::error::AnalysisError;
use crate::frame::GrayFrame;
use crate::report::write_fit_outputs;
use crate::segment::{boundary_pixels, measure, Region};
use crate::threshold::{
    binarize, otsu_with_separability, resolve_polarity, Polarity, ThresholdMethod,
};

/// File extensions read as frames (case-insensitive).
pub const FRAME_EXTENSIONS: [&str; 3] = ["png", "tif", "tiff"];

/// Compare names with runs of digits taken as numbers, so `frame2` sorts
/// before `frame10`; ties on value fall back to the plain string order.
pub fn natural_cmp(a: &str, b: &str) -> Ordering {
    fn chunks(s: &str) -> Vec<(bool, &str)> {
        let mut out = Vec::new();
        let mut start = 0;
        let bytes = s.as_bytes();
        for i in 1..=bytes.len() {
            if i == bytes.len() || bytes[i].is_ascii_digit() != bytes[start].is_ascii_digit() {
                out.push((bytes[start].is_ascii_digit(), &s[start..i]));
                start = i;
            }
        }
        out
    }
    let (ca, cb) = (chunks(a), chunks(b));
    for (x, y) in ca.iter().zip(&cb) {
        let ord = match (x, y) {
            ((true, p), (true, q)) => {
                let (p, q) = (p.trim_start_matches('0'), q.trim_start_matches('0'));
                p.len().cmp(&q.len()).then_with(|| p.cmp(q))
            }
            ((_, p), (_, q)) => p.cmp(q),
        };
        if ord != Ordering::Equal {
            return ord;
        }
    }
    ca.len().cmp(&cb.len()).then_with(|| a.cmp(b))
}

fn has_frame_ext(p: &Path) -> bool {
    p.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| FRAME_EXTENSIONS.contains(&e.to_ascii_lowercase().as_str()))
}

/// Frames of a folder in natural order, and the other files that were skipped
/// (hidden files are ignored silently, sub-folders too).
pub fn list_frames(dir: &Path) -> Result<(Vec<PathBuf>, Vec<PathBuf>), AnalysisError> {
    let mut frames = Vec::new();
    let mut skipped = Vec::new();
    for entry in fs::read_dir(dir).map_err(|e| AnalysisError::io(dir, e))? {
        let entry = entry.map_err(|e| AnalysisError::io(dir, e))?;
        let path = entry.path();
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.starts_with('.') || !path.is_file() {
            continue;
        }
        if has_frame_ext(&path) {
            frames.push(path);
        } else {
            skipped.push(path);
        }
    }
    let key = |p: &PathBuf| p.file_name().map(|n| n.to_string_lossy().into_owned());
    frames.sort_by(|a, b| natural_cmp(&key(a).unwrap_or_default(), &key(b).unwrap_or_default()));
    skipped.sort();
    if frames.is_empty() {
        return Err(AnalysisError::NoFrames { path: dir.into() });
    }
    Ok((frames, skipped))
}

/// Decode one frame file (PNG or single-page TIFF) by its content.
pub fn read_frame(path: &Path) -> Result<GrayFrame, AnalysisError> {
    let bad = |message: String| AnalysisError::BadImage {
        path: path.into(),
        message,
    };
    let img = ImageReader::open(path)
        .map_err(|e| AnalysisError::io(path, e))?
        .with_guessed_format()
        .map_err(|e| AnalysisError::io(path, e))?
        .decode()
        .map_err(|e| bad(e.to_string()))?;
    Ok(GrayFrame::from_dynamic(&img))
}

fn luma(r: u32, g: u32, b: u32) -> u32 {
    (2126 * r + 7152 * g + 722 * b + 5000) / 10000
}

/// Call `f(page, frame)` for every page of a (multi-page) TIFF, in order.
/// Grey and RGB(A) pages of 8 or 16 bits are accepted; RGB becomes luma.
pub fn for_each_tiff_page(
    path: &Path,
    mut f: impl FnMut(usize, GrayFrame) -> Result<(), AnalysisError>,
) -> Result<usize, AnalysisError> {
    use tiff::decoder::{Decoder, DecodingResult};
    use tiff::ColorType;
    let file = fs::File::open(path).map_err(|e| AnalysisError::io(path, e))?;
    let bad = |page: usize, e: String| AnalysisError::BadImage {
        path: path.into(),
        message: format!("TIFF page {}: {e}", page + 1),
    };
    let mut dec = Decoder::new(BufReader::new(file)).map_err(|e| bad(0, e.to_string()))?;
    let mut page = 0usize;
    loop {
        let (w, h) = dec.dimensions().map_err(|e| bad(page, e.to_string()))?;
        let ct = dec.colortype().map_err(|e| bad(page, e.to_string()))?;
        let img = dec.read_image().map_err(|e| bad(page, e.to_string()))?;
        let n = w as usize * h as usize;
        let to_grey = |v: Vec<u32>, ch: usize| -> Vec<u16> {
            v.chunks_exact(ch)
                .map(|p| {
                    if ch >= 3 {
                        luma(p[0], p[1], p[2]) as u16
                    } else {
                        p[0] as u16
                    }
                })
                .collect()
        };
        let (depth, data) = match (ct, img) {
            (ColorType::Gray(8), DecodingResult::U8(v)) => {
                (8, v.into_iter().map(u16::from).collect())
            }
            (ColorType::Gray(16), DecodingResult::U16(v)) => (16, v),
            (ColorType::GrayA(8), DecodingResult::U8(v)) => {
                (8, to_grey(v.into_iter().map(u32::from).collect(), 2))
            }
            (ColorType::GrayA(16), DecodingResult::U16(v)) => {
                (16, to_grey(v.into_iter().map(u32::from).collect(), 2))
            }
            (ColorType::RGB(8), DecodingResult::U8(v)) => {
                (8, to_grey(v.into_iter().map(u32::from).collect(), 3))
            }
            (ColorType::RGB(16), DecodingResult::U16(v)) => {
                (16, to_grey(v.into_iter().map(u32::from).collect(), 3))
            }
            (ColorType::RGBA(8), DecodingResult::U8(v)) => {
                (8, to_grey(v.into_iter().map(u32::from).collect(), 4))
            }
            (ColorType::RGBA(16), DecodingResult::U16(v)) => {
                (16, to_grey(v.into_iter().map(u32::from).collect(), 4))
            }
            (other, _) => {
                return Err(bad(
                    page,
                    format!(
                        "pixel format {other:?} is not supported; save as 8- or 16-bit grey or RGB"
                    ),
                ))
            }
        };
        if data.len() != n {
            return Err(bad(
                page,
                format!("expected {n} samples, got {}", data.len()),
            ));
        }
        f(page, GrayFrame::new(w, h, depth, data))?;
        if !dec.more_images() {
            break;
        }
        page += 1;
        dec.next_image().map_err(|e| bad(page, e.to_string()))?;
    }
    Ok(page + 1)
}

/// Settings of an image analysis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImageOptions {
    /// Pixel edge in µm.
    pub pixel_size_um: f64,
    /// Time between frames; frame `i` is at `i * interval`.
    pub interval: f64,
    /// Otsu per frame or a fixed level.
    pub threshold: ThresholdMethod,
    /// Which class is colony; `Auto` is resolved on the first frame and then
    /// kept for the whole series.
    pub polarity: Polarity,
}

/// One row of `areas.csv`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameMeasurement {
    /// 0-based frame index.
    pub frame: usize,
    /// `frame * interval`.
    pub time: f64,
    /// Colony area, µm².
    pub area_um2: f64,
    /// Centroid x, µm from the image's left edge.
    pub centroid_x_um: f64,
    /// Centroid y, µm from the image's top edge (y grows downward).
    pub centroid_y_um: f64,
    /// Perimeter, µm (see `segment` for the estimator).
    pub perimeter_um: f64,
    /// 4 pi A / P².
    pub circularity: f64,
    /// Threshold level used, in the frame's own sample units.
    pub threshold: u16,
    /// The file (and TIFF page) the frame came from.
    pub file: String,
}

/// Threshold, segment and measure one frame; `polarity` must be resolved.
pub fn measure_frame(
    frame: &GrayFrame,
    level: u16,
    polarity: Polarity,
    pixel_size_um: f64,
) -> Option<(Region, [f64; 5])> {
    let region = measure(&binarize(frame, level, polarity))?;
    let p = pixel_size_um;
    let nums = [
        region.area_px as f64 * p * p,
        region.centroid_px.0 * p,
        region.centroid_px.1 * p,
        region.perimeter_px * p,
        region.circularity,
    ];
    Some((region, nums))
}

/// The grey frame with the colony outline in red.
pub fn overlay(frame: &GrayFrame, region: &Region) -> RgbImage {
    let g = frame.to_gray8();
    let mut rgb = RgbImage::from_fn(frame.width, frame.height, |x, y| {
        let v = g.get_pixel(x, y)[0];
        Rgb([v, v, v])
    });
    for (x, y) in boundary_pixels(&region.mask) {
        rgb.put_pixel(x, y, Rgb([255, 0, 0]));
    }
    rgb
}

/// Everything measured on a series.
#[derive(Debug, Clone, PartialEq)]
pub struct SeriesResult {
    /// One row per frame.
    pub measurements: Vec<FrameMeasurement>,
    /// Polarity used (never `Auto`).
    pub polarity: Polarity,
    /// Frame size, px.
    pub size: (u32, u32),
    /// Files in the folder that were not frames.
    pub skipped: Vec<PathBuf>,
}

/// Measure every frame of `input` (a folder of frames, or a TIFF/PNG file),
/// calling `visit` with each frame and its region (for overlays). Stops at the
/// first bad frame with an error that names its file.
pub fn analyze_series(
    input: &Path,
    opts: &ImageOptions,
    mut visit: impl FnMut(&FrameMeasurement, &GrayFrame, &Region) -> Result<(), AnalysisError>,
) -> Result<SeriesResult, AnalysisError> {
    if !(opts.pixel_size_um > 0.0 && opts.pixel_size_um.is_finite()) {
        return Err(AnalysisError::InvalidArgument(format!(
            "pixel size {} µm: give the camera pixel size at the sample, > 0 (--pixel-size)",
            opts.pixel_size_um
        )));
    }
    if !(opts.interval > 0.0 && opts.interval.is_finite()) {
        return Err(AnalysisError::InvalidArgument(format!(
            "frame interval {}: give the time between frames, > 0 (--interval)",
            opts.interval
        )));
    }
    let meta = fs::metadata(input).map_err(|e| AnalysisError::io(input, e))?;
    // Pass 1: the clearest frame (largest Otsu separability) fixes the level (Otsu) and the
    // polarity (Auto) of the whole series: per frame, Otsu cuts the background noise of frames
    // whose colony has a few pixels, and the polarity then flips (decision 0024).
    let mut clearest: Option<(f64, u16, Polarity, String)> = None;
    if opts.threshold == ThresholdMethod::Otsu || opts.polarity == Polarity::Auto {
        for_each_input_frame(input, meta.is_dir(), |label, frame| {
            let (otsu, eta) = otsu_with_separability(&frame.data);
            let level = match opts.threshold {
                ThresholdMethod::Otsu => otsu,
                ThresholdMethod::Fixed(l) => l,
            };
            if clearest.as_ref().is_none_or(|c| eta > c.0) {
                let p = resolve_polarity(&frame, level, opts.polarity);
                clearest = Some((eta, level, p, label));
            }
            Ok(())
        })?;
    }
    let (level, polarity) = match (&clearest, opts.threshold) {
        (Some(c), ThresholdMethod::Otsu) => (c.1, c.2),
        (Some(c), ThresholdMethod::Fixed(l)) => (l, c.2),
        (None, ThresholdMethod::Fixed(l)) => (l, opts.polarity),
        (None, ThresholdMethod::Otsu) => (0, opts.polarity),
    };
    if let Some((eta, _, _, label)) = &clearest {
        if *eta < MIN_SEPARABILITY {
            return Err(AnalysisError::InvalidArgument(format!(
                "no frame separates a colony from the background: the clearest, {label}, has an Otsu separability of {eta:.2} (at least {MIN_SEPARABILITY} needed); check the frames, or give --threshold LEVEL and --polarity"
            )));
        }
    }
    let mut out = SeriesResult {
        measurements: Vec::new(),
        polarity,
        size: (0, 0),
        skipped: Vec::new(),
    };
    let mut process = |out: &mut SeriesResult,
                       label: String,
                       frame: GrayFrame|
     -> Result<(), AnalysisError> {
        let named = || PathBuf::from(&label);
        if out.measurements.is_empty() {
            out.size = (frame.width, frame.height);
        } else if (frame.width, frame.height) != out.size {
            return Err(AnalysisError::SizeMismatch {
                path: named(),
                got_w: frame.width,
                got_h: frame.height,
                want_w: out.size.0,
                want_h: out.size.1,
            });
        }
        let mask = binarize(&frame, level, out.polarity);
        // The colony must not fill the frame's border: then the level or the polarity is wrong
        // for this frame (the whole frame would be measured as the colony).
        let border = border_share(&mask);
        if border > MAX_BORDER_SHARE {
            return Err(AnalysisError::InvalidArgument(format!(
                "{label}: the threshold (level {level}, colony {}) marks {:.0} % of the frame's border as colony, so the frame's area would be measured, not the colony's; the series' level or polarity does not fit this frame: give --threshold LEVEL and --polarity dark|bright",
                match out.polarity {
                    Polarity::Bright => "bright",
                    _ => "dark",
                },
                100.0 * border
            )));
        }
        let (region, nums) = measure_frame(&frame, level, out.polarity, opts.pixel_size_um)
            .ok_or_else(|| AnalysisError::NoColony {
                path: named(),
                level,
            })?;
        let i = out.measurements.len();
        let m = FrameMeasurement {
            frame: i,
            time: i as f64 * opts.interval,
            area_um2: nums[0],
            centroid_x_um: nums[1],
            centroid_y_um: nums[2],
            perimeter_um: nums[3],
            circularity: nums[4],
            threshold: level,
            file: label.clone(),
        };
        visit(&m, &frame, &region)?;
        out.measurements.push(m);
        Ok(())
    };
    out.skipped = for_each_input_frame(input, meta.is_dir(), |label, frame| {
        process(&mut out, label, frame)
    })?;
    Ok(out)
}

/// The least Otsu separability of the clearest frame for a series to be measured.
pub const MIN_SEPARABILITY: f64 = 0.5;
/// The largest share of a frame's one-pixel border the colony mask may cover.
pub const MAX_BORDER_SHARE: f64 = 0.5;

/// Share of the mask's one-pixel border that is set.
fn border_share(mask: &crate::segment::Mask) -> f64 {
    let (w, h) = (mask.width, mask.height);
    let (mut set, mut total) = (0usize, 0usize);
    for y in 0..h {
        for x in 0..w {
            if x == 0 || y == 0 || x + 1 == w || y + 1 == h {
                total += 1;
                set += mask.data[(y as usize) * (w as usize) + x as usize] as usize;
            }
        }
    }
    set as f64 / total.max(1) as f64
}

/// Every frame of `input` (a folder of frames, a multi-page TIFF or one image), in order, with
/// its label; returns the folder's files that were not frames.
fn for_each_input_frame(
    input: &Path,
    is_dir: bool,
    mut f: impl FnMut(String, GrayFrame) -> Result<(), AnalysisError>,
) -> Result<Vec<PathBuf>, AnalysisError> {
    if is_dir {
        let (frames, skipped) = list_frames(input)?;
        for p in &frames {
            let frame = read_frame(p)?;
            f(p.display().to_string(), frame)?;
        }
        Ok(skipped)
    } else if input
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| matches!(e.to_ascii_lowercase().as_str(), "tif" | "tiff"))
    {
        for_each_tiff_page(input, |page, frame| {
            f(format!("{} (page {})", input.display(), page + 1), frame)
        })?;
        Ok(Vec::new())
    } else {
        let frame = read_frame(input)?;
        f(input.display().to_string(), frame)?;
        Ok(Vec::new())
    }
}

/// What [`analyze_to_dir`] produced.
#[derive(Debug, Clone, PartialEq)]
pub struct ImagesReport {
    /// Per-frame numbers.
    pub series: SeriesResult,
    /// The fit, if there were at least [`MIN_POINTS`] frames.
    pub fit: Option<CurveFit>,
    /// Files written, final paths.
    pub written: Vec<PathBuf>,
}

/// Removes the staging folder (and an output folder it created, if left
/// empty) unless disarmed.
struct Staging {
    dir: PathBuf,
    created_out: Option<PathBuf>,
}

impl Drop for Staging {
    fn drop(&mut self) {
        let _ = fs::remove_dir_all(&self.dir);
        if let Some(out) = &self.created_out {
            let _ = fs::remove_dir(out); // only succeeds if empty
        }
    }
}

/// Measure a series and write `areas.csv`, optionally `overlays/frame_NNNN.png`,
/// and (with at least [`MIN_POINTS`] frames) `fit.json`, `fit.png`, `fit.svg`
/// into `out_dir`. Nothing is written into `out_dir` unless every frame was
/// read and measured.
pub fn analyze_to_dir(
    input: &Path,
    opts: &ImageOptions,
    out_dir: &Path,
    overlays: bool,
    fit_opts: &FitOptions,
    time_unit: &str,
) -> Result<ImagesReport, AnalysisError> {
    let created = !out_dir.exists();
    fs::create_dir_all(out_dir).map_err(|e| AnalysisError::io(out_dir, e))?;
    let staging = Staging {
        dir: out_dir.join(format!(".staging-{}", std::process::id())),
        created_out: created.then(|| out_dir.to_path_buf()),
    };
    let stage = staging.dir.clone();
    fs::create_dir_all(stage.join("overlays")).map_err(|e| AnalysisError::io(&stage, e))?;
    let series = analyze_series(input, opts, |m, frame, region| {
        if overlays {
            let p = stage
                .join("overlays")
                .join(format!("frame_{:04}.png", m.frame));
            overlay(frame, region)
                .save(&p)
                .map_err(|e| AnalysisError::BadImage {
                    path: p.clone(),
                    message: format!("cannot write overlay: {e}"),
                })?;
        }
        Ok(())
    })?;

    let csv_path = stage.join("areas.csv");
    let mut w = csv::Writer::from_path(&csv_path).map_err(|e| AnalysisError::Csv {
        path: csv_path.clone(),
        message: e.to_string(),
    })?;
    for m in &series.measurements {
        w.serialize(m).map_err(|e| AnalysisError::Csv {
            path: csv_path.clone(),
            message: e.to_string(),
        })?;
    }
    w.flush().map_err(|e| AnalysisError::io(&csv_path, e))?;
    drop(w);

    let times: Vec<f64> = series.measurements.iter().map(|m| m.time).collect();
    let areas: Vec<f64> = series.measurements.iter().map(|m| m.area_um2).collect();
    let fit = if times.len() >= MIN_POINTS {
        let fit = fit_curve(&times, &areas, fit_opts)?;
        write_fit_outputs(
            &stage,
            &fit,
            &times,
            &areas,
            time_unit,
            "µm²",
            &input.display().to_string(),
        )?;
        Some(fit)
    } else {
        None
    };

    // Everything is ready: move it into place.
    let mut written = Vec::new();
    let mut move_file = |from: PathBuf, to: PathBuf| -> Result<(), AnalysisError> {
        fs::rename(&from, &to).map_err(|e| AnalysisError::io(&to, e))?;
        written.push(to);
        Ok(())
    };
    if overlays {
        let dst = out_dir.join("overlays");
        fs::create_dir_all(&dst).map_err(|e| AnalysisError::io(&dst, e))?;
        let mut names: Vec<PathBuf> = fs::read_dir(stage.join("overlays"))
            .map_err(|e| AnalysisError::io(&stage, e))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .collect();
        names.sort();
        for p in names {
            let to = dst.join(p.file_name().expect("file"));
            move_file(p, to)?;
        }
    }
    for name in ["fit.json", "fit.png", "fit.svg", "areas.csv"] {
        let from = stage.join(name);
        if from.exists() {
            move_file(from, out_dir.join(name))?;
        }
    }
    drop(staging);
    Ok(ImagesReport {
        series,
        fit,
        written,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn natural_order() {
        let mut v = vec!["f10.png", "f2.png", "f1.png", "f02.png", "a.png"];
        v.sort_by(|a, b| natural_cmp(a, b));
        assert_eq!(v, ["a.png", "f1.png", "f02.png", "f2.png", "f10.png"]);
    }
}
