//! What a run records (MODEL.md M9): the rows of the time series and the snapshot, and the
//! record of the first invasion. Data only; `crate::measure` fills them.

use serde::{Deserialize, Serialize};

/// One row of `timeseries.csv`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Sample {
    pub time_min: f64,
    pub cells: usize,
    pub spheres: usize,
    /// Filled footprint area (µm²).
    pub area_um2: f64,
    /// √(A/π) (µm).
    pub radius_um: f64,
    /// Largest overlap 2a − r of two spheres of different cells (µm).
    pub max_overlap_um: f64,
    /// Largest |b − s₀|/s₀ over all bonds.
    pub max_axial_strain: f64,
    /// Largest compressive bond force k_s·(s₀ − b) (nN; 0 if no bond is compressed).
    pub max_compressive_force_nn: f64,
    /// Largest sphere speed since the previous sample (µm/h).
    pub max_speed_um_per_h: f64,
    /// Largest gap of a sphere surface to the glass now (µm).
    pub max_gap_um: f64,
    /// Euler load π²·E_b·I/ℓ² of the shortest cell (nN), to compare with the compressive force.
    pub min_euler_load_nn: f64,
    /// Lowest sphere centre above the glass surface, z − h(x, y) (µm; a sphere resting on the
    /// glass has a, less its indentation; below 0 the state is unphysical).
    pub min_centre_height_um: f64,
    /// The friction solves since the previous sample: mean and largest number of sweeps, the
    /// largest final residual (µm/h), the steps that did not converge, and the share of the
    /// touching cell–cell contacts that stuck.
    pub friction_sweeps_mean: f64,
    pub friction_sweeps_max: u32,
    pub friction_residual_max: f64,
    pub friction_unconverged_steps: u64,
    pub stuck_contact_fraction: f64,
    /// The steps since the previous sample and their mean length (h); for the overdamped
    /// scheme also its conjugate-gradient iterations per Newton iteration (the sweeps above
    /// are the kept solves' Newton iterations), the steps retried with a shorter dt, the steps
    /// taken as quasi-static jumps, the Newton iterations of every solve (the retried ones
    /// included) per step, and the evaluations of Φ per step (those iterations' and the line
    /// search's): what a step cost. Then the simulated minutes taken in jump substeps and
    /// the largest drag a substep added (nN·h/µm; compare the friction laws' own drags).
    pub steps: u64,
    pub mean_dt_h: f64,
    pub cg_iterations_mean: f64,
    pub rejected_steps: u64,
    pub jump_steps: u64,
    pub solver_iterations_per_step: f64,
    pub potential_evaluations_per_step: f64,
    pub jump_substep_minutes: f64,
    pub jump_drag_max: f64,
}

/// The invading sphere.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Invader {
    pub cell_id: u64,
    pub cell_index: usize,
    pub sphere_index: usize,
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub gap: f64,
    pub peripheral: bool,
}

/// One annulus of the radial density profile.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ProfileBin {
    /// Inner and outer radius as fractions of √(A/π).
    pub r_lo: f64,
    pub r_hi: f64,
    pub cells: usize,
    /// Cells (by centre of mass) per µm² of the annulus.
    pub density_per_um2: f64,
}

/// Everything recorded at the first invasion (M9).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Invasion {
    pub t_inv_min: f64,
    pub step: u64,
    pub cells: usize,
    pub spheres: usize,
    pub area_um2: f64,
    pub radius_um: f64,
    pub centre: (f64, f64),
    /// |x_inv − x_C| / √(A/π).
    pub d_inv: f64,
    pub density_per_um2: f64,
    /// Mean projected capsule area of the cells (µm²).
    pub mean_cell_area_um2: f64,
    /// Footprint per cell A/N (µm²).
    pub area_per_cell_um2: f64,
    pub invader: Invader,
    /// Two founders: distance of the invader from the midpoint of the founders (µm).
    pub distance_from_contact_um: Option<f64>,
    pub radial_profile: Vec<ProfileBin>,
}

/// One sphere of the snapshot (`cells.csv`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct SphereRow {
    pub cell_id: u64,
    pub sphere: usize,
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub gap: f64,
    pub peripheral: bool,
}
