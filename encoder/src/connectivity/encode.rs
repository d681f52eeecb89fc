//! The CONN chunk of a mesh: the corner table (`mesh`, from a manifold
//! triangle list or from a [`Cut`]), the traversal (`traversal`), then the
//! check that the decoder, run on the bytes just written with the scratch
//! sizes the header will declare, gives back the triangles, corner cycle for
//! corner cycle; its vertex order and predictions are what the rest of the
//! encoder uses.

use super::cut::Cut;
use super::error::ConnectivityError;
use super::mesh::CornerTable;
use super::traversal::{traverse, Stats};
use dymesh_decoder::codec::connectivity::{decode, walk_budget, ConnectivitySink, Prediction};
use dymesh_decoder::codec::format::{scratch_words, ConnectivityCounts};
use dymesh_decoder::Error as DecodeError;

/// The coded connectivity and what the rest of the encoder needs from it.
#[derive(Debug, Clone)]
pub struct EncodedConnectivity {
    /// The CONN chunk.
    pub bytes: Vec<u8>,
    /// The counts to store in the file header.
    pub counts: ConnectivityCounts,
    /// `order[id]` = input (or cut) vertex index of decoded vertex id.
    pub order: Vec<u32>,
    /// Per triangle in the order the decoder outputs them, its corners
    /// (`3 t + k` for corner `k` of input triangle `t`) in the decoder's
    /// corner order.
    pub corners: Vec<[u32; 3]>,
    /// `predictions[id]`, exactly as the decoder reports them.
    pub predictions: Vec<Prediction>,
}

/// Encodes the connectivity of `triangles` over `vertex_count` vertices,
/// which must be manifold and consistently oriented (any mesh goes through
/// [`super::cut::cut`] and [`encode_cut`]).
pub fn encode(
    vertex_count: usize,
    triangles: &[[u32; 3]],
) -> Result<EncodedConnectivity, ConnectivityError> {
    encode_with_stats(vertex_count, triangles).map(|(e, _)| e)
}

/// Encodes the connectivity of a cut mesh, over its cut vertices.
pub fn encode_cut(cut: &Cut) -> Result<EncodedConnectivity, ConnectivityError> {
    let corners: Vec<u32> = cut.triangles.iter().flatten().copied().collect();
    let mesh = CornerTable::from_pairing(cut.vertex_count(), corners, cut.opp.clone()).map_err(
        |e| match e {
            ConnectivityError::TooLarge { .. } => e,
            other => ConnectivityError::Internal {
                reason: format!("the cut mesh is not manifold: {other}"),
            },
        },
    )?;
    encode_table(&mesh, &cut.triangles).map(|(e, _)| e)
}

/// [`encode`], and the symbols it coded.
pub(super) fn encode_with_stats(
    vertex_count: usize,
    triangles: &[[u32; 3]],
) -> Result<(EncodedConnectivity, Stats), ConnectivityError> {
    let mesh = CornerTable::new(vertex_count, triangles)?;
    encode_table(&mesh, triangles)
}

/// Traverses a corner table of `triangles` and checks the decoding.
fn encode_table(
    mesh: &CornerTable,
    triangles: &[[u32; 3]],
) -> Result<(EncodedConnectivity, Stats), ConnectivityError> {
    let vertex_count = mesh.real_vertices;
    let too_large = || ConnectivityError::TooLarge {
        vertices: vertex_count,
        triangles: triangles.len(),
    };
    let mut counts = ConnectivityCounts {
        vertex_count: vertex_count as u32,
        triangle_count: triangles.len() as u32,
        virtual_vertex_count: mesh.virtual_vertices,
        virtual_triangle_count: mesh.virtual_triangles as u32,
        border_elements: 0,
        stack_depth: 0,
    }
    .with_worst_case_scratch();
    counts.validate().map_err(|_| too_large())?;
    let traversed = traverse(mesh)?;
    if traversed.stats.walked > walk_budget(&counts) {
        return Err(ConnectivityError::TooComplex);
    }
    let expected: Vec<[u32; 3]> = traversed
        .corners
        .iter()
        .map(|t| t.map(|c| mesh.corners[c as usize]))
        .collect();
    let predictions = check_decoding(&traversed.bytes, &mut counts, &traversed.order, &expected)?
        .ok_or_else(too_large)?;
    Ok((
        EncodedConnectivity {
            bytes: traversed.bytes,
            counts,
            order: traversed.order,
            corners: traversed.corners,
            predictions,
        },
        traversed.stats,
    ))
}

/// Decodes `bytes` with the decoder: once with the worst-case scratch of
/// `counts`, which tells the border and stack sizes to declare (set in
/// `counts`), then with those sizes, checking that the triangles come back
/// (through `order`) as `triangles`, in order and corner for corner. Gives
/// the decoder's vertex predictions; `None` if the scratch sizes overflow.
fn check_decoding(
    bytes: &[u8],
    counts: &mut ConnectivityCounts,
    order: &[u32],
    triangles: &[[u32; 3]],
) -> Result<Option<Vec<Prediction>>, ConnectivityError> {
    let internal = |reason: String| ConnectivityError::Internal { reason };
    let Some(words) = scratch_words(counts) else {
        return Ok(None);
    };
    let mut scratch = vec![0i32; words];
    let usage = decode(bytes, counts, &mut scratch, &mut NullSink)
        .map_err(|e| internal(format!("own stream does not decode: {}", e)))?;
    counts.border_elements = usage.border_elements;
    counts.stack_depth = usage.stack_depth;
    let Some(words) = scratch_words(counts) else {
        return Ok(None);
    };
    scratch.truncate(words);
    let mut sink = CollectSink {
        predictions: Vec::with_capacity(order.len()),
        triangles: Vec::with_capacity(triangles.len()),
    };
    decode(bytes, counts, &mut scratch, &mut sink).map_err(|e| {
        internal(format!(
            "own stream does not decode with its declared scratch: {}",
            e
        ))
    })?;
    if sink.predictions.len() != counts.vertex_count as usize
        || order.len() != counts.vertex_count as usize
    {
        return Err(internal("vertex count differs".into()));
    }
    let mapped: Vec<[u32; 3]> = sink
        .triangles
        .iter()
        .map(|t| {
            [
                order[t[0] as usize],
                order[t[1] as usize],
                order[t[2] as usize],
            ]
        })
        .collect();
    if mapped != triangles {
        return Err(internal("decoded triangles differ from the input".into()));
    }
    Ok(Some(sink.predictions))
}

struct NullSink;

impl ConnectivitySink for NullSink {
    fn vertex(&mut self, _prediction: Prediction) -> Result<(), DecodeError> {
        Ok(())
    }

    fn triangle(&mut self, _corners: [u32; 3]) -> Result<(), DecodeError> {
        Ok(())
    }
}

struct CollectSink {
    predictions: Vec<Prediction>,
    triangles: Vec<[u32; 3]>,
}

impl ConnectivitySink for CollectSink {
    fn vertex(&mut self, prediction: Prediction) -> Result<(), DecodeError> {
        self.predictions.push(prediction);
        Ok(())
    }

    fn triangle(&mut self, corners: [u32; 3]) -> Result<(), DecodeError> {
        self.triangles.push(corners);
        Ok(())
    }
}
