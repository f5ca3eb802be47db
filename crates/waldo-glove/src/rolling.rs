//! Pure rolling of the true fingertips on a moving object, integrated with fine steps.
//!
//! Each fingertip is a sphere of radius r about the fingertip point (`docs/formats.md`,
//! scene). For a finger in rolling contact the material point of the fingertip at the
//! contact must move with the material point of the object there (the no-slip velocity
//! constraint of Sec. 6.3.4, of which Montana's contact equations are the coordinate
//! form):
//!
//! ```text
//!   J_p q̇ + (J_ω q̇) × (c − p) = v_o + ω_o × (c − o),      c = p − r n
//! ```
//!
//! with p the fingertip point, n the object's outward normal at the contact, (v_o, ω_o)
//! the object's twist. Three equations: a parallel finger (3 DoF with DIJ = 2/3 PIJ) is
//! determined, the thumb (4 DoF) takes the minimum-norm rate plus a slow pull toward a
//! reference posture through the null space. The normal row keeps the fingertip at
//! distance r; a weak Baumgarte term removes the integrator's drift. Integrated with
//! classical Runge–Kutta at a fixed step, so halving the step shows convergence; the
//! tracker's large-step approximation (Eq. 6-7..6-14) is a different computation.

use nalgebra::{Isometry3, Matrix3, Matrix3x4, Point3, UnitQuaternion, Vector3, Vector4};
use waldo_hand::{
    finger_angular_jacobian, finger_forward_kinematics, finger_joint_jacobian, thumb_angular_jacobian,
    thumb_forward_kinematics, thumb_joint_jacobian, thumb_sensed_jacobian, Finger, HandData,
};
use waldo_scene::{Shape, Surface};

use crate::digit::solve_rates;
use crate::true_hand::TrueHand;

/// An object motion: pose (base frame) as a smooth function of time.
pub(crate) type PoseFn<'a> = dyn Fn(f64) -> Isometry3<f64> + 'a;

/// The object's twist at t: velocity of its frame origin and angular velocity, base
/// frame (central differences of the smooth pose function).
pub(crate) fn twist(pose: &PoseFn<'_>, t: f64) -> (Vector3<f64>, Vector3<f64>) {
    const H: f64 = 1e-5;
    let (a, b) = (pose(t - H), pose(t + H));
    let v = (b.translation.vector - a.translation.vector) / (2.0 * H);
    let dq: UnitQuaternion<f64> = b.rotation * a.rotation.inverse();
    (v, dq.scaled_axis() / (2.0 * H))
}

#[inline]
fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// The tip of one digit at q and how it moves with q̇: the fingertip point, the tip
/// frame's rotation, and the linear and angular Jacobians in q, the hand's Jacobians
/// in the joints times ∂joints/∂q (the chain rule through the reduced coordinates).
#[derive(Debug, Clone, Copy)]
pub(crate) struct TipMotion {
    pub tip: Point3<f64>,
    pub rot: Matrix3<f64>,
    /// ∂tip/∂q (columns beyond the digit's q length are zero).
    pub jp: Matrix3x4<f64>,
    /// Angular velocity of the tip frame per unit q̇.
    pub jw: Matrix3x4<f64>,
}

/// The tip of digit f at q and its Jacobians in q.
pub(crate) fn tip_motion(hand: &TrueHand, f: Finger, q: &Vector4<f64>) -> TipMotion {
    let model = hand.model;
    let mut data = HandData::new();
    let (jp, jw) = match f.parallel_index() {
        None => {
            // MCtwist rides on TR and ABD (A-12..A-16 through the sensor model, and the
            // hand's own bend).
            let (j, dtr, dabd) = hand.thumb_joints(q);
            thumb_forward_kinematics(model, &mut data, &j);
            let jp = thumb_sensed_jacobian(&thumb_joint_jacobian(model, &data), dtr, dabd);
            (jp, thumb_sensed_jacobian(&thumb_angular_jacobian(model, &data), dtr, dabd))
        }
        Some(k) => {
            // DIJ = k PIJ, the finger's own ratio (2/3 in the model, A-31..A-34). The
            // flexion axes are one direction, so the angular column of PIJ and DIJ
            // together is (1 + k) times the PIJ axis.
            let ratio = hand.ratio(k);
            finger_forward_kinematics(model, &mut data, f, &hand.finger_joints(k, q));
            let (j, w) = (finger_joint_jacobian(model, &data, f), finger_angular_jacobian(model, &data, f));
            let jp = Matrix3x4::from_columns(&[
                j.column(0).into_owned(),
                j.column(1).into_owned(),
                j.column(2) + j.column(3) * ratio,
                Vector3::zeros(),
            ]);
            let jw = Matrix3x4::from_columns(&[
                w.column(0).into_owned(),
                w.column(1).into_owned(),
                w.column(2) * (1.0 + ratio),
                Vector3::zeros(),
            ]);
            (jp, jw)
        }
    };
    TipMotion { tip: data.tip(f), rot: *data.tip_frame(f).rotation.matrix(), jp, jw }
}

/// Settings of the rolling integrator.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Rolling<'a> {
    pub hand: TrueHand<'a>,
    /// The object (a scripted shape).
    pub shape: Shape,
    /// Fingertip radius r.
    pub r: f64,
    /// The thumb's reference posture and the rate of its null-space pull (1/s).
    pub thumb_ref: Vector4<f64>,
    pub thumb_pull: f64,
    /// Baumgarte rate on the distance error (1/s).
    pub stab: f64,
}

/// Where a rolling contact is: the contact point in the object frame and in the tip
/// frame, and the fingertip point's distance error from r.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ContactPoint {
    pub on_object: Point3<f64>,
    pub on_tip: Vector3<f64>,
    /// Distance of the fingertip point from the surface minus r.
    pub gap: f64,
}

impl Rolling<'_> {
    /// The contact of digit f at q against the object at `pose`.
    pub(crate) fn contact(&self, f: Finger, q: &Vector4<f64>, pose: &Isometry3<f64>) -> ContactPoint {
        let k = tip_motion(&self.hand, f, q);
        let at = self.shape.closest_posed(pose, &k.tip);
        let c = k.tip - at.normal * self.r;
        ContactPoint {
            on_object: pose.inverse_transform_point(&c),
            on_tip: k.rot.transpose() * (c - k.tip),
            gap: at.distance - self.r,
        }
    }

    /// q̇ of a rolling digit at time t (the no-slip constraint above).
    pub(crate) fn rates(
        &self,
        f: Finger,
        q: &Vector4<f64>,
        pose: &Isometry3<f64>,
        tw: &(Vector3<f64>, Vector3<f64>),
    ) -> Result<Vector4<f64>, String> {
        let k = tip_motion(&self.hand, f, q);
        let at = self.shape.closest_posed(pose, &k.tip);
        let (n, d) = (at.normal, at.distance);
        let lever = -n * self.r; // c − p
        let c = k.tip + lever;
        let (v, w) = tw;
        let o = pose.translation.vector;
        let v_obj = v + w.cross(&(c.coords - o));
        let b = v_obj - n * (self.stab * (d - self.r));
        // The fingertip's material velocity at c: J_p q̇ + ω × lever = (J_p − [lever]× J_ω) q̇.
        let a = k.jp - skew(&lever) * k.jw;
        let null = (self.thumb_ref - q) * self.thumb_pull;
        solve_rates(f, &a, &b, &null).ok_or_else(|| format!("the {f}'s contact Jacobian is singular"))
    }

    /// One classical Runge–Kutta step of length h from t for the rolling digits.
    pub(crate) fn rk4_step(
        &self,
        pose: &PoseFn<'_>,
        t: f64,
        h: f64,
        digits: &[Finger],
        qs: &mut [Vector4<f64>],
    ) -> Result<(), String> {
        let eval = |q: &Vector4<f64>, f: Finger, ps: &Isometry3<f64>, tw: &(Vector3<f64>, Vector3<f64>)| {
            self.rates(f, q, ps, tw)
        };
        let (p0, p1, p2) = (pose(t), pose(t + 0.5 * h), pose(t + h));
        let (w0, w1, w2) = (twist(pose, t), twist(pose, t + 0.5 * h), twist(pose, t + h));
        for (i, &f) in digits.iter().enumerate() {
            let q = qs[i];
            let k1 = eval(&q, f, &p0, &w0)?;
            let k2 = eval(&(q + k1 * (0.5 * h)), f, &p1, &w1)?;
            let k3 = eval(&(q + k2 * (0.5 * h)), f, &p1, &w1)?;
            let k4 = eval(&(q + k3 * h), f, &p2, &w2)?;
            let next = q + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
            if !next.iter().all(|v| v.is_finite()) {
                return Err(format!("the {f}'s rolling diverged at t = {t:.3} s"));
            }
            qs[i] = next;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::digit::{finger_q, q_len};
    use nalgebra::Translation3;
    use waldo_hand::{finger_ik, HandModel, HandProfile};
    use waldo_scene::Sphere;

    /// A single index fingertip rolling on a sphere that turns about an axis through
    /// its centre: the fingertip stays at r and the contact travels equal distances on
    /// both surfaces; halving the step changes the result by little.
    #[test]
    fn a_rolling_fingertip_stays_on_and_does_not_slip() {
        let model = HandModel::new(HandProfile::default());
        let hand = TrueHand::new(&model, crate::true_hand::HandQuirks::model());
        let f = Finger::Index;
        let q0 = finger_q(&finger_ik(&model, f, &Point3::new(120.0, 45.0, -5.0), 0.0).unwrap().joints);
        let k0 = tip_motion(&hand, f, &q0);
        // Put a sphere of radius 25 touching the tip's pad side.
        let pad = k0.rot.column(1).into_owned();
        let centre = k0.tip - pad * 33.0;
        let pose = move |t: f64| {
            let rot = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.25 * (3.0 * t).sin())
                * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.1 * t);
            Isometry3::from_parts(Translation3::from(centre.coords + Vector3::new(3.0 * t, 0.0, -2.0 * t)), rot)
        };
        let run = |n: usize| -> (Vector4<f64>, f64, f64, f64) {
            let roll = Rolling {
                hand,
                shape: Shape::Sphere(Sphere { radius: 25.0 }),
                r: 8.0,
                thumb_ref: Vector4::zeros(),
                thumb_pull: 0.0,
                stab: 20.0,
            };
            let mut qs = [q0];
            let h = 1.0 / n as f64;
            let mut prev = roll.contact(f, &qs[0], &pose(0.0));
            let (mut so, mut st, mut gap) = (0.0, 0.0, 0.0f64);
            for i in 0..n {
                roll.rk4_step(&pose, i as f64 * h, h, &[f], &mut qs).unwrap();
                let c = roll.contact(f, &qs[0], &pose((i + 1) as f64 * h));
                so += (c.on_object - prev.on_object).norm();
                st += (c.on_tip - prev.on_tip).norm();
                gap = gap.max(c.gap.abs());
                prev = c;
            }
            (qs[0], so, st, gap)
        };
        let (qa, so, st, gap) = run(1000);
        let (qb, _, _, _) = run(2000);
        let (tip_a, tip_b) = (tip_motion(&hand, f, &qa).tip, tip_motion(&hand, f, &qb).tip);
        assert!(gap < 1e-6, "gap {gap}");
        assert!(so > 2.0, "the contact should travel: {so}");
        assert!((so - st).abs() / so < 1e-3, "object {so} vs tip {st}");
        assert!((tip_a - tip_b).norm() < 1e-6, "step halving moved the tip {}", (tip_a - tip_b).norm());
        assert_eq!(q_len(f), 3);
    }

    fn fd_check(hand: &TrueHand, f: Finger, q: Vector4<f64>) {
        let k = tip_motion(hand, f, &q);
        let h = 1e-6;
        for i in 0..q_len(f) {
            let mut qp = q;
            qp[i] += h;
            let mut qm = q;
            qm[i] -= h;
            let (kp, km) = (tip_motion(hand, f, &qp), tip_motion(hand, f, &qm));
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
        // The model's hand, and one that departs from it (its own DIJ/PIJ ratios, a bent
        // thumb twist): the chain rule through either.
        let bent = crate::true_hand::HandQuirks {
            dij_per_pij: [0.55, 0.62, 0.7, 0.8],
            twist_tr2: 0.1,
            twist_tr_abd: -0.08,
            pinky_abd: 0.0,
        };
        for quirks in [crate::true_hand::HandQuirks::model(), bent] {
            let hand = TrueHand::new(&model, quirks);
            fd_check(&hand, Finger::Thumb, Vector4::new(0.7, 0.5, 0.3, 0.4));
            for f in Finger::PARALLEL {
                fd_check(&hand, f, Vector4::new(0.1, 0.8, 0.9, 0.0));
            }
        }
    }
}
