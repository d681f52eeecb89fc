//! The documented limits on declared sizes, one definition each: the header's
//! (FORMAT.md section 1, "Limits") and the connectivity chunk's own (section
//! 9.2). A file beyond any of them is refused from its header alone, before
//! any memory is used.

/// Most vertices in a file.
pub const MAX_VERTICES: u32 = 1 << 24;
/// Most triangles in a file.
pub const MAX_TRIANGLES: u32 = 1 << 25;
/// Most frames.
pub const MAX_FRAMES: u32 = 1 << 16;
/// Most clusters.
pub const MAX_CLUSTERS: u32 = 4096;
/// Most basis vectors in one cluster.
pub const MAX_BASIS: u32 = 1024;
/// Most working-memory words (1 GiB).
pub const MAX_WORK_WORDS: u64 = 1 << 28;

/// Most vertices the connectivity coding accepts (section 9.2). Wider than
/// [`MAX_VERTICES`] because the CONN chunk is also coded on its own: a file
/// is held to both.
pub const CONNECTIVITY_MAX_VERTICES: u32 = 1 << 28;
/// Most real triangles the connectivity coding accepts (section 9.2); a file
/// is held to [`MAX_TRIANGLES`] as well.
pub const CONNECTIVITY_MAX_TRIANGLES: u32 = 1 << 26;
/// Most entries of the group table (FORMAT.md section 5.3).
pub const MAX_GROUPS: u32 = 1 << 16;
/// Most bytes of a group's UTF-8 name.
pub const MAX_GROUP_NAME_BYTES: usize = 1024;
