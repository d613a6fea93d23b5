//! The implicit agarose (MODEL.md M6): the colony is a rigid disk of radius R pressed a depth d
//! into an elastic half-space. Each sphere of a cell carries the vertical load
//! N = (a_cell/n)·E_a·d / (π·√(R² − r²)) towards the glass (r clamped to R − d/2), and spheres of
//! peripheral cells an inward radial load (a_cell/n)·E_a·d/(2πR)·λ_rad.

use super::view::{ForceContext, ForceTerm};
use crate::geometry::Disk;
use glam::{DMat3, DVec3};
use std::f64::consts::PI;

/// Vertical stress f_z(r) = E_a·d / (π·√(R² − r²)) with r clamped to R − d/2 (kPa).
#[inline]
pub fn vertical_stress(e_a: f64, depth: f64, radius: f64, r: f64) -> f64 {
    let rc = r.min(radius - 0.5 * depth).max(0.0);
    e_a * depth / (PI * (radius * radius - rc * rc).sqrt())
}

/// [`vertical_stress`] from r² (no square root of r: the clamp is done on squares).
#[inline]
pub fn vertical_stress_r2(e_a: f64, depth: f64, radius: f64, r2: f64) -> f64 {
    let edge = (radius - 0.5 * depth).max(0.0);
    let rc2 = r2.min(edge * edge);
    e_a * depth / (PI * (radius * radius - rc2).sqrt())
}

/// Radial edge stress f_r,edge = E_a·d/(2πR) (kPa).
#[inline]
pub fn edge_stress(e_a: f64, depth: f64, radius: f64) -> f64 {
    e_a * depth / (2.0 * PI * radius)
}

/// Projected area of a capsule of projected tip-to-tip length ℓ_proj: (ℓ_proj − d)·d + πa².
#[inline]
pub fn capsule_area(projected_length: f64, diameter: f64) -> f64 {
    (projected_length - diameter) * diameter + PI * 0.25 * diameter * diameter
}

/// Surface friction per sphere (nN): (a_cell/n)·k·f_z^α·E_a^(1−α).
#[inline]
pub fn friction_force(area_per_sphere: f64, k: f64, f_z: f64, e_a: f64, alpha: f64) -> f64 {
    if alpha == 1.0 {
        area_per_sphere * k * f_z
    } else {
        area_per_sphere * k * f_z.powf(alpha) * e_a.powf(1.0 - alpha)
    }
}

/// The surface friction cap of a sphere with vertical load `load` (nN): [`friction_force`],
/// and for α = 1 its k·N directly (the area cancels; equal to rounding, without the division).
#[inline(always)]
pub fn friction_cap(area_per_sphere: f64, k: f64, load: f64, e_a: f64, alpha: f64) -> f64 {
    if alpha == 1.0 {
        k * load
    } else {
        friction_force(area_per_sphere, k, load / area_per_sphere, e_a, alpha)
    }
}

/// Vertical agarose load N on sphere `i` (nN), from its cell's area per sphere and disk.
#[inline]
pub fn sphere_load(i: usize, ctx: &ForceContext) -> f64 {
    let s = ctx.state;
    let c = s.owner[i] as usize;
    let g = ctx.geometry;
    let disk = g.disk_of(g.cell_disk[c]);
    load_at(
        s.x[i],
        s.y[i],
        disk,
        ctx.cells[c].area_per_sphere,
        ctx.agarose_modulus,
        ctx.depth,
    )
}

/// Vertical load N (nN) on a sphere at (x, y) of a cell with area per sphere `aps` under `disk`.
#[inline]
pub fn load_at(x: f64, y: f64, disk: &Disk, aps: f64, e_a: f64, depth: f64) -> f64 {
    let r2 = (x - disk.cx).powi(2) + (y - disk.cy).powi(2);
    aps * vertical_stress_r2(e_a, depth, disk.radius, r2)
}

/// The agarose force (nN) on a sphere at (x, y) with vertical load `load`: down, plus the
/// inward radial `edge_load` when its cell is peripheral (`Some`).
#[inline]
pub fn force_at(x: f64, y: f64, load: f64, disk: &Disk, edge_load: Option<f64>) -> DVec3 {
    let mut f = DVec3::new(0.0, 0.0, -load);
    if let Some(mag) = edge_load {
        let dx = x - disk.cx;
        let dy = y - disk.cy;
        let r = (dx * dx + dy * dy).sqrt();
        if r > 0.0 {
            f.x -= mag * dx / r;
            f.y -= mag * dy / r;
        }
    }
    f
}

/// Within this horizontal distance of its centre (µm) the edge load's potential is rounded
/// into a parabola ([`edge_potential`]): the cone's tip has no gradient.
pub const EDGE_CORE: f64 = 1e-3;

/// The potential of the inward edge load of magnitude `f` (nN) at a horizontal offset
/// (dx, dy) from the disk centre: U = f·ρ, rounded to f·(ρ²/(2ε) + ε/2) within ρ < ε =
/// [`EDGE_CORE`]; with its gradient (−1 × the load [`force_at`] applies, for ρ ≥ ε) and
/// Hessian (f/ρ·(I − r̂r̂ᵀ) in the plane, positive semidefinite: the cone is convex), as 3-d
/// vectors and matrices with nothing along z. For the implicit scheme, which needs the load at
/// positions within a step.
#[inline]
pub fn edge_potential(f: f64, dx: f64, dy: f64) -> (f64, DVec3, DMat3) {
    let rho = (dx * dx + dy * dy).sqrt();
    let (u, g, [hxx, hxy, hyy]) = if rho < EDGE_CORE {
        let k = f / EDGE_CORE;
        (
            f * (rho * rho / (2.0 * EDGE_CORE) + 0.5 * EDGE_CORE),
            DVec3::new(k * dx, k * dy, 0.0),
            [k, 0.0, k],
        )
    } else {
        let (ux, uy) = (dx / rho, dy / rho);
        let k = f / rho;
        (
            f * rho,
            DVec3::new(f * ux, f * uy, 0.0),
            [k * (1.0 - ux * ux), -k * ux * uy, k * (1.0 - uy * uy)],
        )
    };
    let h = DMat3::from_cols(
        DVec3::new(hxx, hxy, 0.0),
        DVec3::new(hxy, hyy, 0.0),
        DVec3::ZERO,
    );
    (u, g, h)
}

pub struct Agarose;

impl ForceTerm for Agarose {
    #[inline]
    fn on_sphere(&self, i: usize, ctx: &ForceContext) -> DVec3 {
        on_sphere_with_load(i, ctx, sphere_load(i, ctx))
    }
}

/// The agarose force on sphere `i` given its vertical load ([`sphere_load`]), which the force
/// pass also needs for the friction cap and so computes once.
#[inline]
pub fn on_sphere_with_load(i: usize, ctx: &ForceContext, load: f64) -> DVec3 {
    let s = ctx.state;
    let c = s.owner[i] as usize;
    let g = ctx.geometry;
    let edge = g.peripheral[c].then_some(ctx.cells[c].edge_load);
    force_at(s.x[i], s.y[i], load, g.disk_of(g.cell_disk[c]), edge)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Over a full disk of cells ∫ f_z dA = 2·E_a·d·R. The clamp r ≤ R − d/2 removes part of the
    /// edge singularity: with w = √(R² − (R − d/2)²) the clamped integral is exactly
    /// E_a·d·(2R − w), a deficit w/(2R) ≈ √(d/(4R)) (13 % at R = 20 µm, 3 % at R = 400 µm).
    /// The lattice sum must match the clamped integral to the packing error, and the clamped
    /// integral must tend to 2·E_a·d·R.
    #[test]
    fn vertical_force_integral() {
        let e_a = 364.0;
        let d = 1.4;
        for &radius in &[5.0f64, 20.0, 40.0] {
            let h: f64 = 0.1;
            let mut total = 0.0;
            let n = (radius / h).ceil() as i64;
            for ix in -n..=n {
                for iy in -n..=n {
                    let (x, y) = (ix as f64 * h, iy as f64 * h);
                    let r = (x * x + y * y).sqrt();
                    if r <= radius {
                        total += h * h * vertical_stress(e_a, d, radius, r);
                    }
                }
            }
            let w = (radius * radius - (radius - 0.5 * d).powi(2)).sqrt();
            let clamped = e_a * d * (2.0 * radius - w);
            let rel = (total - clamped).abs() / clamped;
            assert!(rel < 0.02, "R = {radius}: {total} vs {clamped} ({rel})");
        }
        // Radial quadrature without the clamp converges to 2·E_a·d·R (substitute r = R sin t).
        let radius: f64 = 20.0;
        let m = 100_000;
        let mut sum = 0.0;
        for k in 0..m {
            let t = (k as f64 + 0.5) / m as f64 * std::f64::consts::FRAC_PI_2;
            let r = radius * t.sin();
            // dA = 2πr dr, dr = R cos t dt, √(R² − r²) = R cos t
            sum += 2.0 * PI * r * e_a * d / PI * (std::f64::consts::FRAC_PI_2 / m as f64);
        }
        assert!((sum - 2.0 * e_a * d * radius).abs() / (2.0 * e_a * d * radius) < 1e-6);
        // Deficit of the clamp shrinks like √(d/R).
        let deficit = |r: f64| (r * r - (r - 0.5 * d).powi(2)).sqrt() / (2.0 * r);
        assert!(deficit(400.0) < 0.03 && deficit(20.0) > 0.1);
    }

    /// The edge potential's gradient is minus the radial load `force_at` applies, and its
    /// Hessian the gradient's derivative (central differences), outside and inside the core;
    /// the energy is continuous at the core's edge.
    #[test]
    fn edge_potential_is_the_edge_loads() {
        let f = 0.37;
        let disk = Disk {
            cx: 1.0,
            cy: -2.0,
            radius: 5.0,
            area: 0.0,
        };
        for (dx, dy) in [(3.0, 4.0), (-0.2, 0.05), (4e-4, -3e-4), (0.0, 0.0)] {
            let (_, g, h) = edge_potential(f, dx, dy);
            let rho = f64::hypot(dx, dy);
            if rho >= EDGE_CORE {
                let load = force_at(disk.cx + dx, disk.cy + dy, 0.0, &disk, Some(f));
                assert!((g.x + load.x).abs() < 1e-14 && (g.y + load.y).abs() < 1e-14);
                assert!((f64::hypot(g.x, g.y) - f).abs() < 1e-14 && g.z == 0.0);
            }
            let e = 1e-7;
            for (k, (ex, ey)) in [(e, 0.0), (0.0, e)].into_iter().enumerate() {
                let (up, gp, _) = edge_potential(f, dx + ex, dy + ey);
                let (um, gm, _) = edge_potential(f, dx - ex, dy - ey);
                assert!(((up - um) / (2.0 * e) - g[k]).abs() < 1e-6, "({dx}, {dy})");
                for r in 0..2 {
                    let (fd, hrk) = ((gp[r] - gm[r]) / (2.0 * e), h.col(k)[r]);
                    assert!((fd - hrk).abs() < 1e-5 * (1.0 + hrk.abs()), "({dx}, {dy})");
                }
            }
        }
        let (inside, _, _) = edge_potential(f, EDGE_CORE * (1.0 - 1e-12), 0.0);
        assert!((inside - f * EDGE_CORE).abs() < 1e-12);
    }

    #[test]
    fn edge_stress_is_energy_derivative() {
        // d/dR (E_a R d²) = ∫ 2πR d f_edge  ⇒ f_edge = E_a d / (2πR)
        let (e_a, d, r) = (148.0, 1.4, 10.0);
        assert!((2.0 * PI * r * d * edge_stress(e_a, d, r) - e_a * d * d).abs() < 1e-9);
        assert!((capsule_area(1.4, 1.4) - PI * 0.49).abs() < 1e-12);
        assert!((friction_force(0.5, 0.7, 10.0, 364.0, 1.0) - 3.5).abs() < 1e-12);
        // The squared form agrees with the clamped one inside, at and beyond the clamp.
        for r in [0.0, 3.0, 9.29, 9.3, 9.31, 12.0] {
            let a = vertical_stress(e_a, d, 10.0, r);
            let b = vertical_stress_r2(e_a, d, 10.0, r * r);
            assert!((a - b).abs() <= 1e-14 * a, "r = {r}: {a} vs {b}");
        }
        let f04 = friction_force(0.5, 0.7, 10.0, 364.0, 0.4);
        assert!((f04 - 0.5 * 0.7 * 10f64.powf(0.4) * 364f64.powf(0.6)).abs() < 1e-9);
    }
}
