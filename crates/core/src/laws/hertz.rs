//! Hertzian contact between spheres of different cells (MODEL.md M5):
//! F = (4/3)·E*·√(a/2)·δ^(3/2), δ = 2a − r, E* = E_b / (2(1 − ν²)).

use super::view::{ForceContext, ForceTerm};
use crate::simd::lane::Lane;
use glam::DVec3;

/// Contact modulus of two identical materials, E* = E / (2(1 − ν²)).
pub fn contact_modulus(youngs_modulus: f64, poisson: f64) -> f64 {
    youngs_modulus / (2.0 * (1.0 - poisson * poisson))
}

/// Hertz force magnitude for overlap δ ≥ 0 and effective radius R_eff (nN).
#[inline]
pub fn force(e_star: f64, r_eff: f64, overlap: f64) -> f64 {
    if overlap <= 0.0 {
        0.0
    } else {
        magnitude(prefactor_of(e_star, r_eff), overlap)
    }
}

/// The law itself: F = pre·δ·√δ for an overlap δ ≥ 0 (clamped by the caller, without a
/// branch where contacts are unpredictable), pre = (4/3)·E*·√R_eff ([`prefactor_of`]). Every
/// Hertz contact of the model (sphere–sphere, sphere–glass) evaluates this.
#[inline(always)]
pub fn magnitude<L: Lane>(pre: L, overlap: L) -> L {
    pre * overlap * overlap.sqrt()
}

/// (4/3)·E*·√R_eff, the constant of [`magnitude`].
/// The contact stiffness dF/dδ = (3/2)·C·δ^(1/2) of the law F = C·δ^(3/2) (nN/µm): the normal
/// block of the contact's Hessian (the mass-free integrator's Newton matrix).
#[inline]
pub fn stiffness(pre: f64, overlap: f64) -> f64 {
    if overlap <= 0.0 {
        0.0
    } else {
        1.5 * pre * overlap.sqrt()
    }
}

/// The energy (2/5)·C·δ^(5/2) of the law F = C·δ^(3/2) (nN·µm).
#[inline]
pub fn energy_of(pre: f64, overlap: f64) -> f64 {
    if overlap <= 0.0 {
        0.0
    } else {
        0.4 * pre * overlap * overlap * overlap.sqrt()
    }
}

#[inline]
pub fn prefactor_of(e_star: f64, r_eff: f64) -> f64 {
    4.0 / 3.0 * e_star * r_eff.sqrt()
}

/// Hertz energy (2/5)·(4/3)·E*·√R·δ^(5/2), for the collision test.
pub fn energy(e_star: f64, r_eff: f64, overlap: f64) -> f64 {
    if overlap <= 0.0 {
        0.0
    } else {
        8.0 / 15.0 * e_star * r_eff.sqrt() * overlap.powf(2.5)
    }
}

/// (4/3)·E*·√(a/2) for two spheres of radius a (R_eff = a/2), so that F = pre·δ^(3/2).
#[inline]
pub fn prefactor(e_star: f64, radius: f64) -> f64 {
    prefactor_of(e_star, 0.5 * radius)
}

/// The contact of sphere i (at pi) with sphere j (at pj): [unit normal from j to i, Hertz force
/// magnitude]. The force is > 0 for every overlap (δ ≥ one ulp of 2a gives ≥ 1e-22 nN), so
/// `[3] > 0` marks a contact; a pair that does not touch has force 0 and a finite normal
/// (zeros for coincident centres) that no caller reads. Swapping i and j negates the normal
/// exactly and keeps the magnitude bit for bit, which lets each pair be evaluated once.
///
/// Evaluated without a branch: about half the candidate pairs of a colony touch, so a branch on
/// the overlap is mispredicted about half the time, which costs more than the square roots and
/// the division it saves.
#[inline]
pub fn pair(pi: [f64; 3], pj: [f64; 3], two_a: f64, pre: f64) -> [f64; 4] {
    let d = [pi[0] - pj[0], pi[1] - pj[1], pi[2] - pj[2]];
    pair_of(d, two_a, pre)
}

/// [`pair`] from the difference d = p_i − p_j, over any [`Lane`]: one pair (`f64`), or four
/// at once (`simd::lane::F64x4`, the same operations lane by lane).
#[inline(always)]
pub fn pair_of<L: Lane>(d: [L; 3], two_a: L, pre: L) -> [L; 4] {
    let [dx, dy, dz] = d;
    let r2 = dx * dx + dy * dy + dz * dz;
    let r = r2.sqrt();
    // Zero beyond contact; δ and so the force are the same bits as a branch on r < 2a gives.
    let zero = r2.with(0.0);
    let overlap = (two_a - r).max(zero);
    let apart = r2.gt(zero);
    let inv = (r2.with(1.0) / r).or_zero(apart);
    let f = magnitude(pre, overlap).or_zero(apart);
    [dx * inv, dy * inv, dz * inv, f]
}

/// Calls `visit(j, unit normal from j to i, Hertz force magnitude)` for every sphere j of another
/// cell that overlaps sphere `i` (from the full neighbour rows: the reference form of the pass
/// the simulation evaluates pair by pair).
#[inline]
pub fn for_each_contact(i: usize, ctx: &ForceContext, mut visit: impl FnMut(u32, DVec3, f64)) {
    let s = ctx.state;
    let pi = [s.x[i], s.y[i], s.z[i]];
    let two_a = 2.0 * ctx.radius;
    let pre = prefactor(ctx.cell_e_star, ctx.radius);
    for j in ctx.neighbours.of(i) {
        let ju = j as usize;
        let [nx, ny, nz, fmag] = pair(pi, [s.x[ju], s.y[ju], s.z[ju]], two_a, pre);
        if fmag > 0.0 {
            visit(j, DVec3::new(nx, ny, nz), fmag);
        }
    }
}

pub struct Hertz;

impl ForceTerm for Hertz {
    #[inline]
    fn on_sphere(&self, i: usize, ctx: &ForceContext) -> DVec3 {
        let mut f = DVec3::ZERO;
        for_each_contact(i, ctx, |_, n, fmag| f += fmag * n);
        f
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn force_matches_formula() {
        let e = contact_modulus(375.0, 0.5);
        assert!((e - 250.0).abs() < 1e-12);
        let f = force(e, 0.35, 0.1);
        let expected = 4.0 / 3.0 * 250.0 * 0.35f64.sqrt() * 0.1f64.powf(1.5);
        assert!((f - expected).abs() < 1e-12);
        assert_eq!(force(e, 0.35, -0.1), 0.0);
        // F = −dU/dr = dU/dδ
        let h = 1e-7;
        let num = (energy(e, 0.35, 0.1 + h) - energy(e, 0.35, 0.1 - h)) / (2.0 * h);
        assert!((num - f).abs() < 1e-6);
        // The prefactor form: energy, force and stiffness are one law's derivatives.
        let pre = prefactor_of(e, 0.35);
        assert!((energy_of(pre, 0.1) - energy(e, 0.35, 0.1)).abs() < 1e-12);
        let num = (magnitude(pre, 0.1 + h) - magnitude(pre, 0.1 - h)) / (2.0 * h);
        assert!((num - stiffness(pre, 0.1)).abs() < 1e-5 * num);
        assert_eq!(stiffness(pre, -0.1), 0.0);
        assert_eq!(energy_of(pre, -0.1), 0.0);
    }

    /// Head-on collision of two free spheres: momentum and energy conserved, they separate with
    /// the approach speed, and the largest overlap is Hertz's δ_max = (15 m* v² / (16 E* √R))^(2/5).
    #[test]
    fn head_on_collision() {
        let e = 250.0;
        let a = 0.7;
        let m = 1e-6;
        let v0 = 200.0; // µm/h each, approaching
        let mut x = [-0.75, 0.75];
        let mut v = [v0, -v0];
        let dt = 2e-8;
        let mut max_overlap: f64 = 0.0;
        for _ in 0..2_000_000 {
            let overlap = 2.0 * a - (x[1] - x[0]);
            let f = force(e, 0.5 * a, overlap);
            v[0] -= dt * f / m;
            v[1] += dt * f / m;
            x[0] += dt * v[0];
            x[1] += dt * v[1];
            max_overlap = max_overlap.max(overlap);
            if overlap < 0.0 && v[0] < 0.0 {
                break;
            }
        }
        assert!((v[0] + v[1]).abs() < 1e-9, "momentum");
        assert!((v[1] - v0).abs() / v0 < 1e-3, "elastic rebound: {}", v[1]);
        let m_red = m / 2.0;
        let rel = 2.0 * v0;
        let expected = (15.0 * m_red * rel * rel / (16.0 * e * (0.5 * a).sqrt())).powf(0.4);
        assert!(
            (max_overlap - expected).abs() / expected < 1e-3,
            "{max_overlap} vs {expected}"
        );
    }
}
