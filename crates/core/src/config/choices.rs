//! The model choices: the enum-valued configuration keys and their TOML spellings.

use serde::{Deserialize, Serialize};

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

/// How the colony is stepped in time (decision 0018).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Scheme {
    /// Newton's equations with the sphere mass m: symplectic Euler, the friction solved to
    /// convergence each step (MODEL.md M7, decision 0012).
    Inertial,
    /// Their m → 0 limit: friction balances the elastic and agarose forces at every instant,
    /// backward Euler solved by Newton's method, no mass, an adaptive step.
    Overdamped,
}

/// Which spheres a quasi-static jump's substeps drag (overdamped scheme, decision 0028).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum JumpDrag {
    /// Every sphere of the colony.
    Global,
    /// The spheres of the cells that jump (move beyond the step bound); the others take a
    /// plain step.
    Local,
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

impl NoiseDistribution {
    /// The largest width `cell.growth_noise` may have (excluded) so that every growth rate
    /// 1 + ξ stays positive.
    pub fn width_limit(self) -> f64 {
        match self {
            NoiseDistribution::Uniform => 1.0,
            // Truncated at ±3 SD: 1 + ξ stays positive.
            NoiseDistribution::Gaussian => 1.0 / 3.0,
        }
    }
}
