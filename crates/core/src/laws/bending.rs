//! Bending of a rod (discrete Euler–Bernoulli beam, MODEL.md M4): each interior sphere j carries
//! U_j = κ·(1 − cos θ_j), κ = E_b·I/s₀, I = πa⁴/4, θ_j the angle between bonds (j−1, j) and
//! (j, j+1). Forces are −∇U, derived analytically.

use super::stretching::bond;
use super::view::{ForceContext, ForceTerm};
use glam::DVec3;

/// Second moment of area of a circular section, I = πa⁴/4.
pub fn second_moment(radius: f64) -> f64 {
    std::f64::consts::PI * radius.powi(4) / 4.0
}

/// Forces on (p0, p1, p2) from the bending energy κ·(1 − cos θ) at p1.
#[inline]
pub fn triplet_forces(p0: DVec3, p1: DVec3, p2: DVec3, kappa: f64) -> [DVec3; 3] {
    let u = p1 - p0;
    let w = p2 - p1;
    let lu = u.length();
    let lw = w.length();
    if lu == 0.0 || lw == 0.0 {
        return [DVec3::ZERO; 3];
    }
    let inv = 1.0 / (lu * lw);
    let cos = u.dot(w) * inv;
    // ∂cosθ/∂u and ∂cosθ/∂w; F = κ·∇cosθ.
    let gu = w * inv - u * (cos / (lu * lu));
    let gw = u * inv - w * (cos / (lw * lw));
    [-kappa * gu, kappa * (gu - gw), kappa * gw]
}

/// Bending energy κ·(1 − cos θ) of one triplet.
pub fn triplet_energy(p0: DVec3, p1: DVec3, p2: DVec3, kappa: f64) -> f64 {
    let u = p1 - p0;
    let w = p2 - p1;
    kappa * (1.0 - u.dot(w) / (u.length() * w.length()))
}

/// ∇cos θ with respect to the two bonds (gu, gw), given them as unit vectors and lengths: the
/// triplet's forces are (−κ·gu, κ·(gu − gw), κ·gw).
#[inline]
pub fn triplet_gradients(u: [f64; 4], w: [f64; 4]) -> [DVec3; 2] {
    let uh = DVec3::new(u[0], u[1], u[2]);
    let wh = DVec3::new(w[0], w[1], w[2]);
    let cos = uh.dot(wh);
    // One reciprocal per bond instead of a division per component.
    let gu = (wh - cos * uh) * (1.0 / u[3]);
    let gw = (uh - cos * wh) * (1.0 / w[3]);
    [gu, gw]
}

/// Forces on (p0, p1, p2) from κ·(1 − cos θ), given the two bonds as unit vectors and lengths.
#[inline]
pub fn triplet_forces_from_bonds(u: [f64; 4], w: [f64; 4], kappa: f64) -> [DVec3; 3] {
    let [gu, gw] = triplet_gradients(u, w);
    [-kappa * gu, kappa * (gu - gw), kappa * gw]
}

/// The Gauss–Newton Hessian of a triplet's bending energy, a positive semidefinite 9×9 matrix
/// in 3×3 blocks `[a][b]` for spheres a, b ∈ {0, 1, 2} of the triplet. The energy is
/// κ(1 − cos θ) = (κ/2)·|r|² with r = û − ŵ, so κ·JᵀJ (J = ∂r/∂p) is its Hessian less the
/// term κ·r·∇²r, which vanishes for a straight cell and is O(θ) for a bent one: exact where
/// cells are nearly straight, and never indefinite. Given the two bonds as unit vectors and
/// lengths, like [`triplet_gradients`].
#[inline]
pub fn triplet_gauss_newton(u: [f64; 4], w: [f64; 4], kappa: f64) -> [[glam::DMat3; 3]; 3] {
    use super::stretching::outer;
    use glam::DMat3;
    let uh = DVec3::new(u[0], u[1], u[2]);
    let wh = DVec3::new(w[0], w[1], w[2]);
    // ∂û/∂u = (I − ûûᵀ)/|u| and ∂ŵ/∂w = (I − ŵŵᵀ)/|w|; u = p1 − p0, w = p2 − p1.
    let au = (DMat3::IDENTITY - outer(uh, uh)) * (1.0 / u[3]);
    let aw = (DMat3::IDENTITY - outer(wh, wh)) * (1.0 / w[3]);
    // ∂r/∂p0 = −A_u, ∂r/∂p1 = A_u + A_w, ∂r/∂p2 = −A_w (all symmetric).
    let j = [-au, au + aw, -aw];
    // The J's are symmetric, so block [b][a] is block [a][b] transposed (to the bit).
    let mut h = [[DMat3::ZERO; 3]; 3];
    for a in 0..3 {
        for b in 0..=a {
            h[a][b] = kappa * (j[a] * j[b]);
            h[b][a] = h[a][b].transpose();
        }
    }
    h
}

pub struct Bending;

impl ForceTerm for Bending {
    #[inline]
    fn on_sphere(&self, i: usize, ctx: &ForceContext) -> DVec3 {
        let s = ctx.state;
        let c = s.owner[i] as usize;
        let r = s.range(c);
        let kappa = ctx.cells[c].bending_stiffness;
        let mut f = DVec3::ZERO;
        // Triplets centred at i−1, i, i+1 that lie inside the cell.
        let lo = i.saturating_sub(1).max(r.start + 1);
        let hi = (i + 1).min(r.end.saturating_sub(2));
        let mut k = lo;
        while k <= hi {
            let fs = triplet_forces_from_bonds(bond(s, k - 1), bond(s, k), kappa);
            f += fs[i + 1 - k];
            k += 1;
        }
        f
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Quasi-static solver for a planar chain: relax positions under bending + stiff stretching.
    fn relax(
        pos: &mut [DVec3],
        fixed: &dyn Fn(usize) -> bool,
        ks: f64,
        b: f64,
        kappa: f64,
        load: &dyn Fn(usize, &[DVec3]) -> DVec3,
        iters: usize,
    ) {
        let n = pos.len();
        let mut vel = vec![DVec3::ZERO; n];
        let dt = 2e-3;
        for _ in 0..iters {
            let mut f = vec![DVec3::ZERO; n];
            for j in 0..n - 1 {
                let fb = super::super::stretching::force_on_b(pos[j], pos[j + 1], ks, b);
                f[j + 1] += fb;
                f[j] -= fb;
            }
            for j in 1..n - 1 {
                let t = triplet_forces(pos[j - 1], pos[j], pos[j + 1], kappa);
                f[j - 1] += t[0];
                f[j] += t[1];
                f[j + 1] += t[2];
            }
            for (j, fj) in f.iter_mut().enumerate() {
                *fj += load(j, pos);
            }
            for j in 0..n {
                if fixed(j) {
                    vel[j] = DVec3::ZERO;
                    continue;
                }
                vel[j] = (vel[j] + dt * f[j]) * 0.98; // damped relaxation, unit mass
                pos[j] += dt * vel[j];
            }
        }
    }

    /// The Gauss–Newton Hessian: symmetric, positive semidefinite, with rigid motions in its
    /// null space, and for a straight triplet equal to the exact Hessian (its product with a
    /// small displacement is the change of the forces).
    #[test]
    #[allow(clippy::needless_range_loop)]
    fn gauss_newton_hessian_is_exact_when_straight() {
        use super::super::stretching::bond_of;
        let kappa = 7.0;
        let bonds = |p: &[DVec3; 3]| {
            let (u, w) = (p[1] - p[0], p[2] - p[1]);
            (bond_of(u.x, u.y, u.z), bond_of(w.x, w.y, w.z))
        };
        let apply = |h: &[[glam::DMat3; 3]; 3], d: &[DVec3; 3]| {
            let mut out = [DVec3::ZERO; 3];
            for a in 0..3 {
                for b in 0..3 {
                    out[a] += h[a][b] * d[b];
                }
            }
            out
        };
        let straight = [
            DVec3::new(0.0, 0.0, 0.7),
            DVec3::new(0.3, 0.1, 0.7),
            DVec3::new(0.65, 0.216_666_666_666_666_7, 0.7),
        ];
        let bent = [
            DVec3::new(0.0, 0.0, 0.7),
            DVec3::new(0.3, 0.1, 0.72),
            DVec3::new(0.6, 0.3, 0.69),
        ];
        let d = [
            DVec3::new(1.0, -2.0, 0.5) * 1e-6,
            DVec3::new(-0.3, 0.4, 1.1) * 1e-6,
            DVec3::new(0.2, 0.9, -0.7) * 1e-6,
        ];
        for (p, exact) in [(straight, true), (bent, false)] {
            let (u, w) = bonds(&p);
            // (Symmetric by construction: the upper blocks are the lower ones transposed.)
            let h = triplet_gauss_newton(u, w, kappa);
            let hd = apply(&h, &d);
            let quad: f64 = (0..3).map(|a| hd[a].dot(d[a])).sum();
            assert!(quad >= -1e-24, "positive semidefinite");
            let shift = [DVec3::new(0.3, -0.2, 0.1); 3];
            assert!(
                apply(&h, &shift).iter().all(|v| v.length() < 1e-12),
                "translation"
            );
            if exact {
                let plus = [p[0] + d[0], p[1] + d[1], p[2] + d[2]];
                let minus = [p[0] - d[0], p[1] - d[1], p[2] - d[2]];
                let fp = triplet_forces(plus[0], plus[1], plus[2], kappa);
                let fm = triplet_forces(minus[0], minus[1], minus[2], kappa);
                for a in 0..3 {
                    let df = -(fp[a] - fm[a]) / 2.0;
                    assert!((hd[a] - df).length() < 1e-4 * df.length().max(1e-9), "{a}");
                }
            }
        }
    }

    #[test]
    fn gradient_matches_finite_difference() {
        let p = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(0.3, 0.05, 0.02),
            DVec3::new(0.55, 0.2, -0.04),
        ];
        let kappa = 2.7;
        let f = triplet_forces(p[0], p[1], p[2], kappa);
        let h = 1e-6;
        for a in 0..3 {
            for d in 0..3 {
                let mut q = p;
                q[a][d] += h;
                let ep = triplet_energy(q[0], q[1], q[2], kappa);
                q[a][d] -= 2.0 * h;
                let em = triplet_energy(q[0], q[1], q[2], kappa);
                let num = -(ep - em) / (2.0 * h);
                assert!(
                    (num - f[a][d]).abs() < 1e-6,
                    "sphere {a} axis {d}: {num} vs {}",
                    f[a][d]
                );
            }
        }
        let total = f[0] + f[1] + f[2];
        assert!(total.length() < 1e-12);
        let bond = |a: DVec3, b: DVec3| {
            let d = b - a;
            let l = d.length();
            [d.x / l, d.y / l, d.z / l, l]
        };
        let g = triplet_forces_from_bonds(bond(p[0], p[1]), bond(p[1], p[2]), kappa);
        for k in 0..3 {
            assert!((g[k] - f[k]).length() < 1e-9, "bond form agrees");
        }
    }

    /// Cantilever: first bond clamped (spheres 0 and 1 fixed), M free bonds, tip load P.
    /// Exact discrete deflection P·b³·M(M+1)(2M+1)/(6·E_b·I) with κ = E_b·I/b.
    #[test]
    fn discrete_cantilever_deflection() {
        let m_bonds = 15;
        let b = 0.35;
        let ei = 375.0 * second_moment(0.7);
        let kappa = ei / b;
        let p_load = 0.02 * ei / (b * b * m_bonds as f64 * m_bonds as f64);
        let n = m_bonds + 2;
        let mut pos: Vec<DVec3> = (0..n).map(|j| DVec3::new(j as f64 * b, 0.0, 0.0)).collect();
        let ks = 3e4;
        relax(
            &mut pos,
            &|j| j < 2,
            ks,
            b,
            kappa,
            &|j, _| {
                if j == n - 1 {
                    DVec3::new(0.0, -p_load, 0.0)
                } else {
                    DVec3::ZERO
                }
            },
            150_000,
        );
        let mm = m_bonds as f64;
        let expected = p_load * b.powi(3) * mm * (mm + 1.0) * (2.0 * mm + 1.0) / (6.0 * ei);
        let got = -pos[n - 1].y;
        assert!(
            (got - expected).abs() / expected < 0.01,
            "deflection {got} vs {expected}"
        );
    }

    /// Pinned–pinned chain of N bonds under axial load buckles at (4·E_b·I/b²)·sin²(π/2N).
    #[test]
    fn discrete_euler_buckling() {
        let nb = 12;
        let b = 0.35;
        let ei = 375.0 * second_moment(0.7);
        let kappa = ei / b;
        let p_crit = 4.0 * ei / (b * b) * (std::f64::consts::PI / (2.0 * nb as f64)).sin().powi(2);
        let run = |factor: f64| -> f64 {
            let n = nb + 1;
            // Small initial imperfection (half sine).
            let mut pos: Vec<DVec3> = (0..n)
                .map(|j| {
                    let s = j as f64 / nb as f64;
                    DVec3::new(j as f64 * b, 1e-3 * (std::f64::consts::PI * s).sin(), 0.0)
                })
                .collect();
            let p = factor * p_crit;
            relax(
                &mut pos,
                &|j| j == 0,
                3e4,
                b,
                kappa,
                // End 0 pinned; end n−1 on a roller (y = 0) pushed along −x.
                &|j, q| {
                    if j == n - 1 {
                        DVec3::new(-p, -1e5 * q[j].y, 0.0)
                    } else {
                        DVec3::ZERO
                    }
                },
                300_000,
            );
            pos.iter().map(|q| q.y.abs()).fold(0.0, f64::max)
        };
        let below = run(0.98);
        let above = run(1.02);
        assert!(below < 2e-3, "no buckling below the critical load: {below}");
        assert!(above > 0.02, "buckles above the critical load: {above}");
    }
}
