//! The mass-free scheme (`dynamics.scheme = "overdamped"`, decision 0018): its oracles against
//! the friction laws' steady speeds, its configuration rules, and its bit contract.

mod common;
use common::*;
use glam::DVec3;
use microcolony::config::{FrictionScheme, Scheme};
use microcolony::{Config, Preset, Simulation};

/// The overdamped preset with growth off and no radial edge load (a lone rod is peripheral
/// and would be squeezed), so a rod under a load moves as a rigid body.
fn static_overdamped(surface: FrictionScheme) -> Config {
    let mut c = Preset::Overdamped.config();
    c.cell.growth_noise = 0.0;
    c.agarose.radial_multiplier = 0.0;
    c.surface_friction.scheme = surface;
    c
}

/// A lone rod resting on the glass under the agarose load, settled, then pulled along x with
/// a load `share`·cap on every sphere (cap = k·N, the sphere's own Coulomb force): returns
/// the mean x-velocity of its spheres over `steps` steps and the largest deviation from it.
fn pulled_rod(c: Config, share: f64, steps: usize) -> (f64, f64) {
    let n = 8;
    let s0 = rest_spacing(&c, n);
    let rod = straight(DVec3::new(0.0, 0.0, c.sphere_radius()), DVec3::X, n, s0);
    let mut sim = sim_with_cells(c, &[rod], DVec3::ZERO);
    for _ in 0..20 {
        sim.step();
    }
    sim.compute_forces();
    let caps: Vec<f64> = sim.friction_cap().to_vec();
    for (i, cap) in caps.iter().enumerate() {
        sim.external_mut()[i] = [share * cap, 0.0, 0.0];
    }
    let x0: Vec<f64> = sim.state.x.clone();
    let t0 = sim.state.time;
    for _ in 0..steps {
        sim.step();
    }
    let t = sim.state.time - t0;
    let v: Vec<f64> = (0..n).map(|i| (sim.state.x[i] - x0[i]) / t).collect();
    let mean = v.iter().sum::<f64>() / n as f64;
    let spread = v.iter().map(|x| (x - mean).abs()).fold(0.0, f64::max);
    (mean, spread)
}

/// Stokes drag (γ = k·N/v_ref): a load of c·k·N on every sphere drives the rod at c·v_ref;
/// the regularized Amontons law below its threshold (γ = k·N/v_c): the rod creeps at
/// c·v_c ≤ v_c·F/(kN), the bound of the law's hold. Both exact for a rigid rod in the
/// massless limit, whatever the step.
#[test]
fn a_pulled_rod_moves_at_the_speed_its_law_predicts() {
    let c = static_overdamped(FrictionScheme::Stokes);
    let v_ref = c.surface_friction.stokes_reference_speed;
    let (v, spread) = pulled_rod(c, 0.5, 40);
    assert!((v - 0.5 * v_ref).abs() < 2e-3 * v_ref, "Stokes: {v} µm/h");
    assert!(spread < 2e-3 * v_ref, "rigid: {spread}");
    let mut c = static_overdamped(FrictionScheme::RegularizedAmontons);
    c.surface_friction.creep_speed = 3.0;
    let (v, spread) = pulled_rod(c, 0.8, 40);
    assert!((v - 2.4).abs() < 1e-2, "creep: {v} µm/h");
    assert!(spread < 1e-2, "rigid: {spread}");
}

/// The capped viscous law (the default's): a load below the cap moves the rod at F/γ, the
/// same speed whatever the step the scheme chose (dt_max forced small and large).
#[test]
fn the_capped_viscous_law_gives_f_over_gamma_at_any_step() {
    for dt_max in [2f64.powi(-14), 2f64.powi(-9)] {
        let mut c = static_overdamped(FrictionScheme::Regularized);
        c.dynamics.dt_max = dt_max;
        let gamma = c.surface_friction.drag;
        let n = 8;
        let s0 = rest_spacing(&c, n);
        let rod = straight(DVec3::new(0.0, 0.0, c.sphere_radius()), DVec3::X, n, s0);
        let mut sim = sim_with_cells(c, &[rod], DVec3::ZERO);
        for _ in 0..20 {
            sim.step();
        }
        sim.compute_forces();
        let least = sim
            .friction_cap()
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min);
        let f = 0.5 * least;
        for i in 0..n {
            sim.external_mut()[i] = [0.0, f, 0.0];
        }
        let y0 = sim.state.y.clone();
        let t0 = sim.state.time;
        for _ in 0..40 {
            sim.step();
        }
        let t = sim.state.time - t0;
        for (y, y0) in sim.state.y.iter().zip(&y0) {
            let v = (y - y0) / t;
            assert!(
                (v - f / gamma).abs() < 1e-3 * f / gamma,
                "dt_max {dt_max}: {v} vs {}",
                f / gamma
            );
        }
    }
}

/// No mass: a mass key with the overdamped scheme is refused, and so are the friction laws
/// that have no dissipation potential; the preset itself is valid.
#[test]
fn the_configuration_refuses_what_the_massless_scheme_cannot_mean() {
    let c = Preset::Overdamped.config();
    assert_eq!(c.dynamics.scheme, Scheme::Overdamped);
    c.validate().unwrap();
    let e = c
        .with_override("cell.sphere_mass=1e-6")
        .unwrap()
        .validate()
        .unwrap_err();
    assert!(
        e.to_string().contains("cell.sphere_mass") && e.to_string().contains("no mass"),
        "{e}"
    );
    let e = c
        .with_override("cell_friction.scheme=\"coulomb\"")
        .unwrap()
        .validate()
        .unwrap_err();
    assert!(e.to_string().contains("cell_friction.scheme"), "{e}");
    assert!(e.to_string().contains("dissipation potential"), "{e}");
    let e = c
        .with_override("surface_friction.scheme=\"explicit\"")
        .unwrap()
        .validate()
        .unwrap_err();
    assert!(e.to_string().contains("surface_friction.scheme"), "{e}");
    // The inertial guards do not apply: a step far beyond the inertial limit is fine.
    c.with_override("dynamics.dt=0.001")
        .unwrap()
        .validate()
        .unwrap();
}

/// A growing overdamped colony: the same bits on one thread and on two, and the step taken
/// far longer than the inertial scheme's.
#[test]
fn an_overdamped_colony_is_the_same_on_any_thread_count() {
    let mut c = Preset::Overdamped.config();
    c.agarose.concentration = 1.5;
    c.run.max_cells = 12;
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut sim = Simulation::new(c.clone()).unwrap();
            let out = sim.run(&mut ());
            (out.stop, out.steps, sim.state.clone(), sim.state.time)
        })
    };
    let (stop1, steps1, s1, t1) = run(1);
    let (stop2, steps2, s2, t2) = run(2);
    assert_eq!(stop1, microcolony::run::StopReason::MaxCells);
    assert_eq!((stop1, steps1, t1.to_bits()), (stop2, steps2, t2.to_bits()));
    for (a, b) in [(&s1.x, &s2.x), (&s1.y, &s2.y), (&s1.z, &s2.z)] {
        assert!(a.iter().zip(b).all(|(p, q)| p.to_bits() == q.to_bits()));
    }
    let mean_dt = t1 / steps1 as f64;
    assert!(mean_dt > 100.0 * c.dynamics.dt, "mean step {mean_dt} h");
}

/// The case that broke the scheme: at 2.5 % the daughters of the first division are pressed
/// end to end by the agarose's edge load, slip past each other and slide to the centre in
/// quasi-static jumps. Every step of the first hour must be taken (no solver failure), no
/// sphere may sink into another cell's by more than a sphere radius (the inertial scheme's
/// deepest in the same window is 0.64 µm) or into the glass, and the window must hold jumps.
#[test]
fn jumps_after_a_division_keep_the_cells_apart() {
    let mut c = Preset::Overdamped.config();
    c.run.stop_at_invasion = false;
    let a = c.sphere_radius();
    let mut sim = Simulation::new(c).unwrap();
    let mut deepest = 0.0f64;
    while sim.minutes() < 60.0 {
        sim.step();
        if let Some(why) = sim.integrator().solver_failure() {
            panic!("at {:.2} min: {why}", sim.minutes());
        }
        let s = &sim.state;
        for i in 0..s.spheres() {
            assert!(s.z[i] > 0.9 * a, "sphere {i} at z = {}", s.z[i]);
            for j in 0..i {
                if s.owner[i] != s.owner[j] {
                    deepest = deepest.max(2.0 * a - (s.position(i) - s.position(j)).length());
                }
            }
        }
    }
    let fs = *sim.integrator().friction_stats();
    assert!(sim.state.cells() >= 4, "{} cells", sim.state.cells());
    assert!(deepest < a, "deepest overlap between cells {deepest} µm");
    assert!(fs.jumps > 0, "no jump in the window");
    // Every retried step's solve took at least one Newton iteration, and they are counted.
    assert!(fs.rejected_steps > 0, "no step retried in the window");
    assert!(
        fs.discarded_sweeps >= fs.rejected_steps,
        "{} discarded Newton iterations for {} retried steps",
        fs.discarded_sweeps,
        fs.rejected_steps
    );
}
