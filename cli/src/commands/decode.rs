//! `dymesh decode`: a .dym file to a PC2 point cache or OBJ frames.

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
    /// Output: a .pc2 file, or a directory (ending in `/` or existing) for OBJ frames.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Also write the connectivity with frame 0 as an OBJ file.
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
    let Decoded {
        info,
        triangles,
        positions,
    } = decode_all(&bytes).map_err(|e| bad_file(&a.input, e))?;
    stage.set("writing");
    let v = info.vertex_count as usize;
    let frames = info.frame_count as usize;
    let mut written = Vec::new();
    if let Some(out) = &a.output {
        let is_dir = out.as_os_str().to_string_lossy().ends_with('/') || out.is_dir();
        if is_dir {
            io::sequence::write(out, v, frames, &positions, &triangles)
                .map_err(|e| write_failed(out, e))?;
        } else {
            io::pc2::write(out, v, frames, &positions).map_err(|e| write_failed(out, e))?;
        }
        written.push(out.clone());
    }
    if let Some(mesh) = &a.mesh {
        io::obj::write(mesh, &positions[..v * 3], &triangles).map_err(|e| write_failed(mesh, e))?;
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
