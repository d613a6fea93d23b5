//! The paper's experiments on the sweep engine: the built-in sets, the `reproduce` plan, the
//! figures (from real runs and from fabricated records), the loading of a sweep by name or file.

#[path = "../../sweep/tests/common/mod.rs"]
mod common;

use common::*;
use microcolony_paper::{builtin, BUILTIN_NAMES};
use microcolony_sweep::record;
use microcolony_sweep::{run_sweep_with, SweepOptions, SweepSpec};

/// Sweep options that draw the paper's figures, as `microcolony sweep` does.
fn with_figures(jobs: usize) -> SweepOptions {
    SweepOptions {
        jobs,
        figures: Some(microcolony_paper::figures::draw_all),
        ..SweepOptions::default()
    }
}

#[test]
fn figures_draw_from_fabricated_records() {
    let dir = tempfile::tempdir().unwrap();
    let (out, spec) = fabricated_sweep(dir.path());
    let recs = vec![
        fabricate(&spec, 0, 0, |r| invaded(r, 100.0, 0.2, 20, 100.0, 20.0)),
        fabricate(&spec, 0, 1, |r| invaded(r, 130.0, 0.4, 26, 110.0, 22.0)),
        fabricate(&spec, 1, 0, |r| invaded(r, 50.0, 0.1, 10, 80.0, 20.0)),
        fabricate(&spec, 1, 1, |r| {
            r.invaded = false;
            r.doubling_time_min = Some(27.0);
        }),
    ];
    for r in &recs {
        record::write_record(&out, r).unwrap();
    }
    microcolony_sweep::aggregate(&out).unwrap();
    microcolony_paper::figures::draw_all(&out).unwrap();
    assert!(
        out.join("figures/fab-measures.png")
            .metadata()
            .unwrap()
            .len()
            > 1000
    );
}

#[test]
fn builtin_sets_parse_validate_and_print_round_trip() {
    for name in BUILTIN_NAMES {
        let spec = builtin(name).unwrap();
        spec.check().unwrap();
        for t in spec.tasks() {
            let c = t
                .config
                .unwrap_or_else(|e| panic!("{name}: point of {} invalid: {e}", t.id));
            c.validate()
                .unwrap_or_else(|e| panic!("{name}: {} does not validate: {e}", t.id));
        }
        let text = spec.to_toml_string();
        let back = SweepSpec::from_toml_str(&text)
            .unwrap_or_else(|e| panic!("{name}: printed file does not parse: {e:#}\n{text}"));
        assert_eq!(back, spec, "{name}: round trip\n{text}");
        let ids: Vec<_> = spec.tasks().into_iter().map(|t| t.id).collect();
        let ids_back: Vec<_> = back.tasks().into_iter().map(|t| t.id).collect();
        assert_eq!(ids, ids_back);
    }
    let fig3 = builtin("fig3").unwrap();
    assert_eq!(fig3.replicates, 50);
    assert_eq!(fig3.points().len(), 2);
    let fig4 = builtin("fig4").unwrap();
    assert_eq!(fig4.points().len(), 12);
    assert!(builtin("fig9").unwrap_err().to_string().contains("fig4"));
}

#[test]
fn quick_plan_is_small_and_valid() {
    let opts = microcolony_paper::reproduce::ReproduceOptions {
        replicates: None,
        quick: true,
        out: "unused".into(),
        jobs: 1,
        preset: microcolony::Preset::Regularized,
        set: vec!["surface_friction.scheme=explicit".into()],
        only: vec![],
        progress: false,
        retry_failed: false,
        rerun_changed: false,
    };
    let plan = microcolony_paper::reproduce::plan(&opts).unwrap();
    assert_eq!(plan.len(), 5);
    let runs: usize = plan.iter().map(|s| s.run_count()).sum();
    assert!(runs <= 120, "{runs} runs");
    for s in &plan {
        assert!(s.base.run.max_cells <= 300);
        assert!(s.base.run.max_minutes <= 200.0);
        for t in s.tasks() {
            let c = t.config.unwrap();
            // --set reaches every set, except where a set pins the key itself (Stokes rows).
            if !t.id.contains("sfstokes") {
                assert_eq!(
                    record::name(&c.surface_friction.scheme),
                    "explicit",
                    "{}",
                    t.id
                );
            }
        }
    }
    let mut bad = opts.clone();
    bad.only = vec!["fig7".into()];
    assert!(microcolony_paper::reproduce::plan(&bad)
        .unwrap_err()
        .to_string()
        .contains("fig4"));
}

#[test]
fn paper_figures_are_drawn_for_fig3_and_fig2() {
    let dir = tempfile::tempdir().unwrap();
    let mut fig3 = builtin("fig3").unwrap();
    fig3.replicates = 2;
    fig3.base.run.max_minutes = 60.0;
    fig3.base.run.max_cells = 16;
    let out3 = dir.path().join("fig3");
    let s = run_sweep_with(&fig3, &out3, &with_figures(2)).unwrap();
    assert!(s.failed.is_empty(), "{:?}", s.failed);
    assert!(out3.join("figures/fig3.png").exists());
    assert!(out3.join("figures/fig3.svg").exists());
    for t in fig3.tasks() {
        let r = record::read_record(&record::record_path(&out3, &t.id)).unwrap();
        if r.invaded {
            assert!(r.distance_from_contact_um.is_some());
        }
    }
    let rows = points_csv(&out3);
    assert!(rows
        .iter()
        .any(|r| r["measure"] == "distance_from_contact_um"));

    let mut fig2 = builtin("fig2").unwrap();
    fig2.replicates = 1;
    fig2.axes[0].1.truncate(2);
    fig2.base.run.max_cells = 6;
    fig2.base.run.max_minutes = 90.0;
    let out2 = dir.path().join("fig2");
    let s = run_sweep_with(&fig2, &out2, &with_figures(2)).unwrap();
    assert!(s.failed.is_empty(), "{:?}", s.failed);
    assert!(out2.join("figures/fig2.png").exists());
    for t in fig2.tasks() {
        let r = record::read_record(&record::record_path(&out2, &t.id)).unwrap();
        // Continued past invasion: the series runs beyond t_inv.
        if let Some(ti) = r.t_inv_min {
            assert!(r.series.time_min.last().unwrap() > &ti);
        }
        assert!(r.doubling_time_min.is_some(), "{:?}", r.fit);
    }
}

#[test]
fn load_spec_errors_tell_the_user_what_to_do() {
    use microcolony_paper::load_spec;
    let e = load_spec("no-such-file.toml", None, &[], None, None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("built-in") && e.contains("fig4"), "{e}");
    let e = load_spec("fig4", None, &["seed=3".into()], None, None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("--seed"), "{e}");
    let e = load_spec("fig4", None, &["cell.nonsense=3".into()], None, None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("cell.nonsense"), "{e}");
    let s = load_spec(
        "FIGA1",
        None,
        &["surface_friction.scheme=explicit".into()],
        Some(3),
        Some(9),
    )
    .unwrap();
    assert_eq!(s.name, "figA1");
    assert_eq!(s.replicates, 3);
    assert_eq!(s.seed, 9);
}
