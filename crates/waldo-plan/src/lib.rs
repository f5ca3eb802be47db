//! # waldo-plan
//!
//! From a demonstrated object motion to a robot hand program (thesis Ch. 7, Sec. 7.2), and
//! the simulated execution of that program.
//!
//! - [`program`]: the `waldo-program/1` file: joint trajectory and grasp/release events,
//!   validated on reading (finite, monotone time, within the robot's joint limits).

pub mod program;

pub use program::{Event, EventKind, Program, ProgramError, Sample, PROGRAM_FORMAT};
