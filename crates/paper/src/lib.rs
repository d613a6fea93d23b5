//! # microcolony-paper
//!
//! The experiments of Grant, Wacław, Allen & Cicuta (2014) on the sweep engine
//! (microcolony-sweep): the paper's run sets ([`builtin`], MODEL.md M11), its figures
//! ([`figures`], drawn with the one plotting layer `microcolony_analysis::plot`), the
//! reproduction report ([`reproduce`]) and the calibration of free parameters ([`calibrate`]).
//! The command line that drives them is in the `microcolony` program.

pub mod builtin;
pub mod calibrate;
pub mod figures;
pub mod reproduce;

pub use builtin::{builtin, builtin_name, builtin_on, load_spec, BUILTIN_NAMES, CONCENTRATIONS};
pub use reproduce::{reproduce, ReproduceOptions};

/// Result type of this crate (errors are sentences that say what to do).
pub type Result<T> = anyhow::Result<T>;
