//! Contact with the glass slide (MODEL.md M2, M5): the glass is z = h(x, y) with
//! h = A·sin(2πx/λ)·sin(2πy/λ); where the gap g = z − a − h is negative the sphere is pushed
//! with Hertz F = (4/3)·E_g·√a·(−g)^(3/2), E_g = E_glass (the paper's reading, M5 as corrected)
//! or the combined modulus (the earlier misreading), along +z (`glass.force = "vertical"`) or
//! along ∇g = (−∂h/∂x, −∂h/∂y, 1) (`"normal"`: the force of the potential (2/5)·C·(−g)^(5/2)).

use super::hertz;
use super::view::{ForceContext, ForceTerm};
use crate::config::{Config, GlassForce};
use glam::DVec3;
use std::f64::consts::PI;

#[derive(Clone, Copy, Debug)]
pub struct Glass {
    pub amplitude: f64,
    pub wavenumber: f64,
    /// 1/λ (1/µm): the height is evaluated in turns, x/λ.
    pub inv_wavelength: f64,
    /// (4/3)·E*_g·√a (nN/µm^(3/2)).
    pub prefactor: f64,
    pub e_star: f64,
    pub radius: f64,
    /// The force along ∇g (true) or +z.
    pub normal: bool,
}

impl Glass {
    pub fn from_config(c: &Config) -> Self {
        let e_star = c.glass_contact_modulus();
        let radius = c.sphere_radius();
        Self {
            prefactor: hertz::prefactor_of(e_star, radius),
            amplitude: c.glass.amplitude,
            wavenumber: 2.0 * PI / c.glass.wavelength,
            inv_wavelength: 1.0 / c.glass.wavelength,
            e_star,
            radius: c.sphere_radius(),
            normal: c.glass.force == GlassForce::Normal,
        }
    }

    /// The slope (∂h/∂x, ∂h/∂y) of the glass at (x, y).
    #[inline]
    pub fn slope(&self, x: f64, y: f64) -> (f64, f64) {
        let (tx, ty) = (x * self.inv_wavelength, y * self.inv_wavelength);
        let ak = self.amplitude * self.wavenumber;
        (
            ak * sin_turns(tx + 0.25) * sin_turns(ty),
            ak * sin_turns(tx) * sin_turns(ty + 0.25),
        )
    }

    /// The force on a sphere at (x, y, z): magnitude [`Glass::force`] along +z, or along ∇g.
    #[inline]
    pub fn force_vector(&self, x: f64, y: f64, z: f64) -> DVec3 {
        let f = self.force(self.gap(x, y, z));
        if self.normal && f > 0.0 {
            let (hx, hy) = self.slope(x, y);
            DVec3::new(-f * hx, -f * hy, f)
        } else {
            DVec3::new(0.0, 0.0, f)
        }
    }

    /// Height of the glass surface at (x, y).
    #[inline]
    pub fn height(&self, x: f64, y: f64) -> f64 {
        self.amplitude * sin_turns(x * self.inv_wavelength) * sin_turns(y * self.inv_wavelength)
    }

    /// Gap between the sphere's surface and the glass, g = z − a − h(x, y).
    #[inline]
    pub fn gap(&self, x: f64, y: f64, z: f64) -> f64 {
        z - self.radius - self.height(x, y)
    }

    /// Energy (nN·µm) of the contact at a given gap, (2/5)·C·(−g)^(5/2).
    #[inline]
    pub fn energy(&self, gap: f64) -> f64 {
        hertz::energy_of(self.prefactor, -gap)
    }

    /// Stiffness (nN/µm) of the contact at a given gap, −dF/dg.
    #[inline]
    pub fn stiffness(&self, gap: f64) -> f64 {
        hertz::stiffness(self.prefactor, -gap)
    }

    /// Upward force (nN) for a given gap.
    #[inline]
    pub fn force(&self, gap: f64) -> f64 {
        // Without a branch: whether a sphere touches the glass is not predictable.
        hertz::magnitude(self.prefactor, (-gap).max(0.0))
    }
}

/// sin(2π·t), for the glass height, inlined (libm's `sin` is a call, and a large part of a step).
/// The turn count is reduced exactly (t − round(t), then the reflection sin(π − u) = sin u) to
/// u = 2π·r with |u| ≤ π/2, where the Taylor series to u²¹ is exact to below 1e-18; what is left
/// is the rounding of the Horner sum and of 2π·r, a few units in the last place (the test
/// bounds it by 4e-16 against libm).
#[inline]
pub fn sin_turns(t: f64) -> f64 {
    // Round to nearest by the 1.5·2⁵² trick (exact for |t| < 2⁵¹; `f64::round` is a libm call
    // on baseline x86-64).
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    let mut r = t - ((t + SHIFT) - SHIFT);
    // Reflect r into [−1/4, 1/4]: sin(2π(±1/2 − r)) = sin(2πr).
    if r > 0.25 {
        r = 0.5 - r;
    } else if r < -0.25 {
        r = -0.5 - r;
    }
    let u = 2.0 * PI * r;
    let u2 = u * u;
    // 1/(2k+1)! for k = 10 … 1, Horner in u².
    const C: [f64; 10] = [
        1.0 / 51_090_942_171_709_440_000.0,
        -1.0 / 121_645_100_408_832_000.0,
        1.0 / 355_687_428_096_000.0,
        -1.0 / 1_307_674_368_000.0,
        1.0 / 6_227_020_800.0,
        -1.0 / 39_916_800.0,
        1.0 / 362_880.0,
        -1.0 / 5_040.0,
        1.0 / 120.0,
        -1.0 / 6.0,
    ];
    // Estrin's scheme: four dependent levels instead of Horner's ten (the glass height sat on
    // the latency of that chain).
    let z = u2;
    let z2 = z * z;
    let z4 = z2 * z2;
    let q0 = C[0] * z + C[1];
    let q1 = C[2] * z + C[3];
    let q2 = C[4] * z + C[5];
    let q3 = C[6] * z + C[7];
    let q4 = C[8] * z + C[9];
    let p = (z4 * z4) * q0 + (z4 * (q1 * z2 + q2) + (q3 * z2 + q4));
    u + u * u2 * p
}

impl ForceTerm for Glass {
    #[inline]
    fn on_sphere(&self, i: usize, ctx: &ForceContext) -> DVec3 {
        let s = ctx.state;
        self.force_vector(s.x[i], s.y[i], s.z[i])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Energy, force and stiffness of the glass contact are one law's derivatives: F = −dE/dz
    /// and k = dF/d(−g), by central differences, at the paper's stiff glass.
    #[test]
    fn energy_force_and_stiffness_agree() {
        let g = Glass::from_config(&Config::default());
        for gap in [-0.02f64, -0.005, -1e-4] {
            let h = 1e-7 * gap.abs();
            let f = (g.energy(gap - h) - g.energy(gap + h)) / (2.0 * h);
            assert!((f - g.force(gap)).abs() < 1e-6 * g.force(gap), "{gap}");
            let k = (g.force(gap - h) - g.force(gap + h)) / (2.0 * h);
            assert!((k - g.stiffness(gap)).abs() < 1e-5 * k, "{gap}");
        }
        assert_eq!(
            (g.energy(0.1), g.force(0.1), g.stiffness(0.1)),
            (0.0, 0.0, 0.0)
        );
    }

    /// The inlined sine against libm: within 4e-16 absolute (|sin| ≤ 1) at the quarter-turn
    /// points, their neighbours, and a dense range of turn counts as large as a colony's
    /// coordinates give (|x|/λ up to 10⁴), plus exact zeros at whole and half turns.
    #[test]
    fn sin_turns_matches_libm() {
        let mut worst: f64 = 0.0;
        let mut check = |t: f64| {
            let d = (sin_turns(t) - (2.0 * PI * t).sin()).abs();
            // libm's own argument 2π·t is rounded: allow its error (|t|·2π·ε) too.
            let allow = 4e-16 + 2.0 * PI * t.abs() * f64::EPSILON;
            assert!(
                d <= allow,
                "t = {t}: {} vs {}",
                sin_turns(t),
                (2.0 * PI * t).sin()
            );
            worst = worst.max(d / allow);
        };
        for k in -40..=40 {
            let q = k as f64 * 0.25;
            for t in [q, f64::from_bits(q.to_bits() + 1), q - 1e-9, q + 1e-9] {
                check(t);
            }
        }
        let mut t = -1.0e4;
        while t < 1.0e4 {
            check(t);
            t += 0.0137;
        }
        for k in -100..=100 {
            assert_eq!(sin_turns(0.5 * k as f64), 0.0);
        }
        assert_eq!(sin_turns(0.25), 1.0);
        assert_eq!(sin_turns(-0.25), -1.0);
        assert!(worst <= 1.0);
    }

    /// The normal form is the gradient of its potential: the work along a closed loop in
    /// contact is zero (the +z form's is not), and the slope is the derivative of the height.
    #[test]
    fn normal_form_is_conservative() {
        let mut c = Config::default();
        c.glass.force = GlassForce::Normal;
        c.glass.amplitude = 0.05;
        let g = Glass::from_config(&c);
        let (x, y, h) = (0.37, 0.81, 1e-6);
        let (hx, hy) = g.slope(x, y);
        assert!((hx - (g.height(x + h, y) - g.height(x - h, y)) / (2.0 * h)).abs() < 1e-8);
        assert!((hy - (g.height(x, y + h) - g.height(x, y - h)) / (2.0 * h)).abs() < 1e-8);
        let work = |vertical: bool| {
            let n = 20_000;
            let mut w = 0.0;
            for k in 0..n {
                let t0 = k as f64 / n as f64 * std::f64::consts::TAU;
                let t1 = (k + 1) as f64 / n as f64 * std::f64::consts::TAU;
                let p = |t: f64| DVec3::new(0.3 * t.cos(), 0.3 * t.sin(), 0.62 + 0.03 * t.sin());
                let (a, b) = (p(t0), p(t1));
                let m = 0.5 * (a + b);
                let f = if vertical {
                    DVec3::new(0.0, 0.0, g.force(g.gap(m.x, m.y, m.z)))
                } else {
                    g.force_vector(m.x, m.y, m.z)
                };
                w += f.dot(b - a);
            }
            w
        };
        let scale = g.force(-0.1) * 0.3;
        assert!(work(false).abs() < 1e-6 * scale, "normal: {}", work(false));
        assert!(work(true).abs() > 1e-4 * scale, "vertical: {}", work(true));
    }

    #[test]
    fn combined_modulus_and_force() {
        use crate::config::GlassContactModulus;
        let mut c = Config::default();
        c.glass.contact_modulus = GlassContactModulus::Combined;
        let g = Glass::from_config(&c);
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
        // The stiffness is the derivative of the force at that indentation.
        let h = 1e-7;
        let k = (g.force(-delta - h) - g.force(-delta + h)) / (2.0 * h);
        assert!((c.glass_stiffness_at(n) - k).abs() < 1e-5 * k);
        // The paper's reading: E_glass alone, 20-fold stiffer.
        let stiff = Glass::from_config(&Config::default());
        assert_eq!(stiff.e_star, 10_000.0);
    }
}
