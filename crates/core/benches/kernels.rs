//! criterion benches of the per-step kernels on a dense 2,000-cell colony.

use criterion::{criterion_group, criterion_main, Criterion};
use microcolony::{builders, Config, Simulation};

fn setup() -> Simulation {
    let mut c = Config::default();
    c.run.stop_at_invasion = false;
    let mut sim = Simulation::new(c.clone()).unwrap();
    sim.set_state(builders::dense_colony(&c, 2000));
    sim.compute_forces();
    sim
}

fn kernels(cr: &mut Criterion) {
    let mut sim = setup();
    cr.bench_function("neighbour_build_2000_cells", |b| {
        b.iter(|| sim.neighbours.build(&sim.state))
    });
    let mut sim = setup();
    cr.bench_function("forces_2000_cells", |b| b.iter(|| sim.compute_forces()));
    let mut sim = setup();
    cr.bench_function("full_step_2000_cells", |b| b.iter(|| sim.step()));
    let mut sim = setup();
    cr.bench_function("geometry_refresh_2000_cells", |b| {
        b.iter(|| {
            let p = sim.geometry_params().clone();
            sim.geometry.refresh(&sim.state, &p)
        })
    });
}

criterion_group! { name = benches; config = Criterion::default().sample_size(10); targets = kernels }
criterion_main!(benches);
