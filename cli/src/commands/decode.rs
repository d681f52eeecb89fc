//! `dymesh decode`: a .dym file to a PC2 or MDD point cache or OBJ frames,
//! and its mesh (frame 0, with its groups) as OBJ. The frame rate goes
//! where the format can hold it: MDD frame times in seconds; PC2 counts in
//! frames only (start frame = start time x fps, sample rate 1), so it
//! cannot hold the rate itself.

use crate::failure::{bad_file, read_dym, write_failed, Failure};
use crate::progress::{report, Stage};
use clap::Args;
use dymesh_encoder::{decode_all, io, Decoded};
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args)]
pub struct DecodeArgs {
    /// The .dym file.
    input: PathBuf,
    /// Output: a .pc2 or .mdd file, or a directory (ending in `/` or existing) for OBJ frames.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Also write the connectivity with frame 0 as an OBJ file (one `o NAME` per group).
    #[arg(long)]
    mesh: Option<PathBuf>,
    /// Print a JSON object instead of text.
    #[arg(long)]
    json: bool,
}

pub fn run(a: DecodeArgs) -> Result<(), Failure> {
    let start = Instant::now();
    if a.output.is_none() && a.mesh.is_none() {
        return Err(Failure::BadInput(
            "nothing to write: give -o out.pc2, -o dir/ or --mesh out.obj".into(),
        ));
    }
    let bytes = read_dym(&a.input)?;
    let stage = Stage::new(&format!("{}: decoding", a.input.display()));
    let decoded = decode_all(&bytes).map_err(|e| bad_file(&a.input, e))?;
    let time = decoded.time();
    let Decoded {
        info,
        triangles,
        positions,
        groups,
    } = decoded;
    stage.set("writing");
    let v = info.vertex_count as usize;
    let frames = info.frame_count as usize;
    let mut written = Vec::new();
    if let Some(out) = &a.output {
        let is_dir = out.as_os_str().to_string_lossy().ends_with('/') || out.is_dir();
        if is_dir {
            io::sequence::write(out, v, frames, &positions, &triangles)
                .map_err(|e| write_failed(out, e))?;
        } else if out
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("mdd"))
        {
            io::mdd::write_timed(out, v, frames, &positions, time)
                .map_err(|e| write_failed(out, e))?;
        } else {
            let start_frame = time.map_or(0.0, |t| (t.start * t.rate.fps()) as f32);
            io::pc2::write_from(out, v, frames, &positions, start_frame)
                .map_err(|e| write_failed(out, e))?;
        }
        written.push(out.clone());
    }
    if let Some(mesh) = &a.mesh {
        io::obj::write_grouped(mesh, &positions[..v * 3], &triangles, &groups)
            .map_err(|e| write_failed(mesh, e))?;
        written.push(mesh.clone());
    }
    stage.done(None);
    let seconds = start.elapsed().as_secs_f64();
    if a.json {
        println!(
            "{}",
            json!({"command": "decode", "input": a.input, "written": written, "vertices": v,
                   "triangles": triangles.len(), "frames": frames, "seconds": seconds})
        );
    } else {
        let names: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
        report!(
            "{}: {v} vertices, {frames} frames -> {} ({seconds:.2} s)",
            a.input.display(),
            names.join(", ")
        );
    }
    Ok(())
}
