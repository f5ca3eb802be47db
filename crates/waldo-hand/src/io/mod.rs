//! The hand's files: profiles (`waldo-hand/1` JSON, [`profile_json`]) and glove
//! recordings (CSV, [`glove_csv`]). Reading names the file, line and field of the first
//! problem; writing is atomic. Everything here is re-exported at the crate root.

pub mod glove_csv;
pub mod profile_json;

pub use glove_csv::{GloveCsvReader, GloveRecording, GloveRow};
pub use profile_json::PROFILE_FORMAT;
