//! Low-speed laws of dry friction (MODEL.md M5, M6, M13), shared by the surface (agarose and
//! glass) and the cell–cell contacts. Each law is applied as a velocity update after the
//! conservative kick of the symplectic Euler step:
//! v_new = v* + dt·F/m_eff, with F the friction force returned here. m_eff is the mass that the
//! velocity v* belongs to (the sphere's mass for the surface, a share of the pair's reduced mass
//! for a contact), which lets every law be implicit: none of them can reverse v* within a step.

use crate::config::FrictionScheme;
use glam::DVec3;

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
    force_with(law, v_star, || v_old, m_eff, dt)
}

/// [`force`] with the start-of-step velocity computed only if the law needs it.
#[inline(always)]
pub fn force_with(
    law: &Law,
    v_star: DVec3,
    v_old: impl FnOnce() -> DVec3,
    m_eff: f64,
    dt: f64,
) -> DVec3 {
    let s = v_star.length();
    match law.scheme {
        FrictionScheme::Coulomb => coulomb(law.cap, v_star, s, m_eff, dt),
        FrictionScheme::Explicit => {
            let v_old = v_old();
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

    #[test]
    fn stokes_is_linear_drag() {
        let l = law(FrictionScheme::Stokes);
        let v = DVec3::new(3.0, 0.0, 0.0);
        let f = force(&l, v, v, 1.0, 1e-9);
        // κ·|v|·N = cap·|v|/v_ref
        assert!((f.x + 2.0 * 3.0 / 10.0).abs() < 1e-6);
    }
}
