//! The reference gather form of the force laws: each law sphere by sphere, from the full
//! neighbour rows. Not the path a step takes (the passes evaluate each pair and bond once):
//! the oracle the passes are tested against, and a plain reading of the model.

use super::cell::CellLoad;
use crate::geometry::Geometry;
use crate::neighbour::NeighbourList;
use crate::state::State;
use glam::DVec3;

/// Read-only view of everything a force law may need for sphere `i`.
pub struct ForceContext<'a> {
    pub state: &'a State,
    pub neighbours: &'a NeighbourList,
    pub geometry: &'a Geometry,
    pub cells: &'a [CellLoad],
    pub radius: f64,
    pub depth: f64,
    pub agarose_modulus: f64,
    pub cell_e_star: f64,
}

/// A conservative or position-dependent force acting on spheres, sphere by sphere (gather
/// form: a sphere sums what acts on it).
pub trait ForceTerm: Sync {
    /// Force (nN) on sphere `i`.
    fn on_sphere(&self, i: usize, ctx: &ForceContext) -> DVec3;
}
