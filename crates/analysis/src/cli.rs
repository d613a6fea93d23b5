//! Command-line front end, mounted by the `microcolony` program as
//! `microcolony analyze curve ...` and `microcolony analyze images ...`.
//! The argument structs are clap derives so the CLI crate only has to nest
//! [`AnalyzeCommand`] in its own command enum and call [`run`].

use std::path::{Path, PathBuf};

use crate::curve::{
    fit_curve, read_curve_csv, CurveFit, FitOptions, DEFAULT_BOOTSTRAP, MIN_POINTS,
};
use crate::error::AnalysisError;
use crate::images::{analyze_to_dir, ImageOptions, ImagesReport};
use crate::report::write_fit_outputs;
use crate::threshold::{Polarity, ThresholdMethod};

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
    #[arg(long, default_value_t = DEFAULT_BOOTSTRAP)]
    pub bootstrap: usize,
    /// Seed of the bootstrap.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// Measure colony area on bright-field frames and fit the growth curve.
#[derive(Debug, Clone, PartialEq, clap::Args)]
pub struct ImagesArgs {
    /// Folder of frames (PNG/TIFF, natural name order) or a multi-page TIFF.
    pub input: PathBuf,
    /// Pixel edge at the sample, µm.
    #[arg(long, value_name = "UM")]
    pub pixel_size: f64,
    /// Time between frames, minutes.
    #[arg(long, value_name = "MIN")]
    pub interval: f64,
    /// Fixed threshold level in the frames' sample units [default: Otsu per frame].
    #[arg(long, value_name = "LEVEL")]
    pub threshold: Option<u16>,
    /// Which side of the threshold is colony; auto: the class touching the border less is colony.
    #[arg(long, value_enum, default_value_t = Polarity::Auto)]
    pub polarity: Polarity,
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
    format!(
        "points:          {}\n\
         invasion time:   {:.2} {u}{ci}\n\
         pre-invasion:    rate {:.5} /{u}, doubling time {:.2} {u}\n\
         post-invasion:   rate {:.5} /{u}\n\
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
        polarity: args.polarity,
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
                assert_eq!(i.polarity, Polarity::Dark);
                assert_eq!(i.out, PathBuf::from("analysis-out"));
                assert!(!i.overlays);
            }
            _ => panic!("wrong subcommand"),
        }
        assert!(Top::try_parse_from(["x", "images", "dir", "--interval", "1"]).is_err());
    }
}
