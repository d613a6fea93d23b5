//! criterion benches on a dense 2,000-cell colony (W2's, 24,000 spheres), each reported per
//! sphere (criterion's throughput: spheres per second):
//! - `force_law/*`: every force law in its reference form (`ForceTerm::on_sphere`, a sphere
//!   gathering what acts on it), summed over all spheres;
//! - `kernel/*`: the vector kernel of the Hertz pairs of the half list;
//! - `pass/*`: the neighbour build, the whole force evaluation (Hertz pairs included), the force
//!   evaluation with the friction solve, a full step and the geometry refresh.
//!
//! `force_law/*` and `kernel/*` run on one thread; `pass/*` on rayon's global pool (every
//! core, or `RAYON_NUM_THREADS`).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use glam::DVec3;
use microcolony::laws::{agarose::Agarose, bending::Bending, hertz, stretching::Stretching};
use microcolony::laws::{ForceContext, ForceTerm};
use microcolony::passes::pairs::pairs;
use microcolony::{builders, Config, Simulation};
use std::hint::black_box;

const CELLS: usize = 2000;

/// The colony after a few steps, so that velocities, loads and contacts are those of a
/// relaxing colony rather than of the builder's lattice.
fn setup() -> Simulation {
    let mut c = Config::default();
    c.run.stop_at_invasion = false;
    let mut sim = Simulation::new(c.clone()).unwrap();
    sim.set_state(builders::dense_colony(&c, CELLS));
    for _ in 0..20 {
        sim.step();
    }
    sim.compute_forces();
    sim
}

/// Σ over all spheres of one force law's reference form.
fn sum_over_spheres(term: &dyn ForceTerm, ctx: &ForceContext) -> DVec3 {
    (0..ctx.state.spheres()).fold(DVec3::ZERO, |acc, i| acc + term.on_sphere(i, ctx))
}

fn force_laws(cr: &mut Criterion) {
    let sim = setup();
    let ctx = sim.context();
    let mut g = cr.benchmark_group("force_law");
    g.throughput(Throughput::Elements(sim.state.spheres() as u64));
    let glass = sim.glass;
    let terms: [(&str, &dyn ForceTerm); 5] = [
        ("hertz", &hertz::Hertz),
        ("stretching", &Stretching),
        ("bending", &Bending),
        ("agarose", &Agarose),
        ("glass", &glass),
    ];
    for (name, term) in terms {
        g.bench_function(BenchmarkId::from_parameter(name), |b| {
            b.iter(|| sum_over_spheres(black_box(term), &ctx))
        });
    }
    g.finish();
}

fn vector_kernels(cr: &mut Criterion) {
    let sim = setup();
    let s = &sim.state;
    let n = s.spheres();
    let nl = &sim.neighbours;
    let (pi, pj) = (nl.pair_i(), nl.half_j());
    let a = sim.config.sphere_radius();
    let pre = hertz::prefactor(sim.context().cell_e_star, a);
    let avx2 = sim.execution().avx2();
    let mut nf = vec![[0.0f64; 4]; pi.len()];
    pairs(avx2, &mut nf, pi, pj, [&s.x, &s.y, &s.z], 2.0 * a, pre);
    let mut g = cr.benchmark_group("kernel");
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function("hertz_pairs", |b| {
        b.iter(|| pairs(avx2, &mut nf, pi, pj, [&s.x, &s.y, &s.z], 2.0 * a, pre))
    });
    g.finish();
}

fn passes(cr: &mut Criterion) {
    let mut sim = setup();
    let n = sim.state.spheres() as u64;
    let mut g = cr.benchmark_group("pass");
    g.throughput(Throughput::Elements(n));
    g.bench_function("neighbour_build", |b| {
        b.iter(|| {
            sim.neighbours
                .build(&sim.state, &microcolony::Execution::default())
        })
    });
    let mut sim = setup();
    g.bench_function("forces", |b| b.iter(|| sim.compute_forces()));
    let mut sim = setup();
    g.bench_function("forces_and_friction_solve", |b| {
        b.iter(|| {
            sim.compute_forces();
            sim.solve_friction();
        })
    });
    let mut sim = setup();
    g.bench_function("full_step", |b| b.iter(|| sim.step()));
    let mut sim = setup();
    g.bench_function("geometry_refresh", |b| {
        b.iter(|| {
            let p = sim.geometry_params().clone();
            sim.geometry.refresh(&sim.state, &p)
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = force_laws, vector_kernels, passes
}
criterion_main!(benches);
