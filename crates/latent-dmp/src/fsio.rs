//! Atomic file writes: a file is either its previous version or the complete new one.
//!
//! [`write_atomic_with`] writes into a fresh temporary file in the *same directory* as the
//! target (so the final rename never crosses a file system), flushes it, `fsync`s it, and
//! renames it over the target; on Unix the directory is then `fsync`ed as well so the rename
//! itself is durable. If the writer fails (or panics) the temporary file is removed and the
//! target is left untouched. Readers therefore never observe a half-written report or figure.
//!
//! Temporary files are named `.<file name>.tmp-<pid>-<counter>` and created with
//! `create_new`, so concurrent writers of the same target do not share a temporary file; the
//! last rename wins.
//!
//! # References
//!
//! - POSIX `rename(2)`: "If newpath already exists, it will be atomically replaced".
//! - T. Ts'o, "Don't fear the fsync!" (2009): write, `fsync`, rename, `fsync` the directory.

use std::ffi::OsString;
use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Process-wide counter making temporary names unique within one process.
static COUNTER: AtomicU64 = AtomicU64::new(0);

/// Writes `bytes` to `path` atomically (see the [module docs](self)).
///
/// # Errors
/// Any I/O error of creating, writing, syncing or renaming; the error message names the path.
///
/// # Example
/// ```
/// let dir = tempfile::tempdir()?;
/// let path = dir.path().join("hello.txt");
/// latent_dmp::fsio::write_atomic(&path, b"hello")?;
/// assert_eq!(std::fs::read(&path)?, b"hello");
/// # Ok::<(), std::io::Error>(())
/// ```
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_atomic_with(path, |w| w.write_all(bytes))
}

/// Writes `path` atomically with a writer closure.
///
/// `write` receives a buffered writer onto the temporary file. When it returns `Ok`, the data
/// is flushed, synced and renamed over `path`; when it returns `Err` (or panics), the temporary
/// file is deleted, `path` keeps its previous content, and the closure's error is returned.
///
/// # Errors
/// The closure's error, or an I/O error (converted with `From<io::Error>`) of the file
/// operations.
///
/// # Example
/// ```
/// use std::io::Write;
/// let dir = tempfile::tempdir()?;
/// let path = dir.path().join("numbers.txt");
/// latent_dmp::fsio::write_atomic_with(&path, |w| {
///     for i in 0..3 {
///         writeln!(w, "{i}")?;
///     }
///     Ok::<(), std::io::Error>(())
/// })?;
/// assert_eq!(std::fs::read_to_string(&path)?, "0\n1\n2\n");
/// # Ok::<(), std::io::Error>(())
/// ```
pub fn write_atomic_with<F, E>(path: &Path, write: F) -> Result<(), E>
where
    F: FnOnce(&mut BufWriter<File>) -> Result<(), E>,
    E: From<io::Error>,
{
    let (tmp_path, file) = create_temp(path)?;
    let guard = TempGuard {
        path: Some(tmp_path.clone()),
    };
    let mut writer = BufWriter::new(file);
    write(&mut writer)?;
    let file = writer
        .into_inner()
        .map_err(|e| with_path(e.into_error(), path))?;
    file.sync_all().map_err(|e| with_path(e, path))?;
    drop(file);
    fs::rename(&tmp_path, path).map_err(|e| with_path(e, path))?;
    guard.disarm();
    sync_parent(path);
    Ok(())
}

/// Lists the temporary files [`write_atomic_with`] would leave behind for `path` if the
/// process were killed mid-write (used to check and clean a directory).
///
/// # Errors
/// I/O errors of reading the directory.
///
/// # Example
/// ```
/// let dir = tempfile::tempdir()?;
/// let path = dir.path().join("a.txt");
/// latent_dmp::fsio::write_atomic(&path, b"a")?;
/// assert!(latent_dmp::fsio::leftover_temp_files(&path)?.is_empty());
/// # Ok::<(), std::io::Error>(())
/// ```
pub fn leftover_temp_files(path: &Path) -> io::Result<Vec<PathBuf>> {
    let dir = parent_dir(path);
    let prefix = temp_prefix(path);
    let mut found = Vec::new();
    for entry in fs::read_dir(dir)? {
        let entry = entry?;
        if entry.file_name().to_string_lossy().starts_with(&prefix) {
            found.push(entry.path());
        }
    }
    found.sort();
    Ok(found)
}

/// Removes the temporary file on drop unless disarmed.
struct TempGuard {
    path: Option<PathBuf>,
}

impl TempGuard {
    fn disarm(mut self) {
        self.path = None;
    }
}

impl Drop for TempGuard {
    fn drop(&mut self) {
        if let Some(p) = self.path.take() {
            // Best effort: the file may already be gone.
            let _ = fs::remove_file(p);
        }
    }
}

fn parent_dir(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

fn temp_prefix(path: &Path) -> String {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    format!(".{name}.tmp-")
}

fn create_temp(path: &Path) -> io::Result<(PathBuf, File)> {
    if path.file_name().is_none() {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("{}: not a file path", path.display()),
        ));
    }
    let dir = parent_dir(path);
    let prefix = temp_prefix(path);
    let pid = std::process::id();
    loop {
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let mut name = OsString::from(&prefix);
        name.push(format!("{pid}-{n}"));
        let tmp = dir.join(name);
        match OpenOptions::new().write(true).create_new(true).open(&tmp) {
            Ok(f) => return Ok((tmp, f)),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(with_path(e, &tmp)),
        }
    }
}

fn with_path(e: io::Error, path: &Path) -> io::Error {
    io::Error::new(e.kind(), format!("{}: {e}", path.display()))
}

/// Makes the rename durable by syncing the directory entry (Unix only; best effort).
fn sync_parent(path: &Path) {
    #[cfg(unix)]
    if let Ok(d) = File::open(parent_dir(path)) {
        let _ = d.sync_all();
    }
    #[cfg(not(unix))]
    let _ = path;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replaces_existing_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.txt");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two two").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"two two");
        assert!(leftover_temp_files(&p).unwrap().is_empty());
    }

    #[test]
    fn rejects_directory_like_path() {
        let e = write_atomic(Path::new("/"), b"x").unwrap_err();
        assert!(e.to_string().contains("not a file path"), "{e}");
    }

    #[test]
    fn missing_directory_is_an_error_naming_the_path() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("no/such/dir/x.txt");
        let e = write_atomic(&p, b"x").unwrap_err();
        assert!(e.to_string().contains("no/such/dir"), "{e}");
    }
}
