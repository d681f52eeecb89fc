//! What the point-cache readers (PC2, MDD) give: positions, counts and
//! what the file says about time.

use super::error::InputError;
use crate::animation::{FrameRate, TimeBase};
use crate::source::{check_range, FrameSource};
use std::fs::File;
use std::io::{self, Read, Seek, SeekFrom};
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Positions of a point cache (PC2 or MDD) as read.
#[derive(Debug, Clone, PartialEq)]
pub struct PointCache {
    pub vertex_count: usize,
    pub frame_count: usize,
    /// Frame-major, like [`Animation::positions`](crate::Animation::positions).
    pub positions: Vec<f32>,
    /// What the file says about time.
    pub time: CacheTime,
}

/// What a point cache says about when its frames are.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum CacheTime {
    /// Nothing.
    #[default]
    Unknown,
    /// PC2: the first sample's frame number (the rate is not in the file).
    StartFrame(f32),
    /// MDD: each frame's time in seconds.
    Times(Vec<f32>),
}

impl CacheTime {
    /// The time base this says, with `fps` (frames per second, from the
    /// user) where the file has no rate or to override it: PC2 frames start
    /// at `start frame / fps`; MDD frames at their first time, at `fps` or,
    /// without it, at the rate of their times if those are evenly spaced.
    pub fn time_base(&self, fps: Option<f64>) -> Option<TimeBase> {
        let given = fps.and_then(FrameRate::from_fps);
        match self {
            CacheTime::Unknown => given.map(|rate| TimeBase { rate, start: 0.0 }),
            CacheTime::StartFrame(s) => given.map(|rate| TimeBase {
                rate,
                start: f64::from(*s) / rate.fps(),
            }),
            CacheTime::Times(t) => {
                let start = f64::from(*t.first()?);
                let rate = match given {
                    Some(r) => r,
                    None => rate_of_step(even_step(t)?)?,
                };
                Some(TimeBase { rate, start })
            }
        }
    }
}

/// The frame rate of frames `step` seconds apart, as stored in `f32`
/// times: a whole or NTSC-style (n x 1000/1001) rate when it is one within
/// the times' precision (1e-5), else as [`FrameRate::from_fps`] takes it.
fn rate_of_step(step: f64) -> Option<FrameRate> {
    let fps = 1.0 / step;
    let close = |r: f64| (fps - r).abs() <= 1e-5 * fps;
    let whole = fps.round();
    if whole >= 1.0 && whole <= f64::from(u32::MAX) && close(whole) {
        return Some(FrameRate {
            numerator: whole as u32,
            denominator: 1,
        });
    }
    let ntsc = (fps * 1.001).round();
    if ntsc >= 1.0 && ntsc * 1000.0 <= f64::from(u32::MAX) && close(ntsc / 1.001) {
        return Some(FrameRate {
            numerator: ntsc as u32 * 1000,
            denominator: 1001,
        });
    }
    FrameRate::from_fps(fps)
}

/// The step of evenly spaced, increasing times (within a thousandth of
/// it), or `None`.
fn even_step(times: &[f32]) -> Option<f64> {
    if times.len() < 2 {
        return None;
    }
    let first = f64::from(times[0]);
    let step = (f64::from(times[times.len() - 1]) - first) / (times.len() - 1) as f64;
    let even = step > 0.0
        && times
            .iter()
            .enumerate()
            .all(|(i, &t)| (f64::from(t) - first - i as f64 * step).abs() <= 1e-3 * step);
    even.then_some(step)
}

/// The first non-finite value of `positions` (flat, `vertex_count` x 3 per
/// frame) as an error naming the frame and vertex.
pub(crate) fn check_finite(
    positions: &[f32],
    vertex_count: usize,
    path: &Path,
) -> Result<(), InputError> {
    match positions.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(i) => {
            let v = i / 3;
            let per_frame = vertex_count.max(1);
            Err(InputError::NonFiniteCachePosition {
                path: path.to_path_buf(),
                frame: v / per_frame,
                vertex: v % per_frame,
                value: positions.get(i).copied().unwrap_or(f32::NAN),
            })
        }
    }
}

/// Where a point cache's positions are in its file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Layout {
    pub vertex_count: usize,
    pub frame_count: usize,
    /// Byte offset of frame 0's first position.
    pub data_start: u64,
    /// MDD stores big-endian floats, PC2 little-endian ones.
    pub big_endian: bool,
}

/// A PC2 or MDD file opened for reading frame ranges
/// ([`crate::io::pc2::open`], [`crate::io::mdd::open`]): its header was
/// read and validated and its length checked; positions are read from disk
/// on request ([`FrameSource::read_frames`]), by seeking to the frames
/// asked for, and checked to be finite. A file that shrinks after it was
/// opened gives an [`InputError::LengthMismatch`].
#[derive(Debug)]
pub struct CacheFile {
    path: PathBuf,
    file: Mutex<File>,
    layout: Layout,
    time: CacheTime,
}

/// Bytes read from the file at a time.
const READ_BLOCK: usize = 1 << 20;

impl CacheFile {
    pub(crate) fn new(path: &Path, file: File, layout: Layout, time: CacheTime) -> CacheFile {
        CacheFile {
            path: path.to_path_buf(),
            file: Mutex::new(file),
            layout,
            time,
        }
    }

    /// What the file says about time.
    pub fn time(&self) -> &CacheTime {
        &self.time
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The error for a read that found the file shorter than its header
    /// says.
    fn shrunk(&self, file: &File) -> InputError {
        let l = &self.layout;
        InputError::LengthMismatch {
            path: self.path.clone(),
            expected: u128::from(l.data_start)
                + 12 * l.vertex_count as u128 * l.frame_count as u128,
            actual: file.metadata().map_or(0, |m| m.len()),
        }
    }
}

impl FrameSource for CacheFile {
    fn vertex_count(&self) -> usize {
        self.layout.vertex_count
    }

    fn frame_count(&self) -> usize {
        self.layout.frame_count
    }

    fn read_frames(&self, range: Range<usize>, out: &mut Vec<f32>) -> Result<(), InputError> {
        check_range(&range, self.layout.frame_count)?;
        let v = self.layout.vertex_count;
        // The length check at opening proves these fit in u64 and usize
        // (the range's positions are part of a file that was read).
        let frame_bytes = 12 * v as u64;
        let values = 3 * v * range.len();
        out.clear();
        out.reserve_exact(values);
        let mut file = self.file.lock().unwrap_or_else(|e| e.into_inner());
        let start = self.layout.data_start + frame_bytes * range.start as u64;
        file.seek(SeekFrom::Start(start))
            .map_err(|e| InputError::io(&self.path, e))?;
        let mut block = vec![0u8; READ_BLOCK.min(4 * values)];
        while out.len() < values {
            let n = (4 * (values - out.len())).min(block.len());
            if let Err(e) = file.read_exact(&mut block[..n]) {
                return Err(if e.kind() == io::ErrorKind::UnexpectedEof {
                    self.shrunk(&file)
                } else {
                    InputError::io(&self.path, e)
                });
            }
            let word = |c: &[u8]| -> [u8; 4] { [c[0], c[1], c[2], c[3]] };
            if self.layout.big_endian {
                out.extend(
                    block[..n]
                        .chunks_exact(4)
                        .map(|c| f32::from_be_bytes(word(c))),
                );
            } else {
                out.extend(
                    block[..n]
                        .chunks_exact(4)
                        .map(|c| f32::from_le_bytes(word(c))),
                );
            }
        }
        drop(file);
        check_finite(out, v, &self.path).map_err(|e| match e {
            InputError::NonFiniteCachePosition {
                path,
                frame,
                vertex,
                value,
            } => InputError::NonFiniteCachePosition {
                path,
                frame: frame + range.start,
                vertex,
                value,
            },
            other => other,
        })
    }
}

/// Opens `path` for reading; gives the file and its length.
pub(crate) fn open_file(path: &Path) -> Result<(File, u64), InputError> {
    let file = File::open(path).map_err(|e| InputError::io(path, e))?;
    let len = file.metadata().map_err(|e| InputError::io(path, e))?.len();
    Ok((file, len))
}

/// The first `len` bytes of `file` (fewer if the file of `file_len` bytes
/// is shorter).
pub(crate) fn read_head(
    mut file: &File,
    len: usize,
    file_len: u64,
    path: &Path,
) -> Result<Vec<u8>, InputError> {
    let n = usize::try_from(file_len).map_or(len, |l| l.min(len));
    let mut head = vec![0u8; n];
    file.seek(SeekFrom::Start(0))
        .and_then(|_| file.read_exact(&mut head))
        .map_err(|e| InputError::io(path, e))?;
    Ok(head)
}
