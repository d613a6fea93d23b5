//! Grows one colony and prints one line of diagnostics per simulated `--every` minutes
//! (a study aid: `cargo run --release -p microcolony-core --example probe -- [--every M] KEY=VALUE...`).

use microcolony::measure::{self, Sample};
use microcolony::{Config, Observer, Simulation};

struct Print {
    every: f64,
    next: f64,
}

impl Observer for Print {
    fn on_sample(&mut self, sim: &Simulation, s: &Sample) {
        if s.time_min + 1e-9 >= self.next {
            self.next += self.every;
            let st = &sim.state;
            let mut v: Vec<f64> = (0..st.spheres())
                .map(|i| st.velocity(i).truncate().length())
                .collect();
            v.sort_by(f64::total_cmp);
            let q = |f: f64| v[((v.len() - 1) as f64 * f) as usize];
            let mut vz: Vec<f64> = st.vz.iter().map(|x| x.abs()).collect();
            vz.sort_by(f64::total_cmp);
            print!(
                "  |v_xy| median {:.1} p90 {:.1} p99 {:.1}; |v_z| median {:.1} p99 {:.1}  ",
                q(0.5),
                q(0.9),
                q(0.99),
                vz[vz.len() / 2],
                vz[(vz.len() - 1) * 99 / 100]
            );
            println!(
                "t {:6.1} cells {:5} area {:8.1} strain {:.3} speed {:9.1} gap {:.3} zmin {:.3} sweeps {:6.2}/{:4} res {:.2e} unconv {} stuck {:.2}",
                s.time_min,
                s.cells,
                s.area_um2,
                s.max_axial_strain,
                s.max_speed_um_per_h,
                s.max_gap_um,
                s.min_centre_height_um,
                s.friction_sweeps_mean,
                s.friction_sweeps_max,
                s.friction_residual_max,
                s.friction_unconverged_steps,
                s.stuck_contact_fraction
            );
        }
    }
}

fn main() {
    let mut c = Config::default();
    let mut every = 10.0;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        if a == "--every" {
            every = args.next().unwrap().parse().unwrap();
        } else if let Some(p) = a.strip_prefix("preset=") {
            let seed = c.seed;
            c = microcolony::Preset::parse(p).unwrap().config();
            c.seed = seed;
        } else {
            c = c.with_override(&a).unwrap_or_else(|e| panic!("{e}"));
        }
    }
    let t0 = std::time::Instant::now();
    let mut sim = Simulation::new(c).unwrap_or_else(|e| panic!("{e}"));
    let mut p = Print { every, next: 0.0 };
    let out = sim.run(&mut p);
    let last = measure::sample(&sim);
    p.next = 0.0;
    p.on_sample(&sim, &last);
    let wall = t0.elapsed().as_secs_f64();
    match &out.invasion {
        Some(i) => println!(
            "stop {:?} t_inv {:.1} cells {} area {:.1} density {:.4} d_inv {:.3} wall {:.1} s ({:.0} ns/sphere-step)",
            out.stop,
            i.t_inv_min,
            i.cells,
            i.area_um2,
            i.density_per_um2,
            i.d_inv,
            wall,
            wall * 1e9 / out.sphere_steps as f64
        ),
        None => println!(
            "stop {:?} t {:.1} cells {} wall {:.1} s ({:.0} ns/sphere-step)",
            out.stop,
            sim.minutes(),
            sim.state.cells(),
            wall,
            wall * 1e9 / out.sphere_steps as f64
        ),
    }
}
