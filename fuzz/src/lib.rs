//! Helpers shared by the fuzz targets: decoding everything a player would
//! (with the bounds a careful caller applies), resealing a mutated file's
//! CRCs so that the fuzzer gets past them, and a byte cursor.

use dymesh_decoder::codec::crc::crc32;
use dymesh_decoder::codec::format::{header_bytes, table_offset, Chunk, FLAG_GROUPS, MAGIC};
use dymesh_decoder::{Decoder, Error, Info, Progressive, FORMAT_VERSION};

/// Most working-memory words a fuzz target hands the decoder: a caller
/// refuses larger files from `Info` before decoding (4 MiB; decoding is
/// linear in it, so larger files only make slower inputs).
pub const MAX_WORK_WORDS: usize = 1 << 20;

/// Most vertex positions (vertices x decoded frames) decoded per input, so
/// that a tiny file declaring many frames of many vertices does not make a
/// slow input (decoding frame by frame is linear in it anyway).
pub const MAX_POSITIONS: usize = 1 << 16;

/// The conformance vectors, the seeds of every decoding target (among them
/// welded, cut, side-triangle, grouped and timed files).
pub const VECTORS: [&[u8]; 19] = [
    include_bytes!("../../tests/vectors/bowtie.dym"),
    include_bytes!("../../tests/vectors/degenerate-duplicate.dym"),
    include_bytes!("../../tests/vectors/flipped.dym"),
    include_bytes!("../../tests/vectors/nonmanifold-edge.dym"),
    include_bytes!("../../tests/vectors/parts-clusters5.dym"),
    include_bytes!("../../tests/vectors/parts-coarse.dym"),
    include_bytes!("../../tests/vectors/parts-groups-24fps.dym"),
    include_bytes!("../../tests/vectors/parts-groups-reorder.dym"),
    include_bytes!("../../tests/vectors/parts-one-frame.dym"),
    include_bytes!("../../tests/vectors/torus-basis3.dym"),
    include_bytes!("../../tests/vectors/torus-clusters6-reorder.dym"),
    include_bytes!("../../tests/vectors/torus-loop.dym"),
    include_bytes!("../../tests/vectors/torus-fine-reorder.dym"),
    include_bytes!("../../tests/vectors/tube-cube-clusters4.dym"),
    include_bytes!("../../tests/vectors/tube-cube-keep.dym"),
    include_bytes!("../../tests/vectors/tube-cube-reorder.dym"),
    include_bytes!("../../tests/vectors/unused-vertices.dym"),
    include_bytes!("../../tests/vectors/weld-seams-reorder.dym"),
    include_bytes!("../../tests/vectors/weld-seams.dym"),
];

/// The frames worth decoding: all of them if they fit in
/// [`MAX_POSITIONS`], else the first, the middle and the last.
pub fn frames_to_decode(info: &Info) -> Vec<u32> {
    let f = info.frame_count;
    let v = (info.vertex_count as usize).max(1);
    if (f as usize).saturating_mul(v) <= MAX_POSITIONS {
        (0..f).collect()
    } else {
        let mut fs = vec![0, f / 2, f - 1];
        fs.dedup();
        fs
    }
}

/// What a successful decode produced.
pub struct Decoded {
    pub info: Info,
    pub triangles: Vec<[u32; 3]>,
    /// `(frame, grid positions)` for [`frames_to_decode`].
    pub frames: Vec<(u32, Vec<[i32; 3]>)>,
}

/// Decodes everything a player would: header, setup, triangles, the frames
/// of [`frames_to_decode`] (grid, `f32`, and two levels of detail), and
/// checks what a successful decode promises: triangle corners are vertex
/// indices, each triangle in its canonical rotation; `f32` positions are exactly the
/// grid positions mapped by the header's grid; the full level of detail is
/// the default one. Returns `Ok(None)` for a file a careful caller refuses
/// from its header (more than [`MAX_WORK_WORDS`] words of memory).
pub fn decode_everything(bytes: &[u8]) -> Result<Option<Decoded>, Error> {
    let info = Info::parse(bytes)?;
    if info.work_words() > MAX_WORK_WORDS {
        return Ok(None);
    }
    let mut work = vec![0i32; info.work_words()];
    let mut dec = Decoder::new(bytes, &mut work)?;
    assert_eq!(*dec.info(), info);
    let v = info.vertex_count as usize;
    let mut triangles = vec![[0u32; 3]; info.triangle_count as usize];
    dec.triangles(&mut triangles)?;
    for t in &triangles {
        assert!(
            t.iter().all(|&c| (c as usize) < v),
            "corner out of range: {t:?}"
        );
        // Every triangle in its canonical rotation (FORMAT.md 5.2): smallest
        // corner first and, of two equal smallest, the rotation that starts
        // with both. (Side triangles may have two equal corners.)
        assert!(
            t[0] <= t[1] && t[0] <= t[2] && !(t[0] == t[2] && t[0] < t[1]),
            "not canonical: {t:?}"
        );
    }
    // The loaded segment's clusters (the header's count is the most of
    // any segment's).
    let clusters = dec.segment().cluster_count;
    assert!(clusters <= info.cluster_count);
    for c in 0..clusters {
        assert!(dec.cluster(c).unwrap().basis_size() <= info.max_basis);
    }
    assert!(dec.cluster(clusters).is_none());
    let mut seen = vec![false; v];
    dec.for_each_vertex(|out, c, values| {
        let n = dec.cluster(c).map(|c| c.basis_size() as usize);
        assert!(c < clusters && Some(values.len()) == n);
        assert!(
            !std::mem::replace(&mut seen[out as usize], true),
            "vertex {out} twice"
        );
    });
    assert!(seen.iter().all(|&s| s));
    let mut frames = Vec::new();
    let mut grid_f32 = vec![[0f32; 3]; v];
    let mut lod = vec![[0i32; 3]; v];
    for f in frames_to_decode(&info) {
        let mut grid = vec![[0i32; 3]; v];
        dec.seek(f)?;
        dec.decode_frame(f, &mut grid)?;
        dec.decode_frame_f32(f, &mut grid_f32)?;
        for (g, p) in grid.iter().zip(&grid_f32) {
            let q = info.grid_to_f32(*g);
            assert_eq!(
                q.map(f32::to_bits),
                p.map(f32::to_bits),
                "f32 differs from grid"
            );
        }
        dec.decode_frame_lod(f, info.max_basis, &mut lod)?;
        assert_eq!(lod, grid, "full level of detail differs from the default");
        dec.decode_frame_lod(f, 0, &mut lod)?;
        frames.push((f, grid));
    }
    // Frames outside the file are refused.
    let past = dec.decode_frame(info.frame_count, &mut lod);
    assert!(
        matches!(past, Err(Error::FrameOutOfRange { .. })),
        "{past:?}"
    );
    Ok(Some(Decoded {
        info,
        triangles,
        frames,
    }))
}

/// Feeds `bytes` to a [`Progressive`] decoder in pieces ending at `cuts`
/// (clamped to the bytes and made increasing; the bytes after the last cut
/// never arrive), as a player would: it opens once
/// [`Info::bytes_to_open`] allows, and after each piece decodes the
/// triangles (with the first segment) and the frames of
/// [`frames_to_decode`] that have arrived; a frame not arrived must be
/// `SegmentNotArrived` with the bytes the arrival says; what arrived only
/// grows; the stream ends with `finish`. Returns what it decoded (the
/// frames without their `f32` and level-of-detail checks), or `Ok(None)`
/// for a file refused from its header as in [`decode_everything`].
pub fn feed_in_pieces(bytes: &[u8], cuts: &[usize]) -> Result<Option<Decoded>, Error> {
    let mut cuts = cuts.iter().map(|&c| c.min(bytes.len()));
    let mut buf: &[u8] = &[];
    loop {
        let needed = Info::bytes_to_open(buf)?;
        if buf.len() >= needed {
            break;
        }
        match cuts.next() {
            Some(c) => buf = &bytes[..c.max(buf.len())],
            None => return Err(Error::Truncated),
        }
    }
    let info = Info::parse_prefix(buf)?;
    assert_eq!(Info::bytes_to_open(buf), Ok(info.open_bytes()));
    if info.work_words() > MAX_WORK_WORDS {
        return Ok(None);
    }
    let v = info.vertex_count as usize;
    let mut work = vec![0i32; info.work_words()];
    let mut stream = Progressive::open(buf, &mut work)?;
    let mut triangles = None;
    let mut frames = Vec::new();
    let mut wanted = frames_to_decode(&info).into_iter().peekable();
    let mut last = stream.arrival();
    loop {
        let arrival = stream.feed(buf)?;
        assert!(arrival.segments >= last.segments && arrival.frames >= last.frames);
        assert!(arrival.frames <= info.frame_count && arrival.held == buf.len() as u64);
        last = arrival;
        let mut dec = stream.decoder(buf)?;
        if triangles.is_none() && arrival.segments > 0 {
            let mut t = vec![[0u32; 3]; info.triangle_count as usize];
            dec.triangles(&mut t)?;
            assert!(t.iter().all(|t| t.iter().all(|&c| (c as usize) < v)));
            triangles = Some(t);
        }
        while let Some(&f) = wanted.peek() {
            let mut grid = vec![[0i32; 3]; v];
            if f >= arrival.frames {
                let refused = dec.seek(f);
                assert!(
                    matches!(refused, Err(Error::SegmentNotArrived { .. })),
                    "frame {f} not arrived: {refused:?}"
                );
                let refused = dec.decode_frame(f, &mut grid);
                assert!(
                    matches!(refused, Err(Error::SegmentNotArrived { .. })),
                    "frame {f} not arrived: {refused:?}"
                );
                break;
            }
            dec.seek(f)?;
            dec.decode_frame(f, &mut grid)?;
            frames.push((f, grid));
            wanted.next();
        }
        match cuts.next() {
            Some(c) => buf = &bytes[..c.max(buf.len())],
            None => break,
        }
    }
    stream.finish()?;
    assert!(stream.arrival().is_complete() && wanted.peek().is_none());
    Ok(Some(Decoded {
        info,
        triangles: triangles.expect("the first segment arrived"),
        frames,
    }))
}

/// Makes the container of `data` self-consistent so that the decoder gets
/// past it into the chunk bodies: the magic, version, chunk count and tags
/// are set, unknown flag bits cleared, the chunk lengths made to add up to
/// the bytes present (each kept if it fits, the last one taking the rest),
/// and every chunk CRC and the header CRC recomputed. The counts and the
/// known flags (which place the blocks and say which chunks are stored) are
/// kept as they are. Inputs shorter than the header are returned unchanged.
pub fn reseal(data: &[u8]) -> Vec<u8> {
    let mut b = data.to_vec();
    if b.len() < 8 {
        return b;
    }
    let flags = b[5] & 0x0f;
    let table = table_offset(flags);
    if b.len() < table {
        return b;
    }
    let groups = if flags & FLAG_GROUPS != 0 {
        let at = table - 4 - if flags & 8 != 0 { 16 } else { 0 };
        u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
    } else {
        0
    };
    let present: Vec<u32> = Chunk::ALL
        .iter()
        .filter(|c| c.is_present(flags, groups))
        .map(|c| c.tag())
        .collect();
    let head = header_bytes(flags, present.len());
    if b.len() < head {
        return b;
    }
    b[..4].copy_from_slice(&MAGIC);
    b[4] = FORMAT_VERSION;
    b[5] = flags;
    b[6..8].copy_from_slice(&(present.len() as u16).to_le_bytes());
    let mut remaining = b.len() - head;
    let mut offset = head;
    for (i, tag) in present.iter().enumerate() {
        let e = table + 12 * i;
        let declared = u32::from_le_bytes([b[e + 4], b[e + 5], b[e + 6], b[e + 7]]) as usize;
        let len = if i + 1 == present.len() {
            remaining
        } else {
            declared.min(remaining)
        };
        let crc = crc32(&b[offset..offset + len]);
        b[e..e + 4].copy_from_slice(&tag.to_le_bytes());
        b[e + 4..e + 8].copy_from_slice(&(len as u32).to_le_bytes());
        b[e + 8..e + 12].copy_from_slice(&crc.to_le_bytes());
        offset += len;
        remaining -= len;
    }
    let crc = crc32(&b[..head - 4]);
    b[head - 4..head].copy_from_slice(&crc.to_le_bytes());
    b
}

/// Reads fuzz input bytes one value at a time; zeros once it runs out.
pub struct Cursor<'a> {
    data: &'a [u8],
}

impl<'a> Cursor<'a> {
    pub fn new(data: &'a [u8]) -> Self {
        Cursor { data }
    }

    pub fn u8(&mut self) -> u8 {
        match self.data.split_first() {
            Some((&b, rest)) => {
                self.data = rest;
                b
            }
            None => 0,
        }
    }

    pub fn u16(&mut self) -> u16 {
        u16::from(self.u8()) | u16::from(self.u8()) << 8
    }

    pub fn u32(&mut self) -> u32 {
        u32::from(self.u16()) | u32::from(self.u16()) << 16
    }

    /// A value in `0..n` (`n >= 1`).
    pub fn below(&mut self, n: usize) -> usize {
        if n <= 256 {
            self.u8() as usize % n
        } else {
            self.u32() as usize % n
        }
    }

    pub fn bool(&mut self) -> bool {
        self.u8() & 1 != 0
    }

    /// The bytes not read yet.
    pub fn rest(&self) -> &'a [u8] {
        self.data
    }

    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }
}
