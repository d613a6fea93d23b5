//! Guards against bad inputs and numerical blow-ups, as a user meets them (decision 0024).

mod common;
use common::bin;
use std::path::Path;

/// The rows of docs/bad-inputs.md: (arguments, expected fragment of the error).
fn table() -> Vec<(String, String)> {
    let text = include_str!("../../../docs/bad-inputs.md");
    text.lines()
        .filter(|l| l.starts_with("| `"))
        .map(|l| {
            let cells: Vec<&str> = l.trim_matches('|').split(" | ").collect();
            let strip = |c: &str| {
                let c = c.trim();
                c[1..c.len() - 1].to_string()
            };
            (strip(cells[0]), strip(cells[1]))
        })
        .collect()
}

/// The table's placeholders made real in `dir`.
fn arguments(row: &str, dir: &Path) -> Vec<String> {
    row.split(' ')
        .map(|a| {
            if a == "OUT" {
                dir.join("out").display().to_string()
            } else if let Some(name) = a.strip_prefix("SWEEP_NAMED:") {
                let f = dir.join("sweep.toml");
                std::fs::write(
                    &f,
                    format!("name = {name:?}\n[axes]\n\"agarose.concentration\" = [1.5]\n"),
                )
                .unwrap();
                f.display().to_string()
            } else if a == "CONSTANT_CURVE" {
                let f = dir.join("curve.csv");
                let rows: String = (0..12).map(|t| format!("{t},100\n")).collect();
                std::fs::write(&f, format!("time_min,area_um2\n{rows}")).unwrap();
                f.display().to_string()
            } else {
                a.to_string()
            }
        })
        .collect()
}

#[test]
fn every_bad_input_of_the_table_gets_its_message() {
    let rows = table();
    assert!(rows.len() >= 30, "{} rows", rows.len());
    for (row, expected) in rows {
        let tmp = tempfile::tempdir().unwrap();
        let st = bin()
            .args(arguments(&row, tmp.path()))
            .current_dir(tmp.path())
            .env("RUST_BACKTRACE", "1")
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&st.stderr);
        assert_eq!(st.status.code(), Some(2), "{row}: {err}");
        assert!(
            err.contains(&expected),
            "{row}: expected `{expected}` in\n{err}"
        );
        assert!(
            !err.contains("panicked") && !err.contains("stack backtrace"),
            "{row}: {err}"
        );
        assert!(!tmp.path().join("out").exists(), "{row}: wrote an output");
    }
}

/// A radial load far beyond the time step's reach flings spheres out in the first steps: the
/// run stops as a numerical failure (status 3) with the last good state, and neither the
/// neighbour grid (terabytes before) nor the footprint raster is allocated for the flung-out
/// spheres.
#[test]
fn a_flung_out_colony_is_a_numerical_failure_not_an_abort() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    // At the top of the key's range (100) the radial load still crushes the founder at once.
    let st = bin()
        .args([
            "run",
            "--quiet",
            "--set",
            "agarose.radial_multiplier=100",
            "--max-cells",
            "4",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&st.stderr);
    assert_eq!(st.status.code(), Some(3), "{err}");
    assert!(err.contains("numerical failure at t = "), "{err}");
    assert!(err.contains("(cell "), "{err}");
    assert!(err.contains("Likely cause"), "{err}");
    assert!(out.join("last_good_cells.csv").exists());
    let head = std::fs::read_to_string(out.join("last_good_cells.csv")).unwrap();
    assert!(head.starts_with("time_min,cells,cell_id,sphere,x,y,z,gap,peripheral\n"));
}

/// `analyze images` on the program's own bright-field frames at the default 0.2 µm pixel gives
/// the run's own area in every frame (Otsu per frame measured the whole frame before).
#[test]
fn images_at_the_default_pixel_give_the_runs_area() {
    let tmp = tempfile::tempdir().unwrap();
    let sim = tmp.path().join("sim");
    let st = bin()
        .args([
            "run",
            "--quiet",
            "--max-cells",
            "12",
            "--brightfield-every",
            "5",
            "--threads",
            "1",
            "--out",
        ])
        .arg(&sim)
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
        .arg(sim.join("brightfield"))
        .args(["--pixel-size", "0.2", "--interval", "5", "--out"])
        .arg(&ana)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let column = |path: &Path, name: &str| -> Vec<f64> {
        let mut r = csv::Reader::from_path(path).unwrap();
        let i = r.headers().unwrap().iter().position(|h| h == name).unwrap();
        r.records()
            .map(|x| x.unwrap()[i].parse().unwrap())
            .collect()
    };
    let measured = column(&ana.join("areas.csv"), "area_um2");
    let truth: Vec<f64> = column(&sim.join("timeseries.csv"), "area_um2")
        .into_iter()
        .step_by(5)
        .collect();
    assert!(measured.len() >= 8, "{} frames", measured.len());
    for (k, (m, t)) in measured.iter().zip(&truth).enumerate() {
        // Both are pixel counts at 0.2 µm of the same footprint (the frames are blurred and
        // noisy): a few per cent, never the frame's 10,486 µm².
        assert!((m - t).abs() <= 0.06 * t + 0.5, "frame {k}: {m} vs {t} µm²");
    }
}

/// The soak (decision 0024): past invasion to 10,000 cells, peak memory against cells. Not run
/// by default (tens of minutes on one core): `cargo test --release -p microcolony-cli --test
/// guards soak -- --ignored --nocapture`. It grows the colony to 1,000, 3,000 and 10,000
/// cells and checks that no guard trips and that peak RSS per cell does not grow with the
/// cell count (memory grows only with the colony).
#[test]
#[ignore]
fn soak_to_10000_cells_memory_grows_with_cells_only() {
    let tmp = tempfile::tempdir().unwrap();
    let mut per_cell = Vec::new();
    for cells in [1000usize, 3000, 10000] {
        let out = tmp.path().join(format!("c{cells}"));
        let started = std::time::Instant::now();
        let child = bin()
            .args([
                "run",
                "--quiet",
                "--continue-after-invasion",
                "--max-minutes",
                "100000",
            ])
            .args(["--max-cells", &cells.to_string(), "--out"])
            .arg(&out)
            .spawn()
            .unwrap();
        let pid = child.id();
        let hwm = || -> Option<u64> {
            let s = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
            let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
            line.split_whitespace().nth(1)?.parse().ok()
        };
        let mut peak_kb = 0;
        let mut child = child;
        loop {
            if let Some(k) = hwm() {
                peak_kb = peak_kb.max(k);
            }
            if child.try_wait().unwrap().is_some() {
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(500));
        }
        let status = child.wait().unwrap();
        assert!(
            status.success(),
            "{cells} cells: a guard tripped or the run failed"
        );
        let s: serde_json::Value = common::read_json(&out.join("summary.json"));
        let n = s["final_cells"].as_u64().unwrap() as f64;
        println!(
            "{cells} cells: peak RSS {:.1} MiB, {:.1} KiB per cell, wall {:.0} s, invaded {}",
            peak_kb as f64 / 1024.0,
            peak_kb as f64 / n,
            started.elapsed().as_secs_f64(),
            s["invaded"]
        );
        per_cell.push(peak_kb as f64 / n);
    }
    // Per-cell memory may fall as the fixed part is spread, never rise by more than a third.
    assert!(per_cell[2] <= 1.34 * per_cell[1], "{per_cell:?}");
}
