//! **Internal**: the codec pieces the decoder shares with `dymesh-encoder`,
//! so that every binarisation, model, prediction, the reconstruction and the
//! file header are defined once and the encoder computes exactly what the
//! decoder will. No stability promise: anything here may change in any
//! release; decoding goes through [`crate::Info`] and [`crate::Decoder`].
//!
//! In the order of the file: [`format`] (header, chunks, limits), the range
//! coder ([`entropy`]), then one module per chunk's coding: [`connectivity`]
//! (CONN), [`vertex_map`] (VMAP, with the output indices' ranks in
//! [`permutation`]), [`triangles`] (TRIS), [`groups`] (GRUP), [`clusters`]
//! (CLUS), [`series`] (BASI and MEAN, with the bases' [`packing`]),
//! [`coefficients`] (COEF); and [`reconstruction`], what a position is made
//! of. [`crc`] checks chunks.

pub mod clusters;
pub mod coefficients;
pub mod connectivity;
pub mod contexts;
pub mod crc;
pub mod entropy;
pub mod format;
pub mod groups;
pub mod packing;
pub mod permutation;
pub mod reconstruction;
pub mod series;
pub mod triangles;
pub mod vertex_map;
