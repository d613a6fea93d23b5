//! The derived quantities: E_a(C_a), k(C_a), the sphere geometry and the modes ω the
//! time-step guards bound (MODEL.md M7; decisions 0002, 0013).

use super::{Config, FrictionLaw, GlassContactModulus};

impl Config {
    /// Agarose Young's modulus E_a(C_a) (kPa).
    pub fn agarose_modulus(&self) -> f64 {
        self.agarose.modulus_slope_kpa * self.agarose.concentration
            + self.agarose.modulus_offset_kpa
    }

    /// Surface friction coefficient k(C_a) of the chosen law (dimensionless).
    pub fn friction_coefficient(&self) -> f64 {
        let sf = &self.surface_friction;
        let ea = self.agarose_modulus();
        match sf.law {
            FrictionLaw::Constant => sf.k0,
            FrictionLaw::Inverse => sf.k0 * sf.reference_modulus_kpa / ea,
            FrictionLaw::Piecewise => {
                let c = self.agarose.concentration.min(sf.breakpoint_concentration);
                let ea_c = self.agarose.modulus_slope_kpa * c + self.agarose.modulus_offset_kpa;
                sf.k0 * sf.reference_modulus_kpa / ea_c
            }
        }
    }

    /// Sphere radius a (µm).
    pub fn sphere_radius(&self) -> f64 {
        0.5 * self.cell.diameter
    }

    /// Largest number of spheres a cell reaches (just before division): 2·n_b − 1.
    pub fn max_spheres(&self) -> usize {
        2 * self.cell.spheres_at_birth - 1
    }

    /// Smallest rest spacing of consecutive sphere centres over a cell cycle (at birth).
    pub fn min_rest_spacing(&self) -> f64 {
        let nb = self.cell.spheres_at_birth as f64;
        // Just after each insertion the spacing is (ℓ_b(1+j/n_b) − d)/(n_b + j − 1); the minimum
        // over j is at j = 0 for the paper's numbers, but take the minimum honestly.
        (0..self.cell.spheres_at_birth)
            .map(|j| {
                let l = self.cell.birth_length * (1.0 + j as f64 / nb);
                (l - self.cell.diameter) / (nb + j as f64 - 1.0)
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// Fastest axial mode ω = √(4·k_s,max/m) (1/h), the M7 estimate.
    pub fn omega_axial(&self) -> f64 {
        let a = self.sphere_radius();
        let ks =
            self.cell.youngs_modulus_kpa * std::f64::consts::PI * a * a / self.min_rest_spacing();
        crate::laws::motion::omega_chain(ks, self.cell.sphere_mass)
    }

    /// Fastest bending (zig-zag) mode ω = √(16·κ/(b²·m)), κ = E_b·I/b (1/h).
    pub fn omega_bending(&self) -> f64 {
        let a = self.sphere_radius();
        let b = self.min_rest_spacing();
        let ei = self.cell.youngs_modulus_kpa * std::f64::consts::PI * a.powi(4) / 4.0;
        (16.0 * ei / (b * b * b * self.cell.sphere_mass)).sqrt()
    }

    /// The largest vertical agarose load one sphere can carry (nN), for the time-step guard:
    /// the load at the disk's clamped edge, r = R − d/2, of the smallest colony (one cell at
    /// birth, or R₀), with the largest area per sphere of a cell cycle stretched by
    /// `run.failure_strain`.
    pub fn largest_sphere_load(&self) -> f64 {
        let c = &self.cell;
        let d = c.diameter;
        let capsule = |l: f64| (l - d) * d + std::f64::consts::PI * 0.25 * d * d;
        let nb = c.spheres_at_birth;
        let aps = (0..nb)
            .map(|j| {
                // Just before sphere nb + j + 1 is inserted, or before division.
                let l = c.birth_length * (1.0 + (j + 1) as f64 / nb as f64);
                capsule(l * (1.0 + self.run.failure_strain)) / (nb + j) as f64
            })
            .fold(0.0, f64::max);
        let r = (capsule(c.birth_length) / std::f64::consts::PI)
            .sqrt()
            .max(self.colony.min_radius);
        let edge = (r - 0.5 * d).max(0.0);
        aps * self.agarose_modulus() * d / (std::f64::consts::PI * (r * r - edge * edge).sqrt())
    }

    /// The glass contact's mode ω = √(k_g/m) at twice [`Config::largest_sphere_load`] (the
    /// load of a sphere that also bears a neighbour's push), k_g = dF/dδ of the Hertz law (1/h).
    pub fn omega_glass(&self) -> f64 {
        (self.glass_stiffness_at(2.0 * self.largest_sphere_load()) / self.cell.sphere_mass).sqrt()
    }

    /// The glass contact's stiffness dF/dδ under a load of `load` nN (nN/µm): for
    /// F = C·δ^(3/2), C = (4/3)·E_g·√a, it is (3/2)·C^(2/3)·F^(1/3).
    pub fn glass_stiffness_at(&self, load: f64) -> f64 {
        let c = 4.0 / 3.0 * self.glass_contact_modulus() * self.sphere_radius().sqrt();
        1.5 * c.powf(2.0 / 3.0) * load.max(0.0).powf(1.0 / 3.0)
    }

    /// The modulus E_g of the glass contact (kPa): E_glass, or the combined modulus.
    pub fn glass_contact_modulus(&self) -> f64 {
        match self.glass.contact_modulus {
            GlassContactModulus::Combined => {
                let nu2 = 1.0 - self.cell.poisson_ratio.powi(2);
                1.0 / (nu2 / self.cell.youngs_modulus_kpa + nu2 / self.glass.youngs_modulus_kpa)
            }
            GlassContactModulus::Glass => self.glass.youngs_modulus_kpa,
        }
    }

    /// The cell–cell Hertz contact's mode ω = √(2k/m) at an overlap of a/2 (1/h).
    pub fn omega_contact(&self) -> f64 {
        let a = self.sphere_radius();
        let e = crate::laws::hertz::contact_modulus(
            self.cell.youngs_modulus_kpa,
            self.cell.poisson_ratio,
        );
        // F = (4/3)·E*·√(a/2)·δ^(3/2): dF/dδ = 2·E*·√(a/2)·√δ.
        let k = 2.0 * e * (0.5 * a).sqrt() * (0.5 * a).sqrt();
        (2.0 * k / self.cell.sphere_mass).sqrt()
    }
}
