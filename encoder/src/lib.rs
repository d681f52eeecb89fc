//! `dymesh-encoder`: reads animations, compresses them into the dymesh format
//! and measures the result. The `dymesh` command-line tool is built on it.
//!
//! ```no_run
//! use dymesh_encoder::{codec, io};
//! let anim = io::load_animation(&["mesh.obj".into(), "anim.pc2".into()]).unwrap();
//! let encoded = codec::encode(&anim, &codec::Options::default()).unwrap();
//! std::fs::write("out.dym", &encoded.bytes).unwrap();
//! ```

pub mod animation;
pub mod bench;
pub mod cluster;
pub mod codec;
pub mod connectivity;
pub mod container;
pub mod entropy;
pub mod geometry;
pub mod io;
pub mod metrics;
pub mod pca;
pub mod permutation;
pub mod plot;
pub mod ratecontrol;
pub mod synth;

pub use animation::Animation;
