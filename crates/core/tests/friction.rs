//! Friction with the surfaces and between cells (MODEL.md M5, M6): Coulomb deceleration, stick
//! below the threshold k·N, sliding above it; the same for two cells in contact with μ_cc.

mod common;
use common::*;
use glam::DVec3;

fn com_vx(sim: &microcolony::Simulation) -> f64 {
    let s = &sim.state;
    s.vx.iter().sum::<f64>() / s.spheres() as f64
}

/// Settles a resting rod vertically (so the start-up bounce is gone) with friction off.
fn settled_rod(mass: f64) -> microcolony::Simulation {
    let mut c = static_config();
    c.cell.sphere_mass = mass;
    // No radial edge load: a lone rod is peripheral and would be squeezed against friction.
    c.agarose.radial_multiplier = 0.0;
    let n = 8;
    let s0 = rest_spacing(&c, n);
    let rod = straight(DVec3::new(0.0, 0.0, 0.5), DVec3::X, n, s0);
    let mut sim = sim_with_cells(c, &[rod], DVec3::ZERO);
    // Quench: zeroing the velocities after each step is a gradient descent onto the vertical
    // equilibrium (there is no vertical damping in the model to do it).
    for _ in 0..4000 {
        sim.step();
        for v in [&mut sim.state.vx, &mut sim.state.vy, &mut sim.state.vz] {
            v.iter_mut().for_each(|v| *v = 0.0);
        }
    }
    sim
}

#[test]
fn sliding_rod_decelerates_at_the_coulomb_rate_and_stops() {
    let mass = 1e-3;
    let mut sim = settled_rod(mass);
    let v0 = 200.0;
    for v in sim.state.vx.iter_mut() {
        *v = v0;
    }
    sim.compute_forces();
    let n = sim.state.spheres() as f64;
    let decel = sim.friction_cap().iter().sum::<f64>() / (n * mass);
    let t_stop = v0 / decel;
    let dt = sim.dt();
    let steps = (0.5 * t_stop / dt) as usize;
    for _ in 0..steps {
        sim.step();
    }
    let expected = v0 - decel * steps as f64 * dt;
    let got = com_vx(&sim);
    assert!(
        (got - expected).abs() / (v0 - expected) < 0.02,
        "half-way speed {got} vs {expected}"
    );
    for _ in 0..steps + 200 {
        sim.step();
    }
    assert!(com_vx(&sim).abs() < 1e-9 * v0, "stopped: {}", com_vx(&sim));
    let x_stop = sim.state.x.clone();
    for _ in 0..2000 {
        sim.step();
    }
    let drift = sim
        .state
        .x
        .iter()
        .zip(&x_stop)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(drift < 1e-12, "stays stopped: {drift}");
}

#[test]
fn rod_holds_below_k_n_and_slides_above() {
    for (factor, should_move) in [(0.9, false), (2.0, true)] {
        let mut sim = settled_rod(1e-6);
        sim.compute_forces();
        let caps = sim.friction_cap().to_vec();
        for (i, cap) in caps.iter().enumerate() {
            sim.external_mut()[i] = [factor * cap, 0.0, 0.0];
        }
        let x0 = sim.state.x.clone();
        // Short, so that the caps (which follow a_cell and R) do not change while it slides.
        let steps = if should_move { 300 } else { 2000 };
        for _ in 0..steps {
            sim.step();
        }
        let moved = sim.state.x.iter().zip(&x0).map(|(a, b)| a - b).sum::<f64>() / x0.len() as f64;
        if should_move {
            // Net force (factor − 1)·cap per sphere: x = ½·a·t².
            let t = steps as f64 * sim.dt();
            let acc = (factor - 1.0) * caps.iter().sum::<f64>() / (caps.len() as f64 * 1e-6);
            let expected = 0.5 * acc * t * t;
            assert!(
                (moved - expected).abs() / expected < 0.05,
                "slides: {moved} vs {expected}"
            );
        } else {
            assert!(moved.abs() < 1e-12, "holds: moved {moved}");
        }
    }
}

/// Two parallel cells pressed together; cell A pulled along its axis. Below 2·μ_cc·F_n per
/// sphere they move together (stick), above it A slides past B, which is dragged at the
/// Coulomb rate μ_cc·F_n/m.
#[test]
fn two_cells_stick_below_and_slide_above_mu_cc() {
    let mut results = Vec::new();
    for factor in [0.6, 1.6] {
        let mut c = static_config();
        c.surface_friction.k0 = 0.0;
        c.agarose.radial_multiplier = 0.0;
        c.cell.sphere_mass = 1e-4;
        let n = 8;
        let s0 = rest_spacing(&c, n);
        let gap = 1.35;
        let a = straight(DVec3::new(0.0, 0.0, 0.7), DVec3::X, n, s0);
        let b = straight(DVec3::new(0.0, gap, 0.7), DVec3::X, n, s0);
        let mut sim = sim_with_cells(c.clone(), &[a, b], DVec3::ZERO);
        // Press them together with F0 per sphere; let the overlap settle.
        let f0 = 5.0;
        for i in 0..n {
            sim.external_mut()[i] = [0.0, f0, 0.0];
            sim.external_mut()[n + i] = [0.0, -f0, 0.0];
        }
        for _ in 0..20_000 {
            sim.step();
        }
        for i in 0..2 * n {
            sim.state.vx[i] = 0.0;
            sim.state.vy[i] = 0.0;
        }
        let p = factor * 2.0 * c.cell_friction.mu * f0;
        for i in 0..n {
            sim.external_mut()[i][0] = p;
        }
        let xa0: f64 = sim.state.x[..n].iter().sum::<f64>() / n as f64;
        let xb0: f64 = sim.state.x[n..].iter().sum::<f64>() / n as f64;
        // Short enough that A slides well under one sphere spacing past B.
        let steps = 600;
        for _ in 0..steps {
            sim.step();
        }
        let xa: f64 = sim.state.x[..n].iter().sum::<f64>() / n as f64 - xa0;
        let xb: f64 = sim.state.x[n..].iter().sum::<f64>() / n as f64 - xb0;
        let t = steps as f64 * sim.dt();
        results.push((
            factor,
            xa,
            xb,
            t,
            c.cell_friction.mu,
            f0,
            c.cell.sphere_mass,
        ));
    }
    let (_, xa, xb, t, mu, f0, m) = results[0];
    let together = 0.5 * (0.6 * 2.0 * mu * f0 / (2.0 * m)) * t * t;
    assert!((xa - xb).abs() < 0.02 * xa, "stick: A {xa}, B {xb}");
    assert!(
        (xb - together).abs() / together < 0.05,
        "both accelerate at P/2m: {xb} vs {together}"
    );
    let (_, xa, xb, t, mu, f0, m) = results[1];
    let dragged = 0.5 * (mu * f0 / m) * t * t;
    assert!(xa - xb > 0.2 * xa, "slide: A {xa}, B {xb}");
    // Measured: B is dragged at 0.85 of μ_cc·F_n/m (A correspondingly faster). The momentum
    // balance holds; the deficit comes from the contact geometry of the corrugated sphere
    // chains, which start in registry (sphere opposite sphere). Measured in session 4 with B
    // shifted along x before settling: 0.76–0.83 in registry, 1.15–1.20 at a quarter spacing
    // (300–1,200 steps of sliding); at half a spacing the pressed rods slip past each other
    // vertically while settling, so F0 here is near the lateral escape threshold.
    let ratio = xb / dragged;
    assert!(
        ratio > 0.75 && ratio < 1.05,
        "B dragged at the Coulomb rate: {xb} vs {dragged} ({ratio})"
    );
}

/// Free space: no agarose load (E_a ≈ 0), no surface friction, cells far above the glass;
/// two-sphere cells, no growth. Cell–cell friction alone.
fn free_space_config(mass: f64, dt: f64) -> microcolony::Config {
    let mut c = static_config();
    c.cell.spheres_at_birth = 2;
    c.agarose.modulus_slope_kpa = 0.0;
    c.agarose.modulus_offset_kpa = 1e-9;
    c.surface_friction.k0 = 0.0;
    c.agarose.radial_multiplier = 0.0;
    c.dynamics.vertical_drag = 0.0;
    c.cell.sphere_mass = mass;
    c.dynamics.dt = dt;
    c
}

/// Sphere P of a two-sphere cell touched by n other cells, each pressed onto P by F0 along
/// its contact normal (the eight directions are the corners of a cube, so the neighbours do
/// not touch each other), each pulled tangentially by τ (P by the opposite sum). Below
/// τ = μ_cc·F0 every contact must hold exactly: the earlier single Jacobi sweep let P creep at
/// ≈ (n − 2)·dt·τ/m. Returns the largest relative tangential displacement of a contact over
/// `steps` steps (µm) and the largest relative tangential speed after the first step (µm/h).
fn n_contacts_slip(n: usize, factor: f64, mass: f64, dt: f64, steps: usize) -> (f64, f64) {
    let c = free_space_config(mass, dt);
    let s0 = rest_spacing(&c, 2);
    let a = c.sphere_radius();
    let overlap = 0.1;
    let r = 2.0 * a - overlap;
    let p = DVec3::new(0.0, 0.0, 10.0);
    let corners: Vec<DVec3> = (0..8)
        .map(|k| {
            let sx = if k & 1 == 0 { 1.0 } else { -1.0 };
            let sy = if k & 2 == 0 { 1.0 } else { -1.0 };
            let sz = if k & 4 == 0 { 1.0 } else { -1.0 };
            DVec3::new(sx, sy, sz).normalize()
        })
        .collect();
    let dirs = &corners[..n];
    let mut cells = vec![vec![p, p - DVec3::X * s0]];
    for &e in dirs {
        cells.push(vec![p + e * r, p + e * (r + s0)]);
    }
    let mut sim = sim_with_cells(c.clone(), &cells, DVec3::ZERO);
    let f0 = microcolony::laws::hertz::force(
        microcolony::laws::hertz::contact_modulus(c.cell.youngs_modulus_kpa, c.cell.poisson_ratio),
        0.5 * a,
        overlap,
    );
    let tau = factor * c.cell_friction.mu * f0;
    let mut on_p = DVec3::ZERO;
    for (k, &e) in dirs.iter().enumerate() {
        // Normal load onto P (the Hertz force it meets), tangential pull τ ⟂ e.
        let t = DVec3::Z.cross(e).normalize();
        let f = -f0 * e + tau * t;
        sim.external_mut()[2 * (k + 1)] = f.to_array();
        on_p -= f;
    }
    sim.external_mut()[0] = on_p.to_array();
    let rel = |sim: &microcolony::Simulation, k: usize| {
        let e = dirs[k];
        let d = sim.state.position(2 * (k + 1)) - sim.state.position(0);
        d - d.dot(e) * e
    };
    let start: Vec<DVec3> = (0..n).map(|k| rel(&sim, k)).collect();
    sim.step();
    let first_speed = (0..n)
        .map(|k| {
            let e = dirs[k];
            let dv = sim.state.velocity(2 * (k + 1)) - sim.state.velocity(0);
            (dv - dv.dot(e) * e).length()
        })
        .fold(0.0, f64::max);
    let mut most: f64 = 0.0;
    for _ in 1..steps {
        sim.step();
        for (k, s) in start.iter().enumerate() {
            most = most.max((rel(&sim, k) - *s).length());
        }
    }
    (most, first_speed)
}

/// The regression test of the friction solve (decision 0012): n = 1…8 contacts on one sphere
/// under a tangential load of 0.8·μ_cc·F_n each hold (no creep) at three dt/m, and slide
/// under 1.5·μ_cc·F_n.
#[test]
fn a_sphere_with_n_contacts_holds_below_mu_cc_and_slides_above_for_any_dt_over_m() {
    let cases = [
        (1e-6, 2f64.powi(-17)),
        (1e-6, 2f64.powi(-19)),
        (2.5e-7, 2f64.powi(-18)),
    ];
    for n in 1..=8 {
        for &(m, dt) in &cases {
            let tol = microcolony::Config::default().dynamics.friction_tolerance;
            let steps = (0.01 / dt) as usize;
            let (slip, first) = n_contacts_slip(n, 0.8, m, dt, steps);
            // The solve is converged to `tol` (µm/h) per step: at most tol·t of slip.
            let bound = 2.0 * tol * steps as f64 * dt;
            assert!(
                first <= 2.0 * tol,
                "n = {n}, m = {m}, dt = {dt}: first step slips at {first} µm/h"
            );
            assert!(
                slip <= bound,
                "n = {n}, m = {m}, dt = {dt}: crept {slip} µm (bound {bound})"
            );
            let (slip, _) = n_contacts_slip(n, 1.5, m, dt, 200);
            assert!(
                slip > 1e-4,
                "n = {n}, m = {m}, dt = {dt}: slides, {slip} µm"
            );
        }
    }
}
