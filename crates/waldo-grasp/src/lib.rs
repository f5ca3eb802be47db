//! # waldo-grasp
//!
//! Grasp analysis (thesis Ch. 7's choice of a robot grasp rests on it): the wrenches that
//! a grasp's contacts can exert on the object, whether they hold it against any
//! disturbance (force closure), and how well (the Ferrari–Canny quality).
//!
//! - [`grasp`]: the model — contacts, friction cones approximated by m edges with the
//!   tangent basis of the grasp file's definition, the torque scale, point contacts with
//!   friction and soft fingers; the primitive wrenches; the grasp matrix and the
//!   hand–object manipulability.
//! - [`hull`]: the distance from the origin of wrench space to the boundary of a convex
//!   set known by its support function, grown from a simplex around the origin (found by
//!   a phase-1 linear program) by expanding its nearest facet until that facet lies on
//!   the set's boundary.
//! - [`quality`]: force closure, `epsilon_l1` (the hull of all primitive wrenches) and
//!   `epsilon_linf` (the Minkowski sum of the contacts' hulls), with the buffers
//!   ([`GraspData`]) that make a computation allocate nothing.
//! - [`file`]: the grasp file, `waldo-grasp/1`.
//!
//! ## Speed
//!
//! `cargo bench -p waldo-grasp` (criterion; four contacts of eight edges, one core of a
//! 2-core machine shared with other builds, load average about 4): `epsilon_l1` takes
//! 26 µs a grasp over a batch of 100 random grasps in force closure (38,000 grasps/s),
//! 17 µs over 100 random grasps closed or not (60,000/s: a grasp that is not ends after
//! the linear program), and 64 µs on the benchmark's precision grasp, a good one whose
//! proof needs some 400 facets; `quality` (both qualities) takes 263 µs over the batch
//! and 1.1 ms on the precision grasp. The project's target, 100,000 grasps/s, is not met:
//! the cost is the polytope that proves the answer (see [`hull`]), about 170 facets made
//! a grasp at some 100 ns each.
//!
//! ```
//! use nalgebra::Vector3;
//! use waldo_grasp::{quality, Contact, Grasp, GraspData};
//! // Three fingers at 120° around a 20 mm disc, pressing toward its centre.
//! let contacts = (0..3)
//!     .map(|k| {
//!         let a = std::f64::consts::TAU * k as f64 / 3.0;
//!         let p = Vector3::new(20.0 * a.cos(), 20.0 * a.sin(), 0.0);
//!         Contact { point: p, normal: -p.normalize() }
//!     })
//!     .collect();
//! let q = quality(&Grasp::new(contacts, 0.5), &mut GraspData::new()).unwrap();
//! assert!(q.force_closure && q.epsilon_l1 > 0.0 && q.epsilon_linf >= q.epsilon_l1);
//! ```

pub mod file;
pub mod grasp;
pub mod hull;
pub mod quality;

pub use file::{read_grasp, GRASP_FORMAT};
pub use grasp::{contact_wrenches, grasp_matrix, manipulability, tangent_basis, Contact, ContactModel, Grasp};
pub use hull::Wrench;
pub use quality::{epsilon_l1, quality, GraspData, NumericalFailure, Quality, FORCE_CLOSURE_TOL};
