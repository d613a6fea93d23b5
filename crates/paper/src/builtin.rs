//! The run sets of the paper (MODEL.md M11), selectable by name and printable as sweep files.

use anyhow::{anyhow, bail, Result};
use microcolony::{Config, Preset};
use microcolony_sweep::spec::{FigureKind, SweepSpec, Variant};
use std::path::PathBuf;
use toml::Value;

/// Names of the built-in sets, in the order `reproduce` runs them.
pub const BUILTIN_NAMES: [&str; 5] = ["fig4", "figA1", "figA2", "fig3", "fig2"];

/// The agarose concentrations of the paper (%wt).
pub const CONCENTRATIONS: [f64; 6] = [1.5, 2.0, 2.5, 3.0, 3.5, 4.0];
/// The reduced set used by `--quick`.
pub const QUICK_CONCENTRATIONS: [f64; 3] = [1.5, 2.5, 4.0];

fn floats(v: &[f64]) -> Vec<Value> {
    v.iter().map(|&x| Value::Float(x)).collect()
}

fn strings(v: &[&str]) -> Vec<Value> {
    v.iter().map(|&x| Value::String(x.to_string())).collect()
}

fn s(x: &str) -> Value {
    Value::String(x.to_string())
}

fn with(mut config: Config, settings: &[(&str, Value)]) -> Config {
    for (k, v) in settings {
        config = microcolony_sweep::spec::apply(&config, k, v)
            .expect("built-in settings are valid keys");
    }
    config
}

/// A built-in set on top of `base` (normally `Config::default()`), with the paper's replicate
/// counts. `concentrations` are the C_a values of the sets that vary C_a.
pub fn builtin_on(name: &str, base: &Config, concentrations: &[f64]) -> Result<SweepSpec> {
    let ca = ("agarose.concentration".to_string(), floats(concentrations));
    let alpha = ("surface_friction.alpha".to_string(), floats(&[1.0, 0.4]));
    let spec = match name {
        "fig4" => SweepSpec {
            name: "fig4".into(),
            description: "Paper Fig. 4 A-D: C_a x alpha with the piecewise friction law k(C_a) (MODEL.md M11)".into(),
            figures: FigureKind::Fig4,
            base: with(base.clone(), &[("surface_friction.law", s("piecewise"))]),
            axes: vec![ca, alpha],
            variants: vec![],
            replicates: 10,
            seed: 1,
        },
        "figA1" => SweepSpec {
            name: "figA1".into(),
            description: "Paper Fig. A1: constant k = k0 = 0.7 (A) and inverse k = 0.7*148/E_a (B), alpha = 1 and 0.4".into(),
            figures: FigureKind::FigA1,
            base: base.clone(),
            axes: vec![
                ca,
                (
                    "surface_friction.law".into(),
                    strings(&["constant", "inverse"]),
                ),
                alpha,
            ],
            variants: vec![],
            replicates: 10,
            seed: 1,
        },
        "figA2" => SweepSpec {
            name: "figA2".into(),
            description: "Paper Fig. A2: radial-dominant (k = 0.1 constant, lambda_rad = 10; E_b = 375 and 750 kPa; dt halved at 750 kPa, which the time-step guard requires) and Stokes friction (kappa constant, kappa piecewise)".into(),
            figures: FigureKind::FigA2,
            base: base.clone(),
            axes: vec![ca],
            variants: vec![
                Variant::new(
                    "radial-dominant, E_b = 375 kPa",
                    &[
                        ("surface_friction.law", s("constant")),
                        ("surface_friction.k0", Value::Float(0.1)),
                        ("agarose.radial_multiplier", Value::Float(10.0)),
                        ("cell.youngs_modulus_kpa", Value::Float(375.0)),
                    ],
                ),
                Variant::new(
                    "radial-dominant, E_b = 750 kPa",
                    &[
                        ("surface_friction.law", s("constant")),
                        ("surface_friction.k0", Value::Float(0.1)),
                        ("agarose.radial_multiplier", Value::Float(10.0)),
                        ("cell.youngs_modulus_kpa", Value::Float(750.0)),
                        ("dynamics.dt", Value::Float(2f64.powi(-18))),
                    ],
                ),
                Variant::new(
                    "Stokes, kappa constant",
                    &[
                        ("surface_friction.scheme", s("stokes")),
                        ("surface_friction.law", s("constant")),
                    ],
                ),
                Variant::new(
                    "Stokes, kappa piecewise",
                    &[
                        ("surface_friction.scheme", s("stokes")),
                        ("surface_friction.law", s("piecewise")),
                    ],
                ),
            ],
            replicates: 10,
            seed: 1,
        },
        "fig3" => SweepSpec {
            name: "fig3".into(),
            description: "Paper Fig. 3 B, C: two founders 10 and 30 um apart; invasion positions".into(),
            figures: FigureKind::Fig3,
            base: with(base.clone(), &[("start.founders", s("two"))]),
            axes: vec![("start.separation".into(), floats(&[10.0, 30.0]))],
            variants: vec![],
            replicates: 50,
            seed: 1,
        },
        "fig2" => SweepSpec {
            name: "fig2".into(),
            description: "Paper Fig. 2 E, F: colony area over time, continued past the first invasion so that the two-segment fit sees the bend; pre-invasion doubling time against C_a".into(),
            figures: FigureKind::Fig2,
            base: with(
                base.clone(),
                &[
                    ("run.stop_at_invasion", Value::Boolean(false)),
                    ("run.max_cells", Value::Integer(512)),
                ],
            ),
            axes: vec![ca],
            variants: vec![],
            replicates: 10,
            seed: 1,
        },
        other => {
            return Err(anyhow!(
                "`{other}` is not a built-in sweep; the built-in sets are {}",
                BUILTIN_NAMES.join(", ")
            ))
        }
    };
    Ok(spec)
}

/// A built-in set on the default preset with all six concentrations.
pub fn builtin(name: &str) -> Result<SweepSpec> {
    builtin_on(name, &Config::default(), &CONCENTRATIONS)
}

/// The name of a built-in set, accepting any capitalisation (`figa1`).
pub fn builtin_name(name: &str) -> Option<&'static str> {
    BUILTIN_NAMES
        .iter()
        .copied()
        .find(|n| n.eq_ignore_ascii_case(name))
}

/// The sweep `what` names, a sweep file or a built-in set (on `preset`, by
/// [`Config::layered`]), then --set on its base, --replicates and --seed.
pub fn load_spec(
    what: &str,
    preset: Option<Preset>,
    set: &[String],
    replicates: Option<usize>,
    seed: Option<u64>,
) -> Result<SweepSpec> {
    let path = PathBuf::from(what);
    let mut spec = if path.exists() {
        SweepSpec::from_file_on(preset, &path)?
    } else if let Some(name) = builtin_name(what) {
        let base = Config::layered(preset, None, &[]).map_err(anyhow::Error::msg)?;
        builtin_on(name, &base, &CONCENTRATIONS)?
    } else {
        bail!(
            "`{what}` is neither a sweep file nor a built-in set; give the path of a TOML sweep file or one of {} (`microcolony sweep --list`)",
            BUILTIN_NAMES.join(", ")
        );
    };
    // A sweep's --set changes the base of every point after the set's own settings (axes and
    // variants still override it): a layer of the sweep, not of one configuration.
    for s in set {
        if s.split('=').next().map(str::trim) == Some("seed") {
            bail!("--set seed=... is not used by sweeps: run seeds are derived from the sweep seed; use --seed N");
        }
        spec.base = spec.base.with_override(s).map_err(anyhow::Error::msg)?;
    }
    if let Some(r) = replicates {
        spec.replicates = r;
    }
    if let Some(s) = seed {
        spec.seed = s;
    }
    spec.check()?;
    Ok(spec)
}
