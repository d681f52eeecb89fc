//! `dymesh eval`: a file against the original animation (bytes, bpfv, KG
//! error, STED, max error), with rate-distortion and per-frame plots.

use crate::args::parse_clusters;
use crate::failure::{bad_file, read_dym, write_failed, Failure};
use crate::progress::{report, Stage};
use clap::Args;
use dymesh_cli::plot;
use dymesh_cli::sweep::rd_sweep;
use dymesh_encoder::metrics::{bpfv, frame_errors_percent, sted, ErrorAccumulator, StedParams};
use dymesh_encoder::{decode_all, io, ClusterCount, Decoded};
use serde_json::json;
use std::path::PathBuf;

#[derive(Args)]
pub struct EvalArgs {
    /// The original animation's inputs (as for `encode`) followed by the .dym file.
    #[arg(required = true, num_args = 2..)]
    files: Vec<PathBuf>,
    /// Draw the rate-distortion curve (bpfv vs KG error and vs STED) of a sweep of --sweep-kg targets into this SVG.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// KG targets (percent) of the --plot sweep, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "0.02,0.05,0.1,0.2,0.5")]
    sweep_kg: Vec<f64>,
    /// Cluster count of the --plot sweep (`auto` searches the best count for every point: slower).
    #[arg(long, default_value = "auto", value_parser = parse_clusters)]
    sweep_clusters: ClusterCount,
    /// Draw the file's error per frame (RMS and max distance, % of the bounding-box diagonal) into this SVG.
    #[arg(long)]
    plot_frames: Option<PathBuf>,
    /// Print a JSON object instead of text.
    #[arg(long)]
    json: bool,
}

pub fn run(a: EvalArgs) -> Result<(), Failure> {
    let (dym, originals) = a.files.split_last().expect("clap requires two files");
    let stage = Stage::new("reading the original");
    let anim = io::load_animation(originals)?;
    stage.set(&format!("decoding {}", dym.display()));
    let bytes = read_dym(dym)?;
    let Decoded {
        info,
        positions: decoded,
        ..
    } = decode_all(&bytes).map_err(|e| bad_file(dym, e))?;
    if info.vertex_count as usize != anim.vertex_count
        || info.frame_count as usize != anim.frame_count
    {
        return Err(Failure::BadInput(format!(
            "{} has {} vertices x {} frames, the original {} x {}",
            dym.display(),
            info.vertex_count,
            info.frame_count,
            anim.vertex_count,
            anim.frame_count
        )));
    }
    if !info.keeps_order() {
        return Err(Failure::BadInput(format!(
            "{} was encoded with --reorder: its vertices cannot be compared with the original's",
            dym.display()
        )));
    }
    stage.set("measuring");
    let report = ErrorAccumulator::new(&anim).compare(&decoded);
    let s = sted(&anim, &decoded, StedParams::default());
    stage.done(None);
    let rate = bpfv(bytes.len(), anim.vertex_count, anim.frame_count);
    let mut sweep = None;
    let mut plots = vec![];
    let file_name = dym
        .file_name()
        .map_or(String::new(), |n| n.to_string_lossy().into_owned());
    if let Some(path) = &a.plot {
        let stage = Stage::new("sweep");
        let points = rd_sweep(&anim, &a.sweep_kg, a.sweep_clusters, |kg| {
            stage.set(&format!("sweep: encoding at KG {kg} %"))
        })?;
        stage.done(None);
        let marked = plot::RdPoint {
            label: file_name.clone(),
            bpfv: rate,
            kg_percent: report.kg_percent,
            sted: s,
        };
        let title = format!(
            "{}: {} vertices x {} frames, rate-distortion",
            originals[0]
                .file_stem()
                .map_or(String::new(), |n| n.to_string_lossy().into_owned()),
            anim.vertex_count,
            anim.frame_count
        );
        plot::rd_svg(path, &title, &points, Some(&marked)).map_err(|e| write_failed(path, e))?;
        plots.push(path.clone());
        sweep = Some(points);
    }
    let mut frame_errors = None;
    if let Some(path) = &a.plot_frames {
        let (rms, max) = frame_errors_percent(&anim, &decoded);
        plot::frames_svg(
            path,
            &format!("{file_name}: error per frame"),
            "% of the bounding-box diagonal",
            &[("RMS distance", rms.clone()), ("max distance", max.clone())],
        )
        .map_err(|e| write_failed(path, e))?;
        plots.push(path.clone());
        frame_errors = Some(json!({"rms_percent": rms, "max_percent": max}));
    }
    if a.json {
        println!(
            "{}",
            json!({"command": "eval", "input": dym, "bytes": bytes.len(), "bpfv": rate,
            "kg_percent": report.kg_percent, "edge_error": report.edge_error, "sted": s, "mse": report.mse, "max_abs": report.max_abs,
            "sweep": sweep, "frame_errors": frame_errors, "plots": plots})
        );
    } else {
        report!(
            "{}: {} bytes, {:.4} bpfv, KG error {:.4} %, mean error {:.3e} edge lengths, STED {:.6}, max error {:.3e}, MSE {:.3e}",
            dym.display(),
            bytes.len(),
            rate,
            report.kg_percent,
            report.edge_error,
            s,
            report.max_abs,
            report.mse
        );
        for p in sweep.iter().flatten() {
            report!(
                "  sweep {}: {:.4} bpfv, KG error {:.4} %, STED {:.6}",
                p.label,
                p.bpfv,
                p.kg_percent,
                p.sted
            );
        }
        for p in &plots {
            report!("  wrote {}", p.display());
        }
    }
    Ok(())
}
