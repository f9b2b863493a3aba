//! Writes that leave no half-written file: the bytes go to a temporary file beside the target,
//! which is renamed into place once complete.

use crate::{Error, Result};
use std::path::Path;

/// Writes a file through `write` beside `path` under a temporary name, then renames it into
/// place (large files stream to disk instead of waiting in memory).
pub fn write_atomically_with(
    path: &Path,
    write: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> Result<()>,
) -> Result<()> {
    let name = path
        .file_name()
        .ok_or_else(|| Error::Settings(format!("{}: not a file name", path.display())))?;
    // The process and a count: threads of one process may write the same file at once.
    static WRITES: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let tmp = path.with_file_name(format!(
        ".{}.tmp-{}-{}",
        name.to_string_lossy(),
        std::process::id(),
        WRITES.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
    ));
    let written = (|| {
        let file = std::fs::File::create(&tmp).map_err(|e| Error::write(path, e))?;
        let mut out = std::io::BufWriter::new(file);
        write(&mut out)?;
        use std::io::Write;
        out.flush().map_err(|e| Error::write(path, e))?;
        std::fs::rename(&tmp, path).map_err(|e| Error::write(path, e))
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
}

/// Writes `bytes` beside `path` under a temporary name, then renames it into place.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomically_with(path, |out| {
        use std::io::Write;
        out.write_all(bytes).map_err(|e| Error::write(path, e))
    })
}
