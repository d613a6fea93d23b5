//! The `microcolony` program as a user runs it.

mod common;
use common::{bin, read_json};
use std::path::Path;

fn summary(dir: &Path) -> serde_json::Value {
    read_json(&dir.join("summary.json"))
}

#[test]
fn default_run_writes_every_output_and_is_thread_independent() {
    let tmp = tempfile::tempdir().unwrap();
    let mut outs = Vec::new();
    for threads in [1, 2] {
        let out = tmp.path().join(format!("t{threads}"));
        // To 24 cells (the run to invasion takes minutes).
        let st = bin()
            .args(["run", "--quiet", "--max-cells", "24", "--threads"])
            .arg(threads.to_string())
            .arg("--out")
            .arg(&out)
            .args(["--serial-below", "0"])
            .output()
            .unwrap();
        assert!(
            st.status.success(),
            "{}",
            String::from_utf8_lossy(&st.stderr)
        );
        let text = String::from_utf8_lossy(&st.stdout);
        assert!(
            text.contains("invasion") && text.contains("sphere-steps/s"),
            "{text}"
        );
        assert!(text.contains("friction solve"), "{text}");
        for f in ["summary.json", "timeseries.csv", "cells.csv", "colony.png"] {
            assert!(out.join(f).exists(), "{f} missing");
        }
        outs.push(out);
    }
    let (mut a, mut b) = (summary(&outs[0]), summary(&outs[1]));
    for key in [
        "t_inv_min",
        "cells",
        "area_um2",
        "d_inv",
        "density_per_um2",
        "invaded",
        "seed",
        "config",
    ] {
        assert!(a.get(key).is_some(), "summary lacks {key}");
    }
    assert_eq!(a["stop_reason"], "max_cells");
    assert_eq!(a["cells"], 24);
    let fs = &a["friction_solve"];
    assert!(fs["mean_sweeps"].as_f64().unwrap() >= 1.0, "{fs}");
    assert_eq!(fs["unconverged_steps"], 0, "{fs}");
    for v in [&mut a, &mut b] {
        let o = v.as_object_mut().unwrap();
        for k in ["wall_time_s", "sphere_steps_per_s", "threads"] {
            o.remove(k);
        }
    }
    assert_eq!(a, b, "same seed, 1 vs 2 threads");
    let cells = std::fs::read_to_string(outs[0].join("cells.csv")).unwrap();
    assert!(cells.starts_with("cell_id,sphere,x,y,z,gap,peripheral"));
    let ts = std::fs::read_to_string(outs[0].join("timeseries.csv")).unwrap();
    assert!(ts
        .lines()
        .next()
        .unwrap()
        .contains("max_compressive_force_nn"));
}

#[test]
fn impossible_values_stop_before_the_run_and_write_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("bad");
    let st = bin()
        .args([
            "run",
            "--quiet",
            "--set",
            "surface_friction.alpha=1.5",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(!st.status.success());
    let err = String::from_utf8_lossy(&st.stderr);
    assert!(
        err.contains("surface_friction.alpha") && err.contains("1.5") && err.contains("(0, 1]"),
        "{err}"
    );
    assert!(!out.exists(), "no output folder after a failed start");

    let cfg = tmp.path().join("c.toml");
    std::fs::write(&cfg, "[agarose]\nconcentraton = 2.0\n").unwrap();
    let st = bin()
        .args(["run", "--quiet", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(!st.status.success());
    assert!(String::from_utf8_lossy(&st.stderr).contains("concentraton"));
    assert!(!out.exists());

    let st = bin()
        .args(["run", "--quiet", "--set", "dynamics.dt=0.001", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&st.stderr);
    assert!(
        !st.status.success() && err.contains("dynamics.dt") && err.contains("ω"),
        "{err}"
    );
}

/// A state that leaves physical bounds stops as a numerical failure: exit status 3, a
/// sentence that says what to do, `stop_reason = numerical_failure` and no invasion (the
/// colony of seed 1 explodes at its third division with m = 1e-6, no small-colony radius and
/// the guard's compression margin switched off at dt = 2^-17 h, decision 0013).
#[test]
fn an_exploding_run_is_a_numerical_failure_not_an_invasion() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("boom");
    let st = bin()
        .args([
            "run",
            "--quiet",
            "--threads",
            "1",
            "--set",
            "dynamics.guard_compression=0",
            "--set",
            "dynamics.dt=7.62939453125e-06",
            "--set",
            "cell.sphere_mass=1e-6",
            "--set",
            "colony.min_radius=0",
            "--max-minutes",
            "90",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(
        st.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let err = String::from_utf8_lossy(&st.stderr);
    assert!(
        err.contains("numerical failure") && err.contains("dynamics.dt"),
        "{err}"
    );
    let s = summary(&out);
    assert_eq!(s["stop_reason"], "numerical_failure");
    assert_eq!(s["invaded"], false);
    assert!(s["failure"]["kind"].is_string(), "{}", s["failure"]);
    assert!(out.join("timeseries.csv").exists());
}

#[test]
fn config_prints_a_documented_default_that_runs() {
    let st = bin().arg("config").output().unwrap();
    assert!(st.status.success());
    let text = String::from_utf8_lossy(&st.stdout).to_string();
    assert!(text.contains("[surface_friction]") && text.contains("# [kPa]"));
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("default.toml");
    std::fs::write(&cfg, &text).unwrap();
    let out = tmp.path().join("o");
    let st = bin()
        .args(["run", "--quiet", "--max-minutes", "5", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let s = summary(&out);
    assert_eq!(s["invaded"], false);
    assert_eq!(s["stop_reason"], "max_minutes");
}

/// `reproduce --quick`: the whole path of the paper's experiments once (CI's smoke test), with
/// colonies of at most 16 cells to keep it to a minute.
#[test]
fn reproduce_quick_writes_a_report() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("repro");
    let st = bin()
        .args([
            "reproduce",
            "--quick",
            "--set",
            "run.max_cells=16",
            "--quiet",
            "-j",
            "2",
            "-o",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let report = std::fs::read_to_string(out.join("report").join("REPORT.md")).unwrap();
    assert!(report.contains("## Claims of the paper and what was measured"));
    assert!(report.contains("Wall time of this report"));
    for set in ["fig4", "figA1", "figA2", "fig3", "fig2"] {
        assert!(
            out.join(set).join("points.csv").exists(),
            "{set}/points.csv"
        );
    }
    assert!(out.join("report").join("figures").join("fig4.png").exists());
}

/// `bench --json` with these arguments: its rows.
fn bench_json(args: &[&str]) -> Vec<serde_json::Value> {
    let out = bin().args(["bench", "--json"]).args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    v.as_array().unwrap().clone()
}

/// `bench --json` prints one object per workload with the keys the issue names; a W3 row is
/// the median of its timed windows, each of which is listed.
#[test]
fn bench_json_lists_workloads_and_w3_windows() {
    let rows = bench_json(&[
        "--threads",
        "1",
        "--w1-cells",
        "3",
        "--w2-cells",
        "30",
        "--w2-steps",
        "4",
        "--w3-cells",
        "20,40",
        "--w3-steps",
        "3",
        "--w3-repeats",
        "3",
    ]);
    let names: Vec<&str> = rows
        .iter()
        .map(|r| r["workload"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["W1", "W2", "W3-20", "W3-40"]);
    for r in &rows {
        for k in ["spheres", "steps", "threads", "ns_per_sphere_step"] {
            assert!(r.get(k).is_some(), "{} lacks {k}", r["workload"]);
        }
        assert_eq!(r["threads"], 1);
        // The step without the neighbour search costs no more than the whole step, and more
        // than nothing.
        let (all, rest) = (
            r["ns_per_sphere_step"].as_f64().unwrap(),
            r["ns_per_sphere_step_without_neighbour_search"]
                .as_f64()
                .unwrap(),
        );
        assert!(
            rest > 0.0 && rest <= all,
            "{}: {rest} of {all}",
            r["workload"]
        );
    }
    assert_eq!(rows[1]["steps"], 4);
    for r in &rows[2..] {
        let w: Vec<f64> = r["windows_ns_per_sphere_step"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert_eq!(w.len(), 3);
        let mut sorted = w.clone();
        sorted.sort_by(f64::total_cmp);
        assert_eq!(
            r["ns_per_sphere_step"].as_f64().unwrap(),
            sorted[1],
            "the median"
        );
        assert_eq!(r["steps"], 3, "one window's steps");
        assert!(r["first_build_ns_per_sphere"].as_f64().unwrap() > 0.0);
    }
}

/// `bench --preset overdamped --json` reports what an overdamped step costs beyond its
/// iterations: the evaluations of Φ per step (at least one per Newton iteration) and the share
/// of the simulated time in jump substeps (a fraction); the inertial rows have neither.
#[test]
fn bench_json_reports_the_overdamped_solver_work() {
    let rows = |preset: &str| {
        bench_json(&[
            "--threads",
            "1",
            "--workload",
            "W2",
            "--w2-cells",
            "30",
            "--w2-steps",
            "6",
            "--preset",
            preset,
        ])
    };
    let od = &rows("overdamped")[0];
    let newton = od["solver_iterations_per_step"].as_f64().unwrap();
    let evaluations = od["potential_evaluations_per_step"].as_f64().unwrap();
    assert!(newton >= 1.0 && evaluations >= newton, "{od}");
    let share = od["jump_substep_share"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&share), "{od}");
    let inertial = &rows("regularized")[0];
    assert!(inertial.get("potential_evaluations_per_step").is_none());
    assert!(inertial.get("jump_substep_share").is_none());
}
