//! The presets: named starting points of a configuration.

use super::{Config, FrictionScheme, Scheme};

/// The cell–cell creep speed of the overdamped preset (µm/h): its stick is regularised below
/// this relative sliding speed (decision 0018).
pub const OVERDAMPED_CELL_CREEP_SPEED: f64 = 1.0;
/// The neighbour skin of the overdamped preset (µm). A quasi-static jump's substeps may move
/// a sphere half of it, so it sets the drag under which a jump goes and how much simulated
/// time the jump takes; at 0.8 the invasion time no longer moves with it (decision 0029).
pub const OVERDAMPED_NEIGHBOUR_SKIN: f64 = 0.8;
use serde::{Deserialize, Serialize};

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
    /// The default's laws in the m → 0 limit (decision 0018): no mass, backward Euler with an
    /// adaptive step; the cell–cell stick regularised (`regularized_amontons`, creep speed
    /// [`OVERDAMPED_CELL_CREEP_SPEED`]), since true stick has no dissipation potential; the
    /// neighbour skin [`OVERDAMPED_NEIGHBOUR_SKIN`], which bounds a jump's substeps.
    Overdamped,
}

impl Preset {
    pub const ALL: [Preset; 3] = [Preset::Regularized, Preset::Literal, Preset::Overdamped];

    pub fn config(self) -> Config {
        let mut c = Config::default();
        match self {
            Preset::Regularized => {}
            Preset::Literal => c.surface_friction.scheme = FrictionScheme::Coulomb,
            Preset::Overdamped => {
                c.dynamics.scheme = Scheme::Overdamped;
                c.cell_friction.scheme = FrictionScheme::RegularizedAmontons;
                c.cell_friction.creep_speed = OVERDAMPED_CELL_CREEP_SPEED;
                c.dynamics.neighbour_skin = OVERDAMPED_NEIGHBOUR_SKIN;
            }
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
                super::name(&a),
                super::name(&b)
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
            .find(|p| super::name(p) == name)
            .ok_or_else(|| {
                let names: Vec<String> = Self::ALL.iter().map(super::name).collect();
                format!(
                    "preset `{name}` does not exist; the presets are {}",
                    names.join(", ")
                )
            })
    }
}
