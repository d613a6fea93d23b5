//! # microcolony-sweep
//!
//! The sweep engine of the microcolony model (MODEL.md M11), a library any caller can drive: a
//! base configuration, axes (any configuration key and its values), optional zipped variants and
//! a replicate count ([`spec`]). Every run is single-threaded, `jobs` of them at once
//! ([`runner`]); each result is written atomically to `<out>/runs/<run-id>.json` ([`record`]),
//! so a rerun of the same sweep only does the missing runs ([`hash`] derives the run ids and
//! seeds). Failed runs (invalid configuration, non-finite numerics, panics) are recorded, never
//! lost. [`aggregate`] turns the run files into `points.csv` (mean, SEM, SD, n, failures per
//! point and measure). The paper's sets, figures, `reproduce` and `calibrate` are built on this
//! engine in microcolony-paper; the command line is in the `microcolony` program.
//!
//! ```no_run
//! use microcolony_sweep::{run_sweep, aggregate, SweepSpec};
//! let mut base = microcolony::Config::default();
//! base.run.max_minutes = 120.0;
//! let spec = SweepSpec::new(
//!     "calibration",
//!     base,
//!     vec![("surface_friction.k0".into(), vec![0.5.into(), 0.7.into()])],
//!     5,
//!     1,
//! );
//! let summary = run_sweep(&spec, std::path::Path::new("out/calibration"), 2, true).unwrap();
//! let stats = aggregate(std::path::Path::new("out/calibration")).unwrap();
//! # let _ = (summary, stats);
//! ```

pub mod aggregate;
pub mod hash;
pub mod isolate;
pub mod one_run;
pub mod record;
pub mod runner;
pub mod shard;
pub mod slurm;
pub mod spec;
pub mod status;

pub use aggregate::{aggregate, MeasureStats, PointStats, ProfileStats};
pub use isolate::{serve_child_if_asked, Isolation};
pub use record::{RunRecord, Series, Status};
pub use runner::{
    failed_record, run_sweep, run_sweep_with, DrawFigures, SweepOptions, SweepSummary,
};
pub use shard::Shard;
pub use spec::{FigureKind, Point, RunTask, SweepSpec, Variant};

/// Result type of this crate (errors are sentences that say what to do).
pub type Result<T> = anyhow::Result<T>;
