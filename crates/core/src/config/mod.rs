//! Configuration: every number of MODEL.md as a named parameter, with the paper's values as the
//! built-in preset. Units: µm, h, kPa (force nN, mass nN·h²/µm); see `DOCS` for each key.
//!
//! Parsing is strict: unknown keys and wrong types are rejected by serde (`deny_unknown_fields`),
//! impossible values by [`Config::validate`], which names the key, the value and the allowed range.
//!
//! Each key is declared once, in `keys.rs` — field, default, unit, meaning and bound — and the
//! section structs, [`Config`], [`DOCS`], [`KEYS`] and the per-key checks of
//! [`Config::validate`] are generated from that table (`declare.rs` holds the machinery).
//! `validate.rs` orders the checks and holds the time-step guards, `derived.rs` the derived
//! quantities (E_a, k, the modes ω), `layering.rs` the preset → file → `--set` layering,
//! `presets.rs` the presets, `choices.rs` the enum-valued keys.

mod choices;
mod declare;
mod derived;
mod keys;
mod layering;
mod presets;
mod validate;

pub use choices::*;
pub use declare::{Bound, ConfigError, End, Key};
pub use keys::*;
pub use presets::Preset;

use serde::Serialize;

/// γ of the default preset, nN·h/µm per sphere: calibrated at C_a = 1.5 % with E_b = 375 kPa
/// and k₀ = 0.7 kept (decision 0007) under the soft glass and the creeping cell–cell friction
/// of that model; kept, not recalibrated, by decision 0016.
pub const SURFACE_DRAG: f64 = 0.07;

impl Config {
    /// One line naming every choice of MODEL.md M13 and the numerics that produced a result.
    ///
    /// Written out, not generated from the key table: its labels (`E_glass`, `cell.E_b`, `m`),
    /// its grouping, and its compound terms (the drag only for the regularized scheme, the
    /// tolerance as `a+b·|v|`, dt as a power of 2) are stored in every summary.json and sweep
    /// record, and a test pins it byte for byte.
    pub fn variant(&self) -> String {
        let sf = &self.surface_friction;
        let cf = &self.cell_friction;
        let law_detail = |scheme: FrictionScheme, drag: f64, creep: f64| match scheme {
            FrictionScheme::Regularized => format!(" (drag {drag})"),
            FrictionScheme::RegularizedAmontons => format!(" (creep speed {creep})"),
            _ => String::new(),
        };
        let d = &self.dynamics;
        // The step and the mass of the inertial scheme; the massless one has neither, but a
        // step between bounds set by a displacement cap.
        let stepping = match d.scheme {
            Scheme::Inertial => format!("dt=2^{:.1} h, m={}", d.dt.log2(), self.cell.sphere_mass),
            Scheme::Overdamped => format!(
                "scheme=overdamped, dt=2^{:.1}…2^{:.1} h, step_displacement={}, neighbour_skin={}{}",
                d.dt_min.log2(),
                d.dt_max.log2(),
                d.step_displacement,
                // It bounds a jump's substeps, and so moves results (decision 0029).
                d.neighbour_skin,
                // Named only where it is not the default (decision 0028).
                match d.jump_drag {
                    JumpDrag::Global => "",
                    JumpDrag::Local => ", jump_drag=local",
                }
            ),
        };
        // The horizontal regulariser is named only where it acts.
        let horizontal = if d.horizontal_drag > 0.0 {
            format!(", horizontal_drag={}", d.horizontal_drag)
        } else {
            String::new()
        };
        format!(
            "surface_friction.scheme={}{}, direction={}, law={}, k0={}, alpha={}; cell_friction.scheme={}{}, mu={}; colony.radius={}, min_radius={}; glass.contact_modulus={}, E_glass={}, force={}; cell.E_b={}, resampling={}, division={}, growth_noise={} {}; dynamics.vertical_drag={}{horizontal}, friction_tolerance={}+{}·|v|; {stepping}",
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
        )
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
            e.contains("paper") && e.contains("regularized, literal, overdamped"),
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

    /// Every key of the serialised configuration has exactly one declaration, and every
    /// declaration is a key, in the same order.
    #[test]
    fn every_key_is_declared_exactly_once() {
        let v = toml::Value::try_from(Config::default()).unwrap();
        let mut keys = Vec::new();
        for (k, val) in v.as_table().unwrap() {
            match val.as_table() {
                Some(t) => keys.extend(t.keys().map(|s| format!("{k}.{s}"))),
                None => keys.push(k.clone()),
            }
        }
        let docs: Vec<&str> = DOCS.iter().map(|d| d.0).collect();
        let declared: Vec<&str> = KEYS.iter().map(|k| k.name).collect();
        assert_eq!(docs, declared);
        for k in &keys {
            let n = docs.iter().filter(|d| **d == k.as_str()).count();
            assert_eq!(n, 1, "key {k} is declared {n} times");
        }
        for d in &docs {
            assert!(
                keys.iter().any(|k| k == d),
                "declared key {d} is not in the TOML"
            );
        }
        // The TOML text lists the keys in the order of the table.
        let mut section = String::new();
        let mut in_text = Vec::new();
        for line in Config::default().to_toml_string().lines() {
            if let Some(s) = line.strip_prefix('[') {
                section = format!("{}.", s.trim_end_matches(']'));
            } else if let Some((k, _)) = line.split_once(" = ") {
                in_text.push(format!("{section}{k}"));
            }
        }
        assert_eq!(in_text, docs);
        for k in KEYS {
            assert!(
                !k.meaning.is_empty() && !k.meaning.starts_with(' '),
                "{}",
                k.name
            );
            assert!(!k.unit.is_empty(), "{}", k.name);
        }
    }

    /// The TOML literal of `x` for a key whose default is `like`.
    fn literal(like: &toml::Value, x: f64) -> String {
        if like.is_integer() {
            format!("{}", x as i64)
        } else {
            format!("{x:?}")
        }
    }

    fn default_value(key: &str) -> toml::Value {
        let v = toml::Value::try_from(Config::default()).unwrap();
        let mut node = &v;
        for p in key.split('.') {
            node = &node[p];
        }
        node.clone()
    }

    /// A value just outside each declared bound is refused with a message naming the key; one
    /// just inside passes the key's own check.
    #[test]
    fn each_declared_bound_is_enforced() {
        // (key, assignments that first make the relation apply, a value that breaks it, one
        // that keeps it) for the bounds that relate a key to others.
        let relations: &[(&str, &[&str], &str, &str)] = &[
            ("cell.birth_length", &[], "1.4", "1.41"),
            ("cell.birth_length", &[], "50.001", "50"),
            ("glass.amplitude", &[], "-0.001", "0"),
            ("glass.amplitude", &[], "0.3501", "0.35"),
            ("agarose.concentration", &[], "10.001", "10"),
            (
                "start.separation",
                &["start.founders=two"],
                "1000.1",
                "1000",
            ),
            ("cell.growth_noise", &[], "0.3334", "0.3333"),
            (
                "cell.growth_noise",
                &["cell.growth_noise_distribution=uniform"],
                "1.0",
                "0.999",
            ),
            ("cell.growth_noise", &[], "-0.001", "0.0"),
            ("agarose.concentration", &[], "0.8148", "0.8149"),
            (
                "surface_friction.breakpoint_concentration",
                &[],
                "0.8148",
                "0.8149",
            ),
            ("colony.pixel_size", &[], "0.7000001", "0.7"),
            ("colony.pixel_size", &[], "0.0", "1e-6"),
            ("start.separation", &["start.founders=two"], "3.46", "3.47"),
            ("cell.sphere_mass", &[], "0.0", "1e-9"),
            (
                "cell.sphere_mass",
                &[
                    "dynamics.scheme=overdamped",
                    "cell_friction.scheme=regularized_amontons",
                ],
                "1e-6",
                "4e-6",
            ),
            ("dynamics.dt_max", &[], "0.0", "0.001"),
            (
                "dynamics.dt_max",
                &["dynamics.dt_min=0.01"],
                "0.005",
                "0.01",
            ),
            ("dynamics.horizontal_drag", &[], "-1e-9", "0.0"),
            ("dynamics.horizontal_drag", &[], "100.000001", "100"),
            (
                "dynamics.horizontal_drag",
                &["surface_friction.direction=full"],
                "0.01",
                "0.0",
            ),
        ];
        let mut probed = 0;
        for k in KEYS {
            let Some(bound) = k.bound else { continue };
            let like = default_value(k.name);
            let mut cases: Vec<(Vec<&str>, String, String)> = Vec::new();
            match bound {
                Bound::Range { lo, hi, .. } => {
                    let step = |v: f64| {
                        if like.is_integer() {
                            1.0
                        } else {
                            1e-9 * v.abs().max(1.0)
                        }
                    };
                    if let Some(l) = lo {
                        let (out, inside) = if l.inclusive {
                            (l.value - step(l.value), l.value)
                        } else {
                            (l.value, l.value + step(l.value))
                        };
                        cases.push((vec![], literal(&like, out), literal(&like, inside)));
                    }
                    if let Some(h) = hi {
                        let (out, inside) = if h.inclusive {
                            (h.value + step(h.value), h.value)
                        } else {
                            (h.value, h.value - step(h.value))
                        };
                        cases.push((vec![], literal(&like, out), literal(&like, inside)));
                    }
                    if !like.is_integer() {
                        cases.push((
                            vec![],
                            "inf".into(),
                            literal(&like, like.as_float().unwrap()),
                        ));
                        cases.push((
                            vec![],
                            "nan".into(),
                            literal(&like, like.as_float().unwrap()),
                        ));
                    }
                }
                Bound::Relation => {
                    let mine: Vec<_> = relations.iter().filter(|r| r.0 == k.name).collect();
                    assert!(!mine.is_empty(), "no probe for the relation of {}", k.name);
                    for r in mine {
                        cases.push((r.1.to_vec(), r.2.into(), r.3.into()));
                    }
                }
            }
            for (pre, out, inside) in cases {
                let mut base = Config::default();
                for a in pre {
                    base = base.with_override(a).unwrap();
                }
                let bad = base.with_override(&format!("{}={out}", k.name)).unwrap();
                let e = bad.validate().unwrap_err();
                // (A non-finite run.failure_strain already breaks the glass-contact guard of
                // dynamics.dt, which reads it and is checked before it.)
                if out.parse::<f64>().is_ok_and(f64::is_finite) {
                    assert_eq!(e.key, k.name, "{}={out}: {e}", k.name);
                    assert!(e.to_string().contains(k.name), "{e}");
                }
                assert!((k.check)(&bad).is_err(), "{}={out}", k.name);
                let good = base.with_override(&format!("{}={inside}", k.name)).unwrap();
                assert!(
                    (k.check)(&good).is_ok(),
                    "{}={inside}: {:?}",
                    k.name,
                    (k.check)(&good)
                );
                probed += 1;
            }
        }
        assert!(probed > 60, "{probed}");
    }

    /// The generated messages, each with its physical range (decision 0024 widened the bounds
    /// of 0017 to ranges).
    #[test]
    fn bound_messages_are_unchanged() {
        let message = |key: &str, value: &str| {
            let c = Config::default()
                .with_override(&format!("{key}={value}"))
                .unwrap();
            c.validate().unwrap_err().to_string()
        };
        assert_eq!(
            message("cell.diameter", "0"),
            "configuration key `cell.diameter` has the value 0, but it must lie in [0.1, 10] µm: a bacterium is 0.3–2 µm wide; change it in the TOML file or with --set cell.diameter=..."
        );
        let cases = [
            (
                "glass.amplitude",
                "-1",
                "it must lie in [0, d/4 = 0.35] µm: a corrugation as deep as a cell is not a glass slide",
            ),
            (
                "glass.amplitude",
                "5",
                "it must lie in [0, d/4 = 0.35] µm: a corrugation as deep as a cell is not a glass slide",
            ),
            (
                "cell.doubling_time_min",
                "0.01",
                "it must lie in [5, 10000] min: E. coli doubles in 17–100 min; faster than the mechanics can relax is not a colony",
            ),
            ("cell.spheres_at_birth", "33", "it must lie in 2..=32"),
            ("cell.poisson_ratio", "0.6", "it must lie in [0, 0.5]"),
            ("surface_friction.alpha", "0", "it must lie in (0, 1]"),
            ("dynamics.guard_compression", "0.9", "it must lie in [0, 0.9)"),
            ("dynamics.friction_relaxation", "2", "it must lie in (0, 2)"),
            ("dynamics.friction_max_sweeps", "0", "it must lie in 1..=1000000"),
            ("colony.geometry_interval", "0", "it must lie in 1..=100000"),
            ("run.max_cells", "0", "it must lie in 1..=10000000"),
            (
                "run.failure_strain",
                "1",
                "it must lie in (0, 1): a bond compressed by 1 has length 0",
            ),
            (
                "cell.birth_length",
                "1",
                "it must exceed cell.diameter = 1.4 µm and be at most 50 µm (a rod cell at birth is 1–10 µm long)",
            ),
            (
                "cell.birth_length",
                "100",
                "it must exceed cell.diameter = 1.4 µm and be at most 50 µm (a rod cell at birth is 1–10 µm long)",
            ),
            (
                "cell.growth_noise",
                "0.5",
                "it must lie in [0, 0.3333) for the gaussian distribution, so that every growth rate stays positive",
            ),
            (
                "agarose.concentration",
                "0.5",
                "E_a = 216·C_a + -176 kPa must be positive, so C_a must exceed 0.8148 % (and be at most 10 %: agarose pads are 0.5–5 %)",
            ),
            ("colony.pixel_size", "1", "it must lie in (0, d/2 = 0.7] µm"),
        ];
        for (key, value, allowed) in cases {
            let m = message(key, value);
            assert!(
                m.contains(&format!("`{key}` has the value {value}, but {allowed};")),
                "{m}"
            );
        }
    }

    /// The check order names each bounded key at most once, and only declared bounded keys (a
    /// new key it does not name is checked after it).
    #[test]
    fn the_check_order_names_bounded_keys_once() {
        let order = validate::order_names();
        for (i, n) in order.iter().enumerate() {
            let k = validate::key(n).unwrap_or_else(|| panic!("{n} is not declared"));
            assert!(k.bound.is_some(), "{n} has no bound to check");
            assert!(!order[..i].contains(n), "{n} is listed twice");
        }
    }

    /// With several faults the first in the historical order is reported.
    #[test]
    fn checks_keep_their_order() {
        let first = |sets: &[&str]| {
            let mut c = Config::default();
            for s in sets {
                c = c.with_override(s).unwrap();
            }
            c.validate().unwrap_err().key
        };
        // Two faults at once: the one the old order checked first is reported.
        for (sets, key) in [
            (
                ["surface_friction.k0=-1", "dynamics.vertical_drag=-1"],
                "dynamics.vertical_drag",
            ),
            (
                ["surface_friction.creep_speed=0", "cell_friction.drag=-1"],
                "cell_friction.drag",
            ),
            (
                ["colony.min_radius=-1", "dynamics.friction_max_sweeps=0"],
                "dynamics.friction_max_sweeps",
            ),
            (
                ["dynamics.friction_relaxation=3", "dynamics.dt=1e-4"],
                "dynamics.dt",
            ),
            (
                ["dynamics.neighbour_skin=0", "dynamics.dt=1e-4"],
                "dynamics.dt",
            ),
            (
                ["dynamics.guard_compression=0.95", "dynamics.dt=1e-4"],
                "dynamics.dt",
            ),
            (
                ["run.max_cells=0", "start.load_ramp_min=-1"],
                "start.load_ramp_min",
            ),
        ] {
            assert_eq!(first(&sets), key, "{sets:?}");
        }
    }

    /// Each alternative a choice key's unit lists is one of its spellings.
    #[test]
    fn choice_units_list_their_spellings() {
        for k in KEYS.iter().filter(|k| k.unit.contains('|')) {
            for alt in k.unit.split('|') {
                let c = Config::default()
                    .with_override(&format!("{}={alt}", k.name))
                    .unwrap_or_else(|e| panic!("{}={alt}: {e}", k.name));
                let v = toml::Value::try_from(&c).unwrap();
                let (s, f) = k.name.split_once('.').unwrap();
                assert_eq!(v[s][f].as_str(), Some(alt));
            }
        }
    }

    /// The variant line is stored in every summary.json: pinned byte for byte.
    #[test]
    fn the_variant_line_is_unchanged() {
        assert_eq!(
            Preset::Regularized.config().variant(),
            "surface_friction.scheme=regularized (drag 0.07), direction=horizontal, law=piecewise, k0=0.7, alpha=1; cell_friction.scheme=coulomb, mu=0.3; colony.radius=area, min_radius=5; glass.contact_modulus=glass, E_glass=10000, force=vertical; cell.E_b=375, resampling=material, division=touching, growth_noise=0.1 gaussian; dynamics.vertical_drag=0.1, friction_tolerance=0.1+0.01·|v|; dt=2^-18.0 h, m=0.000004"
        );
        assert_eq!(
            Preset::Literal.config().variant(),
            "surface_friction.scheme=coulomb, direction=horizontal, law=piecewise, k0=0.7, alpha=1; cell_friction.scheme=coulomb, mu=0.3; colony.radius=area, min_radius=5; glass.contact_modulus=glass, E_glass=10000, force=vertical; cell.E_b=375, resampling=material, division=touching, growth_noise=0.1 gaussian; dynamics.vertical_drag=0.1, friction_tolerance=0.1+0.01·|v|; dt=2^-18.0 h, m=0.000004"
        );
        let c = Config::default()
            .with_override("cell_friction.scheme=regularized_amontons")
            .unwrap();
        assert!(c
            .variant()
            .contains("cell_friction.scheme=regularized_amontons (creep speed 0.01), mu=0.3"));
        // The massless scheme states its step bounds, not a step and a mass it does not use.
        let v = Preset::Overdamped.config().variant();
        assert!(
            v.ends_with(
                "; scheme=overdamped, dt=2^-22.0…2^-9.0 h, step_displacement=0.025, neighbour_skin=0.8"
            ),
            "{v}"
        );
    }
}
