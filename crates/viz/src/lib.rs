//! Seeing a run: what a run saves to be looked at later, and the looking.
//!
//! - [`frame`]: a [`Frame`] is the colony at one instant as the viewers need it (spheres with
//!   their heights, velocities, forces and agarose loads; cells with their identity and
//!   lineage), captured from a `&Simulation` without changing it, and its compact file
//!   (`frames/frame_NNNNN.mcf`).
//! - [`vtk`]: VTK XML PolyData (`.vtp`) and the `.pvd` time collection for ParaView, written by
//!   hand (the `vtkio` crate is stuck at a release candidate; the format written here is small
//!   and is checked by reading it back with the real VTK library, `tests/python/test_vtk.py`).
//! - [`render`]: top views (cells as capsules, coloured by height, age, lineage, orientation or
//!   vertical load, with a scale bar, a time stamp and the invader marked) and side views (x–z,
//!   heights exaggerated by a stated factor) as PNG, and [`movie`]: an MP4 through `ffmpeg` when
//!   it is on the PATH, otherwise an animated GIF.

pub mod frame;
pub mod movie;
pub mod render;
pub mod series;
pub mod vtk;

pub use frame::{CellRecord, Frame, Lineage, Recorder};
pub use series::{render_run, write_recorded, Rendered, Written};
