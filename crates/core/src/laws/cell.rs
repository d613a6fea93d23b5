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

impl CellLoad {
    /// The stretching and bending constants (s₀, k_s, κ) of the cell once its rest length has
    /// grown by `growth` (µm) over its `spheres` spheres: s₀ + growth/(n − 1), with k_s and κ
    /// ∝ 1/s₀ as [`CellLoadParams::of`] sets them. The overdamped scheme balances the forces
    /// at the end of its step, so its elastic energy reads the rest length of then (decision
    /// 0031).
    #[inline]
    pub fn grown(&self, growth: f64, spheres: usize) -> (f64, f64, f64) {
        let s0 = self.rest_spacing + growth / (spheres - 1) as f64;
        let scale = self.rest_spacing / s0;
        (
            s0,
            self.bond_stiffness * scale,
            self.bending_stiffness * scale,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Preset;
    use crate::geometry::Geometry;
    use glam::DVec3;

    /// A cell grown by Δℓ has the constants of a cell whose rest length is ℓ + Δℓ.
    #[test]
    fn a_grown_cell_has_the_constants_of_its_longer_rest_length() {
        let c = Preset::Overdamped.config();
        let p = CellLoadParams::new(&c, 100.0);
        let n = 9;
        let pts: Vec<DVec3> = (0..n)
            .map(|j| DVec3::new(0.4 * j as f64, 0.0, 0.7))
            .collect();
        let v = vec![DVec3::ZERO; n];
        let mut s = State::default();
        s.push_cell(&pts, &v, 4.0, 0.0, 0, u64::MAX, 0, 0.0);
        let mut g = Geometry::default();
        g.disks.push(crate::geometry::Disk {
            radius: 10.0,
            ..Default::default()
        });
        g.cell_disk.push(0);
        let now = p.of(&s, &g, 0);
        let growth = 0.037;
        s.rest_length[0] += growth;
        let later = p.of(&s, &g, 0);
        let (s0, ks, kappa) = now.grown(growth, n);
        for (got, want) in [
            (s0, later.rest_spacing),
            (ks, later.bond_stiffness),
            (kappa, later.bending_stiffness),
        ] {
            assert!((got - want).abs() <= 1e-14 * want, "{got} against {want}");
        }
        assert!(later.rest_spacing > now.rest_spacing);
    }
}
