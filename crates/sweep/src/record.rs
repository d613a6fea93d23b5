//! One run's result file, `<out>/runs/<run-id>.json`, written atomically.

use anyhow::{Context, Result};
use microcolony::measure::Invasion;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Version of the run-file layout.
pub const RECORD_FORMAT: u32 = 1;

/// ok or failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    Ok,
    Failed,
}

/// The colony's area and cell count over time (one row per `run.sample_interval_min`, plus the
/// moment of stopping).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Series {
    pub time_min: Vec<f64>,
    pub cells: Vec<usize>,
    pub area_um2: Vec<f64>,
}

/// The growth fit of a run (its definition and the fit are in microcolony-analysis).
pub use microcolony_analysis::curve::GrowthFit;

/// Everything a run leaves behind.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    pub format: u32,
    pub id: String,
    pub sweep: String,
    /// Canonical key of the point (sorted `key=value` pairs).
    pub point_key: String,
    /// The point's settings in sweep order (key, TOML literal).
    pub params: Vec<(String, String)>,
    pub variant: Option<String>,
    pub replicate: usize,
    pub seed: u64,
    /// Hash of the complete configuration; a rerun with another fingerprint is a different run.
    pub config_fingerprint: String,
    pub status: Status,
    /// Why the run failed (failed runs only).
    pub message: Option<String>,
    pub invaded: bool,
    /// invasion, max_cells, max_minutes or numerical_failure (absent when the run could not start).
    pub stop_reason: Option<String>,
    /// The M9 record at the first invasion.
    pub invasion: Option<Invasion>,
    /// Convenience copies of the M9 measures (null without invasion).
    pub t_inv_min: Option<f64>,
    pub cells_at_invasion: Option<usize>,
    pub area_at_invasion_um2: Option<f64>,
    pub d_inv: Option<f64>,
    pub density_per_um2: Option<f64>,
    pub mean_cell_area_um2: Option<f64>,
    /// Two founders: distance of the invader from the contact point (the founders' midpoint), µm.
    pub distance_from_contact_um: Option<f64>,
    /// Doubling time of the colony area from the fit (min).
    pub doubling_time_min: Option<f64>,
    pub fit: Option<GrowthFit>,
    /// Why no doubling time could be fitted.
    pub fit_error: Option<String>,
    pub final_time_min: Option<f64>,
    pub final_cells: Option<usize>,
    pub steps: u64,
    pub wall_time_s: f64,
    /// Names the variant of the model that produced the result (friction schemes etc.).
    pub model_variant: String,
    pub series: Series,
    /// The complete configuration of the run (JSON of the TOML configuration).
    pub config: Option<serde_json::Value>,
}

/// A short description of the model choices that change results (MODEL.md M13).
pub fn model_variant(c: &microcolony::Config) -> String {
    c.variant()
}

pub use microcolony::config::name;

/// `<out>/runs`.
pub fn runs_dir(out: &Path) -> PathBuf {
    out.join("runs")
}

/// `<out>/runs/<id>.json`.
pub fn record_path(out: &Path, id: &str) -> PathBuf {
    runs_dir(out).join(format!("{id}.json"))
}

/// This machine's name (for claims and temporary files of processes on several nodes), with
/// every character but letters, digits, `-` and `_` replaced by `_` so it fits in a file name.
pub fn hostname() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|h| {
            h.trim()
                .chars()
                .map(|c| {
                    if c.is_ascii_alphanumeric() || c == '-' {
                        c
                    } else {
                        '_'
                    }
                })
                .collect::<String>()
        })
        .ok()
        .filter(|h| !h.is_empty())
        .unwrap_or_else(|| "localhost".into())
}

/// `PID@HOST` of this process: names its temporary files, so that a sweep on one node can tell
/// a live writer's file from a dead one's without touching another node's.
pub fn writer_tag() -> String {
    format!("{}@{}", std::process::id(), hostname())
}

/// True when the process `pid` runs on this machine.
pub fn pid_alive(pid: u32) -> bool {
    Path::new("/proc").join(pid.to_string()).exists()
}

/// A temporary file left by a writer that is gone: its `PID[@HOST]` names a dead process of
/// this machine, or (another machine's) it is older than an hour, far longer than any write.
pub fn is_stale_temporary(path: &Path) -> bool {
    let Some(name) = path.file_name().map(|n| n.to_string_lossy().to_string()) else {
        return false;
    };
    let stem = name.trim_end_matches(".tmp");
    let tag = stem.rsplit('.').next().unwrap_or("");
    let (pid, host) = match tag.split_once('@') {
        Some((p, h)) => (p, Some(h)),
        None => (tag, None),
    };
    let Ok(pid) = pid.parse::<u32>() else {
        return true;
    };
    match host {
        Some(h) if h != hostname() => std::fs::metadata(path)
            .and_then(|m| m.modified())
            .ok()
            .and_then(|t| t.elapsed().ok())
            .is_some_and(|age| age.as_secs() > 3600),
        _ => pid != std::process::id() && !pid_alive(pid),
    }
}

/// Writes `bytes` to `path` atomically: a uniquely named temporary file in the same folder,
/// flushed to disk, then renamed over `path` (a killed process leaves at most a `.tmp` file).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    static SERIAL: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let dir = path.parent().unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_else(|| "file".into());
    // The serial keeps two threads of this process apart (two writes of one file are never
    // concurrent here, but cheap insurance); PID@HOST keeps processes and nodes apart.
    let n = SERIAL.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = dir.join(format!(".{name}.{n}.{}.tmp", writer_tag()));
    {
        let mut f = std::fs::File::create(&tmp)
            .with_context(|| format!("could not create {}", tmp.display()))?;
        f.write_all(bytes)
            .with_context(|| format!("could not write {}", tmp.display()))?;
        f.sync_all().ok();
    }
    std::fs::rename(&tmp, path)
        .with_context(|| format!("could not move {} to {}", tmp.display(), path.display()))?;
    Ok(())
}

/// Writes a record to `<out>/runs/<id>.json`.
pub fn write_record(out: &Path, rec: &RunRecord) -> Result<()> {
    let json = serde_json::to_vec_pretty(rec).context("could not serialise a run record")?;
    write_atomic(&record_path(out, &rec.id), &json)
}

/// Reads one record.
pub fn read_record(path: &Path) -> Result<RunRecord> {
    let text = std::fs::read(path).with_context(|| format!("could not read {}", path.display()))?;
    serde_json::from_slice(&text).with_context(|| {
        format!(
            "{} is not a run record of this program (delete it to have the run redone)",
            path.display()
        )
    })
}

/// True for the leftovers of an interrupted write.
pub fn is_temporary(path: &Path) -> bool {
    path.file_name()
        .map(|n| n.to_string_lossy().ends_with(".tmp"))
        .unwrap_or(false)
}

/// Run files that could not be read: (path, why).
pub type Unreadable = Vec<(PathBuf, String)>;

/// Every record in `<out>/runs` (temporary files skipped), with the files that could not be read.
pub fn read_all(out: &Path) -> Result<(Vec<RunRecord>, Unreadable)> {
    let dir = runs_dir(out);
    let mut recs = Vec::new();
    let mut bad = Vec::new();
    if !dir.is_dir() {
        return Ok((recs, bad));
    }
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .with_context(|| format!("could not list {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().map(|e| e == "json").unwrap_or(false) && !is_temporary(p))
        .collect();
    paths.sort();
    for p in paths {
        match read_record(&p) {
            Ok(r) => recs.push(r),
            Err(e) => bad.push((p, format!("{e:#}"))),
        }
    }
    Ok((recs, bad))
}
