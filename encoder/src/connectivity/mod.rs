//! EdgeBreaker connectivity encoding: the CONN chunk. Takes the triangles,
//! gives the coded chunk with the counts for the header, and the vertex
//! order and predictions the decoder will report (the traversal order the
//! coefficients are laid along).
//!
//! - [`cut`](mod@cut): any triangle mesh (over welded vertices) cut into a
//!   manifold one, with the triangles that cannot be coded set aside;
//! - `mesh`: the corner table; every boundary loop closed with a virtual
//!   vertex (Rossignac's extension); non-manifold input refused;
//! - `traversal`: the cut-border traversal that the decoder's
//!   connectivity decoding undoes: CLERS symbols plus `S` (split) and `M`
//!   (merge, for handles) offsets, all coded with the decoder's own models;
//! - [`encode`](mod@encode): the two together, then the decoder itself run on
//!   the bytes just written, which gives the vertex order and predictions
//!   and must give back the input's triangles;
//! - [`error`](mod@error): why a mesh cannot be coded ([`ConnectivityError`]).

pub mod cut;
pub mod encode;
pub mod error;
mod mesh;
mod traversal;

pub use cut::{cut, Cut};
pub use encode::{encode, encode_cut, EncodedConnectivity};
pub use error::ConnectivityError;

#[cfg(test)]
mod tests;
