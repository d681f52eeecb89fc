//! The .dym container: header, chunk table, [`Info`].

/// A chunk's four-character tag as a little-endian `u32`.
pub const fn tag(name: &[u8; 4]) -> u32 {
    u32::from_le_bytes(*name)
}

/// Connectivity (EdgeBreaker) chunk.
pub const TAG_CONN: u32 = tag(b"CONN");
/// Vertex permutation chunk.
pub const TAG_PERM: u32 = tag(b"PERM");
/// Cluster table chunk.
pub const TAG_CLUS: u32 = tag(b"CLUS");
/// PCA basis chunk.
pub const TAG_BASI: u32 = tag(b"BASI");
/// Mean trajectories chunk.
pub const TAG_MEAN: u32 = tag(b"MEAN");
/// PCA coefficients chunk.
pub const TAG_COEF: u32 = tag(b"COEF");
