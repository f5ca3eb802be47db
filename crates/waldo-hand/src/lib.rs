//! # waldo-hand
//!
//! The kinematic model of the human hand for a 22-sensor CyberGlove (thesis Ch. 4.1, 4.3
//! and Appendix A; described in `docs/hand.md`).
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
//! - [`jacobian`]: the analytic Jacobians of each tip: of the tip point in the joints
//!   ([`thumb_joint_jacobian`], [`finger_joint_jacobian`]) and in the bone lengths
//!   ([`length_jacobian`]), of the tip frame's angular velocity
//!   ([`thumb_angular_jacobian`], [`finger_angular_jacobian`]), and through the sensor
//!   model to every profile parameter ([`tip_param_jacobian`]).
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
//! use waldo_hand::{
//!     finger_angular_jacobian, finger_ik, finger_joint_jacobian, forward_kinematics, Finger, FingerJoints,
//!     HandData, HandJoints, HandModel, HandProfile,
//! };
//! let model = HandModel::new(HandProfile::default()); // built once
//! let mut data = HandData::new(); // reused from pose to pose
//! forward_kinematics(&model, &mut data, &HandJoints::default());
//! let tip = data.tip(Finger::Index);
//! assert!((tip.x - (88.0 + 43.5 + 24.7 + 19.7)).abs() < 1e-12);
//!
//! // The straight index: MPJ moves the tip toward the palm (+y), about the base z axis.
//! let jp = finger_joint_jacobian(&model, &data, Finger::Index);
//! let jw = finger_angular_jacobian(&model, &data, Finger::Index);
//! assert!((jp[(1, 1)] - (43.5 + 24.7 + 19.7)).abs() < 1e-12);
//! assert_eq!(jw.column(1), nalgebra::Vector3::z());
//!
//! // And back: the posture (DIJ = 2/3 PIJ) that puts a flexed index's tip where it is.
//! let mut joints = HandJoints::default();
//! joints.fingers[0] = FingerJoints { abd: 0.1, mpj: 0.5, pij: 0.6, dij: 0.4 };
//! forward_kinematics(&model, &mut data, &joints);
//! let target = data.tip(Finger::Index);
//! joints.fingers[0] = finger_ik(&model, Finger::Index, &target, 0.0).unwrap().joints;
//! forward_kinematics(&model, &mut data, &joints);
//! assert!((data.tip(Finger::Index) - target).norm() < 1e-9);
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
pub use ik::{
    finger_ik, finger_ik_ratio, thumb_ik, thumb_ik_with, FingerIk, FingerLimits, IkError, ThumbIk, ThumbIkOptions,
};
pub use io::{GloveCsvReader, GloveRecording, GloveRow, PROFILE_FORMAT};
pub use jacobian::{
    finger_angular_jacobian, finger_joint_jacobian, length_jacobian, thumb_angular_jacobian, thumb_joint_jacobian,
    thumb_sensed_jacobian, tip_param_jacobian, ParamColumns,
};
pub use kinematics::{
    finger_forward_kinematics, finger_tip_frame, forward_kinematics, forward_kinematics_record, pair_distances,
    thumb_forward_kinematics,
};
pub use model::HandModel;
pub use profile::{
    GloveCoupling, HandProfile, ParamId, ParamKind, MAX_COUPLING, MAX_PROFILE_ANGLE, MAX_PROFILE_LENGTH_MM,
};
pub use sensors::{
    decouple, joints_from_sensors, recouple, sensor_gains, sensors_from_joints, thumb_mctwist_of, FingerJoints,
    GloveRecord, HandJoints, Sensor, ThumbJoints, COUPLED_SENSORS, MAX_RAW_SENSOR, MAX_SEPARATION_MM, SENSOR_COUNT,
    SENSOR_NAMES,
};
