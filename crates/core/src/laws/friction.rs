//! Low-speed laws of dry friction (MODEL.md M5, M6, M13), shared by the surface (agarose and
//! glass) and the cell–cell contacts. Each law is written as the implicit velocity update of
//! one constraint on its own: given the velocity v* that a sphere (or a contact's relative
//! tangential motion) would have without this friction, the force F such that
//! v_new = v* + dt·F/m_eff obeys the law at v_new. m_eff is the mass that v* belongs to (the
//! sphere's for the surface, the pair's reduced mass m/2 for a contact). None of the laws can
//! reverse v* within a step. The step solves all of them together by Gauss–Seidel sweeps over
//! these single-constraint updates (`integrator::inertial::friction_solve`, decision 0012).

use crate::config::FrictionScheme;
use glam::DVec3;

/// The parameters of one friction law, fixed for a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LawParams {
    pub scheme: FrictionScheme,
    /// Viscous drag γ of the `regularized` law (nN·h/µm).
    pub drag: f64,
    /// Reference speed of the Stokes law, κ = k / v_ref (µm/h).
    pub stokes_speed: f64,
    /// Creep speed v_c of the `regularized_amontons` law (µm/h).
    pub creep_speed: f64,
}

/// A friction law with its mass and time step folded in: the laws as the step evaluates them,
/// with the constant divisions done once and the square root of the speed taken only where
/// the law slides. The tests compare it with the plain reference form of each law
/// (`tests::reference`).
#[derive(Clone, Copy, Debug)]
pub struct Prepared {
    scheme: FrictionScheme,
    /// m_eff/dt: the force that stops v* in one step is −(m_eff/dt)·v*.
    m_dt: f64,
    /// Regularized: x/(1 + x) with x = dt·γ/m_eff, the share of v* the implicit drag removes.
    visc_share: f64,
    /// Regularized: γ/(1 + x), the drag force per unit of v* (compared with the cap).
    visc_drag: f64,
    /// dt/m_eff, and 1/v_ref (Stokes) and 1/v_c (regularized Amontons).
    dt_m: f64,
    inv_vref: f64,
    inv_creep: f64,
}

impl Prepared {
    pub fn new(p: &LawParams, m_eff: f64, dt: f64) -> Self {
        let x = dt * p.drag / m_eff;
        Self {
            scheme: p.scheme,
            m_dt: m_eff / dt,
            visc_share: x / (1.0 + x),
            visc_drag: p.drag / (1.0 + x),
            dt_m: dt / m_eff,
            inv_vref: 1.0 / p.stokes_speed,
            inv_creep: 1.0 / p.creep_speed,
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
                // Viscous while γ·v_visc ≤ cap, v_visc = |v*|/(1 + x): compared squared.
                let factor = if self.visc_drag * self.visc_drag * s2 <= cap * cap {
                    self.m_dt * self.visc_share
                } else {
                    self.coulomb_factor(cap, s2)
                };
                -factor * v_star
            }
            FrictionScheme::RegularizedAmontons => {
                // γ = cap/v_c: x = dt·γ/m_eff; viscous while γ·|v*|/(1 + x) ≤ cap, that is
                // |v*| ≤ v_c·(1 + x).
                let s2 = v_star.length_squared();
                let x = self.dt_m * cap * self.inv_creep;
                let edge = (1.0 + x) * (1.0 + x);
                let factor = if s2 * self.inv_creep * self.inv_creep <= edge {
                    self.m_dt * (x / (1.0 + x))
                } else {
                    self.coulomb_factor(cap, s2)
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

    pub fn scheme(&self) -> FrictionScheme {
        self.scheme
    }

    /// F = −factor·v*: m/dt when the cap can stop v* (stick), cap/|v*| otherwise (slide).
    #[inline(always)]
    fn coulomb_factor(&self, cap: f64, s2: f64) -> f64 {
        if self.m_dt * self.m_dt * s2 <= cap * cap {
            self.m_dt
        } else {
            cap / s2.sqrt()
        }
    }
}

/// A law as a dissipation potential ψ(|v|) (nN·µm/h), convex in v, whose gradient ψ'(|v|)·v̂ is
/// the law's friction force opposing v: the form the mass-free integrator minimises
/// (`integrator::overdamped`). Each law is the m → 0 limit of its [`Prepared`] update: viscous
/// γ·v below a threshold speed, the Coulomb force `cap` above it (a Huber potential). Coulomb
/// with true stick and the explicit law have no such potential (stick is the creep speed's
/// limit → 0; the explicit law depends on the previous velocity): `None`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dissipation {
    /// Drag below the threshold (nN·h/µm).
    pub drag: f64,
    /// The threshold speed, above which the force is `cap` (µm/h; infinite: always viscous).
    pub threshold: f64,
    /// The Coulomb force (nN).
    pub cap: f64,
}

impl Dissipation {
    /// The law `p` at a contact or sphere with Coulomb force `cap`.
    #[inline]
    pub fn of(p: &LawParams, cap: f64) -> Option<Self> {
        let (drag, threshold) = match p.scheme {
            // γ·v capped at the Coulomb force: threshold cap/γ (no drag: no friction).
            FrictionScheme::Regularized if p.drag > 0.0 => (p.drag, cap / p.drag),
            FrictionScheme::Regularized => (0.0, f64::INFINITY),
            FrictionScheme::RegularizedAmontons => (cap / p.creep_speed, p.creep_speed),
            FrictionScheme::Stokes => (cap / p.stokes_speed, f64::INFINITY),
            FrictionScheme::Coulomb | FrictionScheme::Explicit => return None,
        };
        Some(Self {
            drag,
            threshold,
            cap,
        })
    }

    /// ψ's Hessian at velocity `v` (in the plane or space `v` lives in, given by the
    /// projector `p` onto it): ψ'(s)/s across v̂ and ψ''(s) along it (0 on the Coulomb
    /// plateau, floored at `floor`·ψ'(s)/s so that a Newton matrix stays definite).
    #[inline]
    pub fn hessian(&self, v: glam::DVec3, p: glam::DMat3, floor: f64) -> glam::DMat3 {
        let s = v.length();
        let (_, w) = self.at(s);
        if s <= self.threshold || s == 0.0 {
            return w * p;
        }
        let t = v / s;
        let tt = glam::DMat3::from_cols(t * t.x, t * t.y, t * t.z);
        w * (p - tt) + (floor * w) * tt
    }

    /// ψ at speed `s` and the weight ψ'(s)/s (nN·h/µm): the force is −weight·v, and the
    /// weight times the identity majorises ψ's Hessian (the reweighted drag of the solve).
    #[inline]
    pub fn at(&self, s: f64) -> (f64, f64) {
        if s <= self.threshold {
            (0.5 * self.drag * s * s, self.drag)
        } else {
            (self.cap * (s - 0.5 * self.threshold), self.cap / s)
        }
    }

    /// The speed at which the law balances a steady force `f` (µm/h): f/γ below the
    /// threshold force, unbounded (sliding accelerates) above `cap` for a Coulomb plateau.
    pub fn speed_under(&self, f: f64) -> f64 {
        if f <= self.drag * self.threshold {
            f / self.drag
        } else {
            f64::INFINITY
        }
    }
}

/// The reference form of every law, written plainly (the oracle of [`Prepared`]).
#[cfg(test)]
mod reference {
    use super::LawParams;
    use crate::config::FrictionScheme;
    use glam::DVec3;

    /// Parameters of one friction law at one contact.
    #[derive(Clone, Copy, Debug)]
    pub struct Law {
        pub params: LawParams,
        /// Coulomb force magnitude F = k·N (nN).
        pub cap: f64,
    }

    /// Friction force (nN) for predicted velocity `v_star` and start-of-step velocity `v_old`: the
    /// reference form of every law, which [`super::Prepared::force`] must equal to rounding.
    #[inline]
    pub fn force(law: &Law, v_star: DVec3, v_old: DVec3, m_eff: f64, dt: f64) -> DVec3 {
        let s = v_star.length();
        let p = &law.params;
        match p.scheme {
            FrictionScheme::Coulomb => coulomb(law.cap, v_star, s, m_eff, dt),
            FrictionScheme::Explicit => {
                let so = v_old.length();
                if so > 0.0 {
                    -law.cap / so * v_old
                } else {
                    DVec3::ZERO
                }
            }
            FrictionScheme::Regularized => capped_viscous(law.cap, p.drag, v_star, s, m_eff, dt),
            FrictionScheme::RegularizedAmontons => {
                // Viscous k·N·|v|/v_c below the creep speed, k·N above: γ = cap/v_c.
                capped_viscous(law.cap, law.cap / p.creep_speed, v_star, s, m_eff, dt)
            }
            FrictionScheme::Stokes => {
                if s == 0.0 {
                    return DVec3::ZERO;
                }
                let gamma = law.cap / p.stokes_speed;
                let v_new = s / (1.0 + dt * gamma / m_eff);
                -(m_eff / dt) * (s - v_new) / s * v_star
            }
        }
    }

    /// Viscous drag γ·v solved implicitly while γ·v_new ≤ cap, Coulomb `cap` above.
    #[inline]
    fn capped_viscous(cap: f64, gamma: f64, v_star: DVec3, s: f64, m_eff: f64, dt: f64) -> DVec3 {
        if s == 0.0 {
            return DVec3::ZERO;
        }
        let v_visc = s / (1.0 + dt * gamma / m_eff);
        if gamma * v_visc <= cap {
            -(m_eff / dt) * (s - v_visc) / s * v_star
        } else {
            coulomb(cap, v_star, s, m_eff, dt)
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
}

#[cfg(test)]
mod tests {
    use super::reference::{force, Law};
    use super::*;

    fn law(scheme: FrictionScheme) -> Law {
        Law {
            params: LawParams {
                scheme,
                drag: 0.5,
                stokes_speed: 10.0,
                creep_speed: 4.0,
            },
            cap: 2.0,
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
            FrictionScheme::RegularizedAmontons,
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
            FrictionScheme::RegularizedAmontons,
            FrictionScheme::Stokes,
        ] {
            for (m, dt) in [(1e-6, 1e-5), (1.0, 1e-3), (3e-4, 7.6e-6)] {
                let l = law(scheme);
                let p = Prepared::new(&l.params, m, dt);
                for speed in [
                    0.0, 1e-6, 1e-3, 0.1, 1.0, 3.9, 4.0, 4.1, 8.0, 10.0, 1e3, 1e5, 1e7,
                ] {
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

    /// Each law's dissipation potential: ψ' (central differences) is the weight times the
    /// speed, continuous across the threshold, and the m → 0 limit of the law's implicit
    /// update (the force that the [`Prepared`] form applies with a tiny mass, for a sphere
    /// driven at speed s, equals −weight·v).
    #[test]
    fn dissipation_is_the_massless_limit_of_each_law() {
        for scheme in [
            FrictionScheme::Regularized,
            FrictionScheme::RegularizedAmontons,
            FrictionScheme::Stokes,
        ] {
            let p = LawParams {
                scheme,
                drag: 0.07,
                stokes_speed: 10.0,
                creep_speed: 3.0,
            };
            let cap = 2.0;
            let d = Dissipation::of(&p, cap).unwrap();
            for s in [0.1, 1.0, 2.9, 3.1, 20.0, 28.0, 29.0, 100.0] {
                let h = 1e-6;
                let dpsi = (d.at(s + h).0 - d.at(s - h).0) / (2.0 * h);
                let (_, w) = d.at(s);
                assert!(
                    (dpsi - w * s).abs() < 1e-6 * (w * s).max(1.0),
                    "{scheme:?} {s}"
                );
                // The inertial law's update in the massless limit: v* = v + dt·F_other/m with
                // F_other the force that drives the sphere at s: the update's force → −w·v.
                let (m, dt) = (1e-12, 1e-6);
                let v = DVec3::new(s, 0.0, 0.0);
                let drive = w * s;
                let v_star = v + dt / m * drive * DVec3::X;
                let f = Prepared::new(&p, m, dt).force(cap, v_star, || v);
                let v_new = v_star + dt / m * f;
                assert!(
                    (v_new - v).length() < 1e-3 * s,
                    "{scheme:?} {s}: {v_new} vs {v}"
                );
            }
        }
        let coulomb = LawParams {
            scheme: FrictionScheme::Coulomb,
            drag: 0.0,
            stokes_speed: 1.0,
            creep_speed: 1.0,
        };
        assert!(Dissipation::of(&coulomb, 1.0).is_none());
    }

    #[test]
    fn stokes_is_linear_drag() {
        let l = law(FrictionScheme::Stokes);
        let v = DVec3::new(3.0, 0.0, 0.0);
        let f = force(&l, v, v, 1.0, 1e-9);
        // κ·|v|·N = cap·|v|/v_ref
        assert!((f.x + 2.0 * 3.0 / 10.0).abs() < 1e-6);
    }

    /// The load-proportional law: viscous k·N·|v|/v_c below the creep speed, k·N above, so at
    /// every speed the force scales with the load (the paper's k·f_z scaling).
    #[test]
    fn regularized_amontons_scales_with_the_load() {
        let dt = 1e-9;
        let mut l = law(FrictionScheme::RegularizedAmontons);
        for cap in [0.5, 2.0, 8.0] {
            l.cap = cap;
            // Large mass: the implicit factor ~1. Below v_c = 4: cap·v/v_c.
            let v = DVec3::new(1.0, 0.0, 0.0);
            let f = force(&l, v, v, 1.0, dt);
            assert!((f.x + cap * 1.0 / 4.0).abs() < 1e-6 * cap, "{cap}: {f}");
            // Above: cap.
            let v = DVec3::new(40.0, 0.0, 0.0);
            let f = force(&l, v, v, 1.0, dt);
            assert!((f.x + cap).abs() < 1e-12, "{cap}: {f}");
        }
        // Continuous at the crossover for a small mass (strongly implicit).
        let (m, dt) = (1e-6, 1e-5);
        l.cap = 2.0;
        let x = dt * l.cap / (l.params.creep_speed * m);
        let edge = l.params.creep_speed * (1.0 + x);
        let below = force(&l, DVec3::X * (edge * (1.0 - 1e-9)), DVec3::ZERO, m, dt);
        let above = force(&l, DVec3::X * (edge * (1.0 + 1e-9)), DVec3::ZERO, m, dt);
        assert!(
            (below - above).length() < 1e-6 * l.cap,
            "{below} vs {above}"
        );
    }
}
