//! The connectivity decoder (FORMAT.md section 9) against hostile input:
//! every truncation, bit flip and random body of four real meshes' CONN
//! streams, wrong counts, a stream of hostile walks stopped by the walk
//! budget, too little or stale scratch, implausible counts. The streams are
//! committed bytes (`vectors/hostile/*.conn`, listed with their counts in
//! `vectors/hostile/streams.txt`): the meshes' as the encoder codes them
//! (captured), the hostile one written symbol by symbol; rerun
//! `cargo run -p dymesh --example make-decoder-vectors` to remake them.

mod common;

use dymesh_decoder::codec::connectivity::{decode, walk_budget, ConnectivitySink, Prediction};
use dymesh_decoder::codec::format::{scratch_words, Chunk};
use dymesh_decoder::limits::{
    CONNECTIVITY_MAX_TRIANGLES as MAX_TRIANGLES, CONNECTIVITY_MAX_VERTICES as MAX_VERTICES,
};
use dymesh_decoder::{ConnectivityCounts, Error};

/// One line of `streams.txt` and its bytes.
struct Stream {
    name: String,
    bytes: Vec<u8>,
    counts: ConnectivityCounts,
    fails_after: Option<u32>,
}

fn streams() -> Vec<Stream> {
    include_str!("vectors/hostile/streams.txt")
        .lines()
        .filter_map(|l| l.strip_prefix("stream "))
        .map(|l| {
            let w: Vec<&str> = l.split(' ').collect();
            let n = |i: usize| w[i].parse::<u32>().unwrap();
            Stream {
                name: w[0].to_string(),
                bytes: common::read(&format!("hostile/{}", w[0])),
                counts: ConnectivityCounts {
                    vertex_count: n(1),
                    triangle_count: n(2),
                    virtual_vertex_count: n(3),
                    virtual_triangle_count: n(4),
                    border_elements: n(5),
                    stack_depth: n(6),
                },
                fails_after: (w.get(7) == Some(&"fails-after")).then(|| n(8)),
            }
        })
        .collect()
}

/// The streams of real meshes (torus, open grid, tetrahedron + holed torus
/// + isolated vertices, double torus).
fn meshes() -> Vec<Stream> {
    let s: Vec<Stream> = streams()
        .into_iter()
        .filter(|s| s.fails_after.is_none())
        .collect();
    assert_eq!(s.len(), 4);
    s
}

fn stream(name: &str) -> Stream {
    streams().into_iter().find(|s| s.name == name).unwrap()
}

#[derive(Default)]
struct Collect {
    predictions: Vec<Prediction>,
    triangles: Vec<[u32; 3]>,
}

impl ConnectivitySink for Collect {
    fn vertex(&mut self, p: Prediction) -> Result<(), Error> {
        self.predictions.push(p);
        Ok(())
    }

    fn triangle(&mut self, t: [u32; 3]) -> Result<(), Error> {
        assert!(
            t.iter().all(|&x| (x as usize) < self.predictions.len()),
            "triangle before its vertices"
        );
        self.triangles.push(t);
        Ok(())
    }
}

fn decode_all(bytes: &[u8], counts: &ConnectivityCounts) -> Result<Collect, Error> {
    let mut scratch = vec![0i32; scratch_words(counts).unwrap()];
    let mut sink = Collect::default();
    decode(bytes, counts, &mut scratch, &mut sink)?;
    Ok(sink)
}

/// Decodes hostile bytes: an error, or a result with exactly the counts.
fn decode_hostile(bytes: &[u8], counts: &ConnectivityCounts) {
    let mut scratch = vec![0i32; scratch_words(counts).unwrap()];
    let mut sink = Collect::default();
    if decode(bytes, counts, &mut scratch, &mut sink).is_ok() {
        assert_eq!(sink.predictions.len(), counts.vertex_count as usize);
        assert_eq!(sink.triangles.len(), counts.triangle_count as usize);
        for t in &sink.triangles {
            assert!(t.iter().all(|&x| x < counts.vertex_count));
        }
    }
}

struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        self.0 >> 33
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

#[test]
fn connectivity_decoder_survives_corruption() {
    let mut rng = Lcg(99);
    for s in meshes() {
        let (name, bytes, counts) = (&s.name, &s.bytes, s.counts);
        let got = decode_all(bytes, &counts).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(
            got.predictions.len(),
            counts.vertex_count as usize,
            "{name}"
        );
        assert_eq!(
            got.triangles.len(),
            counts.triangle_count as usize,
            "{name}"
        );
        for cut in 0..bytes.len() {
            decode_hostile(&bytes[..cut], &counts);
            assert!(
                decode_all(&bytes[..cut], &counts).is_err(),
                "{name}: truncation at {cut} accepted"
            );
        }
        let mut longer = bytes.clone();
        longer.push(0);
        assert!(decode_all(&longer, &counts).is_err(), "{name}");
        for bit in 0..bytes.len() * 8 {
            let mut b = bytes.clone();
            b[bit / 8] ^= 1 << (bit % 8);
            decode_hostile(&b, &counts);
        }
        for _ in 0..200 {
            let n = rng.below(2 * bytes.len() + 8);
            let b: Vec<u8> = (0..n)
                .map(|i| if i == 0 { 0 } else { rng.next() as u8 })
                .collect();
            decode_hostile(&b, &counts);
        }
        // Wrong counts.
        let mut c = counts;
        c.virtual_triangle_count += 3;
        c.virtual_vertex_count += 1;
        decode_hostile(bytes, &c);
        let mut c = counts;
        c.vertex_count += 1;
        let got = decode_all(bytes, &c).unwrap();
        assert_eq!(got.predictions.len(), counts.vertex_count as usize + 1);
        if counts.triangle_count > 1 {
            let mut c = counts;
            c.triangle_count -= 1;
            assert!(decode_all(bytes, &c).is_err(), "{name}");
        }
    }
}

/// A hostile stream that alternates long splits and merges (quadratic
/// walking without a bound) is stopped by the walk budget, exactly where
/// the generator's count of the walks passes it.
#[test]
fn connectivity_decoder_bounds_hostile_walks() {
    let s = stream("hostile-walks.conn");
    assert_eq!(walk_budget(&s.counts), 30_000 * (15 + 16));
    let start = std::time::Instant::now();
    let mut scratch = vec![0i32; scratch_words(&s.counts).unwrap()];
    let mut sink = Collect::default();
    assert_eq!(
        decode(&s.bytes, &s.counts, &mut scratch, &mut sink),
        Err(Error::Corrupt {
            chunk: Chunk::Conn.tag()
        })
    );
    // It is the budget that stopped it.
    assert_eq!(Some(sink.triangles.len() as u32), s.fails_after);
    println!("hostile walks rejected in {:?}", start.elapsed());
}

#[test]
fn connectivity_decoder_checks_scratch_and_counts() {
    let s = stream("torus.conn");
    let words = scratch_words(&s.counts).unwrap();
    let mut scratch = vec![0i32; words - 1];
    let mut sink = Collect::default();
    assert_eq!(
        decode(&s.bytes, &s.counts, &mut scratch, &mut sink),
        Err(Error::WorkTooSmall {
            needed: words,
            given: words - 1
        })
    );
    assert!(sink.predictions.is_empty());
    // Stale scratch contents do not matter.
    let fresh = decode_all(&s.bytes, &s.counts).unwrap();
    let mut scratch = vec![-7i32; words + 5];
    let mut sink = Collect::default();
    decode(&s.bytes, &s.counts, &mut scratch, &mut sink).unwrap();
    assert_eq!(sink.predictions, fresh.predictions);
    assert_eq!(sink.triangles, fresh.triangles);
    // Less border or stack than the stream needs.
    for (be, sd) in [(1, 0), (0, 1)] {
        let mut c = s.counts;
        c.border_elements -= be;
        c.stack_depth -= sd;
        assert_eq!(
            decode_all(&s.bytes, &c).err(),
            Some(Error::Corrupt {
                chunk: Chunk::Conn.tag()
            })
        );
    }
    // Implausible counts.
    let counts = |v, t, vv, vt| ConnectivityCounts {
        vertex_count: v,
        triangle_count: t,
        virtual_vertex_count: vv,
        virtual_triangle_count: vt,
        border_elements: 0,
        stack_depth: 0,
    };
    let bad = [
        counts(3, 1, 1, 4),
        counts(3, 1, 2, 3),
        counts(3, 1, 0, 3),
        counts(2, 1, 0, 0),
        counts(MAX_VERTICES + 1, 1, 0, 0),
        counts(3, MAX_TRIANGLES + 1, 0, 0),
    ];
    for c in &bad {
        assert_eq!(c.validate(), Err(Error::InvalidHeader), "{c:?}");
        let mut sink = Collect::default();
        assert!(decode(&s.bytes, c, &mut [], &mut sink).is_err());
    }
    let huge = counts(u32::MAX, u32::MAX, u32::MAX, u32::MAX);
    let _ = scratch_words(&huge);
}
