//! Forward kinematics and analytic Jacobians of the hand (Appendix A).
//!
//! Model and data apart, as in Pinocchio: [`HandModel`] is built once from a profile and
//! never changes; [`HandData`] holds every frame of one evaluation and is reused from
//! pose to pose, so the per-record path allocates nothing.
//!
//! Frames are `IsometryMatrix3` (a rotation matrix and a translation): `data.thumb[k]`
//! maps a point in frame k of the thumb chain into the base frame (the seed's ⁰D).

use nalgebra::{IsometryMatrix3, Matrix3, Point3, Rotation3, Translation3, Vector3};

use crate::finger::Finger;
use crate::profile::{HandProfile, ParamId};
use crate::sensors::{joints_from_sensors, FingerJoints, GloveRecord, HandJoints, Sensor, ThumbJoints};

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

/// Joint Jacobian of the thumb tip (3 × 5, columns TR, ABD, MCtwist, MPJ, IJ).
pub type ThumbJacobian = nalgebra::Matrix3x5<f64>;
/// Joint Jacobian of a parallel fingertip (3 × 4, columns ABD, MPJ, PIJ, DIJ).
pub type FingerJacobian = nalgebra::Matrix3x4<f64>;
/// Bone length Jacobian of a tip (3 × 4, columns L1..L4).
pub type LengthJacobian = nalgebra::Matrix3x4<f64>;

/// The immutable kinematic model of one hand, built from a profile.
#[derive(Debug, Clone)]
pub struct HandModel {
    profile: HandProfile,
    /// Per parallel finger: the flexion γ at which the planar reach |l1 + l2 e^{3iγ} +
    /// l3 e^{5iγ}| first stops shrinking (Eq. 4-31); IK's search range.
    pub(crate) gamma_max: [f64; 4],
}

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

#[inline]
fn rot(m: Matrix3<f64>) -> Rotation3<f64> {
    Rotation3::from_matrix_unchecked(m)
}

#[inline]
fn rz(c: f64, s: f64) -> Matrix3<f64> {
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

#[inline]
fn along_x(l: f64, r: Matrix3<f64>) -> Frame {
    Frame::from_parts(Translation3::new(l, 0.0, 0.0), rot(r))
}

impl HandModel {
    /// Build the model of a (validated) profile.
    pub fn new(profile: HandProfile) -> Self {
        let gamma_max = Finger::PARALLEL.map(|f| {
            let l = profile.finger(f).lengths;
            crate::ik::first_reach_minimum(l[1], l[2], l[3])
        });
        HandModel { profile, gamma_max }
    }

    /// The profile this model was built from.
    pub fn profile(&self) -> &HandProfile {
        &self.profile
    }

    /// Joint angles of a glove record under this profile (spec §3).
    #[inline]
    pub fn joints(&self, record: &GloveRecord) -> HandJoints {
        joints_from_sensors(&self.profile, record)
    }

    /// Joint angles and all frames of a glove record.
    #[inline]
    pub fn forward_record(&self, data: &mut HandData, record: &GloveRecord) {
        let j = self.joints(record);
        self.forward(data, &j);
    }

    /// All frames of all digits for the given joint angles (A-2..A-10, A-21..A-29).
    #[inline]
    pub fn forward(&self, data: &mut HandData, joints: &HandJoints) {
        data.joints = *joints;
        self.forward_thumb(&mut data.thumb, &joints.thumb);
        for (k, f) in Finger::PARALLEL.iter().enumerate() {
            self.forward_finger(*f, &mut data.fingers[k], &joints.fingers[k]);
        }
    }

    /// The thumb chain alone (A-2..A-10).
    #[inline]
    pub fn forward_thumb(&self, frames: &mut [Frame; 5], j: &ThumbJoints) {
        let l = &self.profile.thumb.lengths;
        let (s_tr, c_tr) = j.tr.sin_cos();
        // a change of axes and the TR rotation.
        let tr = Frame::from_parts(
            Translation3::identity(),
            rot(Matrix3::new(0.0, 0.0, -1.0, s_tr, c_tr, 0.0, c_tr, -s_tr, 0.0)),
        );
        let (s_ab, c_ab) = j.abd.sin_cos();
        //
        let tr_abd = along_x(l[0], Matrix3::new(c_ab, -s_ab, 0.0, 0.0, 0.0, 1.0, -s_ab, -c_ab, 0.0));
        let (s_tw, c_tw) = j.mctwist.sin_cos();
        let (s_m, c_m) = j.mpj.sin_cos();
        // T(L2 x) · Rx(mctwist) · Rz(mpj)
        let abd_mpj =
            along_x(l[1], Matrix3::new(c_m, -s_m, 0.0, s_m * c_tw, c_m * c_tw, -s_tw, s_m * s_tw, c_m * s_tw, c_tw));
        let (s_i, c_i) = j.ij.sin_cos();
        let mpj_ij = along_x(l[2], rz(c_i, s_i));
        frames[0] = tr;
        frames[1] = frames[0] * tr_abd;
        frames[2] = frames[1] * abd_mpj;
        frames[3] = frames[2] * mpj_ij;
        frames[4] = frames[3] * Translation3::new(l[3], 0.0, 0.0);
    }

    /// One parallel finger's chain (A-21..A-29).
    #[inline]
    pub fn forward_finger(&self, f: Finger, frames: &mut [Frame; 5], j: &FingerJoints) {
        let p = self.profile.finger(f);
        let l = &p.lengths;
        let (s_a, c_a) = j.abd.sin_cos();
        // T([L1, 0, base_z]) · Ry(abd)
        frames[0] = Frame::from_parts(
            Translation3::new(l[0], 0.0, p.base_z),
            rot(Matrix3::new(c_a, 0.0, s_a, 0.0, 1.0, 0.0, -s_a, 0.0, c_a)),
        );
        let (s_m, c_m) = j.mpj.sin_cos();
        let (s_p, c_p) = j.pij.sin_cos();
        let (s_d, c_d) = j.dij.sin_cos();
        frames[1] = frames[0] * rot(rz(c_m, s_m));
        frames[2] = frames[1] * along_x(l[1], rz(c_p, s_p));
        frames[3] = frames[2] * along_x(l[2], rz(c_d, s_d));
        frames[4] = frames[3] * Translation3::new(l[3], 0.0, 0.0);
    }

    /// Joint Jacobian of the thumb tip, columns TR, ABD, MCtwist, MPJ, IJ (A-12..A-16):
    /// each column is the joint axis crossed with the lever from the axis to the tip.
    pub fn thumb_joint_jacobian(&self, data: &HandData) -> ThumbJacobian {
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

    /// Joint Jacobian of a parallel fingertip, columns ABD, MPJ, PIJ, DIJ (A-31..A-34).
    pub fn finger_joint_jacobian(&self, data: &HandData, f: Finger) -> FingerJacobian {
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

    /// Bone length Jacobian of a tip, columns L1..L4 (A-17..A-20, A-35..A-38): each bone
    /// lengthens along its own x axis, as if it were a prismatic joint.
    pub fn length_jacobian(&self, data: &HandData, f: Finger) -> LengthJacobian {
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
    /// and length Jacobians through the sensor model of spec §3. `data` must hold the
    /// frames of `record` under this model.
    ///
    /// Besides the digit's own parameters this includes the abduction chain: the index
    /// tip depends on the middle's and the ring's abduction offset and gain, the middle
    /// and pinky tips on the ring's.
    pub fn tip_param_jacobian(&self, data: &HandData, record: &GloveRecord, f: Finger) -> ParamColumns {
        let mut out = ParamColumns::default();
        let lj = self.length_jacobian(data, f);
        match f.parallel_index() {
            None => {
                use Sensor::*;
                let j = self.thumb_joint_jacobian(data);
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
                let j = self.finger_joint_jacobian(data, f);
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
                // The abduction chain of spec §3 (Sec. 4.2.2.2).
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
}

/// The distance between the thumb's tip and its `pair` finger's tip (the closure of
/// Eq. 4-2) of every row that names a pair, in file order, with the row's pair and its
/// known separation: the figure of merit of calibration and of the rod test.
pub fn pair_distances(profile: &HandProfile, rows: &[crate::GloveRow]) -> Vec<(Finger, f64, Option<f64>)> {
    let model = HandModel::new(*profile);
    let mut data = HandData::new();
    rows.iter()
        .filter_map(|r| {
            let pair = r.pair?;
            model.forward_record(&mut data, &r.record);
            Some((pair, (data.tip(Finger::Thumb) - data.tip(pair)).norm(), r.separation_mm))
        })
        .collect()
}

/// The abduction sensor whose gain is the finger's own `gain.abd` (spec §3).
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
