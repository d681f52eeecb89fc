//! Writes the .dym container: the decoder's own header ([`Header`], one
//! field list, [`Header::write_into`]) followed by the chunk bodies.

pub use dymesh_decoder::codec::format::Header;
use dymesh_decoder::codec::format::{CHUNK_COUNT, HEADER_BYTES};

/// Assembles header, chunk table and chunks (`chunks` in
/// [`dymesh_decoder::codec::format::Chunk::ALL`] order) into a file: the
/// header's chunk table and file size are made to describe `chunks`.
pub fn write(h: &Header, chunks: &[Vec<u8>; CHUNK_COUNT]) -> Vec<u8> {
    let mut h = *h;
    h.set_chunks(chunks.each_ref().map(Vec::as_slice))
        .expect("chunks of a .dym file stay below 4 GiB");
    let mut out = vec![0u8; HEADER_BYTES];
    h.write_into(&mut out)
        .expect("HEADER_BYTES bytes hold the header");
    for chunk in chunks {
        out.extend_from_slice(chunk);
    }
    out
}
