//! Files a run writes: summary.json, timeseries.csv, cells.csv and the figure. Before the run,
//! the output folder is checked ([`prepare`]: it must be a folder that can be written, and
//! empty unless `--force` or `resume`). At the end everything is written into a hidden
//! temporary sibling folder `.NAME.partial-PID`, each file synced, then renamed into place one
//! by one (each rename atomic), so a failed run leaves no half-written file. The temporary
//! folder is removed on every error and on a panic; one left by a killed process is removed
//! by the next run beside it.

use crate::exit::IoFailure;
use anyhow::{Context, Result};
use microcolony::config::Config;
use microcolony::measure::{Invasion, Sample, SphereRow};
use microcolony::{Failure, Outcome, Simulation, StopReason};
use serde::Serialize;
use std::path::Path;

#[derive(Serialize, Debug, Clone)]
pub struct Summary {
    pub t_inv_min: Option<f64>,
    pub cells: usize,
    pub area_um2: f64,
    pub d_inv: Option<f64>,
    pub density_per_um2: f64,
    pub invaded: bool,
    pub stop_reason: StopReason,
    /// Why the run stopped as a numerical failure (then nothing here is a result).
    pub failure: Option<Failure>,
    pub failure_message: Option<String>,
    /// The friction solve over the run (decision 0012).
    pub friction_solve: FrictionSummary,
    pub seed: u64,
    /// The low-speed friction law and the other M13 choices that produced this result.
    pub variant: String,
    pub agarose_modulus_kpa: f64,
    pub friction_coefficient: f64,
    pub invasion: Option<Invasion>,
    /// The experimental analysis (two-segment fit of ln area) applied to this run's own
    /// timeseries, only where it can find a transition: the run invaded and grew on for
    /// `MIN_POST_INVASION_SAMPLES` samples (the sweeps' rule, `fit_growth`). Its
    /// `invasion_time` is the fitted break, not the simulated invasion: `curve_fit_meaning`.
    pub curve_fit: Option<microcolony_analysis::CurveFit>,
    pub curve_fit_error: Option<String>,
    /// What each fitted time means (decision 0024).
    pub curve_fit_meaning: String,
    /// The growth fit of the sweeps' run records (`fit_growth`): the doubling time by one rule.
    pub growth_fit: Option<microcolony_analysis::GrowthFit>,
    pub growth_fit_error: Option<String>,
    pub final_time_min: f64,
    pub final_cells: usize,
    pub steps: u64,
    pub sphere_steps: u64,
    pub wall_time_s: f64,
    pub sphere_steps_per_s: f64,
    pub threads: usize,
    pub version: String,
    pub config: Config,
}

/// The friction solves of a run, from the samples' per-interval statistics.
#[derive(Serialize, Debug, Clone, Default)]
pub struct FrictionSummary {
    /// dynamics.friction_tolerance (µm/h) and dynamics.friction_relative_tolerance: a sphere's
    /// solve is converged when its last change is below tolerance + relative_tolerance·|v|.
    pub tolerance: f64,
    pub relative_tolerance: f64,
    /// Mean and largest Gauss–Seidel sweeps per step (after the first sweep, only the spheres
    /// still moving by more than the tolerance are swept).
    pub mean_sweeps: f64,
    pub most_sweeps: u32,
    /// The largest final residual of a step (µm/h), and the steps that ended above the
    /// tolerance at dynamics.friction_max_sweeps.
    pub largest_residual: f64,
    pub unconverged_steps: u64,
}

impl FrictionSummary {
    pub fn of(samples: &[Sample], tolerance: f64, relative_tolerance: f64, steps: u64) -> Self {
        let mut f = FrictionSummary {
            tolerance,
            relative_tolerance,
            ..Default::default()
        };
        let mut weighted = 0.0;
        let mut prev_t = 0.0;
        for s in samples {
            f.most_sweeps = f.most_sweeps.max(s.friction_sweeps_max);
            f.largest_residual = f.largest_residual.max(s.friction_residual_max);
            f.unconverged_steps += s.friction_unconverged_steps;
            weighted += s.friction_sweeps_mean * (s.time_min - prev_t);
            prev_t = s.time_min;
        }
        if prev_t > 0.0 && steps > 0 {
            f.mean_sweeps = weighted / prev_t;
        }
        f
    }
}

impl Summary {
    pub fn new(
        sim: &Simulation,
        outcome: &Outcome,
        samples: &[Sample],
        wall: f64,
        threads: usize,
    ) -> Self {
        let times: Vec<f64> = samples.iter().map(|s| s.time_min).collect();
        let areas: Vec<f64> = samples.iter().map(|s| s.area_um2).collect();
        let inv = outcome.invasion.clone();
        let t_inv = inv.as_ref().map(|i| i.t_inv_min);
        let (curve_fit, curve_fit_error) = curve_fit_of(&times, &areas, t_inv, sim.config.seed);
        let (growth_fit, growth_fit_error) =
            microcolony_analysis::fit_growth(&times, &areas, t_inv, sim.config.seed);
        let g = {
            let mut g = microcolony::geometry::Geometry::default();
            g.refresh(&sim.state, sim.geometry_params());
            g
        };
        let (cells, area) = match &inv {
            Some(i) => (i.cells, i.area_um2),
            None => (sim.state.cells(), g.area),
        };
        Self {
            t_inv_min: inv.as_ref().map(|i| i.t_inv_min),
            cells,
            area_um2: area,
            d_inv: inv.as_ref().map(|i| i.d_inv),
            density_per_um2: cells as f64 / area,
            invaded: inv.is_some(),
            stop_reason: outcome.stop,
            failure: outcome.failure.clone(),
            failure_message: outcome.failure.as_ref().map(|f| f.message()),
            friction_solve: FrictionSummary::of(
                samples,
                sim.config.dynamics.friction_tolerance,
                sim.config.dynamics.friction_relative_tolerance,
                outcome.steps,
            ),
            seed: sim.config.seed,
            variant: sim.config.variant(),
            agarose_modulus_kpa: sim.agarose_modulus(),
            friction_coefficient: sim.friction_coefficient(),
            invasion: inv,
            curve_fit,
            curve_fit_error,
            curve_fit_meaning: CURVE_FIT_MEANING.into(),
            growth_fit,
            growth_fit_error,
            final_time_min: sim.minutes(),
            final_cells: sim.state.cells(),
            steps: outcome.steps,
            sphere_steps: outcome.sphere_steps,
            wall_time_s: wall,
            sphere_steps_per_s: outcome.sphere_steps as f64 / wall.max(1e-9),
            threads,
            version: env!("CARGO_PKG_VERSION").to_string(),
            config: sim.config.clone(),
        }
    }

    pub fn readable(&self) -> String {
        let mut s = String::new();
        let c = &self.config;
        s.push_str(&format!(
            "microcolony: C_a = {} % (E_a = {:.0} kPa, k = {:.3}, α = {}), seed {}\nvariant: {}\n",
            c.agarose.concentration,
            self.agarose_modulus_kpa,
            self.friction_coefficient,
            c.surface_friction.alpha,
            self.seed,
            self.variant
        ));
        if let Some(m) = &self.failure_message {
            s.push_str(&format!("  NUMERICAL FAILURE: {m}\n"));
        }
        match &self.invasion {
            Some(i) => s.push_str(&format!(
                "  invasion        yes, at t_inv = {:.1} min\n  cells           {}\n  area            {:.1} µm²\n  d_inv           {:.3}\n  density         {:.4} cells/µm²\n",
                i.t_inv_min, i.cells, i.area_um2, i.d_inv, i.density_per_um2
            )),
            None => s.push_str(&format!(
                "  invasion        no (stopped: {:?} at {:.1} min)\n  cells           {}\n  area            {:.1} µm²\n  density         {:.4} cells/µm²\n",
                self.stop_reason, self.final_time_min, self.cells, self.area_um2, self.density_per_um2
            )),
        }
        if self.stop_reason == StopReason::NumericalFailure {
            s.push_str("  growth curve    (not fitted: the run failed numerically)\n");
        } else if let Some(f) = &self.curve_fit {
            s.push_str(&format!(
                "  growth curve    {} (two-segment fit of ln area after the invasion; the break is the experiment's estimate, t_inv above is the simulated one)\n",
                f.describe("min")
            ));
        } else if let Some(g) = &self.growth_fit {
            // Without samples after an invasion the best hinge is the start-up kink of ln area,
            // not a transition: no break is reported.
            let why = if self.invaded {
                "stopped at invasion: --continue-after-invasion gives the two-segment fit"
            } else {
                "no invasion, so no break is fitted"
            };
            s.push_str(&format!(
                "  growth curve    doubling time {:.1} min (one line through ln area; {why})\n",
                g.doubling_time_min
            ));
        }
        let f = &self.friction_solve;
        s.push_str(&format!(
            "  friction solve  {:.1} sweeps per step on average, {} at most; largest residual {:.3} µm/h (tolerance {} µm/h + {} % of the sphere's speed); {} steps unconverged\n",
            f.mean_sweeps,
            f.most_sweeps,
            f.largest_residual,
            f.tolerance,
            100.0 * f.relative_tolerance,
            f.unconverged_steps
        ));
        s.push_str(&format!(
            "  wall time       {:.2} s on {} thread(s)\n  speed           {:.3e} sphere-steps/s ({} steps)",
            self.wall_time_s, self.threads, self.sphere_steps_per_s, self.steps
        ));
        s
    }
}

/// How a command may use its output folder.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// A new run: the folder must be absent or empty.
    Fresh,
    /// A new run that first clears the folder of an earlier run (`--force`).
    Force,
    /// `resume`: the folder of the interrupted run, kept as it is.
    Resume,
}

/// Files whose presence marks a folder as a microcolony run's (`--force` clears no other).
const RUN_FILES: [&str; 4] = [
    "summary.json",
    "timeseries.csv",
    "cells.csv",
    crate::checkpoint::FOLDER,
];

fn io_failure(msg: String) -> anyhow::Error {
    IoFailure(msg).into()
}

/// Checks the output folder before anything is simulated, and makes it: it must be a folder
/// (not a file nor a device such as /dev/null), writable (a file is written into it and
/// removed), and, for a new run, empty (`Mode::Force` first clears the folder of an earlier
/// run). Temporary files and folders that killed processes left beside it or in it are
/// removed. Every refusal is an [`IoFailure`] that says what to do.
pub fn prepare(out: &Path, mode: Mode) -> Result<()> {
    let shown = out.display();
    let parent = parent_of(out);
    remove_stale(&parent, &format!(".{}.partial-", name_of(out)));
    if let Ok(meta) = std::fs::metadata(out) {
        if !meta.is_dir() {
            return Err(io_failure(format!(
                "the output path {shown} exists and is not a folder (a file or a device); give --out a folder to create or an empty one"
            )));
        }
    } else if mode == Mode::Resume {
        return Err(io_failure(format!(
            "{shown} does not exist: give `resume` the output folder of an interrupted run"
        )));
    }
    if out.is_dir() {
        for dir in [out.to_path_buf(), out.join(crate::checkpoint::FOLDER)] {
            remove_stale(&dir, ".");
        }
        let entries: Vec<String> = std::fs::read_dir(out)
            .with_context(|| IoFailure(format!("the output folder {shown} cannot be read")))?
            .flatten()
            .map(|e| e.file_name().to_string_lossy().to_string())
            .collect();
        match mode {
            Mode::Fresh if !entries.is_empty() => {
                let mut names = entries.clone();
                names.sort();
                names.truncate(4);
                let resumable = if out.join(crate::checkpoint::FOLDER).is_dir() {
                    format!(", or continue its interrupted run with `microcolony resume {shown}`")
                } else {
                    String::new()
                };
                return Err(io_failure(format!(
                    "the output folder {shown} already holds files ({}{}); give another --out or clear it with --force{resumable}",
                    names.join(", "),
                    if entries.len() > 4 { ", …" } else { "" }
                )));
            }
            Mode::Force if !entries.is_empty() => {
                if !RUN_FILES.iter().any(|f| out.join(f).exists()) {
                    return Err(io_failure(format!(
                        "--force clears only the folder of an earlier run, and {shown} holds none of {}; remove its files yourself or give another --out",
                        RUN_FILES.join(", ")
                    )));
                }
                for e in std::fs::read_dir(out)?.flatten() {
                    let p = e.path();
                    let gone = if e.file_type().map(|t| t.is_dir()).unwrap_or(false) {
                        std::fs::remove_dir_all(&p)
                    } else {
                        std::fs::remove_file(&p)
                    };
                    gone.with_context(|| {
                        IoFailure(format!("--force could not remove {}", p.display()))
                    })?;
                }
            }
            _ => {}
        }
    }
    std::fs::create_dir_all(out).with_context(|| {
        IoFailure(format!(
            "the output folder {shown} cannot be created; give --out a folder you can write"
        ))
    })?;
    let probe = out.join(format!(".probe-{}", std::process::id()));
    write_atomically(&probe, b"microcolony").with_context(|| {
        IoFailure(format!(
            "the output folder {shown} cannot be written; give --out a folder you can write"
        ))
    })?;
    std::fs::remove_file(&probe).ok();
    Ok(())
}

fn parent_of(out: &Path) -> std::path::PathBuf {
    out.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
        .to_path_buf()
}

fn name_of(out: &Path) -> String {
    out.file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_else(|| "out".into())
}

/// The process id at the end of a temporary name (`….partial-PID`, `….tmp-PID`, `.probe-PID`).
fn pid_of(name: &str) -> Option<u32> {
    let (_, pid) = name.rsplit_once('-')?;
    let tagged = [".partial-", ".tmp-", ".probe-"]
        .iter()
        .any(|t| name.contains(t));
    tagged.then(|| pid.parse().ok()).flatten()
}

/// Whether process `pid` runs (Linux: /proc; elsewhere every process is taken to run, so
/// nothing is removed).
fn alive(pid: u32) -> bool {
    pid == std::process::id()
        || !Path::new("/proc/self").exists()
        || Path::new(&format!("/proc/{pid}")).exists()
}

/// Removes the entries of `dir` whose names start with `prefix` and end in a temporary tag
/// of a process that no longer runs.
fn remove_stale(dir: &Path, prefix: &str) {
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let name = e.file_name().to_string_lossy().to_string();
        if !name.starts_with(prefix) {
            continue;
        }
        if let Some(pid) = pid_of(&name) {
            if !alive(pid) {
                let p = e.path();
                let _ = if p.is_dir() {
                    std::fs::remove_dir_all(&p)
                } else {
                    std::fs::remove_file(&p)
                };
            }
        }
    }
}

/// Writes `bytes` to `path` atomically: into a temporary file beside it, synced, then
/// renamed over it (and the folder synced), so that `path` is either the old file or the new
/// one, never a part; the temporary file is removed on an error.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    use std::io::Write;
    let dir = parent_of(path);
    let tmp = dir.join(format!(".{}.tmp-{}", name_of(path), std::process::id()));
    let written = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)?;
        sync_folder(&dir);
        Ok(())
    })();
    if let Err(e) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(anyhow::Error::new(e).context(format!("could not write {}", path.display())));
    }
    Ok(())
}

/// Makes a folder's entries (a rename) durable; where a folder cannot be opened for that
/// (not every system allows it), the rename stands without it.
fn sync_folder(dir: &Path) {
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
}

/// Every file under `dir` synced to disk (before the renames publish them).
fn sync_tree(dir: &Path) -> std::io::Result<()> {
    for e in std::fs::read_dir(dir)? {
        let e = e?;
        if e.file_type()?.is_dir() {
            sync_tree(&e.path())?;
        } else {
            std::fs::File::open(e.path())?.sync_all()?;
        }
    }
    Ok(())
}

/// The temporary folder, removed when dropped unless published (on an error and on a panic).
struct Partial(std::path::PathBuf);

impl Drop for Partial {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// What summary.json's fitted times mean.
pub const CURVE_FIT_MEANING: &str = "t_inv_min is the simulated invasion (the first sphere past run.invasion_gap). curve_fit is the experiment's analysis of this run's area curve, made only when the run invaded and grew on for at least 4 samples: curve_fit.invasion_time is where two fitted lines of ln(area) cross, a break only when curve_fit.break_found (the two segments beat one line by delta_bic >= 10, BIC), otherwise the best hinge of a curve without a break; curve_fit.doubling_time is ln 2 over the slope before it, curve_fit.line_doubling_time over one line. growth_fit is the fit of the sweeps' run records (the same rule): its crossover_min is that same fitted break, never the simulated invasion.";

/// The two-segment fit of the run's area curve, only where it can find a transition: after an
/// invasion with samples after it (the rule of `fit_growth`), of an area that grows.
fn curve_fit_of(
    times: &[f64],
    areas: &[f64],
    t_inv: Option<f64>,
    seed: u64,
) -> (Option<microcolony_analysis::CurveFit>, Option<String>) {
    let need = microcolony_analysis::curve::MIN_POST_INVASION_SAMPLES;
    let Some(t) = t_inv else {
        return (None, Some("no invasion: a break of ln(area) would be the start-up kink, not a transition (growth_fit has the doubling time)".into()));
    };
    let post = times.iter().filter(|&&x| x > t).count();
    if post < need {
        return (None, Some(format!("{post} sample(s) after the invasion, the two-segment fit needs {need} (--continue-after-invasion); growth_fit has the doubling time")));
    }
    match microcolony_analysis::fit_series(times, areas, 200, seed)
        .and_then(|f| f.require_growth().map(|_| f))
    {
        Ok(f) => (Some(f), None),
        Err(e) => (None, Some(e.to_string())),
    }
}

/// Writes everything into `out` via a temporary sibling folder; `extra` writes the figure and any
/// further files into the temporary folder.
pub fn write_all(
    out: &Path,
    summary: &Summary,
    samples: &[Sample],
    snapshot: &[SphereRow],
    extra: impl FnOnce(&Path) -> Result<()>,
) -> Result<()> {
    let parent = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(parent)
        .with_context(|| format!("could not create {}", parent.display()))?;
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_else(|| "out".into());
    let tmp = parent.join(format!(".{name}.partial-{}", std::process::id()));
    remove_stale(parent, &format!(".{name}.partial-"));
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp)?;
    }
    std::fs::create_dir_all(&tmp).with_context(|| format!("could not create {}", tmp.display()))?;
    let partial = Partial(tmp.clone());
    let result = (|| -> Result<()> {
        let json = serde_json::to_string_pretty(summary)?;
        std::fs::write(tmp.join("summary.json"), json)?;
        let mut w = csv::Writer::from_path(tmp.join("timeseries.csv"))?;
        for s in samples {
            w.serialize(s)?;
        }
        w.flush()?;
        let mut w = csv::Writer::from_path(tmp.join("cells.csv"))?;
        for r in snapshot {
            w.serialize(r)?;
        }
        w.flush()?;
        extra(&tmp)?;
        sync_tree(&tmp)?;
        Ok(())
    })();
    if let Err(e) = result {
        drop(partial);
        return Err(e.context(format!("writing the results to {} failed", out.display())));
    }
    std::fs::create_dir_all(out)
        .with_context(|| format!("could not create the output folder {}", out.display()))?;
    for entry in std::fs::read_dir(&tmp)? {
        let entry = entry?;
        let target = out.join(entry.file_name());
        if target.is_dir() {
            std::fs::remove_dir_all(&target)?;
        }
        std::fs::rename(entry.path(), &target).with_context(|| {
            format!(
                "could not move {} into {}",
                entry.file_name().to_string_lossy(),
                out.display()
            )
        })?;
    }
    sync_folder(out);
    drop(partial);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hidden(dir: &Path) -> Vec<String> {
        std::fs::read_dir(dir)
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().to_string())
            .filter(|n| n.starts_with('.'))
            .collect()
    }

    fn summary() -> (Summary, Vec<Sample>, Vec<SphereRow>) {
        let mut c = Config::default();
        c.run.max_cells = 1;
        let mut sim = Simulation::new(c).unwrap();
        let outcome = sim.run(&mut ());
        let rows = microcolony::measure::snapshot(&sim);
        (Summary::new(&sim, &outcome, &[], 1.0, 1), Vec::new(), rows)
    }

    /// A failure while the results are written (here the figure's) leaves neither the hidden
    /// temporary folder nor a part of the results; a panic there neither.
    #[test]
    fn a_failed_write_leaves_no_temporary_folder() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("out");
        let (s, samples, rows) = summary();
        let e = write_all(&out, &s, &samples, &rows, |dir| {
            assert!(dir.join("summary.json").exists());
            anyhow::bail!("the figure failed")
        })
        .unwrap_err();
        assert!(format!("{e:#}").contains("the figure failed"));
        assert!(hidden(tmp.path()).is_empty());
        assert!(!out.join("summary.json").exists());
        let panicked = std::panic::catch_unwind(|| {
            let _ = write_all(&out, &s, &samples, &rows, |_| panic!("boom"));
        });
        assert!(panicked.is_err());
        assert!(hidden(tmp.path()).is_empty());
        write_all(&out, &s, &samples, &rows, |_| Ok(())).unwrap();
        assert!(out.join("summary.json").exists() && hidden(tmp.path()).is_empty());
    }

    #[test]
    fn an_atomic_write_replaces_whole_and_leaves_no_temporary_file() {
        let tmp = tempfile::tempdir().unwrap();
        let p = tmp.path().join("f.bin");
        write_atomically(&p, b"first").unwrap();
        write_atomically(&p, b"second").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"second");
        assert!(hidden(tmp.path()).is_empty());
        assert!(write_atomically(&tmp.path().join("no/such/dir/f"), b"x").is_err());
    }
}
