//! Manipulation demonstrations: a real object held by the fingertips, its true
//! trajectory, and the glove's view of the hand that holds it.
//!
//! Each demonstration is a script: the object's motion (a smooth pose function), which
//! fingers touch it where, when a finger slides or lifts off and lands elsewhere, and how
//! hard the person squeezes. Playing it on the wearer's true hand (the private `playback`
//! module) makes it physical: the true fingertips roll on the object without slipping;
//! the measured (commanded) fingertips are the true ones pushed into the object by a
//! balanced grip squeeze; the commanded joints come from their inverse kinematics, and
//! the glove records from the wearer's sensor model.

use waldo_hand::HandModel;

use crate::error::GloveError;
use crate::playback::play;
pub use crate::playback::{Demo, DemoOptions, DemoReport, RollingPath, SqueezeVariation};

/// The names of the scripted demonstrations, in file order.
pub const DEMO_NAMES: [&str; 5] = ["sphere", "pencil", "regrasp", "slide", "brisk"];

/// (a) Sec. 6.4.2: a 50 mm sphere held by thumb, index and middle, rotated about y both
/// ways and translated in x and z, for 30 s.
pub fn sphere(model: &HandModel, opts: &DemoOptions) -> Result<Demo, GloveError> {
    play(&crate::scripts::sphere(), model, opts)
}

/// (b) A pencil (7 mm cylinder) pinched between the thumb's pad and the index's side and
/// rolled about its axis both ways while it moves across the fingertips.
pub fn pencil(model: &HandModel, opts: &DemoOptions) -> Result<Demo, GloveError> {
    play(&crate::scripts::pencil(), model, opts)
}

/// (c) A regrasp: the sphere in thumb, index and middle; the middle lifts off, moves and
/// lands on a new contact while thumb and index hold.
pub fn regrasp(model: &HandModel, opts: &DemoOptions) -> Result<Demo, GloveError> {
    play(&crate::scripts::regrasp(), model, opts)
}

/// (d) A slide: the sphere held still by thumb and index; the middle slides along its
/// surface and back, pushing along its normal.
pub fn slide(model: &HandModel, opts: &DemoOptions) -> Result<Demo, GloveError> {
    play(&crate::scripts::slide(), model, opts)
}

/// (e) The sphere of (a) turned and moved at a person's brisk pace, five times as fast
/// (peak 0.63 rad/s, 25 mm/s), for 12 s.
pub fn brisk(model: &HandModel, opts: &DemoOptions) -> Result<Demo, GloveError> {
    play(&crate::scripts::brisk(), model, opts)
}

/// Every demonstration, in [`DEMO_NAMES`] order.
pub fn all(model: &HandModel, opts: &DemoOptions) -> Result<Vec<Demo>, GloveError> {
    crate::scripts::all().iter().map(|s| play(s, model, opts)).collect()
}

/// Every demonstration, the k-th (in [`DEMO_NAMES`] order) with the options `opts(k)`:
/// e.g. a person's squeeze that differs from one grasp to the next.
pub fn all_with(model: &HandModel, opts: impl Fn(usize) -> DemoOptions) -> Result<Vec<Demo>, GloveError> {
    crate::scripts::all().iter().enumerate().map(|(k, s)| play(s, model, &opts(k))).collect()
}
