//! The motion of one sphere under semi-implicit (symplectic) Euler, MODEL.md M7: the kick
//! v ← v + dt·F/m, then the friction (applied by the integrator), then the drift x ← x + dt·v.
//! Knows nothing about cells.

use glam::DVec3;

/// The conservative kick of one sphere: u = v + (dt/m)·F.
#[inline]
pub fn kick(v: DVec3, f: DVec3, dt_over_m: f64) -> DVec3 {
    v + dt_over_m * f
}

/// The drift of one sphere: x ← x + dt·v.
#[inline]
pub fn drift(x: DVec3, v: DVec3, dt: f64) -> DVec3 {
    x + dt * v
}

/// Fastest mode estimate of M7 for a chain of springs k on masses m: ω = √(4k/m).
pub fn omega_chain(k: f64, m: f64) -> f64 {
    (4.0 * k / m).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A harmonic oscillator integrated by kick–drift keeps its energy bounded (symplectic) and
    /// has the right period.
    #[test]
    fn harmonic_oscillator_is_symplectic() {
        let (k, m, dt) = (4.0, 1.0, 0.01);
        let (mut x, mut v) = (DVec3::X, DVec3::ZERO);
        let mut max_e: f64 = 0.0;
        let mut crossings = Vec::new();
        for step in 0..20_000 {
            v = kick(v, -k * x, dt / m);
            let before = x.x;
            x = drift(x, v, dt);
            if before < 0.0 && x.x >= 0.0 {
                crossings.push(step as f64 * dt);
            }
            let e = 0.5 * m * v.length_squared() + 0.5 * k * x.length_squared();
            max_e = max_e.max(e);
        }
        assert!(max_e < 0.5 * k * 1.02, "energy bounded: {max_e}");
        let period = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
        let exact = std::f64::consts::TAU / (k / m).sqrt();
        assert!((period - exact).abs() / exact < 1e-3, "{period} vs {exact}");
        assert!((omega_chain(1.0, 1.0) - 2.0).abs() < 1e-15);
    }
}
