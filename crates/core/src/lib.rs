//! # microcolony
//!
//! The individual-based model of Grant, Wacław, Allen & Cicuta (2014): E. coli cells as elastic
//! rods of overlapping spheres, growing and dividing between a glass slide and an implicit
//! agarose gel, up to the first cell that leaves the plane (invasion). No I/O happens here.
//!
//! Layout (docs/architecture.md), in the direction data flows:
//! - [`config`] (the parameters), [`state`] (the colony, struct-of-arrays), [`neighbour`]
//!   (cell-list search, half list), [`geometry`] (the colony as a disk), [`parallel`]
//!   (deterministic loops and the [`Execution`] settings), [`simd`] (the only intrinsics);
//! - [`laws`]: each force and friction law once, pure, with its oracle tests;
//! - [`passes`]: the loops over the data layout that apply the laws (Hertz pairs, the
//!   per-cell force pass, the drift);
//! - [`integrator`]: the time-stepping boundary, and today's scheme in `integrator::inertial`;
//! - [`simulation`]: one colony (config, state, integrator, neighbour list, geometry, RNG,
//!   growth events from [`growth`]);
//! - [`measure`] (the observers' measurements, into [`record`]'s types), [`run`] (the loop,
//!   invasion, failures, observers), [`snapshot`] (the complete state as plain data, for
//!   checkpoints).

pub mod builders;
pub mod config;
pub mod geometry;
pub mod growth;
pub mod integrator;
pub mod laws;
pub mod measure;
pub mod neighbour;
pub mod parallel;
pub mod passes;
pub mod profile;
pub mod record;
pub mod run;
pub mod simd;
pub mod simulation;
pub mod snapshot;
pub mod state;

pub use config::{Config, Preset};
pub use parallel::Execution;
pub use run::{Control, Failure, Observer, Outcome, StopReason};
pub use simulation::Simulation;
pub use snapshot::Snapshot;
