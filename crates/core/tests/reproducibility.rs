//! Reproducibility: the same seed gives the same colony with 1 and with 2 threads, with the
//! parallel code paths forced on for this small system.

use microcolony::{Config, Simulation};

fn grow(threads: usize, seed: u64) -> (Vec<f64>, Vec<f64>, Vec<f64>, usize, Option<f64>) {
    microcolony::parallel::set_granularity(0, 8);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let mut c = Config {
        seed,
        ..Default::default()
    };
    c.surface_friction.scheme = microcolony::config::FrictionScheme::Explicit;
    c.run.max_minutes = 70.0;
    c.run.stop_at_invasion = false;
    let mut sim = Simulation::new(c).unwrap();
    let out = pool.install(|| sim.run(&mut ()));
    let s = &sim.state;
    (
        s.x.clone(),
        s.y.clone(),
        s.z.clone(),
        s.cells(),
        out.invasion.map(|i| i.t_inv_min),
    )
}

#[test]
fn same_seed_same_colony_for_one_and_two_threads() {
    let a = grow(1, 7);
    let b = grow(2, 7);
    assert!(a.3 >= 8, "grew to {} cells", a.3);
    assert_eq!(a.3, b.3);
    assert_eq!(a.4, b.4);
    // Bitwise identical positions.
    assert!(a
        .0
        .iter()
        .zip(&b.0)
        .all(|(p, q)| p.to_bits() == q.to_bits()));
    assert!(a
        .1
        .iter()
        .zip(&b.1)
        .all(|(p, q)| p.to_bits() == q.to_bits()));
    assert!(a
        .2
        .iter()
        .zip(&b.2)
        .all(|(p, q)| p.to_bits() == q.to_bits()));
    let c = grow(2, 8);
    assert_ne!(a.0, c.0, "another seed gives another colony");
}
