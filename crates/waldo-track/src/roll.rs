//! Step E of Sec. 6.3.5: rolling contact (Sec. 6.3.4, Eq. 6-5..6-14). [`roll`]: start
//! contacts, new pose, finger IK ⇒ rolled contacts, each found by [`roll_contact`].
//!
//! A finger in contact touches the object with the spherical cap (radius r) of its
//! virtual fingertip. When the object moves, the contact must move on both surfaces by
//! the same path — same length, same world direction (Eq. 6-11, and Eq. 6-12 read as
//! as docs/thesis-corrections.md derives: the contact frame transform of Eq. 6-6 is a proper rotation) —
//! while the fingertip's orientation is not free: it is the one the finger's inverse
//! kinematics gives for the fingertip's position (Sec. 4.3; "for a given finger tip
//! position there is a single finger tip orientation").
//!
//! The thesis finds the new contact by a fixed-point iteration on the object contact:
//! place the fingertip on the candidate contact, read off the path on the fingertip
//! (Eq. 6-7..6-10), walk the same path on the object (Eq. 6-11..6-14), repeat. Written
//! in the object contact point that iteration contracts only when rκ_obj < 1 (a pencil
//! thinner than the fingertip makes it diverge). Here the unknown is the displacement
//! b of the fingertip centre along the offset surface (the surface the cap's centre
//! sweeps, whose curvature κ/(1 + rκ) stays below 1/r, finite even at a sharp edge),
//! and the same fixed point is solved with Broyden's quasi-Newton method started from
//! the thesis's own step:
//!
//! - the object path x = (I − r K_r) b, with K_r the offset surface's shape operator
//!   at the original contact (its arc on the object is the offset arc scaled by
//!   1/(1 + rκ) along each principal direction; the "direct path" assumption of the
//!   thesis: a normal section of the original contact's local curvature);
//! - the fingertip path y: the great-circle arc (Eq. 6-9 corrected: the arc to a
//!   point at depth c[z] is r·acos(1 − |c[z]|/r), i.e. r times the angle) from the
//!   original fingertip contact to the new one (Eq. 6-7, 6-8), in its direction
//!   (Eq. 6-10), carried into the object frame by the fingertip's orientation before
//!   the move (which is what the angle γ of Eq. 6-6, 6-12 does);
//! - the residual G(b) = y − x, which vanishes exactly when the contact rolls.
//!
//! Linearised, G(b) ≈ −b + r(φ(b) × n), with φ the fingertip's rotation relative to the
//! object: the rolling condition ȧ = r ω × n. Its Jacobian is −I plus the small term of
//! the finger's IK, so the iteration converges for every object curvature.

use nalgebra::{Matrix2, Matrix3, Point3, Vector2, Vector3};
use waldo_hand::Finger;
use waldo_scene::{tangent_basis, Surface, SurfacePoint};

use crate::hand::{ik_reference, place_tip};
use crate::model::TrackModel;
use crate::state::TrackState;

/// Step E, rolling (Sec. 6.3.4): each finger that was in contact at the start of the
/// step and has neither slid nor lost (or newly gained) contact rolls from its start
/// contact to the one consistent with the object's new pose and the finger's IK
/// (the thumb's resolved nearest its previous virtual posture). Contacts that cannot
/// roll (IK out of reach) stay where they are on the object.
pub fn roll(m: &TrackModel, d: &mut TrackState) {
    roll_with(m, d, &m.options.roll);
}

/// [`roll`] with given search options (a looser tolerance for the passes that a later
/// pass refines).
pub(crate) fn roll_with(m: &TrackModel, d: &mut TrackState, roll_opts: &RollOptions) {
    let r = m.scene.fingertip_radius;
    let pose = d.pose;
    let rot_t = *pose.rotation.to_rotation_matrix().matrix();
    for f in Finger::ALL {
        let i = f.index();
        let s0 = d.start_fingers[i];
        let st = d.fingers[i];
        if !(s0.contact && st.contact && !st.slid && !st.acquired && !st.released) {
            continue;
        }
        let reference =
            RollReference { tip: s0.tip_obj, contact: s0.contact_obj, normal: s0.normal_obj, tip_rot: s0.tip_rot_obj };
        let refj = &ik_reference(m, d);
        let (hand, solver, opts) = (&m.hand, &m.fingers_ik, &m.options.thumb_ik);
        let scratch = &mut d.scratch;
        let cache = &mut d.ik_cache[i];
        let frames = m.tip_frames.as_deref();
        let commanded = d.commanded[i];
        let orient = |a: &Point3<f64>| -> Option<Matrix3<f64>> {
            let world = pose * a;
            if let Some(frames) = frames {
                return Some(rot_t.transpose() * frames.tip_rotation(i, &world, &commanded)?);
            }
            let (rot_w, posture) = place_tip(hand, solver, f, &world, refj, opts, scratch)?;
            *cache = Some((world, rot_w, posture));
            Some(rot_t.transpose() * rot_w)
        };
        let mut jac = st.roll_jac;
        let out = roll_contact(&m.scene.object, r, &reference, st.roll_b, &mut jac, roll_opts, orient);
        d.fingers[i].roll_jac = jac;
        match out {
            Some(out) => {
                let st = &mut d.fingers[i];
                st.tip_obj = out.tip;
                st.contact_obj = out.contact;
                st.normal_obj = out.normal;
                st.tip_rot_obj = out.tip_rot;
                st.roll_b = out.b;
                st.rolled = true;
                d.stats.rolls += 1;
                d.stats.roll_iterations += out.iterations as u64;
                if !out.converged {
                    d.stats.roll_unconverged += 1;
                }
            }
            None => {
                // Cannot roll: the contact stays where it was on the object.
                let st = &mut d.fingers[i];
                st.tip_obj = s0.tip_obj;
                st.contact_obj = s0.contact_obj;
                st.normal_obj = s0.normal_obj;
                st.roll_b = Vector2::zeros();
                d.stats.roll_failures += 1;
            }
        }
    }
}

/// The contact before the object moved, all in the object frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RollReference {
    /// The fingertip point (the cap's centre).
    pub tip: Point3<f64>,
    /// The contact point on the object surface.
    pub contact: Point3<f64>,
    /// The object's outward normal there.
    pub normal: Vector3<f64>,
    /// The fingertip frame's orientation in the object frame.
    pub tip_rot: Matrix3<f64>,
}

/// Convergence controls of the rolling search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RollOptions {
    /// Stop when the path mismatch ‖y − x‖ is below this (mm; default 1 nm).
    pub tolerance_mm: f64,
    /// Iteration cap.
    pub max_iterations: usize,
    /// Largest fingertip-centre displacement per step (mm); a bound for safety.
    pub max_step_mm: f64,
}

impl Default for RollOptions {
    fn default() -> Self {
        RollOptions { tolerance_mm: 1e-6, max_iterations: 30, max_step_mm: 30.0 }
    }
}

/// The rolled contact, in the object frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RollOutcome {
    /// The new fingertip point.
    pub tip: Point3<f64>,
    /// The new contact point on the object.
    pub contact: Point3<f64>,
    /// The outward normal there.
    pub normal: Vector3<f64>,
    /// The fingertip frame's new orientation (object frame).
    pub tip_rot: Matrix3<f64>,
    /// The fingertip-centre displacement in the original contact's tangent basis.
    pub b: Vector2<f64>,
    /// Path length on the object (Eq. 6-11, s_obj) and on the fingertip (s_tip), mm.
    pub s_obj: f64,
    pub s_tip: f64,
    /// Residual ‖y − x‖ (mm), iterations used, whether the tolerance was met.
    pub residual: f64,
    pub iterations: usize,
    pub converged: bool,
}

#[derive(Clone, Copy)]
struct Eval {
    g: Vector2<f64>,
    tip: Point3<f64>,
    sp: SurfacePoint,
    tip_rot: Matrix3<f64>,
    s_obj: f64,
    s_tip: f64,
}

/// The fingertip point moved from `tip` (on the offset surface, normal `n`) by the arc
/// `b` (in the tangent basis e1, e2) along the normal section of the offset surface
/// (the thesis's "direct path"), with `kr` the offset surface's shape operator there,
/// then projected back onto the offset surface. Returns the new fingertip point and
/// the object's surface point under it.
#[allow(clippy::too_many_arguments)]
pub fn walk<S: Surface + ?Sized>(
    shape: &S,
    r: f64,
    tip: &Point3<f64>,
    n: &Vector3<f64>,
    e1: &Vector3<f64>,
    e2: &Vector3<f64>,
    kr: &Matrix2<f64>,
    b: &Vector2<f64>,
) -> (Point3<f64>, SurfacePoint) {
    let beta = b.norm();
    let (dir, kappa) = if beta > 0.0 {
        let u = b / beta;
        (e1 * u.x + e2 * u.y, (u.transpose() * kr * u)[(0, 0)])
    } else {
        (*e1, 0.0)
    };
    let kb = kappa * beta;
    let (s, c) = if kb.abs() < 1e-4 {
        (beta * (1.0 - kb * kb / 6.0), beta * kb * (0.5 - kb * kb / 24.0))
    } else {
        (kb.sin() / kappa, (1.0 - kb.cos()) / kappa)
    };
    let q = tip + dir * s - n * c;
    let sp = shape.closest(&q);
    (sp.point + sp.normal * r, sp)
}

/// Roll one fingertip sphere of radius `r` on `shape` (Sec. 6.3.4). `orient` gives the
/// fingertip frame's orientation (object frame) for a fingertip point (object frame)
/// by the finger's inverse kinematics after the object moved, or `None` when that
/// point is out of reach. `warm` is a starting displacement (zero, or a previous
/// solution) and `jac` a starting estimate of ∂G/∂b (−I, or the last search's), which
/// is updated in place. Returns `None` when `orient` fails at the start; a failure
/// later ends the search at the best point found.
pub fn roll_contact<S: Surface + ?Sized, F>(
    shape: &S,
    r: f64,
    reference: &RollReference,
    warm: Vector2<f64>,
    jac: &mut Matrix2<f64>,
    opts: &RollOptions,
    mut orient: F,
) -> Option<RollOutcome>
where
    F: FnMut(&Point3<f64>) -> Option<Matrix3<f64>>,
{
    let n0 = reference.normal;
    let (e1, e2) = tangent_basis(&n0);
    let at0 = SurfacePoint { point: reference.contact, normal: n0, distance: 0.0 };
    // The offset surface's shape operator at the original contact, and x = D b.
    let kr = shape.curvature(&at0).offset(r).matrix_in(&e1, &e2);
    let d = Matrix2::identity() - kr * r;
    let v0 = -n0;
    let mut eval = |b: &Vector2<f64>| -> Option<Eval> {
        let (tip, sp) = walk(shape, r, &reference.tip, &n0, &e1, &e2, &kr, b);
        let tip_rot = orient(&tip)?;
        // Eq. 6-7, 6-8: the new contact in the fingertip frame, carried into the object
        // frame by the fingertip's orientation before the move.
        let v = -(reference.tip_rot * (tip_rot.transpose() * sp.normal));
        // Eq. 6-9 (corrected), 6-10: arc length and direction on the fingertip sphere.
        let cross = v0.cross(&v);
        let angle = cross.norm().atan2(v0.dot(&v));
        let tangent = v - v0 * v0.dot(&v);
        let tn = tangent.norm();
        let y3 = if tn > 0.0 { tangent * (r * angle / tn) } else { Vector3::zeros() };
        let y = Vector2::new(y3.dot(&e1), y3.dot(&e2));
        // Eq. 6-11..6-13: the object path for this fingertip displacement.
        let x = d * b;
        Some(Eval { g: y - x, tip, sp, tip_rot, s_obj: x.norm(), s_tip: r * angle })
    };
    let mut b = warm;
    let mut cur = eval(&b)?;
    let mut best_b = b;
    let mut best_n = cur.g.norm();
    let mut best = cur;
    if !(jac.iter().all(|v| v.is_finite()) && jac.determinant().abs() > 1e-3) {
        *jac = -Matrix2::identity();
    }
    let mut iterations = 0;
    while iterations < opts.max_iterations && best_n > opts.tolerance_mm {
        iterations += 1;
        let Some(inv) = jac.try_inverse() else {
            *jac = -Matrix2::identity();
            continue;
        };
        let mut step = -(inv * cur.g);
        let sn = step.norm();
        if !(sn.is_finite()) {
            break;
        }
        if sn > r {
            step *= r / sn; // a trust region of one fingertip radius
        }
        let mut nb = b + step;
        if nb.norm() > opts.max_step_mm {
            nb *= opts.max_step_mm / nb.norm();
        }
        let step = nb - b;
        let Some(next) = eval(&nb) else { break };
        // Broyden's update: J += (ΔG − JΔ) Δᵀ / ΔᵀΔ.
        let ss = step.norm_squared();
        if ss > 0.0 {
            *jac += (next.g - cur.g - *jac * step) * step.transpose() / ss;
        }
        b = nb;
        cur = next;
        let gn = cur.g.norm();
        if gn < best_n {
            best_n = gn;
            best_b = b;
            best = cur;
        }
        if ss.sqrt() < 1e-14 {
            break;
        }
    }
    if best_n > opts.tolerance_mm {
        *jac = -Matrix2::identity(); // start afresh next time
    }
    Some(RollOutcome {
        tip: best.tip,
        contact: best.sp.point,
        normal: best.sp.normal,
        tip_rot: best.tip_rot,
        b: best_b,
        s_obj: best.s_obj,
        s_tip: best.s_tip,
        residual: best_n,
        iterations,
        converged: best_n <= opts.tolerance_mm,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Unit};
    use waldo_scene::{Cylinder, Shape, Sphere};

    /// A fingertip whose orientation in the world is Rot_y(λ·θ), θ the angle of its
    /// centre about the object centre in the xz plane (measured from +z toward +x):
    /// a stand-in for a finger's IK with a known closed form.
    fn planar_orient(lambda: f64, world_obj: Rotation3<f64>) -> impl FnMut(&Point3<f64>) -> Option<Matrix3<f64>> {
        move |a: &Point3<f64>| {
            let w = world_obj * a;
            let theta = w.x.atan2(w.z);
            let r_world = Rotation3::from_axis_angle(&Vector3::y_axis(), lambda * theta);
            Some((world_obj.inverse() * r_world).into_inner())
        }
    }

    fn reference(shape: &Shape, r: f64, theta0: f64, lambda: f64) -> RollReference {
        let n = Vector3::new(theta0.sin(), 0.0, theta0.cos());
        let sp = shape.closest(&Point3::from(n * 100.0));
        let tip_rot = Rotation3::from_axis_angle(&Vector3::y_axis(), lambda * theta0).into_inner();
        RollReference { tip: sp.point + sp.normal * r, contact: sp.point, normal: sp.normal, tip_rot }
    }

    #[test]
    fn sphere_on_sphere_matches_the_closed_form() {
        // Object sphere R, fingertip sphere r, fingertip orientation Rot_y(λθ). Turn the
        // object by Δ about y. No slip: R(u − Δ) = −r(1 − λ)u for the contact's change u
        // of world angle, so u = RΔ / (R + r(1 − λ)); the contact moves by the same arc
        // s = R|u − Δ| on the object and on the fingertip.
        let (big_r, r) = (25.0, 8.0);
        let shape = Shape::Sphere(Sphere { radius: big_r });
        for &lambda in &[0.0, 0.5, 1.0, 1.7, -0.8] {
            for &delta in &[0.01, -0.05, 0.2, 0.6] {
                for &theta0 in &[0.0, 0.7, -1.2] {
                    let refc = reference(&shape, r, theta0, lambda);
                    let turn = Rotation3::from_axis_angle(&Vector3::y_axis(), delta);
                    let out = roll_contact(
                        &shape,
                        r,
                        &refc,
                        Vector2::zeros(),
                        &mut -Matrix2::identity(),
                        &RollOptions::default(),
                        planar_orient(lambda, turn),
                    )
                    .unwrap();
                    assert!(out.converged, "λ={lambda} Δ={delta}: residual {}", out.residual);
                    let u = big_r * delta / (big_r + r * (1.0 - lambda));
                    let w = turn * out.contact;
                    let got = w.x.atan2(w.z) - theta0;
                    assert!((got - u).abs() < 1e-9, "λ={lambda} Δ={delta}: {got} vs {u}");
                    let s = big_r * (u - delta).abs();
                    assert!(
                        (out.s_obj - s).abs() < 1e-9 && (out.s_tip - s).abs() < 1e-9,
                        "{} {} {s}",
                        out.s_obj,
                        out.s_tip
                    );
                    // The arc on the object really is s: the angle between the contacts.
                    let (a, b) = (refc.contact.coords, out.contact.coords);
                    let arc = big_r * a.cross(&b).norm().atan2(a.dot(&b));
                    assert!((arc - s).abs() < 1e-9, "{arc} vs {s}");
                    assert!(out.iterations <= 8, "{} iterations", out.iterations);
                }
            }
        }
    }

    #[test]
    fn three_dimensional_roll_on_a_sphere() {
        // A fingertip held at a fixed world orientation while the object turns about an
        // arbitrary axis through its centre: the fingertip's centre must move by the
        // arc R/(R + r) of the object's turn, along the turn, in the world.
        let (big_r, r) = (25.0, 8.0);
        let shape = Shape::Sphere(Sphere { radius: big_r });
        let n0 = Vector3::new(0.3, -0.5, 0.8).normalize();
        let refc = RollReference {
            tip: Point3::from(n0 * (big_r + r)),
            contact: Point3::from(n0 * big_r),
            normal: n0,
            tip_rot: Matrix3::identity(),
        };
        let axis = Unit::new_normalize(Vector3::new(1.0, 2.0, 0.5).cross(&n0));
        let delta = 0.15;
        let turn = Rotation3::from_axis_angle(&axis, delta);
        let fixed = move |_: &Point3<f64>| Some(turn.inverse().into_inner());
        let out =
            roll_contact(&shape, r, &refc, Vector2::zeros(), &mut -Matrix2::identity(), &RollOptions::default(), fixed)
                .unwrap();
        assert!(out.converged);
        let world_angle = (turn * out.tip).coords.angle(&refc.tip.coords);
        assert!((world_angle - big_r * delta / (big_r + r)).abs() < 1e-9, "{world_angle}");
    }

    #[test]
    fn a_pencil_thinner_than_the_fingertip_still_converges() {
        // A cylinder of radius 3.5 under a fingertip of radius 8 (rκ = 2.3): the
        // thesis's iteration in the contact point diverges here; this one must not.
        let (rc, r) = (3.5, 8.0);
        let shape = Shape::Cylinder(Cylinder { radius: rc, half_length: 70.0 });
        // Roll about the pencil's own axis (z), fingertip fixed in the world.
        let n0 = Vector3::x();
        let refc = RollReference {
            tip: Point3::from(n0 * (rc + r)),
            contact: Point3::from(n0 * rc),
            normal: n0,
            tip_rot: Matrix3::identity(),
        };
        let delta = 0.3;
        let turn = Rotation3::from_axis_angle(&Vector3::z_axis(), delta);
        let fixed = move |_: &Point3<f64>| Some(turn.inverse().into_inner());
        let out =
            roll_contact(&shape, r, &refc, Vector2::zeros(), &mut -Matrix2::identity(), &RollOptions::default(), fixed)
                .unwrap();
        assert!(out.converged, "residual {}", out.residual);
        // In the cross-section it is a circle of radius rc: world angle rc·Δ/(rc + r).
        let w = turn * out.contact;
        assert!((w.y.atan2(w.x) - rc * delta / (rc + r)).abs() < 1e-9);
        assert!(out.contact.z.abs() < 1e-12);
    }

    #[test]
    fn no_motion_no_roll() {
        let shape = Shape::Sphere(Sphere { radius: 25.0 });
        let refc = reference(&shape, 8.0, 0.4, 0.7);
        let out = roll_contact(
            &shape,
            8.0,
            &refc,
            Vector2::zeros(),
            &mut -Matrix2::identity(),
            &RollOptions::default(),
            planar_orient(0.7, Rotation3::identity()),
        )
        .unwrap();
        assert_eq!(out.iterations, 0);
        assert!((out.tip - refc.tip).norm() < 1e-12);
    }
}
