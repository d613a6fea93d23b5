//! `microcolony sweep` as a user runs it: each run in a child process (same results as in
//! process), an aborting run recorded and the sweep going on, `sweep status`, and the Slurm
//! scripts of `--slurm` (scripts/slurm-test submits them to a real Slurm).

mod common;

use common::bin;
use std::path::Path;

const TINY: &str = r#"name = "tiny"
replicates = 3
seed = 7
[base]
"run.max_cells" = 6
"run.max_minutes" = 30
[axes]
"agarose.concentration" = [1.5, 3.0]
"#;

fn sweep(dir: &Path, out: &str, extra: &[&str], env: &[(&str, &str)]) -> String {
    let file = dir.join("tiny.toml");
    std::fs::write(&file, TINY).unwrap();
    let o = bin()
        .arg("sweep")
        .arg(&file)
        .args([
            "--out",
            dir.join(out).to_str().unwrap(),
            "--jobs",
            "2",
            "--quiet",
            "--no-figures",
        ])
        .args(extra)
        .envs(env.iter().copied())
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(
        o.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    text
}

fn status(out: &Path) -> String {
    let o = bin().arg("sweep").arg("status").arg(out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).to_string()
}

#[test]
fn an_aborting_run_is_a_failure_of_its_own_and_isolation_changes_no_result() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    sweep(d, "in", &["--in-process"], &[]);
    sweep(d, "child", &[], &[]);
    assert_eq!(
        std::fs::read(d.join("in/points.csv")).unwrap(),
        std::fs::read(d.join("child/points.csv")).unwrap()
    );

    // One run aborts (a test-only hook): recorded as failed with the signal, the rest done.
    let fault = [("MICROCOLONY_SWEEP_TEST_FAULT", "abort:Ca3.0__r001")];
    let text = sweep(d, "abort", &[], &fault);
    assert!(text.contains("6 run now (1 failed)"), "{text}");
    assert!(text.contains("SIGABRT"), "{text}");
    let st = status(&d.join("abort"));
    assert!(
        st.lines().any(|l| l.split_whitespace().collect::<Vec<_>>() == ["total", "6", "5", "1", "0", "0"]),
        "{st}"
    );
    assert!(st.contains("Ca3.0__r001") && st.contains("SIGABRT"), "{st}");
    // Rerunning does not die at the same place.
    let again = sweep(d, "abort", &[], &fault);
    assert!(again.contains("6 already done, 0 run now"), "{again}");
    let retry = sweep(d, "abort", &["--retry-failed"], &fault);
    assert!(retry.contains("1 run now (1 failed)"), "{retry}");
    // The other runs equal the clean sweep's.
    let rows = |p: &Path| -> Vec<String> {
        std::fs::read_to_string(p.join("points.csv"))
            .unwrap()
            .lines()
            .filter(|l| l.starts_with("1.5,"))
            .map(String::from)
            .collect()
    };
    assert_eq!(rows(&d.join("abort")), rows(&d.join("in")));
}

#[test]
fn slurm_scripts_name_the_shards_the_limits_and_the_warning() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let text = sweep(
        d,
        "cluster",
        &[
            "--slurm",
            "--shards",
            "4",
            "--cpus-per-task",
            "2",
            "--array-max",
            "3",
            "--partition",
            "short",
            "--time",
            "01:00:00",
        ],
        &[],
    );
    assert!(
        text.contains("6 runs in 4 shards (2 of 2 runs, 2 of 1), 2 at once in each task"),
        "{text}"
    );
    assert!(text.contains("sbatch --dependency=afterany:$jid"), "{text}");
    let out = d.join("cluster");
    let script = std::fs::read_to_string(out.join("slurm/sweep.sbatch")).unwrap();
    for line in [
        "#SBATCH --array=1-4%3",
        "#SBATCH --cpus-per-task=2",
        "#SBATCH --partition=short",
        "#SBATCH --time=01:00:00",
        "#SBATCH --signal=B:USR1@300",
        "#SBATCH --requeue",
    ] {
        assert!(script.contains(line), "{line} missing:\n{script}");
    }
    assert!(
        script.contains("--shard \"$SLURM_ARRAY_TASK_ID/4\" --jobs 2"),
        "{script}"
    );
    let agg = std::fs::read_to_string(out.join("slurm/aggregate.sbatch")).unwrap();
    assert!(agg.contains(" aggregate "), "{agg}");
    for f in ["sweep.sbatch", "aggregate.sbatch"] {
        let ok = std::process::Command::new("bash")
            .arg("-n")
            .arg(out.join("slurm").join(f))
            .status()
            .unwrap();
        assert!(ok.success(), "{f} is not valid bash");
    }
    assert!(out.join("sweep.toml").exists());
    // Nothing is run by --slurm; the status shows every run missing.
    let st = status(&out);
    assert!(
        st.lines().any(|l| l.split_whitespace().collect::<Vec<_>>() == ["total", "6", "0", "0", "0", "6"]),
        "{st}"
    );
    // A shard of the sweep done by hand, then the scripts again: only the other shards.
    let o = bin()
        .arg("sweep")
        .arg(out.join("sweep.toml"))
        .args(["--out", out.to_str().unwrap(), "--shard", "2/4", "--quiet"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let again = sweep(d, "cluster", &["--slurm", "--shards", "4"], &[]);
    assert!(again.contains("in 3 of 4 shards (array 1,3-4)"), "{again}");
}

/// Slurm's warning before the time limit reaches the sweep as USR1 (the batch script passes it
/// on): no new run starts, the running one is finished and recorded, the rest stays missing.
#[test]
fn the_warning_signal_stops_claiming_new_runs() {
    use std::io::BufRead;
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("tiny.toml");
    std::fs::write(&file, TINY).unwrap();
    let out = dir.path().join("warned");
    let mut child = bin()
        .arg("sweep")
        .arg(&file)
        .args([
            "--out",
            out.to_str().unwrap(),
            "--shard",
            "1/1",
            "--jobs",
            "1",
            "--quiet",
        ])
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = std::io::BufReader::new(child.stdout.take().unwrap()).lines();
    let first = lines.next().unwrap().unwrap();
    assert!(first.starts_with("done "), "{first}");
    let sent = std::process::Command::new("kill")
        .args(["-USR1", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let rest: Vec<String> = lines.map(|l| l.unwrap()).collect();
    assert!(child.wait().unwrap().success());
    let done = 1 + rest.iter().filter(|l| l.starts_with("done ")).count();
    assert!(done < 6, "every run was done despite the signal: {rest:?}");
    let note = rest
        .iter()
        .find(|l| l.contains("stopped on a signal (USR1)"))
        .unwrap_or_else(|| panic!("{rest:?}"));
    assert!(
        note.contains(&format!("{} run(s) not started", 6 - done)),
        "{note}"
    );
    let st = status(&out);
    assert!(
        st.lines().any(|l| l.split_whitespace().collect::<Vec<_>>()
            == [
                "total",
                "6",
                &done.to_string(),
                "0",
                "0",
                &(6 - done).to_string()
            ]),
        "{st}"
    );
}
