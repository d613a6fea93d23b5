//! Observers' measurements (MODEL.md M9): the diagnostics sampled during a run and the record of
//! the first invasion, read from a simulation (`&`, never changing it). Measurements use a fresh raster of the footprint, never the one the
//! dynamics uses, so measuring does not change the run.

use crate::geometry::Geometry;
use crate::laws::{agarose, bending, stretching};
use crate::parallel;
use crate::simulation::Simulation;

pub use crate::record::{Invader, Invasion, ProfileBin, Sample, SphereRow};

/// Measurements of the glass gap that the run loop and the outputs read.
impl Simulation {
    /// The sphere with the largest gap to the glass: (index, gap).
    pub fn highest_sphere(&self) -> (usize, f64) {
        let s = &self.state;
        let mut best = (0, f64::NEG_INFINITY);
        for i in 0..s.spheres() {
            let g = self.glass.gap(s.x[i], s.y[i], s.z[i]);
            if g > best.1 {
                best = (i, g);
            }
        }
        best
    }

    /// Largest gap to the glass of any sphere (parallel, exact).
    pub fn max_gap(&self) -> f64 {
        let s = &self.state;
        parallel::max(self.execution(), s.spheres(), |i| {
            self.glass.gap(s.x[i], s.y[i], s.z[i])
        })
    }

    /// Lowest sphere centre above the glass surface, z − h(x, y) (µm).
    pub fn min_centre_height(&self) -> f64 {
        let s = &self.state;
        let a = self.config.sphere_radius();
        -parallel::max(self.execution(), s.spheres(), |i| {
            -(self.glass.gap(s.x[i], s.y[i], s.z[i]) + a)
        })
    }
}

/// Width of the radial profile's annuli, as a fraction of √(A/π); bins run to 1.2.
pub const PROFILE_BIN: f64 = 0.1;
pub const PROFILE_EXTENT: f64 = 1.2;

fn fresh_geometry(sim: &Simulation) -> Geometry {
    let mut g = Geometry::default();
    g.refresh_with(&sim.state, sim.geometry_params(), sim.execution());
    // A raster refused as too large (flung-out spheres, a numerical failure): the last
    // geometry the run had, so that the failure's sample and snapshot can still be written.
    if g.refused().is_some() {
        return sim.geometry.clone();
    }
    g
}

/// Diagnostics now.
pub fn sample(sim: &Simulation) -> Sample {
    let s = &sim.state;
    let g = fresh_geometry(sim);
    let two_a = sim.config.cell.diameter;
    let nl = &sim.neighbours;
    // The neighbour list may be stale right after events: search it only when it matches.
    let max_overlap = if nl.of_len() == s.spheres() {
        parallel::max(sim.execution(), s.spheres(), |i| {
            let p = s.position(i);
            nl.of(i)
                .map(|j| two_a - (p - s.position(j as usize)).length())
                .fold(0.0, f64::max)
        })
    } else {
        f64::NAN
    };
    let mut max_strain: f64 = 0.0;
    let mut max_comp: f64 = 0.0;
    let mut min_euler = f64::INFINITY;
    let a = sim.config.sphere_radius();
    let ei = sim.config.cell.youngs_modulus_kpa * bending::second_moment(a);
    let d = sim.config.cell.diameter;
    for c in 0..s.cells() {
        let r = s.range(c);
        let s0 = (s.rest_length[c] - d) / (r.len() - 1) as f64;
        let ks = stretching::stiffness(sim.config.cell.youngs_modulus_kpa, a, s0);
        for i in r.start..r.end - 1 {
            let b = (s.position(i + 1) - s.position(i)).length();
            max_strain = max_strain.max(((b - s0) / s0).abs());
            max_comp = max_comp.max(ks * (s0 - b));
        }
        min_euler = min_euler
            .min(std::f64::consts::PI.powi(2) * ei / (s.rest_length[c] * s.rest_length[c]));
    }
    let fs = sim.friction_stats();
    Sample {
        time_min: sim.minutes(),
        cells: s.cells(),
        spheres: s.spheres(),
        area_um2: g.area,
        radius_um: g.area_radius,
        max_overlap_um: max_overlap.max(0.0),
        max_axial_strain: max_strain,
        max_compressive_force_nn: max_comp,
        max_speed_um_per_h: sim.max_speed_since_sample,
        max_gap_um: sim.max_gap(),
        min_euler_load_nn: min_euler,
        min_centre_height_um: sim.min_centre_height(),
        friction_sweeps_mean: fs.mean_sweeps(),
        friction_sweeps_max: fs.most_sweeps,
        friction_residual_max: fs.largest_residual,
        friction_unconverged_steps: fs.unconverged,
        stuck_contact_fraction: if fs.contacts > 0 {
            fs.stuck as f64 / fs.contacts as f64
        } else {
            0.0
        },
        steps: fs.steps,
        mean_dt_h: if fs.steps > 0 {
            fs.simulated_h / fs.steps as f64
        } else {
            0.0
        },
        cg_iterations_mean: if fs.sweeps + fs.discarded_sweeps > 0 {
            fs.inner_iterations as f64 / (fs.sweeps + fs.discarded_sweeps) as f64
        } else {
            0.0
        },
        rejected_steps: fs.rejected_steps,
        jump_steps: fs.jumps,
        solver_iterations_per_step: if fs.steps > 0 {
            (fs.sweeps + fs.discarded_sweeps) as f64 / fs.steps as f64
        } else {
            0.0
        },
        potential_evaluations_per_step: if fs.steps > 0 {
            fs.evaluations as f64 / fs.steps as f64
        } else {
            0.0
        },
        jump_substep_minutes: 60.0 * fs.substep_h,
        jump_drag_max: fs.largest_jump_drag,
    }
}

/// The invasion record now.
pub fn invasion(sim: &Simulation) -> Invasion {
    let s = &sim.state;
    let g = fresh_geometry(sim);
    let (i, gap) = sim.highest_sphere();
    let c = s.owner[i] as usize;
    let (cx, cy) = g.centre;
    let r_a = g.area_radius;
    let d_inv = ((s.x[i] - cx).powi(2) + (s.y[i] - cy).powi(2)).sqrt() / r_a;
    let d = sim.config.cell.diameter;
    let cell_area: f64 = (0..s.cells())
        .map(|cell| agarose::capsule_area(d + s.projected_centreline(cell), d))
        .sum();
    let bins = (PROFILE_EXTENT / PROFILE_BIN).round() as usize;
    let mut counts = vec![0usize; bins];
    for cell in 0..s.cells() {
        let (x, y) = s.cell_centre(cell);
        let rr = ((x - cx).powi(2) + (y - cy).powi(2)).sqrt() / r_a;
        let b = (rr / PROFILE_BIN).floor() as usize;
        if b < bins {
            counts[b] += 1;
        }
    }
    let radial_profile = counts
        .iter()
        .enumerate()
        .map(|(b, &n)| {
            let (lo, hi) = (b as f64 * PROFILE_BIN, (b + 1) as f64 * PROFILE_BIN);
            let annulus = std::f64::consts::PI * r_a * r_a * (hi * hi - lo * lo);
            ProfileBin {
                r_lo: lo,
                r_hi: hi,
                cells: n,
                density_per_um2: n as f64 / annulus,
            }
        })
        .collect();
    let distance_from_contact_um = if sim.founder_positions.len() == 2 {
        let (ax, ay) = sim.founder_positions[0];
        let (bx, by) = sim.founder_positions[1];
        let (mx, my) = (0.5 * (ax + bx), 0.5 * (ay + by));
        Some(((s.x[i] - mx).powi(2) + (s.y[i] - my).powi(2)).sqrt())
    } else {
        None
    };
    let r = s.range(c);
    Invasion {
        t_inv_min: sim.minutes(),
        step: sim.step_count,
        cells: s.cells(),
        spheres: s.spheres(),
        area_um2: g.area,
        radius_um: r_a,
        centre: g.centre,
        d_inv,
        density_per_um2: s.cells() as f64 / g.area,
        mean_cell_area_um2: cell_area / s.cells() as f64,
        area_per_cell_um2: g.area / s.cells() as f64,
        invader: Invader {
            cell_id: s.id[c],
            cell_index: c,
            sphere_index: i - r.start,
            x: s.x[i],
            y: s.y[i],
            z: s.z[i],
            gap,
            peripheral: g.peripheral[c],
        },
        distance_from_contact_um,
        radial_profile,
    }
}

/// Every sphere now, with its gap and its cell's periphery flag (fresh raster).
pub fn snapshot(sim: &Simulation) -> Vec<SphereRow> {
    let s = &sim.state;
    let g = fresh_geometry(sim);
    let mut rows = Vec::with_capacity(s.spheres());
    for c in 0..s.cells() {
        for (k, i) in s.range(c).enumerate() {
            rows.push(SphereRow {
                cell_id: s.id[c],
                sphere: k,
                x: s.x[i],
                y: s.y[i],
                z: s.z[i],
                gap: sim.glass.gap(s.x[i], s.y[i], s.z[i]),
                peripheral: g.peripheral[c],
            });
        }
    }
    rows
}
