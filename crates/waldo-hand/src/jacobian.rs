//! Analytic Jacobians of the fingertips (A-11..A-20, A-30..A-38), read from the frames of
//! a [`HandData`] that [`crate::kinematics`] filled (Pinocchio's `getJointJacobian`).
//!
//! A revolute joint's column of the tip's linear velocity is its axis crossed with the
//! lever from the axis to the tip; its column of the tip frame's angular velocity is the
//! axis itself (both in the base frame, as Pinocchio's `LOCAL_WORLD_ALIGNED`). The chain
//! rule through the sensor model gives every profile parameter's column
//! ([`tip_param_jacobian`]).
//!
//! Every function takes the model and the data, as Pinocchio's do, though most columns
//! need only the frames.

use nalgebra::{Matrix3x4, Matrix3x5, Vector3};

use crate::data::{finger_frame, thumb_frame, HandData};
use crate::finger::Finger;
use crate::model::HandModel;
use crate::profile::ParamId;
use crate::sensors::{GloveRecord, Sensor};

/// A Jacobian of the thumb tip (3 × 5, columns TR, ABD, MCtwist, MPJ, IJ).
pub type ThumbJacobian = Matrix3x5<f64>;
/// A Jacobian of a parallel fingertip (3 × 4, columns ABD, MPJ, PIJ, DIJ).
pub type FingerJacobian = Matrix3x4<f64>;
/// Bone length Jacobian of a tip (3 × 4, columns L1..L4).
pub type LengthJacobian = Matrix3x4<f64>;
/// A Jacobian of the thumb tip in its sensed joints (3 × 4, columns TR, ABD, MPJ, IJ).
pub type SensedThumbJacobian = Matrix3x4<f64>;

/// Joint Jacobian of the thumb tip point, columns TR, ABD, MCtwist, MPJ, IJ (A-12..A-16):
/// each column is the joint axis crossed with the lever from the axis to the tip.
pub fn thumb_joint_jacobian(_model: &HandModel, data: &HandData) -> ThumbJacobian {
    use thumb_frame::*;
    let fr = &data.thumb;
    let tip = fr[TIP].translation.vector;
    let col = |axis: Vector3<f64>, k: usize| axis.cross(&(tip - fr[k].translation.vector));
    let m = |k: usize| fr[k].rotation.matrix();
    ThumbJacobian::from_columns(&[
        col(m(TR).column(2).into_owned(), TR),
        col(m(ABD).column(2).into_owned(), ABD),
        col(m(ABD).column(0).into_owned(), ABD), // the twist axis is ABD's x
        col(m(MPJ).column(2).into_owned(), MPJ),
        col(m(IJ).column(2).into_owned(), IJ),
    ])
}

/// Joint Jacobian of a parallel fingertip point, columns ABD, MPJ, PIJ, DIJ (A-31..A-34).
pub fn finger_joint_jacobian(_model: &HandModel, data: &HandData, f: Finger) -> FingerJacobian {
    use finger_frame::*;
    let fr = &data.fingers[f.parallel_index().expect("a parallel finger")];
    let tip = fr[TIP].translation.vector;
    let col = |axis: Vector3<f64>, k: usize| axis.cross(&(tip - fr[k].translation.vector));
    let m = |k: usize| fr[k].rotation.matrix();
    FingerJacobian::from_columns(&[
        col(m(ABD).column(1).into_owned(), ABD), // abduction turns about ABD's y
        col(m(MPJ).column(2).into_owned(), MPJ),
        col(m(PIJ).column(2).into_owned(), PIJ),
        col(m(DIJ).column(2).into_owned(), DIJ),
    ])
}

/// Angular velocity Jacobian of the thumb tip frame, columns TR, ABD, MCtwist, MPJ, IJ:
/// the joint axes of A-12..A-16 in the base frame.
pub fn thumb_angular_jacobian(_model: &HandModel, data: &HandData) -> ThumbJacobian {
    use thumb_frame::*;
    let m = |k: usize| data.thumb[k].rotation.matrix();
    ThumbJacobian::from_columns(&[
        m(TR).column(2).into_owned(),
        m(ABD).column(2).into_owned(),
        m(ABD).column(0).into_owned(),
        m(MPJ).column(2).into_owned(),
        m(IJ).column(2).into_owned(),
    ])
}

/// Angular velocity Jacobian of a parallel fingertip frame, columns ABD, MPJ, PIJ, DIJ:
/// the joint axes of A-31..A-34 in the base frame (the three flexion axes are parallel).
pub fn finger_angular_jacobian(_model: &HandModel, data: &HandData, f: Finger) -> FingerJacobian {
    use finger_frame::*;
    let fr = &data.fingers[f.parallel_index().expect("a parallel finger")];
    let m = |k: usize| fr[k].rotation.matrix();
    FingerJacobian::from_columns(&[
        m(ABD).column(1).into_owned(),
        m(MPJ).column(2).into_owned(),
        m(PIJ).column(2).into_owned(),
        m(DIJ).column(2).into_owned(),
    ])
}

/// A thumb Jacobian (of the tip point or of the tip frame's rotation) in the sensed
/// joints q = (TR, ABD, MPJ, IJ), with MCtwist riding on TR and ABD through the sensor
/// model (∂MCtwist/∂TR = `dtr`, ∂MCtwist/∂ABD = `dabd`, from
/// [`crate::thumb_mctwist_of`]): the chain rule J · ∂joints/∂q.
pub fn thumb_sensed_jacobian(j: &ThumbJacobian, dtr: f64, dabd: f64) -> SensedThumbJacobian {
    SensedThumbJacobian::from_columns(&[
        j.column(0) + j.column(2) * dtr,
        j.column(1) + j.column(2) * dabd,
        j.column(3).into_owned(),
        j.column(4).into_owned(),
    ])
}

/// Bone length Jacobian of a tip, columns L1..L4 (A-17..A-20, A-35..A-38): each bone
/// lengthens along its own x axis, as if it were a prismatic joint.
pub fn length_jacobian(_model: &HandModel, data: &HandData, f: Finger) -> LengthJacobian {
    match f.parallel_index() {
        None => {
            use thumb_frame::*;
            let x = |k: usize| data.thumb[k].rotation.matrix().column(0).into_owned();
            LengthJacobian::from_columns(&[x(TR), x(ABD), x(MPJ), x(IJ)])
        }
        Some(k) => {
            use finger_frame::*;
            let x = |i: usize| data.fingers[k][i].rotation.matrix().column(0).into_owned();
            // the metacarpal is fixed in the base frame, along its x.
            LengthJacobian::from_columns(&[Vector3::x(), x(MPJ), x(PIJ), x(DIJ)])
        }
    }
}

/// The derivatives of one digit's tip point with respect to every profile parameter
/// it depends on (Eq. 4-11, 4-13, 4-14, B-12, B-13): the chain rule from the joint
/// and length Jacobians through the sensor model (`docs/hand.md`, "Jacobians"). `data` must hold the
/// frames of `record` under `model`.
///
/// Besides the digit's own parameters this includes the abduction chain: the index
/// tip depends on the middle's and the ring's abduction offset and gain, the middle
/// and pinky tips on the ring's.
pub fn tip_param_jacobian(model: &HandModel, data: &HandData, record: &GloveRecord, f: Finger) -> ParamColumns {
    // The gains multiply the values the linear model reads (the glove coupling removed).
    let decoupled;
    let record = if model.profile().coupling.is_zero() {
        record
    } else {
        decoupled = crate::sensors::decouple(model.profile(), record);
        &decoupled
    };
    let mut out = ParamColumns::default();
    let lj = length_jacobian(model, data, f);
    match f.parallel_index() {
        None => {
            use Sensor::*;
            let j = thumb_joint_jacobian(model, data);
            let (jtr, jabd, jtw, jmpj, jij) = (
                j.column(0).into_owned(),
                j.column(1).into_owned(),
                j.column(2).into_owned(),
                j.column(3).into_owned(),
                j.column(4).into_owned(),
            );
            let s_tr = record.get(ThumbRotation);
            let s_abd = record.get(ThumbIndexAbduction);
            let id = ParamId::thumb;
            // offsets tr, mpj, ij, abd, mctwist
            out.push(id(0), jtr);
            out.push(id(1), jmpj);
            out.push(id(2), jij);
            out.push(id(3), jabd);
            out.push(id(4), jtw);
            // gains tr, mpj, ij, abd: J_φ · diag(σ) (Eq. 4-11)
            out.push(id(5), jtr * s_tr);
            out.push(id(6), jmpj * record.get(ThumbMpj));
            out.push(id(7), jij * record.get(ThumbIj));
            out.push(id(8), jabd * s_abd);
            for k in 0..4 {
                out.push(id(9 + k), lj.column(k).into_owned());
            }
            // cross gains: J_φi · σ_j (Eq. 4-13)
            out.push(id(13), jtr * s_abd); // tr_abd
            out.push(id(14), jabd * s_tr); // abd_tr
            out.push(id(15), jtw * s_abd); // mctwist_abd
            out.push(id(16), jtw * s_tr); // mctwist_tr
        }
        Some(k) => {
            let j = finger_joint_jacobian(model, data, f);
            let jabd = j.column(0).into_owned();
            let [sm, sp, sd] = Sensor::flexion(k);
            let id = |i| ParamId::finger(f, i);
            out.push(id(0), j.column(1).into_owned());
            out.push(id(1), j.column(2).into_owned());
            out.push(id(2), j.column(3).into_owned());
            out.push(id(3), jabd);
            out.push(id(4), j.column(1) * record.get(sm));
            out.push(id(5), j.column(2) * record.get(sp));
            out.push(id(6), j.column(3) * record.get(sd));
            out.push(id(7), jabd * record.get(own_abduction_sensor(f)));
            for i in 0..4 {
                out.push(id(8 + i), lj.column(i).into_owned());
            }
            if f != Finger::Index {
                out.push(id(12), Vector3::z());
            }
            // The abduction chain (Sec. 4.2.2.2; `docs/hand.md`, "Sensor model").
            let upstream: &[Finger] = match f {
                Finger::Index => &[Finger::Middle, Finger::Ring],
                Finger::Middle | Finger::Pinky => &[Finger::Ring],
                _ => &[],
            };
            for &u in upstream {
                out.push(ParamId::finger(u, 3), jabd);
                out.push(ParamId::finger(u, 7), jabd * record.get(own_abduction_sensor(u)));
            }
        }
    }
    out
}

/// The abduction sensor whose gain is the finger's own `gain.abd` (`docs/hand.md`, "Sensor model").
pub fn own_abduction_sensor(f: Finger) -> Sensor {
    match f {
        Finger::Index => Sensor::MiddleIndexAbduction,
        Finger::Middle => Sensor::RingMiddleAbduction,
        Finger::Ring | Finger::Pinky => Sensor::PinkyRingAbduction,
        Finger::Thumb => Sensor::ThumbIndexAbduction,
    }
}

/// The nonzero columns of a tip's parameter Jacobian: at most 17, kept inline so the
/// calibration's per-row path allocates nothing.
#[derive(Debug, Clone, Copy)]
pub struct ParamColumns {
    ids: [ParamId; 17],
    cols: [Vector3<f64>; 17],
    len: usize,
}

impl Default for ParamColumns {
    fn default() -> Self {
        ParamColumns { ids: [ParamId(0); 17], cols: [Vector3::zeros(); 17], len: 0 }
    }
}

impl ParamColumns {
    #[inline]
    fn push(&mut self, id: ParamId, col: Vector3<f64>) {
        self.ids[self.len] = id;
        self.cols[self.len] = col;
        self.len += 1;
    }
    /// Number of nonzero columns.
    pub fn len(&self) -> usize {
        self.len
    }
    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// The (parameter, ∂tip/∂parameter) pairs.
    pub fn iter(&self) -> impl Iterator<Item = (ParamId, Vector3<f64>)> + '_ {
        self.ids[..self.len].iter().copied().zip(self.cols[..self.len].iter().copied())
    }
    /// The column of one parameter (zero if the tip does not depend on it).
    pub fn get(&self, id: ParamId) -> Vector3<f64> {
        self.iter().find(|(i, _)| *i == id).map(|(_, c)| c).unwrap_or_else(Vector3::zeros)
    }
}
