//! Writing so that no reader ever sees half of a file and a failed command leaves nothing
//! behind: a file's bytes go to a temporary file in the same folder, renamed over the
//! target ([`write_atomic`]); a folder of files is written into a temporary folder beside
//! the target and moved into it only when the whole command has succeeded
//! ([`StagedDir`]).

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::FileError;

/// Write `bytes` to `path` atomically: a temporary file in the same folder, synced, then
/// renamed over `path`. The file keeps the permissions of the file it replaces (an
/// ordinary 0644 for a new one, not the temporary file's private 0600).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    // The error names the file asked for, never the temporary one beside it.
    let io = |source: std::io::Error| FileError::Io { path: path.to_path_buf(), source: plain(source) };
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

/// A folder of output written all or nothing: a command writes its files into
/// [`path`](Self::path), a temporary folder beside the target (on the same file system),
/// and [`commit`](Self::commit) moves them into the target (created if missing; files of
/// the same names replaced, others left alone). Dropped without a commit, the temporary
/// folder and everything in it is removed, and the target is as it was.
#[derive(Debug)]
pub struct StagedDir {
    target: PathBuf,
    temp: tempfile::TempDir,
}

impl StagedDir {
    /// Stage output for the folder `target`. Nothing is created at `target` (nor at its
    /// missing parents) until the commit.
    pub fn new(target: &Path) -> Result<Self, FileError> {
        if target.exists() && !target.is_dir() {
            return Err(FileError::io(target, std::io::Error::new(std::io::ErrorKind::AlreadyExists, "not a folder")));
        }
        // The nearest folder that exists, so that the commit is a rename on one file system;
        // a file in the way of the folder is found now, before any work.
        let mut base = target.parent().unwrap_or(Path::new("."));
        while !base.as_os_str().is_empty() && !base.exists() {
            base = base.parent().unwrap_or(Path::new(""));
        }
        if !base.as_os_str().is_empty() && !base.is_dir() {
            let why = format!("{} is a file, not a folder", base.display());
            return Err(FileError::io(target, std::io::Error::new(std::io::ErrorKind::NotADirectory, why)));
        }
        let base = if base.as_os_str().is_empty() { Path::new(".") } else { base };
        let temp = tempfile::Builder::new()
            .prefix(".waldo-staged-")
            .tempdir_in(base)
            .map_err(|e| FileError::io(target, plain(e)))?;
        Ok(StagedDir { target: target.to_path_buf(), temp })
    }

    /// Where to write the files.
    pub fn path(&self) -> &Path {
        self.temp.path()
    }

    /// The target folder.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Where a path under [`path`](Self::path) lands after the commit.
    pub fn final_path(&self, staged: &Path) -> PathBuf {
        match staged.strip_prefix(self.temp.path()) {
            Ok(rel) => self.target.join(rel),
            Err(_) => staged.to_path_buf(),
        }
    }

    /// Move every staged file into the target, sub-folders included; the files moved, at
    /// their new paths.
    pub fn commit(self) -> Result<Vec<PathBuf>, FileError> {
        let mut moved = Vec::new();
        move_tree(self.temp.path(), &self.target, &mut moved)?;
        Ok(moved)
    }
}

fn move_tree(from: &Path, to: &Path, moved: &mut Vec<PathBuf>) -> Result<(), FileError> {
    std::fs::create_dir_all(to).map_err(|e| FileError::io(to, e))?;
    let mut entries = Vec::new();
    for entry in std::fs::read_dir(from).map_err(|e| FileError::io(from, e))? {
        entries.push(entry.map_err(|e| FileError::io(from, e))?.path());
    }
    entries.sort();
    for src in entries {
        let dst = to.join(src.file_name().unwrap_or_default());
        if src.is_dir() {
            move_tree(&src, &dst, moved)?;
        } else {
            std::fs::rename(&src, &dst).map_err(|e| FileError::io(&dst, e))?;
            moved.push(dst);
        }
    }
    Ok(())
}

/// The operating system's error alone, without the temporary file's path that the
/// `tempfile` crate appends to its messages (`… at path "/dir/.tmpXXXX"`).
fn plain(e: std::io::Error) -> std::io::Error {
    if e.raw_os_error().is_some() {
        return e;
    }
    let text = e.to_string();
    match text.split_once(" at path ") {
        Some((cause, _)) => std::io::Error::new(e.kind(), cause.to_string()),
        None => e,
    }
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
    fn a_staged_folder_appears_whole_or_not_at_all() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("new/out");
        // Dropped: nothing is left, not even the missing parent.
        {
            let s = StagedDir::new(&target).unwrap();
            write_atomic(&s.path().join("a.csv"), b"a").unwrap();
        }
        assert!(!dir.path().join("new").exists());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
        // Committed: the files land, sub-folders too, and a file already there is replaced.
        std::fs::create_dir_all(&target).unwrap();
        std::fs::write(target.join("keep.txt"), "k").unwrap();
        std::fs::write(target.join("a.csv"), "old").unwrap();
        let s = StagedDir::new(&target).unwrap();
        write_atomic(&s.path().join("a.csv"), b"a").unwrap();
        std::fs::create_dir(s.path().join("plots")).unwrap();
        write_atomic(&s.path().join("plots/p.svg"), b"p").unwrap();
        assert_eq!(s.final_path(&s.path().join("plots/p.svg")), target.join("plots/p.svg"));
        let moved = s.commit().unwrap();
        assert_eq!(moved, vec![target.join("a.csv"), target.join("plots/p.svg")]);
        assert_eq!(std::fs::read(target.join("a.csv")).unwrap(), b"a");
        assert_eq!(std::fs::read(target.join("keep.txt")).unwrap(), b"k");
        assert_eq!(std::fs::read_dir(dir.path().join("new")).unwrap().count(), 1, "no staging folder is left");
        // A file where the folder should be is refused before anything is written.
        std::fs::write(dir.path().join("f"), "x").unwrap();
        assert!(StagedDir::new(&dir.path().join("f")).is_err());
    }

    #[test]
    fn a_missing_folder_names_the_file() {
        let e = write_atomic(Path::new("/no/such/folder/a.json"), b"x").unwrap_err();
        assert_eq!(e.path(), Path::new("/no/such/folder/a.json"));
        let msg = crate::one_line(&e);
        assert!(msg.starts_with("/no/such/folder/a.json: ") && !msg.contains(".tmp"), "{msg}");
        assert_eq!(msg.matches("os error").count(), 1, "{msg}");
    }
}
