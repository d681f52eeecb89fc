//! The PERM chunk: the permutation from traversal order to the input's
//! vertex order, with the decoder's own rank coding; both modes are tried
//! and the smaller kept.

use super::range::{BitCoder, RangeEncoder};
use dymesh_decoder::codec::permutation::{code_rank, Fenwick, PermutationModels};

/// The PERM chunk for `order[id] = input index`.
pub fn encode(order: &[u32]) -> Vec<u8> {
    let a = encode_mode(order, 0);
    let b = encode_mode(order, 1);
    if b.len() < a.len() {
        b
    } else {
        a
    }
}

fn encode_mode(order: &[u32], mode: u32) -> Vec<u8> {
    let n = order.len();
    let mut tree = vec![0i32; n + 1];
    let mut fen = Fenwick::new_full(&mut tree, n).expect("tree sized n + 1");
    let mut enc = RangeEncoder::new();
    let mut models = PermutationModels::default();
    enc.bit(&mut models.mode, mode);
    let mut prev = 0usize;
    for (id, &index) in order.iter().enumerate() {
        let index = index as usize;
        let remaining = (n - id) as u32;
        let predicted = if id == 0 { 0 } else { fen.rank(prev) as u32 };
        let rank = fen.rank(index) as u32;
        code_rank(&mut enc, &mut models, mode, rank, predicted, remaining);
        fen.remove(index);
        prev = index;
    }
    enc.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use dymesh_decoder::codec::permutation::decode;

    #[test]
    fn round_trips_both_modes() {
        let n = 1000usize;
        let shuffled: Vec<u32> = (0..n as u32).map(|i| (i * 7919) % n as u32).collect();
        let near: Vec<u32> = (0..n as u32)
            .map(|i| if i % 10 == 9 { i - 9 } else { i + 1 })
            .map(|i| i % n as u32)
            .collect();
        for order in [shuffled, (0..n as u32).collect::<Vec<_>>()] {
            for mode in [0, 1] {
                let bytes = encode_mode(&order, mode);
                let mut perm = vec![0i32; n];
                let mut scratch = vec![0i32; n + 1];
                decode(&bytes, &mut perm, &mut scratch).unwrap();
                assert!(perm.iter().zip(&order).all(|(a, &b)| *a as u32 == b));
            }
        }
        // The identity costs almost nothing in mode 1.
        assert!(encode(&(0..n as u32).collect::<Vec<_>>()).len() < 40);
        let _ = near;
    }
}
