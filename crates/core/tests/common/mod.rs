//! Helpers shared by the integration tests: hand-built states.
#![allow(dead_code)]

use glam::DVec3;
use microcolony::config::Config;
use microcolony::state::State;
use microcolony::Simulation;

/// A straight cell of `n` spheres with spacing `s0`, centred at `c`, along `dir`.
pub fn straight(c: DVec3, dir: DVec3, n: usize, s0: f64) -> Vec<DVec3> {
    (0..n)
        .map(|j| c + dir * ((j as f64 - 0.5 * (n - 1) as f64) * s0))
        .collect()
}

/// A config with growth switched off (rate 0, no noise), so tests see mechanics alone; the
/// literal preset, whose Coulomb stick the friction oracles test.
pub fn static_config() -> Config {
    let mut c = microcolony::Preset::Literal.config();
    c.cell.growth_noise = 0.0;
    // Hand-built cells that are not compressed: the guard's margin for compressed daughters
    // (decision 0013) does not apply, and tests may use the lighter spheres of MODEL.md.
    c.dynamics.guard_compression = 0.0;
    c
}

/// Builds a simulation whose state is the given cells (rest length chosen so that the sphere
/// count matches and no event fires), with zero growth.
pub fn sim_with_cells(config: Config, cells: &[Vec<DVec3>], velocity: DVec3) -> Simulation {
    let mut sim = Simulation::new(config.clone()).unwrap();
    let mut s = State::default();
    for (k, pts) in cells.iter().enumerate() {
        let n = pts.len();
        let lb = config.cell.birth_length;
        // Rest length in the middle of the range that gives n spheres.
        let nb = config.cell.spheres_at_birth as f64;
        let l = lb * (1.0 + ((n as f64 - nb) + 0.5) / nb);
        let v = vec![velocity; n];
        s.push_cell(pts, &v, l, 0.0, k as u64, u64::MAX, 0, 0.0);
    }
    s.next_id = cells.len() as u64;
    sim.set_state(s);
    sim
}

/// Rest spacing of a cell of `n` spheres built by `sim_with_cells`.
pub fn rest_spacing(config: &Config, n: usize) -> f64 {
    let nb = config.cell.spheres_at_birth as f64;
    let l = config.cell.birth_length * (1.0 + ((n as f64 - nb) + 0.5) / nb);
    (l - config.cell.diameter) / (n - 1) as f64
}
