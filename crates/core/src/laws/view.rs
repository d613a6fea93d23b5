//! What a law may read: the read-only colony view ([`ForceContext`]) and the per-cell
//! constants of the step ([`CellLoad`], computed by `laws::cell`); and [`ForceTerm`], the
//! reference gather form of the force laws, each sphere by sphere from the full neighbour
//! rows. That form is not the path a step takes (the passes evaluate each pair and bond once):
//! it is the oracle the passes are tested against, and a plain reading of the model. This file
//! imports no law, so that every law can read it.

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

/// Per-cell quantities of the current step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CellLoad {
    /// Rest spacing s₀ = (ℓ − d)/(n − 1) (µm).
    pub rest_spacing: f64,
    /// k_s = E_b·πa²/s₀ (nN/µm).
    pub bond_stiffness: f64,
    /// κ = E_b·I/s₀ (nN·µm).
    pub bending_stiffness: f64,
    /// a_cell/n (µm²).
    pub area_per_sphere: f64,
    /// Radial edge load per sphere (nN), applied when the cell is peripheral.
    pub edge_load: f64,
}

/// A conservative or position-dependent force acting on spheres, sphere by sphere (gather
/// form: a sphere sums what acts on it).
pub trait ForceTerm: Sync {
    /// Force (nN) on sphere `i`.
    fn on_sphere(&self, i: usize, ctx: &ForceContext) -> DVec3;
}
