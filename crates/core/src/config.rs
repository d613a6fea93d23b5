//! Configuration: every number of MODEL.md as a named parameter, with the paper's values as the
//! built-in preset. Units: µm, h, kPa (force nN, mass nN·h²/µm); see `DOCS` for each key.
//!
//! Parsing is strict: unknown keys and wrong types are rejected by serde (`deny_unknown_fields`),
//! impossible values by [`Config::validate`], which names the key, the value and the allowed range.

use serde::{Deserialize, Serialize};
use std::fmt;

/// How a friction force behaves at low speed (MODEL.md M13).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FrictionScheme {
    /// Amontons/Coulomb with true stick: magnitude F while sliding, holds when the other forces are below F.
    Coulomb,
    /// F opposite to the start-of-step velocity, no stick (depends on m and dt: comparison only).
    Explicit,
    /// Viscous drag γ·v capped at the Coulomb force (a load-independent low-speed law).
    Regularized,
    /// Amontons k·N at every speed above the creep speed v_c, viscous k·N·|v|/v_c below it
    /// (a load-proportional low-speed law).
    RegularizedAmontons,
    /// Stokes drag: k replaced by κ·|v| with κ = k / v_ref (paper Appendix E).
    Stokes,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FrictionDirection {
    /// Opposes the horizontal velocity only.
    Horizontal,
    /// Opposes the full 3-d velocity ("opposite to its velocity").
    Full,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FrictionLaw {
    /// Paper Eq. (kk): k0·148/E_a up to the breakpoint concentration, constant above.
    Piecewise,
    /// k0·148/E_a for all concentrations.
    Inverse,
    /// k0.
    Constant,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RadiusDefinition {
    /// R = √(A/π) of the rasterised footprint.
    Area,
    /// Largest distance of a sphere centre from the colony centre, plus a.
    Extent,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GlassContactModulus {
    /// 1/E* = (1-ν²)/E_b + (1-ν²)/E_glass (M5).
    Combined,
    /// E_glass alone.
    Glass,
}

/// The direction of the glass contact force.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GlassForce {
    /// Along +z only (the paper's "equivalent forces"): not conservative on the corrugated
    /// glass.
    Vertical,
    /// Along ∇g = (−∂h/∂x, −∂h/∂y, 1), the gradient of the gap: the force of a potential, close
    /// to the surface normal (the corrugation's slope is 2πA/λ ≈ 0.06).
    Normal,
}

/// The distribution of a cell's growth-rate noise ξ (MODEL.md M3; decision 0014).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum NoiseDistribution {
    /// ξ ~ U[−w, w] (w = `cell.growth_noise`, the half-width).
    Uniform,
    /// ξ ~ N(0, w²) truncated at ±3w (w = `cell.growth_noise`, the standard deviation).
    Gaussian,
}

/// Where new sphere centres go at insertion and division (MODEL.md M3; decision 0003).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Resampling {
    /// Evenly in the material coordinate: keeps each bond's strain (no force spike).
    Material,
    /// Evenly by arc length along the centre-line (MODEL.md as written): equalises the strain.
    ArcLength,
}

/// How a mother's centre-line is shared between her daughters (MODEL.md M3; decision 0006).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Division {
    /// MODEL.md M3: daughters evenly on [0, L/2 − a] and [L/2 + a, L]; facing spheres just touch.
    Touching,
    /// Each daughter takes the mother's material for its rest length and keeps the mother's
    /// strain there; a compressed mother's facing end spheres overlap and the new end-to-end
    /// contact takes over the middle bond's load.
    KeepStrain,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Founders {
    One,
    Two,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CellConfig {
    pub diameter: f64,
    pub birth_length: f64,
    pub doubling_time_min: f64,
    pub growth_noise: f64,
    pub growth_noise_distribution: NoiseDistribution,
    pub spheres_at_birth: usize,
    pub sphere_mass: f64,
    pub youngs_modulus_kpa: f64,
    pub poisson_ratio: f64,
    pub resampling: Resampling,
    pub division: Division,
}

impl Default for CellConfig {
    fn default() -> Self {
        Self {
            diameter: 1.4,
            birth_length: 3.47,
            doubling_time_min: 20.0,
            growth_noise: 0.1,
            growth_noise_distribution: NoiseDistribution::Gaussian,
            spheres_at_birth: 8,
            sphere_mass: 4e-6,
            youngs_modulus_kpa: 375.0,
            poisson_ratio: 0.5,
            resampling: Resampling::Material,
            division: Division::Touching,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GlassConfig {
    pub amplitude: f64,
    pub wavelength: f64,
    pub youngs_modulus_kpa: f64,
    pub contact_modulus: GlassContactModulus,
    pub force: GlassForce,
}

impl Default for GlassConfig {
    fn default() -> Self {
        Self {
            amplitude: 0.01,
            wavelength: 1.0,
            youngs_modulus_kpa: 10_000.0,
            contact_modulus: GlassContactModulus::Glass,
            force: GlassForce::Vertical,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AgaroseConfig {
    pub concentration: f64,
    pub modulus_slope_kpa: f64,
    pub modulus_offset_kpa: f64,
    pub radial_multiplier: f64,
}

impl Default for AgaroseConfig {
    fn default() -> Self {
        Self {
            concentration: 2.5,
            modulus_slope_kpa: 216.0,
            modulus_offset_kpa: -176.0,
            radial_multiplier: 1.0,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SurfaceFrictionConfig {
    pub scheme: FrictionScheme,
    pub direction: FrictionDirection,
    pub law: FrictionLaw,
    pub k0: f64,
    pub alpha: f64,
    pub reference_modulus_kpa: f64,
    pub breakpoint_concentration: f64,
    pub stokes_reference_speed: f64,
    pub drag: f64,
    pub creep_speed: f64,
}

impl Default for SurfaceFrictionConfig {
    fn default() -> Self {
        Self {
            // The default preset (decisions 0007, 0016): capped viscous law.
            scheme: FrictionScheme::Regularized,
            direction: FrictionDirection::Horizontal,
            law: FrictionLaw::Piecewise,
            k0: 0.7,
            alpha: 1.0,
            reference_modulus_kpa: 148.0,
            breakpoint_concentration: 2.5,
            stokes_reference_speed: 10.0,
            drag: SURFACE_DRAG,
            creep_speed: 1.0,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CellFrictionConfig {
    pub scheme: FrictionScheme,
    pub mu: f64,
    pub stokes_reference_speed: f64,
    pub drag: f64,
    pub creep_speed: f64,
}

impl Default for CellFrictionConfig {
    fn default() -> Self {
        Self {
            scheme: FrictionScheme::Coulomb,
            mu: 0.3,
            stokes_reference_speed: 10.0,
            drag: 0.13,
            creep_speed: 0.01,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ColonyConfig {
    pub radius: RadiusDefinition,
    pub min_radius: f64,
    pub pixel_size: f64,
    pub geometry_interval: usize,
}

impl Default for ColonyConfig {
    fn default() -> Self {
        Self {
            radius: RadiusDefinition::Area,
            min_radius: 5.0,
            pixel_size: 0.2,
            geometry_interval: 64,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DynamicsConfig {
    pub dt: f64,
    pub max_omega_dt: f64,
    pub neighbour_skin: f64,
    pub friction_tolerance: f64,
    pub friction_relative_tolerance: f64,
    pub friction_max_sweeps: u32,
    pub friction_relaxation: f64,
    pub vertical_drag: f64,
    pub guard_compression: f64,
}

impl Default for DynamicsConfig {
    fn default() -> Self {
        Self {
            dt: 2f64.powi(-18),
            max_omega_dt: 1.5,
            neighbour_skin: 0.2,
            friction_tolerance: 0.1,
            friction_relative_tolerance: 0.01,
            friction_max_sweeps: 200,
            friction_relaxation: 1.0,
            vertical_drag: 0.1,
            guard_compression: 0.6,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StartConfig {
    pub founders: Founders,
    pub separation: f64,
    pub load_ramp_min: f64,
}

impl Default for StartConfig {
    fn default() -> Self {
        Self {
            founders: Founders::One,
            separation: 10.0,
            load_ramp_min: 0.0,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunConfig {
    pub max_cells: usize,
    pub max_minutes: f64,
    pub stop_at_invasion: bool,
    pub invasion_gap: f64,
    pub sample_interval_min: f64,
    pub failure_speed: f64,
    pub failure_strain: f64,
}

impl Default for RunConfig {
    fn default() -> Self {
        Self {
            max_cells: 1000,
            max_minutes: 600.0,
            stop_at_invasion: true,
            invasion_gap: 0.7,
            sample_interval_min: 1.0,
            failure_speed: 2.0e4,
            failure_strain: 0.9,
        }
    }
}

/// γ of the default preset, nN·h/µm per sphere: calibrated at C_a = 1.5 % with E_b = 375 kPa
/// and k₀ = 0.7 kept (decision 0007) under the soft glass and the creeping cell–cell friction
/// of that model; kept, not recalibrated, by decision 0016.
pub const SURFACE_DRAG: f64 = 0.07;

/// A named starting point for a configuration; a file's `preset = "…"` key or `--preset` picks one,
/// every other key then overrides it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// The default: the paper's model (MODEL.md, M5 as corrected) with the low-speed surface
    /// friction it leaves open fixed by a capped viscous law (decisions 0007, 0016).
    Regularized,
    /// MODEL.md read literally: Coulomb friction with true stick on the surfaces too (a lone
    /// cell is crushed by it at the small-colony loads: decision 0016).
    Literal,
}

impl Preset {
    pub const ALL: [Preset; 2] = [Preset::Regularized, Preset::Literal];

    pub fn config(self) -> Config {
        let mut c = Config::default();
        if self == Preset::Literal {
            c.surface_friction.scheme = FrictionScheme::Coulomb;
        }
        c
    }

    /// The preset of a document that may name one (`named`) when the caller may also give one
    /// (`given`, e.g. `--preset`): they must agree; neither gives the default.
    pub fn resolve(given: Option<Preset>, named: Option<&str>) -> Result<Preset, String> {
        let named = named.map(Preset::parse).transpose()?;
        match (given, named) {
            (Some(a), Some(b)) if a != b => Err(format!(
                "--preset {} disagrees with `preset = \"{}\"`; give one of them",
                crate::config::name(&a),
                crate::config::name(&b)
            )),
            (a, b) => Ok(a.or(b).unwrap_or(Preset::Regularized)),
        }
    }

    /// Reads a preset name; the error lists the names there are.
    pub fn parse(name: &str) -> Result<Self, String> {
        if name == "calibrated" {
            return Err("preset `calibrated` was retired on 2026-12-17: its γ was calibrated on a model with a soft glass and creeping cell–cell friction (decision 0016); `regularized` is the same law, not recalibrated".into());
        }
        Self::ALL
            .into_iter()
            .find(|p| crate::config::name(p) == name)
            .ok_or_else(|| {
                let names: Vec<String> = Self::ALL.iter().map(crate::config::name).collect();
                format!(
                    "preset `{name}` does not exist; the presets are {}",
                    names.join(", ")
                )
            })
    }
}

/// The complete model and run description. `Config::default()` is the default preset
/// ([`Preset::Regularized`]); [`Preset::Literal`] is MODEL.md read literally.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    pub seed: u64,
    pub cell: CellConfig,
    pub glass: GlassConfig,
    pub agarose: AgaroseConfig,
    pub surface_friction: SurfaceFrictionConfig,
    pub cell_friction: CellFrictionConfig,
    pub colony: ColonyConfig,
    pub dynamics: DynamicsConfig,
    pub start: StartConfig,
    pub run: RunConfig,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            seed: 1,
            cell: CellConfig::default(),
            glass: GlassConfig::default(),
            agarose: AgaroseConfig::default(),
            surface_friction: SurfaceFrictionConfig::default(),
            cell_friction: CellFrictionConfig::default(),
            colony: ColonyConfig::default(),
            dynamics: DynamicsConfig::default(),
            start: StartConfig::default(),
            run: RunConfig::default(),
        }
    }
}

/// (dotted key, unit, meaning) for every configuration key; `microcolony config` prints these.
pub const DOCS: &[(&str, &str, &str)] = &[
    (
        "seed",
        "-",
        "seed of the run's random stream (orientation, growth noise)",
    ),
    (
        "cell.diameter",
        "µm",
        "cell diameter d = 2a (sphere diameter, colony height)",
    ),
    (
        "cell.birth_length",
        "µm",
        "rest length ℓ_b at birth, tip to tip; division at 2ℓ_b",
    ),
    (
        "cell.doubling_time_min",
        "min",
        "mean doubling time τ of the rest length",
    ),
    (
        "cell.growth_noise",
        "-",
        "width of the growth-rate noise ξ (rate ∝ 1+ξ): half-width (uniform) or SD (gaussian)",
    ),
    (
        "cell.growth_noise_distribution",
        "uniform|gaussian",
        "distribution of ξ, drawn once per cell at birth (gaussian truncated at ±3 SD)",
    ),
    (
        "cell.spheres_at_birth",
        "-",
        "spheres per newborn cell (one more per ℓ_b/8 of growth)",
    ),
    (
        "cell.sphere_mass",
        "nN·h²/µm",
        "mass m of one sphere (artificial; results must not depend on it)",
    ),
    (
        "cell.youngs_modulus_kpa",
        "kPa",
        "Young's modulus E_b of a cell (beam and Hertz contacts)",
    ),
    (
        "cell.poisson_ratio",
        "-",
        "Poisson ratio ν of cells and glass in the Hertz contact modulus",
    ),
    (
        "cell.resampling",
        "material|arc_length",
        "placement of sphere centres at insertion (material keeps the strain profile)",
    ),
    (
        "cell.division",
        "touching|keep_strain",
        "daughters' placement: facing spheres touching (M3) or keeping the mother's strain",
    ),
    (
        "glass.amplitude",
        "µm",
        "amplitude A of the glass height modulation A·sin(2πx/λ)·sin(2πy/λ)",
    ),
    (
        "glass.wavelength",
        "µm",
        "period λ of the glass height modulation",
    ),
    (
        "glass.youngs_modulus_kpa",
        "kPa",
        "Young's modulus of the glass (10 MPa in the paper)",
    ),
    (
        "glass.contact_modulus",
        "combined|glass",
        "glass contact modulus: E_glass alone (M5, the paper's reading) or the combined E*_g (the earlier misreading)",
    ),
    (
        "glass.force",
        "vertical|normal",
        "direction of the glass contact force: +z only, or along the gradient of the gap (conservative)",
    ),
    ("agarose.concentration", "%wt", "agarose concentration C_a"),
    (
        "agarose.modulus_slope_kpa",
        "kPa/%",
        "slope of E_a(C_a) = slope·C_a + offset",
    ),
    (
        "agarose.modulus_offset_kpa",
        "kPa",
        "offset of E_a(C_a) = slope·C_a + offset",
    ),
    (
        "agarose.radial_multiplier",
        "-",
        "λ_rad, multiplier of the radial edge compression (10: radial-dominant)",
    ),
    (
        "surface_friction.scheme",
        "coulomb|explicit|regularized|regularized_amontons|stokes",
        "low-speed law of the agarose/glass friction (M13)",
    ),
    (
        "surface_friction.direction",
        "horizontal|full",
        "friction opposes the horizontal or the full velocity",
    ),
    (
        "surface_friction.law",
        "piecewise|inverse|constant",
        "k(C_a) law (M6)",
    ),
    (
        "surface_friction.k0",
        "-",
        "friction coefficient k at the reference modulus",
    ),
    (
        "surface_friction.alpha",
        "-",
        "exponent α of f_r = k·f_z^α·E_a^(1-α), in (0, 1]",
    ),
    (
        "surface_friction.reference_modulus_kpa",
        "kPa",
        "E_a at which k = k0 (148 kPa = 1.5 %)",
    ),
    (
        "surface_friction.breakpoint_concentration",
        "%wt",
        "C_a above which the piecewise k is constant",
    ),
    (
        "surface_friction.stokes_reference_speed",
        "µm/h",
        "v_ref of the Stokes scheme: κ = k / v_ref",
    ),
    (
        "surface_friction.drag",
        "nN·h/µm",
        "γ per sphere of the regularized scheme (drag capped at the Coulomb force)",
    ),
    (
        "surface_friction.creep_speed",
        "µm/h",
        "v_c of the regularized_amontons scheme: k·N·|v|/v_c below it, k·N above",
    ),
    (
        "cell_friction.scheme",
        "coulomb|explicit|regularized|regularized_amontons|stokes",
        "low-speed law of the cell–cell friction",
    ),
    (
        "cell_friction.mu",
        "-",
        "cell–cell friction coefficient μ_cc",
    ),
    (
        "cell_friction.stokes_reference_speed",
        "µm/h",
        "v_ref of the Stokes scheme for cell–cell friction",
    ),
    (
        "cell_friction.drag",
        "nN·h/µm",
        "γ per contact of the regularized scheme for cell–cell friction",
    ),
    (
        "cell_friction.creep_speed",
        "µm/h",
        "v_c of the regularized_amontons scheme for cell–cell friction",
    ),
    (
        "colony.radius",
        "area|extent",
        "colony radius: √(A/π) of the footprint, or the extent of the spheres",
    ),
    (
        "colony.min_radius",
        "µm",
        "R₀: the agarose forces use R_eff = max(R, R₀)",
    ),
    (
        "colony.pixel_size",
        "µm",
        "pixel of the rasterised footprint",
    ),
    (
        "colony.geometry_interval",
        "steps",
        "steps between refreshes of the colony geometry (footprint, centre, R, periphery)",
    ),
    ("dynamics.dt", "h", "time step (2^-18 h by default; the paper used 2^-18 to 2^-16 h)"),
    (
        "dynamics.max_omega_dt",
        "-",
        "largest ω·dt allowed for the fastest axial mode √(4·k_s,max/m)",
    ),
    (
        "dynamics.neighbour_skin",
        "µm",
        "Verlet skin of the neighbour list (speed only: any skin gives the same bits)",
    ),
    (
        "dynamics.friction_tolerance",
        "µm/h",
        "the friction solve stops when no sphere's velocity moved by more than this (plus the relative part) since its laws were solved",
    ),
    (
        "dynamics.friction_relative_tolerance",
        "-",
        "relative part of the friction solve's tolerance: a sphere moving at |v| is converged within tolerance + this·|v|",
    ),
    (
        "dynamics.friction_max_sweeps",
        "-",
        "Gauss–Seidel sweeps of the friction solve at most per step (more: counted as unconverged)",
    ),
    (
        "dynamics.friction_relaxation",
        "-",
        "over-relaxation ω of the friction solve's contact updates (1: Gauss–Seidel)",
    ),
    (
        "dynamics.vertical_drag",
        "nN·h/µm",
        "regulariser: viscous drag γ_n·v_z per sphere that makes vertical motion quasi-static (not in the paper; results must not depend on it)",
    ),
    (
        "dynamics.guard_compression",
        "-",
        "axial compression of a cell the time-step guard allows for (its bending mode is faster by 1/(1 − ε))",
    ),
    (
        "start.founders",
        "one|two",
        "one founder cell, or two colliding colonies",
    ),
    (
        "start.separation",
        "µm",
        "distance between the two founders along x",
    ),
    (
        "start.load_ramp_min",
        "min",
        "agarose loads ramped linearly from 0 over this time at the start (0: applied at once, the paper's model)",
    ),
    (
        "run.max_cells",
        "-",
        "stop when the colony has this many cells (the paper's colonies invade below ≈ 600)",
    ),
    ("run.max_minutes", "min", "stop at this simulated time"),
    (
        "run.stop_at_invasion",
        "bool",
        "stop at the first invasion (false: continue to a limit)",
    ),
    (
        "run.invasion_gap",
        "µm",
        "invasion when a sphere's gap to the glass exceeds this (d/2)",
    ),
    (
        "run.sample_interval_min",
        "min",
        "simulated minutes between rows of timeseries.csv",
    ),
    (
        "run.failure_speed",
        "µm/h",
        "a sphere faster than this stops the run as a numerical failure (never an invasion)",
    ),
    (
        "run.failure_strain",
        "-",
        "a bond strained beyond ±this stops the run as a numerical failure",
    ),
];

/// A configuration value outside what the model allows.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigError {
    pub key: String,
    pub value: String,
    pub allowed: String,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "configuration key `{}` has the value {}, but {}; change it in the TOML file or with --set {}=...",
            self.key, self.value, self.allowed, self.key
        )
    }
}

impl std::error::Error for ConfigError {}

fn check(key: &str, value: f64, ok: bool, allowed: &str) -> Result<(), ConfigError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(ConfigError {
            key: key.into(),
            value: format!("{value}"),
            allowed: allowed.into(),
        })
    }
}

fn positive(key: &str, v: f64) -> Result<(), ConfigError> {
    check(key, v, v > 0.0, "it must be a positive number")
}

fn non_negative(key: &str, v: f64) -> Result<(), ConfigError> {
    check(key, v, v >= 0.0, "it must be zero or positive")
}

impl Config {
    /// Parses a TOML document on top of a preset: its `preset = "…"` key if it has one, else the
    /// default; keys not given keep the preset's value.
    pub fn from_toml_str(text: &str) -> Result<Self, String> {
        Self::from_toml_str_on(None, text)
    }

    /// As [`Config::from_toml_str`], starting from `given` (e.g. `--preset`); a document that
    /// also names a preset must name the same one ([`Preset::resolve`]).
    pub fn from_toml_str_on(given: Option<Preset>, text: &str) -> Result<Self, String> {
        let mut table: toml::Table = toml::from_str(text)
            .map_err(|e| format!("the configuration could not be read: {e}"))?;
        let named = match table.remove("preset") {
            None => None,
            Some(toml::Value::String(s)) => Some(s),
            Some(v) => return Err(format!("`preset` must be a name in quotes, got {v}")),
        };
        let preset = Preset::resolve(given, named.as_deref())?;
        // Strict parse of the document alone first, with its top-level `preset` line blanked so
        // that serde names unknown keys and bad types with their own line numbers; then the same
        // keys laid over the preset.
        let mut top_level = true;
        let own: String = text
            .lines()
            .map(|l| {
                let t = l.trim_start();
                top_level &= !t.starts_with('[');
                let is_preset = t
                    .strip_prefix("preset")
                    .is_some_and(|r| r.trim_start().starts_with('='));
                if top_level && is_preset {
                    "\n".to_string()
                } else {
                    format!("{l}\n")
                }
            })
            .collect();
        toml::from_str::<Config>(&own)
            .map_err(|e| format!("the configuration could not be read: {e}"))?;
        let mut root = toml::Value::try_from(preset.config()).map_err(|e| e.to_string())?;
        merge(&mut root, toml::Value::Table(table));
        root.try_into::<Config>()
            .map_err(|e| format!("the configuration could not be read: {e}"))
    }

    /// TOML of the complete configuration.
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("a Config always serialises")
    }

    /// One line naming every choice of MODEL.md M13 and the numerics that produced a result.
    pub fn variant(&self) -> String {
        let sf = &self.surface_friction;
        let cf = &self.cell_friction;
        let law_detail = |scheme: FrictionScheme, drag: f64, creep: f64| match scheme {
            FrictionScheme::Regularized => format!(" (drag {drag})"),
            FrictionScheme::RegularizedAmontons => format!(" (creep speed {creep})"),
            _ => String::new(),
        };
        format!(
            "surface_friction.scheme={}{}, direction={}, law={}, k0={}, alpha={}; cell_friction.scheme={}{}, mu={}; colony.radius={}, min_radius={}; glass.contact_modulus={}, E_glass={}, force={}; cell.E_b={}, resampling={}, division={}, growth_noise={} {}; dynamics.vertical_drag={}, friction_tolerance={}+{}·|v|; dt=2^{:.1} h, m={}",
            name(&sf.scheme),
            law_detail(sf.scheme, sf.drag, sf.creep_speed),
            name(&sf.direction),
            name(&sf.law),
            sf.k0,
            sf.alpha,
            name(&cf.scheme),
            law_detail(cf.scheme, cf.drag, cf.creep_speed),
            cf.mu,
            name(&self.colony.radius),
            self.colony.min_radius,
            name(&self.glass.contact_modulus),
            self.glass.youngs_modulus_kpa,
            name(&self.glass.force),
            self.cell.youngs_modulus_kpa,
            name(&self.cell.resampling),
            name(&self.cell.division),
            self.cell.growth_noise,
            name(&self.cell.growth_noise_distribution),
            self.dynamics.vertical_drag,
            self.dynamics.friction_tolerance,
            self.dynamics.friction_relative_tolerance,
            self.dynamics.dt.log2(),
            self.cell.sphere_mass,
        )
    }

    /// Agarose Young's modulus E_a(C_a) (kPa).
    pub fn agarose_modulus(&self) -> f64 {
        self.agarose.modulus_slope_kpa * self.agarose.concentration
            + self.agarose.modulus_offset_kpa
    }

    /// Surface friction coefficient k(C_a) of the chosen law (dimensionless).
    pub fn friction_coefficient(&self) -> f64 {
        let sf = &self.surface_friction;
        let ea = self.agarose_modulus();
        match sf.law {
            FrictionLaw::Constant => sf.k0,
            FrictionLaw::Inverse => sf.k0 * sf.reference_modulus_kpa / ea,
            FrictionLaw::Piecewise => {
                let c = self.agarose.concentration.min(sf.breakpoint_concentration);
                let ea_c = self.agarose.modulus_slope_kpa * c + self.agarose.modulus_offset_kpa;
                sf.k0 * sf.reference_modulus_kpa / ea_c
            }
        }
    }

    /// Sphere radius a (µm).
    pub fn sphere_radius(&self) -> f64 {
        0.5 * self.cell.diameter
    }

    /// Largest number of spheres a cell reaches (just before division): 2·n_b − 1.
    pub fn max_spheres(&self) -> usize {
        2 * self.cell.spheres_at_birth - 1
    }

    /// Smallest rest spacing of consecutive sphere centres over a cell cycle (at birth).
    pub fn min_rest_spacing(&self) -> f64 {
        let nb = self.cell.spheres_at_birth as f64;
        // Just after each insertion the spacing is (ℓ_b(1+j/n_b) − d)/(n_b + j − 1); the minimum
        // over j is at j = 0 for the paper's numbers, but take the minimum honestly.
        (0..self.cell.spheres_at_birth)
            .map(|j| {
                let l = self.cell.birth_length * (1.0 + j as f64 / nb);
                (l - self.cell.diameter) / (nb + j as f64 - 1.0)
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// Fastest axial mode ω = √(4·k_s,max/m) (1/h), the M7 estimate.
    pub fn omega_axial(&self) -> f64 {
        let a = self.sphere_radius();
        let ks =
            self.cell.youngs_modulus_kpa * std::f64::consts::PI * a * a / self.min_rest_spacing();
        crate::integrator::omega_chain(ks, self.cell.sphere_mass)
    }

    /// Fastest bending (zig-zag) mode ω = √(16·κ/(b²·m)), κ = E_b·I/b (1/h).
    pub fn omega_bending(&self) -> f64 {
        let a = self.sphere_radius();
        let b = self.min_rest_spacing();
        let ei = self.cell.youngs_modulus_kpa * std::f64::consts::PI * a.powi(4) / 4.0;
        (16.0 * ei / (b * b * b * self.cell.sphere_mass)).sqrt()
    }

    /// The largest vertical agarose load one sphere can carry (nN), for the time-step guard:
    /// the load at the disk's clamped edge, r = R − d/2, of the smallest colony (one cell at
    /// birth, or R₀), with the largest area per sphere of a cell cycle stretched by
    /// `run.failure_strain`.
    pub fn largest_sphere_load(&self) -> f64 {
        let c = &self.cell;
        let d = c.diameter;
        let capsule = |l: f64| (l - d) * d + std::f64::consts::PI * 0.25 * d * d;
        let nb = c.spheres_at_birth;
        let aps = (0..nb)
            .map(|j| {
                // Just before sphere nb + j + 1 is inserted, or before division.
                let l = c.birth_length * (1.0 + (j + 1) as f64 / nb as f64);
                capsule(l * (1.0 + self.run.failure_strain)) / (nb + j) as f64
            })
            .fold(0.0, f64::max);
        let r = (capsule(c.birth_length) / std::f64::consts::PI)
            .sqrt()
            .max(self.colony.min_radius);
        let edge = (r - 0.5 * d).max(0.0);
        aps * self.agarose_modulus() * d / (std::f64::consts::PI * (r * r - edge * edge).sqrt())
    }

    /// The glass contact's mode ω = √(k_g/m) at twice [`Config::largest_sphere_load`] (the
    /// load of a sphere that also bears a neighbour's push), k_g = dF/dδ of the Hertz law (1/h).
    pub fn omega_glass(&self) -> f64 {
        (self.glass_stiffness_at(2.0 * self.largest_sphere_load()) / self.cell.sphere_mass).sqrt()
    }

    /// The glass contact's stiffness dF/dδ under a load of `load` nN (nN/µm): for
    /// F = C·δ^(3/2), C = (4/3)·E_g·√a, it is (3/2)·C^(2/3)·F^(1/3).
    pub fn glass_stiffness_at(&self, load: f64) -> f64 {
        let c = 4.0 / 3.0 * self.glass_contact_modulus() * self.sphere_radius().sqrt();
        1.5 * c.powf(2.0 / 3.0) * load.max(0.0).powf(1.0 / 3.0)
    }

    /// The modulus E_g of the glass contact (kPa): E_glass, or the combined modulus.
    pub fn glass_contact_modulus(&self) -> f64 {
        match self.glass.contact_modulus {
            GlassContactModulus::Combined => {
                let nu2 = 1.0 - self.cell.poisson_ratio.powi(2);
                1.0 / (nu2 / self.cell.youngs_modulus_kpa + nu2 / self.glass.youngs_modulus_kpa)
            }
            GlassContactModulus::Glass => self.glass.youngs_modulus_kpa,
        }
    }

    /// The cell–cell Hertz contact's mode ω = √(2k/m) at an overlap of a/2 (1/h).
    pub fn omega_contact(&self) -> f64 {
        let a = self.sphere_radius();
        let e = crate::forces::hertz::contact_modulus(
            self.cell.youngs_modulus_kpa,
            self.cell.poisson_ratio,
        );
        // F = (4/3)·E*·√(a/2)·δ^(3/2): dF/dδ = 2·E*·√(a/2)·√δ.
        let k = 2.0 * e * (0.5 * a).sqrt() * (0.5 * a).sqrt();
        (2.0 * k / self.cell.sphere_mass).sqrt()
    }

    /// Checks every value against what the model allows.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let c = &self.cell;
        positive("cell.diameter", c.diameter)?;
        check(
            "cell.birth_length",
            c.birth_length,
            c.birth_length > c.diameter,
            &format!("it must exceed cell.diameter = {} µm", c.diameter),
        )?;
        positive("cell.doubling_time_min", c.doubling_time_min)?;
        let noise_limit = match c.growth_noise_distribution {
            NoiseDistribution::Uniform => 1.0,
            // Truncated at ±3 SD: 1 + ξ stays positive.
            NoiseDistribution::Gaussian => 1.0 / 3.0,
        };
        check(
            "cell.growth_noise",
            c.growth_noise,
            c.growth_noise >= 0.0 && c.growth_noise < noise_limit,
            &format!(
                "it must lie in [0, {noise_limit:.4}) for the {} distribution, so that every growth rate stays positive",
                name(&c.growth_noise_distribution)
            ),
        )?;
        check(
            "cell.spheres_at_birth",
            c.spheres_at_birth as f64,
            (2..=32).contains(&c.spheres_at_birth),
            "it must lie in 2..=32",
        )?;
        positive("cell.sphere_mass", c.sphere_mass)?;
        positive("cell.youngs_modulus_kpa", c.youngs_modulus_kpa)?;
        check(
            "cell.poisson_ratio",
            c.poisson_ratio,
            (0.0..=0.5).contains(&c.poisson_ratio),
            "it must lie in [0, 0.5]",
        )?;
        non_negative("glass.amplitude", self.glass.amplitude)?;
        positive("glass.wavelength", self.glass.wavelength)?;
        positive("glass.youngs_modulus_kpa", self.glass.youngs_modulus_kpa)?;
        let ea = self.agarose_modulus();
        check(
            "agarose.concentration",
            self.agarose.concentration,
            ea > 0.0,
            &format!(
                "E_a = {}·C_a + {} kPa must be positive, so C_a must exceed {:.4} %",
                self.agarose.modulus_slope_kpa,
                self.agarose.modulus_offset_kpa,
                -self.agarose.modulus_offset_kpa / self.agarose.modulus_slope_kpa
            ),
        )?;
        non_negative("agarose.radial_multiplier", self.agarose.radial_multiplier)?;
        non_negative("dynamics.vertical_drag", self.dynamics.vertical_drag)?;
        let sf = &self.surface_friction;
        non_negative("surface_friction.k0", sf.k0)?;
        check(
            "surface_friction.alpha",
            sf.alpha,
            sf.alpha > 0.0 && sf.alpha <= 1.0,
            "it must lie in (0, 1]",
        )?;
        positive(
            "surface_friction.reference_modulus_kpa",
            sf.reference_modulus_kpa,
        )?;
        if sf.law == FrictionLaw::Piecewise {
            let eb = self.agarose.modulus_slope_kpa * sf.breakpoint_concentration
                + self.agarose.modulus_offset_kpa;
            check(
                "surface_friction.breakpoint_concentration",
                sf.breakpoint_concentration,
                eb > 0.0,
                "E_a at the breakpoint must be positive",
            )?;
        }
        positive(
            "surface_friction.stokes_reference_speed",
            sf.stokes_reference_speed,
        )?;
        non_negative("surface_friction.drag", sf.drag)?;
        non_negative("cell_friction.mu", self.cell_friction.mu)?;
        positive(
            "cell_friction.stokes_reference_speed",
            self.cell_friction.stokes_reference_speed,
        )?;
        non_negative("cell_friction.drag", self.cell_friction.drag)?;
        positive("surface_friction.creep_speed", sf.creep_speed)?;
        positive("cell_friction.creep_speed", self.cell_friction.creep_speed)?;
        positive(
            "dynamics.friction_tolerance",
            self.dynamics.friction_tolerance,
        )?;
        non_negative(
            "dynamics.friction_relative_tolerance",
            self.dynamics.friction_relative_tolerance,
        )?;
        check(
            "dynamics.friction_max_sweeps",
            self.dynamics.friction_max_sweeps as f64,
            self.dynamics.friction_max_sweeps >= 1,
            "it must be at least 1",
        )?;
        non_negative("colony.min_radius", self.colony.min_radius)?;
        check(
            "colony.pixel_size",
            self.colony.pixel_size,
            self.colony.pixel_size > 0.0 && self.colony.pixel_size <= 0.5 * c.diameter,
            &format!("it must lie in (0, d/2 = {}] µm", 0.5 * c.diameter),
        )?;
        check(
            "colony.geometry_interval",
            self.colony.geometry_interval as f64,
            self.colony.geometry_interval >= 1,
            "it must be at least 1 step",
        )?;
        positive("dynamics.max_omega_dt", self.dynamics.max_omega_dt)?;
        positive("dynamics.dt", self.dynamics.dt)?;
        let w = self.omega_axial();
        let limit = self.dynamics.max_omega_dt / w;
        check(
            "dynamics.dt",
            self.dynamics.dt,
            w * self.dynamics.dt <= self.dynamics.max_omega_dt,
            &format!(
                "with m = {} nN·h²/µm the fastest axial mode has ω = {:.4e} /h, so ω·dt = {:.3} exceeds dynamics.max_omega_dt = {}; dt must be at most {:.4e} h (or raise the mass)",
                c.sphere_mass, w, w * self.dynamics.dt, self.dynamics.max_omega_dt, limit
            ),
        )?;
        // Symplectic Euler diverges for ω·dt ≥ 2: the bending zig-zag mode must stay below that
        // hard limit too, in a cell compressed by `guard_compression` (its bonds shorter by
        // that share, its zig-zag faster by 1/(1 − ε)): decisions 0002 and 0013.
        check(
            "dynamics.guard_compression",
            self.dynamics.guard_compression,
            (0.0..0.9).contains(&self.dynamics.guard_compression),
            "it must lie in [0, 0.9)",
        )?;
        let eps = self.dynamics.guard_compression;
        let wb = self.omega_bending() / (1.0 - eps);
        check(
            "dynamics.dt",
            self.dynamics.dt,
            wb * self.dynamics.dt < 1.9,
            &format!(
                "the fastest bending (zig-zag) mode of a cell compressed by {eps} (dynamics.guard_compression; daughters of compressed mothers start so) has ω = {:.4e} /h with m = {} nN·h²/µm, so ω·dt = {:.3} is at the symplectic-Euler stability limit 2; dt must be below {:.4e} h (or raise cell.sphere_mass by (ω·dt/1.9)² = {:.2})",
                wb,
                c.sphere_mass,
                wb * self.dynamics.dt,
                1.9 / wb,
                (wb * self.dynamics.dt / 1.9).powi(2)
            ),
        )?;
        check(
            "dynamics.friction_relaxation",
            self.dynamics.friction_relaxation,
            self.dynamics.friction_relaxation > 0.0 && self.dynamics.friction_relaxation < 2.0,
            "it must lie in (0, 2)",
        )?;
        // The contacts' stiffest modes under the guard of the axial mode (decision 0013).
        for (what, w) in [
            (
                format!(
                    "the glass contact (glass.contact_modulus = {}, E_glass = {} kPa) under the largest agarose load a sphere can carry ({:.0} nN, twice it for the guard)",
                    name(&self.glass.contact_modulus),
                    self.glass.youngs_modulus_kpa,
                    self.largest_sphere_load()
                ),
                self.omega_glass(),
            ),
            (
                "a cell–cell Hertz contact at an overlap of a/2".to_string(),
                self.omega_contact(),
            ),
        ] {
            check(
                "dynamics.dt",
                self.dynamics.dt,
                w * self.dynamics.dt <= self.dynamics.max_omega_dt,
                &format!(
                    "{what} has ω = {w:.4e} /h with m = {} nN·h²/µm, so ω·dt = {:.3} exceeds dynamics.max_omega_dt = {}; dt must be at most {:.4e} h (or raise cell.sphere_mass)",
                    c.sphere_mass,
                    w * self.dynamics.dt,
                    self.dynamics.max_omega_dt,
                    self.dynamics.max_omega_dt / w
                ),
            )?;
        }
        positive("dynamics.neighbour_skin", self.dynamics.neighbour_skin)?;
        if self.start.founders == Founders::Two {
            check(
                "start.separation",
                self.start.separation,
                self.start.separation >= c.birth_length,
                &format!(
                    "the founders must not overlap: it must be at least cell.birth_length = {} µm",
                    c.birth_length
                ),
            )?;
        }
        non_negative("start.load_ramp_min", self.start.load_ramp_min)?;
        check(
            "run.max_cells",
            self.run.max_cells as f64,
            self.run.max_cells >= 1,
            "it must be at least 1",
        )?;
        positive("run.max_minutes", self.run.max_minutes)?;
        positive("run.invasion_gap", self.run.invasion_gap)?;
        positive("run.sample_interval_min", self.run.sample_interval_min)?;
        positive("run.failure_speed", self.run.failure_speed)?;
        check(
            "run.failure_strain",
            self.run.failure_strain,
            self.run.failure_strain > 0.0 && self.run.failure_strain < 1.0,
            "it must lie in (0, 1): a bond compressed by 1 has length 0",
        )?;
        Ok(())
    }

    /// The one layering of a configuration every caller uses: the preset (`given`, else the
    /// document's `preset = "…"`, else the default), then the TOML document `file` = (its name
    /// for messages, its text) if any, then each `--set key=value` in order. Not validated
    /// (callers may still change keys).
    pub fn layered(
        given: Option<Preset>,
        file: Option<(&str, &str)>,
        sets: &[String],
    ) -> Result<Self, String> {
        let mut config = match file {
            Some((name, text)) => {
                Self::from_toml_str_on(given, text).map_err(|e| format!("{name}: {e}"))?
            }
            None => given.unwrap_or(Preset::Regularized).config(),
        };
        for s in sets {
            config = config.with_override(s)?;
        }
        Ok(config)
    }

    /// Sets one dotted key (`section.key`) from a TOML literal (a bare word is read as a string).
    pub fn with_override(&self, assignment: &str) -> Result<Self, String> {
        let (key, raw) = assignment
            .split_once('=')
            .ok_or_else(|| format!("--set expects key=value, got `{assignment}`"))?;
        let key = key.trim();
        let raw = raw.trim();
        let value: toml::Value = toml::from_str::<toml::Table>(&format!("v = {raw}"))
            .ok()
            .and_then(|t| t.get("v").cloned())
            .unwrap_or_else(|| toml::Value::String(raw.to_string()));
        let mut root = toml::Value::try_from(self).map_err(|e| e.to_string())?;
        let parts: Vec<&str> = key.split('.').collect();
        let mut node = &mut root;
        for (i, p) in parts.iter().enumerate() {
            let table = node.as_table_mut().ok_or_else(|| {
                format!("configuration key `{key}` does not exist (`{p}` is not a section)")
            })?;
            if i + 1 == parts.len() {
                if !table.contains_key(*p) {
                    return Err(unknown_key_message(key));
                }
                table.insert((*p).to_string(), value.clone());
                break;
            }
            node = table.get_mut(*p).ok_or_else(|| unknown_key_message(key))?;
        }
        root.try_into::<Config>()
            .map_err(|e| format!("--set {key}={raw}: {e}"))
    }
}

/// Lays `top` over `base`, table by table.
fn merge(base: &mut toml::Value, top: toml::Value) {
    match (base, top) {
        (toml::Value::Table(b), toml::Value::Table(t)) => {
            for (k, v) in t {
                match b.get_mut(&k) {
                    Some(slot) => merge(slot, v),
                    None => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (slot, v) => *slot = v,
    }
}

/// The serde (TOML) spelling of an enum value.
pub fn name<T: Serialize>(v: &T) -> String {
    match toml::Value::try_from(v) {
        Ok(toml::Value::String(s)) => s,
        Ok(v) => v.to_string(),
        Err(_) => "?".into(),
    }
}

fn unknown_key_message(key: &str) -> String {
    format!(
        "configuration key `{key}` does not exist; `microcolony config` lists every key with its unit"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_differ_only_in_the_low_speed_surface_friction() {
        let lit = Preset::Literal.config();
        let cal = Preset::Regularized.config();
        assert_eq!(cal, Config::default());
        assert_eq!(lit.surface_friction.scheme, FrictionScheme::Coulomb);
        assert_eq!(cal.surface_friction.scheme, FrictionScheme::Regularized);
        assert_eq!(cal.surface_friction.drag, SURFACE_DRAG);
        let mut back = cal.clone();
        back.surface_friction.scheme = FrictionScheme::Coulomb;
        assert_eq!(back, lit);
        let c = Config::from_toml_str("preset = \"literal\"\n[cell]\ndiameter = 1.2\n").unwrap();
        assert_eq!(c.surface_friction.scheme, FrictionScheme::Coulomb);
        assert_eq!(c.cell.diameter, 1.2);
        let c = Config::from_toml_str("[surface_friction]\nk0 = 0.5\n").unwrap();
        assert_eq!(c.surface_friction.scheme, FrictionScheme::Regularized);
        let c = Config::from_toml_str_on(Some(Preset::Literal), "[surface_friction]\nk0 = 0.5\n")
            .unwrap();
        assert_eq!(c.surface_friction.scheme, FrictionScheme::Coulomb);
        assert_eq!(c.surface_friction.k0, 0.5);
        let e = Config::from_toml_str("preset = \"literal\"\n[cell]\ndiamter = 1.0\n").unwrap_err();
        assert!(e.contains("line 3") && e.contains("diamter"), "{e}");
        let e = Config::from_toml_str_on(Some(Preset::Regularized), "preset = \"literal\"\n")
            .unwrap_err();
        assert!(e.contains("disagrees"), "{e}");
        let e = Preset::parse("calibrated").unwrap_err();
        assert!(e.contains("retired") && e.contains("regularized"), "{e}");
        let e = Config::from_toml_str("preset = \"paper\"\n").unwrap_err();
        assert!(
            e.contains("paper") && e.contains("regularized, literal"),
            "{e}"
        );
    }

    #[test]
    fn paper_values_are_the_defaults() {
        let c = Config::default();
        assert!((c.agarose_modulus() - 364.0).abs() < 1e-9);
        let mut c15 = c.clone();
        c15.agarose.concentration = 1.5;
        assert!((c15.agarose_modulus() - 148.0).abs() < 1e-9);
        assert!((c15.friction_coefficient() - 0.7).abs() < 1e-12);
        let mut c4 = c.clone();
        c4.agarose.concentration = 4.0;
        assert!((c4.friction_coefficient() - 0.7 * 148.0 / 364.0).abs() < 1e-12);
        c4.surface_friction.law = FrictionLaw::Inverse;
        assert!((c4.friction_coefficient() - 0.7 * 148.0 / 688.0).abs() < 1e-12);
        c.validate().unwrap();
    }

    #[test]
    fn every_key_is_documented_and_every_doc_is_a_key() {
        let v = toml::Value::try_from(Config::default()).unwrap();
        let mut keys = Vec::new();
        for (k, val) in v.as_table().unwrap() {
            match val.as_table() {
                Some(t) => keys.extend(t.keys().map(|s| format!("{k}.{s}"))),
                None => keys.push(k.clone()),
            }
        }
        let docs: Vec<&str> = DOCS.iter().map(|d| d.0).collect();
        for k in &keys {
            assert!(docs.contains(&k.as_str()), "undocumented key {k}");
        }
        assert_eq!(keys.len(), docs.len());
    }

    #[test]
    fn unknown_keys_and_bad_values_are_named() {
        let e = Config::from_toml_str("[cell]\ndiamter = 1.0\n").unwrap_err();
        assert!(e.contains("diamter"), "{e}");
        let e = Config::from_toml_str("[cell]\ndiameter = \"wide\"\n").unwrap_err();
        assert!(e.contains("diameter") || e.contains("invalid type"), "{e}");
        let c = Config::default()
            .with_override("surface_friction.alpha=1.5")
            .unwrap();
        let e = c.validate().unwrap_err();
        assert_eq!(e.key, "surface_friction.alpha");
        assert!(e.to_string().contains("(0, 1]"));
        let c = Config::default()
            .with_override("cell.youngs_modulus_kpa=-3")
            .unwrap();
        assert_eq!(c.validate().unwrap_err().key, "cell.youngs_modulus_kpa");
        let c = Config::default().with_override("dynamics.dt=1e-4").unwrap();
        let e = c.validate().unwrap_err();
        assert_eq!(e.key, "dynamics.dt");
        assert!(e.to_string().contains("ω"), "{e}");
        assert!(Config::default().with_override("cell.nonsense=3").is_err());
        assert!(Config::default()
            .with_override("surface_friction.scheme=sticky")
            .is_err());
        let c = Config::default()
            .with_override("surface_friction.scheme=explicit")
            .unwrap();
        assert_eq!(c.surface_friction.scheme, FrictionScheme::Explicit);
    }

    #[test]
    fn toml_round_trip() {
        for p in Preset::ALL {
            let c = p.config();
            assert_eq!(Config::from_toml_str(&c.to_toml_string()).unwrap(), c);
        }
    }
}
