//! One module per command: its arguments and its `run`.

pub mod bench;
pub mod decode;
pub mod demo;
pub mod encode;
pub mod eval;
pub mod export;
pub mod info;
