//! `calibrate` end to end on cheap runs (colonies of about ten cells, stopped at 60 min): the
//! files appear, the best point is one of the evaluated ones, and its uncertainty range
//! contains it.

use microcolony_paper::calibrate::{calibrate, parse_param, parse_target};

#[test]
fn calibration_writes_its_outputs_and_a_consistent_best() {
    let tmp = tempfile::tempdir().unwrap();
    let mut base = microcolony::Config::default();
    base.run.max_minutes = 60.0;
    let targets = vec![
        parse_target("cells=2").unwrap(),
        parse_target("density=0.2").unwrap(),
    ];
    let params = vec![parse_param("surface_friction.k0=0.3:1.0").unwrap()];
    let cal = calibrate(&base, &targets, &params, 3, 2, 1, tmp.path(), 2, false).unwrap();
    assert!(
        cal.points.len() >= 4,
        "coarse and refined points: {}",
        cal.points.len()
    );
    assert!(cal
        .points
        .iter()
        .all(|p| p.objective.is_finite() && p.runs == 2));
    let best = cal
        .points
        .iter()
        .map(|p| p.objective)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(cal.best.objective, best);
    let (b, lo, hi) = cal.uncertainty[0];
    assert!(lo <= b && b <= hi && (0.3..=1.0).contains(&b));
    for f in [
        "calibration.json",
        "calibration.md",
        "landscape.png",
        "landscape.svg",
    ] {
        assert!(tmp.path().join(f).exists(), "{f}");
    }
    let md = std::fs::read_to_string(tmp.path().join("calibration.md")).unwrap();
    assert!(md.contains("surface_friction.k0") && md.contains("compatible range"));
}
