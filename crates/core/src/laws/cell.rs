//! The per-cell constants of the elastic and agarose laws at a step: rest spacing, bond and
//! bending stiffness, area per sphere and the radial edge load (MODEL.md M4, M6).

pub use super::view::CellLoad;
use super::{agarose, bending, stretching};
use crate::config::Config;
use crate::geometry::Geometry;
use crate::state::State;

/// The constants of the per-cell loads.
pub struct CellLoadParams {
    radius: f64,
    diameter: f64,
    youngs_modulus: f64,
    /// E_b·I.
    bending_modulus: f64,
    radial_multiplier: f64,
    /// E_a the loads use now (ramped).
    agarose_modulus: f64,
}

impl CellLoadParams {
    /// The constants of `c`, with the agarose modulus the loads use now.
    pub fn new(c: &Config, agarose_modulus: f64) -> Self {
        let a = c.sphere_radius();
        let eb = c.cell.youngs_modulus_kpa;
        Self {
            radius: a,
            diameter: c.cell.diameter,
            youngs_modulus: eb,
            bending_modulus: eb * bending::second_moment(a),
            radial_multiplier: c.agarose.radial_multiplier,
            agarose_modulus,
        }
    }

    /// Per-cell quantities of cell `cell` that depend on its rest length and current shape.
    #[inline]
    pub fn of(&self, s: &State, g: &Geometry, cell: usize) -> CellLoad {
        let (a, d, eb) = (self.radius, self.diameter, self.youngs_modulus);
        let n = s.count[cell] as usize;
        let s0 = (s.rest_length[cell] - d) / (n - 1) as f64;
        let aps = agarose::capsule_area(d + s.projected_centreline(cell), d) / n as f64;
        let disk = g.disk_of(g.cell_disk[cell]);
        CellLoad {
            rest_spacing: s0,
            bond_stiffness: stretching::stiffness(eb, a, s0),
            bending_stiffness: self.bending_modulus / s0,
            area_per_sphere: aps,
            edge_load: aps
                * agarose::edge_stress(self.agarose_modulus, d, disk.radius)
                * self.radial_multiplier,
        }
    }
}
