//! Ready-made states: the founders a run starts from (M10), and for benchmarks and tests a
//! dense monolayer colony built directly (rows of straight cells in a disk, neighbours just
//! touching), deterministic for a given size.

use crate::config::{Config, Founders};
use crate::growth::GrowthParams;
use crate::state::State;
use glam::DVec3;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// A dense single-layer colony of about `cells` cells of 12 spheres in a disk around the origin,
/// its cells in Z-order of their centres.
pub fn dense_colony(config: &Config, cells: usize) -> State {
    let d = config.cell.diameter;
    let a = 0.5 * d;
    let nb = config.cell.spheres_at_birth as f64;
    let n = 12usize;
    // Rest length in the middle of the 12-sphere range; rest spacing as the model computes it.
    let l = config.cell.birth_length * (1.0 + (n as f64 - nb + 0.5) / nb);
    let s0 = (l - d) / (n - 1) as f64;
    let pitch_x = l + 0.02;
    let pitch_y = 0.98 * d;
    let area = cells as f64 * pitch_x * pitch_y;
    let radius = (area / std::f64::consts::PI).sqrt() * 1.05;
    let mut slots = Vec::new();
    let rows = (radius / pitch_y).ceil() as i64;
    let cols = (radius / pitch_x).ceil() as i64 + 1;
    for iy in -rows..=rows {
        let offset = if iy.rem_euclid(2) == 0 {
            0.0
        } else {
            0.5 * pitch_x
        };
        for ix in -cols..=cols {
            let (x, y) = (ix as f64 * pitch_x + offset, iy as f64 * pitch_y);
            slots.push((x * x + y * y, x, y));
        }
    }
    slots.sort_by(|p, q| {
        p.0.total_cmp(&q.0)
            .then(p.1.total_cmp(&q.1))
            .then(p.2.total_cmp(&q.2))
    });
    let rate = config.cell.birth_length / (config.cell.doubling_time_min / 60.0);
    let mut s = State::default();
    for (k, &(_, x, y)) in slots.iter().take(cells).enumerate() {
        let pts: Vec<DVec3> = (0..n)
            .map(|j| DVec3::new(x + (j as f64 - 0.5 * (n - 1) as f64) * s0, y, a))
            .collect();
        s.push_cell(
            &pts,
            &vec![DVec3::ZERO; n],
            l,
            rate,
            k as u64,
            u64::MAX,
            0,
            0.0,
        );
    }
    s.next_id = cells as u64;
    // In the order a simulation keeps its cells (decision 0009), not ring by ring: a large
    // colony in ring order puts touching cells a whole ring apart in memory.
    let mut sorted = State::default();
    crate::growth::sort_cells_spatially(&s, &mut Vec::new(), &mut Vec::new(), &mut sorted);
    sorted
}

/// The founder cells of M10, along random directions, and where they sit.
pub(crate) fn founders(
    c: &Config,
    growth: &GrowthParams,
    rng: &mut ChaCha8Rng,
) -> (State, Vec<(f64, f64)>) {
    let a = c.sphere_radius();
    let at: Vec<(f64, f64)> = match c.start.founders {
        Founders::One => vec![(0.0, 0.0)],
        Founders::Two => vec![
            (-0.5 * c.start.separation, 0.0),
            (0.5 * c.start.separation, 0.0),
        ],
    };
    let mut state = State::default();
    let nb = c.cell.spheres_at_birth;
    let s0 = (c.cell.birth_length - c.cell.diameter) / (nb - 1) as f64;
    for (k, &(fx, fy)) in at.iter().enumerate() {
        let theta: f64 = rng.gen_range(0.0..std::f64::consts::TAU);
        let dir = DVec3::new(theta.cos(), theta.sin(), 0.0);
        let centre = DVec3::new(fx, fy, a);
        let pts: Vec<DVec3> = (0..nb)
            .map(|j| centre + dir * ((j as f64 - 0.5 * (nb - 1) as f64) * s0))
            .collect();
        let rate = growth.draw_rate(rng);
        let (id, founder) = (k as u64, k as u8);
        let v = vec![DVec3::ZERO; nb];
        state.push_cell(
            &pts,
            &v,
            c.cell.birth_length,
            rate,
            id,
            u64::MAX,
            founder,
            0.0,
        );
    }
    state.next_id = at.len() as u64;
    (state, at)
}

/// Uniform numbers in [−1/2, 1/2) from a xorshift stream, independent of the run's RNG (the
/// tests' jittered colonies).
#[cfg(test)]
pub(crate) fn xorshift(mut seed: u64) -> impl FnMut() -> f64 {
    move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}
