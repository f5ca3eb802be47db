//! The virtual hand (Sec. 6.2): the hand model that touches the object, kept apart
//! from the commanded hand that the glove measures.
//!
//! Its fingers are cylispheres — capsules of radius r over the bones between the joint
//! frames — of which only the fingertip's spherical cap (radius r about the fingertip
//! point) touches the object (`scene-and-trajectory.md`); the other capsules are for
//! display. Its posture comes from the inverse kinematics of Sec. 4.3 for the virtual
//! fingertip point: unique for the index..pinky (DIJ = 2/3 PIJ), and for the redundant
//! thumb the posture nearest a reference (the previous virtual posture).

use nalgebra::{Matrix3, Point3, Vector3};
use waldo_hand::{Finger, FingerJoints, HandData, HandJoints, HandModel, ThumbIkOptions, ThumbJoints};

/// The parallel fingers' inverse kinematics of Sec. 4.3.1 (the same equations and the
/// same root as `HandModel::finger_ik`: abduction from Eq. 4-25 with the ERRATA sign,
/// DIJ = 2/3 PIJ, the unique γ = PIJ/3 of Eq. 4-31 on the range where the reach
/// shrinks, then MPJ), with the tip frame's orientation Ry(abd)·Rz(mpj + pij + dij)
/// from the same solve. The rolling search calls it several times per finger and
/// record; this version stops its Newton iteration at 1e-14 rad instead of dithering at
/// the last bit, about ten times faster (the tests check it against `finger_ik`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FingerSolver {
    /// Per parallel finger: phalanges l1..l3, knuckle (L1, base_z), γ_max, the squared
    /// reach at γ_max.
    fingers: [[f64; 7]; 4],
}

#[inline]
fn reach(l: &[f64; 7], g: f64) -> (f64, f64, (f64, f64), (f64, f64)) {
    let (s2, c2) = (2.0 * g).sin_cos();
    let (s3, c3) = (3.0 * g).sin_cos();
    let (s5, c5) = (5.0 * g).sin_cos();
    let (l1, l2, l3) = (l[0], l[1], l[2]);
    let r2 = l1 * l1 + l2 * l2 + l3 * l3 + 2.0 * l1 * l2 * c3 + 2.0 * l1 * l3 * c5 + 2.0 * l2 * l3 * c2;
    let d = -6.0 * l1 * l2 * s3 - 10.0 * l1 * l3 * s5 - 4.0 * l2 * l3 * s2;
    (r2, d, (s3, c3), (s5, c5))
}

impl FingerSolver {
    /// Precompute for a hand model.
    pub fn new(model: &HandModel) -> Self {
        let mut fingers = [[0.0; 7]; 4];
        for (k, f) in Finger::PARALLEL.iter().enumerate() {
            let p = model.profile().finger(*f);
            let l = [p.lengths[1], p.lengths[2], p.lengths[3], p.lengths[0], p.base_z, 0.0, 0.0];
            // γ_max: the first γ where the reach stops shrinking (capped at π/3).
            let cap = std::f64::consts::FRAC_PI_3;
            let mut gmax = cap;
            let mut prev = 1e-9;
            for i in 1..=600 {
                let g = cap * i as f64 / 600.0;
                if reach(&l, g).1 >= 0.0 {
                    let (mut lo, mut hi) = (prev, g);
                    for _ in 0..80 {
                        let mid = 0.5 * (lo + hi);
                        if reach(&l, mid).1 < 0.0 {
                            lo = mid;
                        } else {
                            hi = mid;
                        }
                    }
                    gmax = lo;
                    break;
                }
                prev = g;
            }
            let mut row = l;
            row[5] = gmax;
            row[6] = reach(&l, gmax).0;
            fingers[k] = row;
        }
        FingerSolver { fingers }
    }

    /// Joints and tip orientation (base frame) for the tip point `tip` of parallel
    /// finger `f`, or `None` when it is out of reach.
    pub fn solve(&self, f: Finger, tip: &Point3<f64>, last_abd: f64) -> Option<(Matrix3<f64>, FingerJoints)> {
        let k = f.parallel_index()?;
        let l = &self.fingers[k];
        let (l1, l2, l3) = (l[0], l[1], l[2]);
        let d = tip.coords - Vector3::new(l[3], 0.0, l[4]);
        let h = d.x.hypot(d.z);
        let abd = if h < 1e-9 * (1.0 + l1 + l2 + l3) {
            last_abd
        } else if d.x == 0.0 {
            -std::f64::consts::FRAC_PI_2 * d.z.signum()
        } else {
            (-d.z / d.x).atan() // Eq. 4-25 (ERRATA sign)
        };
        let (sa, ca) = abd.sin_cos();
        let u = d.x * ca - d.z * sa;
        let v = d.y;
        let r2 = u * u + v * v;
        let full = l1 + l2 + l3;
        if !(r2 <= full * full * (1.0 + 1e-12)) || r2 < l[6] * (1.0 - 1e-12) {
            return None;
        }
        // Eq. 4-31: reach²(γ) = r², decreasing on [0, γ_max]: bracketed Newton.
        let (mut lo, mut hi) = (0.0, l[5]);
        let f0 = reach(l, 0.0).0 - r2;
        let mut g = if f0 <= 0.0 {
            0.0
        } else {
            let c = 9.0 * l1 * l2 + 25.0 * l1 * l3 + 4.0 * l2 * l3;
            (f0 / c).sqrt().clamp(lo, hi)
        };
        let mut ev = reach(l, g);
        if f0 > 0.0 {
            for _ in 0..40 {
                let fg = ev.0 - r2;
                if fg > 0.0 {
                    lo = g;
                } else {
                    hi = g;
                }
                let mut next = if ev.1 < 0.0 { g - fg / ev.1 } else { f64::NAN };
                if !(next >= lo && next <= hi) {
                    next = 0.5 * (lo + hi);
                }
                let done = (next - g).abs() <= 1e-14;
                g = next;
                ev = reach(l, g);
                if done {
                    break;
                }
            }
        }
        let (pij, dij) = (3.0 * g, 2.0 * g);
        let ((s3, c3), (s5, c5)) = (ev.2, ev.3);
        let cx = l1 + l2 * c3 + l3 * c5;
        let cy = l2 * s3 + l3 * s5;
        let mut mpj = v.atan2(u) - cy.atan2(cx); // Eq. 4-36 (ERRATA), as in finger_ik
        if mpj > std::f64::consts::PI {
            mpj -= std::f64::consts::TAU;
        } else if mpj <= -std::f64::consts::PI {
            mpj += std::f64::consts::TAU;
        }
        // The tip frame: Ry(abd) · Rz(mpj + pij + dij) (A-21..A-25).
        let (sf, cf) = (mpj + pij + dij).sin_cos();
        let ry = Matrix3::new(ca, 0.0, sa, 0.0, 1.0, 0.0, -sa, 0.0, ca);
        let rz = Matrix3::new(cf, -sf, 0.0, sf, cf, 0.0, 0.0, 0.0, 1.0);
        Some((ry * rz, FingerJoints { abd, mpj, pij, dij }))
    }
}

/// The fingertip orientation (base frame) and posture that put `f`'s tip at `tip`,
/// or `None` when it is out of reach. `reference` supplies the thumb's reference posture
/// and the abduction kept at a degenerate parallel-finger target; `scratch` is the
/// thumb IK's workspace.
pub fn place_tip(
    model: &HandModel,
    solver: &FingerSolver,
    f: Finger,
    tip: &Point3<f64>,
    reference: &HandJoints,
    thumb_opts: &ThumbIkOptions,
    scratch: &mut HandData,
) -> Option<(Matrix3<f64>, Posture)> {
    match f.parallel_index() {
        None => {
            let ik = model.thumb_ik(tip, &reference.thumb, thumb_opts, scratch).ok()?;
            // thumb_ik leaves the frames of its answer in `scratch`.
            let rot = *scratch.thumb[4].rotation.matrix();
            Some((rot, Posture::Thumb(ik.joints)))
        }
        Some(k) => {
            let (rot, joints) = solver.solve(f, tip, reference.fingers[k].abd)?;
            Some((rot, Posture::Finger(joints)))
        }
    }
}

/// One digit's joint angles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Posture {
    Thumb(ThumbJoints),
    Finger(FingerJoints),
}

impl Posture {
    /// Write these angles into a whole-hand posture.
    pub fn store(&self, f: Finger, into: &mut HandJoints) {
        match (self, f.parallel_index()) {
            (Posture::Thumb(j), None) => into.thumb = *j,
            (Posture::Finger(j), Some(k)) => into.fingers[k] = *j,
            _ => {}
        }
    }
}

/// A capsule: the segment from `a` to `b` swept by a ball of `radius`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Capsule {
    pub a: Point3<f64>,
    pub b: Point3<f64>,
    pub radius: f64,
}

/// The cylisphere fingers of a posture (Sec. 6.2): per digit, thumb first, the capsules
/// over its bones from the base — for the thumb TR→ABD→MPJ→IJ→tip, for the others the
/// metacarpal (base → knuckle) and the three phalanges. The last capsule of each digit
/// ends in the fingertip cap, the only part that touches the object.
pub fn cylispheres(model: &HandModel, joints: &HandJoints, r: f64, data: &mut HandData) -> [[Capsule; 4]; 5] {
    model.forward(data, joints);
    let o = |fr: &waldo_hand::Frame| Point3::from(fr.translation.vector);
    let cap = |a, b| Capsule { a, b, radius: r };
    let t = &data.thumb;
    let mut out = [[cap(Point3::origin(), Point3::origin()); 4]; 5];
    out[0] = [cap(o(&t[0]), o(&t[1])), cap(o(&t[1]), o(&t[2])), cap(o(&t[2]), o(&t[3])), cap(o(&t[3]), o(&t[4]))];
    for k in 0..4 {
        let fr = &data.fingers[k];
        let base = Point3::new(0.0, 0.0, fr[0].translation.vector.z);
        out[k + 1] = [cap(base, o(&fr[0])), cap(o(&fr[1]), o(&fr[2])), cap(o(&fr[2]), o(&fr[3])), cap(o(&fr[3]), o(&fr[4]))];
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use waldo_hand::HandProfile;

    #[test]
    fn the_fast_finger_solver_is_finger_ik() {
        let model = HandModel::new(HandProfile::default());
        let solver = FingerSolver::new(&model);
        let mut data = HandData::new();
        let mut checked = 0;
        for f in Finger::PARALLEL {
            for i in 0..400 {
                let t = i as f64 * 0.61803398875;
                let j = FingerJoints { abd: 0.5 * (t * 1.3).sin(), mpj: 0.7 + 0.8 * (t * 0.7).sin(), pij: 0.9 + 0.8 * (t * 1.1).cos(), dij: 0.0 };
                let j = FingerJoints { dij: j.pij * 2.0 / 3.0, pij: j.pij.max(0.0), ..j };
                let mut hj = HandJoints::default();
                hj.fingers[f.parallel_index().unwrap()] = j;
                model.forward(&mut data, &hj);
                let tip = data.tip(f);
                let Ok(ik) = model.finger_ik(f, &tip, 0.0) else { continue };
                let frame = waldo_hand::ik::finger_tip_frame(&model, f, &ik.joints);
                let (rot, fast) = solver.solve(f, &tip, 0.0).expect("reachable for finger_ik, so for this");
                let a = ik.joints.to_array();
                let b = fast.to_array();
                for k in 0..4 {
                    assert!((a[k] - b[k]).abs() < 1e-9, "{f} {k}: {} vs {}", a[k], b[k]);
                }
                assert!((frame.rotation.matrix() - rot).norm() < 1e-9);
                checked += 1;
            }
        }
        assert!(checked > 1000);
        assert!(solver.solve(Finger::Index, &Point3::new(400.0, 0.0, 0.0), 0.0).is_none());
    }
}
