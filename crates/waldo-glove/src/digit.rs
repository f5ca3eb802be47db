//! One digit reduced to its free coordinates q, with the tip frame and the tip's linear
//! and angular Jacobians in q: what the rolling integrator and the scripts need.
//!
//! - A parallel finger has q = (ABD, MPJ, PIJ) with DIJ = 2/3 PIJ (Eq. 4-24), the
//!   manifold that the finger IK of Sec. 4.3 solves on; so every true finger posture of
//!   a demonstration is one the tracker's virtual hand can take.
//! - The thumb has q = (TR, ABD, MPJ, IJ); MCtwist follows TR and ABD through the sensor
//!   model of the profile (`waldo_hand::thumb_mctwist_of`).

use nalgebra::{Matrix3, Matrix3x4, Point3, Vector3, Vector4};
use waldo_hand::data::{finger_frame, thumb_frame};
use waldo_hand::{
    finger_forward_kinematics, thumb_forward_kinematics, thumb_mctwist_of, Finger, FingerJoints, Frame, HandData,
    HandModel, ThumbJoints,
};

/// DIJ = 2/3 PIJ (Eq. 4-24).
pub(crate) const DIJ_PER_PIJ: f64 = 2.0 / 3.0;

/// Tip frame and Jacobians of one digit at one q.
#[derive(Debug, Clone, Copy)]
pub(crate) struct DigitKin {
    pub tip: Point3<f64>,
    pub rot: Matrix3<f64>,
    /// ∂tip/∂q (columns beyond the digit's q length are zero).
    pub jp: Matrix3x4<f64>,
    /// Angular velocity of the tip frame per unit q̇.
    pub jw: Matrix3x4<f64>,
}

/// Number of free coordinates of a digit.
#[cfg(test)]
pub(crate) fn q_len(f: Finger) -> usize {
    if f == Finger::Thumb {
        4
    } else {
        3
    }
}

/// The thumb joints of q (MCtwist from the sensor model), with ∂MCtwist/∂TR, ∂/∂ABD.
pub(crate) fn thumb_joints(model: &HandModel, q: &Vector4<f64>) -> (ThumbJoints, f64, f64) {
    let (tw, dtr, dabd) =
        thumb_mctwist_of(model.profile(), q[0], q[1]).expect("validated profiles have a regular thumb gain matrix");
    (ThumbJoints { tr: q[0], abd: q[1], mctwist: tw, mpj: q[2], ij: q[3] }, dtr, dabd)
}

/// The joints of a parallel finger at q.
pub(crate) fn finger_joints(q: &Vector4<f64>) -> FingerJoints {
    FingerJoints { abd: q[0], mpj: q[1], pij: q[2], dij: DIJ_PER_PIJ * q[2] }
}

/// q of a thumb posture.
pub(crate) fn thumb_q(j: &ThumbJoints) -> Vector4<f64> {
    Vector4::new(j.tr, j.abd, j.mpj, j.ij)
}

/// q of a parallel finger posture (its DIJ is taken to be 2/3 PIJ).
pub(crate) fn finger_q(j: &FingerJoints) -> Vector4<f64> {
    Vector4::new(j.abd, j.mpj, j.pij, 0.0)
}

#[inline]
fn col(axis: Vector3<f64>, origin: &Frame, tip: &Point3<f64>) -> Vector3<f64> {
    axis.cross(&(tip.coords - origin.translation.vector))
}

/// Tip frame and Jacobians of digit f at q.
pub(crate) fn kin(model: &HandModel, f: Finger, q: &Vector4<f64>) -> DigitKin {
    let mut data = HandData::new();
    match f.parallel_index() {
        None => {
            use thumb_frame::*;
            let (j, dtr, dabd) = thumb_joints(model, q);
            thumb_forward_kinematics(model, &mut data, &j);
            let fr = data.thumb;
            let tip = Point3::from(fr[TIP].translation.vector);
            let z = |k: usize| fr[k].rotation.matrix().column(2).into_owned();
            let x_abd = fr[ABD].rotation.matrix().column(0).into_owned();
            // Joint axes and levers as in A-12..A-16; MCtwist rides on TR and ABD.
            let (a_tr, a_abd, a_tw, a_mpj, a_ij) = (z(TR), z(ABD), x_abd, z(MPJ), z(IJ));
            let (c_tr, c_abd, c_tw) = (col(a_tr, &fr[TR], &tip), col(a_abd, &fr[ABD], &tip), col(a_tw, &fr[ABD], &tip));
            let jp = Matrix3x4::from_columns(&[
                c_tr + c_tw * dtr,
                c_abd + c_tw * dabd,
                col(a_mpj, &fr[MPJ], &tip),
                col(a_ij, &fr[IJ], &tip),
            ]);
            let jw = Matrix3x4::from_columns(&[a_tr + a_tw * dtr, a_abd + a_tw * dabd, a_mpj, a_ij]);
            DigitKin { tip, rot: *fr[TIP].rotation.matrix(), jp, jw }
        }
        Some(k) => {
            use finger_frame::*;
            finger_forward_kinematics(model, &mut data, f, &finger_joints(q));
            let fr = data.fingers[k];
            let tip = Point3::from(fr[TIP].translation.vector);
            // A-31..A-34: abduction about ABD's y, the flexion joints about parallel z axes.
            let a_abd = fr[ABD].rotation.matrix().column(1).into_owned();
            let z = fr[MPJ].rotation.matrix().column(2).into_owned();
            let jp = Matrix3x4::from_columns(&[
                col(a_abd, &fr[ABD], &tip),
                col(z, &fr[MPJ], &tip),
                col(z, &fr[PIJ], &tip) + col(z, &fr[DIJ], &tip) * DIJ_PER_PIJ,
                Vector3::zeros(),
            ]);
            let jw = Matrix3x4::from_columns(&[a_abd, z, z * (1.0 + DIJ_PER_PIJ), Vector3::zeros()]);
            DigitKin { tip, rot: *fr[TIP].rotation.matrix(), jp, jw }
        }
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use waldo_hand::HandProfile;

    fn fd_check(model: &HandModel, f: Finger, q: Vector4<f64>) {
        let k = kin(model, f, &q);
        let h = 1e-6;
        for i in 0..q_len(f) {
            let mut qp = q;
            qp[i] += h;
            let mut qm = q;
            qm[i] -= h;
            let (kp, km) = (kin(model, f, &qp), kin(model, f, &qm));
            let dp = (kp.tip - km.tip) / (2.0 * h);
            assert!((dp - k.jp.column(i)).norm() < 1e-6, "{f} jp col {i}: {dp} vs {}", k.jp.column(i));
            // Angular velocity from dR Rᵀ (skew part).
            let dr = (kp.rot - km.rot) / (2.0 * h);
            let w = dr * k.rot.transpose();
            let w = Vector3::new(w[(2, 1)] - w[(1, 2)], w[(0, 2)] - w[(2, 0)], w[(1, 0)] - w[(0, 1)]) * 0.5;
            assert!((w - k.jw.column(i)).norm() < 1e-6, "{f} jw col {i}: {w} vs {}", k.jw.column(i));
        }
    }

    #[test]
    fn jacobians_match_finite_differences() {
        let mut p = HandProfile::default();
        p.thumb.cross.mctwist_tr = 0.3;
        p.thumb.cross.mctwist_abd = -0.2;
        p.thumb.cross.abd_tr = 0.1;
        let model = HandModel::new(p);
        fd_check(&model, Finger::Thumb, Vector4::new(0.7, 0.5, 0.3, 0.4));
        for f in Finger::PARALLEL {
            fd_check(&model, f, Vector4::new(0.1, 0.8, 0.9, 0.0));
        }
    }
}
