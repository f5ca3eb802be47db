//! # waldo-hand
//!
//! The kinematic model of the human hand for a 22-sensor CyberGlove (thesis Ch. 4.1, 4.3
//! and Appendix A; the contract is `spec/hand-model.md`).
//!
//! Laid out as Pinocchio is: an immutable model, the data of one evaluation, and the
//! algorithms as free functions taking both.
//!
//! - [`profile`]: one person's calibrated parameters ([`HandProfile`]: fields, defaults,
//!   validation), and the same parameters as the flat vector p of Appendix B
//!   ([`ParamId`]).
//! - [`sensors`]: the 22 raw sensors ([`GloveRecord`]) and the sensor → joint model
//!   ([`joints_from_sensors`]: offsets, gains, the thumb's cross gains, the unsensed
//!   MCtwist ([`thumb_mctwist_of`]), the abduction chain).
//! - [`model`]: [`HandModel`], built once from a profile, never changed.
//! - [`data`]: [`HandData`], every frame of every digit for one pose, reused.
//! - [`kinematics`]: forward kinematics, [`forward_kinematics`] and
//!   [`forward_kinematics_record`] (A-2..A-10, A-21..A-29).
//! - [`jacobian`]: the analytic joint and bone-length Jacobians of each tip
//!   ([`thumb_joint_jacobian`], [`finger_joint_jacobian`], [`length_jacobian`]), and the
//!   chain rule through the sensor model to every profile parameter
//!   ([`tip_param_jacobian`]).
//! - [`ik`]: inverse kinematics, [`finger_ik`] (Sec. 4.3) and [`thumb_ik`] (redundant,
//!   resolved nearest a reference posture).
//! - [`io`]: the files: profile JSON ([`HandProfile::read`], [`HandProfile::write`]) and
//!   glove CSV ([`GloveRecording`], [`GloveCsvReader`]).
//!
//! Modules depend one way: model ← kinematics ← jacobian ← ik.
//!
//! Units: mm and rad everywhere. The base frame has x along the index metacarpal, y out
//! of the palm, z toward the thumb side.
//!
//! ```
//! use waldo_hand::{forward_kinematics, Finger, HandData, HandJoints, HandModel, HandProfile};
//! let model = HandModel::new(HandProfile::default());
//! let mut data = HandData::new();
//! forward_kinematics(&model, &mut data, &HandJoints::default());
//! let tip = data.tip(Finger::Index);
//! assert!((tip.x - (88.0 + 43.5 + 24.7 + 19.7)).abs() < 1e-12);
//! ```

pub mod data;
pub mod error;
pub mod finger;
pub mod ik;
pub mod io;
pub mod jacobian;
pub mod kinematics;
pub mod model;
pub mod profile;
pub mod sensors;

pub use data::{Frame, HandData};
pub use error::HandError;
pub use finger::Finger;
pub use ik::{finger_ik, thumb_ik, FingerIk, FingerLimits, IkError, ThumbIk, ThumbIkOptions};
pub use io::{GloveCsvReader, GloveRecording, GloveRow, PROFILE_FORMAT};
pub use jacobian::{
    finger_joint_jacobian, length_jacobian, thumb_joint_jacobian, thumb_sensed_jacobian, tip_param_jacobian,
    ParamColumns,
};
pub use kinematics::{
    finger_forward_kinematics, finger_tip_frame, forward_kinematics, forward_kinematics_record, pair_distances,
    thumb_forward_kinematics,
};
pub use model::HandModel;
pub use profile::{HandProfile, ParamId, ParamKind};
pub use sensors::{
    joints_from_sensors, sensors_from_joints, thumb_mctwist_of, FingerJoints, GloveRecord, HandJoints, Sensor,
    ThumbJoints, SENSOR_COUNT, SENSOR_NAMES,
};
