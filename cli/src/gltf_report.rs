//! What a glTF import read and chose, in the words and the JSON of the
//! tool: `encode` and `eval` report the clip they sampled, `info` lists a
//! glTF's meshes and clips.

use dymesh_encoder::io::gltf_import::{Clip, Report};
use dymesh_encoder::{Animation, FrameRate};
use serde_json::{json, Value};
use std::path::Path;

/// `24 fps`, `30000/1001 fps (29.970)`.
pub(crate) fn rate_text(r: FrameRate) -> String {
    if r.denominator == 1 {
        format!("{} fps", r.numerator)
    } else {
        format!("{}/{} fps ({:.3})", r.numerator, r.denominator, r.fps())
    }
}

/// `24/1`: the exact fraction.
pub(crate) fn rate_fraction(r: FrameRate) -> String {
    format!("{}/{}", r.numerator, r.denominator)
}

/// `0 "Survey"`, or `0` for a clip without a name.
pub(crate) fn clip_label(c: &Clip) -> String {
    if c.name.is_empty() {
        c.index.to_string()
    } else {
        format!("{} \"{}\"", c.index, c.name)
    }
}

/// Seconds as `3.4167 s`.
pub(crate) fn seconds(s: f64) -> String {
    format!("{:.4} s", s)
}

/// A clip in JSON: index, name, start, duration, channels, keys,
/// interpolation.
pub(crate) fn clip_json(c: &Clip) -> Value {
    json!({
        "index": c.index,
        "name": c.name,
        "start": c.start,
        "duration": c.duration(),
        "channels": c.channels,
        "keys": c.keys,
        "interpolation": c.interpolations,
    })
}

/// The `gltf` object of `encode --json`.
pub(crate) fn report_json(input: &Path, r: &Report, anim: &Animation) -> Value {
    let mut sampled = clip_json(&r.clip);
    let o = sampled.as_object_mut().expect("an object");
    o.insert("frames".into(), json!(r.frames));
    o.insert("rate".into(), json!(rate_fraction(r.rate)));
    o.insert("fps".into(), json!(r.rate.fps()));
    o.insert("rate_rule".into(), json!(r.rate_rule.name()));
    let others: Vec<Value> = r
        .clips
        .iter()
        .filter(|c| c.index != r.clip.index)
        .map(clip_json)
        .collect();
    let groups: Vec<Value> = anim
        .groups
        .iter()
        .map(|g| {
            json!({"name": g.name, "vertices": [g.vertices.start, g.vertices.end],
                   "triangles": [g.triangles.start, g.triangles.end]})
        })
        .collect();
    let skipped: Vec<Value> = r
        .skipped
        .iter()
        .map(|s| json!({"name": s.name, "reason": s.reason}))
        .collect();
    json!({
        "input": input,
        "animation": sampled,
        "other_animations": others,
        "groups": groups,
        "skipped_primitives": skipped,
        "dropped_degenerate_triangles": r.dropped_degenerate,
    })
}

/// The text lines of what a glTF import sampled, for `encode`.
pub(crate) fn report_lines(input: &Path, r: &Report, anim: &Animation) -> Vec<String> {
    let c = &r.clip;
    let of = if r.clips.len() == 1 {
        "the only one".to_string()
    } else {
        format!("of {}", r.clips.len())
    };
    let mut lines = vec![format!(
        "{}: animation {} ({of}): {} from {}, {} frames at {} ({})",
        input.display(),
        clip_label(c),
        seconds(c.duration()),
        seconds(c.start),
        r.frames,
        rate_text(r.rate),
        r.rate_rule.describe()
    )];
    let others: Vec<String> = r
        .clips
        .iter()
        .filter(|o| o.index != c.index)
        .map(|o| format!("{} ({})", clip_label(o), seconds(o.duration())))
        .collect();
    if !others.is_empty() {
        lines.push(format!(
            "  other animations: {}; choose one with --animation N",
            others.join(", ")
        ));
    }
    let shown: Vec<String> = anim
        .groups
        .iter()
        .take(8)
        .map(|g| {
            format!(
                "{} ({} vertices, {} triangles)",
                g.name,
                g.vertices.len(),
                g.triangles.len()
            )
        })
        .collect();
    let more = anim.groups.len().saturating_sub(shown.len());
    lines.push(format!(
        "  {} group{}: {}{}",
        anim.groups.len(),
        if anim.groups.len() == 1 { "" } else { "s" },
        shown.join(", "),
        if more > 0 {
            format!(", and {more} more")
        } else {
            String::new()
        }
    ));
    if r.dropped_degenerate > 0 {
        lines.push(format!(
            "  {} degenerate strip/fan triangle(s) dropped (two equal corners: not drawn)",
            r.dropped_degenerate
        ));
    }
    for s in &r.skipped {
        let why = if s.reason.starts_with("no ") {
            s.reason.to_string()
        } else {
            format!("{}, not triangles", s.reason)
        };
        lines.push(format!("  skipped primitive {}: {why}", s.name));
    }
    lines
}
