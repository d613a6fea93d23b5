//! Semi-implicit (symplectic) Euler, MODEL.md M7: v ← v + dt·F/m, then the velocity filters
//! (friction laws, applied by the caller), then x ← x + dt·v. Knows nothing about cells.

use crate::parallel;

/// Velocities after the conservative kick: u = v + (dt/m)·F.
#[allow(clippy::too_many_arguments)]
pub fn kick(
    vx: &[f64],
    vy: &[f64],
    vz: &[f64],
    fx: &[f64],
    fy: &[f64],
    fz: &[f64],
    dt_over_m: f64,
    ux: &mut [f64],
    uy: &mut [f64],
    uz: &mut [f64],
) {
    parallel::map3(ux, uy, uz, |i| {
        [
            vx[i] + dt_over_m * fx[i],
            vy[i] + dt_over_m * fy[i],
            vz[i] + dt_over_m * fz[i],
        ]
    });
}

/// Positions after the drift: x ← x + dt·v.
pub fn drift(x: &mut [f64], v: &[f64], dt: f64) {
    use rayon::prelude::*;
    if parallel::serial(x.len()) {
        x.iter_mut().zip(v).for_each(|(x, v)| *x += dt * v);
    } else {
        x.par_iter_mut()
            .zip(v.par_iter())
            .with_min_len(4096)
            .for_each(|(x, v)| *x += dt * v);
    }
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
        let (mut x, mut v) = (vec![1.0], vec![0.0]);
        let mut u = vec![0.0];
        let (mut u2, mut u3) = (vec![0.0], vec![0.0]);
        let mut max_e: f64 = 0.0;
        let mut crossings = Vec::new();
        for step in 0..20_000 {
            let f = vec![-k * x[0]];
            kick(
                &v,
                &[0.0],
                &[0.0],
                &f,
                &[0.0],
                &[0.0],
                dt / m,
                &mut u,
                &mut u2,
                &mut u3,
            );
            v.copy_from_slice(&u);
            let before = x[0];
            drift(&mut x, &v, dt);
            if before < 0.0 && x[0] >= 0.0 {
                crossings.push(step as f64 * dt);
            }
            let e = 0.5 * m * v[0] * v[0] + 0.5 * k * x[0] * x[0];
            max_e = max_e.max(e);
        }
        assert!(max_e < 0.5 * k * 1.02, "energy bounded: {max_e}");
        let period = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
        let exact = std::f64::consts::TAU / (k / m).sqrt();
        assert!((period - exact).abs() / exact < 1e-3, "{period} vs {exact}");
        assert!((omega_chain(1.0, 1.0) - 2.0).abs() < 1e-15);
    }
}
