//! What the binary's test files share: running `dymesh`.
#![allow(dead_code)] // not every test file uses every helper

use std::process::{Command, Output};

/// Runs the built `dymesh` with `args`.
pub fn dymesh(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dymesh"))
        .args(args)
        .output()
        .expect("run dymesh")
}

/// Runs `dymesh` with `args`, which must succeed; its stdout.
pub fn ok(args: &[&str]) -> String {
    let out = dymesh(args);
    assert!(
        out.status.success(),
        "dymesh {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}
