//! [`Config::validate`]: every key's declared bound (`keys.rs`), and the time-step guards,
//! which derive from many keys, among them.

use super::declare::{check, ConfigError, Key};
use super::keys::KEYS;
use super::{name, Config, FrictionScheme, Scheme};

/// One check of [`Config::validate`].
#[derive(Clone, Copy)]
enum Step {
    /// The declared bound of this key.
    Bound(&'static str),
    /// A check that derives from several keys, written out below.
    Guard(fn(&Config) -> Result<(), ConfigError>),
}

use Step::{Bound, Guard};

/// The order of the checks: the first that fails is the message a user sees, so this is the
/// order the checks have always had. The hand-written time-step guards (cross-key checks) stand
/// among the per-key bounds where they always stood: after the bounds of the cell, the glass,
/// the agarose and dt, but before `run.failure_strain`, which the glass guard reads too (a
/// non-finite one is reported by that guard). A bounded key not listed here (a new one) is
/// checked after all of these, in the order of the table.
const ORDER: &[Step] = &[
    Bound("cell.diameter"),
    Bound("cell.birth_length"),
    Bound("cell.doubling_time_min"),
    Bound("cell.growth_noise"),
    Bound("cell.spheres_at_birth"),
    Bound("cell.sphere_mass"),
    Bound("cell.youngs_modulus_kpa"),
    Bound("cell.poisson_ratio"),
    Bound("glass.amplitude"),
    Bound("glass.wavelength"),
    Bound("glass.youngs_modulus_kpa"),
    Bound("agarose.modulus_slope_kpa"),
    Bound("agarose.modulus_offset_kpa"),
    Bound("agarose.concentration"),
    Bound("agarose.radial_multiplier"),
    Bound("dynamics.vertical_drag"),
    Bound("surface_friction.k0"),
    Bound("surface_friction.alpha"),
    Bound("surface_friction.reference_modulus_kpa"),
    Bound("surface_friction.breakpoint_concentration"),
    Bound("surface_friction.stokes_reference_speed"),
    Bound("surface_friction.drag"),
    Bound("cell_friction.mu"),
    Bound("cell_friction.stokes_reference_speed"),
    Bound("cell_friction.drag"),
    Bound("surface_friction.creep_speed"),
    Bound("cell_friction.creep_speed"),
    Bound("dynamics.friction_tolerance"),
    Bound("dynamics.friction_relative_tolerance"),
    Bound("dynamics.friction_max_sweeps"),
    Bound("colony.min_radius"),
    Bound("colony.pixel_size"),
    Bound("colony.geometry_interval"),
    Bound("dynamics.max_omega_dt"),
    Bound("dynamics.dt"),
    Guard(axial_mode),
    Bound("dynamics.guard_compression"),
    Guard(bending_mode),
    Bound("dynamics.friction_relaxation"),
    Guard(contact_modes),
    Bound("dynamics.neighbour_skin"),
    Bound("start.separation"),
    Bound("start.load_ramp_min"),
    Bound("run.max_cells"),
    Bound("run.max_minutes"),
    Bound("run.invasion_gap"),
    Bound("run.sample_interval_min"),
    Bound("run.failure_speed"),
    Bound("run.failure_strain"),
    Guard(overdamped_laws),
];

/// The overdamped scheme minimises a dissipation potential: every friction law must have one
/// (`laws::friction::Dissipation`).
fn overdamped_laws(c: &Config) -> Result<(), ConfigError> {
    if c.dynamics.scheme != Scheme::Overdamped {
        return Ok(());
    }
    for (key, scheme) in [
        ("surface_friction.scheme", c.surface_friction.scheme),
        ("cell_friction.scheme", c.cell_friction.scheme),
    ] {
        if matches!(scheme, FrictionScheme::Coulomb | FrictionScheme::Explicit) {
            return Err(ConfigError {
                key: key.into(),
                value: name(&scheme),
                allowed: "it must be regularized, regularized_amontons or stokes with dynamics.scheme = overdamped, whose friction needs a dissipation potential; coulomb (true stick: the limit creep_speed → 0 of regularized_amontons) and explicit (which depends on the previous velocity) have none".into(),
            });
        }
    }
    Ok(())
}

/// The declared key of this name.
pub(crate) fn key(name: &str) -> Option<&'static Key> {
    KEYS.iter().find(|k| k.name == name)
}

fn listed(name: &str) -> bool {
    ORDER.iter().any(|s| matches!(s, Bound(n) if *n == name))
}

impl Config {
    /// Checks every value against what the model allows: each key's declared bound, and the
    /// time-step guards (the modes ω that dt must resolve), in the order of `ORDER`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        for step in ORDER {
            match step {
                Bound(name) => {
                    let k = key(name).expect("every key of the check order is declared");
                    (k.check)(self)?
                }
                Guard(guard) => guard(self)?,
            }
        }
        for k in KEYS {
            if k.bound.is_some() && !listed(k.name) {
                (k.check)(self)?;
            }
        }
        Ok(())
    }
}

/// The fastest axial mode must stay within `dynamics.max_omega_dt` (M7).
fn axial_mode(c: &Config) -> Result<(), ConfigError> {
    if c.dynamics.scheme == Scheme::Overdamped {
        // No mass, no modes: the overdamped step is set by accuracy (decision 0018).
        return Ok(());
    }
    let d = &c.dynamics;
    let w = c.omega_axial();
    let limit = d.max_omega_dt / w;
    check(
        "dynamics.dt",
        d.dt,
        w * d.dt <= d.max_omega_dt,
        &format!(
            "with m = {} nN·h²/µm the fastest axial mode has ω = {:.4e} /h, so ω·dt = {:.3} exceeds dynamics.max_omega_dt = {}; dt must be at most {:.4e} h (or raise the mass)",
            c.cell.sphere_mass, w, w * d.dt, d.max_omega_dt, limit
        ),
    )
}

/// Symplectic Euler diverges for ω·dt ≥ 2: the bending zig-zag mode must stay below that hard
/// limit too, in a cell compressed by `guard_compression` (its bonds shorter by that share, its
/// zig-zag faster by 1/(1 − ε)): decisions 0002 and 0013.
fn bending_mode(c: &Config) -> Result<(), ConfigError> {
    if c.dynamics.scheme == Scheme::Overdamped {
        // No mass, no modes: the overdamped step is set by accuracy (decision 0018).
        return Ok(());
    }
    let dt = c.dynamics.dt;
    let eps = c.dynamics.guard_compression;
    let wb = c.omega_bending() / (1.0 - eps);
    check(
        "dynamics.dt",
        dt,
        wb * dt < 1.9,
        &format!(
            "the fastest bending (zig-zag) mode of a cell compressed by {eps} (dynamics.guard_compression; daughters of compressed mothers start so) has ω = {:.4e} /h with m = {} nN·h²/µm, so ω·dt = {:.3} is at the symplectic-Euler stability limit 2; dt must be below {:.4e} h (or raise cell.sphere_mass by (ω·dt/1.9)² = {:.2})",
            wb,
            c.cell.sphere_mass,
            wb * dt,
            1.9 / wb,
            (wb * dt / 1.9).powi(2)
        ),
    )
}

/// The contacts' stiffest modes under the guard of the axial mode (decision 0013).
fn contact_modes(c: &Config) -> Result<(), ConfigError> {
    if c.dynamics.scheme == Scheme::Overdamped {
        // No mass, no modes: the overdamped step is set by accuracy (decision 0018).
        return Ok(());
    }
    let d = &c.dynamics;
    for (what, w) in [
        (
            format!(
                "the glass contact (glass.contact_modulus = {}, E_glass = {} kPa) under the largest agarose load a sphere can carry ({:.0} nN, twice it for the guard)",
                name(&c.glass.contact_modulus),
                c.glass.youngs_modulus_kpa,
                c.largest_sphere_load()
            ),
            c.omega_glass(),
        ),
        (
            "a cell–cell Hertz contact at an overlap of a/2".to_string(),
            c.omega_contact(),
        ),
    ] {
        check(
            "dynamics.dt",
            d.dt,
            w * d.dt <= d.max_omega_dt,
            &format!(
                "{what} has ω = {w:.4e} /h with m = {} nN·h²/µm, so ω·dt = {:.3} exceeds dynamics.max_omega_dt = {}; dt must be at most {:.4e} h (or raise cell.sphere_mass)",
                c.cell.sphere_mass,
                w * d.dt,
                d.max_omega_dt,
                d.max_omega_dt / w
            ),
        )?;
    }
    Ok(())
}

#[cfg(test)]
pub(crate) fn order_names() -> Vec<&'static str> {
    ORDER
        .iter()
        .filter_map(|s| match s {
            Bound(n) => Some(*n),
            Guard(_) => None,
        })
        .collect()
}
