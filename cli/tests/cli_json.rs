//! Every `dymesh` command with `--json`: its output parses and has exactly
//! the fields, with the types, that docs/cli-json.md documents.

use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

/// `command name -> (field -> type)` from the tables of docs/cli-json.md.
fn schemas() -> BTreeMap<String, BTreeMap<String, String>> {
    let doc =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/cli-json.md"))
            .unwrap();
    let mut out = BTreeMap::new();
    let mut current: Option<String> = None;
    for line in doc.lines() {
        if let Some(h) = line.strip_prefix("## `") {
            current = Some(h.trim_end_matches('`').to_string());
            out.insert(current.clone().unwrap(), BTreeMap::new());
        } else if let (Some(c), Some(row)) = (&current, line.strip_prefix("| `")) {
            let mut cells = row.split(" | ");
            let field = cells.next().unwrap().trim_end_matches('`').to_string();
            let ty = cells.next().unwrap().replace("\\|", "|");
            out.get_mut(c).unwrap().insert(field, ty);
        }
    }
    out
}

fn type_ok(v: &Value, ty: &str) -> bool {
    ty.split('|').any(|t| match t {
        "string" => v.is_string(),
        "integer" => v.is_u64() || v.is_i64(),
        "number" => v.is_number(),
        "boolean" => v.is_boolean(),
        "array" => v.is_array(),
        "object" => v.is_object(),
        "null" => v.is_null(),
        other => panic!("unknown type {other} in docs/cli-json.md"),
    })
}

fn check(schemas: &BTreeMap<String, BTreeMap<String, String>>, v: &Value) {
    let obj = v.as_object().expect("a JSON object");
    let name = obj["command"].as_str().unwrap();
    let schema = schemas
        .get(name)
        .unwrap_or_else(|| panic!("{name} not documented"));
    let got: Vec<&String> = obj.keys().collect();
    let want: Vec<&String> = schema.keys().collect();
    assert_eq!(got, want, "fields of `{name}`");
    for (field, ty) in schema {
        assert!(
            type_ok(&obj[field], ty),
            "`{name}`.{field} = {} is not {ty}",
            obj[field]
        );
    }
}

fn run(args: &[&str]) -> Value {
    let out = Command::new(env!("CARGO_BIN_EXE_dymesh"))
        .args(args)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "dymesh {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text.lines().count(), 1, "one line: {text}");
    serde_json::from_str(&text).unwrap()
}

#[test]
fn every_command_matches_its_documented_schema() {
    let schemas = schemas();
    for c in [
        "encode",
        "encode_gltf",
        "encode_batch",
        "decode",
        "info",
        "info_gltf",
        "eval",
        "demo",
        "export",
    ] {
        assert!(schemas.contains_key(c), "docs/cli-json.md lacks {c}");
    }
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    let small = ["--frames", "8", "--vertices", "300"];
    let demo = run(&[&["demo", "-o", &p("demo.dym")][..], &small].concat());
    check(&schemas, &demo);
    let mut seen = vec!["demo".to_string()];
    let all = vec![
        run(&["info", &p("demo.dym")]),
        run(&[
            "decode",
            &p("demo.dym"),
            "-o",
            &p("demo.pc2"),
            "--mesh",
            &p("demo.obj"),
        ]),
        run(&[
            "encode",
            &p("demo.obj"),
            &p("demo.pc2"),
            "-o",
            &p("again.dym"),
            "--clusters",
            "2",
        ]),
        run(&[
            "encode",
            "--batch",
            &p("demo.obj"),
            &p("demo.pc2"),
            &p("demo.obj"),
            "-o",
            &p("batch/"),
            "--clusters",
            "1",
            "--reorder",
        ]),
        run(&["eval", &p("demo.obj"), &p("demo.pc2"), &p("demo.dym")]),
        run(&[
            "eval",
            &p("demo.obj"),
            &p("demo.pc2"),
            &p("demo.dym"),
            "--plot",
            &p("rd.svg"),
            "--sweep-kg",
            "0.1,0.5",
            "--sweep-clusters",
            "2",
            "--plot-frames",
            &p("err.svg"),
        ]),
        run(&["export", &p("demo.dym"), "-o", &p("demo.glb")]),
        run(&["info", &fixture("three-primitives.glb")]),
        run(&[
            "encode",
            &fixture("three-primitives.glb"),
            "--animation",
            "1",
            "-o",
            &p("wave.dym"),
            "--clusters",
            "1",
        ]),
        run(&[
            "export",
            &p("demo.dym"),
            "-o",
            &p("demo.gltf"),
            "--frames",
            "--step",
        ]),
    ];
    // glTF out: the fixture with both clips in the extension.
    let asset = run(&[
        "encode",
        &fixture("three-primitives.glb"),
        "-o",
        &p("three.glb"),
        "--clusters",
        "1",
    ]);
    assert_eq!(asset["clips"].as_array().unwrap().len(), 2);
    assert_eq!(asset["clips"][1]["name"], "Wave");
    assert_eq!(asset["clips"][1]["frames"], 106);
    assert_eq!(
        asset["clips"][0]["primitives"][2],
        serde_json::json!({"mesh": 1, "primitive": 0, "group": 2, "node": 2})
    );
    assert_eq!(asset["dropped"]["animations"].as_array().unwrap().len(), 2);
    assert_eq!(
        asset["output_bytes"].as_u64().unwrap(),
        std::fs::metadata(p("three.glb")).unwrap().len()
    );
    check(&schemas, &asset);
    seen.push("encode_gltf".to_string());
    assert!(asset["fallback"].is_null());
    // The same with the morph-target fallback, then exported as a plain
    // glTF (the fallback computed again at --fallback-kg).
    let with = run(&[
        "encode",
        &fixture("three-primitives.glb"),
        "-o",
        &p("three-fb.glb"),
        "--clusters",
        "1",
        "--fallback",
        "morph",
    ]);
    check(&schemas, &with);
    let fb = &with["fallback"];
    assert_eq!(fb["kg_target"], 0.1);
    assert_eq!(fb["meshes"].as_array().unwrap().len(), 2);
    for m in fb["meshes"].as_array().unwrap() {
        let t = m["targets"].as_u64().unwrap();
        assert!((1..=255).contains(&t), "{m}");
        assert!(m["kg_percent"].as_f64().unwrap() <= 0.1, "{m}");
    }
    let plain = run(&[
        "export",
        &p("three-fb.glb"),
        "-o",
        &p("three-plain.gltf"),
        "--fallback-kg",
        "0.05",
    ]);
    check(&schemas, &plain);
    seen.push("export_gltf".to_string());
    assert_eq!(plain["fallback"]["kg_target"], 0.05);
    assert_eq!(plain["container"], "gltf");
    assert!(plain["removed_bytes"].as_u64().unwrap() > 0);
    for m in plain["fallback"]["meshes"].as_array().unwrap() {
        assert!(m["kg_percent"].as_f64().unwrap() <= 0.05, "{m}");
    }
    let text = std::fs::read_to_string(p("three-plain.gltf")).unwrap();
    assert!(
        !text.contains("DYMESH_mesh_animation"),
        "the extension is gone"
    );
    for v in &all {
        check(&schemas, v);
        seen.push(v["command"].as_str().unwrap().to_string());
    }
    for c in schemas.keys() {
        assert!(seen.contains(c), "{c} documented but not run");
    }
    // What the outputs say is true.
    let batch = &all[3];
    assert_eq!(batch["results"].as_array().unwrap().len(), 2);
    assert!(
        dir.path().join("batch/demo.dym").exists() || dir.path().join("batch/demo-1.dym").exists()
    );
    assert_eq!(batch["results"][0]["sted"], Value::Null);
    let eval = &all[5];
    assert_eq!(eval["sweep"].as_array().unwrap().len(), 2);
    assert_eq!(
        eval["frame_errors"]["rms_percent"]
            .as_array()
            .unwrap()
            .len(),
        8
    );
    for svg in ["rd.svg", "err.svg"] {
        let s = std::fs::read_to_string(dir.path().join(svg)).unwrap();
        assert!(s.contains("<svg"), "{svg}");
    }
    assert_eq!(all[4]["sweep"], Value::Null);
    assert_eq!(all[6]["form"], "pca");
    assert_eq!(all[9]["container"], "gltf");
    assert_eq!(all[9]["form"], "frames");
    // glTF: info lists, encode reports the clip it sampled (docs/cli-json.md).
    let info = &all[7];
    assert_eq!(info["vertices"], 928);
    let names: Vec<&str> = info["meshes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["Body", "Eyes"]);
    assert_eq!(info["meshes"][0]["primitives"], 2);
    assert_eq!(info["animations"][1]["name"], "Wave");
    assert_eq!(info["animations"][1]["frames"], 106);
    assert_eq!(all[2]["gltf"], Value::Null);
    let g = &all[8]["gltf"];
    for (field, ty) in [
        ("input", "string"),
        ("animation", "object"),
        ("other_animations", "array"),
        ("groups", "array"),
        ("skipped_primitives", "array"),
        ("dropped_degenerate_triangles", "integer"),
    ] {
        assert!(type_ok(&g[field], ty), "gltf.{field} = {}", g[field]);
    }
    let a = &g["animation"];
    assert_eq!(a["index"], 1);
    assert_eq!(a["name"], "Wave");
    assert_eq!(a["frames"], 106);
    assert_eq!(a["rate"], "30/1");
    assert_eq!(a["rate_rule"], "key_rate");
    assert_eq!(g["other_animations"][0]["name"], "Idle");
    assert_eq!(g["groups"][1]["name"], "Body/Cloth");
    assert_eq!(g["groups"][1]["vertices"], serde_json::json!([405, 806]));
}

/// A fixture of tests/fixtures.
fn fixture(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/fixtures")
        .join(name)
        .to_str()
        .unwrap()
        .to_string()
}

#[test]
fn quiet_prints_nothing_and_errors_print_no_json() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().join("q.dym");
    let out = Command::new(env!("CARGO_BIN_EXE_dymesh"))
        .args([
            "demo",
            "--frames",
            "4",
            "--vertices",
            "200",
            "--quiet",
            "-o",
        ])
        .arg(&d)
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(out.stdout.is_empty() && out.stderr.is_empty());
    let out = Command::new(env!("CARGO_BIN_EXE_dymesh"))
        .args(["info", "--json"])
        .arg(dir.path().join("missing.dym"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(out.stdout.is_empty());
}
