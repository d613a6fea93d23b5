//! Helpers shared by the CLI tests.
#![allow(dead_code)]

use std::path::Path;
use std::process::Command;

/// The `microcolony` binary under test.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_microcolony"))
}

/// A JSON file as a value.
pub fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}
