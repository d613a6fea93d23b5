//! `sweep status`: where a sweep folder stands, per point: done, failed, running, missing,
//! and why the failed runs failed. Read-only; safe while shards are running.

use crate::one_run::describe_point;
use crate::record::{self, Status};
use crate::shard::{self, ClaimInfo};
use crate::spec::{RunTask, SweepSpec};
use anyhow::{Context, Result};
use std::path::Path;

/// The state of one run.
#[derive(Clone, Debug, PartialEq)]
pub enum RunState {
    Ok,
    Failed(String),
    /// Claimed by a live process (none: the claim is unreadable, being written).
    Running(Option<ClaimInfo>),
    /// No result; `stale_claim` when a dead process left its claim (the next sweep takes it).
    Missing {
        stale_claim: bool,
    },
}

/// One point's counts.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PointStatus {
    pub label: String,
    pub runs: usize,
    pub ok: usize,
    pub failed: usize,
    pub running: usize,
    pub missing: usize,
}

/// A sweep folder's state.
#[derive(Clone, Debug)]
pub struct SweepStatus {
    pub name: String,
    pub points: Vec<PointStatus>,
    /// Every run with its state, in the sweep's order.
    pub runs: Vec<(RunTask, RunState)>,
}

/// The state of the run `task` in `out`: a record of its configuration is done or failed (a
/// record of another configuration counts as missing); otherwise a live claim is running.
pub fn run_state(out: &Path, task: &RunTask) -> RunState {
    if let Ok(rec) = record::read_record(&record::record_path(out, &task.id)) {
        if rec.config_fingerprint == task.fingerprint {
            return match rec.status {
                Status::Ok => RunState::Ok,
                Status::Failed => RunState::Failed(rec.message.unwrap_or_default()),
            };
        }
    }
    match shard::inspect(&shard::claim_path(out, &task.id)) {
        Some(found) if !found.stale => RunState::Running(found.info),
        Some(_) => RunState::Missing { stale_claim: true },
        None => RunState::Missing { stale_claim: false },
    }
}

/// Reads `<out>/sweep.toml` and the state of every run.
pub fn status(out: &Path) -> Result<SweepStatus> {
    let file = out.join("sweep.toml");
    if !file.exists() {
        anyhow::bail!(
            "{} has no sweep.toml: it is not a sweep folder (give the --out folder of a sweep)",
            out.display()
        );
    }
    let spec = SweepSpec::from_file(&file).with_context(|| format!("reading {}", out.display()))?;
    Ok(status_of(&spec, out))
}

/// The state of `spec`'s runs in `out`.
pub fn status_of(spec: &SweepSpec, out: &Path) -> SweepStatus {
    let points = spec.points();
    let mut per: Vec<PointStatus> = points
        .iter()
        .map(|p| PointStatus {
            label: match &p.variant {
                Some(v) => format!("{v}: {}", describe_point(p)),
                None => describe_point(p),
            },
            ..PointStatus::default()
        })
        .collect();
    let mut runs = Vec::new();
    for t in spec.tasks() {
        let state = run_state(out, &t);
        let p = &mut per[t.point];
        p.runs += 1;
        match &state {
            RunState::Ok => p.ok += 1,
            RunState::Failed(_) => p.failed += 1,
            RunState::Running(_) => p.running += 1,
            RunState::Missing { .. } => p.missing += 1,
        }
        runs.push((t, state));
    }
    SweepStatus {
        name: spec.name.clone(),
        points: per,
        runs,
    }
}

impl SweepStatus {
    /// Totals: (runs, ok, failed, running, missing).
    pub fn totals(&self) -> (usize, usize, usize, usize, usize) {
        self.points.iter().fold((0, 0, 0, 0, 0), |a, p| {
            (
                a.0 + p.runs,
                a.1 + p.ok,
                a.2 + p.failed,
                a.3 + p.running,
                a.4 + p.missing,
            )
        })
    }

    /// The table `microcolony sweep status` prints: one row per point, a total, then the
    /// running runs (who has them) and the failures with their reasons.
    pub fn to_table(&self) -> String {
        let width = self
            .points
            .iter()
            .map(|p| p.label.chars().count())
            .max()
            .unwrap_or(5)
            .max(5);
        let mut s = format!(
            "{:<width$}  {:>5} {:>7} {:>7} {:>7} {:>7}\n",
            "point", "runs", "done", "failed", "running", "missing"
        );
        let row = |label: &str, r: usize, o: usize, f: usize, run: usize, m: usize| {
            format!("{label:<width$}  {r:>5} {o:>7} {f:>7} {run:>7} {m:>7}\n")
        };
        for p in &self.points {
            s += &row(&p.label, p.runs, p.ok, p.failed, p.running, p.missing);
        }
        let (r, o, f, run, m) = self.totals();
        s += &row("total", r, o, f, run, m);
        let stale = self
            .runs
            .iter()
            .filter(|(_, st)| *st == RunState::Missing { stale_claim: true })
            .count();
        if stale > 0 {
            s += &format!(
                "\n{stale} missing run(s) hold a claim of a process that is gone; the next sweep or shard takes them over.\n"
            );
        }
        let running: Vec<_> = self
            .runs
            .iter()
            .filter_map(|(t, st)| match st {
                RunState::Running(info) => Some((t, info)),
                _ => None,
            })
            .collect();
        if !running.is_empty() {
            s += "\nrunning:\n";
            for (t, info) in running {
                s += &match info {
                    Some(i) => format!(
                        "  {}  on {} (process {}{})\n",
                        t.id,
                        i.host,
                        i.pid,
                        i.job
                            .as_ref()
                            .map(|j| format!(", Slurm job {j}"))
                            .unwrap_or_default()
                    ),
                    None => format!("  {}\n", t.id),
                };
            }
        }
        let failures: Vec<_> = self
            .runs
            .iter()
            .filter_map(|(t, st)| match st {
                RunState::Failed(m) => Some((t, m)),
                _ => None,
            })
            .collect();
        if !failures.is_empty() {
            s += "\nfailed (rerun with --retry-failed to redo them):\n";
            for (t, m) in failures {
                s += &format!("  {}: {m}\n", t.id);
            }
        }
        s
    }
}
