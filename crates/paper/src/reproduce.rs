//! `microcolony reproduce`: every row of MODEL.md M11, then `report/REPORT.md` with the tables,
//! the figures and, for each claim of the paper, what was measured and a verdict computed from the
//! data by a criterion stated beside it.

use crate::builtin::{builtin_name, builtin_on, BUILTIN_NAMES, CONCENTRATIONS};
use crate::figures::{ALPHA, CA, LAW, SEPARATION};
use anyhow::{bail, Context, Result};
use microcolony::Config;
use microcolony_sweep::aggregate::{collect, PointStats};
use microcolony_sweep::record::{self, RunRecord, Status};
use microcolony_sweep::runner::{effective_jobs, run_sweep_with, SweepOptions};
use microcolony_sweep::spec::SweepSpec;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Concentrations of `--quick` (the claims need 1.5, 2.5, 3 and a point above 3).
pub const QUICK_CA: [f64; 4] = [1.5, 2.5, 3.0, 4.0];
pub const QUICK_REPLICATES: usize = 2;
pub const QUICK_MAX_CELLS: usize = 300;
pub const QUICK_MAX_MINUTES: f64 = 200.0;
/// Fig. 2 continues past invasion; in quick mode only to this many cells (≈ 8 s a run, against
/// minutes to 300 cells).
pub const QUICK_FIG2_MAX_CELLS: usize = 32;
/// Fig. 3 runs are cheap and its claim is about a distribution: more replicates in quick mode.
pub const QUICK_FIG3_REPLICATES: usize = 6;

#[derive(Clone, Debug)]
pub struct ReproduceOptions {
    pub replicates: Option<usize>,
    pub quick: bool,
    pub out: PathBuf,
    pub jobs: usize,
    /// Starting point of every set's configuration.
    pub preset: microcolony::Preset,
    /// Overrides of the base configuration of every set.
    pub set: Vec<String>,
    /// Only these sets (empty: all).
    pub only: Vec<String>,
    pub progress: bool,
    pub retry_failed: bool,
    pub rerun_changed: bool,
}

/// The sets `reproduce` runs with these options.
pub fn plan(opts: &ReproduceOptions) -> Result<Vec<SweepSpec>> {
    if opts
        .set
        .iter()
        .any(|s| s.split('=').next().map(str::trim) == Some("seed"))
    {
        bail!("--set seed=... is not used: run seeds are derived per run from the sweep seed");
    }
    // preset → the --quick limits → --set, the one layering of microcolony::Config.
    let quick =
        format!("[run]\nmax_cells = {QUICK_MAX_CELLS}\nmax_minutes = {QUICK_MAX_MINUTES:?}\n");
    let base = Config::layered(
        Some(opts.preset),
        opts.quick.then_some(("--quick", quick.as_str())),
        &opts.set,
    )
    .map_err(anyhow::Error::msg)?;
    let names: Vec<&str> = if opts.only.is_empty() {
        BUILTIN_NAMES.to_vec()
    } else {
        opts.only
            .iter()
            .map(|n| {
                builtin_name(n).with_context(|| {
                    format!(
                        "--only {n}: not a built-in set; use one of {}",
                        BUILTIN_NAMES.join(", ")
                    )
                })
            })
            .collect::<Result<_>>()?
    };
    let cas: &[f64] = if opts.quick {
        &QUICK_CA
    } else {
        &CONCENTRATIONS
    };
    let mut specs = Vec::new();
    for name in names {
        let mut spec = builtin_on(name, &base, cas)?;
        if opts.quick {
            spec.replicates = if name == "fig3" {
                QUICK_FIG3_REPLICATES
            } else {
                QUICK_REPLICATES
            };
            let cap = if name == "fig2" {
                QUICK_FIG2_MAX_CELLS
            } else {
                QUICK_MAX_CELLS
            };
            spec.base.run.max_cells = spec.base.run.max_cells.min(cap);
            spec.base.run.max_minutes = spec.base.run.max_minutes.min(QUICK_MAX_MINUTES);
        }
        if let Some(r) = opts.replicates {
            spec.replicates = r;
        }
        spec.check()?;
        specs.push(spec);
    }
    Ok(specs)
}

/// Runs the sets and writes `<out>/report/REPORT.md`; returns its path.
pub fn reproduce(opts: &ReproduceOptions) -> Result<PathBuf> {
    let start = Instant::now();
    let specs = plan(opts)?;
    let jobs = effective_jobs(opts.jobs);
    let total: usize = specs.iter().map(|s| s.run_count()).sum();
    if opts.progress {
        eprintln!(
            "reproduce{}: {} sets, {total} runs, {jobs} job(s), into {}",
            if opts.quick { " --quick" } else { "" },
            specs.len(),
            opts.out.display()
        );
    }
    let mut sets = Vec::new();
    for spec in &specs {
        let dir = opts.out.join(&spec.name);
        let t0 = Instant::now();
        let summary = run_sweep_with(
            spec,
            &dir,
            &SweepOptions {
                jobs,
                progress: opts.progress,
                retry_failed: opts.retry_failed,
                rerun_changed: opts.rerun_changed,
                aggregate: true,
                figures: Some(crate::figures::draw_all),
                ..SweepOptions::default()
            },
        )?;
        let (points, recs, warnings) = collect(&dir)?;
        sets.push(SetResult {
            spec: spec.clone(),
            dir,
            points,
            recs,
            warnings,
            ran: summary.ran.len(),
            skipped: summary.skipped,
            wall_s: t0.elapsed().as_secs_f64(),
        });
    }
    let report_dir = opts.out.join("report");
    let fig_dir = report_dir.join("figures");
    std::fs::create_dir_all(&fig_dir)
        .with_context(|| format!("could not create {}", fig_dir.display()))?;
    for s in &sets {
        let src = s.dir.join("figures");
        if let Ok(entries) = std::fs::read_dir(&src) {
            for e in entries.flatten() {
                let p = e.path();
                if let Some(name) = p.file_name() {
                    std::fs::copy(&p, fig_dir.join(name)).with_context(|| {
                        format!("could not copy {} into the report", p.display())
                    })?;
                }
            }
        }
    }
    let text = write_report(opts, jobs, &sets, start);
    let path = report_dir.join("REPORT.md");
    record::write_atomic(&path, text.as_bytes())?;
    Ok(path)
}

struct SetResult {
    spec: SweepSpec,
    dir: PathBuf,
    points: Vec<PointStats>,
    recs: Vec<RunRecord>,
    warnings: Vec<String>,
    ran: usize,
    skipped: usize,
    wall_s: f64,
}

/// A verdict computed from data.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    Agree,
    Disagree,
    /// Too few data (no invasions, missing points).
    CannotTell,
}

impl Verdict {
    fn text(self) -> &'static str {
        match self {
            Verdict::Agree => "**agree**",
            Verdict::Disagree => "**disagree**",
            Verdict::CannotTell => "cannot tell",
        }
    }
}

struct Claim {
    claim: String,
    measured: String,
    criterion: String,
    verdict: Verdict,
    set: String,
}

fn f(x: Option<f64>, digits: usize) -> String {
    match x {
        Some(v) if v.is_finite() => format!("{v:.digits$}"),
        _ => "–".into(),
    }
}

fn ca_of(p: &PointStats) -> Option<f64> {
    p.param(CA).and_then(|v| v.parse().ok())
}

/// (C_a, mean, sem) of `measure` over the points selected by `pick`, sorted by C_a.
fn series(
    points: &[PointStats],
    measure: &str,
    pick: impl Fn(&PointStats) -> bool,
) -> Vec<(f64, f64, f64)> {
    let mut v: Vec<(f64, f64, f64)> = points
        .iter()
        .filter(|p| pick(p))
        .filter_map(|p| {
            let m = p.measure(measure)?;
            Some((ca_of(p)?, m.mean?, m.sem.unwrap_or(f64::NAN)))
        })
        .collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    v
}

/// Least-squares slope of the means against x and its standard error from the points' SEMs
/// (NaN when a SEM is unknown).
fn slope(s: &[(f64, f64, f64)]) -> Option<(f64, f64)> {
    if s.len() < 2 {
        return None;
    }
    let n = s.len() as f64;
    let mx = s.iter().map(|p| p.0).sum::<f64>() / n;
    let my = s.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = s.iter().map(|p| (p.0 - mx).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let b = s.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>() / sxx;
    let var: f64 = s
        .iter()
        .map(|p| ((p.0 - mx) / sxx).powi(2) * p.2.powi(2))
        .sum();
    Some((b, var.sqrt()))
}

fn fmt_series(s: &[(f64, f64, f64)], digits: usize) -> String {
    s.iter()
        .map(|(x, m, e)| {
            if e.is_finite() {
                format!("{x}: {m:.digits$} ± {e:.digits$}")
            } else {
                format!("{x}: {m:.digits$}")
            }
        })
        .collect::<Vec<_>>()
        .join("; ")
}

fn alpha_is(p: &PointStats, a: f64) -> bool {
    p.param(ALPHA)
        .and_then(|v| v.parse::<f64>().ok())
        .map(|v| (v - a).abs() < 1e-9)
        .unwrap_or(a == 1.0)
}

fn find<'a>(sets: &'a [SetResult], name: &str) -> Option<&'a SetResult> {
    sets.iter().find(|s| s.spec.name == name)
}

fn sig_sign(b: f64, se: f64) -> i32 {
    let se = if se.is_finite() { se } else { 0.0 };
    if b - 2.0 * se > 0.0 {
        1
    } else if b + 2.0 * se < 0.0 {
        -1
    } else {
        0
    }
}

fn claims(sets: &[SetResult]) -> Vec<Claim> {
    let fig4 = find(sets, "fig4");
    let mut out = Vec::new();
    out.extend(fig4.map(claims_fig4).unwrap_or_default());
    out.extend(find(sets, "figA1").map(claims_figa1).unwrap_or_default());
    out.extend(
        find(sets, "figA2")
            .map(|s| claims_figa2(s, fig4))
            .unwrap_or_default(),
    );
    out.extend(find(sets, "fig3").map(claims_fig3).unwrap_or_default());
    out.extend(find(sets, "fig2").map(claims_fig2).unwrap_or_default());
    out
}

/// Fig. 4: d_inv near 0.2, the area's peak, density and the other measures, for each α.
fn claims_fig4(s: &SetResult) -> Vec<Claim> {
    let mut out = Vec::new();
    for (a, dash) in [(1.0, "solid"), (0.4, "dashed")] {
        let pick = |p: &PointStats| alpha_is(p, a);
        // d_inv ≈ 0.2 everywhere.
        let d = series(&s.points, "d_inv", pick);
        let verdict = if d.is_empty() {
            Verdict::CannotTell
        } else {
            let mean = d.iter().map(|p| p.1).sum::<f64>() / d.len() as f64;
            if (0.1..=0.3).contains(&mean) && d.iter().all(|p| p.1 < 0.5) {
                Verdict::Agree
            } else {
                Verdict::Disagree
            }
        };
        out.push(Claim {
            claim: format!(
                "Invasion near the centre, d_inv ≈ 0.2 at every C_a (Fig. 4A, α = {a}, {dash})"
            ),
            measured: format!("d_inv by C_a: {}", fmt_series(&d, 3)),
            criterion: "mean over C_a in [0.1, 0.3] and every point below 0.5".into(),
            verdict,
            set: "fig4".into(),
        });
        // Area peaks near 2.5 %.
        let ar = series(&s.points, "area_at_invasion_um2", pick);
        let verdict = peak_verdict(&ar);
        out.push(Claim {
            claim: format!("Area at invasion peaks near C_a = 2.5 % with the piecewise law (Fig. 4B, α = {a})"),
            measured: format!("area (µm²) by C_a: {}", fmt_series(&ar, 0)),
            criterion: "the largest mean lies at C_a in [2, 3] % and exceeds the means at the lowest and the highest C_a by more than 2 combined SEM".into(),
            verdict,
            set: "fig4".into(),
        });
        // Density rises.
        let de = series(&s.points, "density_per_um2", pick);
        let (verdict, m) = match slope(&de) {
            Some((b, se)) => (
                if sig_sign(b, se) > 0 {
                    Verdict::Agree
                } else {
                    Verdict::Disagree
                },
                format!(
                    "slope {b:.4} ± {se:.4} cells/µm² per %; {}",
                    fmt_series(&de, 3)
                ),
            ),
            None => (
                Verdict::CannotTell,
                "fewer than two concentrations with invasions".into(),
            ),
        };
        out.push(Claim {
            claim: format!("Cell density at invasion rises with C_a (Fig. 4D, α = {a})"),
            measured: m,
            criterion: "least-squares slope of the means against C_a above zero by more than 2 standard errors".into(),
            verdict,
            set: "fig4".into(),
        });
    }
    // Cell counts 250 at 1.5 %, 500 at 3 %.
    let c = series(&s.points, "cells_at_invasion", |p| alpha_is(p, 1.0));
    let at = |x: f64| c.iter().find(|p| (p.0 - x).abs() < 1e-9).map(|p| p.1);
    let (c15, c30) = (at(1.5), at(3.0));
    let verdict = match (c15, c30) {
        (Some(a), Some(b)) => {
            if (175.0..=325.0).contains(&a) && (350.0..=650.0).contains(&b) {
                Verdict::Agree
            } else {
                Verdict::Disagree
            }
        }
        _ => Verdict::CannotTell,
    };
    out.push(Claim {
        claim: "About 250 cells at invasion at 1.5 % and about 500 at 3 % (Fig. 4 caption)".into(),
        measured: format!(
            "mean cells at invasion (α = 1): {} at 1.5 %, {} at 3 %",
            f(c15, 0),
            f(c30, 0)
        ),
        criterion: "within ±30 % of 250 and of 500".into(),
        verdict,
        set: "fig4".into(),
    });
    // α = 1 and 0.4 almost identical.
    let a1 = series(&s.points, "area_at_invasion_um2", |p| alpha_is(p, 1.0));
    let a4 = series(&s.points, "area_at_invasion_um2", |p| alpha_is(p, 0.4));
    let (verdict, m) = ratio_verdict(&a4, &a1, 0.25);
    out.push(Claim {
        claim: "α = 1 and α = 0.4 give almost identical results (Fig. 4)".into(),
        measured: format!("area at invasion, α = 0.4 over α = 1: {m}"),
        criterion: "mean over C_a of the ratio of mean areas within 1 ± 0.25".into(),
        verdict,
        set: "fig4".into(),
    });
    out
}

/// Fig. A1: the constant and the inverse friction laws against the piecewise one.
fn claims_figa1(s: &SetResult) -> Vec<Claim> {
    let mut out = Vec::new();
    for a in [1.0, 0.4] {
        let constant = series(&s.points, "area_at_invasion_um2", |p| {
            p.param(LAW) == Some("constant") && alpha_is(p, a)
        });
        let (verdict, m) = match slope(&constant) {
            Some((b, se)) => (
                if sig_sign(b, se) < 0 {
                    Verdict::Agree
                } else {
                    Verdict::Disagree
                },
                format!(
                    "slope {b:.1} ± {se:.1} µm² per %; {}",
                    fmt_series(&constant, 0)
                ),
            ),
            None => (
                Verdict::CannotTell,
                "fewer than two concentrations with invasions".into(),
            ),
        };
        out.push(Claim {
            claim: format!(
                "With constant k = 0.7 the area at invasion falls with C_a (Fig. A1 A, α = {a})"
            ),
            measured: m,
            criterion: "least-squares slope below zero by more than 2 standard errors".into(),
            verdict,
            set: "figA1".into(),
        });
        let inverse = series(&s.points, "area_at_invasion_um2", |p| {
            p.param(LAW) == Some("inverse") && alpha_is(p, a)
        });
        let high: Vec<(f64, f64, f64)> = inverse
            .iter()
            .copied()
            .filter(|p| p.0 >= 2.5 - 1e-9)
            .collect();
        let low: Vec<(f64, f64, f64)> = inverse
            .iter()
            .copied()
            .filter(|p| p.0 <= 2.5 + 1e-9)
            .collect();
        let (verdict, m) = match (slope(&low), slope(&high)) {
            (Some((bl, sl)), Some((bh, sh))) => (
                if sig_sign(bl, sl) > 0 && sig_sign(bh, sh) >= 0 {
                    Verdict::Agree
                } else {
                    Verdict::Disagree
                },
                format!(
                    "slope up to 2.5 %: {bl:.1} ± {sl:.1}, from 2.5 %: {bh:.1} ± {sh:.1} µm² per %; {}",
                    fmt_series(&inverse, 0)
                ),
            ),
            _ => (Verdict::CannotTell, "too few concentrations with invasions".into()),
        };
        out.push(Claim {
            claim: format!("With inverse k the area rises up to 2.5 % like the data but does not fall above it, so it matches only up to 2.5 % (Fig. A1 B, α = {a})"),
            measured: m,
            criterion: "slope up to 2.5 % above zero (2 SE) and slope from 2.5 % not below zero (2 SE)".into(),
            verdict,
            set: "figA1".into(),
        });
    }
    out
}

/// Fig. A2: radial-dominant friction and Stokes friction, set beside fig4 where it ran.
fn claims_figa2(s: &SetResult, fig4: Option<&SetResult>) -> Vec<Claim> {
    let mut out = Vec::new();
    let rad = series(&s.points, "d_inv", |p| {
        p.variant.as_deref() == Some("radial-dominant, E_b = 375 kPa")
    });
    let reference = fig4
        .map(|f4| series(&f4.points, "d_inv", |p| alpha_is(p, 1.0)))
        .unwrap_or_default();
    let mean = |v: &[(f64, f64, f64)]| {
        (!v.is_empty()).then(|| v.iter().map(|p| p.1).sum::<f64>() / v.len() as f64)
    };
    let (mr, ms) = (mean(&rad), mean(&reference));
    let verdict = match (mr, ms) {
        (Some(r), Some(s0)) if s0 > 0.0 => {
            if (1.5..=3.0).contains(&(r / s0)) {
                Verdict::Agree
            } else {
                Verdict::Disagree
            }
        }
        _ => Verdict::CannotTell,
    };
    out.push(Claim {
        claim: "Radial-dominant compression (k = 0.1, λ_rad = 10) moves invasion about twice as far from the centre (Fig. A2 A–C)".into(),
        measured: format!(
            "mean d_inv over C_a: radial-dominant (E_b = 375 kPa) {}, standard (fig4, α = 1) {}, ratio {}",
            f(mr, 3),
            f(ms, 3),
            match (mr, ms) {
                (Some(r), Some(s0)) if s0 > 0.0 => format!("{:.2}", r / s0),
                _ => "–".into(),
            }
        ),
        criterion: "ratio of the mean d_inv in [1.5, 3]".into(),
        verdict,
        set: "figA2 + fig4".into(),
    });
    if let Some(f4) = fig4 {
        let mut parts = Vec::new();
        let mut verdicts = Vec::new();
        for (measure, name) in [
            ("area_at_invasion_um2", "area"),
            ("d_inv", "d_inv"),
            ("density_per_um2", "density"),
        ] {
            let st = series(&s.points, measure, |p| {
                p.variant.as_deref() == Some("Stokes, kappa piecewise")
            });
            let stat = series(&f4.points, measure, |p| alpha_is(p, 1.0));
            let (v, m) = ratio_verdict(&st, &stat, 0.25);
            verdicts.push(v);
            parts.push(format!("{name} {m}"));
        }
        let verdict = if verdicts.contains(&Verdict::CannotTell) {
            Verdict::CannotTell
        } else if verdicts.iter().all(|v| *v == Verdict::Agree) {
            Verdict::Agree
        } else {
            Verdict::Disagree
        };
        out.push(Claim {
            claim: "Stokes friction (κ piecewise) gives results close to static friction (Fig. A2 D–F)".into(),
            measured: format!("Stokes over static (fig4, α = 1): {}", parts.join("; ")),
            criterion: "for area, d_inv and density, the mean over C_a of the ratio of means within 1 ± 0.25".into(),
            verdict,
            set: "figA2 + fig4".into(),
        });
    }
    out
}

/// Fig. 3: two founders; where the invasions happen relative to the contact point.
fn claims_fig3(s: &SetResult) -> Vec<Claim> {
    let mut out = Vec::new();
    for p in &s.points {
        let sep: f64 = p
            .param(SEPARATION)
            .and_then(|v| v.parse().ok())
            .unwrap_or(0.0);
        let recs: Vec<&RunRecord> = s
            .recs
            .iter()
            .filter(|r| r.point_key == p.point_key && r.status == Status::Ok && r.invaded)
            .collect();
        let near = recs
            .iter()
            .filter_map(|r| r.invasion.as_ref())
            .filter(|i| {
                let (x, y) = (i.invader.x, i.invader.y);
                let dc = (x * x + y * y).sqrt();
                let df = ((x - 0.5 * sep).powi(2) + y * y)
                    .sqrt()
                    .min(((x + 0.5 * sep).powi(2) + y * y).sqrt());
                dc < df
            })
            .count();
        let n = recs.len();
        let median = {
            let mut d: Vec<f64> = recs
                .iter()
                .filter_map(|r| r.distance_from_contact_um)
                .collect();
            d.sort_by(f64::total_cmp);
            d.get(d.len() / 2).copied()
        };
        let frac = (n > 0).then(|| near as f64 / n as f64);
        let verdict = match frac {
            None => Verdict::CannotTell,
            Some(fr) if fr >= 0.5 => Verdict::Agree,
            Some(_) => Verdict::Disagree,
        };
        out.push(Claim {
            claim: format!("Two colliding colonies often invade near the contact point (Fig. 3, founders {sep} µm apart)"),
            measured: format!(
                "{near} of {n} invasions nearer the contact point than either founder ({}); median distance from the contact point {} µm",
                f(frac.map(|x| 100.0 * x), 0) + " %",
                f(median, 1)
            ),
            criterion: "at least half of the invasions nearer (0, 0) than to either founder".into(),
            verdict,
            set: "fig3".into(),
        });
    }
    out
}

/// Fig. 2 E, F: the pre-invasion doubling time against C_a.
fn claims_fig2(s: &SetResult) -> Vec<Claim> {
    let mut out = Vec::new();
    let dt = series(&s.points, "doubling_time_min", |_| true);
    let (verdict, m) = match slope(&dt) {
        Some((b, se)) => (
            if sig_sign(b, se) == 0 {
                Verdict::Agree
            } else {
                Verdict::Disagree
            },
            format!("slope {b:.2} ± {se:.2} min per %; {}", fmt_series(&dt, 1)),
        ),
        None => (
            Verdict::CannotTell,
            "fewer than two concentrations with a fit".into(),
        ),
    };
    out.push(Claim {
        claim: "The pre-invasion doubling time does not depend on C_a (Fig. 2F)".into(),
        measured: m,
        criterion: "least-squares slope against C_a within 2 standard errors of zero".into(),
        verdict,
        set: "fig2".into(),
    });
    out
}

fn peak_verdict(s: &[(f64, f64, f64)]) -> Verdict {
    if s.len() < 3 {
        return Verdict::CannotTell;
    }
    let (imax, top) = s
        .iter()
        .enumerate()
        .max_by(|a, b| a.1 .1.total_cmp(&b.1 .1))
        .map(|(i, p)| (i, *p))
        .expect("non-empty");
    let first = s[0];
    let last = s[s.len() - 1];
    let sem = |x: f64| if x.is_finite() { x } else { 0.0 };
    let above =
        |o: (f64, f64, f64)| top.1 - o.1 > 2.0 * (sem(top.2).powi(2) + sem(o.2).powi(2)).sqrt();
    if (2.0..=3.0).contains(&top.0)
        && imax != 0
        && imax != s.len() - 1
        && above(first)
        && above(last)
    {
        Verdict::Agree
    } else {
        Verdict::Disagree
    }
}

/// Mean over common C_a of a/b, against 1 ± tol.
fn ratio_verdict(a: &[(f64, f64, f64)], b: &[(f64, f64, f64)], tol: f64) -> (Verdict, String) {
    let ratios: Vec<(f64, f64)> = a
        .iter()
        .filter_map(|p| {
            let q = b.iter().find(|q| (q.0 - p.0).abs() < 1e-9)?;
            (q.1 != 0.0).then(|| (p.0, p.1 / q.1))
        })
        .collect();
    if ratios.is_empty() {
        return (
            Verdict::CannotTell,
            "no common concentration with data".into(),
        );
    }
    let mean = ratios.iter().map(|r| r.1).sum::<f64>() / ratios.len() as f64;
    let text = format!(
        "mean ratio {mean:.2} ({})",
        ratios
            .iter()
            .map(|(x, r)| format!("{x}: {r:.2}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let v = if (mean - 1.0).abs() <= tol {
        Verdict::Agree
    } else {
        Verdict::Disagree
    };
    (v, text)
}

fn table(s: &SetResult) -> String {
    let mut t = String::new();
    let keys: Vec<String> = s
        .points
        .first()
        .map(|p| p.params.iter().map(|(k, _)| k.clone()).collect())
        .unwrap_or_default();
    let has_variant = s.points.iter().any(|p| p.variant.is_some());
    let with_contact = s
        .points
        .iter()
        .any(|p| p.measure("distance_from_contact_um").is_some());
    let mut head: Vec<String> = Vec::new();
    if has_variant {
        head.push("variant".into());
    }
    head.extend(keys.iter().map(|k| format!("`{k}`")));
    head.extend(
        [
            "runs ok / failed / missing",
            "invaded",
            "cells at invasion",
            "area at invasion (µm²)",
            "d_inv",
            "density (cells/µm²)",
            "t_inv (min)",
            "doubling time (min)",
        ]
        .map(String::from),
    );
    if with_contact {
        head.push("distance from contact (µm)".into());
    }
    let _ = writeln!(t, "| {} |", head.join(" | "));
    let _ = writeln!(t, "|{}|", vec!["---"; head.len()].join("|"));
    for p in &s.points {
        let mut row: Vec<String> = Vec::new();
        if has_variant {
            row.push(p.variant.clone().unwrap_or_default());
        }
        row.extend(p.params.iter().map(|(_, v)| v.clone()));
        row.push(format!("{} / {} / {}", p.ok, p.failed, p.missing));
        row.push(format!("{}/{}", p.invaded, p.ok));
        let cell = |m: &str, d: usize| match p.measure(m) {
            Some(ms) if ms.mean.is_some() => match ms.sem {
                Some(e) => format!("{} ± {} ({})", f(ms.mean, d), f(Some(e), d), ms.n),
                None => format!("{} ({})", f(ms.mean, d), ms.n),
            },
            _ => "–".into(),
        };
        row.push(cell("cells_at_invasion", 0));
        row.push(cell("area_at_invasion_um2", 0));
        row.push(cell("d_inv", 3));
        row.push(cell("density_per_um2", 3));
        row.push(cell("t_inv_min", 1));
        row.push(cell("doubling_time_min", 1));
        if with_contact {
            row.push(cell("distance_from_contact_um", 1));
        }
        let _ = writeln!(t, "| {} |", row.join(" | "));
    }
    t
}

fn write_report(
    opts: &ReproduceOptions,
    jobs: usize,
    sets: &[SetResult],
    start: Instant,
) -> String {
    let mut r = String::new();
    report_header(&mut r, opts, jobs, sets, start);
    claims_table(&mut r, sets);
    for s in sets {
        set_section(&mut r, opts, s);
    }
    let _ = writeln!(
        r,
        "---\nReport written after {:.1} s of wall time.",
        start.elapsed().as_secs_f64()
    );
    r
}

/// The report's title, the command that made it, the wall time, the model variant, the quick
/// mode's caveat and the range of cells at invasion over all sets.
fn report_header(
    r: &mut String,
    opts: &ReproduceOptions,
    jobs: usize,
    sets: &[SetResult],
    start: Instant,
) {
    let base = plan(opts)
        .ok()
        .and_then(|s| s.first().map(|x| x.base.clone()))
        .unwrap_or_default();
    let _ = writeln!(
        r,
        "# Reproduction report: Grant, Wacław, Allen & Cicuta 2014\n"
    );
    let _ = writeln!(
        r,
        "Generated by `microcolony reproduce{}{}{}{}{}` into `{}`.\n",
        match opts.preset {
            microcolony::Preset::Regularized => String::new(),
            p => format!(" --preset {}", microcolony::config::name(&p)),
        },
        if opts.quick { " --quick" } else { "" },
        opts.replicates
            .map(|n| format!(" --replicates {n}"))
            .unwrap_or_default(),
        opts.set
            .iter()
            .map(|s| format!(" --set {s}"))
            .collect::<String>(),
        opts.only
            .iter()
            .map(|s| format!(" --only {s}"))
            .collect::<String>(),
        opts.out.display()
    );
    let runs: usize = sets.iter().map(|s| s.recs.len()).sum();
    let ran: usize = sets.iter().map(|s| s.ran).sum();
    let skipped: usize = sets.iter().map(|s| s.skipped).sum();
    let cpu: f64 = sets
        .iter()
        .flat_map(|s| s.recs.iter().map(|r| r.wall_time_s))
        .sum();
    let _ = writeln!(
        r,
        "**Wall time of this report: {:.1} s** on {jobs} job(s) ({ran} runs done now, {skipped} reused from earlier calls; {runs} run files in all, {cpu:.1} s of simulation time summed over runs).\n",
        start.elapsed().as_secs_f64()
    );
    let _ = writeln!(
        r,
        "**Model variant** (base of every set; each set's own keys below): `{}`.\n",
        record::model_variant(&base)
    );
    if opts.quick {
        let _ = writeln!(
            r,
            "**Quick mode**: {QUICK_REPLICATES} replicates per point ({QUICK_FIG3_REPLICATES} for Fig. 3), C_a ∈ {{1.5, 2.5, 3, 4}} %, runs stopped at {QUICK_MAX_CELLS} cells ({QUICK_FIG2_MAX_CELLS} for Fig. 2, which continues past invasion) or {QUICK_MAX_MINUTES} min. The verdicts below are a smoke test of the pipeline, not a test of the paper: with so few replicates most differences are within noise, and runs stopped by the limits did not invade.\n"
        );
    }
    let all_inv: usize = sets
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.invaded))
        .sum();
    let all_ok: usize = sets
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.ok))
        .sum();
    let cells: Vec<f64> = sets
        .iter()
        .flat_map(|s| {
            s.recs
                .iter()
                .filter_map(|r| r.cells_at_invasion.map(|c| c as f64))
        })
        .collect();
    if !cells.is_empty() {
        let mut c = cells.clone();
        c.sort_by(f64::total_cmp);
        let _ = writeln!(
            r,
            "Across all sets {all_inv} of {all_ok} successful runs invaded; cells at invasion ranged {:.0}–{:.0} (median {:.0}). The paper reports 250–500. Where these differ by orders of magnitude, the friction scheme (see FINDINGS.md and MODEL.md M13) and not the claim under test decides the outcome, and the verdicts must be read with that in mind.\n",
            c[0],
            c[c.len() - 1],
            c[c.len() / 2]
        );
    }
}

/// The claims of the paper, each with what was measured, the criterion and the verdict.
fn claims_table(r: &mut String, sets: &[SetResult]) {
    let _ = writeln!(r, "## Claims of the paper and what was measured\n");
    let _ = writeln!(r, "Each verdict is computed from the data by the criterion shown; \"cannot tell\" means too few data (e.g. no invasions).\n");
    let _ = writeln!(
        r,
        "| claim (paper) | measured | criterion | verdict | set |"
    );
    let _ = writeln!(r, "|---|---|---|---|---|");
    for c in claims(sets) {
        let _ = writeln!(
            r,
            "| {} | {} | {} | {} | {} |",
            c.claim,
            c.measured,
            c.criterion,
            c.verdict.text(),
            c.set
        );
    }
    let _ = writeln!(r);
}

/// One set's section: what ran, its variants, its table, failures, warnings and figures.
fn set_section(r: &mut String, opts: &ReproduceOptions, s: &SetResult) {
    let _ = writeln!(r, "## {}: {}\n", s.spec.name, s.spec.description);
    let _ = writeln!(
        r,
        "{} points × {} replicates; {} run now, {} reused; {:.1} s. Results: `{}` (points.csv, runs.csv, profiles.csv, runs/). Sweep file: `{}`.\n",
        s.points.len(),
        s.spec.replicates,
        s.ran,
        s.skipped,
        s.wall_s,
        s.dir.display(),
        s.dir.join("sweep.toml").display()
    );
    let variants: Vec<String> = {
        let mut v: Vec<String> = s
            .points
            .iter()
            .map(|p| p.model_variant.clone())
            .filter(|m| !m.is_empty())
            .collect();
        v.sort();
        v.dedup();
        v
    };
    for v in &variants {
        let _ = writeln!(r, "- variant: `{v}`");
    }
    let _ = writeln!(r);
    let _ = writeln!(r, "Cells: mean ± SEM (n). Invasion measures average the runs that invaded; the doubling time averages every successful run with a fit.\n");
    *r += &table(s);
    let _ = writeln!(r);
    let failures: Vec<&String> = s
        .points
        .iter()
        .flat_map(|p| p.failures.iter())
        .take(5)
        .collect();
    if !failures.is_empty() {
        let _ = writeln!(r, "Failed runs (first few):\n");
        for f in failures {
            let _ = writeln!(r, "- {f}");
        }
        let _ = writeln!(r);
    }
    for w in &s.warnings {
        let _ = writeln!(r, "- warning: {w}");
    }
    let stem = s.spec.name.clone();
    for fig in [stem.clone(), format!("{stem}-measures")] {
        if Path::new(&opts.out)
            .join("report/figures")
            .join(format!("{fig}.png"))
            .exists()
        {
            let _ = writeln!(r, "![{fig}](figures/{fig}.png)\n");
        }
    }
}
