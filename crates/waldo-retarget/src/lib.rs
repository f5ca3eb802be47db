//! # waldo-retarget
//!
//! Human hand motion onto any robot hand described by URDF, with the configs of
//! dex-retargeting (the most used open tool for this) read as they are.
//!
//! - [`config`]: a retargeting config (`vector`, `position` or `DexPilot`), and waldo's
//!   one addition to it, `link_points` (a point of a link to stand for the link, e.g. a
//!   fingertip's pad);
//! - [`human`]: MediaPipe's 21 hand landmarks per frame, from CSV;
//! - [`objective`]: the objective of a frame as dex-retargeting defines it, its gradient
//!   and a Gauss–Newton Hessian on the analytic Jacobians of `waldo-robot`;
//! - [`solver`]: a projected Newton method inside the joint limits, warm-started from the
//!   last frame;
//! - [`retargeter`]: the sequence: targets, solve, low-pass filter;
//! - [`run`]: a whole sequence, every joint in the URDF's units, checked in its limits.
//!
//! Every output lies inside the robot's URDF limits exactly, and every mimic joint on its
//! master; a frame allocates nothing.

pub mod config;
pub mod error;
pub mod human;
pub mod objective;
pub mod retargeter;
pub mod run;
pub mod solver;

pub use config::{Kind, RetargetConfig};
pub use error::RetargetError;
pub use human::{glove_landmarks, parse_landmarks, read_landmarks, HumanFrame, LANDMARKS};
pub use retargeter::Retargeter;
pub use run::{retarget_frames, retarget_frames_into, LimitViolations, RetargetRun};
pub use solver::{SolveOptions, SolveReport};
