//! # waldo-explore
//!
//! A two-fingered planar hand with a passive palm explores an object it knows only
//! approximately (thesis Ch. 3): it turns the object between its fingers, holds it against
//! the palm with one finger while the other rolls and slides over it, and so measures the
//! whole outline and finds ridges on it, from its encoders and force sensors alone.
//!
//! - [`shape`]: the object file (`waldo-shape2d/1`) and its outline on parry2d;
//! - [`world`]: the quasi-static simulation with friction (the truth);
//! - [`sensors`]: encoders, force sensors, noise and control error;
//! - [`stability`]: Nakamura's two-contact stability test;
//! - [`rolling`]: rolling kinematics of a round fingertip;
//! - [`estimate`]: surface normal, curvature and outline from the sensors, relocation;
//! - [`ridge`]: ridge detection;
//! - [`phases`]: the three-phase procedure and its transitions, and the slip states;
//! - [`run`]: one run, its report and its score.
//!
//! The hand is `waldo-robot`'s `explorer` description.

pub mod estimate;
pub mod phases;
pub mod ridge;
pub mod rolling;
pub mod run;
pub mod sensors;
pub mod shape;
pub mod stability;
pub mod world;

pub use phases::{Event, Mode};
pub use run::{explore, explore_with, score, true_coverage, PhaseRow, Report, RunOptions, Stage, StepView};
pub use shape::ShapeSpec;

/// Errors of object files.
#[derive(Debug, thiserror::Error)]
pub enum ExploreError {
    #[error(transparent)]
    File(#[from] waldo_io::FileError),
}
