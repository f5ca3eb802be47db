//! The per-frame fit: the hand's rigid pose from the palm points (Kabsch), then each
//! digit's joint angles by damped least squares (Levenberg–Marquardt) on all of its
//! keypoints, inside the joint limits, warm-started from the previous frame. Nothing is
//! allocated per frame: every matrix has a fixed size.

use nalgebra::{Cholesky, Matrix3, Point3, Rotation3, SMatrix, SVector, Translation3, Vector3};
use waldo_hand::data::{finger_frame, thumb_frame};
use waldo_hand::{
    finger_forward_kinematics, thumb_forward_kinematics, Finger, FingerJoints, FingerLimits, Frame, HandData,
    HandJoints, HandModel, HandProfile, ThumbJoints,
};

use crate::skeleton::{kp, KEYPOINT_COUNT, PALM};

/// The thumb's joint ranges the fit keeps to (rad). The thesis gives none; these are wide
/// enough for the fixture sequence's postures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThumbLimits {
    pub lo: [f64; 5],
    pub hi: [f64; 5],
}

impl Default for ThumbLimits {
    /// TR and ABD within ±180°, MCtwist within ±90° (a half turn of the twist with MPJ
    /// and IJ negated puts every thumb point where it was: the range keeps one of the
    /// two), MPJ and IJ from −40° to 110°.
    fn default() -> Self {
        let d = f64::to_radians;
        ThumbLimits {
            lo: [d(-180.0), d(-180.0), d(-90.0), d(-40.0), d(-40.0)],
            hi: [d(180.0), d(180.0), d(90.0), d(110.0), d(110.0)],
        }
    }
}

/// How the fit ties joints that a glove recording cannot carry freely (docs/keypoints.md):
/// the thumb's MCtwist is a linear function of TR and ABD in the sensor model, and the
/// ring's and little finger's abductions share one sensor.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Coupling {
    /// MCtwist = c0 + c_tr·TR + c_abd·ABD, as `[c0, c_tr, c_abd]`; `None`: MCtwist is free.
    pub mctwist: Option<[f64; 3]>,
    /// The ring's abduction, held; `None`: free.
    pub ring_abd: Option<f64>,
}

/// One frame's fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameFit {
    /// The joint angles.
    pub joints: HandJoints,
    /// The hand's pose: maps a point of the model's base frame (mm) into the input's frame.
    pub pose: Frame,
    /// The distance between each keypoint and the model's point for it (mm).
    pub residual_mm: [f64; KEYPOINT_COUNT],
    /// Levenberg–Marquardt iterations over the five digits.
    pub iterations: usize,
}

impl FrameFit {
    /// The RMS of the residuals over all keypoints (mm).
    pub fn rms_mm(&self) -> f64 {
        (self.residual_mm.iter().map(|r| r * r).sum::<f64>() / KEYPOINT_COUNT as f64).sqrt()
    }
}

/// The fitter of one hand: its model, the palm points in the base frame, the couplings,
/// the limits and the previous frame's joints (the warm start).
#[derive(Debug, Clone)]
pub struct KeypointFitter {
    model: HandModel,
    palm: [Point3<f64>; 5],
    coupling: Coupling,
    finger_limits: FingerLimits,
    thumb_limits: ThumbLimits,
    data: HandData,
    last: Option<HandJoints>,
}

/// A digit whose warm-started fit leaves an RMS above this (mm), beyond the tracker's
/// noise and the model's own misfit, has lost track: it is fitted again from the cold
/// starts, and the better fit kept.
const RESTART_RMS_MM: f64 = 15.0;

impl KeypointFitter {
    /// A fitter for a profile's geometry with the wrist at `wrist` (base frame, mm).
    pub fn new(profile: &HandProfile, wrist: Point3<f64>, coupling: Coupling) -> Self {
        let mut palm = [wrist; 5];
        for (k, f) in Finger::PARALLEL.iter().enumerate() {
            let p = profile.finger(*f);
            palm[k + 1] = Point3::new(p.lengths[0], 0.0, p.base_z);
        }
        KeypointFitter {
            model: HandModel::new(*profile),
            palm,
            coupling,
            finger_limits: FingerLimits::default(),
            thumb_limits: ThumbLimits::default(),
            data: HandData::new(),
            last: None,
        }
    }

    /// The model the fitter fits.
    pub fn model(&self) -> &HandModel {
        &self.model
    }

    /// The finger joint limits.
    pub fn finger_limits(&self) -> &FingerLimits {
        &self.finger_limits
    }

    /// The thumb joint limits.
    pub fn thumb_limits(&self) -> &ThumbLimits {
        &self.thumb_limits
    }

    /// Forget the previous frame: the next fit starts cold.
    pub fn reset(&mut self) {
        self.last = None;
    }

    /// Start the next fit from these joints.
    pub fn warm_start(&mut self, joints: HandJoints) {
        self.last = Some(joints);
    }

    /// Fit one frame of keypoints (mm, any frame). `None` when the palm points are
    /// degenerate (collinear or coincident): no pose exists.
    pub fn fit(&mut self, points: &[Point3<f64>; KEYPOINT_COUNT]) -> Option<FrameFit> {
        let pose = kabsch(&self.palm, &PALM.map(|k| points[k]))?;
        // The keypoints in the base frame.
        let q = points.map(|p| pose.inverse_transform_point(&p));
        let mut residual_mm = [0.0; KEYPOINT_COUNT];
        for (m, k) in self.palm.iter().zip(PALM) {
            residual_mm[k] = (m - q[k]).norm();
        }
        let start = self.last;
        let mut joints = start.unwrap_or_else(|| cold_starts()[0]);
        let mut iterations = 0;
        // Thumb.
        let targets = [q[kp::THUMB_CMC], q[kp::THUMB_MCP], q[kp::THUMB_IP], q[kp::THUMB_TIP]];
        let mut best: Option<(ThumbJoints, f64, usize)> = None;
        let tries = if start.is_some() { 1 } else { 0 };
        for (n, s) in
            std::iter::once(joints.thumb).take(tries).chain(cold_starts().into_iter().map(|h| h.thumb)).enumerate()
        {
            if n > 0 && best.is_some_and(|b| b.1 <= RESTART_RMS_MM * RESTART_RMS_MM * 4.0) {
                break;
            }
            let (j, cost, it) = self.fit_thumb(s, &targets);
            iterations += it;
            if best.map_or(true, |b| cost < b.1) {
                best = Some((j, cost, it));
            }
        }
        let (thumb, _, _) = best.expect("at least one start");
        joints.thumb = thumb;
        thumb_forward_kinematics(&self.model, &mut self.data, &thumb);
        for (i, k) in [kp::THUMB_CMC, kp::THUMB_MCP, kp::THUMB_IP, kp::THUMB_TIP].into_iter().enumerate() {
            residual_mm[k] = (point(&self.data.thumb[thumb_frame::ABD + i]) - q[k].coords).norm();
        }
        // The parallel fingers.
        for (k, f) in Finger::PARALLEL.iter().enumerate() {
            let m = kp::mcp(k);
            let targets = [q[m + 1], q[m + 2], q[m + 3]];
            let mut best: Option<(FingerJoints, f64)> = None;
            let starts =
                std::iter::once(joints.fingers[k]).take(tries).chain(cold_starts().into_iter().map(|h| h.fingers[k]));
            for (n, s) in starts.enumerate() {
                if n > 0 && best.is_some_and(|b| b.1 <= RESTART_RMS_MM * RESTART_RMS_MM * 3.0) {
                    break;
                }
                let (j, cost, it) = self.fit_finger(*f, s, &targets);
                iterations += it;
                if best.map_or(true, |b| cost < b.1) {
                    best = Some((j, cost));
                }
            }
            let (fj, _) = best.expect("at least one start");
            joints.fingers[k] = fj;
            finger_forward_kinematics(&self.model, &mut self.data, *f, &fj);
            let fr = &self.data.fingers[k];
            for i in 0..3 {
                residual_mm[m + 1 + i] = (point(&fr[finger_frame::PIJ + i]) - q[m + 1 + i].coords).norm();
            }
        }
        self.last = Some(joints);
        Some(FrameFit { joints, pose, residual_mm, iterations })
    }

    /// The thumb's joints from a start: (joints, cost = sum of squared distances, iterations).
    fn fit_thumb(&mut self, start: ThumbJoints, targets: &[Point3<f64>; 4]) -> (ThumbJoints, f64, usize) {
        let (model, data, lim) = (&self.model, &mut self.data, &self.thumb_limits);
        let lo = SVector::<f64, 5>::from(lim.lo);
        let hi = SVector::<f64, 5>::from(lim.hi);
        match self.coupling.mctwist {
            None => {
                let mut q = SVector::<f64, 5>::from(start.to_array());
                let (cost, it) = levenberg_marquardt::<5, 12>(&mut q, &lo, &hi, |q, r, jac| {
                    let j = ThumbJoints::from_array((*q).into());
                    thumb_residuals(model, data, &j, targets, r, jac);
                });
                (ThumbJoints::from_array(q.into()), cost, it)
            }
            Some([c0, c_tr, c_abd]) => {
                let joints_of = |q: &SVector<f64, 4>| ThumbJoints {
                    tr: q[0],
                    abd: q[1],
                    mctwist: c0 + c_tr * q[0] + c_abd * q[1],
                    mpj: q[2],
                    ij: q[3],
                };
                let pick = |v: &SVector<f64, 5>| SVector::<f64, 4>::new(v[0], v[1], v[3], v[4]);
                let mut q = pick(&SVector::<f64, 5>::from(start.to_array()));
                let (cost, it) = levenberg_marquardt::<4, 12>(&mut q, &pick(&lo), &pick(&hi), |q, r, jac| {
                    let mut full = SMatrix::<f64, 12, 5>::zeros();
                    thumb_residuals(model, data, &joints_of(q), targets, r, &mut full);
                    // The chain rule through MCtwist (docs/hand.md, Eq. 4-12).
                    jac.set_column(0, &(full.column(0) + full.column(2) * c_tr));
                    jac.set_column(1, &(full.column(1) + full.column(2) * c_abd));
                    jac.set_column(2, &full.column(3));
                    jac.set_column(3, &full.column(4));
                });
                (joints_of(&q), cost, it)
            }
        }
    }

    /// A parallel finger's joints from a start: (joints, cost, iterations).
    fn fit_finger(&mut self, f: Finger, start: FingerJoints, targets: &[Point3<f64>; 3]) -> (FingerJoints, f64, usize) {
        let (model, data, l) = (&self.model, &mut self.data, &self.finger_limits);
        let lo = SVector::<f64, 4>::new(l.abd.0, l.mpj.0, l.pij.0, l.dij.0);
        let hi = SVector::<f64, 4>::new(l.abd.1, l.mpj.1, l.pij.1, l.dij.1);
        match (f, self.coupling.ring_abd) {
            (Finger::Ring, Some(abd)) => {
                let mut q = SVector::<f64, 3>::new(start.mpj, start.pij, start.dij);
                let sub = |v: &SVector<f64, 4>| SVector::<f64, 3>::new(v[1], v[2], v[3]);
                let (cost, it) = levenberg_marquardt::<3, 9>(&mut q, &sub(&lo), &sub(&hi), |q, r, jac| {
                    let mut full = SMatrix::<f64, 9, 4>::zeros();
                    let j = FingerJoints { abd, mpj: q[0], pij: q[1], dij: q[2] };
                    finger_residuals(model, data, f, &j, targets, r, &mut full);
                    *jac = full.fixed_columns::<3>(1).into_owned();
                });
                (FingerJoints { abd, mpj: q[0], pij: q[1], dij: q[2] }, cost, it)
            }
            _ => {
                let mut q = SVector::<f64, 4>::from(start.to_array());
                let (cost, it) = levenberg_marquardt::<4, 9>(&mut q, &lo, &hi, |q, r, jac| {
                    finger_residuals(model, data, f, &FingerJoints::from_array((*q).into()), targets, r, jac);
                });
                (FingerJoints::from_array(q.into()), cost, it)
            }
        }
    }
}

/// The starts of a fit without a previous frame: an open hand, a half-closed one.
fn cold_starts() -> [HandJoints; 2] {
    let open = FingerJoints { abd: 0.0, mpj: 0.2, pij: 0.2, dij: 0.1 };
    let closed = FingerJoints { abd: 0.0, mpj: 0.9, pij: 1.0, dij: 0.6 };
    [
        HandJoints { thumb: ThumbJoints { tr: 0.0, abd: -0.4, mctwist: 0.5, mpj: 0.1, ij: 0.1 }, fingers: [open; 4] },
        HandJoints { thumb: ThumbJoints { tr: 0.6, abd: 0.3, mctwist: -0.3, mpj: 0.5, ij: 0.4 }, fingers: [closed; 4] },
    ]
}

#[inline]
fn point(f: &Frame) -> Vector3<f64> {
    f.translation.vector
}

#[inline]
fn set3<const M: usize>(r: &mut SVector<f64, M>, i: usize, v: &Vector3<f64>) {
    r[3 * i] = v.x;
    r[3 * i + 1] = v.y;
    r[3 * i + 2] = v.z;
}

/// The thumb's residuals (model point − keypoint: CMC = the ABD frame's origin, MCP, IP,
/// tip) and their Jacobian in TR, ABD, MCtwist, MPJ, IJ: each joint's axis crossed with
/// the lever from the axis to the point, for the points beyond the joint (A-12..A-16).
fn thumb_residuals(
    model: &HandModel,
    data: &mut HandData,
    j: &ThumbJoints,
    targets: &[Point3<f64>; 4],
    r: &mut SVector<f64, 12>,
    jac: &mut SMatrix<f64, 12, 5>,
) {
    use thumb_frame::*;
    thumb_forward_kinematics(model, data, j);
    let fr = &data.thumb;
    let axis = |k: usize, c: usize| fr[k].rotation.matrix().column(c).into_owned();
    // (axis, the frame it turns at, the frame index after which its points move)
    let joints = [(axis(TR, 2), TR), (axis(ABD, 2), ABD), (axis(ABD, 0), ABD), (axis(MPJ, 2), MPJ), (axis(IJ, 2), IJ)];
    for i in 0..4 {
        let frame = ABD + i;
        let p = point(&fr[frame]);
        set3(r, i, &(p - targets[i].coords));
        for (c, (a, at)) in joints.iter().enumerate() {
            let col = if *at < frame { a.cross(&(p - point(&fr[*at]))) } else { Vector3::zeros() };
            jac.fixed_view_mut::<3, 1>(3 * i, c).copy_from(&col);
        }
    }
}

/// A parallel finger's residuals (PIP, DIP, tip) and their Jacobian in ABD, MPJ, PIJ,
/// DIJ (A-31..A-34).
fn finger_residuals(
    model: &HandModel,
    data: &mut HandData,
    f: Finger,
    j: &FingerJoints,
    targets: &[Point3<f64>; 3],
    r: &mut SVector<f64, 9>,
    jac: &mut SMatrix<f64, 9, 4>,
) {
    use finger_frame::*;
    finger_forward_kinematics(model, data, f, j);
    let fr = &data.fingers[f.parallel_index().expect("a parallel finger")];
    let axis = |k: usize, c: usize| fr[k].rotation.matrix().column(c).into_owned();
    let joints = [(axis(ABD, 1), ABD), (axis(MPJ, 2), MPJ), (axis(PIJ, 2), PIJ), (axis(DIJ, 2), DIJ)];
    for i in 0..3 {
        let frame = PIJ + i;
        let p = point(&fr[frame]);
        set3(r, i, &(p - targets[i].coords));
        for (c, (a, at)) in joints.iter().enumerate() {
            let col = if *at < frame { a.cross(&(p - point(&fr[*at]))) } else { Vector3::zeros() };
            jac.fixed_view_mut::<3, 1>(3 * i, c).copy_from(&col);
        }
    }
}

/// Box-constrained Levenberg–Marquardt on a small problem: minimises |r(q)|² with q kept
/// in [lo, hi] (each step's end clamped into the box). `eval` fills the residuals and
/// their Jacobian. Returns the final cost and the number of iterations.
fn levenberg_marquardt<const N: usize, const M: usize>(
    q: &mut SVector<f64, N>,
    lo: &SVector<f64, N>,
    hi: &SVector<f64, N>,
    mut eval: impl FnMut(&SVector<f64, N>, &mut SVector<f64, M>, &mut SMatrix<f64, M, N>),
) -> (f64, usize) {
    const MAX_ITERATIONS: usize = 60;
    *q = q.zip_zip_map(lo, hi, |v, l, h| if v.is_finite() { v.clamp(l, h) } else { 0.5 * (l + h) });
    let mut r = SVector::<f64, M>::zeros();
    let mut jac = SMatrix::<f64, M, N>::zeros();
    eval(q, &mut r, &mut jac);
    let mut cost = r.norm_squared();
    let mut lambda = 1e-3;
    let (mut r_new, mut jac_new) = (r, jac);
    let mut it = 0;
    while it < MAX_ITERATIONS {
        it += 1;
        let a = jac.transpose() * jac;
        let g = jac.transpose() * r;
        let scale = a.trace() / N as f64 + 1e-9;
        let mut damped = a;
        for i in 0..N {
            damped[(i, i)] += lambda * (a[(i, i)] + 1e-6 * scale);
        }
        let Some(ch) = Cholesky::new(damped) else {
            lambda *= 10.0;
            continue;
        };
        let step = ch.solve(&(-g));
        let q_new = (*q + step).zip_zip_map(lo, hi, |v, l, h| v.clamp(l, h));
        eval(&q_new, &mut r_new, &mut jac_new);
        let cost_new = r_new.norm_squared();
        if cost_new.is_finite() && cost_new <= cost {
            let moved = (q_new - *q).amax();
            let gain = cost - cost_new;
            *q = q_new;
            r = r_new;
            jac = jac_new;
            cost = cost_new;
            lambda = (lambda * 0.3).max(1e-9);
            // Converged: the joints move less than 1e-9 rad, or the cost falls by less than
            // a part in 1e6 (on a 5 mm RMS, 2.5 nm).
            if moved < 1e-9 || gain <= 1e-6 * cost {
                break;
            }
        } else {
            lambda *= 8.0;
            if lambda > 1e10 {
                break;
            }
        }
    }
    (cost, it)
}

/// The rigid transform T (rotation and translation) minimising Σ|T·model_i − measured_i|²
/// (Kabsch's algorithm, a proper rotation). `None` when the points do not span a plane.
pub fn kabsch<const K: usize>(model: &[Point3<f64>; K], measured: &[Point3<f64>; K]) -> Option<Frame> {
    let n = K as f64;
    let cm = model.iter().fold(Vector3::zeros(), |s, p| s + p.coords) / n;
    let cp = measured.iter().fold(Vector3::zeros(), |s, p| s + p.coords) / n;
    let mut h = Matrix3::zeros();
    for (m, p) in model.iter().zip(measured) {
        h += (m.coords - cm) * (p.coords - cp).transpose();
    }
    let svd = h.svd(true, true);
    let (u, v_t) = (svd.u?, svd.v_t?);
    let s = svd.singular_values;
    // Two singular values must be clearly non-zero for the rotation to be determined.
    let mut sorted = [s[0], s[1], s[2]];
    sorted.sort_by(|a, b| b.total_cmp(a));
    if !(sorted[1] > 1e-9 * sorted[0].max(1e-300)) || !(sorted[0] > 1e-12) {
        return None;
    }
    let v = v_t.transpose();
    let d = (v * u.transpose()).determinant().signum();
    let r = v * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, d)) * u.transpose();
    if !r.iter().all(|x| x.is_finite()) {
        return None;
    }
    let t = cp - r * cm;
    Some(Frame::from_parts(Translation3::from(t), Rotation3::from_matrix_unchecked(r)))
}
