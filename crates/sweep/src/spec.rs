//! The description of a sweep: a base configuration, axes (a key and its values, combined as a
//! Cartesian product), optional variants (sets of keys changed together, for rows such as
//! "E_b = 375 and 750 kPa with k = 0.1 and λ_rad = 10") and a replicate count; parsed from and
//! printed to TOML (format in the crate's README).

use crate::hash;
use anyhow::{anyhow, bail, Context, Result};
use microcolony::{Config, Preset};
use serde::de::{self, DeserializeSeed, MapAccess, SeqAccess, Visitor};
use serde::{Deserialize, Deserializer};
use std::fmt;
use std::str::FromStr;

/// Which figures `aggregate` draws for a sweep.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FigureKind {
    /// Each measure against the first axis, one line per combination of the others.
    Generic,
    /// Paper Fig. 4 A–D: d_inv, area, radial density profile, density against C_a.
    Fig4,
    /// Paper Fig. A1: constant and inverse k, in the form of Fig. 4.
    FigA1,
    /// Paper Fig. A2: radial-dominant and Stokes variants, in the form of Fig. 4.
    FigA2,
    /// Paper Fig. 3 B, C: invasion positions of two colliding colonies.
    Fig3,
    /// Paper Fig. 2 E, F: area against time with the two-segment fit; doubling time against C_a.
    Fig2,
}

impl FigureKind {
    pub const ALL: [FigureKind; 6] = [
        FigureKind::Generic,
        FigureKind::Fig4,
        FigureKind::FigA1,
        FigureKind::FigA2,
        FigureKind::Fig3,
        FigureKind::Fig2,
    ];

    pub fn as_str(self) -> &'static str {
        match self {
            FigureKind::Generic => "generic",
            FigureKind::Fig4 => "fig4",
            FigureKind::FigA1 => "figA1",
            FigureKind::FigA2 => "figA2",
            FigureKind::Fig3 => "fig3",
            FigureKind::Fig2 => "fig2",
        }
    }
}

impl fmt::Display for FigureKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for FigureKind {
    type Err = anyhow::Error;
    fn from_str(s: &str) -> Result<Self> {
        FigureKind::ALL
            .into_iter()
            .find(|k| k.as_str().eq_ignore_ascii_case(s))
            .ok_or_else(|| {
                anyhow!(
                    "`figures = \"{s}\"` is not a figure set; use one of {}",
                    FigureKind::ALL.map(|k| k.as_str()).join(", ")
                )
            })
    }
}

/// Keys changed together (one row of a zipped set), with an optional legend label.
#[derive(Clone, Debug, PartialEq)]
pub struct Variant {
    pub label: Option<String>,
    /// (dotted config key, value), applied in order on top of the base.
    pub settings: Vec<(String, toml::Value)>,
}

impl Variant {
    pub fn new(label: &str, settings: &[(&str, toml::Value)]) -> Self {
        Self {
            label: Some(label.to_string()),
            settings: settings
                .iter()
                .map(|(k, v)| (k.to_string(), v.clone()))
                .collect(),
        }
    }
}

/// A sweep: every point is `base` + one variant (if any) + one value of each axis; each point runs
/// `replicates` times with seeds derived from (`seed`, point key, replicate).
#[derive(Clone, Debug, PartialEq)]
pub struct SweepSpec {
    pub name: String,
    pub description: String,
    pub figures: FigureKind,
    /// Configuration every point starts from (its `seed` is ignored: seeds are derived per run).
    pub base: Config,
    /// (dotted config key, values); the first axis varies slowest and is the x axis of figures.
    pub axes: Vec<(String, Vec<toml::Value>)>,
    /// Zipped settings; the points are variants × axes (no variants: the axes alone).
    pub variants: Vec<Variant>,
    pub replicates: usize,
    /// The sweep seed.
    pub seed: u64,
}

/// One point of a sweep.
#[derive(Clone, Debug)]
pub struct Point {
    /// Canonical key: `key=value` pairs sorted by key, values as TOML literals of the resolved
    /// configuration (so `2` and `2.0` give the same point). Seeds and ids hash this.
    pub key: String,
    /// Legend label of the point's variant, if any.
    pub variant: Option<String>,
    /// The settings that make this point (variant first, then axes), values normalised.
    pub params: Vec<(String, toml::Value)>,
    /// The point's configuration (seed not yet set), or why it cannot be built.
    pub config: std::result::Result<Config, String>,
}

/// One run of a sweep: a point and a replicate.
#[derive(Clone, Debug)]
pub struct RunTask {
    pub id: String,
    pub point: usize,
    pub replicate: usize,
    pub seed: u64,
    /// Configuration with the run's seed, or why it cannot be built.
    pub config: std::result::Result<Config, String>,
    /// Hash of the complete configuration (seed included): a stored result with another
    /// fingerprint was produced by a different configuration.
    pub fingerprint: String,
}

/// Every dotted key of a configuration with its value, in the order of the struct.
pub fn flatten_config(config: &Config) -> Vec<(String, toml::Value)> {
    let v = toml::Value::try_from(config).expect("a Config always serialises");
    let mut out = Vec::new();
    flatten_value("", &v, &mut out);
    out
}

fn flatten_value(prefix: &str, v: &toml::Value, out: &mut Vec<(String, toml::Value)>) {
    match v {
        toml::Value::Table(t) => {
            for (k, val) in t {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten_value(&key, val, out);
            }
        }
        other => out.push((prefix.to_string(), other.clone())),
    }
}

/// The value at a dotted key of a configuration.
pub fn config_value(config: &Config, key: &str) -> Option<toml::Value> {
    let mut v = toml::Value::try_from(config).ok()?;
    for part in key.split('.') {
        v = v.as_table()?.get(part)?.clone();
    }
    Some(v)
}

/// A value as a TOML literal (`1.5`, `"piecewise"`, `true`).
pub fn literal(v: &toml::Value) -> String {
    v.to_string()
}

/// A value for a table cell or legend: strings without quotes.
pub fn plain(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

fn quote_key(k: &str) -> String {
    toml::Value::String(k.to_string()).to_string()
}

/// Sets one dotted key from a TOML value.
pub fn apply(
    config: &Config,
    key: &str,
    value: &toml::Value,
) -> std::result::Result<Config, String> {
    config.with_override(&format!("{key}={}", literal(value)))
}

impl SweepSpec {
    /// A sweep over `axes` on top of `base` (no variants, figures chosen by axis names: generic).
    pub fn new(
        name: &str,
        base: Config,
        axes: Vec<(String, Vec<toml::Value>)>,
        replicates: usize,
        seed: u64,
    ) -> Self {
        Self {
            name: name.to_string(),
            description: String::new(),
            figures: FigureKind::Generic,
            base,
            axes,
            variants: Vec::new(),
            replicates,
            seed,
        }
    }

    /// Checks the structure (keys exist, no duplicates, at least one value and one replicate).
    /// Values that make an invalid configuration are not errors here: those runs are recorded as
    /// failed, so one bad point does not stop a sweep.
    pub fn check(&self) -> Result<()> {
        if self.name.trim().is_empty() {
            bail!("the sweep has no name; add `name = \"...\"` at the top of the sweep file");
        }
        check_file_name(&self.name)?;
        if self.replicates == 0 {
            bail!("`replicates` is 0; set it to at least 1");
        }
        let keys: Vec<String> = flatten_config(&Config::default())
            .into_iter()
            .map(|(k, _)| k)
            .collect();
        let known = |k: &str, place: &str| -> Result<()> {
            if k == "seed" {
                bail!(
                    "`seed` appears in {place}: run seeds are derived from the sweep's top-level `seed`, the point and the replicate; set `seed = N` at the top of the sweep file instead"
                );
            }
            if !keys.iter().any(|x| x == k) {
                bail!(
                    "{place} names the configuration key `{k}`, which does not exist; `microcolony config` lists every key"
                );
            }
            Ok(())
        };
        for (i, (k, values)) in self.axes.iter().enumerate() {
            known(k, "[axes]")?;
            if values.is_empty() {
                bail!("axis `{k}` has no values; give it a list such as [1.5, 2.0]");
            }
            if self.axes[..i].iter().any(|(o, _)| o == k) {
                bail!("axis `{k}` appears twice in [axes]; list its values once");
            }
        }
        for (n, v) in self.variants.iter().enumerate() {
            let place = format!("[[variants]] number {}", n + 1);
            if v.settings.is_empty() {
                bail!("{place} sets no key; give it at least one `\"key\" = value`");
            }
            for (i, (k, _)) in v.settings.iter().enumerate() {
                known(k, &place)?;
                if self.axes.iter().any(|(a, _)| a == k) {
                    bail!("`{k}` is both an axis and set by {place}; keep it in one place");
                }
                if v.settings[..i].iter().any(|(o, _)| o == k) {
                    bail!("{place} sets `{k}` twice");
                }
            }
        }
        let points = self.points();
        for (i, p) in points.iter().enumerate() {
            if let Some(j) = points[..i].iter().position(|q| q.key == p.key) {
                bail!(
                    "points {} and {} of the sweep are the same configuration ({}); remove the duplicate value or variant",
                    j + 1,
                    i + 1,
                    if p.key.is_empty() { "the base" } else { &p.key }
                );
            }
        }
        Ok(())
    }

    /// Every point: variants (outermost) × axes (first axis slowest).
    pub fn points(&self) -> Vec<Point> {
        let variants: Vec<Option<&Variant>> = if self.variants.is_empty() {
            vec![None]
        } else {
            self.variants.iter().map(Some).collect()
        };
        let mut combos: Vec<Vec<(String, toml::Value)>> = vec![Vec::new()];
        for (k, values) in &self.axes {
            let mut next = Vec::with_capacity(combos.len() * values.len());
            for c in &combos {
                for v in values {
                    let mut c2 = c.clone();
                    c2.push((k.clone(), v.clone()));
                    next.push(c2);
                }
            }
            combos = next;
        }
        let mut base = self.base.clone();
        base.seed = 0;
        let mut out = Vec::new();
        for variant in &variants {
            for combo in &combos {
                let mut settings: Vec<(String, toml::Value)> =
                    variant.map(|v| v.settings.clone()).unwrap_or_default();
                settings.extend(combo.iter().cloned());
                let mut config: std::result::Result<Config, String> = Ok(base.clone());
                for (k, v) in &settings {
                    config = config.and_then(|c| apply(&c, k, v));
                }
                let params: Vec<(String, toml::Value)> = settings
                    .iter()
                    .map(|(k, v)| {
                        let norm = config
                            .as_ref()
                            .ok()
                            .and_then(|c| config_value(c, k))
                            .unwrap_or_else(|| v.clone());
                        (k.clone(), norm)
                    })
                    .collect();
                let mut sorted = params.clone();
                sorted.sort_by(|a, b| a.0.cmp(&b.0));
                let key = sorted
                    .iter()
                    .map(|(k, v)| format!("{k}={}", literal(v)))
                    .collect::<Vec<_>>()
                    .join(";");
                out.push(Point {
                    key,
                    variant: variant.and_then(|v| v.label.clone()),
                    params,
                    config,
                });
            }
        }
        out
    }

    /// Every run: points × replicates, with ids, seeds and fingerprints.
    pub fn tasks(&self) -> Vec<RunTask> {
        let points = self.points();
        let mut out = Vec::with_capacity(points.len() * self.replicates);
        for (pi, p) in points.iter().enumerate() {
            for r in 0..self.replicates {
                out.push(task_for(self.seed, pi, p, r));
            }
        }
        out
    }

    /// Parses a sweep file.
    pub fn from_toml_str(text: &str) -> Result<Self> {
        Self::from_toml_str_on(None, text)
    }

    /// Parses a sweep file whose `[base]` starts from `preset` (the file's own `preset` key must
    /// then agree with it); with `None`, from the file's `preset` or the default.
    pub fn from_toml_str_on(preset: Option<Preset>, text: &str) -> Result<Self> {
        let file: SweepFile = toml::from_str(text).map_err(|e| {
            anyhow!(
                "the sweep file could not be read: {e}; see crates/sweep/README.md for the format"
            )
        })?;
        let preset = Preset::resolve(preset, file.preset.as_deref())
            .map_err(|e| anyhow!("`preset`: {e}"))?;
        let mut base = preset.config();
        if let Some(b) = file.base {
            for (k, v) in b.0 {
                if k == "seed" {
                    bail!("[base] sets `seed`, but run seeds are derived from the sweep's top-level `seed`; move it to the top of the file");
                }
                base = apply(&base, &k, &v).map_err(|e| anyhow!("[base]: {e}"))?;
            }
        }
        let mut axes = Vec::new();
        for (k, v) in file.axes.map(|a| a.0).unwrap_or_default() {
            match v {
                toml::Value::Array(values) => axes.push((k, values)),
                other => bail!(
                    "axis `{k}` must be a list of values, e.g. `\"{k}\" = [{}]`",
                    literal(&other)
                ),
            }
        }
        let mut variants = Vec::new();
        for (n, v) in file.variants.unwrap_or_default().into_iter().enumerate() {
            let mut label = None;
            let mut settings = Vec::new();
            for (k, val) in v.0 {
                if k == "label" {
                    match val {
                        toml::Value::String(s) => label = Some(s),
                        _ => bail!("[[variants]] number {}: `label` must be a string", n + 1),
                    }
                } else {
                    settings.push((k, val));
                }
            }
            variants.push(Variant { label, settings });
        }
        let spec = SweepSpec {
            name: file.name.unwrap_or_else(|| "sweep".to_string()),
            description: file.description.unwrap_or_default(),
            figures: match file.figures {
                Some(f) => f.parse()?,
                None => FigureKind::Generic,
            },
            base,
            axes,
            variants,
            replicates: file.replicates.unwrap_or(1),
            seed: file.seed.unwrap_or(1),
        };
        spec.check()?;
        Ok(spec)
    }

    /// Reads and parses a sweep file.
    pub fn from_file(path: &std::path::Path) -> Result<Self> {
        Self::from_file_on(None, path)
    }

    /// Reads and parses a sweep file on top of `preset` (see [`SweepSpec::from_toml_str_on`]).
    pub fn from_file_on(preset: Option<Preset>, path: &std::path::Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("could not read the sweep file {}", path.display()))?;
        Self::from_toml_str_on(preset, &text).with_context(|| format!("in {}", path.display()))
    }

    /// The sweep as a TOML document that [`SweepSpec::from_toml_str`] reads back to the same
    /// spec. `[base]` lists only the keys that differ from the program's defaults.
    pub fn to_toml_string(&self) -> String {
        let mut s = String::new();
        if !self.description.is_empty() {
            for line in self.description.lines() {
                s += &format!("# {line}\n");
            }
        }
        s += &format!("name = {}\n", quote_key(&self.name));
        if !self.description.is_empty() {
            s += &format!("description = {}\n", quote_key(&self.description));
        }
        s += &format!("figures = \"{}\"\n", self.figures);
        s += &format!("replicates = {}\n", self.replicates);
        s += &format!("seed = {}\n", self.seed);
        let preset = self.nearest_preset();
        s += &format!("preset = \"{}\"\n", microcolony::config::name(&preset));
        s += "\n# Keys not listed keep the preset's values (`microcolony config --preset NAME`).\n[base]\n";
        let defaults = flatten_config(&preset.config());
        for (k, v) in flatten_config(&self.base) {
            if k == "seed" {
                continue;
            }
            if defaults.iter().any(|(dk, dv)| *dk == k && *dv == v) {
                continue;
            }
            s += &format!("{} = {}\n", quote_key(&k), literal(&v));
        }
        s += "\n[axes]\n";
        for (k, values) in &self.axes {
            let vals: Vec<String> = values.iter().map(literal).collect();
            s += &format!("{} = [{}]\n", quote_key(k), vals.join(", "));
        }
        for v in &self.variants {
            s += "\n[[variants]]\n";
            if let Some(l) = &v.label {
                s += &format!("label = {}\n", quote_key(l));
            }
            for (k, val) in &v.settings {
                s += &format!("{} = {}\n", quote_key(k), literal(val));
            }
        }
        s
    }

    /// The preset the base differs least from (what `to_toml_string` writes it on top of).
    pub fn nearest_preset(&self) -> Preset {
        let mine = flatten_config(&self.base);
        let differences = |p: Preset| {
            let theirs = flatten_config(&p.config());
            mine.iter()
                .filter(|kv| kv.0 != "seed" && !theirs.contains(kv))
                .count()
        };
        Preset::ALL
            .into_iter()
            .min_by_key(|p| differences(*p))
            .expect("there are presets")
    }

    /// Number of runs.
    pub fn run_count(&self) -> usize {
        self.points().len() * self.replicates
    }

    /// The keys that vary across points, in order: variant keys (first appearance), then axes.
    pub fn varied_keys(&self) -> Vec<String> {
        let mut keys: Vec<String> = Vec::new();
        for v in &self.variants {
            for (k, _) in &v.settings {
                if !keys.contains(k) {
                    keys.push(k.clone());
                }
            }
        }
        for (k, _) in &self.axes {
            keys.push(k.clone());
        }
        keys
    }
}

/// The run of replicate `r` of point `p` (index `pi`) in a sweep with seed `sweep_seed`.
pub fn task_for(sweep_seed: u64, pi: usize, p: &Point, r: usize) -> RunTask {
    let seed = hash::run_seed(sweep_seed, &p.key, r);
    let config = p.config.clone().map(|mut c| {
        c.seed = seed;
        c
    });
    let fingerprint = match &config {
        Ok(c) => hash::short_hash(&serde_json::to_string(c).expect("a Config serialises")),
        Err(e) => hash::short_hash(&format!("invalid:{}:{e}", p.key)),
    };
    RunTask {
        id: run_id(&p.key, &p.params, r),
        point: pi,
        replicate: r,
        seed,
        config,
        fingerprint,
    }
}

/// Short name of a key for run ids (`agarose.concentration` → `Ca`).
/// A sweep's name names its output folder (`runs/NAME`): it must be one file name, not a path
/// (decision 0024: `../x` wrote outside the output folder).
fn check_file_name(name: &str) -> Result<()> {
    let bad = name.contains(['/', '\\', ':'])
        || name == "."
        || name == ".."
        || name.starts_with('.')
        || name.chars().any(char::is_control)
        || name.len() > 100;
    if bad {
        bail!(
            "the sweep name `{}` is not a file name: it names the sweep's output folder, so use letters, digits, `-`, `_` and `.` (not leading), without `/`, `\\` or `..`, at most 100 characters",
            name.escape_debug()
        );
    }
    Ok(())
}

fn short_id_name(key: &str) -> String {
    let last = key.rsplit('.').next().unwrap_or(key);
    match key {
        "agarose.concentration" => "Ca".into(),
        "surface_friction.alpha" => "alpha".into(),
        "surface_friction.law" => "law".into(),
        "surface_friction.k0" => "k0".into(),
        "surface_friction.scheme" => "sf".into(),
        "cell_friction.scheme" => "cf".into(),
        "start.separation" => "sep".into(),
        "cell.youngs_modulus_kpa" => "Eb".into(),
        "agarose.radial_multiplier" => "lrad".into(),
        "dynamics.dt" => "dt".into(),
        "cell.sphere_mass" => "m".into(),
        _ => last.chars().take(12).collect(),
    }
}

/// A readable, stable id: short parameter names and values, the replicate, and a hash of the
/// canonical point key (so two points never share an id even if their readable parts do).
pub fn run_id(point_key: &str, params: &[(String, toml::Value)], replicate: usize) -> String {
    let mut prefix = String::new();
    for (k, v) in params {
        let short = short_id_name(k);
        if !prefix.is_empty() {
            prefix.push('_');
        }
        prefix += &short;
        prefix += &plain(v);
    }
    let mut clean: String = prefix
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '.' || c == '-' || c == '_' {
                c
            } else {
                '-'
            }
        })
        .collect();
    if clean.is_empty() {
        clean = "base".to_string();
    }
    if clean.len() > 60 {
        clean.truncate(60);
    }
    let h = &hash::short_hash(point_key)[..10];
    format!("{clean}__r{replicate:03}__{h}")
}

// ---------------------------------------------------------------------------------------------
// Parsing: tables whose entries keep the document order, nested (dotted) keys flattened.

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepFile {
    name: Option<String>,
    preset: Option<String>,
    description: Option<String>,
    figures: Option<String>,
    replicates: Option<usize>,
    seed: Option<u64>,
    base: Option<Ordered>,
    axes: Option<Ordered>,
    variants: Option<Vec<Ordered>>,
}

/// A table flattened to (dotted key, value) in document order.
struct Ordered(Vec<(String, toml::Value)>);

enum Node {
    Leaf(toml::Value),
    Map(Vec<(String, Node)>),
}

impl Node {
    fn flatten(self, prefix: &str, out: &mut Vec<(String, toml::Value)>) {
        match self {
            Node::Leaf(v) => out.push((prefix.to_string(), v)),
            Node::Map(entries) => {
                for (k, n) in entries {
                    let key = if prefix.is_empty() {
                        k
                    } else {
                        format!("{prefix}.{k}")
                    };
                    n.flatten(&key, out);
                }
            }
        }
    }
}

impl<'de> Deserialize<'de> for Ordered {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        match NodeSeed.deserialize(d)? {
            node @ Node::Map(_) => {
                let mut out = Vec::new();
                node.flatten("", &mut out);
                Ok(Ordered(out))
            }
            Node::Leaf(_) => Err(de::Error::custom("expected a table")),
        }
    }
}

struct NodeSeed;

impl<'de> DeserializeSeed<'de> for NodeSeed {
    type Value = Node;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> std::result::Result<Node, D::Error> {
        d.deserialize_any(NodeVisitor)
    }
}

struct NodeVisitor;

impl<'de> Visitor<'de> for NodeVisitor {
    type Value = Node;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a TOML value or table")
    }
    fn visit_bool<E: de::Error>(self, v: bool) -> std::result::Result<Node, E> {
        Ok(Node::Leaf(toml::Value::Boolean(v)))
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> std::result::Result<Node, E> {
        Ok(Node::Leaf(toml::Value::Integer(v)))
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> std::result::Result<Node, E> {
        i64::try_from(v)
            .map(|v| Node::Leaf(toml::Value::Integer(v)))
            .map_err(|_| E::custom("integer too large"))
    }
    fn visit_f64<E: de::Error>(self, v: f64) -> std::result::Result<Node, E> {
        Ok(Node::Leaf(toml::Value::Float(v)))
    }
    fn visit_str<E: de::Error>(self, v: &str) -> std::result::Result<Node, E> {
        Ok(Node::Leaf(toml::Value::String(v.to_string())))
    }
    fn visit_string<E: de::Error>(self, v: String) -> std::result::Result<Node, E> {
        Ok(Node::Leaf(toml::Value::String(v)))
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> std::result::Result<Node, A::Error> {
        let mut items = Vec::new();
        while let Some(v) = seq.next_element::<toml::Value>()? {
            items.push(v);
        }
        Ok(Node::Leaf(toml::Value::Array(items)))
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> std::result::Result<Node, A::Error> {
        let mut entries = Vec::new();
        while let Some(k) = map.next_key::<String>()? {
            let v = map.next_value_seed(NodeSeed)?;
            entries.push((k, v));
        }
        Ok(Node::Map(entries))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sweep_names_are_file_names() {
        for bad in ["../x", "a/b", "..", ".hidden", "a\\b", "c:d", "x\ny"] {
            let text = format!("name = {bad:?}\n[axes]\n\"agarose.concentration\" = [1.5]\n");
            let e = SweepSpec::from_toml_str(&text).and_then(|s| s.check());
            let e = e.expect_err(bad).to_string();
            assert!(e.contains("not a file name"), "{bad}: {e}");
        }
        let ok = SweepSpec::from_toml_str(
            "name = \"fig4-b_2.1\"\n[axes]\n\"agarose.concentration\" = [1.5]\n",
        )
        .unwrap();
        ok.check().unwrap();
    }

    #[test]
    fn document_order_is_kept_and_dotted_keys_flatten() {
        let spec = SweepSpec::from_toml_str(
            r#"
name = "t"
[base]
surface_friction.law = "inverse"
"run.max_minutes" = 30
[axes]
"surface_friction.alpha" = [1.0, 0.4]
agarose.concentration = [1.5, 2]
"#,
        )
        .unwrap();
        assert_eq!(spec.axes[0].0, "surface_friction.alpha");
        assert_eq!(spec.axes[1].0, "agarose.concentration");
        assert_eq!(spec.base.run.max_minutes, 30.0);
        let pts = spec.points();
        assert_eq!(pts.len(), 4);
        // Integer 2 is normalised to the float of the configuration.
        assert_eq!(
            pts[1].key,
            "agarose.concentration=2.0;surface_friction.alpha=1.0"
        );
    }

    #[test]
    fn structural_errors_are_sentences() {
        let e = SweepSpec::from_toml_str("name = \"t\"\n[axes]\n\"agarose.concentratio\" = [1]\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("agarose.concentratio") && e.contains("microcolony config"),
            "{e}"
        );
        let e = SweepSpec::from_toml_str("name = \"t\"\n[axes]\nseed = [1, 2]\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("top-level"), "{e}");
        let e = SweepSpec::from_toml_str("name = \"t\"\n[axes]\n\"agarose.concentration\" = 2\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("list"), "{e}");
        let e = SweepSpec::from_toml_str(
            "name = \"t\"\n[axes]\n\"agarose.concentration\" = [2.0, 2]\n",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("same configuration"), "{e}");
    }

    #[test]
    fn ids_are_readable_and_distinct() {
        let spec = SweepSpec::from_toml_str(
            "name = \"t\"\nreplicates = 2\n[axes]\n\"agarose.concentration\" = [1.5, 2.5]\n\"surface_friction.law\" = [\"constant\", \"inverse\"]\n",
        )
        .unwrap();
        let tasks = spec.tasks();
        assert_eq!(tasks.len(), 8);
        assert!(
            tasks[0].id.starts_with("Ca1.5_lawconstant__r000__"),
            "{}",
            tasks[0].id
        );
        let mut ids: Vec<_> = tasks.iter().map(|t| t.id.clone()).collect();
        ids.sort();
        ids.dedup();
        assert_eq!(ids.len(), 8);
        let mut seeds: Vec<_> = tasks.iter().map(|t| t.seed).collect();
        seeds.sort();
        seeds.dedup();
        assert_eq!(seeds.len(), 8);
    }
}
