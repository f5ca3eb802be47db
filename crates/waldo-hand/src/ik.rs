//! Inverse kinematics (Sec. 4.3): the joint angles that put a fingertip at a given point.
//!
//! Parallel fingers: the abduction from the plane of the flexion joints (Eq. 4-25, with
//! the corrected sign of docs/thesis-corrections.md), then, with DIJ = 2/3 PIJ (Eq. 4-24), the planar three-link reach
//! as a one-variable equation in γ = PIJ/3 (Eq. 4-31), solved by a bracketed Newton
//! iteration on the range where the reach shrinks monotonically (the smallest
//! non-negative root, which the thesis's tenth-order polynomial also selects); then MPJ.
//!
//! Thumb: four sensed degrees of freedom (TR, ABD, MPJ, IJ; MCtwist follows from the
//! sensors) for a three-dimensional tip, so a one-dimensional redundancy, which the thesis
//! does not resolve. waldo resolves it by staying nearest a reference posture (the
//! virtual hand's last one): Gauss–Newton steps for the tip, with the reference's pull
//! along the one null direction driven to zero by secant steps. The result is a local
//! nearest posture; near the straight thumb, where the MPJ and IJ columns line up and
//! the solution curve folds, a second local nearest posture lies beyond the fold, so
//! the reference should be near the posture sought.

use nalgebra::{Matrix3, Matrix3x4, Point3, Vector3, Vector4};

use crate::data::HandData;
use crate::finger::Finger;
use crate::jacobian::{thumb_joint_jacobian, thumb_sensed_jacobian};
use crate::kinematics::thumb_forward_kinematics;
use crate::model::{reach_sq, reach_sq_dg, HandModel};
use crate::sensors::{thumb_mctwist_of, FingerJoints, ThumbJoints};

/// Why a tip cannot be reached.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IkError {
    #[error("the {finger} tip at ({:.3}, {:.3}, {:.3}) mm is unreachable: {why}", tip.x, tip.y, tip.z)]
    Unreachable { finger: Finger, tip: Point3<f64>, why: String },
    #[error("the {finger} tip target has a non-finite coordinate")]
    NotFinite { finger: Finger },
}

/// Biological joint ranges of a parallel finger (rad). The thesis gives none; these are
/// typical active ranges (the model itself accepts any angle).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FingerLimits {
    pub abd: (f64, f64),
    pub mpj: (f64, f64),
    pub pij: (f64, f64),
    pub dij: (f64, f64),
}

impl Default for FingerLimits {
    fn default() -> Self {
        let d = f64::to_radians;
        FingerLimits {
            abd: (d(-35.0), d(35.0)),
            mpj: (d(-40.0), d(100.0)),
            pij: (d(0.0), d(120.0)),
            dij: (d(0.0), d(80.0)),
        }
    }
}

impl FingerLimits {
    /// The names of the joints outside their range (empty when all are inside).
    pub fn violations(&self, j: &FingerJoints) -> Vec<&'static str> {
        let mut v = Vec::new();
        let out = |x: f64, r: (f64, f64)| x < r.0 - 1e-12 || x > r.1 + 1e-12;
        if out(j.abd, self.abd) {
            v.push("abd");
        }
        if out(j.mpj, self.mpj) {
            v.push("mpj");
        }
        if out(j.pij, self.pij) {
            v.push("pij");
        }
        if out(j.dij, self.dij) {
            v.push("dij");
        }
        v
    }
}

/// A parallel finger's IK result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FingerIk {
    pub joints: FingerJoints,
    /// Whether the abduction was indeterminate (tip on the knuckle's y line) and the
    /// given previous value was kept (Sec. 4.3.1.1).
    pub degenerate: bool,
}

impl FingerIk {
    /// The fingertip frame's orientation in the base frame, Ry(abd)·Rz(mpj + pij + dij)
    /// (A-21..A-25: the flexion axes are parallel), as the rolling search needs it.
    pub fn tip_rotation(&self) -> Matrix3<f64> {
        let j = &self.joints;
        let (sa, ca) = j.abd.sin_cos();
        let (sf, cf) = (j.mpj + j.pij + j.dij).sin_cos();
        Matrix3::new(ca, 0.0, sa, 0.0, 1.0, 0.0, -sa, 0.0, ca) * Matrix3::new(cf, -sf, 0.0, sf, cf, 0.0, 0.0, 0.0, 1.0)
    }
}

/// Inverse kinematics of the index, middle, ring or little finger (Sec. 4.3.1): the
/// joint angles, with DIJ = 2/3 PIJ, that put the fingertip at `tip` (base frame, mm).
/// `last_abd` is the abduction to keep when it is indeterminate.
pub fn finger_ik(model: &HandModel, f: Finger, tip: &Point3<f64>, last_abd: f64) -> Result<FingerIk, IkError> {
    let k = f.parallel_index().expect("finger_ik is for the parallel fingers; see thumb_ik");
    if !(tip.x.is_finite() && tip.y.is_finite() && tip.z.is_finite()) {
        return Err(IkError::NotFinite { finger: f });
    }
    let p = model.profile().finger(f);
    let [_, l1, l2, l3] = p.lengths; // the three phalanges (the thesis's L1..L3 of Sec. 4.3)
    let (abd, u, v, degenerate) = finger_plane(model, f, tip, last_abd);
    let r2 = u * u + v * v;
    let alpha = v.atan2(u); // Eq. 4-27
    let full = l1 + l2 + l3;
    let unreachable = |why: String| IkError::Unreachable { finger: f, tip: *tip, why };
    if r2 > full * full * (1.0 + 1e-12) {
        return Err(unreachable(format!(
            "{:.3} mm from the knuckle, beyond the finger's reach of {:.3} mm",
            r2.sqrt(),
            full
        )));
    }
    let gmax = model.gamma_max[k];
    let r2_min = reach_sq(l1, l2, l3, gmax);
    if r2 < r2_min * (1.0 - 1e-12) {
        return Err(unreachable(format!(
            "{:.3} mm from the knuckle, closer than the fully flexed reach of {:.3} mm",
            r2.sqrt(),
            r2_min.sqrt()
        )));
    }
    let g = solve_gamma(l1, l2, l3, r2, gmax);
    let (pij, dij) = (3.0 * g, 2.0 * g); // Eq. 4-34
                                         // Eq. 4-36 (corrected): MPJ = α minus the angle between the first phalanx and r,
                                         // taken here as the argument of the planar chain so that no acos loses precision.
    let cx = l1 + l2 * pij.cos() + l3 * (pij + dij).cos();
    let cy = l2 * pij.sin() + l3 * (pij + dij).sin();
    let mut mpj = alpha - cy.atan2(cx);
    if mpj > std::f64::consts::PI {
        mpj -= std::f64::consts::TAU;
    } else if mpj <= -std::f64::consts::PI {
        mpj += std::f64::consts::TAU;
    }
    Ok(FingerIk { joints: FingerJoints { abd, mpj, pij, dij }, degenerate })
}

/// [`finger_ik`] for a finger whose DIJ is `dij_per_pij` times its PIJ instead of the
/// model's 2/3 (Eq. 4-24 holds on average; a real finger's ratio varies from person to
/// person and grasp to grasp, 0.5–0.9). The same construction (Eq. 4-25..4-36): the
/// abduction from the tip's direction, PIJ = φ from the planar reach
/// |l1 + l2 e^{iφ} + l3 e^{i(1 + k)φ}| = |r| on the first branch where it shrinks with φ,
/// MPJ from the angle of r. At k = 2/3 it is [`finger_ik`].
pub fn finger_ik_ratio(
    model: &HandModel,
    f: Finger,
    tip: &Point3<f64>,
    last_abd: f64,
    dij_per_pij: f64,
) -> Result<FingerIk, IkError> {
    let k = dij_per_pij;
    if !(k.is_finite() && (0.0..=2.0).contains(&k)) {
        return Err(IkError::Unreachable {
            finger: f,
            tip: *tip,
            why: format!("a DIJ/PIJ ratio of {k} is outside 0..2"),
        });
    }
    let Some(_) = f.parallel_index() else {
        return Err(IkError::Unreachable { finger: f, tip: *tip, why: "the thumb has no DIJ".into() });
    };
    if !(tip.x.is_finite() && tip.y.is_finite() && tip.z.is_finite()) {
        return Err(IkError::NotFinite { finger: f });
    }
    let [_, l1, l2, l3] = model.profile().finger(f).lengths;
    let (abd, u, v, degenerate) = finger_plane(model, f, tip, last_abd);
    let r2 = u * u + v * v;
    let reach = |phi: f64| {
        let (cx, cy) = chain(l1, l2, l3, phi, k);
        cx * cx + cy * cy
    };
    // The first branch: φ from 0 to where the reach stops shrinking (at most π).
    let n = 400;
    let mut phi_max = std::f64::consts::PI;
    let mut prev = reach(0.0);
    for i in 1..=n {
        let phi = std::f64::consts::PI * i as f64 / n as f64;
        let r = reach(phi);
        if r >= prev {
            phi_max = std::f64::consts::PI * (i - 1) as f64 / n as f64;
            break;
        }
        prev = r;
    }
    let unreachable = |why: String| IkError::Unreachable { finger: f, tip: *tip, why };
    let full = l1 + l2 + l3;
    if r2 > full * full * (1.0 + 1e-12) {
        return Err(unreachable(format!(
            "{:.3} mm from the knuckle, beyond the finger's reach of {:.3} mm",
            r2.sqrt(),
            full
        )));
    }
    if r2 < reach(phi_max) * (1.0 - 1e-12) {
        return Err(unreachable(format!(
            "{:.3} mm from the knuckle, closer than the fully flexed reach of {:.3} mm",
            r2.sqrt(),
            reach(phi_max).sqrt()
        )));
    }
    // Bisection on the decreasing reach: 80 halvings of π leave < 1e-23 rad.
    let (mut lo, mut hi) = (0.0, phi_max);
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if reach(mid) > r2 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let pij = 0.5 * (lo + hi);
    let dij = k * pij;
    let (cx, cy) = chain(l1, l2, l3, pij, k);
    let mut mpj = v.atan2(u) - cy.atan2(cx); // Eq. 4-27, 4-36
    if mpj > std::f64::consts::PI {
        mpj -= std::f64::consts::TAU;
    } else if mpj <= -std::f64::consts::PI {
        mpj += std::f64::consts::TAU;
    }
    Ok(FingerIk { joints: FingerJoints { abd, mpj, pij, dij }, degenerate })
}

/// The finger's abduction toward `tip` (Eq. 4-25, corrected sign: a positive abduction
/// turns the finger toward −z; `last_abd` where it is indeterminate, straight above the
/// knuckle) and the tip in the abducted finger's plane: u along the abducted x axis
/// (cos, 0, −sin), v along y. Returns (abd, u, v, degenerate).
fn finger_plane(model: &HandModel, f: Finger, tip: &Point3<f64>, last_abd: f64) -> (f64, f64, f64, bool) {
    let p = model.profile().finger(f);
    let [l0, l1, l2, l3] = p.lengths;
    let d = tip.coords - Vector3::new(l0, 0.0, p.base_z);
    let h = d.x.hypot(d.z);
    let degenerate = h < 1e-9 * (1.0 + l1 + l2 + l3);
    let abd = if degenerate {
        last_abd
    } else if d.x == 0.0 {
        -std::f64::consts::FRAC_PI_2 * d.z.signum()
    } else {
        (-d.z / d.x).atan()
    };
    let (sa, ca) = abd.sin_cos();
    (abd, d.x * ca - d.z * sa, d.y, degenerate)
}

/// The planar chain l1 + l2 e^{iφ} + l3 e^{i(1 + k)φ} (the phalanges in the finger's
/// plane, MPJ = 0).
fn chain(l1: f64, l2: f64, l3: f64, phi: f64, k: f64) -> (f64, f64) {
    let (s1, c1) = phi.sin_cos();
    let (s2, c2) = ((1.0 + k) * phi).sin_cos();
    (l1 + l2 * c1 + l3 * c2, l2 * s1 + l3 * s2)
}

/// The unique γ in [0, γ_max] with reach_sq(γ) = r2 (reach_sq is decreasing there):
/// Newton steps kept inside a shrinking bracket.
fn solve_gamma(l1: f64, l2: f64, l3: f64, r2: f64, gmax: f64) -> f64 {
    let g_of = |g: f64| reach_sq(l1, l2, l3, g) - r2;
    let (mut lo, mut hi) = (0.0_f64, gmax);
    if g_of(lo) <= 0.0 {
        return 0.0;
    }
    if g_of(hi) >= 0.0 {
        return hi;
    }
    // Near γ = 0 the reach is quadratic in γ: start from that estimate.
    let c = 9.0 * l1 * l2 + 25.0 * l1 * l3 + 4.0 * l2 * l3;
    let mut g = (g_of(0.0) / c).sqrt().clamp(lo, hi);
    for _ in 0..60 {
        let fg = g_of(g);
        if fg > 0.0 {
            lo = g;
        } else {
            hi = g;
        }
        let dg = reach_sq_dg(l1, l2, l3, g);
        let mut next = if dg < 0.0 { g - fg / dg } else { f64::NAN };
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        // Newton converges quadratically: a step of 1e-14 rad leaves an error far below
        // it. (Waiting for a zero step would dither at the last bit.)
        if (next - g).abs() <= 1e-14 || hi - lo <= 1e-15 {
            return next;
        }
        g = next;
    }
    g
}

/// Options of the thumb IK.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThumbIkOptions {
    /// Accept when the tip is within this distance of the target (mm).
    pub tolerance_mm: f64,
    /// Iteration cap.
    pub max_iterations: usize,
}

impl Default for ThumbIkOptions {
    fn default() -> Self {
        ThumbIkOptions { tolerance_mm: 1e-9, max_iterations: 200 }
    }
}

/// A thumb IK result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThumbIk {
    pub joints: ThumbJoints,
    /// Distance left between the tip and the target (mm).
    pub residual_mm: f64,
    pub iterations: usize,
}

/// Thumb inverse kinematics: the posture nearest `reference` (in the sensed joints
/// TR, ABD, MPJ, IJ; MCtwist follows the sensor model) whose tip is at `tip`.
///
/// Each iteration is a damped least-squares step toward the target plus the
/// reference pulled in through the null space of the tip Jacobian, so the result is
/// the constrained minimiser of ‖q − q_ref‖ (locally). `data` is scratch space; its
/// thumb frames and joints are left at the last posture tried (the answer, on success).
pub fn thumb_ik(
    model: &HandModel,
    tip: &Point3<f64>,
    reference: &ThumbJoints,
    opts: &ThumbIkOptions,
    data: &mut HandData,
) -> Result<ThumbIk, IkError> {
    let p = model.profile();
    thumb_ik_with(model, &|tr, abd| thumb_mctwist_of(p, tr, abd), tip, reference, opts, data)
}

/// [`thumb_ik`] for a thumb whose MCtwist is another function of TR and ABD than the
/// sensor model's: `twist(tr, abd)` returns (MCtwist, ∂/∂TR, ∂/∂ABD), or `None` where it
/// is undefined. A real thumb's pronation is not exactly linear in its sensors; this is
/// how a simulated hand that departs from the model places its thumb.
pub fn thumb_ik_with(
    model: &HandModel,
    twist: &dyn Fn(f64, f64) -> Option<(f64, f64, f64)>,
    tip: &Point3<f64>,
    reference: &ThumbJoints,
    opts: &ThumbIkOptions,
    data: &mut HandData,
) -> Result<ThumbIk, IkError> {
    let finger = Finger::Thumb;
    if !(tip.x.is_finite() && tip.y.is_finite() && tip.z.is_finite()) {
        return Err(IkError::NotFinite { finger });
    }
    let unreachable = |why: String| IkError::Unreachable { finger, tip: *tip, why };
    let q_ref = Vector4::new(reference.tr, reference.abd, reference.mpj, reference.ij);
    let mut q = q_ref;
    let joints_of = |q: &Vector4<f64>| -> Option<(ThumbJoints, f64, f64)> {
        let (tw, dtr, dabd) = twist(q[0], q[1])?;
        Some((ThumbJoints { tr: q[0], abd: q[1], mctwist: tw, mpj: q[2], ij: q[3] }, dtr, dabd))
    };
    let Some(_) = joints_of(&q) else {
        return Err(unreachable("the thumb's TR/ABD gain matrix is singular".into()));
    };
    let lsum: f64 = model.profile().thumb.lengths.iter().sum();
    // Below this smallest eigenvalue of J Jᵀ the thumb is near a singularity: damp.
    let near_singular = (1e-6 * lsum).powi(2);
    // The redundancy is one-dimensional: along the null vector n of the tip Jacobian
    // the reference's pull s = n·(q_ref − q) must vanish (first-order optimality of
    // min ‖q − q_ref‖² on the tip constraint). s is driven to zero by secant steps,
    // which account for the constraint's curvature that a plain projection ignores.
    let mut prev: Option<(Vector4<f64>, f64, f64)> = None; // (n, s, t) of the last step
    for it in 0..opts.max_iterations {
        let Some((j, dtr, dabd)) = joints_of(&q) else { break };
        thumb_forward_kinematics(model, data, &j);
        let e = tip.coords - data.thumb[4].translation.vector;
        let err = e.norm();
        let jq = thumb_sensed_jacobian(&thumb_joint_jacobian(model, data), dtr, dabd);
        let jjt = jq * jq.transpose();
        // Bounded: the eigen solver is iterative.
        let Some(eig) = nalgebra::SymmetricEigen::try_new(jjt, f64::EPSILON, 1000) else { break };
        let min_eig = eig.eigenvalues.min();
        let damping = if min_eig > near_singular { 0.0 } else { near_singular };
        let Some(inv) = (jjt + Matrix3::identity() * damping).try_inverse() else { break };
        let pinv = jq.transpose() * inv;
        let mut n = null_vector(&jq);
        if let Some((pn, _, _)) = prev {
            if n.dot(&pn) < 0.0 {
                n = -n;
            }
        }
        let s = n.dot(&(q_ref - q));
        if err <= opts.tolerance_mm && s.abs() <= 1e-10 {
            return Ok(ThumbIk { joints: j, residual_mm: err, iterations: it });
        }
        // s(t) ≈ s − h·t along n; h = 1 without curvature, else its secant estimate.
        let h = match prev {
            Some((_, s0, t0)) if t0.abs() > 1e-14 => ((s0 - s) / t0).clamp(0.05, 20.0),
            _ => 1.0,
        };
        let t = s / h;
        let mut step = pinv * e + n * t;
        let norm = step.norm();
        if norm > 0.3 {
            step *= 0.3 / norm; // stay where the linearisation holds
        }
        prev = Some((n, s, t * (0.3 / norm).min(1.0)));
        q += step;
        if !q.iter().all(|v| v.is_finite()) {
            break;
        }
    }
    // The pull has not fully settled: polish the tip alone with Gauss–Newton steps.
    let mut err = f64::INFINITY;
    for _ in 0..30 {
        let Some((j, dtr, dabd)) = joints_of(&q) else { break };
        thumb_forward_kinematics(model, data, &j);
        let e = tip.coords - data.thumb[4].translation.vector;
        err = e.norm();
        if err <= opts.tolerance_mm {
            return Ok(ThumbIk { joints: j, residual_mm: err, iterations: opts.max_iterations });
        }
        let jq = thumb_sensed_jacobian(&thumb_joint_jacobian(model, data), dtr, dabd);
        let jjt = jq * jq.transpose() + Matrix3::identity() * near_singular;
        let Some(inv) = jjt.try_inverse() else { break };
        let mut step = jq.transpose() * inv * e;
        let n = step.norm();
        if n > 0.3 {
            step *= 0.3 / n;
        }
        q += step;
        if !q.iter().all(|v| v.is_finite()) {
            break;
        }
    }
    Err(unreachable(format!("the nearest thumb posture leaves the tip {err:.3} mm away")))
}

/// The unit null vector of a full-rank 3 × 4 Jacobian: its signed 3 × 3 minors (the
/// four-dimensional cross product of the three rows). Zero when the rank drops.
fn null_vector(j: &Matrix3x4<f64>) -> Vector4<f64> {
    const KEEP: [[usize; 3]; 4] = [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]];
    let minor = |k: usize| {
        let [a, b, c] = KEEP[k];
        Matrix3::from_columns(&[j.column(a), j.column(b), j.column(c)]).determinant()
    };
    let n = Vector4::new(minor(0), -minor(1), minor(2), -minor(3));
    let len = n.norm();
    if len > 0.0 {
        n / len
    } else {
        n
    }
}
