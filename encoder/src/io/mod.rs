//! Every input and output file format of the encoder.
//!
//! Inputs are read into an [`Animation`](crate::Animation):
//!
//! | command-line inputs       | reader                                    |
//! |---------------------------|-------------------------------------------|
//! | `frames/` (a directory)   | [`sequence::read`]: one OBJ per frame     |
//! | `mesh.obj anim.pc2`       | [`obj::read`] + [`pc2::read`]             |
//! | `mesh.obj anim.mdd`       | [`obj::read`] + [`mdd::read`]             |
//! | `mesh.obj`                | [`obj::read`], a one-frame animation      |
//! | `anim.gltf` / `anim.glb`  | [`gltf_import::read`]: one clip, sampled |
//!
//! Every failure is an [`InputError`] naming the file and, where it applies,
//! the line (OBJ) or the frame and vertex (caches). No reader panics on any
//! input, and sizes declared in file headers are checked against the file's
//! actual length before anything is allocated.
//!
//! The writers ([`pc2::write`], [`obj::write`], [`mdd::write`],
//! [`sequence::write`]) replace their output atomically (see [`write_atomic`]),
//! so an interrupted `dymesh decode` never leaves a half-written file behind.
//! [`gltf_export::export`] turns a .dym file into a glTF 2.0 asset that plays
//! it with morph targets. [`gltf_extension::encode_asset`] turns an animated
//! glTF into the same asset with its clips as `.dym` streams in the
//! `DYMESH_mesh_animation` extension; [`gltf_fallback`] adds the
//! extension's morph-target fallback, or replaces the extension by it.
//!
//! This module is a facade: the shared pieces live in sibling files
//! (`error`: [`InputError`]; `file`: reading, atomic writing; `cache`: what
//! the point-cache readers give; `load`: [`load_animation`]).

mod cache;
mod error;
mod file;
pub mod gltf_export;
pub mod gltf_extension;
pub mod gltf_fallback;
pub mod gltf_import;
mod load;
pub mod mdd;
pub mod obj;
pub mod pc2;
pub mod sequence;

pub use cache::{CacheFile, CacheTime, PointCache};
pub use error::{FrameDifference, InputError};
pub use file::write_atomic;
pub use load::{
    load_animation, load_animation_with, load_input, open_stream, Loaded, Streamed, StreamedFrames,
};
