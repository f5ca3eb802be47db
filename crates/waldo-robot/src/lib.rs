//! # waldo-robot
//!
//! Robot hand models for waldo.
//!
//! - [`tree`], [`urdf`], [`kinematics`]: any robot hand described by a URDF file, as a
//!   kinematic tree with Model and Data apart (as Pinocchio keeps them): [`read_urdf`]
//!   builds an immutable [`TreeModel`] (revolute, continuous, prismatic and fixed joints,
//!   `<mimic>` joints, joint limits); [`forward_kinematics`] fills a reusable
//!   [`TreeData`] with every link frame; [`point_jacobian`] gives the analytic frame
//!   Jacobian (position and orientation) of any point of any link, mimic joints
//!   included.
//! - [`planar`]: the planar hands of the thesis from a small description file
//!   (`waldo-robot/1` JSON): Dexter (Sec. 5.2.2.1) and the exploration hand of Ch. 3,
//!   with their planar kinematics, inverse kinematics and workspace checks.
//!
//! Units inside: mm and rad (a URDF's metres are converted where it is read).
//!
//! ```
//! use waldo_robot::{forward_kinematics, parse_urdf, TreeData};
//! let urdf = r#"<robot name="one">
//!   <link name="palm"/><link name="tip"/>
//!   <joint name="knuckle" type="revolute">
//!     <parent link="palm"/><child link="tip"/>
//!     <origin xyz="0.1 0 0"/><axis xyz="0 0 1"/>
//!     <limit lower="-1.5" upper="1.5"/>
//!   </joint>
//! </robot>"#;
//! let model = parse_urdf(urdf, "one.urdf".as_ref()).unwrap();
//! let mut data = TreeData::new(&model);
//! forward_kinematics(&model, &mut data, &[std::f64::consts::FRAC_PI_2]);
//! let tip = data.link_poses[model.link("tip").unwrap()].translation;
//! assert!((tip.x - 100.0).abs() < 1e-12 && tip.y.abs() < 1e-12);
//! ```

pub mod error;
pub mod kinematics;
pub mod planar;
pub mod tree;
pub mod urdf;

pub use error::RobotError;
pub use kinematics::{forward_kinematics, link_jacobian, point_jacobian};
pub use planar::*;
pub use tree::{Drive, Geometry, Joint, JointKind, Link, Mimic, TreeData, TreeModel, Visual};
pub use urdf::{parse_urdf, parse_urdf_with, read_urdf, FREE_JOINT_NAMES};
