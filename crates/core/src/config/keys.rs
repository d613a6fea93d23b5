//! The one table of configuration keys: each key is declared here once, and only here.
//!
//! A key is one entry of its `[section]`:
//!
//! ```text
//! /// meaning (one line: `microcolony config` prints it)
//! name: type = default, "unit", (bound);
//! ```
//!
//! The order of the entries is the order of the TOML (summary.json, sweep hashes): never
//! reorder them. The bound is optional (an enum, a bool or the seed has none) and takes one of
//! the forms
//!
//! - a range with constant ends, its message generated from them: `(v > 0)`, `(v >= 0)`,
//!   `(0 < v <= 1)`, `(0 <= v < 0.9)`, `(2 <= v <= 32)`, `(v >= 1)`, … optionally with a note
//!   appended to the message: `(0 < v < 1, ": why")`;
//! - a relation to other keys, with its own message: `(|c, v| v > c.cell.diameter, "it must
//!   exceed cell.diameter = {} µm", c.cell.diameter)`, where `c` is the whole [`Config`] and
//!   `v` the key's value; `(|c, v| if applies => condition, …)` checks it only where `applies`.
//!
//! Every value must also be finite. The bounds are checked in the order of
//! [`Config::validate`] (`validate.rs`), with the checks that derive from several keys (the
//! time-step guards) among them.
//!
//! Units: µm, h, kPa (force nN, mass nN·h²/µm).

use super::declare::{
    check, check_range, declare_config, key, meaning, range, Bound, End, Key, KeyValue,
};
use super::{
    name, Division, Founders, FrictionDirection, FrictionLaw, FrictionScheme, GlassContactModulus,
    GlassForce, JumpDrag, NoiseDistribution, RadiusDefinition, Resampling, Scheme, SURFACE_DRAG,
};
use serde::{Deserialize, Serialize};

declare_config! {
    /// The complete model and run description. `Config::default()` is the default preset
    /// ([`super::Preset::Regularized`]); [`super::Preset::Literal`] is MODEL.md read literally.
    pub struct Config {
        /// seed of the run's random stream (orientation, growth noise)
        seed: u64 = 1, "-";

        [cell] CellConfig {
            /// cell diameter d = 2a (sphere diameter, colony height)
            diameter: f64 = 1.4, "µm", (0.1 <= v <= 10, " µm: a bacterium is 0.3–2 µm wide");
            /// rest length ℓ_b at birth, tip to tip; division at 2ℓ_b
            birth_length: f64 = 3.47, "µm",
                (|c, v| v > c.cell.diameter && v <= 50.0,
                    "it must exceed cell.diameter = {} µm and be at most 50 µm (a rod cell at birth is 1–10 µm long)",
                    c.cell.diameter);
            /// mean doubling time τ of the rest length
            doubling_time_min: f64 = 20.0, "min", (5 <= v <= 10000, " min: E. coli doubles in 17–100 min; faster than the mechanics can relax is not a colony");
            /// width of the growth-rate noise ξ (rate ∝ 1+ξ): half-width (uniform) or SD (gaussian)
            growth_noise: f64 = 0.1, "-",
                (|c, v| v >= 0.0 && v < c.cell.growth_noise_distribution.width_limit(),
                    "it must lie in [0, {:.4}) for the {} distribution, so that every growth rate stays positive",
                    c.cell.growth_noise_distribution.width_limit(),
                    name(&c.cell.growth_noise_distribution));
            /// distribution of ξ, drawn once per cell at birth (gaussian truncated at ±3 SD)
            growth_noise_distribution: NoiseDistribution = NoiseDistribution::Gaussian, "uniform|gaussian";
            /// spheres per newborn cell (one more per ℓ_b/8 of growth)
            spheres_at_birth: usize = 8, "-", (2 <= v <= 32);
            /// mass m of one sphere (artificial; results must not depend on it)
            sphere_mass: f64 = 4e-6, "nN·h²/µm",
                (|c, v| v > 0.0 && v <= 1.0 && (c.dynamics.scheme == Scheme::Inertial || v == 4e-6),
                    "it must be in (0, 1] nN·h²/µm, and with dynamics.scheme = {} there is no mass: remove the key",
                    name(&c.dynamics.scheme));
            /// Young's modulus E_b of a cell (beam and Hertz contacts)
            youngs_modulus_kpa: f64 = 375.0, "kPa", (1 <= v <= 1e6, " kPa: cells are 10 kPa–100 MPa");
            /// Poisson ratio ν of cells and glass in the Hertz contact modulus
            poisson_ratio: f64 = 0.5, "-", (0 <= v <= 0.5);
            /// placement of sphere centres at insertion (material keeps the strain profile)
            resampling: Resampling = Resampling::Material, "material|arc_length";
            /// daughters' placement: facing spheres touching (M3) or keeping the mother's strain
            division: Division = Division::Touching, "touching|keep_strain";
        }

        [glass] GlassConfig {
            /// amplitude A of the glass height modulation A·sin(2πx/λ)·sin(2πy/λ)
            amplitude: f64 = 0.01, "µm",
                (|c, v| (0.0..=0.25 * c.cell.diameter).contains(&v),
                    "it must lie in [0, d/4 = {}] µm: a corrugation as deep as a cell is not a glass slide",
                    0.25 * c.cell.diameter);
            /// period λ of the glass height modulation
            wavelength: f64 = 1.0, "µm", (0.01 <= v <= 1e4, " µm");
            /// Young's modulus of the glass (10 MPa in the paper)
            youngs_modulus_kpa: f64 = 10_000.0, "kPa", (1 <= v <= 1e8, " kPa: glass is 7·10⁷ kPa");
            /// glass contact modulus: E_glass alone (M5, the paper's reading) or the combined E*_g (the earlier misreading)
            contact_modulus: GlassContactModulus = GlassContactModulus::Glass, "combined|glass";
            /// direction of the glass contact force: +z only, or along the gradient of the gap (conservative)
            force: GlassForce = GlassForce::Vertical, "vertical|normal";
        }

        [agarose] AgaroseConfig {
            /// agarose concentration C_a
            concentration: f64 = 2.5, "%wt",
                (|c, v| c.agarose.modulus_slope_kpa * v + c.agarose.modulus_offset_kpa > 0.0 && v <= 10.0,
                    "E_a = {}·C_a + {} kPa must be positive, so C_a must exceed {:.4} % (and be at most 10 %: agarose pads are 0.5–5 %)",
                    c.agarose.modulus_slope_kpa,
                    c.agarose.modulus_offset_kpa,
                    -c.agarose.modulus_offset_kpa / c.agarose.modulus_slope_kpa);
            /// slope of E_a(C_a) = slope·C_a + offset
            modulus_slope_kpa: f64 = 216.0, "kPa/%", (0 <= v <= 1e4, " kPa/%: 0 makes E_a the offset at every concentration");
            /// offset of E_a(C_a) = slope·C_a + offset
            modulus_offset_kpa: f64 = -176.0, "kPa", (-1e4 <= v <= 1e4, " kPa");
            /// λ_rad, multiplier of the radial edge compression (10: radial-dominant)
            radial_multiplier: f64 = 1.0, "-", (0 <= v <= 100, " (10 is the radial-dominant variant of M13)");
        }

        // The default preset (decisions 0007, 0016): capped viscous law.
        [surface_friction] SurfaceFrictionConfig {
            /// low-speed law of the agarose/glass friction (M13)
            scheme: FrictionScheme = FrictionScheme::Regularized, "coulomb|explicit|regularized|regularized_amontons|stokes";
            /// friction opposes the horizontal or the full velocity
            direction: FrictionDirection = FrictionDirection::Horizontal, "horizontal|full";
            /// k(C_a) law (M6)
            law: FrictionLaw = FrictionLaw::Piecewise, "piecewise|inverse|constant";
            /// friction coefficient k at the reference modulus
            k0: f64 = 0.7, "-", (0 <= v <= 10, ": a friction coefficient");
            /// exponent α of f_r = k·f_z^α·E_a^(1-α), in (0, 1]
            alpha: f64 = 1.0, "-", (0 < v <= 1);
            /// E_a at which k = k0 (148 kPa = 1.5 %)
            reference_modulus_kpa: f64 = 148.0, "kPa", (0 < v <= 1e5, " kPa");
            /// C_a above which the piecewise k is constant
            breakpoint_concentration: f64 = 2.5, "%wt",
                (|c, v| if c.surface_friction.law == FrictionLaw::Piecewise
                    => c.agarose.modulus_slope_kpa * v + c.agarose.modulus_offset_kpa > 0.0,
                    "E_a at the breakpoint must be positive");
            /// v_ref of the Stokes scheme: κ = k / v_ref
            stokes_reference_speed: f64 = 10.0, "µm/h", (0 < v <= 1e6, " µm/h");
            /// γ per sphere of the regularized scheme (drag capped at the Coulomb force)
            drag: f64 = SURFACE_DRAG, "nN·h/µm", (0 <= v <= 100, " nN·h/µm");
            /// v_c of the regularized_amontons scheme: k·N·|v|/v_c below it, k·N above
            creep_speed: f64 = 1.0, "µm/h", (0 < v <= 1e6, " µm/h");
        }

        [cell_friction] CellFrictionConfig {
            /// low-speed law of the cell–cell friction
            scheme: FrictionScheme = FrictionScheme::Coulomb, "coulomb|explicit|regularized|regularized_amontons|stokes";
            /// cell–cell friction coefficient μ_cc
            mu: f64 = 0.3, "-", (0 <= v <= 10, ": a friction coefficient");
            /// v_ref of the Stokes scheme for cell–cell friction
            stokes_reference_speed: f64 = 10.0, "µm/h", (0 < v <= 1e6, " µm/h");
            /// γ per contact of the regularized scheme for cell–cell friction
            drag: f64 = 0.13, "nN·h/µm", (0 <= v <= 100, " nN·h/µm");
            /// v_c of the regularized_amontons scheme for cell–cell friction
            creep_speed: f64 = 0.01, "µm/h", (0 < v <= 1e6, " µm/h");
        }

        [colony] ColonyConfig {
            /// colony radius: √(A/π) of the footprint, or the extent of the spheres
            radius: RadiusDefinition = RadiusDefinition::Area, "area|extent";
            /// R₀: the agarose forces use R_eff = max(R, R₀)
            min_radius: f64 = 5.0, "µm", (0 <= v <= 1000, " µm");
            /// pixel of the rasterised footprint
            pixel_size: f64 = 0.2, "µm",
                (|c, v| v > 0.0 && v <= 0.5 * c.cell.diameter,
                    "it must lie in (0, d/2 = {}] µm", 0.5 * c.cell.diameter);
            /// steps between refreshes of the colony geometry (footprint, centre, R, periphery)
            geometry_interval: usize = 64, "steps", (1 <= v <= 100000);
            /// the longest simulated time between two refreshes of the geometry, whatever the step (default: 64 steps of the inertial default's 2^-17 h)
            geometry_max_age: f64 = 2f64.powi(-11), "h", (0 < v <= 1, " h");
        }

        [dynamics] DynamicsConfig {
            /// time step (2^-18 h by default; the paper used 2^-18 to 2^-16 h)
            dt: f64 = 2f64.powi(-18), "h", (0 < v <= 0.01, " h (the time-step guards below bound it further)");
            /// largest ω·dt allowed for the fastest axial mode √(4·k_s,max/m)
            max_omega_dt: f64 = 1.5, "-", (0 < v < 2, ": symplectic Euler diverges at ω·dt = 2");
            /// Verlet skin of the neighbour list (inertial scheme: speed only, any skin gives the same bits; overdamped: half of it bounds a jump substep, and below ~0.8 it moves t_inv at 3 %, so its preset sets 0.8: decision 0029)
            neighbour_skin: f64 = 0.2, "µm", (0 < v <= 10, " µm");
            /// the friction solve stops when no sphere's velocity moved by more than this (plus the relative part) since its laws were solved
            friction_tolerance: f64 = 0.1, "µm/h", (0 < v <= 1e4, " µm/h");
            /// relative part of the friction solve's tolerance: a sphere moving at |v| is converged within tolerance + this·|v|
            friction_relative_tolerance: f64 = 0.01, "-", (0 <= v <= 1);
            /// Gauss–Seidel sweeps of the friction solve at most per step (more: counted as unconverged)
            friction_max_sweeps: u32 = 200, "-", (1 <= v <= 1000000);
            /// over-relaxation ω of the friction solve's contact updates (1: Gauss–Seidel)
            friction_relaxation: f64 = 1.0, "-", (0 < v < 2);
            /// regulariser: viscous drag γ_n·v_z per sphere that makes vertical motion quasi-static (not in the paper; results must not depend on it)
            vertical_drag: f64 = 0.1, "nN·h/µm", (0 <= v <= 100, " nN·h/µm");
            /// axial compression of a cell the time-step guard allows for (its bending mode is faster by 1/(1 − ε))
            guard_compression: f64 = 0.6, "-", (0 <= v < 0.9);
            /// time-stepping scheme: Newton's equations with the mass m (symplectic Euler) or their m → 0 limit solved implicitly (backward Euler, adaptive step, no mass)
            scheme: Scheme = Scheme::Inertial, "inertial|overdamped";
            /// overdamped: smallest time step (a step that needs less is a numerical failure); the run starts with it
            dt_min: f64 = 2f64.powi(-22), "h", (0 < v <= 0.1, " h");
            /// overdamped: largest time step
            dt_max: f64 = 2f64.powi(-9), "h",
                (|c, v| v >= c.dynamics.dt_min && v <= 0.1,
                    "it must be at least dynamics.dt_min = {} h and at most 0.1 h (6 min: a colony doubles in 20)", c.dynamics.dt_min);
            /// overdamped: largest displacement of a sphere in one step, as a fraction of the sphere radius a (sets the step)
            step_displacement: f64 = 0.025, "-", (0 < v <= 0.5);
            /// overdamped: a sphere whose position moved less than this in a Newton iteration has converged whatever its velocity change (quasi-static jumps at short steps)
            position_tolerance: f64 = 1e-5, "µm", (0 < v <= 0.1, " µm: a tenth of a micron is no longer a converged position");
            /// overdamped: Newton iterations at most per step (more: the step is retried at dt/2)
            newton_max_iterations: u32 = 40, "-", (1 <= v <= 10000);
            /// overdamped: relative residual of the inner conjugate-gradient solve of each Newton iteration
            cg_tolerance: f64 = 1e-3, "-", (0 < v < 1);
            /// overdamped: conjugate-gradient iterations at most per Newton iteration
            cg_max_iterations: u32 = 400, "-", (1 <= v <= 100000);
            /// regulariser: viscous drag η·v_h per sphere on its horizontal velocity, both schemes (not in the paper; 0: none). A slide above the friction caps then moves at its excess force over η, and loses its kinetic energy within m/η (decision 0027)
            horizontal_drag: f64 = 0.0, "nN·h/µm",
                (|c, v| (0.0..=100.0).contains(&v) && (v == 0.0 || c.surface_friction.direction == FrictionDirection::Horizontal),
                    "it must lie in [0, 100] nN·h/µm, and be 0 with surface_friction.direction = {} (the drag acts on the horizontal velocity; set direction = horizontal)", name(&c.surface_friction.direction));
            /// overdamped: which spheres a quasi-static jump's substeps drag: every sphere, or only those of the cells that jump (the others take a plain step, so the jump's numerical drag does not slow the rest of the colony; at the preset's skin 0.8 it changes nothing measurable at 3 %, at skin 0.2 t_inv 3 min later at 2.2× the CPU; decisions 0028, 0029)
            jump_drag: JumpDrag = JumpDrag::Global, "global|local";
        }

        [start] StartConfig {
            /// one founder cell, or two colliding colonies
            founders: Founders = Founders::One, "one|two";
            /// distance between the two founders along x
            separation: f64 = 10.0, "µm",
                (|c, v| if c.start.founders == Founders::Two => v >= c.cell.birth_length && v <= 1000.0,
                    "the founders must not overlap: it must be at least cell.birth_length = {} µm (and at most 1000 µm)",
                    c.cell.birth_length);
            /// agarose loads ramped linearly from 0 over this time at the start (0: applied at once, the paper's model)
            load_ramp_min: f64 = 0.0, "min", (0 <= v <= 10000, " min");
        }

        [run] RunConfig {
            /// stop when the colony has this many cells (the paper's colonies invade below ≈ 600)
            max_cells: usize = 1000, "-", (1 <= v <= 10000000);
            /// stop at this simulated time
            max_minutes: f64 = 600.0, "min", (0 < v <= 1e6, " min");
            /// stop at the first invasion (false: continue to a limit)
            stop_at_invasion: bool = true, "bool";
            /// invasion when a sphere's gap to the glass exceeds this (d/2)
            invasion_gap: f64 = 0.7, "µm", (0 < v <= 100, " µm");
            /// simulated minutes between rows of timeseries.csv
            sample_interval_min: f64 = 1.0, "min", (0 < v <= 10000, " min");
            /// a sphere faster than this stops the run as a numerical failure (never an invasion); inertial scheme only
            failure_speed: f64 = 2.0e4, "µm/h", (0 < v <= 1e8, " µm/h");
            /// a bond strained beyond ±this stops the run as a numerical failure
            failure_strain: f64 = 0.9, "-", (0 < v < 1, ": a bond compressed by 1 has length 0");
        }
    }
}
