//! # microcolony-sweep
//!
//! Parameter sweeps of the microcolony model (MODEL.md M11): a base configuration, axes (any
//! configuration key and its values), optional zipped variants and a replicate count. Every run
//! is single-threaded, `jobs` of them at once; each result is written atomically to
//! `<out>/runs/<run-id>.json`, so a rerun of the same sweep only does the missing runs. Failed
//! runs (invalid configuration, non-finite numerics, panics) are recorded, never lost.
//! [`aggregate`] turns the run files into `points.csv` (mean, SEM, SD, n, failures per point and
//! measure); [`figures`] draws the paper's figures; [`reproduce`] runs every row of M11 and
//! writes a report that sets each claim of the paper beside what was measured.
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
pub mod builtin;
pub mod calibrate;
pub mod cli;
pub mod figures;
pub mod hash;
pub mod plot;
pub mod record;
pub mod reproduce;
pub mod runner;
pub mod spec;

pub use aggregate::{aggregate, MeasureStats, PointStats, ProfileStats};
pub use builtin::{builtin, builtin_on, BUILTIN_NAMES};
pub use cli::{
    run_aggregate_cmd, run_calibrate_cmd, run_reproduce_cmd, run_sweep_cmd, AggregateArgs,
    CalibrateArgs, ReproduceArgs, SweepArgs,
};
pub use record::{RunRecord, Series, Status};
pub use runner::{failed_record, run_sweep, run_sweep_with, SweepOptions, SweepSummary};
pub use spec::{FigureKind, Point, RunTask, SweepSpec, Variant};

/// Result type of this crate (errors are sentences that say what to do).
pub type Result<T> = anyhow::Result<T>;
