//! Layering: a preset, then a TOML document, then `--set key=value` assignments.

use super::{Config, Preset};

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

fn unknown_key_message(key: &str) -> String {
    format!(
        "configuration key `{key}` does not exist; `microcolony config` lists every key with its unit"
    )
}
