//! Axial stretching of a rod: each bond between consecutive spheres is a linear spring of
//! stiffness k_s = E_b·πa²/s₀ (EA/L of one segment) and rest length s₀ (MODEL.md M4).

use super::view::{ForceContext, ForceTerm};
use glam::{DMat3, DVec3};

/// Bond stiffness k_s = E_b·π·a²/s₀ (nN/µm).
pub fn stiffness(youngs_modulus: f64, radius: f64, rest_spacing: f64) -> f64 {
    youngs_modulus * std::f64::consts::PI * radius * radius / rest_spacing
}

/// Force on the sphere at `b` from the bond a–b.
#[inline]
pub fn force_on_b(a: DVec3, b: DVec3, k: f64, rest: f64) -> DVec3 {
    let r = b - a;
    let len = r.length();
    if len == 0.0 {
        return DVec3::ZERO;
    }
    -k * (len - rest) / len * r
}

/// Bond i→i+1 as (unit vector, length) from the positions; zeros for a zero-length bond.
#[inline]
pub fn bond(s: &crate::state::State, i: usize) -> [f64; 4] {
    bond_of(
        s.x[i + 1] - s.x[i],
        s.y[i + 1] - s.y[i],
        s.z[i + 1] - s.z[i],
    )
}

/// A bond (unit vector, length) from its vector (dx, dy, dz).
#[inline]
pub fn bond_of(dx: f64, dy: f64, dz: f64) -> [f64; 4] {
    let len = (dx * dx + dy * dy + dz * dz).sqrt();
    let inv = if len > 0.0 { 1.0 / len } else { 0.0 };
    [dx * inv, dy * inv, dz * inv, len]
}

/// The pull of a bond (unit vector, length) of stiffness k and rest length s0 on its first
/// sphere, k·(len − s0)·û; its second sphere gets the opposite.
#[inline]
pub fn pull(bond: [f64; 4], k: f64, rest: f64) -> DVec3 {
    let [ux, uy, uz, len] = bond;
    k * (len - rest) * DVec3::new(ux, uy, uz)
}

/// Energy of a bond of length `len` (nN·µm): k·(len − s₀)²/2.
#[inline]
pub fn energy(len: f64, k: f64, rest: f64) -> f64 {
    0.5 * k * (len - rest) * (len - rest)
}

/// The bond's Hessian with respect to its vector b − a, projected onto the positive
/// semidefinite cone: k·(ûûᵀ + max(0, 1 − s₀/len)·(I − ûûᵀ)). A compressed bond's transverse
/// term (negative: buckling) is dropped, so that a Newton step stays a descent direction.
#[inline]
pub fn hessian(bond: [f64; 4], k: f64, rest: f64) -> DMat3 {
    let [ux, uy, uz, len] = bond;
    let u = DVec3::new(ux, uy, uz);
    let uu = outer(u, u);
    let t = if len > 0.0 {
        (1.0 - rest / len).max(0.0)
    } else {
        0.0
    };
    k * (uu + t * (DMat3::IDENTITY - uu))
}

/// u·vᵀ.
#[inline]
pub fn outer(u: DVec3, v: DVec3) -> DMat3 {
    DMat3::from_cols(u * v.x, u * v.y, u * v.z)
}

pub struct Stretching;

impl ForceTerm for Stretching {
    #[inline]
    fn on_sphere(&self, i: usize, ctx: &ForceContext) -> DVec3 {
        let s = ctx.state;
        let c = s.owner[i] as usize;
        let r = s.range(c);
        let s0 = ctx.cells[c].rest_spacing;
        let k = ctx.cells[c].bond_stiffness;
        let mut f = DVec3::ZERO;
        // Bond i−1→i pulls i back along its direction when stretched; bond i→i+1 pulls forward.
        if i > r.start {
            f -= pull(bond(s, i - 1), k, s0);
        }
        if i + 1 < r.end {
            f += pull(bond(s, i), k, s0);
        }
        f
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hooke_law_and_action_reaction() {
        let a = DVec3::new(0.1, -0.2, 0.3);
        let b = a + DVec3::new(0.3, 0.4, 0.0); // length 0.5
        let f = force_on_b(a, b, 100.0, 0.4);
        assert!((f.length() - 10.0).abs() < 1e-12);
        assert!(f.dot(b - a) < 0.0, "a stretched bond pulls b back");
        let g = force_on_b(b, a, 100.0, 0.4);
        assert!((f + g).length() < 1e-12);
    }

    /// The energy's gradient is the force, and for a stretched bond the Hessian is exact: its
    /// product with a small displacement of b is the change of the force (central differences).
    /// For a compressed bond it keeps the axial part and drops the negative transverse one.
    #[test]
    fn energy_and_hessian_are_the_laws_derivatives() {
        let a = DVec3::new(0.1, -0.2, 0.3);
        let (k, rest) = (100.0, 0.4);
        for b in [
            a + DVec3::new(0.3, 0.4, 0.05),
            a + DVec3::new(0.2, 0.25, 0.0),
        ] {
            let e = |b: DVec3| energy((b - a).length(), k, rest);
            let h = 1e-6;
            for axis in [DVec3::X, DVec3::Y, DVec3::Z] {
                let de = (e(b + h * axis) - e(b - h * axis)) / (2.0 * h);
                assert!((de + force_on_b(a, b, k, rest).dot(axis)).abs() < 1e-6);
            }
            let r = b - a;
            let bd = bond_of(r.x, r.y, r.z);
            let hm = hessian(bd, k, rest);
            let d = DVec3::new(0.3, -0.7, 0.4) * 1e-6;
            let df = force_on_b(a, b + d, k, rest) - force_on_b(a, b - d, k, rest);
            let exact = -df / 2.0;
            let u = DVec3::new(bd[0], bd[1], bd[2]);
            if bd[3] > rest {
                assert!((hm * d - exact).length() < 1e-6 * exact.length());
            } else {
                // Axial parts agree; the transverse stiffness (negative) is dropped.
                assert!(((hm * d).dot(u) - exact.dot(u)).abs() < 1e-6 * exact.length());
                let t = d - d.dot(u) * u;
                assert!((hm * t).length() < 1e-12, "no transverse part");
            }
        }
    }
}
