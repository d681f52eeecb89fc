//! `dymesh-encoder`: reads animations, compresses them into the dymesh
//! format and measures the result. The `dymesh` command-line tool (crate
//! `dymesh-cli`) is built on it.
//!
//! ```no_run
//! use dymesh_encoder::{decode_all, encode, io, Options};
//! let anim = io::load_animation(&["mesh.obj".into(), "anim.pc2".into()]).unwrap();
//! let encoded = encode(&anim, &Options::default()).unwrap();
//! std::fs::write("out.dym", &encoded.bytes).unwrap();
//! let decoded = decode_all(&encoded.bytes).unwrap();
//! assert_eq!(decoded.positions.len(), anim.positions.len());
//! ```
//!
//! The modules follow the pipeline (ARCHITECTURE.md's data flow):
//!
//! | stage | module | takes | gives |
//! |---|---|---|---|
//! | input | [`io`] | OBJ / PC2 / MDD / OBJ sequence / glTF files | an [`Animation`] |
//! | what is asked | [`options`], [`error`] | | [`Options`]; [`EncodeError`] |
//! | mesh | [`weld`], [`mesh`] | any triangle mesh, its groups | welded classes, the mesh cut into a manifold ([`connectivity`]), the vertex map, triangle side data and groups |
//! | preparation | [`prepare`] | animation, options | [`Prepared`]: the coded mesh, grid, geometry trajectories, global PCA ([`pca`]) |
//! | clustering | [`cluster`] | trajectories, features, triangles | a label per vertex |
//! | model | [`model`] | prepared animation, labels | per-cluster PCAs; candidate files |
//! | refinement | [`refine`] | a model, sizes, step | new labels |
//! | rate control | [`ratecontrol`] | any [`ratecontrol::RateModel`] | the smallest candidate meeting the target |
//! | quantisation | [`quantize`] | a cluster's PCA | integer basis, mean, coefficients |
//! | bytes | [`bitstream`] | quantised clusters, traversal | chunks and the .dym container |
//! | driver | [`encode()`] | animation, options | [`Encoded`] |
//! | measuring | [`decode`], [`metrics`] | a .dym file / decoded frames | f32 frames; KG, STED, ... |
//! | timing | [`timing`] | | [`StageTimes`] |
//!
//! Output formats (decoded point caches, OBJ frames, glTF export, glTF with
//! the clips as `.dym` streams: `io::gltf_extension`) are in
//! [`io`] too.

pub mod animation;
pub mod bitstream;
pub mod cluster;
pub mod connectivity;
pub mod decode;
pub mod encode;
pub mod error;
pub mod io;
mod kernels;
mod matmul;
pub mod mesh;
pub mod metrics;
pub mod model;
pub mod options;
pub mod pca;
pub mod prepare;
pub mod quantize;
pub mod ratecontrol;
mod rdo;
pub mod refine;
pub mod shared;
pub mod source;
#[cfg(test)]
mod test_util;
pub mod timing;
pub mod weld;

pub use animation::{Animation, FrameRate, Group, TimeBase};
pub use decode::{decode_all, Decoded};
pub use encode::{encode, encode_source, encode_timed};
pub use error::{AnimationError, EncodeError};
pub use model::{Encoded, SegmentFigures};
pub use options::{ClusterCount, OptionError, Options, Target};
pub use prepare::Prepared;
pub use source::{FrameSource, Shape};
pub use timing::StageTimes;
