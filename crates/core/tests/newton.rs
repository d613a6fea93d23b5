//! Newton's third law: with no glass and no agarose, internal and contact forces of random
//! configurations sum to zero; a step without surface friction conserves horizontal momentum.

mod common;
use common::*;
use glam::DVec3;
use microcolony::laws::bending::Bending;
use microcolony::laws::hertz::Hertz;
use microcolony::laws::stretching::Stretching;
use microcolony::laws::ForceTerm;
use proptest::prelude::*;

fn random_cells(seeds: &[(f64, f64, f64, f64)], jitter: &[f64]) -> Vec<Vec<DVec3>> {
    let c = static_config();
    let n = 9;
    let s0 = rest_spacing(&c, n);
    seeds
        .iter()
        .enumerate()
        .map(|(k, &(x, y, theta, bend))| {
            let dir = DVec3::new(theta.cos(), theta.sin(), 0.0);
            straight(DVec3::new(x, y, 5.0), dir, n, s0)
                .into_iter()
                .enumerate()
                .map(|(j, p)| {
                    let t = jitter[(k * n + j) % jitter.len()];
                    p + DVec3::new(
                        0.1 * t,
                        bend * (j as f64 - 4.0).powi(2) * 0.01,
                        0.2 * t * bend,
                    )
                })
                .collect()
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]
    #[test]
    fn internal_and_contact_forces_sum_to_zero(
        seeds in prop::collection::vec((-3.0f64..3.0, -3.0f64..3.0, 0.0f64..6.3, -1.0f64..1.0), 2..12),
        jitter in prop::collection::vec(-1.0f64..1.0, 1..50),
    ) {
        let cells = random_cells(&seeds, &jitter);
        let mut sim = sim_with_cells(static_config(), &cells, DVec3::ZERO);
        sim.compute_forces();
        let ctx = sim.context();
        let mut total = DVec3::ZERO;
        let mut scale: f64 = 0.0;
        for i in 0..sim.state.spheres() {
            let f = Stretching.on_sphere(i, &ctx) + Bending.on_sphere(i, &ctx) + Hertz.on_sphere(i, &ctx);
            total += f;
            scale = scale.max(f.length());
        }
        prop_assert!(total.length() <= 1e-9 * scale.max(1.0), "net force {total:?} (largest {scale})");
    }

    #[test]
    fn step_conserves_horizontal_momentum_without_surface_friction(
        seeds in prop::collection::vec((-3.0f64..3.0, -3.0f64..3.0, 0.0f64..6.3, -1.0f64..1.0), 2..8),
        jitter in prop::collection::vec(-1.0f64..1.0, 1..50),
        v in (-50.0f64..50.0, -50.0f64..50.0),
    ) {
        let mut c = static_config();
        c.surface_friction.k0 = 0.0;
        c.agarose.radial_multiplier = 0.0;
        let cells = random_cells(&seeds, &jitter);
        let mut sim = sim_with_cells(c, &cells, DVec3::new(v.0, v.1, 0.0));
        // Give every sphere its own velocity so that cell–cell friction has work to do.
        for i in 0..sim.state.spheres() {
            sim.state.vx[i] += 10.0 * jitter[i % jitter.len()];
            sim.state.vy[i] -= 7.0 * jitter[(i + 3) % jitter.len()];
        }
        let p0 = (sim.state.vx.iter().sum::<f64>(), sim.state.vy.iter().sum::<f64>());
        let vmax = sim.state.vx.iter().chain(&sim.state.vy).fold(0.0f64, |m, v| m.max(v.abs()));
        for _ in 0..50 {
            sim.step();
        }
        let p1 = (sim.state.vx.iter().sum::<f64>(), sim.state.vy.iter().sum::<f64>());
        let n = sim.state.spheres() as f64;
        prop_assert!((p1.0 - p0.0).abs() < 1e-6 * n * vmax.max(1.0), "x momentum {} → {}", p0.0, p1.0);
        prop_assert!((p1.1 - p0.1).abs() < 1e-6 * n * vmax.max(1.0), "y momentum {} → {}", p0.1, p1.1);
    }
}
