//! `dymesh-decoder`: the decoder of the dymesh format for compressed dynamic
//! triangle meshes (animations with constant connectivity).
//!
//! `#![no_std]`, no allocation, no `unsafe`, integer arithmetic only: the
//! decoded triangles and integer grid positions are a pure function of the
//! file's bytes on every target. The per-frame reconstruction runs eight
//! vertices at a time; with the default feature `simd` it uses SSE2
//! `pmaddwd` on x86_64 (through the safe wrappers of `safe_arch`), and a
//! portable kernel with the same bits everywhere else. The caller reads [`Info`] from the header,
//! hands [`Decoder::new`] `Info::work_words()` words of memory, and then reads
//! the triangles and decodes any frame on its own.
//!
//! ```
//! # fn demo(bytes: &[u8]) -> Result<(), dymesh_decoder::Error> {
//! use dymesh_decoder::{Decoder, Info};
//! let info = Info::parse(bytes)?;
//! let mut work = vec![0i32; info.work_words()];
//! let mut decoder = Decoder::new(bytes, &mut work)?;
//! let mut triangles = vec![[0u32; 3]; info.triangle_count as usize];
//! decoder.triangles(&mut triangles)?;
//! let mut frame = vec![[0f32; 3]; info.vertex_count as usize];
//! decoder.decode_frame_f32(info.frame_count - 1, &mut frame)?;
//! # Ok(()) }
//! ```
//!
//! Exporters read each cluster's PCA model through [`Decoder::cluster`] and
//! [`Decoder::for_each_vertex`]. [`Info::connectivity`] and [`Info::chunks`]
//! are a [`ConnectivityCounts`] and [`ChunkEntry`]s.
//!
//! The modules follow the data: [`codec`] (internal, shared with
//! `dymesh-encoder`) holds the file format and every chunk's coding; the
//! decoder lays out the working memory, sets it up chunk by chunk and then
//! reconstructs frames with its kernel.
#![no_std]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

// Unit tests use std's `vec!` whatever the features.
#[cfg(any(test, feature = "std"))]
extern crate std;

#[doc(hidden)]
pub mod codec;
mod decoder;
mod error;
mod kernel;
mod layout;
mod progressive;
mod reader;
mod setup;

pub use codec::format::limits;
// The validated header is what a caller reads before decoding; its
// connectivity counts and chunk table have their own types.
pub use codec::format::Header as Info;
pub use codec::format::{
    Arrival, ChunkEntry, ConnectivityCounts, Segment, TimeBase, FORMAT_VERSION,
};
pub use decoder::{Cluster, Decoder, Group};
pub use error::Error;
pub use progressive::Progressive;
