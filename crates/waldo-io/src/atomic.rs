//! Writing a file so that no reader ever sees half of it, and a failed command leaves
//! nothing behind: the bytes go to a temporary file in the same folder, which is then
//! renamed over the target.

use std::io::Write;
use std::path::Path;

use crate::error::FileError;

/// Write `bytes` to `path` atomically: a temporary file in the same folder, synced, then
/// renamed over `path`. The file keeps the permissions of the file it replaces (an
/// ordinary 0644 for a new one, not the temporary file's private 0600).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    let io = |source| FileError::Io { path: path.to_path_buf(), source };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut tmp = tempfile::NamedTempFile::new_in(dir).map_err(io)?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(path).map(|m| m.permissions().mode() & 0o777).unwrap_or(0o644);
        tmp.as_file().set_permissions(std::fs::Permissions::from_mode(mode)).map_err(io)?;
    }
    tmp.write_all(bytes).map_err(io)?;
    tmp.as_file().sync_all().map_err(io)?;
    tmp.persist(path).map_err(|e| io(e.error))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replaces_whole_and_leaves_no_temporary_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.json");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_missing_folder_names_the_file() {
        let e = write_atomic(Path::new("/no/such/folder/a.json"), b"x").unwrap_err();
        assert_eq!(e.path(), Path::new("/no/such/folder/a.json"));
    }
}
