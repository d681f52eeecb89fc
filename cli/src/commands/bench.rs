//! `dymesh bench`: decoder setup time, throughput, one-frame latency and
//! memory of a file.

use crate::failure::{bad_file, read_dym, Failure};
use clap::Args;
use dymesh_cli::bench::{bench_file, render_text};
use std::path::PathBuf;

#[derive(Args)]
pub struct BenchArgs {
    /// The .dym file.
    input: PathBuf,
    /// Runs per figure (the best, or the median for one-frame latency, is reported).
    #[arg(long, default_value = "10")]
    repeats: usize,
    /// Print a JSON object instead of text.
    #[arg(long)]
    json: bool,
}

pub fn run(a: BenchArgs) -> Result<(), Failure> {
    let bytes = read_dym(&a.input)?;
    let report = bench_file(&bytes, a.repeats.max(1)).map_err(|e| bad_file(&a.input, e))?;
    if a.json {
        println!(
            "{}",
            serde_json::to_string(&report).map_err(|e| Failure::Other(e.to_string()))?
        );
    } else {
        print!("{}", render_text(&report));
    }
    Ok(())
}
