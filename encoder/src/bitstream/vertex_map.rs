//! The VMAP chunk: per coded vertex whether it is an alias (and of which
//! geometry vertex), per geometry vertex its members' output indices, with
//! the decoder's own models; both rank modes are tried and the smaller kept.

use super::range::{BitCoder, RangeEncoder};
use dymesh_decoder::codec::permutation::Fenwick;
use dymesh_decoder::codec::vertex_map::{VertexMapCounts, VertexMapModels};

/// What the VMAP chunk codes.
#[derive(Debug, Clone, Copy)]
pub struct VertexMap<'a> {
    /// The header's counts.
    pub counts: VertexMapCounts,
    /// Per coded vertex (decoding order): its geometry vertex. The first
    /// coded vertex of each geometry vertex comes in geometry order; the
    /// others are aliases.
    pub geometry_of: &'a [u32],
    /// Per geometry vertex: its members' output indices, first member
    /// first.
    pub members: &'a [Vec<u32>],
}

/// The VMAP chunk (empty when it codes nothing).
pub fn chunk(m: &VertexMap<'_>) -> Vec<u8> {
    if !m.counts.codes_anything() {
        return Vec::new();
    }
    if !m.counts.keeps_order {
        return encode_mode(m, 0);
    }
    let a = encode_mode(m, 0);
    let b = encode_mode(m, 1);
    if b.len() < a.len() {
        b
    } else {
        a
    }
}

fn encode_mode(m: &VertexMap<'_>, mode: u32) -> Vec<u8> {
    let v = m.counts.vertices as usize;
    let mut tree = vec![0i32; v + 1];
    let mut fen = Fenwick::new_full(&mut tree, v).expect("tree sized V + 1");
    let mut enc = RangeEncoder::new();
    let mut models = VertexMapModels::default();
    if m.counts.keeps_order {
        enc.bit(&mut models.mode, mode);
    }
    let any_alias = m.counts.aliases > 0;
    let extras = m.counts.extras() > 0;
    let mut geometry = 0u32;
    let mut n = 0usize;
    let mut prev = 0usize;
    for &g in m.geometry_of {
        let owner = if g < geometry { Some(g) } else { None };
        models.alias(&mut enc, any_alias, geometry, owner);
        if owner.is_some() {
            continue;
        }
        debug_assert_eq!(g, geometry, "geometry vertices in coded order");
        let members = &m.members[g as usize];
        models.member_count(&mut enc, extras, members.len() as u32);
        for (j, &index) in members.iter().enumerate() {
            if m.counts.keeps_order {
                let index = index as usize;
                let remaining = (v - n) as u32;
                let predicted = if n == 0 { 0 } else { fen.rank(prev) as u32 };
                let rank = fen.rank(index) as u32;
                models.rank(&mut enc, mode, j == 0, rank, predicted, remaining);
                fen.remove(index);
                prev = index;
            }
            n += 1;
        }
        geometry += 1;
    }
    enc.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use dymesh_decoder::codec::vertex_map::{decode, VertexMapOut};

    fn round_trip(counts: VertexMapCounts, geometry_of: &[u32], members: &[Vec<u32>]) {
        let m = VertexMap {
            counts,
            geometry_of,
            members,
        };
        let (v, c, g) = (
            counts.vertices as usize,
            counts.coded as usize,
            counts.geometry() as usize,
        );
        for mode in [0, 1] {
            let bytes = if counts.keeps_order {
                encode_mode(&m, mode)
            } else {
                chunk(&m)
            };
            let mut geo = vec![0i32; c];
            let mut mem = vec![0i32; v];
            let mut starts = vec![0i32; g + 1];
            let mut dups = vec![0i32; 2 * (v - g)];
            let mut fen = vec![0i32; v + 1];
            decode(
                &bytes,
                &counts,
                VertexMapOut {
                    geometry: &mut geo,
                    members: &mut mem,
                    starts: if v > g { &mut starts } else { &mut [] },
                    duplicates: &mut dups,
                    fenwick: &mut fen,
                },
            )
            .unwrap();
            let want: Vec<i32> = geometry_of.iter().map(|&x| x as i32).collect();
            assert_eq!(geo, want);
            let flat: Vec<i32> = members.iter().flatten().map(|&x| x as i32).collect();
            assert_eq!(mem, flat);
        }
    }

    #[test]
    fn round_trips_with_and_without_aliases_and_members() {
        let n = 1000u32;
        let shuffled: Vec<Vec<u32>> = (0..n).map(|i| vec![(i * 7919) % n]).collect();
        let identity: Vec<u32> = (0..n).collect();
        for keeps_order in [true, false] {
            let counts = VertexMapCounts {
                vertices: n,
                coded: n,
                aliases: 0,
                keeps_order,
            };
            let members = if keeps_order {
                shuffled.clone()
            } else {
                (0..n).map(|i| vec![i]).collect()
            };
            round_trip(counts, &identity, &members);
        }
        // Six output vertices, four geometry vertices (one with three
        // members), two aliases among six coded vertices.
        let counts = VertexMapCounts {
            vertices: 6,
            coded: 6,
            aliases: 2,
            keeps_order: true,
        };
        let members = vec![vec![4], vec![0, 5, 2], vec![1], vec![3]];
        round_trip(counts, &[0, 1, 0, 2, 1, 3], &members);
        // The identity costs almost nothing.
        let m = VertexMap {
            counts: VertexMapCounts {
                vertices: n,
                coded: n,
                aliases: 0,
                keeps_order: true,
            },
            geometry_of: &identity,
            members: &(0..n).map(|i| vec![i]).collect::<Vec<_>>(),
        };
        assert!(chunk(&m).len() < 40);
    }
}
