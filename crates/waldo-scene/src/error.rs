//! The scene crate's errors are file errors: every message is one line and names the
//! file and the field (JSON) or the line and column (CSV) it is about.

/// Errors reading or writing scenes and trajectories.
pub type SceneError = waldo_io::FileError;
