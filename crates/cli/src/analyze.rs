//! `microcolony analyze curve ...` and `microcolony analyze images ...`: the argument structs
//! and the glue that calls microcolony-analysis and prints its results.

use std::path::{Path, PathBuf};

use microcolony_analysis::curve::{
    fit_curve, read_curve_csv, CurveFit, FitOptions, DEFAULT_BOOTSTRAP, MIN_POINTS,
};
use microcolony_analysis::images::{analyze_to_dir, ImageOptions, ImagesReport};
use microcolony_analysis::report::write_fit_outputs;
use microcolony_analysis::{AnalysisError, Polarity, ThresholdMethod};

/// Which side of the threshold is colony ([`Polarity`] as a command-line value).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PolarityArg {
    /// Colony is darker than the background (bright-field default).
    Dark,
    /// Colony is brighter than the background.
    Bright,
    /// Decide per series: the background is the class that touches the
    /// image border more, so the colony is the class that touches it less.
    Auto,
}

impl From<PolarityArg> for Polarity {
    fn from(p: PolarityArg) -> Self {
        match p {
            PolarityArg::Dark => Polarity::Dark,
            PolarityArg::Bright => Polarity::Bright,
            PolarityArg::Auto => Polarity::Auto,
        }
    }
}

/// Fit a growth curve from a CSV file of (time, area).
#[derive(Debug, Clone, PartialEq, clap::Args)]
pub struct CurveArgs {
    /// CSV file with a header row, one row per time point.
    pub file: PathBuf,
    /// Name of the time column [default: first starting with "time", else "t"].
    #[arg(long)]
    pub time_col: Option<String>,
    /// Name of the area column [default: first starting with "area"].
    #[arg(long)]
    pub area_col: Option<String>,
    /// Unit of the time column, shown in outputs (the fit uses the file's unit).
    #[arg(long, default_value = "min")]
    pub time_unit: String,
    /// Folder for fit.json, fit.png and fit.svg (nothing is written without it).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Bootstrap resamples for the invasion time's 95 % interval (0: none).
    #[arg(long, default_value_t = DEFAULT_BOOTSTRAP, allow_negative_numbers = true, value_parser = crate::values::count)]
    pub bootstrap: usize,
    /// Seed of the bootstrap.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, value_parser = crate::values::seed)]
    pub seed: u64,
}

/// Measure colony area on bright-field frames and fit the growth curve.
#[derive(Debug, Clone, PartialEq, clap::Args)]
pub struct ImagesArgs {
    /// Folder of frames (PNG/TIFF, natural name order) or a multi-page TIFF.
    pub input: PathBuf,
    /// Pixel edge at the sample, µm.
    #[arg(long, value_name = "UM", allow_negative_numbers = true, value_parser = crate::values::pixel_size)]
    pub pixel_size: f64,
    /// Time between frames, minutes.
    #[arg(long, value_name = "MIN", allow_negative_numbers = true, value_parser = crate::values::positive)]
    pub interval: f64,
    /// Fixed threshold level in the frames' sample units [default: Otsu per frame].
    #[arg(long, value_name = "LEVEL", allow_negative_numbers = true, value_parser = crate::values::grey_level)]
    pub threshold: Option<u16>,
    /// Which side of the threshold is colony; auto: the class touching the border less is colony.
    #[arg(long, value_enum, default_value_t = PolarityArg::Auto)]
    pub polarity: PolarityArg,
    /// Output folder.
    #[arg(long, default_value = "analysis-out")]
    pub out: PathBuf,
    /// Also write overlays/frame_NNNN.png with the colony outline in red.
    #[arg(long)]
    pub overlays: bool,
    /// Bootstrap resamples for the invasion time's 95 % interval (0: none).
    #[arg(long, default_value_t = DEFAULT_BOOTSTRAP)]
    pub bootstrap: usize,
    /// Seed of the bootstrap.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// `microcolony analyze ...`
#[derive(Debug, Clone, PartialEq, clap::Subcommand)]
pub enum AnalyzeCommand {
    /// Fit a growth curve from a CSV of (time, area).
    Curve(CurveArgs),
    /// Measure colony area on frames and fit the growth curve.
    Images(ImagesArgs),
}

/// A few readable lines about a fit.
pub fn format_summary(fit: &CurveFit, time_unit: &str) -> String {
    let u = time_unit;
    let ci = match (fit.ci_low, fit.ci_high) {
        (Some(lo), Some(hi)) => format!(
            "  (95 % CI {lo:.2} to {hi:.2} {u}, {} bootstrap resamples)",
            fit.bootstrap_samples
        ),
        _ => String::new(),
    };
    let verdict = format!("verdict:         {}", fit.describe(u));
    if !fit.break_found {
        return format!(
            "points:          {}\n\
             {verdict}\n\
             one line:        rate {:.5} /{u}, doubling time {:.2} {u}\n\
             (best hinge at {:.2} {u}, not a break)\n\
             residual (rms):  {:.4} in ln(area)",
            fit.n_points,
            fit.line_rate,
            fit.line_doubling_time,
            fit.invasion_time,
            fit.residual_rms
        );
    }
    format!(
        "points:          {}\n\
         {verdict}\n\
         break (fitted):  {:.2} {u}{ci}\n\
         before break:    rate {:.5} /{u}, doubling time {:.2} {u}\n\
         after break:     rate {:.5} /{u}\n\
         residual (rms):  {:.4} in ln(area)",
        fit.n_points,
        fit.invasion_time,
        fit.pre_rate,
        fit.doubling_time,
        fit.post_rate,
        fit.residual_rms
    )
}

fn make_dir(dir: &Path) -> Result<(), AnalysisError> {
    std::fs::create_dir_all(dir).map_err(|e| AnalysisError::io(dir, e))
}

/// `analyze curve`: read, fit, print, and with `--out` write the fit files.
pub fn run_curve(args: &CurveArgs) -> Result<CurveFit, AnalysisError> {
    let data = read_curve_csv(
        &args.file,
        args.time_col.as_deref(),
        args.area_col.as_deref(),
    )?;
    let fit = fit_curve(
        &data.times,
        &data.areas,
        &FitOptions {
            bootstrap: args.bootstrap,
            seed: args.seed,
        },
    )
    .map_err(|e| e.in_file(&args.file))?;
    fit.require_growth().map_err(|e| e.in_file(&args.file))?;
    println!(
        "{}: columns '{}' and '{}'",
        args.file.display(),
        data.time_col,
        data.area_col
    );
    println!("{}", format_summary(&fit, &args.time_unit));
    if let Some(out) = &args.out {
        make_dir(out)?;
        write_fit_outputs(
            out,
            &fit,
            &data.times,
            &data.areas,
            &args.time_unit,
            "",
            &args.file.display().to_string(),
        )?;
        println!("wrote {}/fit.json, fit.png, fit.svg", out.display());
    }
    Ok(fit)
}

/// `analyze images`: measure every frame, write areas.csv (and overlays),
/// fit, write fit.json/png/svg, print a summary.
pub fn run_images(args: &ImagesArgs) -> Result<ImagesReport, AnalysisError> {
    let opts = ImageOptions {
        pixel_size_um: args.pixel_size,
        interval: args.interval,
        threshold: args
            .threshold
            .map_or(ThresholdMethod::Otsu, ThresholdMethod::Fixed),
        polarity: args.polarity.into(),
    };
    let fit_opts = FitOptions {
        bootstrap: args.bootstrap,
        seed: args.seed,
    };
    let report = analyze_to_dir(
        &args.input,
        &opts,
        &args.out,
        args.overlays,
        &fit_opts,
        "min",
    )?;
    let s = &report.series;
    println!(
        "{}: {} frames of {}x{} px, colony is {:?} (threshold {})",
        args.input.display(),
        s.measurements.len(),
        s.size.0,
        s.size.1,
        s.polarity,
        if args.threshold.is_some() {
            "fixed"
        } else {
            "Otsu per frame"
        }
    );
    if !s.skipped.is_empty() {
        println!(
            "skipped {} non-image file(s): {}",
            s.skipped.len(),
            s.skipped
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    if let (Some(first), Some(last)) = (s.measurements.first(), s.measurements.last()) {
        println!(
            "area: {:.1} µm² (frame 0) to {:.1} µm² (frame {})",
            first.area_um2, last.area_um2, last.frame
        );
    }
    match &report.fit {
        Some(fit) => println!("{}", format_summary(fit, "min")),
        None => println!(
            "no fit: {} frames, the two-segment fit needs at least {MIN_POINTS}",
            s.measurements.len()
        ),
    }
    println!(
        "wrote {} file(s) to {}",
        report.written.len(),
        args.out.display()
    );
    Ok(report)
}

/// Run an `analyze` subcommand.
pub fn run(cmd: &AnalyzeCommand) -> Result<(), AnalysisError> {
    match cmd {
        AnalyzeCommand::Curve(a) => run_curve(a).map(|_| ()),
        AnalyzeCommand::Images(a) => run_images(a).map(|_| ()),
    }
}

/// The analysis crate's test fixture (synthetic frames of a known growth curve).
#[cfg(test)]
#[path = "../../analysis/tests/common/mod.rs"]
mod fixture;

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Top {
        #[command(subcommand)]
        cmd: AnalyzeCommand,
    }

    #[test]
    fn parses_both_subcommands() {
        let t = Top::try_parse_from([
            "x",
            "curve",
            "a.csv",
            "--time-unit",
            "h",
            "--bootstrap",
            "10",
        ])
        .unwrap();
        match t.cmd {
            AnalyzeCommand::Curve(c) => {
                assert_eq!(c.time_unit, "h");
                assert_eq!(c.bootstrap, 10);
                assert_eq!(c.seed, 1);
            }
            _ => panic!("wrong subcommand"),
        }
        let t = Top::try_parse_from([
            "x",
            "images",
            "dir",
            "--pixel-size",
            "0.1",
            "--interval",
            "1",
            "--polarity",
            "dark",
        ])
        .unwrap();
        match t.cmd {
            AnalyzeCommand::Images(i) => {
                assert_eq!(i.polarity, PolarityArg::Dark);
                assert_eq!(i.out, PathBuf::from("analysis-out"));
                assert!(!i.overlays);
            }
            _ => panic!("wrong subcommand"),
        }
        assert!(Top::try_parse_from(["x", "images", "dir", "--interval", "1"]).is_err());
    }

    // The entry points end to end (moved here with the argument structs from
    // crates/analysis/tests/cli.rs); the frames come from the analysis crate's test fixture.
    use super::fixture as common;

    use microcolony_analysis::report::FitReport;
    use std::fs;

    fn curve_args(file: std::path::PathBuf, out: Option<std::path::PathBuf>) -> CurveArgs {
        CurveArgs {
            file,
            time_col: None,
            area_col: None,
            time_unit: "h".into(),
            out,
            bootstrap: 50,
            seed: 3,
        }
    }

    #[test]
    fn curve_command_writes_fit_files() {
        let d = tempfile::tempdir().unwrap();
        let csv = d.path().join("growth.csv");
        let mut s = String::from("t,area\n");
        for i in 0..30 {
            let t = i as f64 * 0.1; // hours
            let ln = if t <= 1.55 {
                2.1 * t
            } else {
                2.1 * 1.55 + 0.7 * (t - 1.55)
            };
            s += &format!("{t},{}\n", 50.0 * ln.exp());
        }
        fs::write(&csv, s).unwrap();
        let out = d.path().join("fit-out");
        let fit = run_curve(&curve_args(csv.clone(), Some(out.clone()))).unwrap();
        assert!((fit.invasion_time - 1.55).abs() < 1e-6);
        assert!((fit.doubling_time - std::f64::consts::LN_2 / 2.1).abs() < 1e-6);
        let rep: FitReport =
            serde_json::from_str(&fs::read_to_string(out.join("fit.json")).unwrap()).unwrap();
        assert_eq!(rep.time_unit, "h");
        assert_eq!(rep.fit, fit);
        assert!(out.join("fit.png").exists() && out.join("fit.svg").exists());
        // Without --out nothing is written; errors name the file.
        run(&AnalyzeCommand::Curve(curve_args(csv, None))).unwrap();
        let missing = d.path().join("missing.csv");
        let e = run(&AnalyzeCommand::Curve(curve_args(missing, None)))
            .unwrap_err()
            .to_string();
        assert!(e.contains("missing.csv"), "{e}");
    }

    #[test]
    fn images_command_end_to_end() {
        let d = tempfile::tempdir().unwrap();
        let frames = d.path().join("frames");
        fs::create_dir(&frames).unwrap();
        for i in 0..common::FRAMES {
            common::frame(i, false, 8)
                .save_png(&frames.join(format!("img_{i:02}.png")))
                .unwrap();
        }
        let out = d.path().join("res");
        let args = ImagesArgs {
            input: frames,
            pixel_size: common::PIXEL,
            interval: 1.0,
            threshold: None,
            polarity: PolarityArg::Dark,
            out: out.clone(),
            overlays: false,
            bootstrap: 20,
            seed: 1,
        };
        run(&AnalyzeCommand::Images(args)).unwrap();
        for f in ["areas.csv", "fit.json", "fit.png", "fit.svg"] {
            assert!(out.join(f).exists(), "{f} missing");
        }
        let rep: FitReport =
            serde_json::from_str(&fs::read_to_string(out.join("fit.json")).unwrap()).unwrap();
        assert!((rep.fit.invasion_time - common::TC).abs() <= 2.0);
        assert_eq!(rep.area_unit, "µm²");
    }
}
