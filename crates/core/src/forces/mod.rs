//! Force laws, one per module. Each module gives the law as a pure function (tested against an
//! analytic oracle next to it); [`ForceTerm`] is the boundary through which the integrator sees
//! them, sphere by sphere (gather form: a sphere sums what acts on it, so the loop is parallel
//! and its result does not depend on the number of threads).

pub mod agarose;
pub mod bending;
pub mod glass;
pub mod hertz;
pub mod stretching;

use glam::DVec3;

/// Read-only view of everything a force term may need for sphere `i`.
pub use crate::simulation::ForceContext;

/// A conservative or position-dependent force acting on spheres.
pub trait ForceTerm: Sync {
    fn name(&self) -> &'static str;
    /// Force (nN) on sphere `i`.
    fn on_sphere(&self, i: usize, ctx: &ForceContext) -> DVec3;
}
