//! `dymesh_cli`: what the `dymesh` tool and the tests share beside the
//! encoder library: procedural animations ([`synth`]), the decoder
//! benchmark ([`bench`]), SVG plots ([`plot`]).

pub mod bench;
pub mod plot;
pub mod synth;
