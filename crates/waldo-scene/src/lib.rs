//! # waldo-scene
//!
//! The virtual object of thesis Ch. 6 and its files, shared by the simulated glove
//! wearer (which makes demonstrations with ground truth) and the tracker (which infers
//! the object motion from them). The files are described in docs/formats.md.
//!
//! - [`Surface`]: an object surface in its own frame — signed distance, closest point,
//!   outward normal and principal curvatures with directions — implemented by
//!   [`Sphere`], [`Ellipsoid`], [`Cylinder`] (flat caps, exact distance) and
//!   [`RoundedBox`], and by the enum [`Shape`] that a scene holds.
//! - [`Scene`]: the `waldo-scene/1` JSON (object, initial pose, fingertip radius r,
//!   friction μ, stiffness k, optional initial `contacts`).
//! - [`Trajectory`]: the object trajectory CSV (time, pose, contact flags per finger).
//!
//! Units mm, rad, s; a pose is an `Isometry3<f64>` mapping object coordinates into the
//! hand's base frame.
//!
//! ```
//! use nalgebra::Point3;
//! use waldo_scene::{Shape, Sphere, Surface};
//! let ball = Shape::Sphere(Sphere { radius: 25.0 });
//! let at = ball.closest(&Point3::new(0.0, 0.0, 40.0));
//! assert_eq!(at.distance, 15.0);
//! assert_eq!(ball.curvature(&at).k, [0.04, 0.04]);
//! ```

pub mod error;
pub mod errors;
pub mod quaternion;
pub mod scene;
pub mod shape;
pub mod trajectory;
pub mod truth;

pub use error::SceneError;
pub use errors::{compare, TrajectoryErrors};
pub use quaternion::{unit_quaternion, QuaternionError};
pub use scene::{Scene, MAX_LENGTH_MM, MAX_POSITION_MM, MAX_STIFFNESS, MIN_LENGTH_MM, SCENE_FORMAT};
pub use shape::{tangent_basis, Curvature, Cylinder, Ellipsoid, RoundedBox, Shape, Sphere, Surface, SurfacePoint};
pub use trajectory::{Trajectory, TrajectoryRow, TRAJECTORY_COLUMNS};
