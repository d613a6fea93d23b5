//! Sweeps end to end: resuming after an interruption, failures kept, aggregation against hand
//! computation, stable seeds, sweep files. (The paper's built-in sets are tested in
//! crates/paper.)

mod common;

use common::*;
use microcolony::Config;
use microcolony_sweep::record::{self, Status};
use microcolony_sweep::{aggregate, run_sweep, run_sweep_with, SweepOptions, SweepSpec};
use std::collections::BTreeSet;
use toml::Value;

#[test]
fn interrupted_sweep_resumes_with_exactly_the_missing_runs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("tiny");
    let spec = tiny_spec();
    let first = run_sweep(&spec, &out, 2, false).unwrap();
    assert_eq!(first.total, 4);
    assert_eq!(first.ran.len(), 4);
    assert_eq!(first.skipped, 0);
    let all: BTreeSet<String> = spec.tasks().iter().map(|t| t.id.clone()).collect();
    assert_eq!(ids_in(&out), all);
    for id in &all {
        let rec = record::read_record(&record::record_path(&out, id)).unwrap();
        assert_eq!(rec.status, Status::Ok, "{id}: {:?}", rec.message);
        assert!(!rec.series.time_min.is_empty());
        assert_eq!(rec.series.time_min.len(), rec.series.area_um2.len());
        assert_eq!(rec.params[0].0, "agarose.concentration");
        assert!(rec.config.is_some());
    }
    assert!(out.join("points.csv").exists());
    // The engine draws no figures unless asked (SweepOptions::figures; the paper's tests draw).
    assert!(!out.join("figures").exists());

    // Interrupt: one result lost, and a killed writer's temporary file left behind.
    let lost = spec.tasks()[1].id.clone();
    std::fs::remove_file(record::record_path(&out, &lost)).unwrap();
    let stray = out.join("runs").join(format!(".{lost}.json.99999.tmp"));
    std::fs::write(&stray, b"{\"half\": ").unwrap();
    let kept = record::read_record(&record::record_path(&out, &spec.tasks()[0].id)).unwrap();

    let second = run_sweep(&spec, &out, 2, false).unwrap();
    assert_eq!(second.ran, vec![lost.clone()]);
    assert_eq!(second.skipped, 3);
    assert_eq!(second.stray_temporaries, 1);
    assert!(!stray.exists());
    assert_eq!(ids_in(&out), all);
    // Untouched results are not rewritten.
    let again = record::read_record(&record::record_path(&out, &spec.tasks()[0].id)).unwrap();
    assert_eq!(again, kept);

    // Nothing left to do.
    let third = run_sweep(&spec, &out, 1, false).unwrap();
    assert!(third.ran.is_empty());
    assert_eq!(third.skipped, 4);

    // Reruns are reproducible: the redone run equals what a fresh folder gives.
    let other = dir.path().join("fresh");
    run_sweep(&spec, &other, 1, false).unwrap();
    let a = record::read_record(&record::record_path(&out, &lost)).unwrap();
    let b = record::read_record(&record::record_path(&other, &lost)).unwrap();
    assert_eq!(a.invasion, b.invasion);
    assert_eq!(a.series, b.series);
    assert_eq!(a.seed, b.seed);
}

#[test]
fn a_changed_base_is_not_mixed_with_old_results() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s");
    let mut spec = tiny_spec();
    spec.replicates = 1;
    spec.axes[0].1.truncate(1);
    run_sweep(&spec, &out, 1, false).unwrap();
    let mut changed = spec.clone();
    changed.base.run.max_minutes = 20.0;
    let e = run_sweep(&changed, &out, 1, false).unwrap_err().to_string();
    assert!(
        e.contains("different configuration") && e.contains("--rerun-changed"),
        "{e}"
    );
    let redo = run_sweep_with(
        &changed,
        &out,
        &SweepOptions {
            jobs: 1,
            rerun_changed: true,
            ..SweepOptions::default()
        },
    )
    .unwrap();
    assert_eq!(redo.ran.len(), 1);
}

#[test]
fn failed_points_are_recorded_not_lost() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("bad");
    let spec = SweepSpec::new(
        "bad",
        tiny_base(),
        vec![(
            "surface_friction.alpha".into(),
            vec![Value::Float(1.0), Value::Float(1.5)],
        )],
        2,
        1,
    );
    let s = run_sweep(&spec, &out, 2, false).unwrap();
    assert_eq!(s.ran.len(), 4);
    assert_eq!(s.failed.len(), 2);
    for (id, msg) in &s.failed {
        assert!(id.starts_with("alpha1.5"), "{id}");
        assert!(msg.contains("surface_friction.alpha"), "{msg}");
        let rec = record::read_record(&record::record_path(&out, id)).unwrap();
        assert_eq!(rec.status, Status::Failed);
        assert!(rec.message.unwrap().contains("(0, 1]"));
        assert!(!rec.invaded);
    }
    let rows = points_csv(&out);
    let bad = row(&rows, "surface_friction.alpha", "1.5", "d_inv");
    assert_eq!(bad["failed"], "2");
    assert_eq!(bad["n"], "0");
    assert_eq!(bad["mean"], "");
    let good = row(&rows, "surface_friction.alpha", "1.0", "invaded_fraction");
    assert_eq!(good["failed"], "0");
    assert_eq!(good["n"], "2");
    // Failed runs count as done; --retry-failed redoes them.
    assert!(run_sweep(&spec, &out, 2, false).unwrap().ran.is_empty());
    let retry = run_sweep_with(
        &spec,
        &out,
        &SweepOptions {
            jobs: 2,
            retry_failed: true,
            figures: None,
            ..SweepOptions::default()
        },
    )
    .unwrap();
    assert_eq!(retry.ran.len(), 2);
}

#[test]
fn aggregation_matches_hand_computation() {
    let dir = tempfile::tempdir().unwrap();
    let (out, spec) = fabricated_sweep(dir.path());
    let recs = vec![
        // Point 1.5: two invaded (areas 100, 130), one failed, replicate 3 missing.
        fabricate(&spec, 0, 0, |r| invaded(r, 100.0, 0.2, 20, 100.0, 20.0)),
        fabricate(&spec, 0, 1, |r| invaded(r, 130.0, 0.4, 26, 110.0, 22.0)),
        fabricate(&spec, 0, 2, |r| {
            r.status = Status::Failed;
            r.message = Some("boom".into());
        }),
        // Point 2.0: two invaded, one not invaded (its doubling time counts), replicate 3 missing.
        fabricate(&spec, 1, 0, |r| invaded(r, 50.0, 0.1, 10, 80.0, 20.0)),
        fabricate(&spec, 1, 1, |r| invaded(r, 70.0, 0.3, 14, 90.0, 22.0)),
        fabricate(&spec, 1, 2, |r| {
            r.invaded = false;
            r.doubling_time_min = Some(27.0);
        }),
    ];
    for r in &recs {
        record::write_record(&out, r).unwrap();
    }
    let stats = aggregate(&out).unwrap();
    assert_eq!(stats.len(), 2);
    assert_eq!(stats[0].failed, 1);
    assert_eq!(stats[0].missing, 1);
    assert_eq!(stats[1].missing, 1);
    let rows = points_csv(&out);
    // Area at 1.5: values 100, 130 → mean 115, sd √450 = 21.2132, sem 15.
    let a = row(
        &rows,
        "agarose.concentration",
        "1.5",
        "area_at_invasion_um2",
    );
    close(&a["mean"], 115.0);
    close(&a["sd"], 450f64.sqrt());
    close(&a["sem"], 15.0);
    assert_eq!(a["n"], "2");
    assert_eq!(a["failed"], "1");
    assert_eq!(a["missing"], "1");
    // d_inv at 2.0: 0.1, 0.3 (the run without invasion does not count).
    let d = row(&rows, "agarose.concentration", "2.0", "d_inv");
    close(&d["mean"], 0.2);
    close(&d["sem"], 0.1);
    assert_eq!(d["n"], "2");
    // Doubling time at 2.0 counts all three successful runs: 20, 22, 27 → mean 23, sd √13.
    let t = row(&rows, "agarose.concentration", "2.0", "doubling_time_min");
    close(&t["mean"], 23.0);
    close(&t["sd"], 13f64.sqrt());
    close(&t["sem"], (13f64 / 3.0).sqrt());
    assert_eq!(t["n"], "3");
    // Invaded fraction 2/3 over the three successful runs.
    let f = row(&rows, "agarose.concentration", "2.0", "invaded_fraction");
    close(&f["mean"], 2.0 / 3.0);
    close(&f["sd"], (1f64 / 3.0).sqrt());
    assert_eq!(f["n"], "3");
    // Cells at 1.5: 20, 26 → 23 ± 3.
    let c = row(&rows, "agarose.concentration", "1.5", "cells_at_invasion");
    close(&c["mean"], 23.0);
    close(&c["sem"], 3.0);
}

#[test]
fn adding_points_or_replicates_keeps_ids_and_seeds() {
    let small = SweepSpec::new(
        "s",
        Config::default(),
        vec![
            (
                "agarose.concentration".into(),
                vec![Value::Float(1.5), Value::Float(2.0)],
            ),
            ("surface_friction.alpha".into(), vec![Value::Float(1.0)]),
        ],
        2,
        11,
    );
    let mut big = small.clone();
    big.axes[0].1 = vec![Value::Float(2.5), Value::Float(2.0), Value::Float(1.5)];
    big.axes[1].1.push(Value::Float(0.4));
    big.replicates = 5;
    let bigs: Vec<_> = big.tasks();
    assert_eq!(bigs.len(), 3 * 2 * 5);
    for t in small.tasks() {
        let u = bigs
            .iter()
            .find(|u| u.id == t.id)
            .unwrap_or_else(|| panic!("{} disappeared", t.id));
        assert_eq!(u.seed, t.seed);
        assert_eq!(u.replicate, t.replicate);
        assert_eq!(u.fingerprint, t.fingerprint);
    }
    // A different sweep seed changes every seed.
    let mut reseeded = small.clone();
    reseeded.seed = 12;
    for (a, b) in small.tasks().iter().zip(reseeded.tasks()) {
        assert_ne!(a.seed, b.seed);
    }
    // Pinned: the hash must not change between program or Rust versions.
    assert_eq!(
        microcolony_sweep::hash::run_seed(1, "agarose.concentration=1.5", 0),
        PINNED_SEED
    );
}

const PINNED_SEED: u64 = 1_869_920_426_321_903_969;

#[test]
fn sweep_files_with_variants() {
    let text = r#"
name = "zip"
replicates = 3
seed = 5
[base]
run.max_minutes = 30
[axes]
"agarose.concentration" = [1.5, 2.5]
[[variants]]
label = "soft"
"cell.youngs_modulus_kpa" = 375.0
"surface_friction.k0" = 0.1
[[variants]]
label = "stiff"
"cell.youngs_modulus_kpa" = 750.0
"surface_friction.k0" = 0.1
"dynamics.dt" = 3.814697265625e-6
"#;
    let spec = SweepSpec::from_toml_str(text).unwrap();
    let pts = spec.points();
    assert_eq!(pts.len(), 4);
    assert_eq!(pts[0].variant.as_deref(), Some("soft"));
    assert_eq!(pts[3].variant.as_deref(), Some("stiff"));
    let c = pts[3].config.as_ref().unwrap();
    assert_eq!(c.cell.youngs_modulus_kpa, 750.0);
    assert_eq!(c.agarose.concentration, 2.5);
    assert_eq!(c.surface_friction.k0, 0.1);
    assert_eq!(c.run.max_minutes, 30.0);
    c.validate().unwrap();
    assert_eq!(spec.tasks().len(), 12);
    assert_eq!(
        SweepSpec::from_toml_str(&spec.to_toml_string()).unwrap(),
        spec
    );
    // A key both zipped and an axis is refused with a sentence.
    let bad = text.replace(
        "\"surface_friction.k0\" = 0.1\n\"dynamics",
        "\"agarose.concentration\" = 2.0\n\"dynamics",
    );
    let e = SweepSpec::from_toml_str(&bad).unwrap_err().to_string();
    assert!(e.contains("both an axis"), "{e}");
}

/// A sweep file may start from the literal preset; it survives the round trip and `--preset`
/// must agree with it.
#[test]
fn sweep_files_name_their_preset() {
    use microcolony::config::FrictionScheme;
    use microcolony::Preset;
    let text = "name = \"lit\"\npreset = \"literal\"\n[base]\n\"cell.youngs_modulus_kpa\" = 500.0\n[axes]\n\"agarose.concentration\" = [1.5, 3.0]\n";
    let spec = SweepSpec::from_toml_str(text).unwrap();
    assert_eq!(spec.base.surface_friction.scheme, FrictionScheme::Coulomb);
    assert_eq!(spec.base.cell.youngs_modulus_kpa, 500.0);
    assert_eq!(spec.nearest_preset(), Preset::Literal);
    let back = SweepSpec::from_toml_str(&spec.to_toml_string()).unwrap();
    assert_eq!(back, spec);
    let plain = SweepSpec::from_toml_str(&text.replace("preset = \"literal\"\n", "")).unwrap();
    assert_eq!(
        plain.base.surface_friction.scheme,
        FrictionScheme::Regularized
    );
    let on = SweepSpec::from_toml_str_on(
        Some(Preset::Literal),
        &text.replace("preset = \"literal\"\n", ""),
    )
    .unwrap();
    assert_eq!(on.base, spec.base);
    let e = SweepSpec::from_toml_str_on(Some(Preset::Regularized), text)
        .unwrap_err()
        .to_string();
    assert!(e.contains("disagrees"), "{e}");
    let e = SweepSpec::from_toml_str(&text.replace("literal", "paper"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("regularized, literal"), "{e}");
}
