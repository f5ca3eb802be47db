//! The errors of robot descriptions, URDF files and robot kinematics. Every message is one
//! line naming the file and the element or field it is about.

/// Errors of robot descriptions and kinematics.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    /// A description file could not be read or parsed, or a field is wrong (named).
    #[error(transparent)]
    File(#[from] waldo_io::FileError),
    /// A URDF file that waldo cannot use: `element` names the `<link>` or `<joint>` (or the
    /// XML position) the fault is in.
    #[error("{}: {element}: {msg}", path.display())]
    Urdf { path: std::path::PathBuf, element: String, msg: String },
    #[error("robot finger `{finger}`: the tip target ({x:.2}, {y:.2}) mm is unreachable: {why}")]
    Unreachable { finger: String, x: f64, y: f64, why: String },
}
