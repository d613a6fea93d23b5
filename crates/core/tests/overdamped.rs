//! The mass-free scheme (`dynamics.scheme = "overdamped"`, decision 0018): its oracles against
//! the friction laws' steady speeds, its configuration rules, and its bit contract.

mod common;
use common::*;
use glam::DVec3;
use microcolony::config::{FrictionScheme, JumpDrag, Scheme};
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
    let mut sim = settled_rod(&c, n);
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

/// The horizontal drag η (`dynamics.horizontal_drag`) adds η·v to every sphere's resistance:
/// a rod pulled by twice its caps slides on its friction plateau at the excess over η,
/// Σ cap_i / (n·η), in both schemes (the inertial one after its transient m/η, a tenth of a
/// percent of the window here). Without η the massless rod has no finite speed there.
#[test]
fn the_horizontal_drag_sets_the_speed_of_a_slide() {
    let eta = 0.03;
    for scheme in [Scheme::Overdamped, Scheme::Inertial] {
        let mut c = static_overdamped(FrictionScheme::Regularized);
        c.dynamics.horizontal_drag = eta;
        c.dynamics.scheme = scheme;
        let steps = match scheme {
            Scheme::Overdamped => 40,
            Scheme::Inertial => 20_000,
        };
        let mut sim = settled_rod(&c, 8);
        sim.compute_forces();
        let caps: Vec<f64> = sim.friction_cap().to_vec();
        let expected = caps.iter().sum::<f64>() / (caps.len() as f64 * eta);
        assert!(
            caps.iter()
                .all(|&k| expected > 1.5 * k / c.surface_friction.drag),
            "every sphere slides on its plateau"
        );
        let (v, spread) = pulled_rod(c, 2.0, steps);
        assert!(
            (v - expected).abs() < 5e-3 * expected,
            "{scheme:?}: {v} µm/h against {expected}"
        );
        assert!(spread < 5e-3 * expected, "rigid: {spread}");
    }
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
        let mut sim = settled_rod(&c, n);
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
    // The message of the configuration with these overrides, which must be refused.
    let refusal = |sets: &[&str]| {
        let mut bad = c.clone();
        for set in sets {
            bad = bad.with_override(set).unwrap();
        }
        bad.validate().unwrap_err().to_string()
    };
    let e = refusal(&["cell.sphere_mass=1e-6"]);
    assert!(
        e.contains("cell.sphere_mass") && e.contains("no mass"),
        "{e}"
    );
    let e = refusal(&["cell_friction.scheme=\"coulomb\""]);
    assert!(e.contains("cell_friction.scheme"), "{e}");
    assert!(e.contains("dissipation potential"), "{e}");
    let e = refusal(&["surface_friction.scheme=\"explicit\""]);
    assert!(e.contains("surface_friction.scheme"), "{e}");
    // The horizontal drag acts on the horizontal velocity: refused with friction against the
    // full one, and negative.
    let e = refusal(&[
        "dynamics.horizontal_drag=0.01",
        "surface_friction.direction=\"full\"",
    ]);
    assert!(
        e.contains("dynamics.horizontal_drag") && e.contains("direction = full"),
        "{e}"
    );
    let e = refusal(&["dynamics.horizontal_drag=-0.01"]);
    assert!(e.contains("[0, 100]"), "{e}");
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
    for mode in [JumpDrag::Global, JumpDrag::Local] {
        let mut c = Preset::Overdamped.config();
        c.agarose.concentration = 1.5;
        c.dynamics.jump_drag = mode;
        // The first jump substeps come after 12 cells.
        c.run.max_cells = match mode {
            JumpDrag::Global => 12,
            JumpDrag::Local => 20,
        };
        same_on_any_thread_count(&c);
    }
}

fn same_on_any_thread_count(c: &Config) {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut sim = Simulation::new(c.clone()).unwrap();
            // Small loops go parallel too (the cells' blocks shared out in groups of a few).
            sim.set_execution(microcolony::parallel::Execution {
                serial_below: 0,
                chunk: 8,
                ..Default::default()
            });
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
/// With either jump drag (decision 0028).
#[test]
fn jumps_after_a_division_keep_the_cells_apart() {
    for mode in [JumpDrag::Global, JumpDrag::Local] {
        jumps_after_a_division(mode);
    }
}

fn jumps_after_a_division(mode: JumpDrag) {
    let mut c = Preset::Overdamped.config();
    c.run.stop_at_invasion = false;
    c.dynamics.jump_drag = mode;
    let a = c.sphere_radius();
    let mut sim = Simulation::new(c).unwrap();
    let mut deepest = 0.0f64;
    let mut shortest = f64::INFINITY;
    while sim.minutes() < 60.0 {
        let before = sim.state.time;
        sim.step();
        if let Some(why) = sim.integrator().solver_failure() {
            panic!("at {:.2} min: {why}", sim.minutes());
        }
        if sim.minutes() > 1.0 {
            shortest = shortest.min(sim.state.time - before);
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
    // Substeps are counted in time and drag: some of the hour, under a drag > 0.
    assert!(
        fs.substep_h > 0.0 && fs.substep_h < sim.state.time && fs.largest_jump_drag > 0.0,
        "{} h of substeps in {} h, largest drag {}",
        fs.substep_h,
        sim.state.time,
        fs.largest_jump_drag
    );
    // A jump whose end was premature goes on at its step: it is not found again by tenfold
    // shorter steps down to dt_min = 2.4e-7 h, where such a cascade ends (after the first
    // minute, whose first step is dt_min). A slide's onset may shorten the step as it speeds
    // up, with plain steps, until it is taken as a jump (here at 48.17 min down to 2.77e-7 h,
    // then substeps at 5.5e-7 h; decisions 0030, 0031), so the check is "never at dt_min".
    // With the local drag the undragged cells may follow a fast slide's onset with plain
    // steps down to dt_min, where it is taken as a jump: the step bound doing its work, not a
    // jump found again, so the check is the global drag's (decision 0028).
    eprintln!(
        "{mode:?}: shortest step {shortest:.3e} h, {} jumps",
        fs.jumps
    );
    if mode == JumpDrag::Global {
        let dt_min = sim.config.dynamics.dt_min;
        assert!(
            shortest > 1.01 * dt_min,
            "a step of {shortest:.3e} h (dt_min {dt_min:.3e} h)"
        );
    }
    // Every retried step's solve took at least one Newton iteration, and they are counted.
    assert!(fs.rejected_steps > 0, "no step retried in the window");
    assert!(
        fs.discarded_sweeps >= fs.rejected_steps,
        "{} discarded Newton iterations for {} retried steps",
        fs.discarded_sweeps,
        fs.rejected_steps
    );
    // Every Newton iteration evaluates Φ at least once, and the line search's trials add to it.
    assert!(
        fs.evaluations > fs.sweeps + fs.discarded_sweeps,
        "{} evaluations of Φ for {} Newton iterations",
        fs.evaluations,
        fs.sweeps + fs.discarded_sweeps
    );
}

/// A static overdamped rod stepped at a fixed `dt`, its solves converged far below the
/// effects measured (the oracles test the scheme, not the default tolerances), on the
/// capped viscous surface law: a uniform drag γ on every sphere below its cap.
fn fixed_step(dt: f64) -> Config {
    let mut c = static_overdamped(FrictionScheme::Regularized);
    c.dynamics.dt_min = dt;
    c.dynamics.dt_max = dt;
    c.dynamics.friction_tolerance = 1e-7;
    c.dynamics.friction_relative_tolerance = 1e-10;
    c.dynamics.position_tolerance = 1e-12;
    c
}

/// A rod of `n` spheres along x on the glass, settled under the agarose load.
fn settled_rod(c: &Config, n: usize) -> Simulation {
    let s0 = rest_spacing(c, n);
    let rod = straight(DVec3::new(0.0, 0.0, c.sphere_radius()), DVec3::X, n, s0);
    let mut sim = sim_with_cells(c.clone(), &[rod], DVec3::ZERO);
    for _ in 0..20 {
        sim.step();
    }
    assert_eq!(sim.state.spheres(), n, "the rod kept its spheres");
    sim
}

/// The displacement `u` (one per sphere) projected on the mode `phi`.
fn amplitude(u: &[f64], phi: &[f64]) -> f64 {
    let dot: f64 = u.iter().zip(phi).map(|(a, b)| a * b).sum();
    dot / phi.iter().map(|b| b * b).sum::<f64>()
}

/// An overdamped chain's modes decay at their analytic rates. With a uniform drag γ, the
/// stretching modes of a free chain of N spheres, cos(πk(j + ½)/N), relax at
/// λ_k = 2·k_s·(1 − cos(πk/N))/γ; the bending modes of a 4-sphere chain (turning angle
/// θ_j ≈ (y_{j+1} − 2y_j + y_{j−1})/b, energy κθ²/2 per joint), (1, −1, −1, 1) and
/// (1, −3, 3, −1), at 2κ/(γb²) and 10κ/(γb²). Backward Euler at a fixed step multiplies a
/// mode by 1/(1 + λ·dt) per step: checked to 10⁻³ after 12 steps, the mode's shape kept.
#[test]
fn an_overdamped_chain_relaxes_at_its_analytic_mode_rates() {
    let dt = 1e-4;
    let eps = 1e-3;
    let check = |sim: &mut Simulation, lambda: f64, phi: &[f64], along_y: bool, what: &str| {
        let x0: Vec<f64> = if along_y {
            sim.state.y.clone()
        } else {
            sim.state.x.clone()
        };
        for (j, p) in phi.iter().enumerate() {
            if along_y {
                sim.state.y[j] += eps * p;
            } else {
                sim.state.x[j] += eps * p;
            }
        }
        let steps = 12;
        for _ in 0..steps {
            sim.step();
        }
        let now = if along_y { &sim.state.y } else { &sim.state.x };
        let u: Vec<f64> = now.iter().zip(&x0).map(|(a, b)| a - b).collect();
        let got = amplitude(&u, phi);
        let expected = eps * (1.0 + lambda * dt).powi(-steps);
        assert!(
            (got - expected).abs() < 1e-3 * expected,
            "{what}: amplitude {got:.6e}, backward Euler at λ = {lambda:.1} /h gives {expected:.6e}"
        );
        let off = u
            .iter()
            .zip(phi)
            .map(|(a, p)| (a - got * p).abs())
            .fold(0.0, f64::max);
        assert!(
            off < 1e-6 * eps,
            "{what}: the shape changed by {off:.3e} µm"
        );
    };
    let c = fixed_step(dt);
    let gamma = c.surface_friction.drag;
    let n = 8;
    for k in [1, 3] {
        let mut sim = settled_rod(&c, n);
        let ks = sim.cell_loads()[0].bond_stiffness;
        let nf = n as f64;
        let kf = k as f64;
        let lambda = 2.0 * ks * (1.0 - (std::f64::consts::PI * kf / nf).cos()) / gamma;
        let phi: Vec<f64> = (0..n)
            .map(|j| (std::f64::consts::PI * kf * (j as f64 + 0.5) / nf).cos())
            .collect();
        check(
            &mut sim,
            lambda,
            &phi,
            false,
            &format!("stretching mode {k}"),
        );
    }
    let mut c = c;
    c.cell.spheres_at_birth = 4;
    for (share, phi) in [
        (2.0, [1.0, -1.0, -1.0, 1.0]),
        (10.0, [1.0, -3.0, 3.0, -1.0]),
    ] {
        let mut sim = settled_rod(&c, 4);
        let cl = sim.cell_loads()[0];
        let b = sim.state.x[1] - sim.state.x[0];
        let lambda = share * cl.bending_stiffness / (gamma * b * b);
        check(
            &mut sim,
            lambda,
            &phi,
            true,
            &format!("bending mode {phi:?}"),
        );
    }
}

/// Three-point bending of a free rod, the cantilever of the massless scheme: loads F at the
/// middle sphere and −F/2 at each end, across the rod in the plane, bend it to the static
/// answer of the discrete beam (joint angle θ_j = M_j/κ with the moment M_j = (F/2)·b·j from
/// the nearer end; by symmetry each half is a cantilever clamped at the middle), within 0.1 %.
/// The friction sets only how fast it gets there.
#[test]
fn a_free_rod_bent_at_three_points_reaches_the_static_deflection() {
    let c = fixed_step(0.01);
    let n = 13;
    let m = n / 2;
    let mut sim = settled_rod(&c, n);
    let kappa = sim.cell_loads()[0].bending_stiffness;
    let b = sim.state.x[1] - sim.state.x[0];
    let f = 0.2;
    sim.external_mut()[0] = [0.0, -0.5 * f, 0.0];
    sim.external_mut()[n - 1] = [0.0, -0.5 * f, 0.0];
    sim.external_mut()[m] = [0.0, f, 0.0];
    let bow = |sim: &Simulation| sim.state.y[m] - 0.5 * (sim.state.y[0] + sim.state.y[n - 1]);
    let start = bow(&sim);
    for _ in 0..60 {
        sim.step();
    }
    let got = bow(&sim) - start;
    // Slopes from the middle out: ±θ_m/2 on the two middle bonds, each joint adding its angle.
    let theta = |j: usize| 0.5 * f * b * j as f64 / kappa;
    let mut slope = 0.5 * theta(m);
    let mut expected = 0.0;
    for j in (0..m).rev() {
        expected += b * slope;
        slope += theta(j);
    }
    assert!(
        (got - expected).abs() < 1e-3 * expected,
        "deflection {got:.5e} µm, the discrete beam's {expected:.5e} µm"
    );
    // Continuum check of the formula itself: F·L³/(48·E_b·I), E_b·I = κ·b.
    let l = (n - 1) as f64 * b;
    let continuum = f * l.powi(3) / (48.0 * kappa * b);
    assert!((expected - continuum).abs() < 0.02 * continuum);
}

/// Euler buckling: a free rod of N bonds compressed by end loads ±P (a pinned–pinned column:
/// the moment at a section is P times its distance from the line of the loads) with a small
/// half-sine imperfection. Its bow decays below P_c = (4κ/b)·sin²(π/2N) (b the compressed
/// bond length) and grows above; the rate, measured per step, is interpolated to zero at
/// two loads and must cross within 1 % of P_c.
#[test]
fn a_compressed_free_rod_buckles_at_the_euler_load() {
    let dt = 0.005;
    let c = fixed_step(dt);
    let n = 13;
    let bonds = (n - 1) as f64;
    let m = n / 2;
    let rate = |share: f64| -> (f64, f64) {
        let mut sim = settled_rod(&c, n);
        let cl = sim.cell_loads()[0];
        let (kappa, ks, s0) = (cl.bending_stiffness, cl.bond_stiffness, cl.rest_spacing);
        // P_c at the bond length the load itself compresses: P = (4κ/(s₀ − P/k_s))·sin².
        let sin2 = (std::f64::consts::PI / (2.0 * bonds)).sin().powi(2);
        let mut p_crit = 4.0 * kappa / s0 * sin2;
        for _ in 0..50 {
            p_crit = 4.0 * kappa / (s0 - p_crit / ks) * sin2;
        }
        let p = share * p_crit;
        for j in 0..n {
            sim.state.y[j] += 1e-3 * (std::f64::consts::PI * j as f64 / bonds).sin();
        }
        sim.external_mut()[0] = [p, 0.0, 0.0];
        sim.external_mut()[n - 1] = [-p, 0.0, 0.0];
        let bow = |sim: &Simulation| sim.state.y[m] - 0.5 * (sim.state.y[0] + sim.state.y[n - 1]);
        let mut last = bow(&sim);
        let mut lambda = 0.0;
        // Until the faster modes have decayed, while the bow is small (above P_c it grows to
        // the elastica's, and the free rod then turns: dead loads).
        for _ in 0..40 {
            sim.step();
            let now = bow(&sim);
            // Backward Euler: A_{k+1} = A_k/(1 + λ·dt).
            lambda = (last / now - 1.0) / dt;
            last = now;
            if now.abs() > 1e-2 {
                break;
            }
        }
        (lambda, p_crit)
    };
    let (below, p_crit) = rate(0.9);
    let (above, _) = rate(1.1);
    assert!(below > 0.0, "the bow decays below P_c: rate {below:.3} /h");
    assert!(above < 0.0, "the bow grows above P_c: rate {above:.3} /h");
    let crossing = 0.9 + 0.2 * below / (below - above);
    assert!(
        (crossing - 1.0).abs() < 0.01,
        "the rate crosses zero at {crossing:.4}·P_c (P_c = {p_crit:.3} nN)"
    );
}

/// The many-body hold (the audit's creeping stick, decision 0012): sphere P of a two-sphere
/// cell on the glass touched by n = 1…4 other cells (their contact spheres on the diagonals,
/// so that they touch P alone), each pressed onto P by F₀ and pulled across its contact by
/// τ = ½·μ_cc·F₀ (P by the opposite sum). Below its threshold the regularized law is viscous,
/// μ_cc·F₀/v_cc, so every contact creeps at τ·v_cc/(μ_cc·F₀) = v_cc/2 whatever n, with a
/// surface drag far below the contacts' (the glass only fixes the colony's place).
#[test]
fn a_sphere_with_n_contacts_creeps_at_the_rate_of_one() {
    let mut c = static_overdamped(FrictionScheme::Regularized);
    c.dynamics.friction_tolerance = 1e-4;
    c.dynamics.friction_relative_tolerance = 1e-6;
    c.cell.spheres_at_birth = 2;
    c.surface_friction.drag = 1e-3;
    let v_cc = c.cell_friction.creep_speed;
    let a = c.sphere_radius();
    let s0 = rest_spacing(&c, 2);
    let overlap = 0.1;
    let r = 2.0 * a - overlap;
    let p = DVec3::new(0.0, 0.0, a);
    let f0 = microcolony::laws::hertz::force(
        microcolony::laws::hertz::contact_modulus(c.cell.youngs_modulus_kpa, c.cell.poisson_ratio),
        0.5 * a,
        overlap,
    );
    let tau = 0.5 * c.cell_friction.mu * f0;
    let diagonals: Vec<DVec3> = [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)]
        .iter()
        .map(|&(x, y)| DVec3::new(x, y, 0.0).normalize())
        .collect();
    let mut creep = Vec::new();
    for n in 1..=4 {
        let dirs = &diagonals[..n];
        let mut cells = vec![vec![p, p - DVec3::X * s0]];
        for &e in dirs {
            cells.push(vec![p + e * r, p + e * (r + s0)]);
        }
        let mut sim = sim_with_cells(c.clone(), &cells, DVec3::ZERO);
        let load = |sim: &mut Simulation, tau: f64| {
            let mut on_p = DVec3::ZERO;
            for (k, &e) in dirs.iter().enumerate() {
                let f = -f0 * e + tau * DVec3::Z.cross(e);
                sim.external_mut()[2 * (k + 1)] = f.to_array();
                on_p -= f;
            }
            sim.external_mut()[0] = on_p.to_array();
        };
        let across = |sim: &Simulation, k: usize| {
            let t = DVec3::Z.cross(dirs[k]);
            (sim.state.position(2 * (k + 1)) - sim.state.position(0)).dot(t)
        };
        // Settled under the normal loads first (the glass, the agarose load), then pulled
        // for a window short enough that the contacts keep their normals (the loads are
        // dead: a turned normal would add a tangential share of F₀).
        load(&mut sim, 0.0);
        for _ in 0..30 {
            sim.step();
        }
        load(&mut sim, tau);
        sim.config.dynamics.dt_max = 1e-4;
        let start: Vec<f64> = (0..n).map(|k| across(&sim, k)).collect();
        let t0 = sim.state.time;
        for _ in 0..40 {
            sim.step();
        }
        let t = sim.state.time - t0;
        for (k, s) in start.iter().enumerate() {
            let v = (across(&sim, k) - s) / t;
            creep.push(v);
            assert!(
                (v - 0.5 * v_cc).abs() < 1e-2 * 0.5 * v_cc,
                "n = {n}, contact {k}: creeps at {v:.5} µm/h, the law's v_cc/2 = {:.5}",
                0.5 * v_cc
            );
        }
    }
    let spread = creep.iter().cloned().fold(f64::MIN, f64::max)
        - creep.iter().cloned().fold(f64::MAX, f64::min);
    assert!(spread < 1e-3 * v_cc, "the creep depends on n: {creep:?}");
}

/// Backward Euler converges in the step, at first order: a growing 16-cell colony on the
/// Stokes surface law stepped over 2.8 minutes at fixed steps 2⁻⁹ … 2⁻¹² h ends nearer and
/// nearer to the run at 2⁻¹⁶ h (cells compared by id at their two end spheres): the mean
/// error must fall ≥ 1.6× at every halving and ≥ 5× over the eight-fold range (measured
/// 0.0023, 0.0012, 0.00068, 0.00032 µm). The smooth law, because the capped one's slides are
/// rate-independent and the path a slide takes depends on the step: on the preset's laws the
/// errors are 0.0089, 0.0032, 0.0028, 0.0025 µm, a floor set by the slides (the solver
/// tolerances ÷100 leave it), which the M9 statistics at several step bounds test instead.
/// It catches a stale colony geometry (with `geometry_max_age = 1` h the errors are 0.045,
/// 0.045, 0.020, 0.0074 µm: decision 0025). The growth drive read at the start of the step made
/// the errors 4× larger but still first order (decision 0031): the growing-rod test below
/// catches that.
#[test]
fn an_overdamped_colony_converges_in_the_step() {
    let mut c = Preset::Overdamped.config();
    c.run.max_cells = 16;
    c.run.stop_at_invasion = false;
    // The whole step within the neighbour list's reach at the coarsest step.
    c.dynamics.neighbour_skin = 1.0;
    // Smooth dynamics: the capped surface law's slides are rate-independent, and the path a
    // slide takes depends on the step (a floor of ~0.0025 µm here below 2⁻¹⁰ h).
    c.surface_friction.scheme = FrictionScheme::Stokes;
    let mut sim = Simulation::new(c).unwrap();
    let out = sim.run(&mut ());
    assert_eq!(
        sim.state.cells(),
        16,
        "{:?} at {} min",
        out.stop,
        sim.minutes()
    );
    // Past the daughters' relaxation after the division.
    let t16 = sim.minutes();
    while sim.minutes() < t16 + 5.0 {
        sim.step();
    }
    let start = sim.snapshot();
    // 24 of the coarsest steps: every run ends at the same time.
    let window = 24.0 * 2f64.powi(-9);
    let end = |dt: f64| {
        let mut s = start.clone();
        s.config.dynamics.dt_min = dt;
        s.config.dynamics.dt_max = dt;
        let mut sim = Simulation::restore(s).unwrap();
        let rejected = sim.integrator().friction_stats().rejected_steps;
        for _ in 0..(window / dt) as usize {
            sim.step();
            assert!(sim.integrator().solver_failure().is_none());
        }
        assert_eq!(sim.integrator().friction_stats().rejected_steps, rejected);
        sim.state
    };
    let reference = end(2f64.powi(-16));
    let errors: Vec<f64> = (9..=12)
        .map(|k| {
            let s = end(2f64.powi(-k));
            // Cell by cell (by id: events may reorder the cells), at its two ends (a coarse
            // step may not yet have taken a sphere insertion that the reference has).
            let mut sum = 0.0;
            for c in 0..s.cells() {
                let r = reference
                    .id
                    .iter()
                    .position(|&id| id == s.id[c])
                    .expect("the same cells");
                let (a, b) = (s.range(c), reference.range(r));
                sum += (s.position(a.start) - reference.position(b.start)).length();
                sum += (s.position(a.end - 1) - reference.position(b.end - 1)).length();
            }
            sum / (2 * s.cells()) as f64
        })
        .collect();
    for w in errors.windows(2) {
        assert!(
            w[0] > 1.6 * w[1],
            "halving the step: mean errors {errors:?} µm"
        );
    }
    assert!(errors[0] > 5.0 * errors[3], "mean errors {errors:?} µm");
}

/// The deepest overlap between two rods of 8 spheres lying side by side on the glass, just
/// touching, after every sphere of the first is pushed toward the second by (1 + `excess`)
/// times its own friction cap k·N for 0.3 min (settled for 0.6 min first): its peak and its
/// value at the end (µm).
fn pushed_rods(c: &Config, excess: f64) -> (f64, f64) {
    let n = 8;
    let (a, s0) = (c.sphere_radius(), rest_spacing(c, n));
    let rods = [-a, a].map(|y| straight(DVec3::new(0.0, y, a), DVec3::X, n, s0));
    let mut sim = sim_with_cells(c.clone(), &rods, DVec3::ZERO);
    while sim.minutes() < 0.6 {
        sim.step();
    }
    sim.compute_forces();
    let caps: Vec<f64> = sim.friction_cap().to_vec();
    for (i, cap) in caps.iter().enumerate().take(n) {
        sim.external_mut()[i] = [0.0, (1.0 + excess) * cap, 0.0];
    }
    let overlap = |s: &Simulation| {
        let st = &s.state;
        (0..n)
            .flat_map(|i| (n..2 * n).map(move |j| (i, j)))
            .map(|(i, j)| 2.0 * a - (st.position(i) - st.position(j)).length())
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let (t0, mut peak) = (sim.minutes(), f64::NEG_INFINITY);
    while sim.minutes() < t0 + 0.3 {
        sim.step();
        peak = peak.max(overlap(&sim));
    }
    (peak, overlap(&sim))
}

/// The pushed rods' configuration: the preset's laws, growth noise off, no radial edge load
/// (a lone pair is peripheral, so the push alone moves it) and no cell–cell friction (the
/// contact is Hertz alone).
fn pushed_base() -> Config {
    let mut c = Preset::Overdamped.config();
    c.cell.growth_noise = 0.0;
    c.agarose.radial_multiplier = 0.0;
    c.cell_friction.mu = 0.0;
    c
}

/// [`pushed_rods`] in the inertial scheme at the mass `m` and the step 2^-`k` h, printed.
fn pushed_rods_inertial(base: &Config, m: f64, k: i32) -> (f64, f64) {
    let mut c = base.clone();
    c.dynamics.scheme = Scheme::Inertial;
    c.cell.sphere_mass = m;
    c.dynamics.dt = 2f64.powi(-k);
    let (peak, end) = pushed_rods(&c, 0.5);
    eprintln!("inertial m = {m:.3e}, dt = 2^-{k} h: peak {peak:.5e} µm, final {end:.5e} µm");
    (peak, end)
}

/// The m → 0 limits of the two schemes differ where a sphere slides on its Coulomb plateau.
/// Rod A pushed onto rod B by 1.5× its caps slides until B's Hertz contacts hold the excess.
/// Massless, it stops at that overlap: the peak is the final overlap, at any step. With a mass,
/// A arrives with the kinetic energy the excess gave it, which the constant Coulomb force does
/// not take back, and presses deeper first; the slide's time scales with √m and its path does
/// not, so the overshoot does not vanish as m → 0 (it grows toward its limit as B has less time
/// to give way). The settled overlaps agree. (At 1.2× the caps A falls below its law's
/// threshold speed at once, the viscous part damps the motion, and no scheme overshoots.)
/// Prints the table of `docs/results/overdamped-2026-12-24.md` (fourth session) with
/// `-- --nocapture`.
#[test]
fn a_slide_overshoots_in_the_massless_limit_of_inertia_only() {
    let base = pushed_base();
    let mut balance = Vec::new();
    for dt in [2f64.powi(-16), 2f64.powi(-20)] {
        let mut c = base.clone();
        c.dynamics.dt_min = dt;
        c.dynamics.dt_max = dt;
        let (peak, end) = pushed_rods(&c, 0.5);
        eprintln!("overdamped dt = {dt:.3e} h: peak {peak:.4e} µm, final {end:.4e} µm");
        assert!(
            peak - end < 1e-3 * end,
            "a massless overshoot: {peak} against {end}"
        );
        balance.push(end);
    }
    assert!(
        (balance[0] - balance[1]).abs() < 1e-3 * balance[0],
        "{balance:?}"
    );
    let mut peaks = Vec::new();
    for (m, k) in [(4e-6, 18), (1e-6, 19), (2.5e-7, 20), (6.25e-8, 21)] {
        let (peak, end) = pushed_rods_inertial(&base, m, k);
        assert!(
            (end - balance[0]).abs() < 1e-3 * balance[0],
            "settled at {end}"
        );
        peaks.push(peak);
    }
    for w in peaks.windows(2) {
        assert!(w[1] >= w[0], "the overshoot shrank with m: {peaks:?}");
    }
    assert!(
        peaks[1] > 1.25 * balance[0],
        "an overshoot of {:.3} of the balance overlap at m = 1e-6",
        peaks[1] / balance[0]
    );
}

/// With the horizontal drag η (`dynamics.horizontal_drag`) the two m → 0 limits are one. The
/// rod of the test above, pushed by 1.5× its caps, slides on its Coulomb plateau at its excess
/// force over η into the Hertz contacts, which stop it: a spring of stiffness k with the drag η
/// and the mass m, overdamped (no overshoot) once m < η²/(4k). So the inertial peak falls to
/// the massless one as m → 0 at fixed η, where without η it does not (test above); the smaller
/// η, the smaller the m it needs (η = 10⁻³ still overshoots by 11 % at m = 6.25·10⁻⁸). The
/// massless rod does not overshoot, and with η as without it the rods settle at one balance.
/// Prints its table (`docs/results/overdamped-2026-12-24.md`, fifth session) with
/// `-- --nocapture`.
#[test]
fn with_a_horizontal_drag_the_inertial_slide_converges_to_the_massless_one() {
    let mut base = pushed_base();
    base.dynamics.horizontal_drag = 0.003;
    let mut c = base.clone();
    let dt = 2f64.powi(-18);
    (c.dynamics.dt_min, c.dynamics.dt_max) = (dt, dt);
    let (reference, end) = pushed_rods(&c, 0.5);
    eprintln!("overdamped, dt = 2^-18 h: peak {reference:.5e} µm, final {end:.5e} µm");
    assert!(
        reference - end < 1e-4 * end,
        "a massless overshoot: {reference} against {end}"
    );
    let mut over = Vec::new();
    for (m, k) in [(4e-6, 18), (1e-6, 19), (2.5e-7, 20), (6.25e-8, 21)] {
        let (peak, settled) = pushed_rods_inertial(&base, m, k);
        assert!(
            (settled - end).abs() < 1e-4 * end,
            "settled at {settled}, the massless rod at {end}"
        );
        over.push((peak - reference) / reference);
    }
    assert!(over[0] > 0.1, "no overshoot at m = 4e-6: {over:?}");
    for w in over.windows(2) {
        assert!(w[1] < w[0], "the overshoot did not fall with m: {over:?}");
    }
    assert!(
        over[3].abs() < 1e-4,
        "the limit is not the massless peak: {over:?}"
    );
}

/// A quasi-static jump's substeps (decision 0028) slow only what jumps when the jump drag is
/// local. Rod A, 0.6 µm from rod B, is pushed toward it by 1.5× its caps: it slides with no
/// finite massless speed until B's contacts hold it, a jump beyond the neighbour list's reach,
/// taken in substeps (B is dragged too once A pushes it). Rod C, 20 µm away, is pulled along x
/// by a tenth of its caps on the capped viscous law: massless, it moves at Σ F/(n·γ) whatever
/// happens elsewhere. With the local drag it keeps that speed through A's substeps (the first
/// substep, whose jump showed in an unconverged solve, is solved again with the cells its
/// result shows jumping); with the global drag the jump's drag slows it.
#[test]
fn a_local_jump_drag_leaves_a_sliding_rod_at_its_own_speed() {
    let n = 8;
    for mode in [JumpDrag::Local, JumpDrag::Global] {
        let mut c = pushed_base();
        c.dynamics.jump_drag = mode;
        // A short reach, so that the substeps' drag is large: at the preset's skin (0.8) the
        // global drag slows C by only 2 % here.
        c.dynamics.neighbour_skin = 0.2;
        let gamma = c.surface_friction.drag;
        let (a, s0) = (c.sphere_radius(), rest_spacing(&c, n));
        let rods = [-a - 0.6, a, 20.0].map(|y| straight(DVec3::new(0.0, y, a), DVec3::X, n, s0));
        let mut sim = sim_with_cells(c, &rods, DVec3::ZERO);
        while sim.minutes() < 0.6 {
            sim.step();
        }
        sim.compute_forces();
        let caps: Vec<f64> = sim.friction_cap().to_vec();
        for i in 0..n {
            sim.external_mut()[i] = [0.0, 1.5 * caps[i], 0.0];
            sim.external_mut()[2 * n + i] = [0.1 * caps[2 * n + i], 0.0, 0.0];
        }
        let expected = caps[2 * n..].iter().map(|k| 0.1 * k).sum::<f64>() / (n as f64 * gamma);
        let (x0, y0) = (sim.state.x[2 * n..].to_vec(), sim.state.y[0]);
        let (t0, h0) = (sim.state.time, sim.integrator().friction_stats().substep_h);
        while sim.minutes() < 0.9 {
            sim.step();
            if let Some(why) = sim.integrator().solver_failure() {
                panic!("{mode:?}: {why}");
            }
        }
        let t = sim.state.time - t0;
        let substeps = sim.integrator().friction_stats().substep_h - h0;
        let v = (0..n)
            .map(|i| (sim.state.x[2 * n + i] - x0[i]) / t)
            .sum::<f64>()
            / n as f64;
        eprintln!(
            "{mode:?}: C at {v:.5} µm/h against {expected:.5}; {substeps:.3e} of {t:.3e} h in substeps; A moved {:.3} µm",
            sim.state.y[0] - y0
        );
        assert!(
            substeps > 0.5 * t,
            "{mode:?}: {substeps} h of substeps in {t} h"
        );
        assert!(sim.state.y[0] - y0 > 0.5, "{mode:?}: A did not jump");
        match mode {
            JumpDrag::Local => assert!(
                (v - expected).abs() < 1e-4 * expected,
                "C slowed by another rod's jump: {v} µm/h against {expected}"
            ),
            JumpDrag::Global => assert!(
                v < 0.95 * expected,
                "the global drag no longer slows C: {v} µm/h against {expected}"
            ),
        }
    }
}

/// Backward Euler balances the forces at the end of its step, the growing rest length's
/// too (decision 0031): a lone rod growing at r on the capped viscous law stretches behind
/// its rest length by a lag that its drag and stiffness set, not by the step. Stepped at 2⁻⁹
/// and 2⁻¹² h over the same 2⁻⁶ h from the same settled state, its end-to-end length agrees to
/// a thousandth of one coarse step's growth r·2⁻⁹ (0.02 µm; 10⁻⁷ of it, measured). Reading the
/// rest length at the start of the step, it lagged by one step's growth more: the two were
/// 0.874·r·2⁻⁹ apart (r·(2⁻⁹ − 2⁻¹²) expected).
#[test]
fn a_growing_rod_lags_its_rest_length_by_its_drag_not_by_the_step() {
    let n = 8;
    let mut settled = settled_rod(&fixed_step(2f64.powi(-12)), n).snapshot();
    let rate = settled.config.cell.birth_length / (settled.config.cell.doubling_time_min / 60.0);
    settled.state.growth_rate[0] = rate;
    let coarse = 2f64.powi(-9);
    let length = |dt: f64| {
        let mut s = settled.clone();
        s.config.dynamics.dt_min = dt;
        s.config.dynamics.dt_max = dt;
        let mut sim = Simulation::restore(s).unwrap();
        for _ in 0..(8.0 * coarse / dt).round() as usize {
            sim.step();
            assert!(sim.integrator().solver_failure().is_none());
        }
        assert_eq!(sim.state.spheres(), n, "no sphere inserted in the window");
        (sim.state.position(n - 1) - sim.state.position(0)).length()
    };
    let (l1, l2) = (length(coarse), length(coarse / 8.0));
    let growth = rate * coarse;
    assert!(
        (l1 - l2).abs() < 1e-3 * growth,
        "end-to-end {l1} µm at 2^-9 h against {l2} µm at 2^-12 h: {:.3} of a step's growth",
        (l1 - l2).abs() / growth
    );
}
