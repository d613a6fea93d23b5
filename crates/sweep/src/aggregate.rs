//! Aggregation of run files into per-point statistics: `points.csv` (tidy, one row per point and
//! measure), `profiles.csv` (mean radial density profile per point) and `runs.csv` (one row per
//! run).
//!
//! Counting rule: measures recorded at invasion (area, d_inv, density, cells, t_inv, mean cell
//! area, distance from the contact point) average the successful runs that invaded; the doubling
//! time averages the successful runs whose growth curve could be fitted, invaded or not;
//! `invaded_fraction` is the mean of 1 (invaded) / 0 (not) over the successful runs. Failed runs
//! count in no mean; they are counted in `failed`. Runs of the sweep without a result file (or
//! with a result of another configuration) are counted in `missing`.

use crate::record::{self, RunRecord, Status};
use crate::spec::{config_value, plain, SweepSpec};
use anyhow::{bail, Context, Result};
use std::collections::BTreeMap;
use std::path::Path;

/// Mean, standard deviation (n − 1), standard error and count of one measure at one point.
#[derive(Clone, Debug, PartialEq)]
pub struct MeasureStats {
    pub measure: String,
    pub mean: Option<f64>,
    pub sd: Option<f64>,
    pub sem: Option<f64>,
    pub n: usize,
}

/// Mean radial density in one annulus (fractions of √(A/π)).
#[derive(Clone, Debug, PartialEq)]
pub struct ProfileStats {
    pub r_lo: f64,
    pub r_hi: f64,
    pub mean: Option<f64>,
    pub sem: Option<f64>,
    pub n: usize,
}

/// Statistics of one point.
#[derive(Clone, Debug, PartialEq)]
pub struct PointStats {
    pub point_key: String,
    pub variant: Option<String>,
    /// A value for every varied key (strings unquoted; empty if unknown).
    pub params: Vec<(String, String)>,
    /// Runs of the point in the sweep (0 when aggregated without the sweep file).
    pub runs: usize,
    pub ok: usize,
    pub failed: usize,
    pub missing: usize,
    pub invaded: usize,
    pub measures: Vec<MeasureStats>,
    pub profile: Vec<ProfileStats>,
    /// Messages of the failed runs (first few).
    pub failures: Vec<String>,
    /// Names the model variant (from the first run with a configuration).
    pub model_variant: String,
}

impl PointStats {
    pub fn measure(&self, name: &str) -> Option<&MeasureStats> {
        self.measures.iter().find(|m| m.measure == name)
    }
    pub fn mean(&self, name: &str) -> Option<f64> {
        self.measure(name).and_then(|m| m.mean)
    }
    pub fn param(&self, key: &str) -> Option<&str> {
        self.params
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }
}

/// The measures of `points.csv`: (name, unit, defined without invasion).
pub const MEASURES: &[(&str, &str, bool)] = &[
    ("area_at_invasion_um2", "µm²", false),
    ("d_inv", "-", false),
    ("density_per_um2", "cells/µm²", false),
    ("cells_at_invasion", "cells", false),
    ("t_inv_min", "min", false),
    ("mean_cell_area_um2", "µm²", false),
    ("distance_from_contact_um", "µm", false),
    ("doubling_time_min", "min", true),
    ("invaded_fraction", "-", true),
];

fn measure_value(r: &RunRecord, name: &str) -> Option<f64> {
    match name {
        "area_at_invasion_um2" => r.area_at_invasion_um2,
        "d_inv" => r.d_inv,
        "density_per_um2" => r.density_per_um2,
        "cells_at_invasion" => r.cells_at_invasion.map(|c| c as f64),
        "t_inv_min" => r.t_inv_min,
        "mean_cell_area_um2" => r.mean_cell_area_um2,
        "distance_from_contact_um" => r.distance_from_contact_um,
        "doubling_time_min" => r.doubling_time_min,
        "invaded_fraction" => Some(if r.invaded { 1.0 } else { 0.0 }),
        _ => None,
    }
}

/// (mean, sd, sem, n) of finite values; sd and sem need n ≥ 2.
pub fn stats(values: &[f64]) -> (Option<f64>, Option<f64>, Option<f64>, usize) {
    let v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    let n = v.len();
    if n == 0 {
        return (None, None, None, 0);
    }
    let mean = v.iter().sum::<f64>() / n as f64;
    if n == 1 {
        return (Some(mean), None, None, 1);
    }
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    let sd = var.sqrt();
    (Some(mean), Some(sd), Some(sd / (n as f64).sqrt()), n)
}

fn point_stats(
    key: &str,
    variant: Option<String>,
    params: Vec<(String, String)>,
    runs: usize,
    recs: &[&RunRecord],
    with_contact: bool,
) -> PointStats {
    let ok: Vec<&RunRecord> = recs
        .iter()
        .copied()
        .filter(|r| r.status == Status::Ok)
        .collect();
    let failed: Vec<&RunRecord> = recs
        .iter()
        .copied()
        .filter(|r| r.status == Status::Failed)
        .collect();
    let invaded: Vec<&RunRecord> = ok.iter().copied().filter(|r| r.invaded).collect();
    let mut measures = Vec::new();
    for &(name, _, without_invasion) in MEASURES {
        if name == "distance_from_contact_um" && !with_contact {
            continue;
        }
        let pool = if without_invasion { &ok } else { &invaded };
        let vals: Vec<f64> = pool.iter().filter_map(|r| measure_value(r, name)).collect();
        let (mean, sd, sem, n) = stats(&vals);
        measures.push(MeasureStats {
            measure: name.to_string(),
            mean,
            sd,
            sem,
            n,
        });
    }
    let mut profile = Vec::new();
    if let Some(first) = invaded.iter().find_map(|r| r.invasion.as_ref()) {
        for (b, bin) in first.radial_profile.iter().enumerate() {
            let vals: Vec<f64> = invaded
                .iter()
                .filter_map(|r| r.invasion.as_ref())
                .filter_map(|i| i.radial_profile.get(b).map(|p| p.density_per_um2))
                .collect();
            let (mean, _, sem, n) = stats(&vals);
            profile.push(ProfileStats {
                r_lo: bin.r_lo,
                r_hi: bin.r_hi,
                mean,
                sem,
                n,
            });
        }
    }
    let present = recs.len();
    PointStats {
        point_key: key.to_string(),
        variant,
        params,
        runs,
        ok: ok.len(),
        failed: failed.len(),
        missing: runs.saturating_sub(present),
        invaded: invaded.len(),
        measures,
        profile,
        failures: failed
            .iter()
            .take(5)
            .map(|r| format!("{}: {}", r.id, r.message.clone().unwrap_or_default()))
            .collect(),
        model_variant: recs
            .iter()
            .map(|r| r.model_variant.clone())
            .find(|m| !m.is_empty())
            .unwrap_or_default(),
    }
}

/// The sweep stored in `<out>/sweep.toml`, if any.
pub fn stored_spec(out: &Path) -> Result<Option<SweepSpec>> {
    let p = out.join("sweep.toml");
    if !p.exists() {
        return Ok(None);
    }
    Ok(Some(SweepSpec::from_file(&p)?))
}

/// Statistics of every point, from the stored sweep (point order, `missing`) or, without
/// `sweep.toml`, from the run files alone (grouped by point key).
pub fn collect(out: &Path) -> Result<(Vec<PointStats>, Vec<RunRecord>, Vec<String>)> {
    if !out.is_dir() {
        bail!(
            "{} does not exist; give the folder a sweep wrote to (the --out of `microcolony sweep`)",
            out.display()
        );
    }
    let (recs, bad) = record::read_all(out)?;
    let mut warnings: Vec<String> = bad
        .iter()
        .map(|(p, e)| format!("skipped {}: {e}", p.display()))
        .collect();
    let with_contact = has_contact(&recs);
    let points = match stored_spec(out)? {
        Some(spec) => points_of_spec(&spec, out, &recs, with_contact, &mut warnings),
        None => points_of_records(&recs, with_contact),
    };
    Ok((points, recs, warnings))
}

/// Whether the runs have a contact point (two founders): then the distance from it is a measure.
fn has_contact(recs: &[RunRecord]) -> bool {
    recs.iter().any(|r| r.distance_from_contact_um.is_some())
        || recs.iter().any(|r| {
            r.config
                .as_ref()
                .and_then(|c| {
                    c.get("start")?
                        .get("founders")?
                        .as_str()
                        .map(|s| s == "two")
                })
                .unwrap_or(false)
        })
}

/// The points of the stored sweep in its order, each from the records of its tasks whose
/// configuration is still the sweep's; warns of stale and foreign records.
fn points_of_spec(
    spec: &SweepSpec,
    out: &Path,
    recs: &[RunRecord],
    with_contact: bool,
    warnings: &mut Vec<String>,
) -> Vec<PointStats> {
    let by_id: BTreeMap<&str, &RunRecord> = recs.iter().map(|r| (r.id.as_str(), r)).collect();
    let mut points = Vec::new();
    let keys = spec.varied_keys();
    let pts = spec.points();
    let tasks = spec.tasks();
    let mut used = 0usize;
    for (pi, p) in pts.iter().enumerate() {
        let mut mine = Vec::new();
        let mut stale = 0;
        for t in tasks.iter().filter(|t| t.point == pi) {
            if let Some(r) = by_id.get(t.id.as_str()) {
                if r.config_fingerprint == t.fingerprint {
                    mine.push(*r);
                } else {
                    stale += 1;
                }
            }
        }
        used += mine.len() + stale;
        if stale > 0 {
            warnings.push(format!(
                "{stale} result(s) of point {} came from another configuration and were not counted (rerun the sweep with --rerun-changed)",
                if p.key.is_empty() { "base" } else { &p.key }
            ));
        }
        let params = keys
            .iter()
            .map(|k| {
                let v = p
                    .params
                    .iter()
                    .find(|(pk, _)| pk == k)
                    .map(|(_, v)| plain(v))
                    .or_else(|| {
                        p.config
                            .as_ref()
                            .ok()
                            .and_then(|c| config_value(c, k))
                            .map(|v| plain(&v))
                    })
                    .unwrap_or_default();
                (k.clone(), v)
            })
            .collect();
        points.push(point_stats(
            &p.key,
            p.variant.clone(),
            params,
            spec.replicates,
            &mine,
            with_contact,
        ));
    }
    let extra = recs.len() - used;
    if extra > 0 {
        warnings.push(format!(
            "{extra} run file(s) in {} belong to no run of the current sweep.toml (other points, replicates or configurations) and were not counted",
            record::runs_dir(out).display()
        ));
    }
    points
}

/// Without sweep.toml: the records grouped by point key, in the order first seen.
fn points_of_records(recs: &[RunRecord], with_contact: bool) -> Vec<PointStats> {
    let mut points = Vec::new();
    let mut keys: Vec<String> = Vec::new();
    let mut groups: Vec<(String, Vec<&RunRecord>)> = Vec::new();
    for r in recs {
        for (k, _) in &r.params {
            if !keys.contains(k) {
                keys.push(k.clone());
            }
        }
        match groups.iter_mut().find(|(k, _)| *k == r.point_key) {
            Some(g) => g.1.push(r),
            None => groups.push((r.point_key.clone(), vec![r])),
        }
    }
    for (key, rs) in groups {
        let params = keys
            .iter()
            .map(|k| {
                let v = rs[0]
                    .params
                    .iter()
                    .find(|(pk, _)| pk == k)
                    .map(|(_, v)| v.trim_matches('"').to_string())
                    .unwrap_or_default();
                (k.clone(), v)
            })
            .collect();
        let n = rs.len();
        points.push(point_stats(
            &key,
            rs[0].variant.clone(),
            params,
            n,
            &rs,
            with_contact,
        ));
    }
    points
}

fn num(x: Option<f64>) -> String {
    match x {
        Some(v) if v.is_finite() => format!("{v}"),
        _ => String::new(),
    }
}

/// Aggregates `<out>/runs/*.json` into `points.csv`, `profiles.csv` and `runs.csv` in `out`.
pub fn aggregate(out: &Path) -> Result<Vec<PointStats>> {
    let (points, recs, warnings) = collect(out)?;
    for w in &warnings {
        eprintln!("warning: {w}");
    }
    write_points_csv(out, &points)?;
    write_profiles_csv(out, &points)?;
    write_runs_csv(out, &recs)?;
    Ok(points)
}

fn header_params(points: &[PointStats]) -> (bool, Vec<String>) {
    let variant = points.iter().any(|p| p.variant.is_some());
    let keys = points
        .first()
        .map(|p| p.params.iter().map(|(k, _)| k.clone()).collect())
        .unwrap_or_default();
    (variant, keys)
}

fn csv_bytes(rows: Vec<Vec<String>>) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.write_record(&r)?;
    }
    w.into_inner().context("could not write CSV")
}

fn lead(p: &PointStats, variant: bool) -> Vec<String> {
    let mut row = Vec::new();
    if variant {
        row.push(p.variant.clone().unwrap_or_default());
    }
    row.extend(p.params.iter().map(|(_, v)| v.clone()));
    row
}

/// `points.csv`: variant (if any), one column per varied key, measure, mean, sem, sd, n, failed,
/// missing.
pub fn write_points_csv(out: &Path, points: &[PointStats]) -> Result<()> {
    let (variant, keys) = header_params(points);
    let mut header = Vec::new();
    if variant {
        header.push("variant".to_string());
    }
    header.extend(keys);
    for h in ["measure", "mean", "sem", "sd", "n", "failed", "missing"] {
        header.push(h.into());
    }
    let mut rows = vec![header];
    for p in points {
        for m in &p.measures {
            let mut row = lead(p, variant);
            row.push(m.measure.clone());
            row.push(num(m.mean));
            row.push(num(m.sem));
            row.push(num(m.sd));
            row.push(m.n.to_string());
            row.push(p.failed.to_string());
            row.push(p.missing.to_string());
            rows.push(row);
        }
    }
    record::write_atomic(&out.join("points.csv"), &csv_bytes(rows)?)
}

/// `profiles.csv`: the mean radial density profile of every point.
pub fn write_profiles_csv(out: &Path, points: &[PointStats]) -> Result<()> {
    let (variant, keys) = header_params(points);
    let mut header = Vec::new();
    if variant {
        header.push("variant".to_string());
    }
    header.extend(keys);
    for h in ["r_lo", "r_hi", "density_mean", "density_sem", "n"] {
        header.push(h.into());
    }
    let mut rows = vec![header];
    for p in points {
        for b in &p.profile {
            let mut row = lead(p, variant);
            row.push(format!("{}", b.r_lo));
            row.push(format!("{}", b.r_hi));
            row.push(num(b.mean));
            row.push(num(b.sem));
            row.push(b.n.to_string());
            rows.push(row);
        }
    }
    record::write_atomic(&out.join("profiles.csv"), &csv_bytes(rows)?)
}

/// `runs.csv`: one row per run file.
pub fn write_runs_csv(out: &Path, recs: &[RunRecord]) -> Result<()> {
    let mut keys: Vec<String> = Vec::new();
    for r in recs {
        for (k, _) in &r.params {
            if !keys.contains(k) {
                keys.push(k.clone());
            }
        }
    }
    let mut header: Vec<String> = vec!["id".into(), "variant".into()];
    header.extend(keys.iter().cloned());
    for h in [
        "replicate",
        "seed",
        "status",
        "invaded",
        "stop_reason",
        "t_inv_min",
        "cells_at_invasion",
        "area_at_invasion_um2",
        "d_inv",
        "density_per_um2",
        "mean_cell_area_um2",
        "distance_from_contact_um",
        "doubling_time_min",
        "fit_method",
        "final_cells",
        "final_time_min",
        "wall_time_s",
        "message",
    ] {
        header.push(h.into());
    }
    let mut rows = vec![header];
    for r in recs {
        let mut row = vec![r.id.clone(), r.variant.clone().unwrap_or_default()];
        for k in &keys {
            row.push(
                r.params
                    .iter()
                    .find(|(pk, _)| pk == k)
                    .map(|(_, v)| v.trim_matches('"').to_string())
                    .unwrap_or_default(),
            );
        }
        row.push(r.replicate.to_string());
        row.push(r.seed.to_string());
        row.push(record::name(&r.status));
        row.push(r.invaded.to_string());
        row.push(r.stop_reason.clone().unwrap_or_default());
        row.push(num(r.t_inv_min));
        row.push(
            r.cells_at_invasion
                .map(|c| c.to_string())
                .unwrap_or_default(),
        );
        row.push(num(r.area_at_invasion_um2));
        row.push(num(r.d_inv));
        row.push(num(r.density_per_um2));
        row.push(num(r.mean_cell_area_um2));
        row.push(num(r.distance_from_contact_um));
        row.push(num(r.doubling_time_min));
        row.push(r.fit.as_ref().map(|f| f.method.clone()).unwrap_or_default());
        row.push(r.final_cells.map(|c| c.to_string()).unwrap_or_default());
        row.push(num(r.final_time_min));
        row.push(format!("{:.3}", r.wall_time_s));
        row.push(r.message.clone().unwrap_or_default());
        rows.push(row);
    }
    record::write_atomic(&out.join("runs.csv"), &csv_bytes(rows)?)
}
