//! Growth (MODEL.md M3): population doubling time, and what insertion and division conserve.

mod common;
use common::*;
use glam::DVec3;
use microcolony::growth::{apply_events, grow, EventScratch, GrowthParams};
use microcolony::laws::bending::Bending;
use microcolony::laws::stretching::Stretching;
use microcolony::laws::ForceTerm;
use microcolony::state::State;
use rand::SeedableRng;

/// Growth alone (no mechanics): the population doubling time fitted to ln(cell count) over
/// 8 generations equals τ within 5 %.
#[test]
fn population_doubling_time_is_tau() {
    let p = GrowthParams {
        resampling: microcolony::config::Resampling::Material,
        birth_length: 3.47,
        diameter: 1.4,
        spheres_at_birth: 8,
        doubling_time: 20.0 / 60.0,
        noise: 0.1,
        distribution: microcolony::config::NoiseDistribution::Gaussian,
    };
    for seed in 0..3u64 {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut s = State::default();
        let pts = straight(DVec3::new(0.0, 0.0, 0.7), DVec3::X, 8, (3.47 - 1.4) / 7.0);
        let rate = p.draw_rate(&mut rng);
        s.push_cell(&pts, &[DVec3::ZERO; 8], 3.47, rate, 0, u64::MAX, 0, 0.0);
        s.next_id = 1;
        let mut scratch = EventScratch::default();
        let dt = 2f64.powi(-12);
        let (mut ts, mut ln_n) = (Vec::new(), Vec::new());
        // Fit over generations 3–11 (8 generations), after the founder's phase has spread.
        while s.cells() < 2048 {
            grow(&mut s, dt);
            s.time += dt;
            apply_events(&mut s, &mut scratch, &p, &mut rng);
            if s.cells() >= 8 {
                ts.push(s.time);
                ln_n.push((s.cells() as f64).ln());
            }
        }
        let n = ts.len() as f64;
        let (mt, my) = (ts.iter().sum::<f64>() / n, ln_n.iter().sum::<f64>() / n);
        let cov: f64 = ts.iter().zip(&ln_n).map(|(t, y)| (t - mt) * (y - my)).sum();
        let var: f64 = ts.iter().map(|t| (t - mt).powi(2)).sum();
        let doubling = std::f64::consts::LN_2 / (cov / var);
        assert!(
            (doubling - p.doubling_time).abs() / p.doubling_time < 0.05,
            "seed {seed}: {} min",
            doubling * 60.0
        );
    }
}

/// Largest internal (stretching + bending) force on any sphere.
fn internal_max(sim: &microcolony::Simulation) -> f64 {
    let ctx = sim.context();
    (0..sim.state.spheres())
        .map(|i| (Stretching.on_sphere(i, &ctx) + Bending.on_sphere(i, &ctx)).length())
        .fold(0.0, f64::max)
}

/// A single cell grown through two divisions in the full model: every insertion keeps the sphere
/// ends, the total rest length and the strain, and neither insertions nor divisions make the
/// internal force jump.
#[test]
fn insertion_and_division_conserve_and_cause_no_force_spike() {
    let mut c = microcolony::Config::default();
    c.run.stop_at_invasion = false;
    let mut sim = microcolony::Simulation::new(c).unwrap();
    let mut history: Vec<f64> = Vec::new();
    let mut worst_insertion: f64 = 0.0;
    let mut worst_division: f64 = 0.0;
    let (mut insertions, mut divisions) = (0, 0);
    while sim.state.cells() < 4 {
        let before: State = sim.state.clone();
        let ev = sim.step();
        sim.compute_forces();
        let now = internal_max(&sim);
        if ev.any() {
            let recent = history.iter().rev().take(200).copied().fold(0.0, f64::max);
            let ratio = now / recent.max(1e-9);
            if ev.divisions > 0 {
                divisions += ev.divisions;
                // The hand-over: daughters on [0, L/2 − a] and [L/2 + a, L] of the mother's
                // centre-line of length L carry the strain (L/2 − a)/(ℓ_b − d) − 1, so their end
                // spheres feel E_b·πa²·|strain|; the force may rise to that, not beyond.
                let cfg = &sim.config;
                let (a, d, lb) = (
                    cfg.sphere_radius(),
                    cfg.cell.diameter,
                    cfg.cell.birth_length,
                );
                let ea = cfg.cell.youngs_modulus_kpa * std::f64::consts::PI * a * a;
                let mut predicted: f64 = 0.0;
                for c in 0..before.cells() {
                    if before.rest_length[c] + before.growth_rate[c] * sim.dt() >= 2.0 * lb {
                        let r = before.range(c);
                        let l: f64 = (r.start..r.end - 1)
                            .map(|i| (before.position(i + 1) - before.position(i)).length())
                            .sum();
                        predicted = predicted.max(ea * ((0.5 * l - a) / (lb - d) - 1.0).abs());
                    }
                }
                let ratio = now / recent.max(predicted).max(1e-9);
                worst_division = worst_division.max(ratio);
                assert_eq!(sim.state.cells(), before.cells() + ev.divisions);
                let rest: f64 = sim.state.rest_length.iter().sum();
                let rest0: f64 = before.rest_length.iter().sum::<f64>()
                    + before.growth_rate.iter().sum::<f64>() * sim.dt();
                // The mother's length beyond 2ℓ_b (at most one step of growth) is dropped.
                assert!((rest - rest0).abs() < 1e-3, "{rest} vs {rest0}");
            } else {
                insertions += ev.insertions;
                worst_insertion = worst_insertion.max(ratio);
                assert_eq!(sim.state.spheres(), before.spheres() + ev.insertions);
                // Re-sampling keeps the end spheres: each moved only by this step's drift
                // dt·v (its velocity is kept too, so the drift can be recomputed).
                for cell in 0..sim.state.cells() {
                    let r = sim.state.range(cell);
                    let ends = [r.start, r.end - 1];
                    let ends0 = [before.range(cell).start, before.range(cell).end - 1];
                    for (i, i0) in ends.iter().zip(ends0) {
                        let expected = before.position(i0) + sim.dt() * sim.state.velocity(*i);
                        let off = (sim.state.position(*i) - expected).length();
                        assert!(off < 1e-9, "end sphere displaced by the insertion: {off}");
                    }
                }
            }
        }
        history.push(now);
    }
    assert!(
        insertions >= 14 && divisions >= 2,
        "{insertions} insertions, {divisions} divisions"
    );
    assert!(
        worst_insertion < 1.25,
        "insertion spike ×{worst_insertion:.2}"
    );
    assert!(worst_division < 1.5, "division spike ×{worst_division:.2}");
}
