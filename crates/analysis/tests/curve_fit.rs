//! The two-segment fit on synthetic curves with known truth.

use microcolony_analysis::curve::{fit_curve, read_curve_csv, FitOptions};
use microcolony_analysis::{fit_series, AnalysisError};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// Area series `A0 exp(hinge)` at t = 0, dt, 2dt, ... with multiplicative
/// Gaussian noise `(1 + eps)`, `eps ~ N(0, noise)`.
fn series(
    n: usize,
    dt: f64,
    tc: f64,
    pre: f64,
    post: f64,
    noise: f64,
    seed: u64,
) -> (Vec<f64>, Vec<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let nd = Normal::new(0.0, noise.max(1e-300)).unwrap();
    let t: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
    let a = t
        .iter()
        .map(|&t| {
            let y = if t <= tc {
                pre * (t - tc)
            } else {
                post * (t - tc)
            };
            let eps = if noise > 0.0 {
                nd.sample(&mut rng)
            } else {
                0.0
            };
            200.0 * y.exp() * (1.0 + eps)
        })
        .collect();
    (t, a)
}

#[test]
fn exact_curve_recovered_to_1e6() {
    for &(n, tc, pre, post) in &[
        (40, 17.37, 0.035, 0.01),
        (25, 12.0, 0.05, 0.02),
        (60, 31.9, 0.02, -0.005),
    ] {
        let (t, a) = series(n, 1.0, tc, pre, post, 0.0, 0);
        let f = fit_series(&t, &a, 0, 1).unwrap();
        assert!(
            (f.invasion_time - tc).abs() < 1e-6,
            "tc {} vs {tc}",
            f.invasion_time
        );
        assert!(
            (f.pre_rate - pre).abs() < 1e-6,
            "pre {} vs {pre}",
            f.pre_rate
        );
        assert!(
            (f.post_rate - post).abs() < 1e-6,
            "post {} vs {post}",
            f.post_rate
        );
        assert!((f.doubling_time - std::f64::consts::LN_2 / pre).abs() < 1e-4);
        assert!(f.residual_rms < 1e-9);
        assert_eq!(f.n_points, n);
        assert_eq!((f.ci_low, f.ci_high, f.bootstrap_samples), (None, None, 0));
    }
}

#[test]
fn minimum_length_and_edge_crossovers() {
    // 8 points, kink at the 4th sample: the smallest accepted problem.
    let (t, a) = series(8, 1.0, 3.0, 0.1, 0.02, 0.0, 0);
    let f = fit_series(&t, &a, 0, 1).unwrap();
    assert!((f.invasion_time - 3.0).abs() < 1e-6, "{f:?}");
    let (t, a) = series(7, 1.0, 3.0, 0.1, 0.02, 0.0, 0);
    let e = fit_series(&t, &a, 0, 1).unwrap_err();
    assert!(matches!(e, AnalysisError::TooFewPoints { n: 7, .. }), "{e}");
}

proptest! {
    #![proptest_config(Config {
        cases: 64,
        rng_seed: RngSeed::Fixed(20140101),
        failure_persistence: None,
        ..Config::default()
    })]

    /// At up to 2 % area noise, 120-200 frames one interval apart (2-3 h at
    /// one frame a minute), crossover in the middle 35-65 %, pre-rates
    /// 0.03-0.05 per interval and post-rates 35-60 % of that: crossover within
    /// 2 intervals, both slopes within 10 %. (The post-slope tolerance is then
    /// about 4 standard errors; with fewer points after the crossover a 10 %
    /// slope tolerance is not reachable at 2 % noise.)
    #[test]
    fn noisy_curves_recovered(
        seed in 0u64..1_000_000,
        n in 120usize..=200,
        frac in 0.35f64..0.65,
        pre in 0.03f64..0.05,
        ratio in 0.35f64..0.6,
        noise in 0.0f64..0.02,
        dt in prop_oneof![Just(1.0f64), Just(0.5), Just(2.0)],
    ) {
        let tc = frac * (n - 1) as f64 * dt;
        let (pre, post) = (pre / dt, ratio * pre / dt);
        let (t, a) = series(n, dt, tc, pre, post, noise, seed);
        let f = fit_series(&t, &a, 0, 1).unwrap();
        prop_assert!((f.invasion_time - tc).abs() <= 2.0 * dt, "tc {} vs {tc}", f.invasion_time);
        prop_assert!((f.pre_rate - pre).abs() <= 0.1 * pre, "pre {} vs {pre}", f.pre_rate);
        prop_assert!((f.post_rate - post).abs() <= 0.1 * post, "post {} vs {post}", f.post_rate);
        prop_assert!(f.residual_rms < 2.0 * noise + 1e-9);
    }
}

/// Coverage and width of the 95 % bootstrap interval over 50 seeds.
fn coverage(noise: f64) -> (usize, f64) {
    let (tc, pre, post) = (40.3, 0.035, 0.012);
    let mut hits = 0;
    let mut width = 0.0;
    for seed in 0..50u64 {
        let (t, a) = series(80, 1.0, tc, pre, post, noise, 7000 + seed);
        let f = fit_curve(
            &t,
            &a,
            &FitOptions {
                bootstrap: 200,
                seed,
            },
        )
        .unwrap();
        let (lo, hi) = (f.ci_low.unwrap(), f.ci_high.unwrap());
        assert!(lo <= f.invasion_time + 1e-9 && f.invasion_time <= hi + 1e-9 || hi - lo < 1.0);
        if lo <= tc && tc <= hi {
            hits += 1;
        }
        width += (hi - lo) / 50.0;
    }
    (hits, width)
}

#[test]
fn bootstrap_interval_covers_and_narrows() {
    let (hits_hi, w_hi) = coverage(0.02);
    let (hits_lo, w_lo) = coverage(0.005);
    println!("bootstrap 95% CI: noise 2%: {hits_hi}/50 cover, mean width {w_hi:.2} min; noise 0.5%: {hits_lo}/50, width {w_lo:.2} min");
    assert!(
        hits_hi >= 40,
        "2 % noise: only {hits_hi}/50 intervals hold the truth"
    );
    assert!(
        hits_lo >= 40,
        "0.5 % noise: only {hits_lo}/50 intervals hold the truth"
    );
    assert!(w_lo < 0.5 * w_hi, "width {w_lo} at 0.5 % vs {w_hi} at 2 %");
}

#[test]
fn bootstrap_is_reproducible() {
    let (t, a) = series(50, 1.0, 22.2, 0.04, 0.01, 0.02, 3);
    let f1 = fit_series(&t, &a, 100, 9).unwrap();
    let f2 = fit_series(&t, &a, 100, 9).unwrap();
    let f3 = fit_series(&t, &a, 100, 10).unwrap();
    assert_eq!(f1, f2);
    assert_ne!(f1.ci_low, f3.ci_low);
    assert_eq!(f1.bootstrap_samples, 100);
}

/// Recovered against true values, printed for the README (run with --nocapture).
#[test]
fn recovered_vs_true_table() {
    println!("| case | true t_c | fit t_c | 95 % CI | true pre | fit pre | true post | fit post |");
    println!("|---|---|---|---|---|---|---|---|");
    for (i, &(noise, tc, pre, post)) in [
        (0.0, 30.4, 0.035, 0.010),
        (0.005, 30.4, 0.035, 0.010),
        (0.01, 45.7, 0.030, 0.015),
        (0.02, 45.7, 0.030, 0.015),
        (0.02, 25.0, 0.045, 0.020),
    ]
    .iter()
    .enumerate()
    {
        let (t, a) = series(80, 1.0, tc, pre, post, noise, 42 + i as u64);
        let f = fit_series(&t, &a, 200, 1).unwrap();
        println!(
            "| {:.1} % noise | {tc} | {:.2} | {:.2}-{:.2} | {pre} | {:.4} | {post} | {:.4} |",
            noise * 100.0,
            f.invasion_time,
            f.ci_low.unwrap(),
            f.ci_high.unwrap(),
            f.pre_rate,
            f.post_rate
        );
        assert!((f.invasion_time - tc).abs() <= 2.0);
    }
}

fn write(dir: &tempfile::TempDir, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.path().join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn good_csv() -> String {
    let (t, a) = series(30, 1.0, 14.5, 0.04, 0.01, 0.0, 0);
    let mut s = String::from("frame,time_min,area_um2\n");
    for (i, (t, a)) in t.iter().zip(&a).enumerate() {
        s += &format!("{i},{t},{a}\n");
    }
    s
}

#[test]
fn csv_default_and_named_columns() {
    let d = tempfile::tempdir().unwrap();
    let p = write(&d, "c.csv", &good_csv());
    let c = read_curve_csv(&p, None, None).unwrap();
    assert_eq!(
        (c.time_col.as_str(), c.area_col.as_str()),
        ("time_min", "area_um2")
    );
    assert_eq!(c.times.len(), 30);
    let f = fit_series(&c.times, &c.areas, 0, 1).unwrap();
    assert!((f.invasion_time - 14.5).abs() < 1e-6);
    // Naming a column explicitly: "frame" as the time gives the same series here.
    let c2 = read_curve_csv(&p, Some("frame"), Some("area_um2")).unwrap();
    assert_eq!(c2.times, c.times);
    let e = read_curve_csv(&p, Some("nope"), None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("nope") && e.contains("--time-col"), "{e}");
    let p = write(&d, "noarea.csv", "t,size\n1,2\n");
    let e = read_curve_csv(&p, None, None).unwrap_err().to_string();
    assert!(
        e.contains("no area column") && e.contains("--area-col"),
        "{e}"
    );
}

/// Replace data row `row` (1-based) of the good CSV.
fn with_row(row: usize, line: &str) -> String {
    let mut lines: Vec<String> = good_csv().lines().map(str::to_string).collect();
    lines[row] = line.to_string();
    lines.join("\n") + "\n"
}

#[test]
fn csv_errors_name_the_row() {
    let d = tempfile::tempdir().unwrap();
    let cases = [
        (with_row(5, "4,4,0"), "data row 5", "must be > 0"),
        (with_row(7, "6,6,-3.5"), "data row 7", "must be > 0"),
        (with_row(9, "8,3,100"), "data row 9", "sort the rows"),
        (with_row(12, "11,10,100"), "data row 12", "repeats"),
        (with_row(3, "2,2,NaN"), "data row 3", "not a finite number"),
        (with_row(4, "3,abc,100"), "data row 4", "not a number"),
        (
            "time,area\n1,1\n2,2\n3,3\n".to_string(),
            "only 3 data points",
            "at least 8",
        ),
    ];
    for (i, (text, row, hint)) in cases.iter().enumerate() {
        let name = format!("bad{i}.csv");
        let p = write(&d, &name, text);
        let e = read_curve_csv(&p, None, None).unwrap_err().to_string();
        assert!(
            e.contains(row) && e.contains(hint) && e.contains(&name),
            "case {i}: {e}"
        );
    }
}

#[test]
fn series_validation() {
    let t: Vec<f64> = (0..10).map(f64::from).collect();
    let mut a = vec![1.0; 10];
    a[3] = f64::NAN;
    let e = fit_series(&t, &a, 0, 1).unwrap_err().to_string();
    assert!(e.contains("data row 4"), "{e}");
    let e = fit_series(&t, &a[..9], 0, 1).unwrap_err().to_string();
    assert!(e.contains("10 times but 9 areas"), "{e}");
}
