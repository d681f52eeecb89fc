//! The bytes of a .dym file: each chunk's coder, and the container that
//! puts them together (FORMAT.md). Every stream is coded with the decoder's
//! own models, binarisations and predictors; only the byte output lives here.
//!
//! | module            | chunk                                   | takes                          |
//! |-------------------|-----------------------------------------|--------------------------------|
//! | [`range`]         | (the range coder every chunk uses)      | bits, with the decoder's models |
//! | (`crate::connectivity`) | CONN                              | the triangles                  |
//! | [`vertex_map`]    | VMAP: aliases, members' output indices  | the coded mesh                 |
//! | [`triangles`]     | TRIS: corner members, groups, side triangles | the coded mesh            |
//! | [`groups`]        | GRUP: group names and ranges            | the animation's groups         |
//! | [`clusters`]      | CLUS: cluster records, vertex labels    | quantised clusters, traversal  |
//! | [`bases`]         | BASI, MEAN: bases and means along time  | quantised clusters             |
//! | [`coefficients`]  | COEF: coefficients along the traversal  | quantised coefficients         |
//! | [`container`]     | header, chunk table, CRCs               | the header fields, the chunks  |

pub mod bases;
pub mod clusters;
pub mod coefficients;
pub mod container;
pub mod groups;
pub mod range;
pub mod triangles;
pub mod vertex_map;
