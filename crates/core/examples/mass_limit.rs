//! The m → 0 limit (issue 21): the inertial scheme at sphere masses m = 4e-6 … 6.25e-8 with
//! dt ∝ √m against the overdamped scheme, on a deterministic window (no growth noise, one
//! founder, the same friction laws in both: the overdamped preset's), and the overdamped
//! scheme against itself at half its step. Prints the largest and rms sphere displacement
//! between each run and the overdamped one at the end of the window.
//!
//! `cargo run --release -p microcolony-core --example mass_limit -- [MINUTES] [C_A]`

use microcolony::config::Scheme;
use microcolony::{Preset, Simulation};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let minutes: f64 = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(60.0);
    let ca: f64 = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(1.5);
    let mut base = Preset::Overdamped.config();
    base.cell.growth_noise = 0.0;
    base.agarose.concentration = ca;
    base.run.max_minutes = minutes;
    base.run.stop_at_invasion = false;
    base.run.max_cells = 100_000;
    let run = |c: microcolony::Config| {
        let t = std::time::Instant::now();
        let mut sim = Simulation::new(c).expect("a valid configuration");
        let out = sim.run(&mut ());
        (sim, out, t.elapsed().as_secs_f64())
    };
    let fixed = |dt: f64| {
        let mut c = base.clone();
        c.dynamics.dt_min = dt;
        c.dynamics.dt_max = dt;
        c
    };
    let (reference, out, wall) = run(fixed(2f64.powi(-16)));
    println!(
        "reference, overdamped dt = 2^-16 h: {} cells, {} spheres, {} steps, {:.1} s, stop {:?}",
        reference.state.cells(),
        reference.state.spheres(),
        out.steps,
        wall,
        out.stop
    );
    let compare = |label: &str, sim: &Simulation, steps: u64, wall: f64| {
        let (a, b) = (&reference.state, &sim.state);
        if a.spheres() != b.spheres() {
            println!(
                "{label}: {} spheres against {}: not comparable",
                b.spheres(),
                a.spheres()
            );
            return;
        }
        // Matched by position, not index: the cells' spatial order (decision 0009) may
        // differ where two cells sit at a sorting boundary.
        let (mut most, mut sum2) = (0.0f64, 0.0);
        for i in 0..a.spheres() {
            let d = (0..b.spheres())
                .map(|j| (a.position(i) - b.position(j)).length())
                .fold(f64::INFINITY, f64::min);
            most = most.max(d);
            sum2 += d * d;
        }
        println!(
            "{label}: max |Δx| = {most:.3e} µm, rms {:.3e} µm ({steps} steps, {wall:.1} s)",
            (sum2 / a.spheres() as f64).sqrt()
        );
    };
    for k in [15, 14, 13, 12] {
        let (sim, out, wall) = run(fixed(2f64.powi(-k)));
        compare(&format!("overdamped dt = 2^-{k} h"), &sim, out.steps, wall);
    }
    let (sim, out, wall) = run(base.clone());
    compare("overdamped, adaptive dt", &sim, out.steps, wall);
    for (m, k) in [(4e-6, 18), (1e-6, 19), (2.5e-7, 20), (6.25e-8, 21)] {
        let mut c = base.clone();
        c.dynamics.scheme = Scheme::Inertial;
        c.cell.sphere_mass = m;
        c.dynamics.dt = 2f64.powi(-k);
        let (sim, out, wall) = run(c);
        compare(
            &format!("inertial m = {m:e}, dt = 2^-{k} h"),
            &sim,
            out.steps,
            wall,
        );
    }
}
