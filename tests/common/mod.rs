//! Helpers shared by the root package's glTF tests.

use std::path::{Path, PathBuf};

/// `viewer/`, where `npm ci` installs the Khronos glTF validator.
pub fn viewer_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("viewer")
}

/// Runs the Khronos glTF validator (`viewer/validate.mjs`) on `files`: 0
/// errors, and 0 warnings too when `no_warnings`. Without the validator
/// installed (`npm ci` in viewer/, as `.ci/run` does before the tests) it is
/// skipped with a message, and fails under `CI=true`.
pub fn validate(files: &[PathBuf], no_warnings: bool) {
    let dir = viewer_dir();
    if !dir.join("node_modules/gltf-validator").exists() {
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "the glTF validator is not installed under CI: run npm ci in viewer/"
        );
        println!("validator skipped: run viewer/test.sh (npm ci) to install it");
        return;
    }
    let out = std::process::Command::new("node")
        .arg(dir.join("validate.mjs"))
        .args(files)
        .output()
        .expect("node runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    println!("{stdout}");
    assert!(
        out.status.success(),
        "validator: {stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for line in stdout.lines() {
        let report: serde_json::Value = serde_json::from_str(line).unwrap();
        assert_eq!(report["errors"], 0, "{line}");
        if no_warnings {
            assert_eq!(report["warnings"], 0, "{line}");
        }
    }
}
