//! # waldo-track
//!
//! Tracking human manipulation of a virtual object (thesis Ch. 6): from the glove's
//! records to the object motion the person intended, keeping the object rigid, the
//! contacts rolling or sliding, and fingers free to let go and grasp again.
//!
//! - The **commanded hand** is the glove's measurement through the calibrated hand
//!   model (filtered: [`TipFilter`]); the **virtual hand** is the model that touches the
//!   object ([`hand`]: cylisphere fingers, postures by inverse kinematics).
//! - [`step`](fn@step) runs the integrated algorithm of Sec. 6.3.5 as named stages over
//!   ([`TrackModel`], [`TrackState`]): [`commanded_hand`], [`solve_pose`] (A),
//!   [`update_contacts`] (B), [`slide`](fn@slide) (C), the re-solve on a grasp change
//!   (D), [`roll`](fn@roll) (E), [`finish`](fn@finish) (F); [`TrackState::record`]
//!   publishes the result. The files are laid out as MuJoCo's engine is: the immutable
//!   [`model`], the [`state`] allocated once, the step and its stage table (each stage's
//!   in ⇒ out, thesis section and file) in [`step`](mod@step), and one file per stage:
//!   [`commanded`], [`initial`], [`pose`], [`contacts`], [`slide`](mod@slide),
//!   [`roll`](mod@roll), [`finish`](mod@finish).
//! - [`pose`]: the quasi-static equilibrium of Eq. 6-1, 6-2 (closed form and the
//!   thesis's iteration); [`roll`](mod@roll): the rolling search of Eq. 6-5..6-14.
//! - The virtual fingertips may belong to another hand: [`TrackModel::with_tip_frames`]
//!   takes their orientations from a [`TipFrames`] (a robot hand's kinematics), and
//!   [`step_commanded`] takes its commanded tips, so that a robot program runs against
//!   the very object model that tracked the demonstration (Ch. 7).
//! - [`dynamic`]: the force-based virtual object (f = ma) that the thesis argues
//!   against, for comparison, with a hand-written integrator; `dynamic_rapier` (feature
//!   `rapier`, off by default): the same comparison on the rapier3d-f64 physics engine,
//!   the fingertips kinematic balls and contacts and friction the engine's (the three
//!   models measured side by side in `docs/dynamic.md`);
//!   errors against a true trajectory are `waldo_scene::compare`;
//!   `synth` (feature `synth`, off by default; the crate's own tests, benchmark and
//!   example enable it): synthetic demonstrations with ground truth for tests and
//!   benchmarks.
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
//!
//! ## Choices where the thesis is silent
//!
//! - The pose solve is the closed-form minimum of the spring energy (Kabsch), the same
//!   zero-force, zero-moment fixed point as the thesis's iteration (tested against it);
//!   one contact translates, two (or collinear) turn by the shortest arc, so nothing
//!   turns about their line; the push-only rule is an active set re-evaluated at the
//!   solved pose: a finger pushes while its commanded fingertip point is nearer than r
//!   to the surface (its commanded cap overlaps the object).
//! - Sliding uses the tangential force k‖Δ‖ sin ψ (Eq. 6-4 prints cos ψ, the normal
//!   part) and moves the finger to where its commanded tip projects onto the offset
//!   surface (ψ = 0).
//! - Rolling solves the thesis's fixed point with a quasi-Newton iteration in the
//!   fingertip centre's displacement ([`roll`](mod@roll)), which converges also for
//!   objects thinner than the fingertip; (A, E) run twice per record by default
//!   (`roll_passes`; 1 is the thesis's order).
//! - The first record: the object at the scene's pose, the fingers the scene lists (or
//!   whose commanded tips are within r) in contact, placed so that the scene's pose is
//!   their equilibrium (minimum-norm correction of the projections).
//! - The commanded hand is filtered ([`TipFilter`], default Brown's zero-lag double
//!   exponential smoothing, τ = 50 ms; contact is decided on the unfiltered record), and
//!   the first record's unbalanced spring displacements are subtracted from every
//!   record (`compensate_offsets`, default on; zero for a consistent first record); a
//!   finger the scene lists whose commanded tip misses the pick-up distance r (by up to
//!   2r) is taken to press like the others, and its offset brings it in.
//! - A whole recording whose hand holds still over its first 0.2 s starts (grasp,
//!   offsets, filter) from the mean of those records, not from one noisy record
//!   (`start_window_s`, [`run::start_record`]); a start that moves, or a noise-free
//!   one, starts from its first record.
//!
//! ## Measured (tests in this crate; `examples/step_cpu.rs`)
//!
//! | case | centre RMS | rotation RMS |
//! |---|---|---|
//! | 50 mm sphere, 3 fingers, noise-free, true profile, raw / filtered | 0.003 / 0.057 mm | 0.0002 / 0.0016 rad |
//! | the same, the thesis's single (A, E) pass | 0.015 mm | 0.0011 rad |
//! | 8 mm pencil rolled ±0.8 rad, noise-free, 1 / 2 / 3 passes | 0.028 / 0.002 / 0.002 mm | 0.016 / 0.002 / 0.002 rad |
//! | sphere, 0.5° joint noise, raw / filtered | 0.86 / 0.63 mm | 0.040 / 0.028 rad |
//!
//! One step (two passes) costs about 28 µs of CPU with 3 fingers in contact and 29 µs
//! with 4 (3 passes: 39 / 40 µs); `benches/step.rs` measures wall time.

pub mod commanded;
pub mod contacts;
pub mod dynamic;
#[cfg(feature = "rapier")]
pub mod dynamic_rapier;
pub mod error;
pub mod filter;
pub mod finish;
pub mod hand;
pub mod initial;
pub mod model;
pub mod pose;
pub mod roll;
pub mod run;
pub mod slide;
pub mod state;
pub mod step;
#[cfg(feature = "synth")]
pub mod synth;

pub use commanded::commanded_hand;
pub use contacts::update_contacts;
pub use error::TrackError;
pub use filter::{FilterState, TipFilter};
pub use finish::finish;
pub use model::{SlideTo, ThumbReference, TipFrames, TrackModel, TrackOptions};
pub use pose::solve_pose;
pub use roll::roll;
pub use slide::slide;
pub use state::{FingerState, StepRecord, TrackState, TrackStats};
pub use step::{begin_step, step, step_commanded};
