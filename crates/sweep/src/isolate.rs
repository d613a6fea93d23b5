//! Run isolation: each run of a sweep in a child process of the same executable, under a memory
//! limit, so that an abort, a stack overflow or an allocation failure in one run is recorded as
//! that run's failure instead of taking the runner (and every later rerun) down (decision 0022).
//!
//! The protocol is private to one executable: the parent starts `program args…` with
//! `MICROCOLONY_SWEEP_CHILD=1` in the environment and the run as JSON on stdin; the child's
//! `main` calls [`serve_child_if_asked`] first, which runs the one run with the same code as in
//! the parent ([`crate::one_run::run_one`], catching panics as before), writes the record to the
//! file named in the job and exits. The configuration travels as JSON (floats round-trip
//! exactly) and the child checks the configuration's fingerprint, so the child computes exactly
//! what the parent would have.

use crate::one_run::{failed_record, panic_message, run_one};
use crate::record::{self, RunRecord};
use crate::spec::{Point, RunTask};
use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};

/// Environment variable that puts an executable into child mode.
pub const CHILD_ENV: &str = "MICROCOLONY_SWEEP_CHILD";

/// Test-only fault injection in the child: `abort:ID`, `panic:ID` or `oom:ID` makes every run
/// whose id contains `ID` abort, panic or allocate until the memory limit stops it. Used by the
/// tests to prove that such runs are recorded as failures; it does nothing unless set.
pub const FAULT_ENV: &str = "MICROCOLONY_SWEEP_TEST_FAULT";

/// Exit status of a child that could not write its result (an I/O problem of the folder, not a
/// failure of the run): the parent stops the sweep instead of recording a failure.
const CHILD_IO_EXIT: i32 = 70;

static SERVES: AtomicBool = AtomicBool::new(false);

/// How the runs of a sweep are executed.
#[derive(Clone, Debug, Default)]
pub enum Isolation {
    /// A child process of this executable when its `main` calls [`serve_child_if_asked`] (the
    /// `microcolony` program does), otherwise in this process.
    #[default]
    Auto,
    /// In this process: panics are caught, aborts and out-of-memory are not.
    InProcess,
    /// A child process: `program args…` (whose `main` must call [`serve_child_if_asked`]).
    Child(ChildCommand),
}

/// The command that starts a child in child mode.
#[derive(Clone, Debug)]
pub struct ChildCommand {
    pub program: PathBuf,
    pub args: Vec<String>,
    /// More environment for the child (tests inject faults so).
    pub env: Vec<(String, String)>,
}

impl Isolation {
    /// The child command this isolation uses, if any.
    pub fn resolve(&self) -> Result<Option<ChildCommand>> {
        Ok(match self {
            Isolation::InProcess => None,
            Isolation::Child(c) => Some(c.clone()),
            Isolation::Auto if SERVES.load(Ordering::SeqCst) => Some(ChildCommand {
                program: std::env::current_exe()
                    .context("could not find this program's own executable to run sweep runs in child processes")?,
                args: vec!["sweep-run".into()],
                env: Vec::new(),
            }),
            Isolation::Auto => None,
        })
    }
}

/// What the parent sends the child.
#[derive(Serialize, Deserialize)]
struct Job {
    sweep: String,
    id: String,
    point_index: usize,
    point_key: String,
    variant: Option<String>,
    params: Vec<(String, toml::Value)>,
    replicate: usize,
    seed: u64,
    fingerprint: String,
    config: microcolony::Config,
    /// Where the child writes its record.
    result: PathBuf,
    /// RLIMIT_AS of the child, bytes (none: unlimited).
    memory_limit: Option<u64>,
}

/// Call first in `main`: in child mode, runs the one run on stdin and exits; otherwise marks
/// this executable as able to serve children (so [`Isolation::Auto`] uses them) and returns.
pub fn serve_child_if_asked() {
    serve_child_only();
    SERVES.store(true, Ordering::SeqCst);
}

/// In child mode, runs the one run on stdin and exits; otherwise returns without marking this
/// executable as a server of children (for test binaries that start themselves as children
/// through an explicit [`Isolation::Child`]).
pub fn serve_child_only() {
    if std::env::var_os(CHILD_ENV).is_none() {
        return;
    }
    match serve() {
        Ok(()) => std::process::exit(0),
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::exit(CHILD_IO_EXIT);
        }
    }
}

fn serve() -> Result<()> {
    let mut input = String::new();
    std::io::stdin()
        .read_to_string(&mut input)
        .context("the sweep child could not read its run")?;
    let job: Job = serde_json::from_str(&input).context("the sweep child got a malformed run")?;
    if let Some(limit) = job.memory_limit {
        set_memory_limit(limit)?;
    }
    let (task, point) = job.task();
    if task.fingerprint != job.fingerprint {
        bail!(
            "the configuration of {} changed on its way to the child process (fingerprint {} against {}); this is a bug",
            job.id,
            task.fingerprint,
            job.fingerprint
        );
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .context("could not start the run's thread")?;
    let t0 = std::time::Instant::now();
    let rec = match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        inject_fault(&job.id);
        pool.install(|| run_one(&task, &point, &job.sweep))
    })) {
        Ok(r) => r,
        Err(payload) => {
            let mut r = failed_record(
                &task,
                &point,
                &job.sweep,
                format!("the simulation panicked: {}", panic_message(&payload)),
            );
            r.wall_time_s = t0.elapsed().as_secs_f64();
            r
        }
    };
    let json = serde_json::to_vec_pretty(&rec).context("could not serialise a run record")?;
    let mut f = std::fs::File::create(&job.result)
        .with_context(|| format!("could not create {}", job.result.display()))?;
    f.write_all(&json)
        .with_context(|| format!("could not write {}", job.result.display()))?;
    Ok(())
}

impl Job {
    fn task(&self) -> (RunTask, Point) {
        let point = Point {
            key: self.point_key.clone(),
            variant: self.variant.clone(),
            params: self.params.clone(),
            config: Ok(self.config.clone()),
        };
        // The fingerprint as the spec computes it (crate::spec::task_for), from what arrived.
        let fingerprint = crate::hash::short_hash(
            &serde_json::to_string(&self.config).expect("a Config serialises"),
        );
        let task = RunTask {
            id: self.id.clone(),
            point: self.point_index,
            replicate: self.replicate,
            seed: self.seed,
            config: Ok(self.config.clone()),
            fingerprint,
        };
        (task, point)
    }
}

fn inject_fault(id: &str) {
    let Ok(spec) = std::env::var(FAULT_ENV) else {
        return;
    };
    let Some((kind, pattern)) = spec.split_once(':') else {
        return;
    };
    if !id.contains(pattern) {
        return;
    }
    match kind {
        "abort" => std::process::abort(),
        "panic" => panic!("fault injected by {FAULT_ENV}"),
        "oom" => {
            // Grow until the allocator fails at the memory limit (Rust then aborts).
            let mut hold: Vec<Vec<u8>> = Vec::new();
            loop {
                let mut block = vec![0u8; 64 << 20];
                block[0] = 1;
                hold.push(block);
                std::hint::black_box(&hold);
            }
        }
        _ => {}
    }
}

fn set_memory_limit(bytes: u64) -> Result<()> {
    let lim = libc::rlimit {
        rlim_cur: bytes as libc::rlim_t,
        rlim_max: bytes as libc::rlim_t,
    };
    // SAFETY: setrlimit reads a valid rlimit struct; it changes only this process's limit.
    let rc = unsafe { libc::setrlimit(libc::RLIMIT_AS, &lim) };
    if rc != 0 {
        bail!(
            "could not set the memory limit of a sweep run: {}",
            std::io::Error::last_os_error()
        );
    }
    Ok(())
}

/// The default memory limit of one run: 90 % of the memory this process may use (the machine's,
/// or its cgroup's, e.g. a Slurm allocation) shared by `jobs` runs, at least 1 GiB.
pub fn default_memory_limit(jobs: usize) -> Option<u64> {
    let total = mem_total().map(|t| match cgroup_limit() {
        Some(c) => c.min(t),
        None => t,
    })?;
    Some((total / 10 * 9 / jobs.max(1) as u64).max(1 << 30))
}

fn mem_total() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// memory.max of this process's cgroup (v2), if it is a number.
fn cgroup_limit() -> Option<u64> {
    let cg = std::fs::read_to_string("/proc/self/cgroup").ok()?;
    let path = cg.lines().find_map(|l| l.strip_prefix("0::"))?;
    let file = Path::new("/sys/fs/cgroup")
        .join(path.trim_start_matches('/'))
        .join("memory.max");
    std::fs::read_to_string(file).ok()?.trim().parse().ok()
}

/// How a child run ended, for the runner.
pub enum ChildEnd {
    /// A record (ok, or failed with the run's own reason, or failed because the child died).
    Record(Box<RunRecord>),
    /// The child was stopped by SIGINT, SIGTERM or SIGHUP: the sweep itself is being
    /// interrupted, so nothing is recorded and the run stays to do.
    Interrupted(String),
}

/// Runs `task` in a child process and returns its record; a child that dies becomes a failed
/// record naming how it died and its last words. An error is a problem of the output folder.
pub fn run_in_child(
    cmd: &ChildCommand,
    task: &RunTask,
    point: &Point,
    sweep: &str,
    out: &Path,
    memory_limit: Option<u64>,
) -> Result<ChildEnd> {
    let t0 = std::time::Instant::now();
    let config = match &task.config {
        Ok(c) => c.clone(),
        // Nothing to isolate: the record says why the configuration is invalid.
        Err(_) => return Ok(ChildEnd::Record(Box::new(run_one(task, point, sweep)))),
    };
    let result = record::runs_dir(out).join(format!(
        ".{}.json.child.{}.tmp",
        task.id,
        record::writer_tag()
    ));
    let job = Job {
        sweep: sweep.to_string(),
        id: task.id.clone(),
        point_index: task.point,
        point_key: point.key.clone(),
        variant: point.variant.clone(),
        params: point.params.clone(),
        replicate: task.replicate,
        seed: task.seed,
        fingerprint: task.fingerprint.clone(),
        config,
        result: result.clone(),
        memory_limit,
    };
    let input = serde_json::to_vec(&job).context("could not serialise a run for its child")?;
    let mut child = Command::new(&cmd.program)
        .args(&cmd.args)
        .envs(cmd.env.iter().map(|(k, v)| (k, v)))
        .env(CHILD_ENV, "1")
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .with_context(|| {
            format!(
                "could not start a child process ({}) for a sweep run",
                cmd.program.display()
            )
        })?;
    {
        let mut stdin = child.stdin.take().expect("piped stdin");
        // A child that dies at once closes the pipe; its status tells why.
        let _ = stdin.write_all(&input);
    }
    let output = child
        .wait_with_output()
        .context("could not wait for a sweep run's child process")?;
    let stderr = String::from_utf8_lossy(&output.stderr);
    let last_words = last_lines(&stderr, 3);
    let status = output.status;
    if status.success() {
        // What the run said (warnings), as it would have said it in process.
        if !stderr.trim().is_empty() {
            eprint!("{stderr}");
        }
        let rec = record::read_record(&result);
        let _ = std::fs::remove_file(&result);
        return Ok(ChildEnd::Record(Box::new(rec.with_context(|| {
            format!("the child process of {} left no readable result", task.id)
        })?)));
    }
    let _ = std::fs::remove_file(&result);
    use std::os::unix::process::ExitStatusExt;
    let how = match (status.code(), status.signal()) {
        (Some(CHILD_IO_EXIT), _) => bail!("the run {} could not be done: {last_words}", task.id),
        (_, Some(sig)) if [libc::SIGINT, libc::SIGTERM, libc::SIGHUP].contains(&sig) => {
            return Ok(ChildEnd::Interrupted(format!(
                "the run {} was stopped by signal {sig} ({})",
                task.id,
                signal_name(sig)
            )))
        }
        (_, Some(sig)) => {
            let mut s = format!(
                "the run's process died of signal {sig} ({})",
                signal_name(sig)
            );
            if stderr.contains("memory allocation of") {
                s += &format!(
                    ": out of memory (limit {} per run; raise it with --run-memory)",
                    memory_limit.map_or("none".into(), gib)
                );
            } else if sig == libc::SIGKILL {
                s += ": killed from outside, usually by the system's out-of-memory killer";
            } else if stderr.contains("stack overflow") {
                s += ": stack overflow";
            }
            s
        }
        (Some(code), _) => format!("the run's process exited with status {code}"),
        (None, None) => "the run's process ended without a status".into(),
    };
    let message = if last_words.is_empty() {
        how
    } else {
        format!("{how}; its last output: {last_words}")
    };
    let mut r = failed_record(task, point, sweep, message);
    r.wall_time_s = t0.elapsed().as_secs_f64();
    Ok(ChildEnd::Record(Box::new(r)))
}

fn gib(bytes: u64) -> String {
    format!("{:.1} GiB", bytes as f64 / (1u64 << 30) as f64)
}

/// The last `n` non-empty lines of a child's stderr before any backtrace.
fn last_lines(text: &str, n: usize) -> String {
    let lines: Vec<&str> = text
        .lines()
        .take_while(|l| !l.trim_start().starts_with("stack backtrace:"))
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with("note: run with `RUST_BACKTRACE"))
        .collect();
    let s = lines[lines.len().saturating_sub(n)..].join(" | ");
    s.chars().take(600).collect()
}

fn signal_name(sig: i32) -> &'static str {
    match sig {
        libc::SIGABRT => "SIGABRT",
        libc::SIGSEGV => "SIGSEGV",
        libc::SIGKILL => "SIGKILL",
        libc::SIGBUS => "SIGBUS",
        libc::SIGILL => "SIGILL",
        libc::SIGFPE => "SIGFPE",
        libc::SIGINT => "SIGINT",
        libc::SIGTERM => "SIGTERM",
        libc::SIGHUP => "SIGHUP",
        _ => "signal",
    }
}
