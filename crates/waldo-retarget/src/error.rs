//! The retargeting crate's errors: one line each, naming the file and the line, column or
//! key the fault is in.

use std::path::PathBuf;

/// Why retargeting cannot run.
#[derive(Debug, thiserror::Error)]
pub enum RetargetError {
    #[error(transparent)]
    File(#[from] waldo_io::FileError),
    #[error(transparent)]
    Robot(#[from] waldo_robot::RobotError),
    #[error(transparent)]
    Hand(#[from] waldo_hand::HandError),
    /// Malformed YAML.
    #[error("{}: {msg}", path.display())]
    Yaml { path: PathBuf, msg: String },
    /// A config that does not fit its robot: `key` names the config's key.
    #[error("{}: `retargeting.{key}`: {msg}", path.display())]
    Config { path: PathBuf, key: String, msg: String },
}
