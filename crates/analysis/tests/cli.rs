//! The entry points the `microcolony` program mounts.

mod common;

use std::fs;

use microcolony_analysis::cli::{run, run_curve, AnalyzeCommand, CurveArgs, ImagesArgs};
use microcolony_analysis::report::FitReport;
use microcolony_analysis::Polarity;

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
        polarity: Polarity::Dark,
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
