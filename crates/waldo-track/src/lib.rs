//! # waldo-track
//!
//! Tracking human manipulation of a virtual object (thesis Ch. 6): from the glove's
//! records to the object motion the person intended, keeping the object rigid, the
//! contacts rolling or sliding, and fingers free to let go and grasp again.
//!
//! - The **commanded hand** is the glove's measurement through the calibrated hand
//!   model (filtered: [`TipFilter`]); the **virtual hand** is the model that touches the
//!   object ([`hand`]: cylisphere fingers, postures by inverse kinematics).
//! - [`step`] runs the integrated algorithm of Sec. 6.3.5 as named stages over
//!   ([`TrackModel`], [`TrackState`]): [`commanded_hand`], [`solve_pose`] (A),
//!   [`update_contacts`] (B), [`slide`] (C), the re-solve on a grasp change (D),
//!   [`roll`] (E), [`finish`] (F); [`TrackState::record`] publishes the result.
//! - [`pose`]: the quasi-static equilibrium of Eq. 6-1, 6-2 (closed form and the
//!   thesis's iteration); [`roll`](mod@roll): the rolling search of Eq. 6-5..6-14.
//! - [`dynamic`]: the force-based virtual object (f = ma) that the thesis argues
//!   against, for comparison; [`metrics`]: errors against a true trajectory;
//!   [`synth`]: synthetic demonstrations with ground truth for tests and benchmarks.
//!
//! ```no_run
//! use waldo_track::{step, TrackModel, TrackOptions, TrackState};
//! # fn demo(scene: waldo_scene::Scene, records: &[waldo_hand::GloveRecord]) {
//! let model = TrackModel::new(scene, waldo_hand::HandProfile::default(), TrackOptions::default());
//! let mut state = TrackState::new(&model);
//! for r in records {
//!     step(&model, &mut state, r, 0.01).unwrap();
//!     let published = state.record(); // pose, contacts, forces, virtual tips
//! #   let _ = published;
//! }
//! # }
//! ```
//!
//! Units mm, rad, s; poses are `Isometry3<f64>` from the object frame into the hand's
//! base frame.


// NaN-aware comparisons (`!(x > 0.0)` is true for NaN) are deliberate at every input
// check; per-finger loops index several fixed-size arrays in step.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

pub mod dynamic;
pub mod error;
pub mod filter;
pub mod hand;
pub mod metrics;
pub mod pose;
pub mod roll;
pub mod run;
pub mod synth;
pub mod tracker;

pub use error::TrackError;
pub use filter::{FilterState, TipFilter};
pub use tracker::{
    begin_step, commanded_hand, finish, roll, slide, solve_pose, step, step_commanded, update_contacts, FingerState, StepRecord, TrackModel,
    ThumbReference, TrackOptions, TrackState, TrackStats,
};
