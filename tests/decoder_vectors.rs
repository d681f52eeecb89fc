//! The decoder's hand-made vectors (`decoder/tests/vectors/`) are what their
//! generator, `decoder/tests/vectors/make.rs`, makes: a change of the codec
//! that changes their bytes, or of the generator, fails here until they are
//! made again (`cargo run -p dymesh --example make-decoder-vectors`) and
//! committed. The decoder's own tests (`cargo test -p dymesh-decoder`)
//! check what the decoder makes of them.

#[path = "../decoder/tests/vectors/make.rs"]
#[allow(dead_code)]
mod make;

#[test]
fn the_decoder_vectors_are_what_their_generator_makes() {
    let stale = make::stale();
    assert!(
        stale.is_empty(),
        "run `cargo run -p dymesh --example make-decoder-vectors` and commit: {stale:?}"
    );
}
