//! `run --vtk-every/--frames-every` and `microcolony render` as a user runs them.

mod common;
use common::{bin, read_json};
use std::path::Path;

fn run(out: &Path, extra: &[&str]) {
    let st = bin()
        .args([
            "run",
            "--quiet",
            "--max-cells",
            "12",
            "--threads",
            "1",
            "--out",
        ])
        .arg(out)
        .args(extra)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
}

/// The summary without what depends on the machine (wall time, speed).
fn summary(dir: &Path) -> serde_json::Value {
    let mut v = read_json(&dir.join("summary.json"));
    let o = v.as_object_mut().unwrap();
    for k in ["wall_time_s", "sphere_steps_per_s"] {
        assert!(o.remove(k).is_some(), "summary lacks {k}");
    }
    v
}

#[test]
fn frames_and_vtk_are_observation_only_and_render_draws_them() {
    let tmp = tempfile::tempdir().unwrap();
    let (plain, seen) = (tmp.path().join("plain"), tmp.path().join("seen"));
    run(&plain, &[]);
    run(&seen, &["--vtk-every", "3", "--frames-every", "7"]);
    assert_eq!(summary(&plain), summary(&seen), "output changed a result");
    for f in ["timeseries.csv", "cells.csv"] {
        assert_eq!(
            std::fs::read(plain.join(f)).unwrap(),
            std::fs::read(seen.join(f)).unwrap(),
            "{f}"
        );
    }
    // Frames every 3 (VTK) and 7 (state) minutes from 0, and always one at the stop.
    let t_end = read_json(&seen.join("summary.json"))["final_time_min"]
        .as_f64()
        .unwrap();
    let pvd = std::fs::read_to_string(seen.join("colony.pvd")).unwrap();
    let vtk_frames = pvd.matches("<DataSet").count();
    let expected = (t_end / 3.0).floor() as usize + 1 + usize::from(t_end % 3.0 > 1e-6);
    assert_eq!(vtk_frames, expected, "{pvd}");
    let index = std::fs::read_to_string(seen.join("frames/index.csv")).unwrap();
    let rows: Vec<&str> = index.lines().skip(1).collect();
    let expected = (t_end / 7.0).floor() as usize + 1 + usize::from(t_end % 7.0 > 1e-6);
    assert_eq!(rows.len(), expected, "{index}");
    let last_t: f64 = rows
        .last()
        .unwrap()
        .split(',')
        .nth(2)
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(last_t, t_end, "the last frame is the stop");
    assert!(rows.last().unwrap().ends_with(&format!(",12,{}", {
        let cells = std::fs::read_to_string(seen.join("cells.csv")).unwrap();
        cells.lines().count() - 1
    })));

    // Render: PNGs of every frame and a movie, and it says which movie.
    let st = bin()
        .args(["render", "--size", "200", "--fps", "4", "--gif"])
        .arg(&seen)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let text = String::from_utf8_lossy(&st.stdout);
    assert!(text.contains("an animated GIF"), "{text}");
    let dir = seen.join("render");
    for k in 0..rows.len() {
        for v in ["top", "side"] {
            let img = image::open(dir.join(format!("{v}_{k:05}.png"))).unwrap();
            assert_eq!(img.width(), 10 + 200 + 110, "{v} {k}");
            if v == "top" {
                assert_eq!(img.height(), 44 + 200 + 46);
            }
        }
    }
    assert!(dir.join("top.gif").exists());

    // Without --gif: an MP4 of every frame when ffmpeg runs here, else a GIF that says why.
    let mp4_dir = seen.join("render-mp4");
    let st = bin()
        .args(["render", "--size", "200", "--fps", "4", "--out"])
        .arg(&mp4_dir)
        .arg(&seen)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let text = String::from_utf8_lossy(&st.stdout);
    let ffmpeg = std::process::Command::new("ffmpeg")
        .arg("-version")
        .output()
        .is_ok_and(|o| o.status.success());
    if ffmpeg {
        assert!(text.contains("an MP4 through ffmpeg"), "{text}");
        let probe = std::process::Command::new("ffprobe")
            .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
            .args(["-show_entries", "stream=nb_read_frames", "-of", "csv=p=0"])
            .arg(mp4_dir.join("top.mp4"))
            .output()
            .unwrap();
        let n: usize = String::from_utf8_lossy(&probe.stdout)
            .trim()
            .parse()
            .unwrap();
        assert_eq!(n, rows.len(), "one movie frame per saved frame");
    } else {
        assert!(
            text.contains("ffmpeg is not on the PATH, so a GIF"),
            "{text}"
        );
        assert!(mp4_dir.join("top.gif").exists());
    }
}

#[test]
fn bad_intervals_and_missing_frames_are_explained() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("x");
    for bad in ["0", "-2", "nan"] {
        let st = bin()
            .args(["run", "--quiet", &format!("--vtk-every={bad}"), "--out"])
            .arg(&out)
            .output()
            .unwrap();
        assert_eq!(st.status.code(), Some(2));
        let e = String::from_utf8_lossy(&st.stderr);
        assert!(e.contains("--vtk-every must be a positive number"), "{e}");
        assert!(!out.exists());
    }
    std::fs::create_dir_all(&out).unwrap();
    let st = bin().arg("render").arg(&out).output().unwrap();
    assert_eq!(st.status.code(), Some(2));
    let e = String::from_utf8_lossy(&st.stderr);
    assert!(e.contains("--frames-every"), "{e}");
}
