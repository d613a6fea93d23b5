//! Contact with the glass slide (MODEL.md M2, M5): the glass is z = h(x, y) with
//! h = A·sin(2πx/λ)·sin(2πy/λ); where the gap g = z − a − h is negative the sphere is pushed up
//! (+z) with Hertz F = (4/3)·E*_g·√a·(−g)^(3/2).

use super::{hertz, ForceContext, ForceTerm};
use crate::config::{Config, GlassContactModulus};
use glam::DVec3;
use std::f64::consts::PI;

#[derive(Clone, Copy, Debug)]
pub struct Glass {
    pub amplitude: f64,
    pub wavenumber: f64,
    pub e_star: f64,
    pub radius: f64,
}

impl Glass {
    pub fn from_config(c: &Config) -> Self {
        let nu2 = 1.0 - c.cell.poisson_ratio.powi(2);
        let e_star = match c.glass.contact_modulus {
            GlassContactModulus::Combined => {
                1.0 / (nu2 / c.cell.youngs_modulus_kpa + nu2 / c.glass.youngs_modulus_kpa)
            }
            GlassContactModulus::Glass => c.glass.youngs_modulus_kpa,
        };
        Self {
            amplitude: c.glass.amplitude,
            wavenumber: 2.0 * PI / c.glass.wavelength,
            e_star,
            radius: c.sphere_radius(),
        }
    }

    /// Height of the glass surface at (x, y).
    #[inline]
    pub fn height(&self, x: f64, y: f64) -> f64 {
        self.amplitude * (self.wavenumber * x).sin() * (self.wavenumber * y).sin()
    }

    /// Gap between the sphere's surface and the glass, g = z − a − h(x, y).
    #[inline]
    pub fn gap(&self, x: f64, y: f64, z: f64) -> f64 {
        z - self.radius - self.height(x, y)
    }

    /// Upward force (nN) for a given gap.
    #[inline]
    pub fn force(&self, gap: f64) -> f64 {
        hertz::force(self.e_star, self.radius, -gap)
    }
}

impl ForceTerm for Glass {
    fn name(&self) -> &'static str {
        "glass"
    }

    #[inline]
    fn on_sphere(&self, i: usize, ctx: &ForceContext) -> DVec3 {
        let s = ctx.state;
        DVec3::new(0.0, 0.0, self.force(self.gap(s.x[i], s.y[i], s.z[i])))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn combined_modulus_and_force() {
        let g = Glass::from_config(&Config::default());
        // 1/E* = 0.75/375 + 0.75/10000
        assert!((g.e_star - 1.0 / (0.75 / 375.0 + 0.75 / 10_000.0)).abs() < 1e-9);
        assert_eq!(g.force(0.01), 0.0);
        let f = g.force(-0.1);
        assert!((f - 4.0 / 3.0 * g.e_star * 0.7f64.sqrt() * 0.1f64.powf(1.5)).abs() < 1e-12);
        // Height modulation ±A, zero on the grid lines.
        assert!(g.height(0.25, 0.25) - 0.01 < 1e-15);
        assert!(g.height(0.0, 0.3).abs() < 1e-15);
        // Equilibrium indentation under load N: (3N/(4E*√a))^(2/3).
        let n = 80.0;
        let delta = (3.0 * n / (4.0 * g.e_star * 0.7f64.sqrt())).powf(2.0 / 3.0);
        assert!((g.force(-delta) - n).abs() < 1e-9);
    }
}
