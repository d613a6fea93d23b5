//! criterion benches on a dense 2,000-cell colony (W2's, 24,000 spheres), each reported per
//! sphere (criterion's throughput: spheres per second):
//! - `force_law/*`: every force law in its reference form (`ForceTerm::on_sphere`, a sphere
//!   gathering what acts on it), summed over all spheres;
//! - `kernel/*`: the vector kernels the step runs (the Hertz pairs of the half list, the
//!   cell–cell friction pairs, the surface friction and drift);
//! - `pass/*`: the neighbour build, the whole force evaluation (Hertz pairs included), a full
//!   step and the geometry refresh.
//!
//! `force_law/*` and `kernel/*` run on one thread; `pass/*` on rayon's global pool (every
//! core, or `RAYON_NUM_THREADS`).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use glam::DVec3;
use microcolony::forces::{agarose::Agarose, bending::Bending, hertz, stretching::Stretching};
use microcolony::forces::{ForceContext, ForceTerm};
use microcolony::friction::{self, contacts, surface};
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
    let mut nf = vec![[0.0f64; 4]; pi.len()];
    hertz::pairs(&mut nf, pi, pj, [&s.x, &s.y, &s.z], 2.0 * a, pre);
    let mut g = cr.benchmark_group("kernel");
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function("hertz_pairs", |b| {
        b.iter(|| hertz::pairs(&mut nf, pi, pj, [&s.x, &s.y, &s.z], 2.0 * a, pre))
    });
    // Cell–cell friction: the velocities of the relaxing colony stand in for the kicked ones
    // (the Coulomb kernel evaluates both the stick and the slide branch of every pair).
    let mut count = vec![0u32; n];
    for (p, r) in nf.iter().enumerate() {
        if r[3] > 0.0 {
            count[pi[p] as usize] += 1;
            count[pj[p] as usize] += 1;
        }
    }
    let most = count.iter().copied().max().unwrap_or(0) as usize;
    let (dt, m) = (sim.dt(), sim.config.cell.sphere_mass);
    let cf = &sim.config.cell_friction;
    let laws: Vec<friction::Prepared> = (0..=2 * most)
        .map(|k| {
            let m_eff = m / k.max(1) as f64;
            friction::Prepared::new(cf.scheme, cf.drag, cf.stokes_reference_speed, m_eff, dt)
        })
        .collect();
    let inputs = contacts::Inputs {
        i: pi,
        j: pj,
        nf: &nf,
        u: [&s.vx, &s.vy, &s.vz],
        v: [&s.vx, &s.vy, &s.vz],
        count: &count,
        laws: &laws,
        mu: cf.mu,
    };
    let mut fr = vec![[0.0f64; 3]; pi.len()];
    g.bench_function("cell_friction_pairs", |b| {
        b.iter(|| contacts::pairs(&mut fr, 0, &inputs))
    });
    // Surface friction and drift, in the step's blocks of 64 spheres, on copies of the
    // positions and velocities (each iteration moves them one step further).
    let sf = &sim.config.surface_friction;
    let drift = surface::Drift {
        law: friction::Prepared::new(sf.scheme, sf.drag, sf.stokes_reference_speed, m, dt),
        full: false,
        dtm: dt / m,
        dt,
        normal_damp: 1.0,
    };
    let (mut pos, mut vel) = (
        [s.x.clone(), s.y.clone(), s.z.clone()],
        [s.vx.clone(), s.vy.clone(), s.vz.clone()],
    );
    let w = [s.vx.clone(), s.vy.clone(), s.vz.clone()];
    let caps = sim.friction_cap().to_vec();
    let x_ref = [s.x.clone(), s.y.clone(), s.z.clone()];
    g.bench_function("surface_friction_drift", |b| {
        b.iter(|| {
            let mut most = (0.0f64, 0.0f64);
            for k in (0..n).step_by(64) {
                let r = k..(k + 64).min(n);
                let [px, py, pz] = &mut pos;
                let [vx, vy, vz] = &mut vel;
                let block = surface::Block {
                    w: w.each_ref().map(|a| &a[r.clone()]),
                    caps: &caps[r.clone()],
                    pos: [&mut px[r.clone()], &mut py[r.clone()], &mut pz[r.clone()]],
                    vel: [&mut vx[r.clone()], &mut vy[r.clone()], &mut vz[r.clone()]],
                    x_ref: x_ref.each_ref().map(|a| &a[r.clone()]),
                };
                let (v2, d2) = surface::drift_block(&drift, block);
                most = (most.0.max(v2), most.1.max(d2));
            }
            most
        })
    });
    g.finish();
}

fn passes(cr: &mut Criterion) {
    let mut sim = setup();
    let n = sim.state.spheres() as u64;
    let mut g = cr.benchmark_group("pass");
    g.throughput(Throughput::Elements(n));
    g.bench_function("neighbour_build", |b| {
        b.iter(|| sim.neighbours.build(&sim.state))
    });
    let mut sim = setup();
    g.bench_function("forces", |b| b.iter(|| sim.compute_forces()));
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
