//! Decision 0013: the time-step guard's bending estimate is what keeps colonies from
//! exploding at divisions. A compressed mother's daughters start compressed (≈ 40 % at
//! 2.5 % agarose with 4 cells and no small-colony radius), which speeds their zig-zag bending
//! mode up by 1/(1 − ε): at dt = 2^-17 h and m = 1e-6 that mode passes symplectic Euler's
//! limit ω·dt = 2 and the colony explodes at its third division (seed 1: the run stops as a
//! numerical failure at 61 min); the guard refuses that dt, and at the defaults the same
//! colony grows on.

use microcolony::{Config, Simulation, StopReason};

fn grow(dt: f64, guard: f64) -> (StopReason, usize) {
    let mut c = Config::default();
    c.cell.sphere_mass = 1e-6;
    c.colony.min_radius = 0.0;
    c.dynamics.dt = dt;
    c.dynamics.guard_compression = guard;
    c.run.max_minutes = 75.0;
    let mut sim = Simulation::new(c).expect("valid");
    let out = sim.run(&mut ());
    (out.stop, sim.state.cells())
}

#[test]
fn daughters_of_compressed_mothers_explode_where_the_guard_refuses_the_time_step() {
    let coarse = 2f64.powi(-17);
    let mut c = Config::default();
    c.cell.sphere_mass = 1e-6;
    c.dynamics.dt = coarse;
    let e = c.validate().unwrap_err();
    assert_eq!(e.key, "dynamics.dt");
    assert!(e.to_string().contains("compressed by 0.6"), "{e}");
    // Allowed without the compression margin, it explodes; a guarded dt grows on.
    assert_eq!(grow(coarse, 0.0).0, StopReason::NumericalFailure);
    let (stop, cells) = grow(2f64.powi(-19), 0.6);
    assert_eq!(stop, StopReason::MaxMinutes);
    assert!(cells >= 8, "{cells} cells");
}
