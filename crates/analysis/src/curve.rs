//! Two-segment fit of a growth curve, the core measurement of the paper's
//! experiments: ln(area) against time is a straight line while the colony is a
//! monolayer and bends to a shallower line once cells invade the space under
//! their neighbours. The crossover of the two lines is the invasion time; the
//! first slope gives the doubling time.
//!
//! The model is a *continuous* hinge, `y = a + b1 (t - tc)` for `t <= tc` and
//! `y = a + b2 (t - tc)` for `t > tc`, because the area itself is continuous at
//! invasion. For a fixed `tc` the model is linear in `(a, b1, b2)`, so the fit
//! is exhaustive over `tc`: every data time with at least [`MIN_SIDE`] points
//! strictly on each side is tried, and the best candidates are refined
//! continuously by golden-section search over the neighbouring sample
//! intervals. The uncertainty of `tc` comes from a residual bootstrap.

use std::path::{Path, PathBuf};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::error::AnalysisError;

/// Fewest points accepted: 3 on each side of the crossover, the crossover and
/// one more so that the residual has degrees of freedom left.
pub const MIN_POINTS: usize = 8;
/// Fewest points strictly on each side of a crossover.
pub const MIN_SIDE: usize = 3;
/// Default number of bootstrap resamples.
pub const DEFAULT_BOOTSTRAP: usize = 200;
/// Default bootstrap seed.
pub const DEFAULT_SEED: u64 = 1;
/// The ΔBIC from which the two-segment model counts as a break (10: "very strong" evidence on
/// the scale of Kass & Raftery 1995; decision 0024).
pub const BREAK_MIN_DELTA_BIC: f64 = 10.0;
/// The residual floor of the model comparison (relative area, RMS): below it two fits are
/// equally good (a noise-free exponential would otherwise compare rounding errors).
pub const RESIDUAL_FLOOR: f64 = 1e-4;

/// Result of the two-segment fit. Times and rates are in the unit of the input
/// times (rates per time unit).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CurveFit {
    /// Crossover of the two segments (the invasion time).
    pub invasion_time: f64,
    /// Slope of ln(area) before the crossover (exponential growth rate).
    pub pre_rate: f64,
    /// Slope of ln(area) after the crossover.
    pub post_rate: f64,
    /// `ln 2 / pre_rate` (negative or infinite if the colony did not grow).
    pub doubling_time: f64,
    /// Fitted ln(area) at the crossover (the hinge height; needed to draw the fit).
    pub ln_area_at_invasion: f64,
    /// Root-mean-square residual of ln(area), i.e. the typical relative area error.
    pub residual_rms: f64,
    /// Number of points fitted.
    pub n_points: usize,
    /// Lower end of the 95 % bootstrap percentile interval of the invasion time
    /// (`None` without bootstrap).
    pub ci_low: Option<f64>,
    /// Upper end of that interval.
    pub ci_high: Option<f64>,
    /// Number of bootstrap resamples used (0: no interval).
    pub bootstrap_samples: usize,
    /// Whether the data show a break: the two-segment model beats one straight line through
    /// ln(area) by the Bayesian information criterion, ΔBIC = BIC(line) − BIC(two segments)
    /// ≥ [`BREAK_MIN_DELTA_BIC`] (decision 0024). Without it `invasion_time` is only where
    /// the best hinge happens to sit, not a transition.
    #[serde(default)]
    pub break_found: bool,
    /// ΔBIC = BIC(one line) − BIC(two segments), BIC = n·ln(RSS/n) + k·ln n, k = 2 and 4.
    #[serde(default)]
    pub delta_bic: f64,
    /// Slope of one straight line through all of ln(area) (per time unit), and `ln 2` over it:
    /// the doubling time to use when there is no break.
    #[serde(default)]
    pub line_rate: f64,
    #[serde(default)]
    pub line_doubling_time: f64,
    /// Whether the area grows: both the one-line slope and the slope before the crossover
    /// are positive. A constant or shrinking area has no doubling time.
    #[serde(default)]
    pub growing: bool,
}

impl CurveFit {
    /// Fitted ln(area) at time `t`.
    pub fn predict_ln_area(&self, t: f64) -> f64 {
        let d = t - self.invasion_time;
        let b = if d <= 0.0 {
            self.pre_rate
        } else {
            self.post_rate
        };
        self.ln_area_at_invasion + b * d
    }
}

/// Options of [`fit_curve`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitOptions {
    /// Bootstrap resamples for the interval of the invasion time (0: none).
    pub bootstrap: usize,
    /// Seed of the bootstrap's ChaCha8 generator, so results are reproducible.
    pub seed: u64,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            bootstrap: DEFAULT_BOOTSTRAP,
            seed: DEFAULT_SEED,
        }
    }
}

/// Check that a series can be fitted; rows in errors are 1-based data rows.
pub fn validate_series(times: &[f64], areas: &[f64]) -> Result<(), AnalysisError> {
    if times.len() != areas.len() {
        return Err(AnalysisError::LengthMismatch {
            times: times.len(),
            areas: areas.len(),
        });
    }
    for (i, (&t, &a)) in times.iter().zip(areas).enumerate() {
        let row = i + 1;
        if !t.is_finite() {
            return Err(AnalysisError::NotFinite {
                row,
                column: "time",
                value: t,
            });
        }
        if !a.is_finite() {
            return Err(AnalysisError::NotFinite {
                row,
                column: "area",
                value: a,
            });
        }
        if a <= 0.0 {
            return Err(AnalysisError::NonPositiveArea { row, value: a });
        }
        if i > 0 {
            let prev = times[i - 1];
            if t == prev {
                return Err(AnalysisError::DuplicateTime { row, time: t });
            }
            if t < prev {
                return Err(AnalysisError::UnsortedTime {
                    row,
                    time: t,
                    previous: prev,
                });
            }
        }
    }
    if times.len() < MIN_POINTS {
        return Err(AnalysisError::TooFewPoints {
            n: times.len(),
            min: MIN_POINTS,
        });
    }
    Ok(())
}

/// Least-squares hinge for data `(t, y)`, without validation or bootstrap.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hinge {
    /// Crossover time.
    pub tc: f64,
    /// Height at the crossover.
    pub a: f64,
    /// Slope before.
    pub b1: f64,
    /// Slope after.
    pub b2: f64,
    /// Residual sum of squares.
    pub rss: f64,
}

impl Hinge {
    fn predict(&self, t: f64) -> f64 {
        let d = t - self.tc;
        self.a + if d <= 0.0 { self.b1 * d } else { self.b2 * d }
    }
}

/// Best hinge for a fixed crossover: solve the 3x3 normal equations of the
/// basis `(1, min(t-tc,0), max(t-tc,0))`, then the residual directly (more
/// accurate near zero than the normal-equation shortcut).
fn hinge_at(t: &[f64], y: &[f64], tc: f64) -> Hinge {
    let mut m = [[0.0f64; 3]; 3];
    let mut r = [0.0f64; 3];
    for (&ti, &yi) in t.iter().zip(y) {
        let d = ti - tc;
        let x = [1.0, d.min(0.0), d.max(0.0)];
        for i in 0..3 {
            r[i] += x[i] * yi;
            for j in 0..3 {
                m[i][j] += x[i] * x[j];
            }
        }
    }
    let [a, b1, b2] = solve3(m, r);
    let mut h = Hinge {
        tc,
        a,
        b1,
        b2,
        rss: 0.0,
    };
    h.rss = t
        .iter()
        .zip(y)
        .map(|(&ti, &yi)| (yi - h.predict(ti)).powi(2))
        .sum();
    h
}

/// Gaussian elimination with partial pivoting; the hinge basis is full rank
/// whenever both sides hold distinct times, which the caller guarantees.
fn solve3(mut m: [[f64; 3]; 3], mut r: [f64; 3]) -> [f64; 3] {
    for col in 0..3 {
        let piv = (col..3)
            .max_by(|&i, &j| m[i][col].abs().total_cmp(&m[j][col].abs()))
            .unwrap_or(col);
        m.swap(col, piv);
        r.swap(col, piv);
        let p = m[col][col];
        if p == 0.0 {
            continue;
        }
        for row in col + 1..3 {
            let f = m[row][col] / p;
            let pivot_row = m[col];
            for (dst, src) in m[row].iter_mut().zip(pivot_row).skip(col) {
                *dst -= f * src;
            }
            r[row] -= f * r[col];
        }
    }
    let mut x = [0.0; 3];
    for i in (0..3).rev() {
        let s: f64 = (i + 1..3).map(|k| m[i][k] * x[k]).sum();
        x[i] = if m[i][i] == 0.0 {
            0.0
        } else {
            (r[i] - s) / m[i][i]
        };
    }
    x
}

/// Golden-section minimisation of the hinge residual over `tc` in `[lo, hi]`.
fn golden(t: &[f64], y: &[f64], lo: f64, hi: f64) -> Hinge {
    const INV_PHI: f64 = 0.618_033_988_749_894_9;
    let tol = 1e-12 * (t[t.len() - 1] - t[0]).abs().max(1e-300);
    let (mut a, mut b) = (lo, hi);
    let mut c = b - INV_PHI * (b - a);
    let mut d = a + INV_PHI * (b - a);
    let mut fc = hinge_at(t, y, c);
    let mut fd = hinge_at(t, y, d);
    let mut best = if fc.rss <= fd.rss { fc } else { fd };
    for _ in 0..200 {
        if (b - a).abs() <= tol {
            break;
        }
        if fc.rss <= fd.rss {
            b = d;
            d = c;
            fd = fc;
            c = b - INV_PHI * (b - a);
            fc = hinge_at(t, y, c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + INV_PHI * (b - a);
            fd = hinge_at(t, y, d);
        }
        for h in [fc, fd] {
            if h.rss < best.rss {
                best = h;
            }
        }
    }
    best
}

/// Exhaustive continuous hinge fit. `t` must be strictly increasing with at
/// least [`MIN_POINTS`] entries (see [`validate_series`]).
pub fn fit_hinge(t: &[f64], y: &[f64]) -> Hinge {
    let n = t.len();
    assert!(n >= MIN_POINTS && y.len() == n, "validate the series first");
    let (kmin, kmax) = (MIN_SIDE, n - 1 - MIN_SIDE);
    // Grid over data times, keeping the two best candidates.
    let mut ranked: Vec<(f64, usize)> = (kmin..=kmax)
        .map(|k| (hinge_at(t, y, t[k]).rss, k))
        .collect();
    ranked.sort_by(|p, q| p.0.total_cmp(&q.0));
    let mut best = hinge_at(t, y, t[ranked[0].1]);
    for &(_, k) in ranked.iter().take(2) {
        // Refine within the sample intervals on either side of the candidate,
        // clipped to the range where each side keeps MIN_SIDE points.
        for (lo, hi) in [(k.saturating_sub(1), k), (k, k + 1)] {
            if lo < kmin || hi > kmax || lo == hi {
                continue;
            }
            let h = golden(t, y, t[lo], t[hi]);
            if h.rss < best.rss {
                best = h;
            }
        }
    }
    best
}

/// Linear-interpolated percentile of sorted data, `p` in [0, 1].
fn percentile(sorted: &[f64], p: f64) -> f64 {
    let x = p * (sorted.len() - 1) as f64;
    let i = x.floor() as usize;
    let j = (i + 1).min(sorted.len() - 1);
    sorted[i] + (x - i as f64) * (sorted[j] - sorted[i])
}

/// Fit the two-segment model to `ln(areas)` against `times`, with a residual
/// bootstrap interval for the invasion time.
///
/// The bootstrap keeps the fitted curve, resamples its residuals (inflated by
/// `sqrt(n / (n - 4))` for the four fitted parameters) with replacement, refits
/// and takes the 2.5 % and 97.5 % percentiles of the refitted crossovers.
pub fn fit_curve(
    times: &[f64],
    areas: &[f64],
    opts: &FitOptions,
) -> Result<CurveFit, AnalysisError> {
    validate_series(times, areas)?;
    let n = times.len();
    let y: Vec<f64> = areas.iter().map(|a| a.ln()).collect();
    let best = fit_hinge(times, &y);
    let fitted: Vec<f64> = times.iter().map(|&t| best.predict(t)).collect();
    let inflate = (n as f64 / (n - 4) as f64).sqrt();
    let resid: Vec<f64> = y
        .iter()
        .zip(&fitted)
        .map(|(yi, fi)| (yi - fi) * inflate)
        .collect();

    let (ci_low, ci_high) = if opts.bootstrap > 0 {
        let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
        let mut ystar = vec![0.0; n];
        let mut tcs: Vec<f64> = (0..opts.bootstrap)
            .map(|_| {
                for (ys, f) in ystar.iter_mut().zip(&fitted) {
                    *ys = f + resid[rng.gen_range(0..n)];
                }
                fit_hinge(times, &ystar).tc
            })
            .collect();
        tcs.sort_by(f64::total_cmp);
        (Some(percentile(&tcs, 0.025)), Some(percentile(&tcs, 0.975)))
    } else {
        (None, None)
    };

    let (line_rate, line_rss) = straight_line(times, &y);
    let floor = n as f64 * RESIDUAL_FLOOR * RESIDUAL_FLOOR;
    let bic = |rss: f64, k: f64| n as f64 * (rss.max(floor) / n as f64).ln() + k * (n as f64).ln();
    let delta_bic = bic(line_rss, 2.0) - bic(best.rss, 4.0);
    Ok(CurveFit {
        break_found: delta_bic >= BREAK_MIN_DELTA_BIC,
        delta_bic,
        line_rate,
        line_doubling_time: std::f64::consts::LN_2 / line_rate,
        growing: line_rate > 0.0 && best.b1 > 0.0,
        invasion_time: best.tc,
        pre_rate: best.b1,
        post_rate: best.b2,
        doubling_time: std::f64::consts::LN_2 / best.b1,
        ln_area_at_invasion: best.a,
        residual_rms: (best.rss / n as f64).sqrt(),
        n_points: n,
        ci_low,
        ci_high,
        bootstrap_samples: opts.bootstrap,
    })
}

/// Least-squares line through (t, y): its slope and residual sum of squares.
fn straight_line(t: &[f64], y: &[f64]) -> (f64, f64) {
    let n = t.len() as f64;
    let mt = t.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let sxx: f64 = t.iter().map(|x| (x - mt).powi(2)).sum();
    let sxy: f64 = t.iter().zip(y).map(|(x, v)| (x - mt) * (v - my)).sum();
    let b = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    let rss = t
        .iter()
        .zip(y)
        .map(|(x, v)| (v - my - b * (x - mt)).powi(2))
        .sum();
    (b, rss)
}

impl CurveFit {
    /// Refuses a fit of an area that does not grow (constant or shrinking): it has no doubling
    /// time, and its crossover means nothing.
    pub fn require_growth(&self) -> Result<(), AnalysisError> {
        if self.growing {
            Ok(())
        } else {
            Err(AnalysisError::NotGrowing {
                line_rate: self.line_rate,
                pre_rate: self.pre_rate,
            })
        }
    }

    /// One sentence on the fit: the break and the doubling time before it, or "no break" and
    /// the doubling time of one line. `unit` is the time unit.
    pub fn describe(&self, unit: &str) -> String {
        if self.break_found {
            format!(
                "break at {:.1} {unit} (two segments beat one line: ΔBIC = {:.1} ≥ {BREAK_MIN_DELTA_BIC}), doubling time {:.1} {unit} before it",
                self.invasion_time, self.delta_bic, self.doubling_time
            )
        } else {
            format!(
                "no break (one line fits as well: ΔBIC = {:.1} < {BREAK_MIN_DELTA_BIC}), doubling time {:.1} {unit} from one line",
                self.delta_bic, self.line_doubling_time
            )
        }
    }
}

/// Convenience for simulated series: fit with `bootstrap` resamples and `seed`.
pub fn fit_series(
    times: &[f64],
    areas: &[f64],
    bootstrap: usize,
    seed: u64,
) -> Result<CurveFit, AnalysisError> {
    fit_curve(times, areas, &FitOptions { bootstrap, seed })
}

/// The growth fit of a simulated series ([`fit_growth`]), times in minutes: the two-segment fit
/// of ln(area) against time, or its straight-line fallback. Stored in sweep run records.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GrowthFit {
    /// "two_segment" (the paper's fit) or "single_line" (fallback: a straight line through
    /// ln(area) before invasion, used when the two-segment fit is impossible).
    pub method: String,
    pub doubling_time_min: f64,
    /// Growth rate of ln(area) before the crossover (1/min).
    pub pre_rate_per_min: f64,
    /// Two-segment fit only: the crossover (the "invasion time" of the area curve) and the
    /// slope after it.
    pub crossover_min: Option<f64>,
    pub post_rate_per_min: Option<f64>,
    pub ln_area_at_crossover: Option<f64>,
    pub points: usize,
    /// Why the straight-line fit was used.
    pub note: Option<String>,
}

/// Least-squares line through (t, ln a): (slope, points).
fn line_rate(t: &[f64], a: &[f64]) -> Option<(f64, usize)> {
    let pts: Vec<(f64, f64)> = t
        .iter()
        .zip(a)
        .filter(|(t, a)| t.is_finite() && a.is_finite() && **a > 0.0)
        .map(|(&t, &a)| (t, a.ln()))
        .collect();
    let n = pts.len();
    if n < 3 {
        return None;
    }
    let mt = pts.iter().map(|p| p.0).sum::<f64>() / n as f64;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n as f64;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mt).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mt) * (p.1 - my)).sum();
    if sxx <= 0.0 {
        return None;
    }
    Some((sxy / sxx, n))
}

/// Samples after invasion needed before the two-segment fit is used: the paper's fit finds the
/// bend of ln(area) at invasion, so it needs the curve after it; a series that stops at invasion
/// has no bend, and the fit then puts its crossover anywhere (doubling times of 10^9 min were seen).
pub const MIN_POST_INVASION_SAMPLES: usize = 4;

/// The doubling time of a series. With at least [`MIN_POST_INVASION_SAMPLES`] samples after the
/// invasion: the paper's two-segment fit of ln(area) ([`fit_series`], no bootstrap), doubling time
/// ln 2 / pre-invasion slope. Otherwise (the run stopped at invasion, or never invaded), or when
/// that fit fails: a straight line through ln(area) up to the invasion (the whole series when
/// there was none). This is the growth fit of every sweep record; times in minutes, areas in µm².
pub fn fit_growth(
    time_min: &[f64],
    area_um2: &[f64],
    t_inv: Option<f64>,
    seed: u64,
) -> (Option<GrowthFit>, Option<String>) {
    let post = match t_inv {
        Some(t) => time_min.iter().filter(|&&x| x > t).count(),
        None => 0,
    };
    let two = if post >= MIN_POST_INVASION_SAMPLES {
        fit_series(time_min, area_um2, 0, seed).map_err(|e| e.to_string())
    } else {
        Err(format!(
            "{post} sample(s) after invasion (the two-segment fit needs {MIN_POST_INVASION_SAMPLES}): straight-line fit up to invasion"
        ))
    };
    let reason;
    match two {
        Ok(f) if f.doubling_time.is_finite() && f.doubling_time > 0.0 => {
            return (
                Some(GrowthFit {
                    method: "two_segment".into(),
                    doubling_time_min: f.doubling_time,
                    pre_rate_per_min: f.pre_rate,
                    crossover_min: Some(f.invasion_time),
                    post_rate_per_min: Some(f.post_rate),
                    ln_area_at_crossover: Some(f.ln_area_at_invasion),
                    points: f.n_points,
                    note: None,
                }),
                None,
            )
        }
        Ok(f) => {
            reason = Some(format!(
                "the two-segment fit gave a non-positive growth rate ({:.3e} /min)",
                f.pre_rate
            ))
        }
        Err(e) => reason = Some(e),
    }
    let limit = t_inv.unwrap_or(f64::INFINITY);
    let (t, a): (Vec<f64>, Vec<f64>) = time_min
        .iter()
        .zip(area_um2)
        .filter(|(t, _)| **t <= limit)
        .map(|(t, a)| (*t, *a))
        .unzip();
    match line_rate(&t, &a) {
        Some((rate, n)) if rate > 0.0 => (
            Some(GrowthFit {
                method: "single_line".into(),
                doubling_time_min: std::f64::consts::LN_2 / rate,
                pre_rate_per_min: rate,
                crossover_min: None,
                post_rate_per_min: None,
                ln_area_at_crossover: None,
                points: n,
                note: reason,
            }),
            None,
        ),
        _ => (
            None,
            Some(format!(
                "{}; too few growing samples for a straight-line fit either",
                reason.unwrap_or_default()
            )),
        ),
    }
}

/// A growth curve read from CSV.
#[derive(Debug, Clone, PartialEq)]
pub struct CurveData {
    /// Times, in the file's unit.
    pub times: Vec<f64>,
    /// Areas, in the file's unit.
    pub areas: Vec<f64>,
    /// Name of the time column used.
    pub time_col: String,
    /// Name of the area column used.
    pub area_col: String,
}

fn pick_column(headers: &[String], wanted: Option<&str>, prefixes: &[&str]) -> Option<usize> {
    if let Some(w) = wanted {
        let w = w.trim().to_lowercase();
        return headers.iter().position(|h| h.to_lowercase() == w);
    }
    prefixes.iter().find_map(|p| {
        headers
            .iter()
            .position(|h| h.trim().to_lowercase().starts_with(p))
    })
}

/// Read `(time, area)` from a CSV file with a header row.
///
/// Without explicit names, the time column is the first whose name starts with
/// "time" (else with "t"), the area column the first that starts with "area"
/// (case-insensitive). Rows in errors are 1-based data rows (the header is not
/// counted), so data row N is line N+1 of the file.
pub fn read_curve_csv(
    path: &Path,
    time_col: Option<&str>,
    area_col: Option<&str>,
) -> Result<CurveData, AnalysisError> {
    let csv_err = |message: String| AnalysisError::Csv {
        path: PathBuf::from(path),
        message,
    };
    let file = std::fs::File::open(path).map_err(|e| AnalysisError::io(path, e))?;
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(std::io::BufReader::new(file));
    let headers: Vec<String> = rdr
        .headers()
        .map_err(|e| csv_err(format!("cannot read the header row ({e})")))?
        .iter()
        .map(str::to_string)
        .collect();
    let listing = headers.join(", ");
    let ti = pick_column(&headers, time_col, &["time", "t"]).ok_or_else(|| {
        csv_err(match time_col {
            Some(c) => format!("no column named '{c}' (columns: {listing}); check --time-col"),
            None => format!(
                "no time column (none starts with 'time' or 't'; columns: {listing}); \
                 name it with --time-col"
            ),
        })
    })?;
    let ai = pick_column(&headers, area_col, &["area"]).ok_or_else(|| {
        csv_err(match area_col {
            Some(c) => format!("no column named '{c}' (columns: {listing}); check --area-col"),
            None => format!(
                "no area column (none starts with 'area'; columns: {listing}); \
                 name it with --area-col"
            ),
        })
    })?;
    let mut times = Vec::new();
    let mut areas = Vec::new();
    for (i, rec) in rdr.records().enumerate() {
        let row = i + 1;
        let rec = rec.map_err(|e| csv_err(format!("data row {row}: {e}")))?;
        let get = |idx: usize, name: &str| -> Result<f64, AnalysisError> {
            let s = rec.get(idx).unwrap_or("");
            s.parse::<f64>().map_err(|_| {
                csv_err(format!(
                    "data row {row}: column '{name}' holds '{s}', not a number; fix the value"
                ))
            })
        };
        times.push(get(ti, &headers[ti])?);
        areas.push(get(ai, &headers[ai])?);
    }
    validate_series(&times, &areas).map_err(|e| e.in_file(path))?;
    Ok(CurveData {
        times,
        areas,
        time_col: headers[ti].clone(),
        area_col: headers[ai].clone(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_break_is_reported_only_where_two_segments_beat_one_line() {
        let t: Vec<f64> = (0..60).map(|k| k as f64).collect();
        let exp: Vec<f64> = t
            .iter()
            .map(|x| (x * 0.035).exp() * (1.0 + 1e-3 * (x * 7.3).sin()))
            .collect();
        let f = fit_series(&t, &exp, 0, 1).unwrap();
        assert!(!f.break_found && f.growing, "{f:?}");
        assert!((f.line_doubling_time - std::f64::consts::LN_2 / 0.035).abs() < 0.1);
        assert!(f.describe("min").starts_with("no break"));
        let hinge: Vec<f64> = t
            .iter()
            .map(|&x| (0.035 * x.min(30.0) + 0.01 * (x - 30.0).max(0.0)).exp())
            .collect();
        let f = fit_series(&t, &hinge, 0, 1).unwrap();
        assert!(f.break_found && f.delta_bic >= BREAK_MIN_DELTA_BIC, "{f:?}");
        assert!((f.invasion_time - 30.0).abs() < 0.5);
        let flat = vec![100.0; 60];
        let f = fit_series(&t, &flat, 0, 1).unwrap();
        assert!(f.require_growth().is_err());
        let down: Vec<f64> = t.iter().map(|x| 100.0 - x).collect();
        assert!(fit_series(&t, &down, 0, 1)
            .unwrap()
            .require_growth()
            .is_err());
    }

    #[test]
    fn solve3_identity() {
        let x = solve3(
            [[2.0, 0.0, 0.0], [0.0, 4.0, 0.0], [0.0, 0.0, 8.0]],
            [2.0, 4.0, 8.0],
        );
        assert_eq!(x, [1.0, 1.0, 1.0]);
    }

    #[test]
    fn percentile_interpolates() {
        let v = [0.0, 1.0, 2.0, 3.0, 4.0];
        assert_eq!(percentile(&v, 0.5), 2.0);
        assert!((percentile(&v, 0.125) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn crossover_on_sample_is_exact() {
        let t: Vec<f64> = (0..20).map(f64::from).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|&t| {
                if t <= 9.0 {
                    0.1 * t
                } else {
                    0.9 + 0.02 * (t - 9.0)
                }
            })
            .collect();
        let h = fit_hinge(&t, &y);
        assert!((h.tc - 9.0).abs() < 1e-9, "{h:?}");
        assert!(h.rss < 1e-20);
    }

    #[test]
    fn growth_fit_uses_the_two_segment_fit_only_with_data_after_invasion() {
        // ln(area) rises at ln2/20 per minute, then at a quarter of that after t = 40.
        let mut s = (Vec::new(), Vec::new());
        for i in 0..=60 {
            let t = i as f64;
            let la = if t <= 40.0 {
                t * std::f64::consts::LN_2 / 20.0
            } else {
                40.0 * std::f64::consts::LN_2 / 20.0 + (t - 40.0) * std::f64::consts::LN_2 / 80.0
            };
            s.0.push(t);
            s.1.push(5.0 * la.exp());
        }
        let (fit, err) = fit_growth(&s.0, &s.1, Some(40.0), 1);
        let fit = fit.unwrap();
        assert!(err.is_none());
        assert_eq!(fit.method, "two_segment");
        assert!((fit.doubling_time_min - 20.0).abs() < 0.1, "{fit:?}");
        assert!((fit.crossover_min.unwrap() - 40.0).abs() < 0.5);
        // Stopped at invasion: a straight line up to it.
        let (fit, _) = fit_growth(&s.0, &s.1, Some(58.0), 1);
        let fit = fit.unwrap();
        assert_eq!(fit.method, "single_line");
        assert!(fit.note.is_some());
        let (fit, _) = fit_growth(&s.0, &s.1, None, 1);
        assert_eq!(fit.unwrap().method, "single_line");
        let (fit, err) = fit_growth(&[0.0, 1.0], &[1.0, 1.1], None, 1);
        assert!(fit.is_none() && err.is_some());
    }
}
