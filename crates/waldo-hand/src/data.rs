//! The data of one evaluation: every frame of every digit, allocated once and reused
//! from pose to pose, so the per-record path allocates nothing.
//!
//! Frames are `IsometryMatrix3` (a rotation matrix and a translation): `data.thumb[k]`
//! maps a point in frame k of the thumb chain into the base frame (the thesis's ⁰D).

use nalgebra::{IsometryMatrix3, Point3};

use crate::finger::Finger;
use crate::sensors::HandJoints;

/// Index of each frame in a thumb chain: TR, ABD, MPJ, IJ, tip (A-2..A-6).
pub mod thumb_frame {
    pub const TR: usize = 0;
    pub const ABD: usize = 1;
    pub const MPJ: usize = 2;
    pub const IJ: usize = 3;
    pub const TIP: usize = 4;
}

/// Index of each frame in a parallel-finger chain: ABD, MPJ, PIJ, DIJ, tip (A-21..A-25).
pub mod finger_frame {
    pub const ABD: usize = 0;
    pub const MPJ: usize = 1;
    pub const PIJ: usize = 2;
    pub const DIJ: usize = 3;
    pub const TIP: usize = 4;
}

/// A kinematic frame: maps child coordinates into the parent (or base) frame.
pub type Frame = IsometryMatrix3<f64>;

/// Per-pose results: joint angles and every frame of every digit.
#[derive(Debug, Clone)]
pub struct HandData {
    /// The joint angles the frames were computed from.
    pub joints: HandJoints,
    /// Thumb frames TR, ABD, MPJ, IJ, tip (see [`thumb_frame`]).
    pub thumb: [Frame; 5],
    /// Parallel finger frames ABD, MPJ, PIJ, DIJ, tip (see [`finger_frame`]), index first.
    pub fingers: [[Frame; 5]; 4],
}

impl Default for HandData {
    fn default() -> Self {
        HandData { joints: HandJoints::default(), thumb: [Frame::identity(); 5], fingers: [[Frame::identity(); 5]; 4] }
    }
}

impl HandData {
    /// A fresh workspace.
    pub fn new() -> Self {
        Self::default()
    }

    /// The fingertip point of one digit in the base frame.
    #[inline]
    pub fn tip(&self, f: Finger) -> Point3<f64> {
        Point3::from(self.tip_frame(f).translation.vector)
    }

    /// The tip frame of one digit (same orientation as its last joint frame).
    #[inline]
    pub fn tip_frame(&self, f: Finger) -> &Frame {
        match f.parallel_index() {
            None => &self.thumb[thumb_frame::TIP],
            Some(k) => &self.fingers[k][finger_frame::TIP],
        }
    }

    /// All five fingertip points, thumb first.
    pub fn tips(&self) -> [Point3<f64>; 5] {
        Finger::ALL.map(|f| self.tip(f))
    }
}
