//! `dymesh_cli`: what the `dymesh` tool and the tests share beside the
//! encoder library: procedural animations ([`synth`]), the decoder
//! benchmark and peak memory ([`bench`](mod@bench)), SVG plots ([`plot`])
//! and the rate-distortion sweep ([`sweep`]). The tool itself is
//! `src/main.rs` with one module per command.

pub mod bench;
pub mod plot;
pub mod sweep;
pub mod synth;
