//! `dymesh-encoder`: reads animations, compresses them into the dymesh format
//! and measures the result. The `dymesh` command-line tool is built on it.

pub mod animation;
pub mod connectivity;
pub mod entropy;
pub mod io;

pub use animation::Animation;
