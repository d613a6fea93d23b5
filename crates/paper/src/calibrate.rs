//! `microcolony calibrate`: the paper's calibration procedure (fix free parameters by matching
//! measured quantities at one concentration), as a coarse grid then local refinements, each point
//! several seeds, on the sweep runner. Reports the best values with an uncertainty and the whole
//! objective landscape.
//!
//! Objective of a point: J = mean over targets of ((m − T)/T)², m the mean over the point's runs.
//! Runs that stopped at `run.max_cells` without invading enter `cells` censored at their final
//! cell count (a lower bound), so an unreachable target shows as a large J, not as a gap.
//! σ_J comes from the standard errors: σ_J² = Σ (2·r·sem/T)²/N_targets², r = (m − T)/T.
//! Uncertainty of the best values: the range of each parameter over all points whose J is within
//! 2·√(σ_best² + σ_point²) of the best J.

use anyhow::{anyhow, bail, Context, Result};
use microcolony::Config;
use microcolony_analysis::plot::{Dash, Figure, Line, Mark, MarkKind, Panel, PALETTE};
use microcolony_sweep::record::{read_all, RunRecord, Status};
use microcolony_sweep::runner::{run_sweep_with, SweepOptions};
use microcolony_sweep::spec::SweepSpec;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A measured quantity to match.
#[derive(Clone, Debug, Serialize)]
pub struct Target {
    pub measure: String,
    pub value: f64,
}

/// A free parameter and its search range.
#[derive(Clone, Debug, Serialize)]
pub struct FreeParam {
    pub key: String,
    pub lo: f64,
    pub hi: f64,
}

/// One evaluated point.
#[derive(Clone, Debug, Serialize)]
pub struct Evaluated {
    pub stage: String,
    pub values: Vec<f64>,
    /// Per target: (mean, sem, n).
    pub measured: Vec<(f64, f64, usize)>,
    pub objective: f64,
    pub objective_sd: f64,
    pub runs: usize,
    pub invaded: usize,
}

#[derive(Clone, Debug, Serialize)]
pub struct Calibration {
    pub targets: Vec<Target>,
    pub params: Vec<FreeParam>,
    pub replicates: usize,
    pub grid: usize,
    pub best: Evaluated,
    /// Per parameter: (best, low, high) of the points compatible with the best.
    pub uncertainty: Vec<(f64, f64, f64)>,
    pub points: Vec<Evaluated>,
    pub wall_time_s: f64,
    pub base_variant: String,
}

/// Parses `measure=value` (measures: cells, density, area, d_inv).
pub fn parse_target(s: &str) -> Result<Target> {
    let (m, v) = s
        .split_once('=')
        .ok_or_else(|| anyhow!("--target expects MEASURE=VALUE, got `{s}`"))?;
    let m = m.trim();
    if !["cells", "density", "area", "d_inv"].contains(&m) {
        bail!("--target {s}: the measure `{m}` is unknown; use cells, density (cells/µm²), area (µm²) or d_inv");
    }
    let value: f64 = v
        .trim()
        .parse()
        .map_err(|_| anyhow!("--target {s}: `{v}` is not a number"))?;
    if !(value > 0.0 && value.is_finite()) {
        bail!("--target {s}: the target must be a positive number");
    }
    Ok(Target {
        measure: m.into(),
        value,
    })
}

/// Parses `key=lo:hi`.
pub fn parse_param(s: &str) -> Result<FreeParam> {
    let (k, r) = s
        .split_once('=')
        .ok_or_else(|| anyhow!("--param expects KEY=LO:HI, got `{s}`"))?;
    let (lo, hi) = r
        .split_once(':')
        .ok_or_else(|| anyhow!("--param {s}: give the range as LO:HI"))?;
    let lo: f64 = lo
        .trim()
        .parse()
        .map_err(|_| anyhow!("--param {s}: `{lo}` is not a number"))?;
    let hi: f64 = hi
        .trim()
        .parse()
        .map_err(|_| anyhow!("--param {s}: `{hi}` is not a number"))?;
    if lo >= hi || lo.is_nan() || hi.is_nan() {
        bail!("--param {s}: the range must have LO < HI");
    }
    Ok(FreeParam {
        key: k.trim().into(),
        lo,
        hi,
    })
}

fn measure_of(r: &RunRecord, measure: &str) -> Option<f64> {
    match measure {
        "cells" => r.cells_at_invasion.map(|c| c as f64).or_else(|| {
            // Censored: stopped by the cell limit without invading.
            (r.stop_reason.as_deref() == Some("max_cells"))
                .then(|| r.final_cells.unwrap_or(0) as f64)
        }),
        "density" => r.density_per_um2,
        "area" => r.area_at_invasion_um2,
        "d_inv" => r.d_inv,
        _ => None,
    }
}

/// The most runs one stage of a calibration may ask for (grid^params × replicates).
pub const MAX_RUNS_PER_STAGE: usize = 10_000;

/// Refuses a degenerate or absurd calibration grid before any run (decision 0024): fewer than
/// 2 points per parameter (one point is no grid, and its "best" means nothing), no replicate,
/// a parameter named twice, a range end outside the key's own range, or more than
/// [`MAX_RUNS_PER_STAGE`] runs per stage.
pub fn check_grid(
    base: &Config,
    params: &[FreeParam],
    grid: usize,
    replicates: usize,
) -> Result<()> {
    if grid < 2 {
        bail!("--grid {grid}: a calibration grid needs at least 2 points per parameter (the default is 4)");
    }
    if replicates == 0 {
        bail!("--replicates 0: every grid point needs at least one seed");
    }
    for (i, p) in params.iter().enumerate() {
        if params[..i].iter().any(|q| q.key == p.key) {
            bail!(
                "--param {} is given twice: give each free parameter once",
                p.key
            );
        }
        if !(p.lo.is_finite() && p.hi.is_finite() && p.lo < p.hi) {
            bail!(
                "--param {}={}:{}: the range must be finite with LO < HI",
                p.key,
                p.lo,
                p.hi
            );
        }
        for end in [p.lo, p.hi] {
            base.with_override(&format!("{}={end}", p.key))
                .and_then(|c| c.validate().map_err(|e| e.to_string()))
                .map_err(|e| {
                    anyhow!("--param {}: the range end {end} is not allowed: {e}", p.key)
                })?;
        }
    }
    let runs = (grid as f64).powi(params.len() as i32) * replicates as f64;
    if runs > MAX_RUNS_PER_STAGE as f64 {
        bail!(
            "--grid {grid} with {} parameters and {replicates} replicates asks for {runs:.0} runs per stage (at most {MAX_RUNS_PER_STAGE}): use a smaller grid and --refine",
            params.len()
        );
    }
    Ok(())
}

fn grid_values(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if n <= 1 {
        return vec![0.5 * (lo + hi)];
    }
    // Rounded to 12 significant digits so that run ids read 0.65, not 0.6499999999999999.
    (0..n)
        .map(|k| {
            let v = lo + (hi - lo) * k as f64 / (n - 1) as f64;
            format!("{v:.12e}").parse().unwrap_or(v)
        })
        .collect()
}

fn evaluate(
    dir: &Path,
    stage: &str,
    params: &[FreeParam],
    targets: &[Target],
) -> Result<Vec<Evaluated>> {
    let (records, _) = read_all(dir)?;
    let mut by_point: BTreeMap<String, Vec<RunRecord>> = BTreeMap::new();
    for r in records.into_iter().filter(|r| r.status == Status::Ok) {
        by_point.entry(r.point_key.clone()).or_default().push(r);
    }
    let mut out = Vec::new();
    for runs in by_point.values() {
        let values: Option<Vec<f64>> = params
            .iter()
            .map(|p| {
                runs[0]
                    .params
                    .iter()
                    .find(|(k, _)| *k == p.key)
                    .and_then(|(_, v)| v.trim().parse().ok())
            })
            .collect();
        let Some(values) = values else { continue };
        let mut measured = Vec::new();
        let (mut j, mut var) = (0.0, 0.0);
        for t in targets {
            let xs: Vec<f64> = runs
                .iter()
                .filter_map(|r| measure_of(r, &t.measure))
                .collect();
            let n = xs.len();
            let (mean, sem) = if n == 0 {
                (0.0, 0.0)
            } else {
                let m = xs.iter().sum::<f64>() / n as f64;
                let sd = if n > 1 {
                    (xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
                } else {
                    0.0
                };
                (m, sd / (n as f64).sqrt())
            };
            let r = (mean - t.value) / t.value;
            j += r * r;
            var += (2.0 * r * sem / t.value).powi(2);
            measured.push((mean, sem, n));
        }
        let nt = targets.len() as f64;
        out.push(Evaluated {
            stage: stage.into(),
            values,
            measured,
            objective: j / nt,
            objective_sd: var.sqrt() / nt,
            runs: runs.len(),
            invaded: runs.iter().filter(|r| r.invaded).count(),
        });
    }
    Ok(out)
}

fn sweep_for(
    name: &str,
    base: &Config,
    params: &[FreeParam],
    ranges: &[(f64, f64)],
    grid: usize,
    replicates: usize,
) -> SweepSpec {
    let axes = params
        .iter()
        .zip(ranges)
        .map(|(p, &(lo, hi))| {
            (
                p.key.clone(),
                grid_values(lo, hi, grid)
                    .into_iter()
                    .map(toml::Value::Float)
                    .collect(),
            )
        })
        .collect();
    SweepSpec::new(name, base.clone(), axes, replicates, 1)
}

/// Runs the calibration into `out` and returns it (also written as calibration.json/.md and
/// landscape.png/.svg).
#[allow(clippy::too_many_arguments)]
pub fn calibrate(
    base: &Config,
    targets: &[Target],
    params: &[FreeParam],
    grid: usize,
    replicates: usize,
    refine: usize,
    out: &Path,
    jobs: usize,
    progress: bool,
) -> Result<Calibration> {
    if targets.is_empty() || params.is_empty() {
        bail!("give at least one --target and one --param");
    }
    check_grid(base, params, grid, replicates)?;
    let started = std::time::Instant::now();
    let mut ranges: Vec<(f64, f64)> = params.iter().map(|p| (p.lo, p.hi)).collect();
    let mut all = Vec::new();
    for stage in 0..=refine {
        let name = if stage == 0 {
            "coarse".to_string()
        } else {
            format!("refine-{stage}")
        };
        let dir = out.join(&name);
        let spec = sweep_for(
            &format!("calibrate-{name}"),
            base,
            params,
            &ranges,
            grid,
            replicates,
        );
        let opts = SweepOptions {
            jobs,
            progress,
            figures: Some(crate::figures::draw_all),
            ..SweepOptions::default()
        };
        run_sweep_with(&spec, &dir, &opts).with_context(|| format!("the {name} sweep failed"))?;
        let ev = evaluate(&dir, &name, params, targets)?;
        all.extend(ev);
        let best = all
            .iter()
            .min_by(|a, b| a.objective.total_cmp(&b.objective))
            .ok_or_else(|| anyhow!("no run of the {name} sweep succeeded"))?;
        // Next stage: ± one step of this stage's grid around the best, inside the search range.
        ranges = params
            .iter()
            .zip(&ranges)
            .zip(&best.values)
            .map(|((p, &(lo, hi)), &b)| {
                let step = (hi - lo) / (grid.max(2) - 1) as f64;
                ((b - step).max(p.lo), (b + step).min(p.hi))
            })
            .collect();
    }
    let best = all
        .iter()
        .min_by(|a, b| a.objective.total_cmp(&b.objective))
        .cloned()
        .expect("non-empty");
    let uncertainty = params
        .iter()
        .enumerate()
        .map(|(k, _)| {
            let compatible = all.iter().filter(|e| {
                e.objective - best.objective
                    <= 2.0 * (best.objective_sd.powi(2) + e.objective_sd.powi(2)).sqrt()
            });
            let (lo, hi) = compatible.fold((f64::MAX, f64::MIN), |(lo, hi), e| {
                (lo.min(e.values[k]), hi.max(e.values[k]))
            });
            (best.values[k], lo, hi)
        })
        .collect();
    let cal = Calibration {
        targets: targets.to_vec(),
        params: params.to_vec(),
        replicates,
        grid,
        best,
        uncertainty,
        points: all,
        wall_time_s: started.elapsed().as_secs_f64(),
        base_variant: microcolony_sweep::record::model_variant(base),
    };
    std::fs::create_dir_all(out)?;
    std::fs::write(
        out.join("calibration.json"),
        serde_json::to_string_pretty(&cal)?,
    )?;
    std::fs::write(out.join("calibration.md"), markdown(&cal))?;
    landscape(&cal, &out.join("landscape"))?;
    Ok(cal)
}

fn markdown(c: &Calibration) -> String {
    let mut s = String::from("# Calibration\n\n");
    s.push_str(&format!(
        "Model variant: `{}`. {} replicates per point, grid of {} per parameter, wall time {:.0} s.\n\n",
        c.base_variant, c.replicates, c.grid, c.wall_time_s
    ));
    s.push_str("Targets: ");
    s.push_str(
        &c.targets
            .iter()
            .map(|t| format!("{} = {}", t.measure, t.value))
            .collect::<Vec<_>>()
            .join(", "),
    );
    s.push_str("\n\n| parameter | best | compatible range (J within 2σ of the best) | searched |\n|---|---|---|---|\n");
    for (p, (b, lo, hi)) in c.params.iter().zip(&c.uncertainty) {
        s.push_str(&format!(
            "| `{}` | {:.4} | {:.4} – {:.4} | {} – {} |\n",
            p.key, b, lo, hi, p.lo, p.hi
        ));
    }
    s.push_str(&format!(
        "\nBest objective J = {:.4} ± {:.4} (mean squared relative error over the targets; 0 is a perfect match).\n\n",
        c.best.objective, c.best.objective_sd
    ));
    s.push_str("## Every point\n\n| stage | ");
    s.push_str(
        &c.params
            .iter()
            .map(|p| format!("`{}`", p.key))
            .collect::<Vec<_>>()
            .join(" | "),
    );
    for t in &c.targets {
        s.push_str(&format!(" | {} (target {})", t.measure, t.value));
    }
    s.push_str(" | invaded | J |\n|");
    for _ in 0..(c.params.len() + c.targets.len() + 3) {
        s.push_str("---|");
    }
    s.push('\n');
    let mut pts = c.points.clone();
    pts.sort_by(|a, b| a.objective.total_cmp(&b.objective));
    for e in &pts {
        s.push_str(&format!("| {} | ", e.stage));
        s.push_str(
            &e.values
                .iter()
                .map(|v| format!("{v:.4}"))
                .collect::<Vec<_>>()
                .join(" | "),
        );
        for (m, sem, n) in &e.measured {
            s.push_str(&format!(" | {m:.4} ± {sem:.2} ({n})"));
        }
        s.push_str(&format!(
            " | {}/{} | {:.4} ± {:.4} |\n",
            e.invaded, e.runs, e.objective, e.objective_sd
        ));
    }
    s
}

/// One panel per free parameter: J against that parameter, one line per value combination of
/// the others (coarse stage), refinement points as marks, the best point as a star.
fn landscape(c: &Calibration, stem: &Path) -> Result<Vec<PathBuf>> {
    let mut panels = Vec::new();
    for (k, p) in c.params.iter().enumerate() {
        let mut groups: BTreeMap<String, Vec<(f64, f64, Option<f64>)>> = BTreeMap::new();
        let mut marks = Vec::new();
        for e in &c.points {
            let y = e.objective.max(1e-6);
            if e.stage == "coarse" {
                let others: Vec<String> = c
                    .params
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| *i != k)
                    .map(|(i, q)| format!("{} = {:.3}", q.key, e.values[i]))
                    .collect();
                groups.entry(others.join(", ")).or_default().push((
                    e.values[k],
                    y,
                    Some(e.objective_sd),
                ));
            } else {
                marks.push(Mark {
                    x: e.values[k],
                    y,
                    label: None,
                    color: PALETTE[7],
                    kind: MarkKind::Cross,
                });
            }
        }
        marks.push(Mark {
            x: c.best.values[k],
            y: c.best.objective.max(1e-6),
            label: Some("best".into()),
            color: PALETTE[1],
            kind: MarkKind::Triangle,
        });
        let lines = groups
            .into_iter()
            .enumerate()
            .map(|(g, (label, mut pts))| {
                pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                let mut l = Line::new(
                    if label.is_empty() {
                        "coarse grid".to_string()
                    } else {
                        label
                    },
                    PALETTE[g % 8],
                    Dash::Solid,
                );
                l.points = pts;
                l.markers = true;
                l
            })
            .collect();
        panels.push(Panel {
            title: format!("objective against {}", p.key),
            x_label: p.key.clone(),
            y_label: "J (mean squared relative error)".into(),
            lines,
            marks,
            log_y: true,
            ..Panel::default()
        });
    }
    let fig = Figure {
        title: format!(
            "Calibration landscape: {}",
            c.targets
                .iter()
                .map(|t| format!("{} = {}", t.measure, t.value))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        cols: c.params.len().min(3),
        panels,
        panel_size: (560, 420),
    };
    fig.save(stem)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parsing() {
        let t = parse_target("cells=250").unwrap();
        assert_eq!((t.measure.as_str(), t.value), ("cells", 250.0));
        assert!(parse_target("cells").is_err());
        assert!(parse_target("speed=3")
            .unwrap_err()
            .to_string()
            .contains("unknown"));
        let p = parse_param("surface_friction.k0=0.2:1.4").unwrap();
        assert_eq!((p.lo, p.hi), (0.2, 1.4));
        assert!(parse_param("k0=2:1").is_err());
        assert_eq!(grid_values(0.0, 1.0, 3), vec![0.0, 0.5, 1.0]);
    }

    #[test]
    fn degenerate_grids_are_refused() {
        let base = Config::default();
        let k0 = parse_param("surface_friction.k0=0.3:1.2").unwrap();
        let e = |grid, reps, params: &[FreeParam]| {
            check_grid(&base, params, grid, reps)
                .unwrap_err()
                .to_string()
        };
        assert!(e(0, 3, std::slice::from_ref(&k0)).contains("at least 2 points"));
        assert!(e(1, 3, std::slice::from_ref(&k0)).contains("at least 2 points"));
        assert!(e(4, 0, std::slice::from_ref(&k0)).contains("at least one seed"));
        assert!(e(4, 3, &[k0.clone(), k0.clone()]).contains("given twice"));
        let outside = parse_param("surface_friction.k0=-1:1").unwrap();
        assert!(e(4, 3, &[outside]).contains("surface_friction.k0"));
        let params: Vec<FreeParam> = [
            "cell.youngs_modulus_kpa=100:500",
            "surface_friction.k0=0.3:1.2",
            "dynamics.vertical_drag=0.05:0.2",
        ]
        .iter()
        .map(|p| parse_param(p).unwrap())
        .collect();
        assert!(e(64, 3, &params).contains("runs per stage"));
        assert!(check_grid(&base, &[k0], 4, 3).is_ok());
    }
}
