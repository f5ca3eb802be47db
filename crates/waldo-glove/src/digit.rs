//! One digit reduced to its free coordinates q: what the rolling integrator and the
//! scripts move. The tip's Jacobians in q are the hand's, by the chain rule
//! (`rolling::tip_motion`).
//!
//! - A parallel finger has q = (ABD, MPJ, PIJ) with DIJ = k PIJ, k the finger's own
//!   ratio (the model's 2/3 of Eq. 4-24 unless the wearer's hand departs from it,
//!   [`crate::true_hand`]).
//! - The thumb has q = (TR, ABD, MPJ, IJ); MCtwist follows TR and ABD through the sensor
//!   model of the profile (`waldo_hand::thumb_mctwist_of`) and the hand's own bend.
//!
//! The joints of q are [`crate::true_hand::TrueHand`]'s.

use nalgebra::{Matrix3x4, Vector3, Vector4};
use waldo_hand::{Finger, FingerJoints, ThumbJoints};

/// Number of free coordinates of a digit.
#[cfg(test)]
pub(crate) fn q_len(f: Finger) -> usize {
    if f == Finger::Thumb {
        4
    } else {
        3
    }
}

/// q of a thumb posture.
pub(crate) fn thumb_q(j: &ThumbJoints) -> Vector4<f64> {
    Vector4::new(j.tr, j.abd, j.mpj, j.ij)
}

/// q of a parallel finger posture (its DIJ follows from PIJ by the finger's ratio).
pub(crate) fn finger_q(j: &FingerJoints) -> Vector4<f64> {
    Vector4::new(j.abd, j.mpj, j.pij, 0.0)
}

/// Solve A q̇ = b for a digit: exactly for a finger (3 × 3), and for the thumb the
/// minimum-norm solution plus `null` projected on the null space of A (the thumb's
/// one-dimensional redundancy). `None` at a singular A.
pub(crate) fn solve_rates(
    f: Finger,
    a: &Matrix3x4<f64>,
    b: &Vector3<f64>,
    null: &Vector4<f64>,
) -> Option<Vector4<f64>> {
    if f == Finger::Thumb {
        let aat = a * a.transpose();
        let inv = aat.try_inverse()?;
        let pinv = a.transpose() * inv;
        let n = nalgebra::Matrix4::identity() - pinv * a;
        Some(pinv * b + n * null)
    } else {
        let m = a.fixed_view::<3, 3>(0, 0).into_owned();
        let lu = m.lu();
        let x = lu.solve(b)?;
        Some(Vector4::new(x[0], x[1], x[2], 0.0))
    }
}
