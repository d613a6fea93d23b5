//! Running a sweep: every missing run (of one shard, if asked), `jobs` at a time, each on one
//! thread and by default in a child process of its own ([`crate::isolate`]), each claimed first
//! ([`crate::shard`]) and its result written atomically to `<out>/runs/<id>.json`; failures
//! (invalid configuration, non-finite numerics, panics, aborts, out of memory) are recorded,
//! never fatal.

use crate::aggregate::{self, PointStats};
use crate::isolate::{self, ChildCommand, ChildEnd, Isolation};
use crate::one_run::panic_message;
pub use crate::one_run::{describe_point, failed_record, run_one};
use crate::record::{self, RunRecord, Status};
use crate::shard::{self, Shard};
use crate::spec::{Point, RunTask, SweepSpec};
use anyhow::{anyhow, bail, Context, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Instant, SystemTime};

/// How to run a sweep.
#[derive(Clone, Debug)]
pub struct SweepOptions {
    /// Runs at once (each single-threaded). 0: one per core.
    pub jobs: usize,
    /// Show a progress bar on stderr.
    pub progress: bool,
    /// Redo runs recorded as failed (by default they count as finished).
    pub retry_failed: bool,
    /// Redo runs whose stored result came from a different configuration (by default that is an
    /// error: the base, the defaults or the seed changed, and the folder would mix both).
    pub rerun_changed: bool,
    /// Aggregate at the end (points.csv, profiles.csv, runs.csv).
    pub aggregate: bool,
    /// After aggregating, draw the figures with this function of the output folder (the
    /// engine draws none itself; the paper's are `microcolony_paper::figures::draw_all`).
    /// A failure is a warning, not an error: the results are already written.
    pub figures: Option<DrawFigures>,
    /// Where each run executes (default: a child process when this executable serves them).
    pub isolation: Isolation,
    /// Address-space limit of each child run, bytes: None gives 90 % of the memory this process
    /// may use (machine or cgroup) shared by the jobs, at least 1 GiB; Some(0) gives none.
    pub run_memory: Option<u64>,
    /// Run only this shard's runs (and do not write `sweep.toml` if another process did).
    pub shard: Option<Shard>,
    /// When this becomes true, no new run is started; running ones finish and are recorded
    /// (the hook of Slurm's warning signal before a time limit: see `slurm::stop_on_signal`).
    pub stop: Option<Arc<AtomicBool>>,
    /// Print `done <id> ok|failed <seconds> s` to stdout as each run finishes (batch logs).
    pub log_runs: bool,
}

/// Draws the figures of a sweep folder and returns the files written.
pub type DrawFigures = fn(&Path) -> Result<Vec<PathBuf>>;

impl Default for SweepOptions {
    fn default() -> Self {
        Self {
            jobs: 0,
            progress: false,
            retry_failed: false,
            rerun_changed: false,
            aggregate: true,
            figures: None,
            isolation: Isolation::Auto,
            run_memory: None,
            shard: None,
            stop: None,
            log_runs: false,
        }
    }
}

/// What a call of [`run_sweep`] did.
#[derive(Clone, Debug)]
pub struct SweepSummary {
    pub name: String,
    pub out: PathBuf,
    /// Runs of the sweep.
    pub total: usize,
    /// Runs already finished before this call (skipped).
    pub skipped: usize,
    /// Ids of the runs done by this call, in the order they finished.
    pub ran: Vec<String>,
    /// Of those, (id, message) of the failed ones.
    pub failed: Vec<(String, String)>,
    /// Leftover temporary files of an interrupted earlier call, removed.
    pub stray_temporaries: usize,
    /// Runs to do that another process had claimed or finished meanwhile (left to it).
    pub elsewhere: usize,
    /// Runs not started because `stop` was raised (they remain missing).
    pub not_started: usize,
    pub wall_time_s: f64,
    /// Aggregated statistics (empty when aggregation was switched off).
    pub points: Vec<PointStats>,
}

/// Number of worker threads for `jobs` (0: available parallelism).
pub fn effective_jobs(jobs: usize) -> usize {
    if jobs > 0 {
        jobs
    } else {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    }
}

/// Runs every missing run of `spec` into `out` (resumable) and aggregates (no figures).
pub fn run_sweep(
    spec: &SweepSpec,
    out: &Path,
    jobs: usize,
    progress: bool,
) -> Result<SweepSummary> {
    run_sweep_with(
        spec,
        out,
        &SweepOptions {
            jobs,
            progress,
            ..SweepOptions::default()
        },
    )
}

/// [`run_sweep`] with all options.
pub fn run_sweep_with(spec: &SweepSpec, out: &Path, opts: &SweepOptions) -> Result<SweepSummary> {
    run_sweep_using(spec, out, opts, &|task, point, name| {
        run_one(task, point, name)
    })
}

/// The runner with a replaceable in-process executor (tests force panics through it; it is
/// used when the runs are not isolated in child processes).
pub(crate) fn run_sweep_using(
    spec: &SweepSpec,
    out: &Path,
    opts: &SweepOptions,
    exec: &InProcess,
) -> Result<SweepSummary> {
    let start = Instant::now();
    spec.check()?;
    let runs = record::runs_dir(out);
    std::fs::create_dir_all(&runs).with_context(|| {
        format!(
            "could not create the output folder {}; choose another with --out",
            runs.display()
        )
    })?;
    write_sweep_file(spec, out, opts.shard.is_some())?;
    let stray = remove_temporaries(&runs)?;

    let points = spec.points();
    let all_tasks = spec.tasks();
    let tasks: Vec<RunTask> = match opts.shard {
        Some(s) => all_tasks
            .into_iter()
            .filter(|t| s.contains(t, points.len()))
            .collect(),
        None => all_tasks,
    };
    let (mut pending, skipped) = pending_tasks(&tasks, out, opts)?;
    // Replicate-major order: an interrupted sweep has covered every point a few times.
    pending.sort_by_key(|(t, _)| (t.replicate, t.point));

    let jobs = effective_jobs(opts.jobs).min(pending.len().max(1));
    let child = opts.isolation.resolve()?;
    let memory_limit = match opts.run_memory {
        Some(0) => None,
        Some(b) => Some(b),
        None => isolate::default_memory_limit(jobs),
    };
    if opts.progress && skipped > 0 {
        eprintln!(
            "{}: {skipped} of {} runs already done in {}, {} to run on {jobs} job(s)",
            spec.name,
            tasks.len(),
            out.display(),
            pending.len()
        );
    }
    let bar = progress_bar(&spec.name, pending.len(), opts);
    let workers = Workers {
        pending: &pending,
        points: &points,
        sweep: &spec.name,
        out,
        exec,
        child: child.as_ref(),
        memory_limit,
        stop: opts.stop.as_deref(),
        log_runs: opts.log_runs,
        bar: &bar,
    };
    let done = workers.run(jobs);
    bar.finish();
    let Done {
        ran,
        failed,
        elsewhere,
        not_started,
    } = done?;
    let points_stats = if opts.aggregate {
        let stats = aggregate::aggregate(out)?;
        if let Some(draw) = opts.figures {
            if let Err(e) = draw(out) {
                eprintln!("warning: the figures could not be drawn: {e:#}");
            }
        }
        stats
    } else {
        Vec::new()
    };
    Ok(SweepSummary {
        name: spec.name.clone(),
        out: out.to_path_buf(),
        total: tasks.len(),
        skipped,
        ran,
        failed,
        stray_temporaries: stray,
        elsewhere,
        not_started,
        wall_time_s: start.elapsed().as_secs_f64(),
        points: points_stats,
    })
}

/// The tasks still to run (no record, a failed one with `retry_failed`, an unreadable one, a
/// changed configuration with `rerun_changed`) and the number already done. A changed
/// configuration without `rerun_changed` is an error: the folder would mix both.
fn pending_tasks<'t>(
    tasks: &'t [RunTask],
    out: &Path,
    opts: &SweepOptions,
) -> Result<(Vec<Pending<'t>>, usize)> {
    let runs = record::runs_dir(out);
    let mut pending: Vec<Pending> = Vec::new();
    let mut changed: Vec<&str> = Vec::new();
    let mut skipped = 0;
    for t in tasks {
        let path = record::record_path(out, &t.id);
        let state = file_state(&path);
        if state.is_none() {
            pending.push((t, state));
            continue;
        }
        match record::read_record(&path) {
            Ok(rec) if rec.config_fingerprint != t.fingerprint => {
                if opts.rerun_changed {
                    pending.push((t, state));
                } else {
                    changed.push(&t.id);
                }
            }
            Ok(rec) if rec.status == Status::Failed && opts.retry_failed => {
                pending.push((t, state))
            }
            Ok(_) => skipped += 1,
            Err(e) => {
                eprintln!("warning: {e:#}; running it again");
                pending.push((t, state));
            }
        }
    }
    if !changed.is_empty() {
        bail!(
            "{} stored result(s) in {} were made with a different configuration than this sweep now gives (e.g. {}): the [base], the program's defaults or the sweep seed changed. Use a new --out folder, or pass --rerun-changed to redo them",
            changed.len(),
            runs.display(),
            changed[0]
        );
    }
    Ok((pending, skipped))
}

/// A run to do and the state of its record file when that was decided.
type Pending<'t> = (&'t RunTask, Option<FileState>);

/// Length and modification time of a file: if it changed after a run was found missing, another
/// process did the run meanwhile.
type FileState = (u64, SystemTime);

fn file_state(path: &Path) -> Option<FileState> {
    let m = std::fs::metadata(path).ok()?;
    Some((m.len(), m.modified().ok()?))
}

/// Writes `<out>/sweep.toml` unless it already says the same. A shard finding another sweep
/// there stops: its runs would be mixed with that one's.
fn write_sweep_file(spec: &SweepSpec, out: &Path, shard: bool) -> Result<()> {
    let path = out.join("sweep.toml");
    let text = spec.to_toml_string();
    match std::fs::read_to_string(&path) {
        Ok(old) if old == text => Ok(()),
        Ok(_) if shard => bail!(
            "{} describes another sweep than this shard's; every shard must run the same sweep (give them the folder's own sweep.toml), or use another --out",
            path.display()
        ),
        _ => record::write_atomic(&path, text.as_bytes()),
    }
}

/// The progress bar over `pending` runs (hidden without progress or with nothing to run).
fn progress_bar(name: &str, pending: usize, opts: &SweepOptions) -> ProgressBar {
    if opts.progress && pending > 0 {
        let b = ProgressBar::with_draw_target(Some(pending as u64), ProgressDrawTarget::stderr());
        b.set_style(
            ProgressStyle::with_template(
                "{prefix} [{bar:30}] {pos}/{len} runs, {msg}, {elapsed_precise} elapsed, ETA {eta}",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
        b.set_prefix(name.to_string());
        b.set_message("0 failed");
        b
    } else {
        ProgressBar::hidden()
    }
}

/// (id, message) of the failed runs.
type Failures = Vec<(String, String)>;

/// Runs one task in this process (the engine's [`run_one`], or a test's replacement).
pub(crate) type InProcess = dyn Fn(&RunTask, &Point, &str) -> RunRecord + Sync;

/// What the workers did.
struct Done {
    ran: Vec<String>,
    failed: Failures,
    elsewhere: usize,
    not_started: usize,
}

/// What the worker threads share: the tasks, where to write, how to run one.
struct Workers<'a> {
    pending: &'a [Pending<'a>],
    points: &'a [Point],
    sweep: &'a str,
    out: &'a Path,
    exec: &'a InProcess,
    /// Run each task in a child process started so (None: in this process).
    child: Option<&'a ChildCommand>,
    memory_limit: Option<u64>,
    stop: Option<&'a AtomicBool>,
    log_runs: bool,
    bar: &'a ProgressBar,
}

/// The state the worker threads share.
#[derive(Default)]
struct Shared {
    next: AtomicUsize,
    ran: Mutex<Vec<String>>,
    failed: Mutex<Failures>,
    elsewhere: AtomicUsize,
    fatal: Mutex<Option<anyhow::Error>>,
    /// Claims held now (touched by the heartbeat).
    held: Mutex<Vec<PathBuf>>,
    finished: AtomicBool,
}

impl Workers<'_> {
    /// Runs the pending tasks on `jobs` threads, each with a one-thread rayon pool, writing each
    /// record as it finishes, while a heartbeat thread touches the claims held. An error (a
    /// record that could not be written, an interruption) stops every worker.
    fn run(&self, jobs: usize) -> Result<Done> {
        let shared = Shared::default();
        std::thread::scope(|scope| {
            let workers: Vec<_> = (0..jobs)
                .map(|_| scope.spawn(|| self.work(&shared)))
                .collect();
            scope.spawn(|| heartbeat(&shared));
            for w in workers {
                let _ = w.join();
            }
            shared.finished.store(true, Ordering::SeqCst);
        });
        if let Some(e) = shared.fatal.into_inner().unwrap() {
            return Err(e.context("the sweep stopped; rerun the same command to continue"));
        }
        let started = shared.next.into_inner().min(self.pending.len());
        Ok(Done {
            ran: shared.ran.into_inner().unwrap(),
            failed: shared.failed.into_inner().unwrap(),
            elsewhere: shared.elsewhere.into_inner(),
            not_started: self.pending.len() - started,
        })
    }

    /// One worker: takes the next task until none is left, another worker failed or the stop
    /// flag is raised.
    fn work(&self, shared: &Shared) {
        let pool = match rayon::ThreadPoolBuilder::new().num_threads(1).build() {
            Ok(p) => p,
            Err(e) => {
                *shared.fatal.lock().unwrap() = Some(anyhow!("could not start a worker: {e}"));
                return;
            }
        };
        loop {
            if shared.fatal.lock().unwrap().is_some()
                || self.stop.is_some_and(|s| s.load(Ordering::SeqCst))
            {
                return;
            }
            let i = shared.next.fetch_add(1, Ordering::SeqCst);
            let Some((task, before)) = self.pending.get(i) else {
                return;
            };
            if let Err(e) = self.one(task, before, &pool, shared) {
                *shared.fatal.lock().unwrap() = Some(e);
                return;
            }
        }
    }

    /// Claims, runs and records one task (or leaves it to the process that has it).
    fn one(
        &self,
        task: &RunTask,
        before: &Option<FileState>,
        pool: &rayon::ThreadPool,
        shared: &Shared,
    ) -> Result<()> {
        let Some(claim) = shard::try_claim(self.out, &task.id)? else {
            shared.elsewhere.fetch_add(1, Ordering::SeqCst);
            self.bar.inc(1);
            return Ok(());
        };
        // Done by another process between the scan and the claim.
        if file_state(&record::record_path(self.out, &task.id)) != *before {
            shared.elsewhere.fetch_add(1, Ordering::SeqCst);
            self.bar.inc(1);
            return Ok(());
        }
        shared.held.lock().unwrap().push(claim.path().to_path_buf());
        let point = &self.points[task.point];
        let rec = match self.child {
            Some(cmd) => {
                match isolate::run_in_child(
                    cmd,
                    task,
                    point,
                    self.sweep,
                    self.out,
                    self.memory_limit,
                ) {
                    Ok(ChildEnd::Record(r)) => Ok(*r),
                    Ok(ChildEnd::Interrupted(why)) => Err(anyhow!("{why}")),
                    Err(e) => Err(e),
                }
            }
            None => Ok(self.in_process(task, point, pool)),
        };
        let rec = rec.and_then(|rec| record::write_record(self.out, &rec).map(|()| rec));
        shared.held.lock().unwrap().retain(|p| p != claim.path());
        drop(claim);
        let rec = rec?;
        if self.log_runs {
            use std::io::Write;
            let status = if rec.status == Status::Ok {
                "ok"
            } else {
                "failed"
            };
            let mut o = std::io::stdout().lock();
            let _ = writeln!(o, "done {} {status} {:.1} s", rec.id, rec.wall_time_s);
            let _ = o.flush();
        }
        if rec.status == Status::Failed {
            let mut f = shared.failed.lock().unwrap();
            f.push((rec.id.clone(), rec.message.clone().unwrap_or_default()));
            self.bar.set_message(format!("{} failed", f.len()));
        }
        shared.ran.lock().unwrap().push(rec.id.clone());
        self.bar.inc(1);
        Ok(())
    }

    /// Runs a task on this thread's pool, a panic becoming a failed record.
    fn in_process(&self, task: &RunTask, point: &Point, pool: &rayon::ThreadPool) -> RunRecord {
        let t0 = Instant::now();
        match catch_unwind(AssertUnwindSafe(|| {
            pool.install(|| (self.exec)(task, point, self.sweep))
        })) {
            Ok(r) => r,
            Err(payload) => {
                let msg = panic_message(&payload);
                let mut r = failed_record(
                    task,
                    point,
                    self.sweep,
                    format!("the simulation panicked: {msg}"),
                );
                r.wall_time_s = t0.elapsed().as_secs_f64();
                r
            }
        }
    }
}

/// Touches the claims held every [`shard::HEARTBEAT`] until the workers are done.
fn heartbeat(shared: &Shared) {
    let mut last = Instant::now();
    while !shared.finished.load(Ordering::SeqCst) {
        std::thread::sleep(std::time::Duration::from_millis(200));
        if last.elapsed() >= shard::HEARTBEAT {
            let held = shared.held.lock().unwrap().clone();
            shard::touch(&held);
            last = Instant::now();
        }
    }
}

/// Removes `*.tmp` files left by an interrupted write (of a process that is gone: other
/// shards may be writing theirs right now).
fn remove_temporaries(runs: &Path) -> Result<usize> {
    let mut n = 0;
    for e in
        std::fs::read_dir(runs).with_context(|| format!("could not list {}", runs.display()))?
    {
        let p = e?.path();
        if record::is_temporary(&p) && record::is_stale_temporary(&p) {
            std::fs::remove_file(&p)
                .with_context(|| format!("could not remove the stale file {}", p.display()))?;
            n += 1;
        }
    }
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;
    use toml::Value;

    #[test]
    fn a_panicking_run_is_recorded_and_the_sweep_goes_on() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("p");
        let mut base = microcolony::Config::default();
        base.run.max_minutes = 5.0;
        let spec = SweepSpec::new(
            "p",
            base,
            vec![(
                "agarose.concentration".into(),
                vec![Value::Float(1.5), Value::Float(2.0)],
            )],
            2,
            1,
        );
        let exec = |task: &RunTask, point: &Point, name: &str| {
            if task.point == 1 && task.replicate == 0 {
                panic!("forced failure for the test");
            }
            run_one(task, point, name)
        };
        let s = run_sweep_using(
            &spec,
            &out,
            &SweepOptions {
                jobs: 2,
                ..SweepOptions::default()
            },
            &exec,
        )
        .unwrap();
        assert_eq!(s.ran.len(), 4);
        assert_eq!(s.failed.len(), 1);
        assert!(
            s.failed[0].1.contains("panicked: forced failure"),
            "{:?}",
            s.failed
        );
        let id = &s.failed[0].0;
        let rec = record::read_record(&record::record_path(&out, id)).unwrap();
        assert_eq!(rec.status, Status::Failed);
        assert_eq!(rec.replicate, 0);
        let p = &s.points[1];
        assert_eq!(p.failed, 1);
        assert_eq!(p.ok, 1);
        assert_eq!(s.points[0].failed, 0);
        let csv = std::fs::read_to_string(out.join("points.csv")).unwrap();
        assert!(
            csv.lines()
                .any(|l| l.starts_with("2.0,invaded_fraction,") && l.ends_with(",1,0")),
            "{csv}"
        );
    }
}
