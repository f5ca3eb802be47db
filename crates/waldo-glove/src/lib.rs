//! # waldo-glove
//!
//! Sources of glove records behind one trait, and the simulated glove wearer that stands
//! in for a person until a real CyberGlove is attached (thesis Sec. 5.1.1, 6.1; the file
//! formats, glove CSV, profile, scene, trajectory and truth CSV, are in this
//! repository's `docs/formats.md`, the hand's frames and sensor model in its
//! `docs/hand.md`).
//!
//! - [`GloveSource`]: a stream of timestamped 22-sensor [`TimedRecord`]s, blocking like a
//!   serial read, with recoverable errors for dropped and corrupt records
//!   ([`SourceError`]). [`ReplaySource`] replays a glove CSV file at its recorded timing
//!   or as fast as possible; [`SimulatedSource`] streams the simulated wearer;
//!   [`record_to_csv`] records any source, byte-exact on replay.
//! - [`wearer`]: the simulated person: a true [`waldo_hand::HandProfile`] drawn within
//!   the thesis's biological ranges, and the glove's sensor model (noise, quantisation at
//!   0.2°–0.85°, the thumb's cross-coupled sensors, a saturating TR sensor, soft
//!   fingertips; for the realistic wearer also abduction–flexion coupling and a
//!   non-linearity per sensor) — [`Wearer`], [`Imperfections`].
//! - [`glove`]: the glove over a session, the effects that need time: hysteresis,
//!   drift, re-seating between sessions, tremor — [`GloveSession`].
//! - [`flat`]: the flat hand, the quick pose a session starts with for a re-zero.
//! - [`hand`]: what the pinches and the demonstrations share about the wearer's hand:
//!   the thumb's joint ranges, the hand's common length factor, postures as its sensor
//!   model reproduces them.
//! - [`pinch`]: calibration pinches (thumb against index, middle, ring, 80 poses each) and
//!   separation tests (rods of 12.5–64 mm), with their truth.
//! - [`demo`]: manipulation demonstrations of a real object held by the fingertips: the
//!   thesis's 50 mm sphere (Sec. 6.4.2), a pencil rolled between thumb and index, a
//!   regrasp and a slide. The true fingertips roll on the object without slipping,
//!   integrated with fine steps; the measured fingertips press into it by a balanced grip
//!   squeeze; the object's true trajectory is written as a truth CSV (the shared
//!   `waldo-scene` trajectory, with the true fingertip points as further columns).
//! - [`set`]: a complete data set in a folder (`waldo simulate`).
//!
//! Inside the demonstrations, each module a step above those it uses:
//!
//! - `digit` (a digit's free coordinates q), `grip` (the balanced squeeze), `spin` (the
//!   spin a two-digit hold cannot drive) and [`hand`] use no other module of the crate;
//! - `script`: the script types and a script's contact points on the scene's sphere or
//!   cylinder (distances and normals are `waldo_scene`'s posed queries), over `grip`;
//! - `scripts`: the four scripts, over `script`;
//! - `rolling`: the true fingertips' rolling integrator, over `digit`;
//! - `grasp`: the wearer's grasp placed on the object, over `script`, `rolling`, `grip`,
//!   `hand`, `digit`;
//! - `playback`: a script played from a grasp in named stages, over all of the above;
//! - [`demo`]: the named demonstrations, over `playback` and `scripts`.
//!
//! ```no_run
//! use waldo_glove::set::{write_set, SetOptions};
//! let summary = write_set(std::path::Path::new("sim"), &SetOptions::new(7, false)).unwrap();
//! println!("truth closes the pinches to {:.2} mm RMS", summary.calibration_truth_rms_mm);
//! ```
//!
//! Units: mm and rad; poses in the hand's base frame (x along the index metacarpal, y out
//! of the palm, z toward the thumb).

pub mod demo;
pub mod error;
pub mod flat;
pub mod glove;
pub mod hand;
pub mod pinch;
pub mod set;
pub mod simulated;
pub mod source;
pub mod true_hand;
pub mod wearer;

pub(crate) mod digit;
pub(crate) mod grasp;
pub(crate) mod grip;
pub(crate) mod playback;
pub(crate) mod rolling;
pub(crate) mod script;
pub(crate) mod scripts;
pub(crate) mod spin;

pub use demo::{Demo, DemoOptions, DemoReport, RollingPath, SqueezeVariation};
pub use error::GloveError;
pub use glove::GloveSession;
pub use simulated::{Motion, Posture, SimulatedSource};
pub use source::{record, record_to_csv, GloveSource, Pacing, RecordSummary, ReplaySource, SourceError, TimedRecord};
pub use true_hand::{HandDraw, HandQuirks, TrueHand};
pub use waldo_scene::{Scene, SceneError, Shape, Trajectory, TrajectoryRow};
pub use wearer::{draw_true_profile, GloveDraw, Imperfections, ProfileDraw, SensorModel, Wearer};
