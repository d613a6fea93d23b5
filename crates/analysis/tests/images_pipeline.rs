//! The image pipeline on rendered colonies with known footprint and known
//! invasion time, and on bad input.

mod common;

use std::fs;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use common::*;
use microcolony_analysis::curve::FitOptions;
use microcolony_analysis::images::{analyze_to_dir, ImageOptions, ImagesReport};
use microcolony_analysis::{GrayFrame, Polarity, ThresholdMethod};

fn opts(polarity: Polarity) -> ImageOptions {
    ImageOptions {
        pixel_size_um: PIXEL,
        interval: 1.0,
        threshold: ThresholdMethod::Otsu,
        polarity,
    }
}

const FIT: FitOptions = FitOptions {
    bootstrap: 100,
    seed: 1,
};

fn write_folder(dir: &Path, invert: bool, depth: u8) {
    fs::create_dir_all(dir).unwrap();
    for i in 0..FRAMES {
        // Unpadded numbers: natural ordering must put frame 9 before frame 10.
        frame(i, invert, depth)
            .save_png(&dir.join(format!("frame{i}.png")))
            .unwrap();
    }
}

fn write_stack(path: &Path, frames: &[GrayFrame]) {
    let f = BufWriter::new(fs::File::create(path).unwrap());
    let mut enc = tiff::encoder::TiffEncoder::new(f).unwrap();
    for fr in frames {
        match fr.bit_depth {
            8 => {
                let v: Vec<u8> = fr.data.iter().map(|&x| x as u8).collect();
                enc.write_image::<tiff::encoder::colortype::Gray8>(fr.width, fr.height, &v)
                    .unwrap();
            }
            _ => enc
                .write_image::<tiff::encoder::colortype::Gray16>(fr.width, fr.height, &fr.data)
                .unwrap(),
        }
    }
}

/// Areas within 3 % of the true footprint, invasion within 2 frames.
fn check(report: &ImagesReport, label: &str, want: Polarity) {
    let s = &report.series;
    assert_eq!(s.measurements.len(), FRAMES, "{label}");
    assert_eq!(s.polarity, want, "{label}");
    let mut worst = 0.0f64;
    for m in &s.measurements {
        let truth = true_area(m.time);
        let rel = (m.area_um2 - truth) / truth;
        worst = worst.max(rel.abs());
        assert!(
            rel.abs() < 0.03,
            "{label} frame {}: {} vs {truth} µm²",
            m.frame,
            m.area_um2
        );
        assert!(m.centroid_x_um > 0.0 && (m.centroid_x_um - SIZE as f64 * PIXEL / 2.0).abs() < 0.2);
        // Pixel noise roughens the traced outline, so the perimeter runs long.
        assert!(
            (0.7..1.05).contains(&m.circularity),
            "{label}: circularity {}",
            m.circularity
        );
    }
    let fit = report.fit.as_ref().expect("40 frames are fitted");
    println!(
        "| {label} | {TC} | {:.2} | {:.2}-{:.2} | {PRE} | {:.4} | {POST} | {:.4} | {:.2} % |",
        fit.invasion_time,
        fit.ci_low.unwrap(),
        fit.ci_high.unwrap(),
        fit.pre_rate,
        fit.post_rate,
        worst * 100.0
    );
    assert!(
        (fit.invasion_time - TC).abs() <= 2.0,
        "{label}: t_c {}",
        fit.invasion_time
    );
    assert!(
        (fit.pre_rate - PRE).abs() < 0.1 * PRE,
        "{label}: pre {}",
        fit.pre_rate
    );
    assert!(
        (fit.post_rate - POST).abs() < 0.2 * POST,
        "{label}: post {}",
        fit.post_rate
    );
}

#[test]
fn fixture_truth_is_exponential() {
    // The layout quantises rows, so the footprint is the truth, but it must
    // follow the target curve closely or the invasion test means little.
    for i in 0..FRAMES {
        let t = i as f64;
        let rel = (true_area(t) - target_area(t)) / target_area(t);
        assert!(rel.abs() < 0.02, "frame {i}: {rel}");
    }
}

#[test]
fn dark_on_light_8bit_folder() {
    let d = tempfile::tempdir().unwrap();
    let frames = d.path().join("frames");
    write_folder(&frames, false, 8);
    fs::write(frames.join("notes.txt"), "metadata").unwrap();
    let out = d.path().join("out");
    let r = analyze_to_dir(&frames, &opts(Polarity::Auto), &out, true, &FIT, "min").unwrap();
    check(&r, "dark 8-bit PNG folder, auto", Polarity::Dark);
    assert_eq!(r.series.skipped, vec![frames.join("notes.txt")]);
    assert!(r.series.measurements[10].file.ends_with("frame10.png"));
    // Outputs: areas.csv with the documented columns, fit files, overlays.
    let csv = fs::read_to_string(out.join("areas.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert_eq!(
        header,
        "frame,time,area_um2,centroid_x_um,centroid_y_um,perimeter_um,circularity,threshold,file"
    );
    assert_eq!(csv.lines().count(), FRAMES + 1);
    let json: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("fit.json")).unwrap()).unwrap();
    for k in [
        "invasion_time",
        "doubling_time",
        "ci_low",
        "ci_high",
        "pre_rate",
        "post_rate",
        "residual_rms",
        "n_points",
        "time_unit",
    ] {
        assert!(json.get(k).is_some(), "fit.json lacks {k}");
    }
    assert_eq!(json["time_unit"], "min");
    assert!(fs::metadata(out.join("fit.png")).unwrap().len() > 1000);
    let svg = fs::read_to_string(out.join("fit.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("invasion"));
    let ov = image::open(out.join("overlays").join("frame_0039.png"))
        .unwrap()
        .to_rgb8();
    assert_eq!(ov.dimensions(), (SIZE, SIZE));
    let red = ov.pixels().filter(|p| p.0 == [255, 0, 0]).count();
    assert!(red > 100, "outline has {red} red pixels");
    assert_eq!(fs::read_dir(out.join("overlays")).unwrap().count(), FRAMES);
    // No staging leftovers.
    let names: Vec<String> = fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.starts_with('.')), "{names:?}");
}

#[test]
fn light_on_dark_16bit_folder() {
    let d = tempfile::tempdir().unwrap();
    let frames = d.path().join("frames");
    write_folder(&frames, true, 16);
    let out = d.path().join("out");
    let r = analyze_to_dir(&frames, &opts(Polarity::Auto), &out, false, &FIT, "min").unwrap();
    check(&r, "light 16-bit PNG folder, auto", Polarity::Bright);
    assert!(r.series.measurements[0].threshold > 255, "16-bit levels");
    assert!(!out.join("overlays").exists());
    // Explicit polarity gives the same answer.
    let r2 = analyze_to_dir(&frames, &opts(Polarity::Bright), &out, false, &FIT, "min").unwrap();
    assert_eq!(r.series.measurements, r2.series.measurements);
}

#[test]
fn multipage_tiff_16bit_and_8bit() {
    let d = tempfile::tempdir().unwrap();
    for (depth, invert, want) in [(16u8, false, Polarity::Dark), (8, true, Polarity::Bright)] {
        let frames: Vec<GrayFrame> = (0..FRAMES).map(|i| frame(i, invert, depth)).collect();
        let stack = d.path().join(format!("stack{depth}.tif"));
        write_stack(&stack, &frames);
        let out = d.path().join(format!("out{depth}"));
        let r = analyze_to_dir(&stack, &opts(want), &out, false, &FIT, "min").unwrap();
        let label = format!(
            "{} {depth}-bit multi-page TIFF",
            if invert { "light" } else { "dark" }
        );
        check(&r, &label, want);
        assert!(r.series.measurements[3].file.ends_with("(page 4)"));
    }
}

#[test]
fn fixed_threshold_and_single_tiff_frames() {
    // A folder of single-page TIFFs read through the image crate, fixed level.
    let d = tempfile::tempdir().unwrap();
    let frames = d.path().join("tifs");
    fs::create_dir_all(&frames).unwrap();
    for i in 0..FRAMES {
        frame(i, false, 8)
            .to_gray8()
            .save(frames.join(format!("t_{i:03}.tiff")))
            .unwrap();
    }
    let o = ImageOptions {
        threshold: ThresholdMethod::Fixed(128),
        ..opts(Polarity::Dark)
    };
    let r = analyze_to_dir(&frames, &o, &d.path().join("out"), false, &FIT, "min").unwrap();
    check(&r, "dark 8-bit TIFF folder, fixed 128", Polarity::Dark);
    assert!(r.series.measurements.iter().all(|m| m.threshold == 128));
}

// ---- bad input -------------------------------------------------------------

fn expect_error(input: &Path, needle: &str) -> String {
    let out = input.parent().unwrap().join(format!(
        "out-{}",
        input.file_name().unwrap().to_string_lossy()
    ));
    let e = analyze_to_dir(input, &opts(Polarity::Auto), &out, true, &FIT, "min")
        .unwrap_err()
        .to_string();
    assert!(e.contains(needle), "error {e:?} does not name {needle:?}");
    assert!(
        !out.join("areas.csv").exists(),
        "areas.csv written despite: {e}"
    );
    assert!(!out.exists(), "output folder created despite: {e}");
    e
}

#[test]
fn empty_folder() {
    let d = tempfile::tempdir().unwrap();
    let empty = d.path().join("empty_frames");
    fs::create_dir(&empty).unwrap();
    let e = expect_error(&empty, "empty_frames");
    assert!(e.contains("no image frames"), "{e}");
}

#[test]
fn frames_of_different_sizes() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("mixed");
    write_folder(&dir, false, 8);
    let small = GrayFrame::new(100, 90, 8, vec![180; 9000]);
    small.save_png(&dir.join("frame20.png")).unwrap();
    let e = expect_error(&dir, "frame20.png");
    assert!(e.contains("100x90") && e.contains("160x160"), "{e}");
}

#[test]
fn text_file_named_png() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("liar");
    write_folder(&dir, false, 8);
    fs::write(dir.join("frame33.png"), "this is not an image\n").unwrap();
    let e = expect_error(&dir, "frame33.png");
    assert!(e.contains("cannot be read as an image"), "{e}");
}

#[test]
fn truncated_tiff() {
    let d = tempfile::tempdir().unwrap();
    let frames: Vec<GrayFrame> = (0..12).map(|i| frame(i, false, 16)).collect();
    let full = d.path().join("full.tif");
    write_stack(&full, &frames);
    let bytes = fs::read(&full).unwrap();
    for (name, keep) in [("half.tif", bytes.len() / 2), ("stub.tif", 6)] {
        let p: PathBuf = d.path().join(name);
        fs::write(&p, &bytes[..keep]).unwrap();
        let e = expect_error(&p, name);
        assert!(e.contains("TIFF page"), "{e}");
    }
}

#[test]
fn no_colony_and_bad_options() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("blank");
    fs::create_dir(&dir).unwrap();
    for i in 0..3 {
        GrayFrame::new(50, 50, 8, vec![180; 2500])
            .save_png(&dir.join(format!("b{i}.png")))
            .unwrap();
    }
    // A fixed level below every sample leaves no dark pixel.
    let o = ImageOptions {
        threshold: ThresholdMethod::Fixed(10),
        ..opts(Polarity::Dark)
    };
    let out = d.path().join("o");
    let e = analyze_to_dir(&dir, &o, &out, false, &FIT, "min")
        .unwrap_err()
        .to_string();
    assert!(e.contains("b0.png") && e.contains("--threshold"), "{e}");
    assert!(!out.exists());
    let o = ImageOptions {
        pixel_size_um: 0.0,
        ..opts(Polarity::Dark)
    };
    let e = analyze_to_dir(&dir, &o, &out, false, &FIT, "min")
        .unwrap_err()
        .to_string();
    assert!(e.contains("--pixel-size"), "{e}");
}

#[test]
fn short_series_writes_areas_without_fit() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("short");
    fs::create_dir(&dir).unwrap();
    for i in 0..4 {
        frame(i, false, 8)
            .save_png(&dir.join(format!("s{i}.png")))
            .unwrap();
    }
    let out = d.path().join("o");
    let r = analyze_to_dir(&dir, &opts(Polarity::Auto), &out, false, &FIT, "min").unwrap();
    assert!(r.fit.is_none());
    assert!(out.join("areas.csv").exists() && !out.join("fit.json").exists());
}
