//! Slurm: a sweep as a job array (one task per shard, each running its shard with C concurrent
//! runs) and an aggregation job that waits for the array (`afterany`). The scripts are plain
//! sbatch files in `<out>/slurm/`, so a user can read, edit and submit them by hand; the shards
//! merge by writing into one `<out>/runs/` (see [`crate::shard`]). Submitting again submits only
//! the shards that still have missing runs.
//!
//! Time limits: the array asks for `--signal=B:USR1@W`, W seconds before the limit; the batch
//! script passes the signal to the sweep, which then starts no new run ([`stop_on_signal`]; the
//! hook where a checkpoint will be written), lets the running ones finish, and the script
//! requeues the task, whose second life does the rest.

use crate::shard::shard_sizes;
use crate::spec::SweepSpec;
use crate::status::{status_of, RunState};
use anyhow::{bail, Context, Result};
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// Slurm's largest array index by default (MaxArraySize = 1001).
pub const MAX_ARRAY: usize = 1000;

/// What `--slurm` writes.
#[derive(Clone, Debug)]
pub struct SlurmOptions {
    /// The `microcolony` executable the nodes run (absolute path on the shared file system).
    pub program: PathBuf,
    /// The sweep folder (absolute, shared by every node).
    pub out: PathBuf,
    /// Shards (array tasks); 0: one per C runs, at most [`MAX_ARRAY`].
    pub shards: usize,
    pub partition: Option<String>,
    /// `HH:MM:SS` or `D-HH:MM:SS`.
    pub time: Option<String>,
    /// CPUs per task = concurrent runs per shard.
    pub cpus_per_task: usize,
    /// At most K array tasks at once (`--array=…%K`).
    pub array_max: Option<usize>,
    /// Seconds before the time limit for the warning signal.
    pub warn_before_s: u64,
    /// Shards redo their failed runs (`--retry-failed`).
    pub retry_failed: bool,
    /// More arguments for every shard's `microcolony sweep` (e.g. `--run-memory 4`).
    pub sweep_args: Vec<String>,
}

/// The scripts written and what they will run.
#[derive(Clone, Debug)]
pub struct SlurmPlan {
    pub sweep_script: PathBuf,
    pub aggregate_script: PathBuf,
    pub shards: usize,
    /// Shards (1-based) with runs left to do, i.e. the array indices submitted.
    pub array: Vec<usize>,
    /// Runs left to do, and runs running now (claimed by live processes: left to them).
    pub missing: usize,
    pub running: usize,
}

/// Seconds of a Slurm time limit `HH:MM:SS` or `D-HH:MM:SS`.
pub fn parse_time(text: &str) -> Result<u64> {
    let bad = || {
        anyhow::anyhow!(
            "--time {text:?} is not HH:MM:SS or D-HH:MM:SS (e.g. --time 04:00:00 for four hours)"
        )
    };
    let (days, hms) = match text.split_once('-') {
        Some((d, rest)) => (d.parse::<u64>().map_err(|_| bad())?, rest),
        None => (0, text),
    };
    let parts: Vec<u64> = hms
        .split(':')
        .map(|p| p.parse::<u64>().map_err(|_| bad()))
        .collect::<Result<_>>()?;
    let [h, m, s] = parts[..] else {
        return Err(bad());
    };
    if m >= 60 || s >= 60 {
        return Err(bad());
    }
    let total = ((days * 24 + h) * 60 + m) * 60 + s;
    if total == 0 {
        return Err(bad());
    }
    Ok(total)
}

/// `1-3,5,7-9`: Slurm's array index list.
pub fn array_ranges(indices: &[usize]) -> String {
    let mut parts = Vec::new();
    let mut i = 0;
    while i < indices.len() {
        let mut j = i;
        while j + 1 < indices.len() && indices[j + 1] == indices[j] + 1 {
            j += 1;
        }
        parts.push(if i == j {
            indices[i].to_string()
        } else {
            format!("{}-{}", indices[i], indices[j])
        });
        i = j + 1;
    }
    parts.join(",")
}

/// Quotes a word for bash.
fn sh(word: &str) -> String {
    if !word.is_empty()
        && word
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "/._-+=:@%,".contains(c))
    {
        word.to_string()
    } else {
        format!("'{}'", word.replace('\'', "'\\''"))
    }
}

/// Writes `<out>/sweep.toml`, `<out>/slurm/sweep.sbatch` and `<out>/slurm/aggregate.sbatch`.
pub fn write_scripts(spec: &SweepSpec, opts: &SlurmOptions) -> Result<SlurmPlan> {
    spec.check()?;
    if !opts.out.is_absolute() || !opts.program.is_absolute() {
        bail!("the Slurm scripts need absolute paths (the output folder and the program)");
    }
    if opts.cpus_per_task == 0 {
        bail!("--cpus-per-task must be at least 1");
    }
    if opts.array_max == Some(0) {
        bail!("--array-max must be at least 1 (the number of array tasks running at once)");
    }
    let runs = spec.run_count();
    let shards = if opts.shards > 0 {
        opts.shards
    } else {
        runs.div_ceil(opts.cpus_per_task).clamp(1, MAX_ARRAY)
    };
    if shards > MAX_ARRAY {
        bail!("{shards} shards exceed Slurm's default largest array ({MAX_ARRAY} tasks); use --shards {MAX_ARRAY} or fewer");
    }
    let warn = match &opts.time {
        Some(t) => opts.warn_before_s.min(parse_time(t)? / 2),
        None => opts.warn_before_s,
    };
    let out = &opts.out;
    let dir = out.join("slurm");
    std::fs::create_dir_all(dir.join("logs")).with_context(|| {
        format!(
            "could not create {}; is the output folder writable?",
            dir.display()
        )
    })?;
    std::fs::create_dir_all(crate::record::runs_dir(out))?;
    crate::record::write_atomic(&out.join("sweep.toml"), spec.to_toml_string().as_bytes())?;

    // The shards with something left to do.
    let status = status_of(spec, out);
    let points = spec.points().len();
    let mut todo = vec![false; shards];
    let (mut missing, mut running) = (0, 0);
    for (t, st) in &status.runs {
        let left = match st {
            RunState::Missing { .. } => true,
            RunState::Failed(_) => opts.retry_failed,
            RunState::Running(_) => {
                running += 1;
                false
            }
            RunState::Ok => false,
        };
        if left {
            missing += 1;
            todo[crate::shard::shard_of(t, points, shards) - 1] = true;
        }
    }
    let array: Vec<usize> = (1..=shards).filter(|&i| todo[i - 1]).collect();

    let p = sh(&opts.program.to_string_lossy());
    let o = sh(&out.to_string_lossy());
    let logs = out.join("slurm").join("logs");
    let mut head = format!(
        "#!/bin/bash\n# Written by `microcolony sweep --slurm` for the sweep {name} ({runs} runs in {shards} shards).\n# Rerun that command (with --submit) to submit only what is still missing.\n",
        name = spec.name
    );
    let mut common = String::new();
    if let Some(part) = &opts.partition {
        common += &format!("#SBATCH --partition={}\n", sh(part));
    }
    if let Some(t) = &opts.time {
        common += &format!("#SBATCH --time={t}\n");
    }
    let mut sweep = std::mem::take(&mut head);
    sweep += &format!("#SBATCH --job-name={}\n", sh(&format!("mc-{}", spec.name)));
    sweep += &format!(
        "#SBATCH --array={}{}\n",
        if array.is_empty() {
            "1".to_string()
        } else {
            array_ranges(&array)
        },
        opts.array_max.map(|k| format!("%{k}")).unwrap_or_default()
    );
    sweep += &format!("#SBATCH --cpus-per-task={}\n", opts.cpus_per_task);
    sweep += &common;
    sweep += &format!(
        "#SBATCH --output={}\n#SBATCH --open-mode=append\n#SBATCH --requeue\n#SBATCH --signal=B:USR1@{warn}\n",
        sh(&logs.join("sweep-%A_%a.out").to_string_lossy())
    );
    let mut args = vec![
        "--shard".to_string(),
        format!("\"$SLURM_ARRAY_TASK_ID/{shards}\""),
        "--jobs".into(),
        opts.cpus_per_task.to_string(),
        "--quiet".into(),
    ];
    if opts.retry_failed {
        args.push("--retry-failed".into());
    }
    args.extend(opts.sweep_args.iter().map(|a| sh(a)));
    sweep += &format!(
        r#"
set -u
echo "shard $SLURM_ARRAY_TASK_ID/{shards} of {name} on $(hostname), job ${{SLURM_ARRAY_JOB_ID}}_$SLURM_ARRAY_TASK_ID"
# In the background, so that this shell can pass Slurm's warning (USR1) on: the sweep then
# starts no new run, lets the running ones finish, and this task is requeued for the rest.
{p} sweep {o}/sweep.toml --out {o} {args} &
pid=$!
warned=
trap 'warned=1; kill -USR1 "$pid" 2>/dev/null' USR1
wait "$pid"; rc=$?
if [ -n "$warned" ]; then
  wait "$pid"; rc=$?
  echo "time limit near: requeueing this task for the runs it did not start"
  scontrol requeue "${{SLURM_ARRAY_JOB_ID}}_$SLURM_ARRAY_TASK_ID"
fi
exit "$rc"
"#,
        name = spec.name,
        args = args.join(" ")
    );
    let mut agg = format!(
        "#!/bin/bash\n# Written by `microcolony sweep --slurm`: aggregates the sweep {} once its array is over\n# (submit with --dependency=afterany:ARRAY_JOB_ID).\n",
        spec.name
    );
    agg += &format!(
        "#SBATCH --job-name={}\n",
        sh(&format!("mc-{}-aggregate", spec.name))
    );
    agg += "#SBATCH --cpus-per-task=1\n";
    agg += &common;
    agg += &format!(
        "#SBATCH --output={}\n",
        sh(&logs.join("aggregate-%j.out").to_string_lossy())
    );
    agg += &format!("\nset -u\n{p} sweep status {o}\n{p} aggregate {o}\n");

    let sweep_script = dir.join("sweep.sbatch");
    let aggregate_script = dir.join("aggregate.sbatch");
    crate::record::write_atomic(&sweep_script, sweep.as_bytes())?;
    crate::record::write_atomic(&aggregate_script, agg.as_bytes())?;
    Ok(SlurmPlan {
        sweep_script,
        aggregate_script,
        shards,
        array,
        missing,
        running,
    })
}

impl SlurmPlan {
    /// The commands that submit both jobs.
    pub fn commands(&self) -> String {
        format!(
            "jid=$(sbatch --parsable {} | cut -d';' -f1)\nsbatch --dependency=afterany:$jid {}\n",
            sh(&self.sweep_script.to_string_lossy()),
            sh(&self.aggregate_script.to_string_lossy())
        )
    }

    /// Submits the array and the aggregation after it; returns both job ids.
    pub fn submit(&self) -> Result<(String, String)> {
        let array = sbatch(&[self.sweep_script.to_string_lossy().as_ref()])?;
        let agg = sbatch(&[
            &format!("--dependency=afterany:{array}"),
            self.aggregate_script.to_string_lossy().as_ref(),
        ])?;
        Ok((array, agg))
    }
}

fn sbatch(args: &[&str]) -> Result<String> {
    let out = std::process::Command::new("sbatch")
        .arg("--parsable")
        .args(args)
        .output()
        .context("could not run sbatch; is this a Slurm login node (is sbatch on the PATH)?")?;
    if !out.status.success() {
        bail!(
            "sbatch {} failed: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let id = text.trim().split(';').next().unwrap_or("").to_string();
    if id.is_empty() {
        bail!("sbatch {} printed no job id", args.join(" "));
    }
    Ok(id)
}

/// A flag raised by SIGUSR1 (Slurm's warning before the time limit, passed on by the batch
/// script): give it to [`crate::SweepOptions::stop`]. This is the hook where a checkpoint of the
/// running runs belongs once runs can be resumed from one.
pub fn stop_on_signal() -> Result<Arc<AtomicBool>> {
    let flag = Arc::new(AtomicBool::new(false));
    signal_hook::flag::register(signal_hook::consts::SIGUSR1, Arc::clone(&flag))
        .context("could not listen for Slurm's warning signal (USR1)")?;
    Ok(flag)
}

/// The shard sizes of `spec` in `count` shards (for reports).
pub fn sizes(spec: &SweepSpec, count: usize) -> Vec<usize> {
    shard_sizes(&spec.tasks(), spec.points().len(), count)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_and_array_lists() {
        assert_eq!(parse_time("01:02:03").unwrap(), 3723);
        assert_eq!(parse_time("2-00:00:10").unwrap(), 2 * 86400 + 10);
        for bad in ["1:2", "00:61:00", "00:00:00", "x", "1-2"] {
            assert!(parse_time(bad)
                .unwrap_err()
                .to_string()
                .contains("HH:MM:SS"));
        }
        assert_eq!(array_ranges(&[1, 2, 3, 5, 7, 8]), "1-3,5,7-8");
        assert_eq!(array_ranges(&[4]), "4");
    }
}
