//! The laws of the model, each written once, pure, with its oracle tests beside it. A law is
//! a function of positions, velocities and constants alone: it knows no neighbour list, no
//! block, no thread. The passes (`crate::passes`) apply the laws over the data layout; the
//! reference gather form ([`ForceTerm`], sphere by sphere) is what their tests compare with.
//!
//! To add a force law: write it here as a pure function with its oracle test (and its
//! [`ForceTerm`] for the reference), add its constants to the per-cell `SurfaceParams` or
//! the pass's kernel (`passes::cells`), and add the term to the sphere's sum there, in a
//! fixed place of the order (docs/architecture.md walks through it).

pub mod agarose;
pub mod bending;
pub mod cell;
pub mod friction;
pub mod glass;
pub mod hertz;
pub mod motion;
pub mod stretching;
pub mod view;

pub use view::{CellLoad, ForceContext, ForceTerm};
