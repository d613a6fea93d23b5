//! Fuzzing the configuration path (decision 0024): TOML text and `--set` assignments, made of
//! the declared keys with odd values, of mangled keys and of arbitrary text, never panic;
//! each is accepted or refused with a message.

use microcolony::config::{Config, DOCS};
use proptest::prelude::*;

/// Values that probe the parsers: odd numbers, types, text.
fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|v| format!("{v:e}")),
        any::<i64>().prop_map(|v| v.to_string()),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("1e400".to_string()),
        Just("-0".to_string()),
        Just("true".to_string()),
        Just("\"text\"".to_string()),
        Just("[1, 2]".to_string()),
        Just("{ a = 1 }".to_string()),
        Just("".to_string()),
        "[ -~]{0,12}",
    ]
}

/// A declared key, or one mangled.
fn key() -> impl Strategy<Value = String> {
    let names: Vec<String> = DOCS.iter().map(|d| d.0.to_string()).collect();
    prop_oneof![
        4 => proptest::sample::select(names.clone()),
        1 => (proptest::sample::select(names), "[a-z._]{0,3}").prop_map(|(k, x)| format!("{k}{x}")),
        1 => "[a-z_.\\[\\]=]{0,16}",
    ]
}

fn toml_of(pairs: &[(String, String)]) -> String {
    let mut out = String::new();
    for (k, v) in pairs {
        match k.split_once('.') {
            Some((s, f)) => out.push_str(&format!("[{s}]\n{f} = {v}\n")),
            None => out.push_str(&format!("{k} = {v}\n")),
        }
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn no_toml_or_set_input_panics(
        file in proptest::collection::vec((key(), value()), 0..6),
        sets in proptest::collection::vec((key(), value()), 0..6),
        raw in "[ -~\\n]{0,64}",
    ) {
        let text = toml_of(&file);
        let sets: Vec<String> = sets.iter().map(|(k, v)| format!("{k}={v}")).collect();
        for t in [text.as_str(), raw.as_str()] {
            if let Ok(c) = Config::layered(None, Some(("fuzz.toml", t)), &sets) {
                // Validation names a key whenever it refuses.
                if let Err(e) = c.validate() {
                    prop_assert!(!e.key.is_empty());
                    prop_assert!(e.to_string().contains(&e.key));
                }
            }
        }
        for s in &sets {
            let _ = Config::default().with_override(s).map(|c| c.validate());
        }
    }
}
