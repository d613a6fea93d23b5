//! # microcolony
//!
//! The individual-based model of Grant, Wacław, Allen & Cicuta (2014): E. coli cells as elastic
//! rods of overlapping spheres, growing and dividing between a glass slide and an implicit
//! agarose gel, up to the first cell that leaves the plane (invasion).
//!
//! Layout: [`config`] (what: parameters), [`state`] (the colony, struct-of-arrays),
//! [`forces`] (one force law per module), [`friction`] (low-speed friction laws),
//! [`integrator`] (how: symplectic Euler), [`growth`] (growth and division events),
//! [`neighbour`] (cell-list search), [`geometry`] (the colony as a disk), [`measure`]
//! (observers' measurements), [`simulation`] (a run), [`simd`] (vector paths chosen at run
//! time). No I/O happens here.

pub mod builders;
pub mod config;
pub mod forces;
pub mod friction;
pub mod geometry;
pub mod growth;
pub mod integrator;
pub mod measure;
pub mod neighbour;
pub mod parallel;
pub mod simd;
pub mod simulation;
pub mod state;

pub use config::{Config, Preset};
pub use simulation::{Failure, Observer, Outcome, Simulation, StopReason};
