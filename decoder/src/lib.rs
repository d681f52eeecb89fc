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
#![no_std]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

// Unit tests use std's `vec!` whatever the features.
#[cfg(any(test, feature = "std"))]
extern crate std;

pub mod basis;
pub mod connectivity;
pub mod container;
pub mod crc;
pub mod decoder;
pub mod entropy;
mod error;
pub mod geometry;
pub mod kernel;
pub mod permutation;
pub mod reader;

pub use container::Info;
pub use decoder::Decoder;
pub use error::Error;

/// The format version this decoder reads; files of other versions are
/// refused with [`Error::UnsupportedVersion`] (FORMAT.md section 1).
pub const FORMAT_VERSION: u8 = 2;
