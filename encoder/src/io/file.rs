//! Reading and writing whole files: errors naming the file, atomic
//! replacement, and the checks every reader and writer shares.

use super::error::InputError;
use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Reads a whole file, naming it in the error.
pub(crate) fn read_file(path: &Path) -> Result<Vec<u8>, InputError> {
    fs::read(path).map_err(|e| InputError::io(path, e))
}

/// Whether `path` has extension `ext` (ASCII case-insensitive).
pub(crate) fn has_extension(path: &Path, ext: &str) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case(ext))
}

static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// Writes `bytes` to `path` atomically: to a temporary file in the same
/// directory, flushed to disk (`fsync`), then renamed over `path`. Readers
/// see either the old file or the complete new one. On failure the
/// temporary file is removed and `path` is left untouched.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let file_name = path.file_name().ok_or_else(|| {
        io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("{}: not a file path", path.display()),
        )
    })?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let (tmp_path, mut file) = create_temp(dir, file_name)?;
    let written = file.write_all(bytes).and_then(|()| file.sync_all());
    drop(file); // closed before the rename or the removal
    let result = written.and_then(|()| fs::rename(&tmp_path, path));
    match result {
        Ok(()) => {
            // Make the rename itself durable; not every platform or file
            // system can sync a directory, so this is best effort.
            #[cfg(unix)]
            if let Ok(d) = fs::File::open(dir) {
                let _ = d.sync_all();
            }
            Ok(())
        }
        Err(e) => {
            let _ = fs::remove_file(&tmp_path);
            Err(e)
        }
    }
}

fn create_temp(dir: &Path, file_name: &std::ffi::OsStr) -> io::Result<(PathBuf, fs::File)> {
    let pid = std::process::id();
    let mut last_err = None;
    for _ in 0..100 {
        let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
        let mut name = std::ffi::OsString::from(".");
        name.push(file_name);
        name.push(format!(".{pid}.{n}.tmp"));
        let tmp = dir.join(name);
        match fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
        {
            Ok(f) => return Ok((tmp, f)),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => last_err = Some(e),
            Err(e) => return Err(e),
        }
    }
    Err(last_err.unwrap_or_else(|| io::Error::other("could not create a temporary file")))
}

/// An `InvalidInput` io error (writers given inconsistent arguments).
pub(crate) fn invalid_input(message: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, message)
}

/// `vertex_count * frame_count * 3`, or an error if it overflows or does not
/// match `len`.
pub(crate) fn check_positions_len(
    vertex_count: usize,
    frame_count: usize,
    len: usize,
) -> io::Result<()> {
    let expected = vertex_count
        .checked_mul(frame_count)
        .and_then(|n| n.checked_mul(3));
    if expected != Some(len) {
        return Err(invalid_input(format!(
            "{len} position values given for {vertex_count} vertices x {frame_count} frames"
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn write_atomic_replaces_and_cleans_up() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("out.bin");
        write_atomic(&p, b"first").unwrap();
        write_atomic(&p, b"second").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"second");
        let names: Vec<_> = fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(names.len(), 1, "temporary files left behind");
        // Failure (missing directory): nothing is created.
        let bad = dir.path().join("missing").join("out.bin");
        assert!(write_atomic(&bad, b"x").is_err());
        // Failure at rename (target is a non-empty directory): temp removed.
        let target = dir.path().join("adir");
        fs::create_dir(&target).unwrap();
        fs::write(target.join("keep"), b"k").unwrap();
        assert!(write_atomic(&target, b"x").is_err());
        let names: Vec<_> = fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(names.len(), 2, "temporary files left behind");
    }
}
