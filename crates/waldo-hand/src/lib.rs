//! # waldo-hand
//!
//! The kinematic model of the human hand for a 22-sensor CyberGlove (thesis Ch. 4.1, 4.3
//! and Appendix A; the contract is `spec/hand-model.md`).
//!
//! - [`HandProfile`]: one person's calibrated parameters (`waldo-hand/1` JSON), and the
//!   same parameters as the flat vector p of Appendix B ([`ParamId`]).
//! - [`GloveRecord`] and [`joints_from_sensors`]: the 22 raw sensors and the sensor →
//!   joint model (offsets, gains, the thumb's cross gains, the unsensed MCtwist, the
//!   abduction chain); [`GloveRecording`] reads and writes glove CSV files.
//! - [`HandModel`] / [`HandData`]: forward kinematics of every frame of every digit, the
//!   analytic joint and bone-length Jacobians of each tip, and the chain rule through
//!   the sensor model to every profile parameter ([`HandModel::tip_param_jacobian`]).
//! - Inverse kinematics: [`HandModel::finger_ik`] (Sec. 4.3) and
//!   [`HandModel::thumb_ik`] (redundant, resolved nearest a reference posture).
//!
//! Units: mm and rad everywhere. The base frame has x along the index metacarpal, y out
//! of the palm, z toward the thumb side.
//!
//! ```
//! use waldo_hand::{Finger, HandData, HandJoints, HandModel, HandProfile};
//! let model = HandModel::new(HandProfile::default());
//! let mut data = HandData::new();
//! model.forward(&mut data, &HandJoints::default());
//! let tip = data.tip(Finger::Index);
//! assert!((tip.x - (88.0 + 43.5 + 24.7 + 19.7)).abs() < 1e-12);
//! ```

pub mod error;
pub mod finger;
pub mod glove_csv;
pub mod ik;
pub mod kinematics;
pub mod profile;
pub mod sensors;

pub use error::HandError;
pub use finger::Finger;
pub use glove_csv::{GloveCsvReader, GloveRecording, GloveRow};
pub use ik::{FingerIk, FingerLimits, IkError, ThumbIk, ThumbIkOptions};
pub use kinematics::{pair_distances, Frame, HandData, HandModel, ParamColumns};
pub use profile::{HandProfile, ParamId, ParamKind, PROFILE_FORMAT};
pub use sensors::{
    joints_from_sensors, sensors_from_joints, FingerJoints, GloveRecord, HandJoints, Sensor, ThumbJoints, SENSOR_COUNT,
    SENSOR_NAMES,
};
