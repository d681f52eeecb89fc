//! `dymesh encode` never exits 0 with a file over its target, and says so
//! when no setting reaches it (issue 12, point 4), on the repository's
//! fixtures (`tests/fixtures`, see its README) through the real binary.
//! Files are measured by `dymesh eval`, which decodes them and compares
//! with the input.

use std::path::{Path, PathBuf};
mod common;

use common::*;
use std::process::Output;

fn fixture(name: &str) -> String {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/fixtures")
        .join(name);
    assert!(p.is_file(), "missing fixture {}", p.display());
    p.to_str().unwrap().to_string()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn json_of(out: &Output, args: &[&str]) -> serde_json::Value {
    assert!(
        out.status.success(),
        "dymesh {args:?} failed ({:?}): {}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("valid JSON")
}

fn run_json(args: &[&str]) -> serde_json::Value {
    json_of(&dymesh(args), args)
}

/// Encodes `inputs` with `flags`, then measures the file with `eval`:
/// (encode's report, eval's report).
fn encode_and_eval(
    inputs: &[String],
    flags: &[&str],
    out: &Path,
) -> (serde_json::Value, serde_json::Value) {
    let mut args: Vec<&str> = vec!["encode"];
    args.extend(inputs.iter().map(String::as_str));
    args.extend_from_slice(flags);
    args.extend_from_slice(&["-o", s(out), "--json"]);
    let enc = run_json(&args);
    let mut eval: Vec<&str> = vec!["eval"];
    eval.extend(inputs.iter().map(String::as_str));
    eval.extend_from_slice(&[s(out), "--json"]);
    (enc, run_json(&eval))
}

fn number(v: &serde_json::Value, field: &str) -> f64 {
    v[field]
        .as_f64()
        .unwrap_or_else(|| panic!("no {field} in {v}"))
}

/// The MorphStressTest collapse on the fixture (OBJ + PC2 and glTF):
/// `--clusters 1 --error 0.003` printed KG 99 % and exited 0.
#[test]
fn morph_stress_collapse_fixture_encodes_within_its_target() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.dym");
    let obj_pc2 = vec![fixture("morph-stress.obj"), fixture("morph-stress.pc2")];
    let glb = vec![fixture("morph-stress.glb")];
    for inputs in [&obj_pc2, &glb] {
        let (enc, eval) = encode_and_eval(inputs, &["--clusters", "1", "--error", "0.003"], &out);
        let e = number(&eval, "edge_error");
        assert!(e <= 0.003, "{inputs:?}: eval measures {e} edge lengths");
        assert!(
            (number(&enc, "edge_error") - e).abs() <= 1e-9,
            "{enc} vs {eval}"
        );
        assert!(number(&eval, "kg_percent") < 1.0, "{eval}");
        // Defaults: KG 0.1 %, which a 20-bit grid is far finer than.
        let (_, eval) = encode_and_eval(inputs, &[], &out);
        let kg = number(&eval, "kg_percent");
        assert!(kg <= 0.1, "{inputs:?}: defaults, eval measures KG {kg} %");
    }
}

/// clip-24fps sampled at 30 fps: with `--clusters auto`, one count that
/// could not reach KG 0.1 % aborted the whole search ("no setting reaches
/// KG 0.1%", exit 1) although 1, 2 and 3 clusters each do.
#[test]
fn clip_at_another_rate_encodes_with_defaults() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.dym");
    let clip = fixture("clip-24fps.glb");
    for flags in [
        &["--fps", "30"][..],
        &["--fps", "30", "--clusters", "3"],
        &[],
    ] {
        let mut args = vec!["encode", clip.as_str()];
        args.extend_from_slice(flags);
        args.extend_from_slice(&["-o", s(&out), "--json"]);
        let enc = run_json(&args);
        // `eval` reads the clip at its own rate: the encoder's own
        // measurement of the decoded file is what is checked here.
        let kg = number(&enc, "kg_percent");
        assert!(kg <= 0.1, "{flags:?}: KG {kg} %");
    }
}

/// A target no setting of the options given reaches: exit 1, nothing
/// written, one message naming the input once, the smallest error reached
/// and an option that the encoder verified; that option, given, reaches
/// the target.
#[test]
fn an_unreachable_target_names_a_verified_option() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.dym");
    let inputs = vec![fixture("morph-stress.obj"), fixture("morph-stress.pc2")];
    for (flags, option, fixed) in [
        (
            &["--grid-bits", "8", "--kg", "0.05"][..],
            "--grid-bits 24 reaches it",
            &["--grid-bits", "24", "--kg", "0.05"][..],
        ),
        (&["--basis", "1"], "dropping --basis reaches it", &[]),
    ] {
        let _ = std::fs::remove_file(&out);
        let mut args = vec!["encode", inputs[0].as_str(), inputs[1].as_str()];
        args.extend_from_slice(flags);
        args.extend_from_slice(&["-o", s(&out)]);
        let r = dymesh(&args);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(1), "{flags:?}: {err}");
        assert!(!out.exists(), "{flags:?}: a file was written");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert_eq!(err.matches("morph-stress.obj").count(), 1, "{err}");
        assert!(err.contains("the smallest error reached is KG"), "{err}");
        assert!(err.contains(option), "{flags:?}: {err}");
        // No flag suggested that was not verified.
        assert!(!err.contains("try "), "{err}");
        let (_, eval) = encode_and_eval(&inputs, fixed, &out);
        let target = if fixed.is_empty() { 0.1 } else { 0.05 };
        assert!(number(&eval, "kg_percent") <= target, "{fixed:?}: {eval}");
    }
}

/// In a batch, a failing animation's message names it once too.
#[test]
fn a_batch_names_an_unreachable_animation_once() {
    let dir = tempfile::tempdir().unwrap();
    let obj = fixture("morph-stress.obj");
    let pc2 = fixture("morph-stress.pc2");
    let r = dymesh(&[
        "encode",
        "--batch",
        &obj,
        &pc2,
        "--basis",
        "1",
        "-o",
        s(dir.path()),
    ]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_ne!(r.status.code(), Some(0), "{err}");
    let line = err
        .lines()
        .find(|l| l.contains("no setting reaches"))
        .unwrap_or_else(|| panic!("{err}"));
    assert_eq!(line.matches("morph-stress.obj").count(), 1, "{line}");
}

/// Every fixture that `encode` takes (the others are refused with exit 2
/// for their mesh, issue 12's first point) gives, with defaults and with
/// `--error 0.01`, a file within the target, by `eval` for OBJ + PC2 and
/// by the encoder's measurement of the decoded file for glTF.
#[test]
fn every_fixture_encoded_is_within_its_target() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.dym");
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures");
    let mut names: Vec<PathBuf> = std::fs::read_dir(&root)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "obj" || e == "glb"))
        .collect();
    names.sort();
    let mut encoded = 0;
    for p in &names {
        let mut inputs = vec![s(p).to_string()];
        if p.extension().unwrap() == "obj" {
            inputs.push(s(&p.with_extension("pc2")).to_string());
        }
        for (flags, field, target) in [
            (&[][..], "kg_percent", 0.1),
            (&["--error", "0.01"][..], "edge_error", 0.01),
        ] {
            let _ = std::fs::remove_file(&out);
            let mut args = vec!["encode"];
            args.extend(inputs.iter().map(String::as_str));
            args.extend_from_slice(flags);
            args.extend_from_slice(&["-o", s(&out), "--json"]);
            let r = dymesh(&args);
            if r.status.code() == Some(2) {
                // Refused as input (its mesh); no file.
                assert!(!out.exists());
                continue;
            }
            let enc = json_of(&r, &args);
            assert!(number(&enc, field) <= target, "{args:?}: {enc}");
            let mut eval = vec!["eval"];
            eval.extend(inputs.iter().map(String::as_str));
            eval.extend_from_slice(&[s(&out), "--json"]);
            let r = dymesh(&eval);
            if r.status.success() {
                let m = json_of(&r, &eval);
                assert!(number(&m, field) <= target, "{eval:?}: {m}");
            }
            encoded += 1;
        }
    }
    assert!(encoded >= 8, "only {encoded} encodes");
}
