//! What the CLI tests share: running the `rotorsim` binary and checking how it
//! ended. Each test file includes this module (`mod common;`) and uses part of it.
#![allow(dead_code)]

use std::path::Path;
use std::process::{Command, Output};

/// The `rotorsim` binary this test run built.
pub fn rotorsim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rotorsim"))
}

/// Its standard error, as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Assert that the run succeeded; the failure message is its standard error.
#[track_caller]
pub fn assert_ok(o: &Output) {
    assert!(o.status.success(), "{}", stderr(o));
}

/// Assert that the run exited with `code`; the failure message is its standard error.
#[track_caller]
pub fn assert_exit(o: &Output, code: i32) {
    assert_eq!(o.status.code(), Some(code), "{}", stderr(o));
}

/// A JSON file the run wrote.
pub fn read_json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}
