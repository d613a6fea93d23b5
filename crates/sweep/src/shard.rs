//! Shards and claims: how several processes (Slurm array tasks on any nodes that see one shared
//! folder) split a sweep and never do one run twice.
//!
//! **Partition.** Shard `I` of `N` (1-based) holds the runs whose rank in replicate-major order
//! (all points' replicate 0, then replicate 1, …) is `I − 1` modulo `N`: a function of the sweep
//! alone, never of which runs are done, with shard sizes differing by at most one and every shard
//! a mix of points (so slow points are spread).
//!
//! **Claims.** Before a run starts, its process creates `<out>/runs/<id>.claim` with
//! `create_new` (`O_CREAT|O_EXCL`, atomic on local disks and on NFS v3 and later); whoever
//! creates it does the run, writes the record, then removes the claim. A claim names its host,
//! process and Slurm job, and is touched every minute while the run lasts. A claim is stale when
//! its process is gone (same host), when it was made by an earlier life of the same Slurm task
//! (requeued), when `squeue` says its job no longer runs, or when it has not been touched for
//! [`STALE_AFTER`] (another host, no Slurm);
//! a stale claim is taken over by renaming it away (atomic: one process wins) and claiming anew.

use crate::record::{self, hostname, pid_alive};
use crate::spec::RunTask;
use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

/// How often a live claim is touched.
pub const HEARTBEAT: Duration = Duration::from_secs(60);

/// A claim of another host not touched for this long belongs to a dead process.
pub const STALE_AFTER: Duration = Duration::from_secs(600);

/// Shard `index` of `count`, 1-based.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// Parses `I/N` (1 ≤ I ≤ N).
    pub fn parse(text: &str) -> Result<Shard> {
        let bad = || {
            anyhow::anyhow!(
                "--shard {text:?} is not I/N with 1 <= I <= N (e.g. --shard 2/10, the second of ten shards)"
            )
        };
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// Whether `task` (of a sweep with `points` points) belongs to this shard.
    pub fn contains(&self, task: &RunTask, points: usize) -> bool {
        shard_of(task, points, self.count) == self.index
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// The shard (1-based) of `task` among `count` shards of a sweep with `points` points.
pub fn shard_of(task: &RunTask, points: usize, count: usize) -> usize {
    (task.replicate * points + task.point) % count + 1
}

/// The number of runs in each of `count` shards.
pub fn shard_sizes(tasks: &[RunTask], points: usize, count: usize) -> Vec<usize> {
    let mut sizes = vec![0; count];
    for t in tasks {
        sizes[shard_of(t, points, count) - 1] += 1;
    }
    sizes
}

/// `<out>/runs/<id>.claim`.
pub fn claim_path(out: &Path, id: &str) -> PathBuf {
    record::runs_dir(out).join(format!("{id}.claim"))
}

/// What a claim file says: who is doing the run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClaimInfo {
    pub host: String,
    pub pid: u32,
    /// `JOB_TASK` of a Slurm array task, or the Slurm job id, if any.
    pub job: Option<String>,
    /// Seconds since the Unix epoch when the run was claimed.
    pub since: u64,
}

impl ClaimInfo {
    fn mine() -> ClaimInfo {
        let job = match (
            std::env::var("SLURM_ARRAY_JOB_ID"),
            std::env::var("SLURM_ARRAY_TASK_ID"),
        ) {
            (Ok(j), Ok(t)) => Some(format!("{j}_{t}")),
            _ => std::env::var("SLURM_JOB_ID").ok(),
        };
        ClaimInfo {
            host: hostname(),
            pid: std::process::id(),
            job,
            since: SystemTime::now()
                .duration_since(SystemTime::UNIX_EPOCH)
                .map(|d| d.as_secs())
                .unwrap_or(0),
        }
    }
}

/// A claim this process holds; dropping it removes the file.
#[derive(Debug)]
pub struct Claim {
    path: PathBuf,
}

impl Claim {
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for Claim {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// The state of a claim file found on disk.
#[derive(Clone, Debug)]
pub struct Found {
    /// None: unreadable (being written, or damaged).
    pub info: Option<ClaimInfo>,
    /// Time since it was last touched.
    pub age: Duration,
    pub stale: bool,
}

/// Reads the claim at `path` (None: there is none).
pub fn inspect(path: &Path) -> Option<Found> {
    let meta = std::fs::metadata(path).ok()?;
    let age = meta
        .modified()
        .ok()
        .and_then(|t| t.elapsed().ok())
        .unwrap_or_default();
    let info: Option<ClaimInfo> = std::fs::read(path)
        .ok()
        .and_then(|b| serde_json::from_slice(&b).ok());
    let me = ClaimInfo::mine();
    let stale = match &info {
        Some(i) if i.host == me.host => i.pid != me.pid && !pid_alive(i.pid),
        // An earlier life of this very Slurm task (requeued, maybe onto another node).
        Some(i) if i.job.is_some() && i.job == me.job => true,
        Some(ClaimInfo { job: Some(j), .. }) => age > STALE_AFTER || slurm_job_gone(j),
        _ => age > STALE_AFTER,
    };
    Some(Found { info, age, stale })
}

/// True when Slurm says the job `id` no longer runs (false when squeue cannot tell).
fn slurm_job_gone(id: &str) -> bool {
    let Ok(out) = std::process::Command::new("squeue")
        .args(["-h", "-o", "%T", "-j", id])
        .output()
    else {
        return false;
    };
    if !out.status.success() {
        // squeue refuses ids it has forgotten; any other error (no controller) tells nothing.
        return String::from_utf8_lossy(&out.stderr).contains("Invalid job id");
    }
    let state = String::from_utf8_lossy(&out.stdout);
    !state.lines().any(|l| {
        matches!(
            l.trim(),
            "RUNNING" | "COMPLETING" | "CONFIGURING" | "SUSPENDED"
        )
    })
}

/// Claims the run `id`: Some(claim) when this process may do it, None when a live process has it.
pub fn try_claim(out: &Path, id: &str) -> Result<Option<Claim>> {
    let path = claim_path(out, id);
    for _ in 0..3 {
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&path)
        {
            Ok(mut f) => {
                let claim = Claim { path: path.clone() };
                let json = serde_json::to_vec(&ClaimInfo::mine()).expect("a claim serialises");
                f.write_all(&json)
                    .with_context(|| format!("could not write the claim {}", path.display()))?;
                return Ok(Some(claim));
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                let Some(found) = inspect(&path) else {
                    continue; // released meanwhile: try again
                };
                if !found.stale {
                    return Ok(None);
                }
                if !take_over(&path, id)? {
                    return Ok(None);
                }
            }
            Err(e) => {
                return Err(e).with_context(|| {
                    format!(
                        "could not create the claim {}; is the output folder writable?",
                        path.display()
                    )
                })
            }
        }
    }
    bail!(
        "could not claim the run {id} after three tries (another process keeps claiming and releasing it); rerun to continue"
    )
}

/// Moves a stale claim out of the way. Two processes may find it stale at once: the rename lets
/// one win; a winner that finds it moved a claim made in between (not the stale one) puts it
/// back. Returns whether the claim may be tried again.
fn take_over(path: &Path, id: &str) -> Result<bool> {
    let before = std::fs::read(path).unwrap_or_default();
    let grave = path.with_file_name(format!(".{id}.claim.stale.{}.tmp", record::writer_tag()));
    if std::fs::rename(path, &grave).is_err() {
        return Ok(true); // someone else moved it first; try to claim
    }
    let moved = std::fs::read(&grave).unwrap_or_default();
    if moved != before {
        // A fresh claim: put it back (hard_link never replaces one made meanwhile).
        let _ = std::fs::hard_link(&grave, path);
        let _ = std::fs::remove_file(&grave);
        return Ok(false);
    }
    std::fs::remove_file(&grave)
        .with_context(|| format!("could not remove the stale claim {}", grave.display()))?;
    Ok(true)
}

/// Marks claims as alive (their modification time is the heartbeat).
pub fn touch(paths: &[PathBuf]) {
    for p in paths {
        if let Ok(f) = std::fs::OpenOptions::new().write(true).open(p) {
            let _ = f.set_modified(SystemTime::now());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_and_refuse_nonsense() {
        assert_eq!(Shard::parse("2/5").unwrap(), Shard { index: 2, count: 5 });
        for bad in ["0/3", "4/3", "1/0", "x/2", "3", "-1/2"] {
            let e = Shard::parse(bad).unwrap_err().to_string();
            assert!(e.contains("I/N"), "{bad}: {e}");
        }
    }

    #[test]
    fn a_claim_is_exclusive_and_a_dead_process_claim_is_taken_over() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path();
        std::fs::create_dir_all(record::runs_dir(out)).unwrap();
        let first = try_claim(out, "r1").unwrap().expect("free");
        // Our own live claim is not stale: a second claim fails.
        assert!(try_claim(out, "r1").unwrap().is_none());
        drop(first);
        assert!(!claim_path(out, "r1").exists());
        // A claim of a process that is gone (a pid that cannot be running) is taken over.
        let dead = ClaimInfo {
            host: hostname(),
            pid: u32::MAX - 1,
            job: Some("7_1".into()),
            since: 0,
        };
        std::fs::write(claim_path(out, "r2"), serde_json::to_vec(&dead).unwrap()).unwrap();
        assert!(inspect(&claim_path(out, "r2")).unwrap().stale);
        let c = try_claim(out, "r2")
            .unwrap()
            .expect("stale claim taken over");
        let now: ClaimInfo = serde_json::from_slice(&std::fs::read(c.path()).unwrap()).unwrap();
        assert_eq!(now.pid, std::process::id());
        // A fresh claim of another host is respected.
        let other = ClaimInfo {
            host: "another-node".into(),
            pid: 1,
            job: None,
            since: 0,
        };
        std::fs::write(claim_path(out, "r3"), serde_json::to_vec(&other).unwrap()).unwrap();
        assert!(try_claim(out, "r3").unwrap().is_none());
    }
}
