//! Reproducibility: the same seed gives the same colony with 1 and with 2 threads, with the
//! parallel code paths forced on for this small system.

use microcolony::{Config, Execution, Simulation};

fn grow(threads: usize, seed: u64) -> (Vec<f64>, Vec<f64>, Vec<f64>, usize, Option<f64>) {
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
    sim.set_execution(Execution {
        serial_below: 0,
        chunk: 8,
        ..Default::default()
    });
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

/// The Verlet skin is numerics only: every overlapping pair is in the list whatever its width,
/// and each sphere sums its contacts in the order of the indices (not of the grid, which depends
/// on the skin and on the positions at each build), so the colony is the same bits for any skin.
#[test]
fn the_skin_does_not_change_the_colony() {
    let grow_with = |skin: f64| {
        let mut c = Config {
            seed: 11,
            ..Default::default()
        };
        c.dynamics.neighbour_skin = skin;
        c.run.max_minutes = 110.0;
        c.run.stop_at_invasion = false;
        let mut sim = Simulation::new(c).unwrap();
        sim.run(&mut ());
        let s = &sim.state;
        let bits = |v: &[f64]| v.iter().map(|p| p.to_bits()).collect::<Vec<_>>();
        (
            [bits(&s.x), bits(&s.y), bits(&s.z)],
            s.cells(),
            sim.neighbours.builds,
        )
    };
    let (wide, cells, wide_builds) = grow_with(0.6);
    let (narrow, narrow_cells, narrow_builds) = grow_with(0.08);
    assert!(cells >= 24, "grew to {cells} cells");
    // Different lists, built at different steps.
    assert!(
        narrow_builds > wide_builds + 100,
        "{narrow_builds} against {wide_builds} builds"
    );
    assert_eq!(cells, narrow_cells);
    assert!(wide == narrow, "the skin changed the positions");
}
