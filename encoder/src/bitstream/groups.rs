//! The GRUP chunk: the group table as raw little-endian bytes, per group
//! its name (`u16` length, UTF-8), vertex count and triangle count.

use dymesh_decoder::limits::MAX_GROUP_NAME_BYTES;

/// One group of the table.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GroupEntry<'a> {
    /// Its name (cut to [`MAX_GROUP_NAME_BYTES`] at a character boundary).
    pub name: &'a str,
    /// Its vertices (0 in a reordered file).
    pub vertices: u32,
    /// Its triangles.
    pub triangles: u32,
}

/// `name`, cut to at most [`MAX_GROUP_NAME_BYTES`] bytes at a character
/// boundary.
pub fn bounded_name(name: &str) -> &str {
    if name.len() <= MAX_GROUP_NAME_BYTES {
        return name;
    }
    let mut end = MAX_GROUP_NAME_BYTES;
    while !name.is_char_boundary(end) {
        end -= 1;
    }
    &name[..end]
}

/// The GRUP chunk of `groups`.
pub fn chunk(groups: &[GroupEntry<'_>]) -> Vec<u8> {
    let mut out = Vec::new();
    for g in groups {
        let name = bounded_name(g.name);
        out.extend_from_slice(&(name.len() as u16).to_le_bytes());
        out.extend_from_slice(name.as_bytes());
        out.extend_from_slice(&g.vertices.to_le_bytes());
        out.extend_from_slice(&g.triangles.to_le_bytes());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use dymesh_decoder::codec::groups::parse;

    #[test]
    fn round_trips_and_bounds_names() {
        let long = "é".repeat(MAX_GROUP_NAME_BYTES);
        let groups = [
            GroupEntry {
                name: "Body",
                vertices: 3,
                triangles: 2,
            },
            GroupEntry {
                name: &long,
                vertices: 0,
                triangles: 0,
            },
            GroupEntry {
                name: "",
                vertices: 4,
                triangles: 5,
            },
        ];
        let bytes = chunk(&groups);
        let mut seen = vec![];
        parse(&bytes, 3, 7, 7, true, |g, e| seen.push((g, e))).unwrap();
        assert_eq!(seen.len(), 3);
        let (_, e) = seen[1];
        assert_eq!(e.name_len as usize, MAX_GROUP_NAME_BYTES);
        assert_eq!((seen[2].1.first_vertex, seen[2].1.first_triangle), (3, 2));
        let name = &bytes[e.name_at as usize..][..e.name_len as usize];
        assert!(std::str::from_utf8(name).is_ok());
        // Counts that do not add up are corrupt.
        assert!(parse(&bytes, 3, 8, 7, true, |_, _| {}).is_err());
        assert!(parse(&bytes[..bytes.len() - 1], 3, 7, 7, true, |_, _| {}).is_err());
    }
}
