//! Checkpoints, exact resume, safe outputs and exit codes, as a user meets them: the program
//! stopped at chosen steps (right after a division, right after a neighbour-list rebuild …)
//! and by real SIGINT and SIGTERM, resumed, and compared with the run never stopped; damaged
//! checkpoints; output folders that cannot be used.

mod common;
use common::{bin, read_json};
use microcolony::config::Config;
use microcolony::Simulation;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A run of about two seconds: one founder to six cells (three rounds of division).
const SET: &str = "run.max_cells=6";

fn run_cmd(out: &Path) -> Command {
    let mut c = bin();
    c.args(["run", "--quiet", "--threads", "1", "--set", SET, "--out"])
        .arg(out);
    c
}

fn resume_cmd(dir: &Path) -> Command {
    let mut c = bin();
    c.args(["resume", "--quiet", "--threads", "1"]).arg(dir);
    c
}

fn ok(o: &Output) -> String {
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(o.status.success(), "status {:?}: {err}", o.status.code());
    err
}

/// What must be bit for bit the same: summary.json less its wall-clock keys, the time series
/// and the final state (cells.csv).
fn results(dir: &Path) -> (serde_json::Value, Vec<u8>, Vec<u8>) {
    let mut s = read_json(&dir.join("summary.json"));
    for k in ["wall_time_s", "sphere_steps_per_s"] {
        s.as_object_mut().unwrap().remove(k);
    }
    let read = |f: &str| std::fs::read(dir.join(f)).unwrap();
    (s, read("timeseries.csv"), read("cells.csv"))
}

/// The uninterrupted run, once per test.
fn baseline(tmp: &Path) -> (PathBuf, (serde_json::Value, Vec<u8>, Vec<u8>)) {
    let out = tmp.join("whole");
    ok(&run_cmd(&out).output().unwrap());
    let r = results(&out);
    (out, r)
}

/// Hidden entries (temporary files or folders) in `dir`.
fn hidden(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().to_string())
        .filter(|n| n.starts_with('.'))
        .collect()
}

fn checkpoints(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir.join("checkpoints"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .collect();
    v.sort();
    v
}

/// The steps of the run where a kill tells most, found on the same configuration in the
/// library: the first step, right after the first and the second division (the renumbered
/// spheres pending the next neighbour-list rebuild), right after a rebuild that motion (not
/// an event) made, and the step before the last.
fn kill_points(steps: u64) -> Vec<(u64, &'static str)> {
    let config = Config::layered(None, None, &[SET.to_string()]).unwrap();
    let mut sim = Simulation::new(config).unwrap();
    let (mut divisions, mut rebuild, mut events_before) = (Vec::new(), None, true);
    while sim.step_count < steps {
        let (cells, builds) = (sim.state.cells(), sim.neighbours.builds);
        let events = sim.step().any();
        if sim.state.cells() > cells {
            divisions.push(sim.step_count);
        } else if !(events || events_before) && sim.neighbours.builds > builds {
            // A rebuild because spheres moved, not one that events forced.
            if !divisions.is_empty() {
                rebuild.get_or_insert(sim.step_count);
            }
        }
        events_before = events;
    }
    assert!(divisions.len() >= 2, "{divisions:?}");
    let rebuild = rebuild.expect("a rebuild after the first division");
    vec![
        (1, "the first step"),
        (divisions[0], "right after the first division"),
        (rebuild, "right after a neighbour-list rebuild"),
        (divisions[1], "right after the second division"),
        (steps - 1, "the step before the last"),
    ]
}

/// Stopped at five chosen steps and resumed, each run is bit for bit the run never stopped.
#[test]
fn a_run_stopped_anywhere_resumes_bit_for_bit() {
    let tmp = tempfile::tempdir().unwrap();
    let (_, whole) = baseline(tmp.path());
    let steps = whole.0["steps"].as_u64().unwrap();
    println!("| kill step | where | resumed identical |\n|---|---|---|");
    for (k, (step, what)) in kill_points(steps).into_iter().enumerate() {
        let out = tmp.path().join(format!("k{k}"));
        let o = run_cmd(&out)
            .args(["--interrupt-at-step", &step.to_string()])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(130), "{err}");
        assert!(
            err.contains("interrupted") && err.contains("resume"),
            "{err}"
        );
        let files = checkpoints(&out);
        assert_eq!(files.len(), 1);
        assert!(files[0].ends_with(format!("step-{step:015}.ckpt")));
        assert!(!out.join("summary.json").exists());
        ok(&resume_cmd(&out).output().unwrap());
        let same = results(&out) == whole;
        println!("| {step} | {what} | {same} |");
        assert!(same, "resumed at step {step} ({what}) differs");
        assert!(
            !out.join("checkpoints").exists(),
            "checkpoints kept after the end"
        );
        assert!(hidden(&out).is_empty() && hidden(tmp.path()).is_empty());
    }
}

/// The CRC-32 of a file's header and payload made right again after `edit` changed its header.
fn reseal(file: &[u8], edit: impl Fn(&mut Vec<u8>)) -> Vec<u8> {
    let vlen = u16::from_le_bytes([file[20], file[21]]) as usize;
    let header_end = 22 + vlen + 24;
    let mut h = file[..header_end].to_vec();
    let payload = &file[header_end + 4..];
    edit(&mut h);
    let mut crc = crc32fast::Hasher::new();
    crc.update(&h);
    crc.update(payload);
    h.extend_from_slice(&crc.finalize().to_le_bytes());
    h.extend_from_slice(payload);
    h
}

/// Periodic checkpoints (every 20 simulated minutes, the last two kept), then the newest one
/// corrupted, truncated or of another program version: each is named and the previous one
/// used, and the run still ends bit for bit as the one never stopped. With no usable one,
/// `resume` says so and exits with the I/O status.
#[test]
fn a_damaged_checkpoint_is_named_and_the_previous_one_used() {
    let tmp = tempfile::tempdir().unwrap();
    let (whole_dir, whole) = baseline(tmp.path());
    let steps = whole.0["steps"].as_u64().unwrap();
    let stopped = tmp.path().join("stopped");
    let o = run_cmd(&stopped)
        .args(["--checkpoint-every", "20", "--interrupt-at-step"])
        .arg((steps - 1000).to_string())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(130));
    let files = checkpoints(&stopped);
    assert_eq!(files.len(), 2, "the last two kept: {files:?}");
    type Damage = fn(Vec<u8>) -> Vec<u8>;
    let damages: [(&str, Damage, &str); 3] = [
        (
            "corrupted",
            |mut b| {
                let k = b.len() / 2;
                b[k] ^= 0x10;
                b
            },
            "corrupted",
        ),
        ("truncated", |b| b[..b.len() * 2 / 3].to_vec(), "truncated"),
        (
            "another version",
            |b| reseal(&b, |h| h[22] = b'7'),
            "written by microcolony 7",
        ),
    ];
    for (name, damage, says) in damages {
        let dir = tmp.path().join(name.replace(' ', "-"));
        std::fs::create_dir_all(dir.join("checkpoints")).unwrap();
        for f in &files {
            std::fs::copy(f, dir.join("checkpoints").join(f.file_name().unwrap())).unwrap();
        }
        let newest = dir.join("checkpoints").join(files[1].file_name().unwrap());
        std::fs::write(&newest, damage(std::fs::read(&newest).unwrap())).unwrap();
        let err = ok(&resume_cmd(&dir).output().unwrap());
        assert!(
            err.contains(&newest.display().to_string())
                && err.contains(says)
                && err.contains("using the previous one"),
            "{name}: {err}"
        );
        assert!(
            err.contains(files[0].file_name().unwrap().to_str().unwrap()),
            "{err}"
        );
        assert!(
            results(&dir) == whole,
            "{name}: resumed from the previous one differs"
        );
    }
    // Nothing usable: named, exit status 4.
    let dir = tmp.path().join("none");
    std::fs::create_dir_all(dir.join("checkpoints")).unwrap();
    std::fs::write(
        dir.join("checkpoints/step-000000000000005.ckpt"),
        b"MICROCOLONY-CKPT",
    )
    .unwrap();
    let o = resume_cmd(&dir).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(4), "{err}");
    assert!(
        err.contains("step-000000000000005.ckpt") && err.contains("truncated"),
        "{err}"
    );
    // A finished run has nothing to resume.
    let o = resume_cmd(&whole_dir).output().unwrap();
    assert_eq!(o.status.code(), Some(4));
    assert!(String::from_utf8_lossy(&o.stderr).contains("finished run"));
}

/// A real SIGINT (and SIGTERM) sent to a running `microcolony run`: it writes a checkpoint,
/// exits with status 130, and `resume` ends the run bit for bit as the one never stopped.
#[test]
fn sigint_and_sigterm_write_a_checkpoint_and_resume_completes_identically() {
    let tmp = tempfile::tempdir().unwrap();
    let (_, whole) = baseline(tmp.path());
    for (sig, name) in [(libc::SIGINT, "int"), (libc::SIGTERM, "term")] {
        let out = tmp.path().join(name);
        // A periodic checkpoint every 5 simulated minutes shows that the loop runs.
        let child = run_cmd(&out)
            .args(["--checkpoint-every", "5"])
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let started = std::time::Instant::now();
        while !out.join("checkpoints").is_dir()
            || std::fs::read_dir(out.join("checkpoints")).unwrap().count() == 0
        {
            assert!(started.elapsed().as_secs() < 60, "no checkpoint appeared");
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        assert_eq!(unsafe { libc::kill(child.id() as i32, sig) }, 0);
        let o = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(130), "SIG{name}: {err}");
        assert!(err.contains("interrupted at t ="), "{err}");
        assert!(!out.join("summary.json").exists());
        let err = ok(&resume_cmd(&out).output().unwrap());
        assert!(err.contains("resuming from"), "{err}");
        assert!(results(&out) == whole, "SIG{name}: the resumed run differs");
        assert!(hidden(&out).is_empty() && hidden(tmp.path()).is_empty());
    }
}

fn status_and_error(o: &Output) -> (Option<i32>, String) {
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).to_string(),
    )
}

/// An output that cannot be used is refused before any simulation, with a sentence and exit
/// status 4, and no temporary folder is left: an existing file, /dev/null, a folder that
/// cannot be created (in /proc) or written (read-only, when not root), a folder that holds
/// files (unless --force, which clears an earlier run's, or resume).
#[test]
fn an_output_that_cannot_be_used_is_refused_before_the_run() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    let mut bad: Vec<(PathBuf, &str)> = vec![
        (file.clone(), "is not a folder"),
        (PathBuf::from("/dev/null"), "is not a folder"),
        (PathBuf::from("/proc/microcolony/out"), "cannot be created"),
    ];
    let read_only = tmp.path().join("read-only");
    std::fs::create_dir(&read_only).unwrap();
    if unsafe { libc::geteuid() } != 0 {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&read_only, std::fs::Permissions::from_mode(0o555)).unwrap();
        bad.push((read_only.join("out"), "cannot be created"));
        bad.push((read_only.clone(), "cannot be written"));
    }
    let dev_before = hidden(Path::new("/dev"));
    for (out, says) in &bad {
        let (code, err) = status_and_error(&run_cmd(out).output().unwrap());
        assert_eq!(code, Some(4), "{}: {err}", out.display());
        assert!(err.contains(says) && err.contains("--out"), "{err}");
    }
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "x");
    assert_eq!(hidden(Path::new("/dev")), dev_before);
    assert!(hidden(tmp.path()).is_empty());

    // A folder of an earlier run: refused, untouched; --force clears it (a frame of another
    // run does not stay mixed with the new results); a folder of other files is not cleared.
    let (out, _) = baseline(tmp.path());
    let stray = out.join("brightfield");
    std::fs::create_dir(&stray).unwrap();
    std::fs::write(stray.join("frame_00099.png"), "old").unwrap();
    let (code, err) = status_and_error(&run_cmd(&out).output().unwrap());
    assert_eq!(code, Some(4));
    assert!(
        err.contains("already holds files") && err.contains("--force"),
        "{err}"
    );
    assert!(stray.join("frame_00099.png").exists());
    ok(&run_cmd(&out).arg("--force").output().unwrap());
    assert!(!stray.exists() && out.join("summary.json").exists());
    let other = tmp.path().join("other");
    std::fs::create_dir(&other).unwrap();
    std::fs::write(other.join("notes.txt"), "mine").unwrap();
    let (code, err) = status_and_error(&run_cmd(&other).arg("--force").output().unwrap());
    assert_eq!(code, Some(4));
    assert!(
        err.contains("clears only the folder of an earlier run"),
        "{err}"
    );
    assert!(other.join("notes.txt").exists());
}

/// Temporary folders and files of processes that were killed are removed by the next run
/// beside them (here of process 4,194,399, above Linux's largest pid); ours never stay.
#[test]
fn stale_temporary_folders_are_removed() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let stale = tmp.path().join(".run.partial-4194399");
    std::fs::create_dir(&stale).unwrap();
    std::fs::write(stale.join("summary.json"), "{}").unwrap();
    // Another name's, and a live process's (this test's), stay.
    let others = [
        tmp.path().join(".other.partial-4194399"),
        tmp.path()
            .join(format!(".run.partial-{}", std::process::id())),
    ];
    for o in &others {
        std::fs::create_dir(o).unwrap();
    }
    ok(&run_cmd(&out).output().unwrap());
    assert!(!stale.exists());
    assert!(others.iter().all(|o| o.exists()));
    assert!(hidden(&out).is_empty());
}

/// The exit statuses `--help` documents: 2 for a configuration error (nothing written), 4 for
/// an I/O failure, 130 for an interrupt (3, a numerical failure: tests/cli.rs).
#[test]
fn exit_statuses_are_the_documented_ones() {
    let help = bin().arg("--help").output().unwrap();
    let text = String::from_utf8_lossy(&help.stdout);
    for s in [
        "0 done",
        "2 configuration",
        "3 numerical failure",
        "4 I/O failure",
        "130 interrupted",
    ] {
        assert!(text.contains(s), "--help lacks `{s}`: {text}");
    }
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("o");
    let (code, err) = status_and_error(
        &run_cmd(&out)
            .args(["--set", "agarose.nonsense=1"])
            .output()
            .unwrap(),
    );
    assert_eq!(code, Some(2), "{err}");
    assert!(!out.exists());
    let (code, err) = status_and_error(
        &run_cmd(&out)
            .args(["--checkpoint-every", "-5"])
            .output()
            .unwrap(),
    );
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("--checkpoint-every must be a positive number"),
        "{err}"
    );
    let (code, _) = status_and_error(&run_cmd(Path::new("/dev/null")).output().unwrap());
    assert_eq!(code, Some(4));
    let (code, _) = status_and_error(
        &run_cmd(&out)
            .args(["--interrupt-at-step", "10"])
            .output()
            .unwrap(),
    );
    assert_eq!(code, Some(130));
}

/// The bright-field frames rendered before an interrupt travel in the checkpoint: the resumed
/// run writes the same frames, byte for byte, as the run never stopped.
#[test]
fn bright_field_frames_survive_a_resume() {
    let tmp = tempfile::tempdir().unwrap();
    let frames = ["--brightfield-every", "20", "--brightfield-size", "96"];
    let whole = tmp.path().join("whole");
    ok(&run_cmd(&whole).args(frames).output().unwrap());
    let steps = read_json(&whole.join("summary.json"))["steps"]
        .as_u64()
        .unwrap();
    let out = tmp.path().join("stopped");
    let o = run_cmd(&out)
        .args(frames)
        .args(["--interrupt-at-step", &(steps * 2 / 3).to_string()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(130));
    ok(&resume_cmd(&out).output().unwrap());
    let listing = |d: &Path| {
        let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(d.join("brightfield"))
            .unwrap()
            .flatten()
            .map(|e| {
                let name = e.file_name().to_string_lossy().to_string();
                (name, std::fs::read(e.path()).unwrap())
            })
            .collect();
        v.sort();
        v
    };
    let (a, b) = (listing(&whole), listing(&out));
    assert!(a.len() >= 4, "{} files", a.len());
    assert!(a == b, "the frames differ after a resume");
    assert!(results(&out) == results(&whole));
}

/// The ParaView and render frames recorded before an interrupt travel in the checkpoint too:
/// the resumed run writes the same VTK series and frame files, byte for byte.
#[test]
fn vtk_and_render_frames_survive_a_resume() {
    let tmp = tempfile::tempdir().unwrap();
    let flags = ["--vtk-every", "10", "--frames-every", "10"];
    let whole = tmp.path().join("whole");
    ok(&run_cmd(&whole).args(flags).output().unwrap());
    let steps = read_json(&whole.join("summary.json"))["steps"]
        .as_u64()
        .unwrap();
    let out = tmp.path().join("stopped");
    let o = run_cmd(&out)
        .args(flags)
        .args(["--interrupt-at-step", &(steps / 2).to_string()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(130));
    ok(&resume_cmd(&out).output().unwrap());
    let listing = |d: &Path| {
        let mut v: Vec<(String, Vec<u8>)> = ["vtk", "frames"]
            .iter()
            .flat_map(|sub| std::fs::read_dir(d.join(sub)).unwrap().flatten())
            .map(|e| {
                let name = e.file_name().to_string_lossy().to_string();
                (name, std::fs::read(e.path()).unwrap())
            })
            .collect();
        v.push((
            "colony.pvd".into(),
            std::fs::read(d.join("colony.pvd")).unwrap(),
        ));
        v.sort();
        v
    };
    let (a, b) = (listing(&whole), listing(&out));
    assert!(a.len() >= 5, "{} files", a.len());
    let names = |v: &[(String, Vec<u8>)]| v.iter().map(|f| f.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(&a), names(&b));
    for (x, y) in a.iter().zip(&b) {
        assert!(x.1 == y.1, "{} differs after a resume", x.0);
    }
}
