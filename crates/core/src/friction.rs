//! Low-speed laws of dry friction (MODEL.md M5, M6, M13), shared by the surface (agarose and
//! glass) and the cell–cell contacts. Each law is applied as a velocity update after the
//! conservative kick of the symplectic Euler step:
//! v_new = v* + dt·F/m_eff, with F the friction force returned here. m_eff is the mass that the
//! velocity v* belongs to (the sphere's mass for the surface, a share of the pair's reduced mass
//! for a contact), which lets every law be implicit: none of them can reverse v* within a step.

use crate::config::FrictionScheme;
use glam::DVec3;

pub mod contacts;
pub mod surface;

/// Parameters of one friction law at one contact.
#[derive(Clone, Copy, Debug)]
pub struct Law {
    pub scheme: FrictionScheme,
    /// Coulomb force magnitude F = k·N (nN).
    pub cap: f64,
    /// Viscous drag of the regularized law (nN·h/µm).
    pub drag: f64,
    /// Reference speed of the Stokes law, κ = k / v_ref (µm/h).
    pub stokes_speed: f64,
}

/// Friction force (nN) for predicted velocity `v_star` and start-of-step velocity `v_old`.
#[inline]
pub fn force(law: &Law, v_star: DVec3, v_old: DVec3, m_eff: f64, dt: f64) -> DVec3 {
    let s = v_star.length();
    match law.scheme {
        FrictionScheme::Coulomb => coulomb(law.cap, v_star, s, m_eff, dt),
        FrictionScheme::Explicit => {
            let so = v_old.length();
            if so > 0.0 {
                -law.cap / so * v_old
            } else {
                DVec3::ZERO
            }
        }
        FrictionScheme::Regularized => {
            if s == 0.0 {
                return DVec3::ZERO;
            }
            let v_visc = s / (1.0 + dt * law.drag / m_eff);
            if law.drag * v_visc <= law.cap {
                -(m_eff / dt) * (s - v_visc) / s * v_star
            } else {
                coulomb(law.cap, v_star, s, m_eff, dt)
            }
        }
        FrictionScheme::Stokes => {
            if s == 0.0 {
                return DVec3::ZERO;
            }
            let gamma = law.cap / law.stokes_speed;
            let v_new = s / (1.0 + dt * gamma / m_eff);
            -(m_eff / dt) * (s - v_new) / s * v_star
        }
    }
}

/// Coulomb friction with true stick: the force that stops v* if that needs less than `cap`,
/// otherwise `cap` against v*.
#[inline]
fn coulomb(cap: f64, v_star: DVec3, s: f64, m_eff: f64, dt: f64) -> DVec3 {
    if s == 0.0 {
        return DVec3::ZERO;
    }
    let stop = m_eff * s / dt;
    if stop <= cap {
        -(m_eff / dt) * v_star
    } else {
        -cap / s * v_star
    }
}

/// A friction law with its mass and time step folded in, for the time-step loops: the same laws
/// as [`force`] (the reference the tests compare it with), with every constant division
/// done once and the square root of the speed taken only where the law slides. Divisions and
/// square roots were a large share of a step's time.
#[derive(Clone, Copy, Debug)]
pub struct Prepared {
    scheme: FrictionScheme,
    /// m_eff/dt: the force that stops v* in one step is −(m_eff/dt)·v*.
    m_dt: f64,
    /// Regularized: x/(1 + x) with x = dt·γ/m_eff, the share of v* the implicit drag removes.
    visc_share: f64,
    /// Regularized: γ/(1 + x), the drag force per unit of v* (compared with the cap).
    visc_drag: f64,
    /// Stokes: dt/m_eff and 1/v_ref (γ = cap/v_ref).
    dt_m: f64,
    inv_vref: f64,
}

impl Prepared {
    pub fn new(scheme: FrictionScheme, drag: f64, stokes_speed: f64, m_eff: f64, dt: f64) -> Self {
        let x = dt * drag / m_eff;
        Self {
            scheme,
            m_dt: m_eff / dt,
            visc_share: x / (1.0 + x),
            visc_drag: drag / (1.0 + x),
            dt_m: dt / m_eff,
            inv_vref: 1.0 / stokes_speed,
        }
    }

    /// Friction force (nN) for predicted velocity `v_star` with Coulomb magnitude `cap`;
    /// `v_old` (the start-of-step velocity) is evaluated only by the explicit law.
    #[inline(always)]
    pub fn force(&self, cap: f64, v_star: DVec3, v_old: impl FnOnce() -> DVec3) -> DVec3 {
        match self.scheme {
            FrictionScheme::Coulomb => -self.coulomb_factor(cap, v_star.length_squared()) * v_star,
            FrictionScheme::Explicit => {
                let v_old = v_old();
                let so = v_old.length();
                if so > 0.0 {
                    -cap / so * v_old
                } else {
                    DVec3::ZERO
                }
            }
            FrictionScheme::Regularized => {
                let s2 = v_star.length_squared();
                // Viscous while γ·v_visc ≤ cap, v_visc = |v*|/(1 + x): compared squared. Both
                // candidates are computed and one selected (measured a little faster here than
                // a branch).
                let viscous = self.m_dt * self.visc_share;
                let coulomb = self.coulomb_factor(cap, s2);
                let factor = if self.visc_drag * self.visc_drag * s2 <= cap * cap {
                    viscous
                } else {
                    coulomb
                };
                -factor * v_star
            }
            FrictionScheme::Stokes => {
                let x = self.dt_m * cap * self.inv_vref;
                -(self.m_dt * (x / (1.0 + x))) * v_star
            }
        }
    }

    /// m_eff/dt, the force per unit of v* that stops it in one step.
    pub fn m_dt(&self) -> f64 {
        self.m_dt
    }

    /// The regularized law's (x/(1 + x), γ/(1 + x)), x = dt·γ/m_eff.
    pub fn visc(&self) -> (f64, f64) {
        (self.visc_share, self.visc_drag)
    }

    pub fn scheme(&self) -> FrictionScheme {
        self.scheme
    }

    /// F = −factor·v*: m/dt when the cap can stop v* (stick), cap/|v*| otherwise (slide; the
    /// square root and the division only then: measured faster than computing both and
    /// selecting without a branch).
    #[inline(always)]
    fn coulomb_factor(&self, cap: f64, s2: f64) -> f64 {
        if self.m_dt * self.m_dt * s2 <= cap * cap {
            self.m_dt
        } else {
            cap / s2.sqrt()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law(scheme: FrictionScheme) -> Law {
        Law {
            scheme,
            cap: 2.0,
            drag: 0.5,
            stokes_speed: 10.0,
        }
    }

    #[test]
    fn coulomb_sticks_and_slides() {
        let (m, dt) = (1e-6, 1e-5);
        let l = law(FrictionScheme::Coulomb);
        // Slow: stopped exactly.
        let v = DVec3::new(1.0, 0.5, 0.0);
        let f = force(&l, v, v, m, dt);
        assert!((v + dt * f / m).length() < 1e-12);
        // Fast: decelerated by cap·dt/m, not reversed.
        let v = DVec3::new(1e5, 0.0, 0.0);
        let f = force(&l, v, v, m, dt);
        assert!((f.x + 2.0).abs() < 1e-12);
        assert!(v.x + dt * f.x / m > 0.0);
    }

    #[test]
    fn no_law_reverses_the_velocity() {
        let (m, dt) = (1e-6, 1e-5);
        for scheme in [
            FrictionScheme::Coulomb,
            FrictionScheme::Regularized,
            FrictionScheme::Stokes,
        ] {
            for speed in [1e-3, 1.0, 10.0, 1e3, 1e5, 1e7] {
                let v = DVec3::new(speed, -0.3 * speed, 0.0);
                let f = force(&law(scheme), v, v, m, dt);
                let vn = v + dt * f / m;
                assert!(
                    vn.dot(v) >= -1e-12 * v.length_squared(),
                    "{scheme:?} at {speed}"
                );
                assert!(f.length() <= 2.0 + 1e-9 || scheme == FrictionScheme::Stokes);
            }
        }
    }

    #[test]
    fn regularized_is_viscous_then_coulomb() {
        let (m, dt) = (1e-6, 1e-5);
        let l = law(FrictionScheme::Regularized);
        // Large mass: the implicit factor ~1, force ≈ γ·v below the cap.
        let v = DVec3::new(1.0, 0.0, 0.0);
        let f = force(&l, v, v, 1.0, dt);
        assert!((f.x + 0.5).abs() < 1e-5);
        // Above the crossover speed cap/γ = 4: Coulomb.
        let v = DVec3::new(100.0, 0.0, 0.0);
        let f = force(&l, v, v, 1.0, dt);
        assert!((f.x + 2.0).abs() < 1e-12);
        let _ = m;
    }

    /// The prepared laws agree with the reference laws to rounding, on both sides of every
    /// crossover (stick/slide, viscous/Coulomb), for several masses and time steps.
    #[test]
    fn prepared_matches_the_reference_laws() {
        for scheme in [
            FrictionScheme::Coulomb,
            FrictionScheme::Explicit,
            FrictionScheme::Regularized,
            FrictionScheme::Stokes,
        ] {
            for (m, dt) in [(1e-6, 1e-5), (1.0, 1e-3), (3e-4, 7.6e-6)] {
                let l = law(scheme);
                let p = Prepared::new(scheme, l.drag, l.stokes_speed, m, dt);
                for speed in [0.0, 1e-6, 1e-3, 0.1, 1.0, 3.9, 4.1, 10.0, 1e3, 1e5, 1e7] {
                    for cap in [0.0, 0.5, 2.0] {
                        let v = DVec3::new(speed, -0.3 * speed, 0.1 * speed);
                        let vo = DVec3::new(-0.2 * speed, speed, 0.0);
                        let reference = force(&Law { cap, ..l }, v, vo, m, dt);
                        let fast = p.force(cap, v, || vo);
                        // The reference computes (m/dt)·(s − v_new)/s, which cancels when
                        // dt·γ/m is small: allow its rounding, a few ε·(m/dt)·|v*|.
                        let tol =
                            1e-12 * reference.length() + 8.0 * f64::EPSILON * m / dt * v.length();
                        assert!(
                            (fast - reference).length() <= tol,
                            "{scheme:?}, m {m}, dt {dt}, speed {speed}, cap {cap}: {fast} vs {reference}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn stokes_is_linear_drag() {
        let l = law(FrictionScheme::Stokes);
        let v = DVec3::new(3.0, 0.0, 0.0);
        let f = force(&l, v, v, 1.0, 1e-9);
        // κ·|v|·N = cap·|v|/v_ref
        assert!((f.x + 2.0 * 3.0 / 10.0).abs() < 1e-6);
    }
}
