//! Files a run writes: summary.json, timeseries.csv, cells.csv and the figure. Everything is
//! written into a temporary sibling folder first and moved into place at the end, so a failed
//! run leaves no half-written output folder.

use anyhow::{Context, Result};
use microcolony::measure::{Sample, SphereRow};
/// The summary (what summary.json holds) is made by the run driver that the Python bindings
/// share, so both report the same numbers.
pub use microcolony_driver::Summary;
use std::path::Path;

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
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp)?;
    }
    std::fs::create_dir_all(&tmp).with_context(|| format!("could not create {}", tmp.display()))?;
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
        Ok(())
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_dir_all(&tmp);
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
    std::fs::remove_dir_all(&tmp).ok();
    Ok(())
}
