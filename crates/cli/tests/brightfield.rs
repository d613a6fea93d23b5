//! The experimental pipeline on simulated colonies: frames rendered by `run --brightfield-every`
//! go through `analyze images`; the areas must match the simulated footprint and the fitted break
//! of ln(area) the one fitted on the simulation's own area series (`analyze curve` on
//! timeseries.csv).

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
            // The default laws: the explicit friction law (comparison only) crushes a cell of
            // a small colony at 4 % in most seeds (decision 0016), and this test is about images.
            "--set",
            "colony.pixel_size=0.05",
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
        // Both areas are pixel counts: the simulation's footprint at 0.05 µm (set above), the
        // images at 0.1 µm. A raster of pitch p misjudges each of the ≈ P/p outline pixels by a
        // fraction of p², independently, so its area error has variance ≈ P·p³/12 (P: outline
        // length, taken as 1.3× a disk's perimeter; a rod's is longer). The bound is 2 % for the
        // rendering plus four of those standard deviations: ≈ 5 % for a lone cell, ≈ 2 % for a
        // colony of 1,000 µm². It depends only on geometry, not on rounding-level detail.
        let outline = 1.3 * 2.0 * (std::f64::consts::PI * t).sqrt();
        let sigma = (outline * (0.05f64.powi(3) + 0.1f64.powi(3)) / 12.0).sqrt();
        let tol = 0.02 * t + 4.0 * sigma;
        assert!(
            (m - t).abs() <= tol,
            "frame {k}: {m} vs {t} µm² (bound {tol:.3})"
        );
    }
    // The break of the simulation's own area series, fitted by the same analysis (summary.json
    // fits it only after a simulated invasion, which this colony need not reach).
    let simfit = tmp.path().join("simfit");
    let st = bin()
        .args(["analyze", "curve"])
        .arg(sim_out.join("timeseries.csv"))
        .args(["--time-col", "time_min", "--area-col", "area_um2", "--out"])
        .arg(&simfit)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let fit = read_json(&ana.join("fit.json"));
    let own = read_json(&simfit.join("fit.json"));
    assert_eq!(fit["break_found"], own["break_found"]);
    let from_images = fit["invasion_time"].as_f64().unwrap();
    let from_sim = own["invasion_time"].as_f64().unwrap();
    assert!(
        (from_images - from_sim).abs() <= 2.0,
        "break at {from_images} vs {from_sim} min"
    );
    let summary = read_json(&sim_out.join("summary.json"));
    if summary["t_inv_min"].is_null() {
        assert!(summary["curve_fit"].is_null());
    }
}
