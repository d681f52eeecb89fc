//! `dymesh demo`: a procedural animation encoded, decoded and reported,
//! without any file.

use crate::args::RateArgs;
use crate::failure::{write_failed, Failure};
use crate::progress::{report, Stage};
use clap::Args;
use dymesh_cli::synth;
use dymesh_encoder::metrics::{bpfv, ErrorAccumulator};
use dymesh_encoder::{decode_all, encode, io};
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args)]
pub struct DemoArgs {
    #[command(flatten)]
    rate: RateArgs,
    /// Frames of the procedural animation.
    #[arg(long, default_value = "120")]
    frames: usize,
    /// Approximate vertex count of the procedural animation.
    #[arg(long, default_value = "2048")]
    vertices: usize,
    /// Also write the compressed demo here.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Print a JSON object instead of text.
    #[arg(long)]
    json: bool,
}

pub fn run(a: DemoArgs) -> Result<(), Failure> {
    let anim = synth::generate(&synth::SynthParams::with_size(a.vertices, a.frames));
    let start = Instant::now();
    let stage = Stage::new("encoding the demo");
    let encoded = encode(&anim, &a.rate.options())?;
    stage.done(None);
    let encode_s = start.elapsed().as_secs_f64();
    let start = Instant::now();
    let decoded = decode_all(&encoded.bytes)
        .map_err(|e| Failure::Other(format!("decoding the demo: {e}")))?
        .positions;
    let decode_s = start.elapsed().as_secs_f64();
    let report = ErrorAccumulator::new(&anim).compare(&decoded);
    let raw = anim.positions.len() * 4;
    let rate = bpfv(encoded.bytes.len(), anim.vertex_count, anim.frame_count);
    if let Some(out) = &a.output {
        io::write_atomic(out, &encoded.bytes).map_err(|e| write_failed(out, e))?;
    }
    if a.json {
        println!(
            "{}",
            json!({"command": "demo", "vertices": anim.vertex_count, "triangles": anim.triangles.len(),
            "frames": anim.frame_count, "raw_bytes": raw, "bytes": encoded.bytes.len(), "bpfv": rate,
            "kg_percent": report.kg_percent, "max_abs": report.max_abs, "basis_sizes": encoded.basis_sizes,
            "encode_seconds": encode_s, "decode_seconds": decode_s})
        );
    } else {
        report!("dymesh demo: procedural swimming tube + orbiting cube, {} vertices, {} triangles, {} frames",
            anim.vertex_count, anim.triangles.len(), anim.frame_count);
        report!(
            "  raw f32 {} bytes -> {} bytes ({:.1}:1, {:.4} bpfv)",
            raw,
            encoded.bytes.len(),
            raw as f64 / encoded.bytes.len() as f64,
            rate
        );
        report!(
            "  KG error {:.4} % (measured on the decoded frames), basis {:?}",
            report.kg_percent,
            encoded.basis_sizes
        );
        report!(
            "  encode {:.2} s, decode all frames {:.3} s",
            encode_s,
            decode_s
        );
    }
    Ok(())
}
