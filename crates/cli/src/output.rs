//! Files a run writes: summary.json, timeseries.csv, cells.csv and the figure. Before the run,
//! the output folder is checked ([`prepare`]: it must be a folder that can be written, and
//! empty unless `--force` or `resume`). At the end everything is written into a hidden
//! temporary sibling folder `.NAME.partial-PID`, each file synced, then renamed into place one
//! by one (each rename atomic), so a failed run leaves no half-written file. The temporary
//! folder is removed on every error and on a panic; one left by a killed process is removed
//! by the next run beside it.

use crate::exit::IoFailure;
use anyhow::{Context, Result};
use microcolony::measure::{Sample, SphereRow};
use std::path::Path;

/// The summary (what summary.json holds) is made by the run driver that the Python bindings
/// share, so both report the same numbers.
pub use microcolony_driver::Summary;

/// The folder of a run's checkpoints inside its output folder (`checkpoint.rs` writes them).
pub const CHECKPOINT_FOLDER: &str = "checkpoints";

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
    CHECKPOINT_FOLDER,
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
        for dir in [out.to_path_buf(), out.join(CHECKPOINT_FOLDER)] {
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
                let resumable = if out.join(CHECKPOINT_FOLDER).is_dir() {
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
    use microcolony::config::Config;
    use microcolony::Simulation;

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
