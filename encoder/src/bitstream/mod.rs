//! The bytes of a .dym file: each chunk's coder, and the container that
//! puts them together (FORMAT.md). Every stream is coded with the decoder's
//! own models, binarisations and predictors; only the byte output lives here.
//!
//! | module            | chunk                                   | takes                          |
//! |-------------------|-----------------------------------------|--------------------------------|
//! | [`range`]         | (the range coder every chunk uses)      | bits, with the decoder's models |
//! | (`crate::connectivity`) | CONN                              | the triangles                  |
//! | [`permutation`]   | PERM                                    | the traversal order            |
//! | [`clusters`]      | CLUS: cluster records, vertex labels    | quantised clusters, traversal  |
//! | [`bases`]         | BASI, MEAN: bases and means along time  | quantised clusters             |
//! | [`coefficients`]  | COEF: coefficients along the traversal  | quantised coefficients         |
//! | [`container`]     | header, chunk table, CRCs               | the header fields, the chunks  |

pub mod bases;
pub mod clusters;
pub mod coefficients;
pub mod container;
pub mod permutation;
pub mod range;
