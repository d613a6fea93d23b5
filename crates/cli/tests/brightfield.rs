//! The experimental pipeline on simulated colonies: frames rendered by `run --brightfield-every`
//! go through `analyze images`; the areas must match the simulated footprint and the fitted break
//! of ln(area) the one fitted on the simulation's own area series.

mod common;
use common::{bin, read_json};

fn column(path: &std::path::Path, name: &str) -> Vec<f64> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let idx = r.headers().unwrap().iter().position(|h| h == name).unwrap();
    r.records()
        .map(|rec| rec.unwrap()[idx].parse().unwrap())
        .collect()
}

#[test]
fn simulated_frames_recover_the_footprint_and_the_break() {
    let tmp = tempfile::tempdir().unwrap();
    let sim_out = tmp.path().join("sim");
    let st = bin()
        .args([
            "run",
            "--quiet",
            "--set",
            "surface_friction.scheme=explicit",
            "--agarose",
            "4",
            "--seed",
            "2",
        ])
        .args([
            "--continue-after-invasion",
            "--max-minutes",
            "100",
            "--brightfield-every",
            "1",
        ])
        .args([
            "--brightfield-pixel",
            "0.1",
            "--brightfield-size",
            "400",
            "--out",
        ])
        .arg(&sim_out)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let ana = tmp.path().join("ana");
    let st = bin()
        .args(["analyze", "images"])
        .arg(sim_out.join("brightfield"))
        .args(["--pixel-size", "0.1", "--interval", "1", "--out"])
        .arg(&ana)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let measured = column(&ana.join("areas.csv"), "area_um2");
    let truth = column(&sim_out.join("timeseries.csv"), "area_um2");
    assert_eq!(measured.len(), truth.len());
    for (k, (m, t)) in measured.iter().zip(&truth).enumerate() {
        // The simulation's own footprint uses 0.2 µm pixels: for a lone cell (< 10 µm²) its
        // discretisation alone is a few per cent.
        let tol = if *t < 10.0 { 0.06 } else { 0.03 };
        assert!((m - t).abs() / t < tol, "frame {k}: {m} vs {t} µm²");
    }
    let fit = read_json(&ana.join("fit.json"));
    let summary = read_json(&sim_out.join("summary.json"));
    let from_images = fit["invasion_time"].as_f64().unwrap();
    let from_sim = summary["curve_fit"]["invasion_time"].as_f64().unwrap();
    assert!(
        (from_images - from_sim).abs() <= 2.0,
        "break at {from_images} vs {from_sim} min"
    );
}
