//! Decision 0010: the vector paths chosen at run time (AVX2 kernels, and the passes compiled
//! for AVX2) give the scalar code's bits. A colony grown both ways, side by side in one
//! process (`Execution::vector`), must be the same bits in every position and velocity: in
//! either scheme.

use microcolony::{Config, Execution, Preset, Simulation};

fn grow(c: &Config, vector: bool, chunk: usize) -> (Vec<[u64; 6]>, usize, u64) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let c = c.clone();
    let mut sim = Simulation::new(c).unwrap();
    sim.set_execution(Execution {
        vector,
        serial_below: 0,
        chunk,
    });
    let out = pool.install(|| sim.run(&mut ()));
    let s = &sim.state;
    let bits = (0..s.spheres())
        .map(|i| [s.x[i], s.y[i], s.z[i], s.vx[i], s.vy[i], s.vz[i]].map(f64::to_bits))
        .collect();
    (bits, s.cells(), out.steps)
}

#[test]
fn vector_and_scalar_paths_grow_the_same_bits() {
    let mut c = Config {
        seed: 11,
        ..Default::default()
    };
    c.run.max_minutes = 60.0;
    c.run.stop_at_invasion = false;
    same_bits(&c, 4, 8);
}

/// The overdamped scheme's cells' blocks are factored and solved eight at a time in lanes
/// (runs of ~64 spheres: several cells a pack).
#[test]
fn the_overdamped_scheme_grows_the_same_bits_both_ways() {
    let mut c = Preset::Overdamped.config();
    c.seed = 11;
    c.agarose.concentration = 1.5;
    c.run.max_cells = 40;
    same_bits(&c, 40, 64);
}

fn same_bits(c: &Config, cells: usize, chunk: usize) {
    let vector = grow(c, true, chunk);
    let scalar = grow(c, false, chunk);
    #[cfg(target_arch = "x86_64")]
    if !microcolony::simd::detected() {
        eprintln!("this CPU has no AVX2: both runs took the scalar paths");
    }
    assert!(vector.1 >= cells, "grew to {} cells", vector.1);
    assert_eq!(vector.1, scalar.1, "cells");
    assert_eq!(vector.2, scalar.2, "steps");
    let differ = vector
        .0
        .iter()
        .zip(&scalar.0)
        .filter(|(a, b)| a != b)
        .count();
    assert_eq!(differ, 0, "{differ} of {} spheres differ", vector.0.len());
}
