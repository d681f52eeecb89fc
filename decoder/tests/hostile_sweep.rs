//! Every hand-made vector (`vectors/*.dym`) and every conformance vector of
//! the workspace (`../tests/vectors/*.dym`, when the crate is built inside
//! its repository) cut at every length, with every bit flipped, with random
//! chunk bodies behind valid CRCs and with random header fields: each gives
//! a typed error or a valid decode within bounds, never a panic.
//!
//! This is the decoder's own hostile-input sweep. It needs nothing but the
//! decoder, so CI runs it in the debug profile with overflow checks and
//! debug assertions (`cargo test -p dymesh-decoder`) without building the
//! encoder; `tests/hostile.rs` of the workspace runs the same kinds of
//! edits on files the encoder makes.

mod common;

use common::checked;
use common::sweep::{self, Rng};
use std::path::{Path, PathBuf};

/// The `.dym` files of `dir`, sorted by name.
fn dym_files(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().map_or(false, |x| x == "dym"))
        .collect();
    files.sort();
    files
}

/// The files swept: the crate's hand-made vectors, and the workspace's
/// conformance vectors when the workspace is there (a published crate has
/// only its own).
fn samples() -> Vec<(String, Vec<u8>)> {
    let own = common::vectors("");
    let mut files = dym_files(&own);
    assert!(
        files.len() >= 5,
        "hand-made vectors missing in {}",
        own.display()
    );
    let workspace = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/vectors");
    if workspace.is_dir() {
        files.extend(dym_files(&workspace));
    } else {
        eprintln!(
            "note: {} is not here (a published crate): sweeping the hand-made vectors only",
            workspace.display()
        );
    }
    files
        .into_iter()
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, std::fs::read(&p).unwrap())
        })
        .collect()
}

#[test]
fn every_sample_decodes() {
    for (name, bytes) in samples() {
        assert_eq!(checked(&bytes, &|| name.clone()), Ok(true), "{name}");
    }
}

#[test]
fn every_truncation_and_every_extra_byte_is_an_error() {
    for (name, bytes) in samples() {
        sweep::truncations(&name, &bytes);
    }
}

#[test]
fn every_bit_flip_is_detected() {
    for (name, bytes) in samples() {
        sweep::bit_flips(&name, &bytes);
    }
}

#[test]
fn random_chunk_bodies_behind_valid_crcs_never_panic() {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let mut outcomes = [0usize; 2];
    for (name, bytes) in samples() {
        sweep::random_bodies(&name, &bytes, 400, &mut rng, &mut outcomes);
    }
    // Most random edits are caught as corrupt data.
    assert!(outcomes[0] > outcomes[1], "{outcomes:?}");
}

#[test]
fn random_header_fields_never_panic() {
    let mut rng = Rng(12345);
    for (name, bytes) in samples() {
        sweep::random_header_fields(&name, &bytes, 400, &mut rng);
    }
}

#[test]
fn every_sample_fed_in_pieces_decodes_as_whole() {
    let mut rng = Rng(0xD1B5_4A32_D192_ED03);
    for (name, bytes) in samples() {
        for round in 0..8 {
            let cuts = sweep::random_cuts(bytes.len(), &mut rng);
            let what = || format!("{name} fed at {cuts:?} (round {round})");
            assert!(common::fed_agrees(&bytes, &cuts, &what), "{}", what());
        }
    }
}

#[test]
fn segment_table_edits_agree_fed_and_whole() {
    let mut rng = Rng(0x2545_F491_4F6C_DD1D);
    for (name, bytes) in samples() {
        sweep::segment_tables(&name, &bytes, 400, &mut rng);
    }
}
