//! Runs isolated in child processes give the results of in-process runs, bit for bit; a run
//! that aborts or runs out of memory is that run's failure and the sweep goes on; shards
//! partition a sweep and concurrent sweeps never do a run twice (decision 0022).

mod common;

use common::*;
use microcolony_sweep::isolate::{self, ChildCommand, Isolation, FAULT_ENV};
use microcolony_sweep::record::{self, Status};
use microcolony_sweep::shard::{shard_sizes, Shard};
use microcolony_sweep::{run_sweep_with, SweepOptions, SweepSpec};
use std::collections::BTreeSet;
use std::path::Path;
use toml::Value;

/// Not a test: the entry point of the child processes this test binary starts of itself (in
/// child mode it runs one run and exits; otherwise it returns at once).
#[test]
fn child_process_entry() {
    isolate::serve_child_only();
}

fn child(env: &[(&str, &str)]) -> Isolation {
    Isolation::Child(ChildCommand {
        program: std::env::current_exe().unwrap(),
        args: [
            "--exact",
            "child_process_entry",
            "--nocapture",
            "--test-threads=1",
        ]
        .map(String::from)
        .to_vec(),
        env: env
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect(),
    })
}

fn opts(isolation: Isolation) -> SweepOptions {
    SweepOptions {
        jobs: 2,
        isolation,
        ..SweepOptions::default()
    }
}

#[test]
fn isolated_runs_give_the_in_process_results_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let spec = tiny_spec();
    let (a, b) = (dir.path().join("in"), dir.path().join("child"));
    run_sweep_with(&spec, &a, &opts(Isolation::InProcess)).unwrap();
    let s = run_sweep_with(&spec, &b, &opts(child(&[]))).unwrap();
    assert_eq!(s.ran.len(), 4);
    assert!(s.failed.is_empty(), "{:?}", s.failed);
    assert_eq!(
        std::fs::read(a.join("points.csv")).unwrap(),
        std::fs::read(b.join("points.csv")).unwrap()
    );
    for t in spec.tasks() {
        let mut x = record::read_record(&record::record_path(&a, &t.id)).unwrap();
        let mut y = record::read_record(&record::record_path(&b, &t.id)).unwrap();
        x.wall_time_s = 0.0;
        y.wall_time_s = 0.0;
        assert_eq!(x, y, "{}", t.id);
    }
    // Nothing left behind: no temporary result files, no claims.
    let left: Vec<_> = std::fs::read_dir(b.join("runs"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|n| !n.ends_with(".json") || n.starts_with('.'))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn an_aborting_or_exhausted_run_is_recorded_and_the_sweep_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("faults");
    let spec = tiny_spec();
    let tasks = spec.tasks();
    let (abort_id, oom_id) = (&tasks[1].id, &tasks[2].id);
    let run = |fault: &str, retry: bool| {
        let mut o = opts(child(&[(FAULT_ENV, fault)]));
        o.run_memory = Some(1 << 30);
        o.retry_failed = retry;
        run_sweep_with(&spec, &out, &o).unwrap()
    };
    let s = run(&format!("abort:{abort_id}"), false);
    assert_eq!(s.ran.len(), 4);
    assert_eq!(s.failed.len(), 1, "{:?}", s.failed);
    assert_eq!(&s.failed[0].0, abort_id);
    assert!(
        s.failed[0].1.contains("signal 6 (SIGABRT)"),
        "{}",
        s.failed[0].1
    );
    let rec = record::read_record(&record::record_path(&out, abort_id)).unwrap();
    assert_eq!(rec.status, Status::Failed);
    assert_eq!(s.points[tasks[1].point].failed, 1);

    // The rerun does not die at the same place: the failure counts as done...
    let again = run(&format!("abort:{abort_id}"), false);
    assert!(again.ran.is_empty());
    assert_eq!(again.skipped, 4);
    // ... and redoing it fails it again, alone.
    let retry = run(&format!("abort:{abort_id}"), true);
    assert_eq!(retry.ran, vec![abort_id.clone()]);
    assert_eq!(retry.failed.len(), 1);

    // Out of memory under the limit: that run fails with the reason.
    std::fs::remove_file(record::record_path(&out, oom_id)).unwrap();
    let s = run(&format!("oom:{oom_id}"), false);
    assert_eq!(s.ran, vec![oom_id.clone()]);
    let msg = &s.failed[0].1;
    assert!(
        msg.contains("out of memory") && msg.contains("1.0 GiB"),
        "{msg}"
    );

    // A panic inside the child is caught there, as in process.
    std::fs::remove_file(record::record_path(&out, oom_id)).unwrap();
    let s = run(&format!("panic:{oom_id}"), false);
    assert!(
        s.failed[0].1.contains("panicked: fault injected"),
        "{:?}",
        s.failed
    );
}

fn spec_12x(replicates: usize) -> SweepSpec {
    SweepSpec::new(
        "twelve",
        tiny_base(),
        vec![
            (
                "agarose.concentration".into(),
                [1.5, 2.0, 2.5, 3.0, 3.5, 4.0].map(Value::Float).to_vec(),
            ),
            (
                "surface_friction.alpha".into(),
                vec![Value::Float(1.0), Value::Float(0.4)],
            ),
        ],
        replicates,
        1,
    )
}

#[test]
fn shards_partition_the_runs_evenly_and_stably() {
    let spec = spec_12x(24);
    let tasks = spec.tasks();
    let sizes = shard_sizes(&tasks, 12, 50);
    assert_eq!(sizes.iter().sum::<usize>(), 288);
    assert_eq!(
        (*sizes.iter().min().unwrap(), *sizes.iter().max().unwrap()),
        (5, 6)
    );
    // Every run in exactly one shard, a function of the sweep alone.
    for t in &tasks {
        let owners: Vec<usize> = (1..=50)
            .filter(|&i| {
                Shard {
                    index: i,
                    count: 50,
                }
                .contains(t, 12)
            })
            .collect();
        assert_eq!(owners.len(), 1, "{}", t.id);
    }
    // Each shard mixes points (slow and fast ones are spread).
    let first: BTreeSet<usize> = tasks
        .iter()
        .filter(|t| Shard { index: 1, count: 5 }.contains(t, 12))
        .map(|t| t.point)
        .collect();
    assert!(first.len() >= 10, "{first:?}");
}

#[test]
fn concurrent_shards_and_sweeps_do_each_run_once() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("shared");
    let mut spec = tiny_spec();
    spec.replicates = 3;
    let summaries: Vec<_> = std::thread::scope(|scope| {
        let mut handles = Vec::new();
        for i in 1..=3 {
            let (spec, out) = (&spec, &out);
            handles.push(scope.spawn(move || {
                run_sweep_with(
                    spec,
                    out,
                    &SweepOptions {
                        jobs: 1,
                        isolation: Isolation::InProcess,
                        shard: Some(Shard { index: i, count: 3 }),
                        aggregate: false,
                        ..SweepOptions::default()
                    },
                )
                .unwrap()
            }));
        }
        // And a whole sweep on the same folder at the same time.
        let (spec, out) = (&spec, &out);
        handles.push(
            scope.spawn(move || run_sweep_with(spec, out, &opts(Isolation::InProcess)).unwrap()),
        );
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let ran: Vec<&String> = summaries.iter().flat_map(|s| &s.ran).collect();
    let unique: BTreeSet<&String> = ran.iter().copied().collect();
    assert_eq!(ran.len(), unique.len(), "a run was done twice: {ran:?}");
    assert_eq!(unique.len(), 6);
    assert_eq!(ids_in(&out).len(), 6);
    for s in &summaries[..3] {
        assert_eq!(s.total, 2);
    }
    // The merged folder aggregates to what one sweep gives.
    let one = dir.path().join("one");
    run_sweep_with(&spec, &one, &opts(Isolation::InProcess)).unwrap();
    microcolony_sweep::aggregate(&out).unwrap();
    assert_eq!(
        std::fs::read(one.join("points.csv")).unwrap(),
        std::fs::read(out.join("points.csv")).unwrap()
    );
    assert_no_claims(&out);
}

fn assert_no_claims(out: &Path) {
    for e in std::fs::read_dir(out.join("runs")).unwrap() {
        let n = e.unwrap().file_name().to_string_lossy().to_string();
        assert!(!n.ends_with(".claim"), "claim left behind: {n}");
    }
}
