//! Writes the .dym container: the decoder's own header ([`Header`], one
//! field list, [`Header::write_into`]) followed by the chunk bodies.

pub use dymesh_decoder::codec::format::Header;
use dymesh_decoder::codec::format::CHUNK_COUNT;

/// Assembles header, chunk table and chunks (`chunks` in
/// [`dymesh_decoder::codec::format::Chunk::ALL`] order, those the header's
/// counts leave out empty) into a file: the header's flags, chunk table and
/// file size are made to describe `chunks`.
pub fn write(h: &Header, chunks: &[Vec<u8>; CHUNK_COUNT]) -> Vec<u8> {
    let mut h = *h;
    h.set_chunks(chunks.each_ref().map(Vec::as_slice))
        .expect("chunks of a .dym file stay below 4 GiB, absent ones empty");
    let mut out = vec![0u8; h.header_bytes()];
    h.write_into(&mut out)
        .expect("header_bytes() bytes hold the header");
    for chunk in chunks {
        out.extend_from_slice(chunk);
    }
    out
}
