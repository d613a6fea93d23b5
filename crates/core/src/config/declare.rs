//! The machinery behind the key table of `keys.rs`: the `declare_config!` macro, the key
//! descriptor [`Key`] it generates for every key, the declared bounds and their checks.
//!
//! Nothing here names a key: a key is declared in `keys.rs` alone.

use super::Config;
use std::fmt;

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

/// Refuses `value` of `key` unless `ok` holds and the value is finite.
pub(crate) fn check(key: &str, value: f64, ok: bool, allowed: &str) -> Result<(), ConfigError> {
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

/// One configuration key, as declared once in `keys.rs`.
#[derive(Clone, Copy)]
pub struct Key {
    /// The dotted name, `section.key` (or `key` at the top level), as in TOML and `--set`.
    pub name: &'static str,
    /// The unit, or the choices (`a|b`) of an enum-valued key.
    pub unit: &'static str,
    /// What the key means (its doc comment in `keys.rs`).
    pub meaning: &'static str,
    /// The declared bound; `None`: every value of the key's type is allowed.
    pub bound: Option<Bound>,
    /// Checks the key's value in a configuration against its bound.
    pub check: fn(&Config) -> Result<(), ConfigError>,
}

/// A key's declared bound.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bound {
    /// Constant ends, declared as `(v > 0)`, `(0 < v <= 1)`, `(2 <= v <= 32)`, …; the message
    /// is generated from them, `note` appended to it.
    Range {
        lo: Option<End>,
        hi: Option<End>,
        note: &'static str,
    },
    /// A condition that involves other keys or applies under one model choice only, declared
    /// as `(|c, v| condition, "message", args…)` or `(|c, v| if applies => condition, …)`.
    Relation,
}

/// One end of a [`Bound::Range`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct End {
    pub value: f64,
    pub inclusive: bool,
}

impl End {
    /// An end the range excludes (`<`).
    pub const fn open(value: f64) -> Self {
        Self {
            value,
            inclusive: false,
        }
    }

    /// An end the range includes (`<=`).
    pub const fn closed(value: f64) -> Self {
        Self {
            value,
            inclusive: true,
        }
    }
}

impl Bound {
    /// Whether `x` lies within a range (a relation is not decided here).
    pub fn admits(&self, x: f64) -> bool {
        match self {
            Bound::Range { lo, hi, .. } => {
                lo.is_none_or(|l| {
                    if l.inclusive {
                        x >= l.value
                    } else {
                        x > l.value
                    }
                }) && hi.is_none_or(|h| {
                    if h.inclusive {
                        x <= h.value
                    } else {
                        x < h.value
                    }
                })
            }
            Bound::Relation => true,
        }
    }

    /// The message of a range for a real (`integer` false) or an integer key.
    pub fn message(&self, integer: bool) -> String {
        let Bound::Range { lo, hi, note } = *self else {
            return String::new();
        };
        let text = match (lo, hi) {
            (Some(l), None) if l.value == 0.0 && !integer => {
                if l.inclusive {
                    "it must be zero or positive".to_string()
                } else {
                    "it must be a positive number".to_string()
                }
            }
            (Some(l), None) if l.inclusive => format!("it must be at least {}", l.value),
            (Some(l), None) => format!("it must exceed {}", l.value),
            (None, Some(h)) if h.inclusive => format!("it must be at most {}", h.value),
            (None, Some(h)) => format!("it must be below {}", h.value),
            (Some(l), Some(h)) if integer && l.inclusive && h.inclusive => {
                format!("it must lie in {}..={}", l.value, h.value)
            }
            (Some(l), Some(h)) => format!(
                "it must lie in {}{}, {}{}",
                if l.inclusive { '[' } else { '(' },
                l.value,
                h.value,
                if h.inclusive { ']' } else { ')' }
            ),
            (None, None) => "it may be anything".to_string(),
        };
        text + note
    }
}

/// The value types a bounded key may have.
pub(crate) trait KeyValue: Copy {
    const INTEGER: bool;
    fn as_f64(self) -> f64;
}

impl KeyValue for f64 {
    const INTEGER: bool = false;
    fn as_f64(self) -> f64 {
        self
    }
}

macro_rules! integer_key_value {
    ($($t:ty),*) => {$(
        impl KeyValue for $t {
            const INTEGER: bool = true;
            fn as_f64(self) -> f64 {
                self as f64
            }
        }
    )*};
}
integer_key_value!(u32, u64, usize);

/// Checks `v` of `key` against a [`Bound::Range`].
pub(crate) fn check_range<T: KeyValue>(key: &str, v: T, bound: Bound) -> Result<(), ConfigError> {
    let x = v.as_f64();
    if bound.admits(x) && x.is_finite() {
        Ok(())
    } else {
        check(key, x, false, &bound.message(T::INTEGER))
    }
}

/// A doc comment's text without the space after `///`.
pub(crate) const fn meaning(doc: &'static str) -> &'static str {
    match doc.as_bytes() {
        [b' ', rest @ ..] => match std::str::from_utf8(rest) {
            Ok(s) => s,
            Err(_) => panic!("a doc comment is UTF-8"),
        },
        _ => doc,
    }
}

/// The ends of a range bound, from the forms `keys.rs` may write.
macro_rules! range {
    ($v:ident > $lo:literal) => {
        (Some(End::open($lo as f64)), None)
    };
    ($v:ident >= $lo:literal) => {
        (Some(End::closed($lo as f64)), None)
    };
    ($v:ident < $hi:literal) => {
        (None, Some(End::open($hi as f64)))
    };
    ($v:ident <= $hi:literal) => {
        (None, Some(End::closed($hi as f64)))
    };
    ($lo:literal < $v:ident < $hi:literal) => {
        (Some(End::open($lo as f64)), Some(End::open($hi as f64)))
    };
    ($lo:literal < $v:ident <= $hi:literal) => {
        (Some(End::open($lo as f64)), Some(End::closed($hi as f64)))
    };
    ($lo:literal <= $v:ident < $hi:literal) => {
        (Some(End::closed($lo as f64)), Some(End::open($hi as f64)))
    };
    ($lo:literal <= $v:ident <= $hi:literal) => {
        (Some(End::closed($lo as f64)), Some(End::closed($hi as f64)))
    };
}

/// One [`Key`] descriptor: `name`, `unit`, doc text; the field's path in [`Config`]; the bound.
/// (The internal `@` rules come first: a rule that starts with `$name:expr` must not see them.)
macro_rules! key {
    // A range: gathers its tokens up to an optional `, "note"` (appended to its message).
    (@range $name:expr, $unit:literal, $doc:literal; $($path:ident).+; [$($range:tt)+]; , $note:literal) => {
        key!(@bound $name, $unit, $doc; $($path).+; [$($range)+]; $note)
    };
    (@range $name:expr, $unit:literal, $doc:literal; $($path:ident).+; [$($range:tt)*]; $next:tt $($rest:tt)*) => {
        key!(@range $name, $unit, $doc; $($path).+; [$($range)* $next]; $($rest)*)
    };
    (@range $name:expr, $unit:literal, $doc:literal; $($path:ident).+; [$($range:tt)+];) => {
        key!(@bound $name, $unit, $doc; $($path).+; [$($range)+]; "")
    };
    (@bound $name:expr, $unit:literal, $doc:literal; $($path:ident).+; [$($range:tt)+]; $note:literal) => {{
        const BOUND: Bound = {
            let (lo, hi) = range!($($range)+);
            Bound::Range { lo, hi, note: $note }
        };
        Key {
            name: $name,
            unit: $unit,
            meaning: meaning($doc),
            bound: Some(BOUND),
            check: |c: &Config| check_range($name, c.$($path).+, BOUND),
        }
    }};
    // No bound: any value of the type.
    ($name:expr, $unit:literal, $doc:literal; $($path:ident).+;) => {
        Key {
            name: $name,
            unit: $unit,
            meaning: meaning($doc),
            bound: None,
            check: |_: &Config| Ok(()),
        }
    };
    // A relation that applies under one model choice only: `|c, v| if applies => condition, message…`.
    ($name:expr, $unit:literal, $doc:literal; $($path:ident).+;
        |$c:ident, $v:ident| if $applies:expr => $ok:expr, $($message:tt)+) => {
        Key {
            name: $name,
            unit: $unit,
            meaning: meaning($doc),
            bound: Some(Bound::Relation),
            check: |$c: &Config| {
                if !$applies {
                    return Ok(());
                }
                let $v = $c.$($path).+;
                check($name, KeyValue::as_f64($v), $ok, &format!($($message)+))
            },
        }
    };
    // A relation: `|c, v| condition, message…`.
    ($name:expr, $unit:literal, $doc:literal; $($path:ident).+;
        |$c:ident, $v:ident| $ok:expr, $($message:tt)+) => {
        Key {
            name: $name,
            unit: $unit,
            meaning: meaning($doc),
            bound: Some(Bound::Relation),
            check: |$c: &Config| {
                let $v = $c.$($path).+;
                check($name, KeyValue::as_f64($v), $ok, &format!($($message)+))
            },
        }
    };
    // A range with constant ends: `v > 0`, `0 < v <= 1`, `2 <= v <= 32`, `v >= 1, " step"`, …
    ($name:expr, $unit:literal, $doc:literal; $($path:ident).+; $($range:tt)+) => {
        key!(@range $name, $unit, $doc; $($path).+; []; $($range)+)
    };
}

/// Declares every configuration key once — field, default, unit, meaning (its doc comment) and
/// bound — and generates from that one declaration the section structs with their `Default`,
/// [`Config`] itself, `DOCS` and `KEYS`. See `keys.rs` for the table and the forms of a bound.
///
/// A key's doc comment must be one line: it is the meaning `microcolony config` prints.
macro_rules! declare_config {
    (
        $(#[$root_meta:meta])*
        pub struct $Root:ident {
            $(
                #[doc = $rdoc:literal]
                $rkey:ident: $rty:ty = $rdefault:expr, $runit:literal $(, ($($rbound:tt)+))?;
            )*
            $(
                [$sec:ident] $Sec:ident {
                    $(
                        #[doc = $doc:literal]
                        $key:ident: $ty:ty = $default:expr, $unit:literal $(, ($($bound:tt)+))?;
                    )*
                }
            )*
        }
    ) => {
        $(
            #[doc = concat!("The `[", stringify!($sec), "]` section of the configuration.")]
            #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
            #[serde(deny_unknown_fields, default)]
            pub struct $Sec {
                $(
                    #[doc = $doc]
                    #[doc = ""]
                    #[doc = concat!("[", $unit, "]")]
                    pub $key: $ty,
                )*
            }

            impl Default for $Sec {
                fn default() -> Self {
                    Self {
                        $($key: $default,)*
                    }
                }
            }
        )*

        $(#[$root_meta])*
        #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields, default)]
        pub struct $Root {
            $(
                #[doc = $rdoc]
                pub $rkey: $rty,
            )*
            $(pub $sec: $Sec,)*
        }

        impl Default for $Root {
            fn default() -> Self {
                Self {
                    $($rkey: $rdefault,)*
                    $($sec: $Sec::default(),)*
                }
            }
        }

        /// (dotted key, unit, meaning) for every configuration key, in the order of the TOML;
        /// `microcolony config` prints these.
        pub const DOCS: &[(&str, &str, &str)] = &[
            $((stringify!($rkey), $runit, meaning($rdoc)),)*
            $($((concat!(stringify!($sec), ".", stringify!($key)), $unit, meaning($doc)),)*)*
        ];

        /// Every configuration key with its bound and check, in the order of the TOML.
        pub const KEYS: &[Key] = &[
            $(key!(stringify!($rkey), $runit, $rdoc; $rkey; $($($rbound)+)?),)*
            $($(key!(
                concat!(stringify!($sec), ".", stringify!($key)), $unit, $doc;
                $sec.$key; $($($bound)+)?
            ),)*)*
        ];
    };
}

pub(crate) use {declare_config, key, range};
