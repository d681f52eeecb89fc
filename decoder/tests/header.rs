//! The header of FORMAT.md section 1 parsed from literal bytes: every field
//! where the table puts it, the chunk table and what follows from it, and
//! each refusal of the header alone. The CRCs were computed with zlib.

use dymesh_decoder::codec::crc::crc32;
use dymesh_decoder::{ChunkEntry, ConnectivityCounts, Error, Info};

/// A header and six chunk bodies (the bodies are not valid streams: only
/// the header is read here).
#[rustfmt::skip]
const FILE: [u8; 163] = [
    0x44, 0x59, 0x4d, 0x53, // magic
    0x07, 0x01, // version 7, flags KEEPS_ORDER (no blocks: a manifold, indexed file of one group without time)
    0x06, 0x00, // chunk_count 6
    0xe8, 0x03, 0x00, 0x00, // vertex_count 1000
    0xc6, 0x07, 0x00, 0x00, // triangle_count 1990
    0x1e, 0x00, 0x00, 0x00, // frame_count 30
    0x03, 0x00, 0x00, 0x00, // cluster_count 3
    0x18, 0x00, 0x00, 0x00, // basis_total 24
    0x40, 0x1f, 0x00, 0x00, // coefficient_count 8000
    0x0a, 0x00, 0x00, 0x00, // max_basis 10
    0x02, 0x00, 0x00, 0x00, // virtual_vertex_count 2
    0x0c, 0x00, 0x00, 0x00, // virtual_triangle_count 12
    0x50, 0x00, 0x00, 0x00, // border_elements 80
    0x05, 0x00, 0x00, 0x00, // stack_depth 5
    0xbc, 0x02, 0x00, 0x00, // basis_words 700
    0x00, 0x00, 0xc0, 0xbf, // grid origin x -1.5
    0x00, 0x00, 0x80, 0x3e, // grid origin y 0.25
    0x00, 0x00, 0x40, 0x40, // grid origin z 3.0
    0x6f, 0x12, 0x83, 0x3a, // grid step 0.001 (0x3a83126f)
    0x43, 0x4f, 0x4e, 0x4e, 0x05, 0x00, 0x00, 0x00, 0x99, 0x26, 0x6f, 0xad, // CONN: length 5, crc 0xad6f2699
    0x56, 0x4d, 0x41, 0x50, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, // VMAP: length 0, crc 0
    0x43, 0x4c, 0x55, 0x53, 0x03, 0x00, 0x00, 0x00, 0x7f, 0x89, 0x54, 0x08, // CLUS: length 3, crc 0x0854897f
    0x42, 0x41, 0x53, 0x49, 0x02, 0x00, 0x00, 0x00, 0x9f, 0x68, 0xdd, 0x00, // BASI: length 2, crc 0x00dd689f
    0x4d, 0x45, 0x41, 0x4e, 0x01, 0x00, 0x00, 0x00, 0x8d, 0xef, 0x02, 0xd2, // MEAN: length 1, crc 0xd202ef8d
    0x43, 0x4f, 0x45, 0x46, 0x04, 0x00, 0x00, 0x00, 0x38, 0xfb, 0x28, 0x78, // COEF: length 4, crc 0x7828fb38
    0x58, 0x52, 0x2f, 0x5b, // header crc 0x5b2f5258
    0x00, 0x12, 0x34, 0x56, 0x78, // CONN
    0x00, 0x01, 0x02, // CLUS
    0x00, 0xab, // BASI
    0x00, // MEAN
    0x00, 0x09, 0x08, 0x07, // COEF
];

fn tag(name: &[u8; 4]) -> u32 {
    u32::from_le_bytes(*name)
}

#[test]
fn a_literal_header_parses_to_its_fields() {
    let i = Info::parse(&FILE).unwrap();
    assert_eq!((i.version, i.flags, i.keeps_order()), (7, 1, true));
    assert_eq!(
        (i.geometry_vertex_count(), i.group_count(), i.frame_rate()),
        (1000, 1, None)
    );
    assert_eq!(
        [
            i.vertex_count,
            i.triangle_count,
            i.frame_count,
            i.cluster_count,
            i.basis_total,
            i.coefficient_count,
            i.max_basis,
            i.basis_words,
        ],
        [1000, 1990, 30, 3, 24, 8000, 10, 700]
    );
    assert_eq!(
        i.connectivity,
        ConnectivityCounts {
            vertex_count: 1000,
            triangle_count: 1990,
            virtual_vertex_count: 2,
            virtual_triangle_count: 12,
            border_elements: 80,
            stack_depth: 5,
        }
    );
    assert_eq!(i.grid_origin, [-1.5, 0.25, 3.0]);
    assert_eq!(i.grid_step.to_bits(), 0x3a83_126f);
    // Offsets: 148 plus the lengths before.
    let entry = |name: &[u8; 4], offset, length, crc| ChunkEntry {
        tag: tag(name),
        offset,
        length,
        crc,
    };
    assert_eq!(
        i.chunks,
        [
            entry(b"CONN", 148, 5, 0xad6f_2699),
            entry(b"VMAP", 153, 0, 0),
            entry(b"TRIS", 153, 0, 0),
            entry(b"GRUP", 153, 0, 0),
            entry(b"CLUS", 153, 3, 0x0854_897f),
            entry(b"BASI", 156, 2, 0x00dd_689f),
            entry(b"MEAN", 158, 1, 0xd202_ef8d),
            entry(b"COEF", 159, 4, 0x7828_fb38),
            entry(b"SEGT", 163, 0, 0),
        ]
    );
    assert_eq!(i.file_size, 163);
    assert_eq!(i.check_chunks(&FILE), Ok(()));
    // FORMAT.md section 8's working memory, with L = 8 (C = G = V, E = 0,
    // no group table): 11 K + 2 basis_total + (G + 7 K) + C + 3F K +
    // basis_words + 4 BE + 2 SD + max(coef, V + 2 G + 1 + max(V + 1, 4F))
    // + models, coef = floor((8000 + 7 * 24 + 1000 + 7 * 3) / 2) + 1,
    // models = max(127 + 24 * 128, 1 + min(max_basis, 24) * 6 * 128).
    let coef = (8000 + 7 * 24 + 1000 + 7 * 3) / 2 + 1;
    let temporaries = 1000 + 2000 + 1 + 1001;
    let models = usize::max(127 + 24 * 128, 1 + 10 * 6 * 128);
    let words =
        33 + 48 + 1021 + 1000 + 270 + 700 + 320 + 10 + usize::max(coef, temporaries) + models;
    assert_eq!((coef, models), (4595, 7681));
    assert_eq!(i.work_words(), words);
    assert_eq!(i.work_bytes(), 4 * words);
    // Section 2: origin + step * g in f32.
    assert_eq!(
        i.grid_to_f32([0, 4, -1000]),
        [-1.5, 0.25 + 0.001 * 4.0, 3.0 - 1.0]
    );
    let debug = format!("{i:?}");
    assert!(
        debug.contains("tag: CLUS, offset: 153, length: 3, crc: 0x0854897f"),
        "{debug}"
    );
}

/// The shared header writer gives back the literal bytes.
#[test]
fn the_header_writes_back_to_the_same_bytes() {
    let i = Info::parse(&FILE).unwrap();
    let mut out = [0u8; 148];
    assert_eq!(i.write_into(&mut out), Ok(148));
    assert_eq!(out[..], FILE[..148]);
}

/// `FILE` with `edit` applied and the header CRC recomputed.
fn edited(edit: impl Fn(&mut Vec<u8>)) -> Vec<u8> {
    let mut b = FILE.to_vec();
    edit(&mut b);
    let crc = crc32(&b[..144]);
    b[144..148].copy_from_slice(&crc.to_le_bytes());
    b
}

fn set_word(b: &mut [u8], at: usize, v: u32) {
    b[at..at + 4].copy_from_slice(&v.to_le_bytes());
}

#[test]
fn headers_are_refused_from_their_bytes_alone() {
    let parse = |b: &[u8]| Info::parse(b).err();
    assert_eq!(parse(b"DYMX"), Some(Error::BadMagic));
    assert_eq!(parse(b"DYM"), Some(Error::Truncated));
    let mut b = FILE;
    b[0] = b'd';
    assert_eq!(parse(&b), Some(Error::BadMagic));
    // Any other version, before its CRC is looked at.
    for version in [0u8, 1, 2, 3, 4, 5, 6, 8, 255] {
        let mut b = FILE;
        b[4] = version;
        assert_eq!(parse(&b), Some(Error::UnsupportedVersion { version }));
    }
    // The header's own CRC.
    let mut b = FILE;
    b[20] ^= 1;
    assert_eq!(
        parse(&b),
        Some(Error::ChecksumMismatch {
            chunk: tag(b"HEAD")
        })
    );
    // Too short, too long.
    assert_eq!(parse(&FILE[..147]), Some(Error::Truncated));
    assert_eq!(parse(&FILE[..162]), Some(Error::Truncated));
    let mut longer = FILE.to_vec();
    longer.push(0);
    assert_eq!(parse(&longer), Some(Error::TrailingBytes));
    // A chunk's CRC is checked against its bytes.
    let mut b = FILE;
    b[155] ^= 0x80;
    let i = Info::parse(&b).unwrap();
    assert_eq!(
        i.check_chunks(&b),
        Err(Error::ChecksumMismatch {
            chunk: tag(b"CLUS")
        })
    );
    // Flags other than KEEPS_ORDER, another chunk count.
    assert_eq!(parse(&edited(|b| b[5] = 0x21)), Some(Error::InvalidHeader));
    assert_eq!(parse(&edited(|b| b[6] = 5)), Some(Error::InvalidHeader));
    // Chunks out of order.
    assert_eq!(
        parse(&edited(|b| b[96..100].copy_from_slice(b"BASI"))),
        Some(Error::MissingChunk {
            chunk: tag(b"CLUS")
        })
    );
    // Limits (FORMAT.md section 1, and section 9.2's connectivity checks).
    let refused = [
        (8, 0),              // no vertices
        (8, (1 << 24) + 1),  // too many vertices
        (12, (1 << 25) + 1), // too many triangles
        (16, 0),             // no frames
        (16, (1 << 16) + 1), // too many frames
        (20, 0),             // no clusters
        (20, 1001),          // more clusters than vertices
        (32, 91),            // max_basis above 3F
        (24, 31),            // basis_total above max_basis x K
        (28, 10_001),        // coefficient_count above max_basis x V
        (52, 24 * 46 + 1),   // basis_words above basis_total x (floor(3F / 2) + 1)
        (40, 5),             // VT below 3 VV
        (36, 0),             // VV = 0 with VT > 0
        (44, 2),             // BE below 3
        (44, 3 * 2002 + 4),  // BE above 3 T' + 3
        (48, 2004),          // SD above T' + 1
        (68, 0),             // a zero step
        (68, 0xbf80_0000),   // a negative step
        (68, 0x7f80_0000),   // an infinite step
        (56, 0x7fc0_0000),   // a NaN origin
    ];
    for (at, value) in refused {
        let b = edited(|b| set_word(b, at, value));
        assert_eq!(
            parse(&b),
            Some(Error::InvalidHeader),
            "field at {at} = {value}"
        );
    }
    // And their limits themselves are accepted.
    for (at, value) in [
        (20, 1000),
        (32, 90),
        (24, 30),
        (52, 24 * 46),
        (44, 3),
        (48, 2003),
    ] {
        let b = edited(|b| set_word(b, at, value));
        assert!(Info::parse(&b).is_ok(), "field at {at} = {value}");
    }
}
