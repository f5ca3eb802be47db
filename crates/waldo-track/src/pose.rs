//! Step A of Sec. 6.3.5, the quasi-static pose solve of Sec. 6.3.1 (Eq. 6-1, 6-2):
//! [`solve_pose`], start pose, virtual tips fixed on the object, commanded tips,
//! contacts ⇒ pose, pushing, forces.
//!
//! Each finger in contact is a virtual spring from its virtual fingertip point, fixed
//! on the object while the object moves, to its commanded fingertip point. The thesis
//! moves the object "directly to the stable configuration": the pose where the net
//! spring force (Eq. 6-1) and moment (Eq. 6-2) vanish, found by repeated steps of
//! F/(2kΣG) in translation and ‖M‖/(2 r_ave² k ΣG) in rotation.
//!
//! That fixed point is the minimum of the spring energy Σ ½k‖d_comm − d_curr‖² over rigid
//! motions of the object, a least-squares registration of point pairs that has a closed
//! form (Kabsch/Procrustes: centroids aligned, rotation from the SVD of the
//! cross-covariance). [`equilibrium_motion`] computes it in one solve; [`thesis_iteration`]
//! is the thesis's own gradient iteration, kept to show (in the tests) that both reach
//! the same zero-force, zero-moment pose. Neither depends on k.
//!
//! Fewer than three contacts leave rotations undetermined (Sec. 6.3.1: "the rotation of
//! the object about such an axis is set to zero"): one contact translates the object
//! only; two contacts (or any number on one line) rotate it by the shortest arc that
//! aligns the line between them, so nothing turns about that line.

use nalgebra::{Isometry3, Matrix3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use waldo_scene::Surface;

use crate::model::TrackModel;
use crate::state::TrackState;

/// A numerical margin for the pushing test inside the pose solve, so that a spring
/// relaxed to zero length (a single finger pushing the object along) does not flip the
/// active set by rounding.
const PUSH_TOL: f64 = 1e-7;

/// Whether a commanded tip (base frame) pushes on the object at `pose`: its cap
/// overlaps the object, i.e. the fingertip point is nearer than r (± margin) to the surface.
#[inline]
pub(crate) fn pushes(m: &TrackModel, pose: &Isometry3<f64>, c: &Point3<f64>, margin: f64) -> bool {
    let local = pose.inverse_transform_point(c);
    m.scene.object.sdf(&local) < m.scene.fingertip_radius + margin
}

/// Step A, the quasi-static pose solve (Sec. 6.3.1): (start pose, virtual tips fixed on
/// the object, commanded tips, contacts) ⇒ (pose, pushing, forces). The pose of zero
/// net spring force and moment (Eq. 6-1, 6-2) over the fingers that push; the pushing
/// set is evaluated at the solved pose and the solve repeated until it settles.
pub fn solve_pose(m: &TrackModel, d: &mut TrackState) {
    let mut active = [false; 5];
    for i in 0..5 {
        active[i] = d.fingers[i].contact && pushes(m, &d.start_pose, &d.commanded[i], -PUSH_TOL);
    }
    let p = d.fingers.map(|f| d.start_pose * f.tip_obj);
    let mut pose = d.start_pose;
    let mut settled = false;
    for _ in 0..8 {
        pose = equilibrium_motion(&p, &d.commanded, &active) * d.start_pose;
        let mut next = [false; 5];
        for i in 0..5 {
            let margin = if active[i] { PUSH_TOL } else { -PUSH_TOL };
            next[i] = d.fingers[i].contact && pushes(m, &pose, &d.commanded[i], margin);
        }
        if next == active {
            settled = true;
            break;
        }
        active = next;
    }
    if !settled {
        d.stats.pose_unsettled += 1;
    }
    d.pose = pose;
    for i in 0..5 {
        let st = &mut d.fingers[i];
        st.pushing = active[i];
        st.force = if active[i] {
            (d.commanded[i] - pose * st.tip_obj) * m.scene.stiffness // Eq. 6-1 term
        } else {
            Vector3::zeros()
        };
    }
}

/// The rigid motion Δ (world frame) that takes the virtual tips `p` (world) of the
/// `active` fingers to their best fit on the commanded tips `c`: the minimiser of
/// Σ ‖c_f − Δ p_f‖², i.e. zero net force and moment of equal springs (Eq. 6-1, 6-2).
/// Undetermined rotations are zero (see the module docs). The new object pose is
/// Δ · (old pose).
pub fn equilibrium_motion(p: &[Point3<f64>; 5], c: &[Point3<f64>; 5], active: &[bool; 5]) -> Isometry3<f64> {
    let n = active.iter().filter(|a| **a).count();
    if n == 0 {
        return Isometry3::identity();
    }
    let mut pbar = Vector3::zeros();
    let mut cbar = Vector3::zeros();
    for f in 0..5 {
        if active[f] {
            pbar += p[f].coords;
            cbar += c[f].coords;
        }
    }
    pbar /= n as f64;
    cbar /= n as f64;
    let rotation = if n == 1 {
        UnitQuaternion::identity()
    } else if n == 2 {
        let mut it = (0..5).filter(|f| active[*f]);
        let (a, b) = (it.next().unwrap_or(0), it.next().unwrap_or(0));
        shortest_arc(&(p[b] - p[a]), &(c[b] - c[a]))
    } else {
        // Kabsch: H = Σ x yᵀ with x = p − p̄, y = c − c̄; R = V diag(1, 1, d) Uᵀ.
        let mut h = Matrix3::zeros();
        for f in 0..5 {
            if active[f] {
                h += (p[f].coords - pbar) * (c[f].coords - cbar).transpose();
            }
        }
        kabsch(&h)
    };
    // Δ(x) = c̄ + R (x − p̄)
    let t = cbar - rotation * pbar;
    Isometry3::from_parts(Translation3::from(t), rotation)
}

/// The rotation that best maps the spread of x onto the spread of y given their
/// cross-covariance H = Σ x yᵀ; the shortest arc between the principal directions when
/// the points are collinear (rank 1).
fn kabsch(h: &Matrix3<f64>) -> UnitQuaternion<f64> {
    // A non-finite H (overflowing inputs) would keep the SVD iterating for ever: no
    // turn, and the step's finite check reports the state.
    if !h.iter().all(|v| v.is_finite()) {
        return UnitQuaternion::identity();
    }
    let Some(svd) = h.try_svd(true, true, f64::EPSILON, 1000) else { return UnitQuaternion::identity() };
    let (Some(u), Some(vt)) = (svd.u, svd.v_t) else { return UnitQuaternion::identity() };
    let s = svd.singular_values;
    // Sort order is not guaranteed: find the largest two.
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&i, &j| s[j].partial_cmp(&s[i]).unwrap_or(std::cmp::Ordering::Equal));
    if !(s[idx[0]] > 0.0) {
        return UnitQuaternion::identity();
    }
    if s[idx[1]] <= 1e-9 * s[idx[0]] {
        // Collinear: only the line's direction is determined.
        let dx = u.column(idx[0]).into_owned();
        let dy = vt.row(idx[0]).transpose();
        return shortest_arc(&dx, &dy);
    }
    let v = vt.transpose();
    let d = (v * u.transpose()).determinant().signum();
    let mut m = Matrix3::identity();
    m[(idx[2], idx[2])] = if d == 0.0 { 1.0 } else { d };
    // V·M·Uᵀ is a rotation already (orthogonal, det +1): no iterative fit needed.
    let r = v * m * u.transpose();
    UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(r))
}

/// The rotation by the smallest angle that turns direction `a` into direction `b` (its
/// axis is a × b, so nothing turns about the line itself). Opposite directions turn by
/// π about an axis perpendicular to `a`.
pub fn shortest_arc(a: &Vector3<f64>, b: &Vector3<f64>) -> UnitQuaternion<f64> {
    let (na, nb) = (a.norm(), b.norm());
    if !(na > 0.0 && nb > 0.0) {
        return UnitQuaternion::identity();
    }
    let (ua, ub) = (a / na, b / nb);
    let axis = ua.cross(&ub);
    let s = axis.norm();
    let c = ua.dot(&ub);
    if s < 1e-15 {
        if c > 0.0 {
            return UnitQuaternion::identity();
        }
        let (e1, _) = waldo_scene::tangent_basis(&ua);
        return UnitQuaternion::from_axis_angle(&Unit::new_unchecked(e1), std::f64::consts::PI);
    }
    UnitQuaternion::from_axis_angle(&Unit::new_unchecked(axis / s), s.atan2(c))
}

/// The thesis's iteration (Sec. 6.3.1), for comparison: from `pose`, move the object by
/// F/(2kΣG) (Eq. 6-1) and turn it by ‖M‖/(2 r_ave² k ΣG) about M/‖M‖ (Eq. 6-2, with M the
/// moment Σ d_curr × f about the object origin), with the component about the contact
/// line removed for two contacts and no rotation for one; repeat until the net force
/// and moment vanish. `tips` are the virtual tips in the object frame, `c` the commanded
/// tips (world). Returns the pose and the number of iterations.
pub fn thesis_iteration(
    pose: &Isometry3<f64>,
    tips: &[Point3<f64>; 5],
    c: &[Point3<f64>; 5],
    active: &[bool; 5],
    k: f64,
    tolerance: f64,
    max_iterations: usize,
) -> (Isometry3<f64>, usize) {
    let n = active.iter().filter(|a| **a).count();
    let mut t = *pose;
    if n == 0 {
        return (t, 0);
    }
    for it in 0..max_iterations {
        let o = t.translation.vector;
        let mut force = Vector3::zeros();
        let mut moment = Vector3::zeros();
        let mut r_sum = 0.0;
        let mut pts = [Vector3::zeros(); 5];
        for f in 0..5 {
            if active[f] {
                let d = (t * tips[f]).coords - o; // d_curr, about the object origin
                let spring = k * (c[f].coords - (d + o)); // Eq. 6-1 term
                force += spring;
                moment += d.cross(&spring); // Eq. 6-2 (as d × f)
                r_sum += d.norm();
                pts[f] = d;
            }
        }
        let nf = n as f64;
        let r_ave = r_sum / nf;
        if force.norm() <= tolerance * k && moment.norm() <= tolerance * k * r_ave.max(1.0) {
            return (t, it);
        }
        let shift = force / (2.0 * k * nf);
        let mut rot = UnitQuaternion::identity();
        if n >= 2 && r_ave > 0.0 {
            let mut m = moment;
            if n == 2 {
                let mut it2 = (0..5).filter(|f| active[*f]);
                let (a, b) = (it2.next().unwrap_or(0), it2.next().unwrap_or(0));
                let line = pts[b] - pts[a];
                if line.norm() > 0.0 {
                    let l = line.normalize();
                    m -= l * l.dot(&m); // no rotation about the line between the contacts
                }
            }
            let mn = m.norm();
            if mn > 0.0 {
                let angle = mn / (2.0 * r_ave * r_ave * k * nf);
                rot = UnitQuaternion::from_axis_angle(&Unit::new_unchecked(m / mn), angle);
            }
        }
        // Turn about the object origin, then translate.
        let about_o = Translation3::from(o + shift) * rot * Translation3::from(-o);
        t = about_o * t;
    }
    (t, max_iterations)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overflowing_tips_give_no_turn_instead_of_an_endless_svd() {
        let p = [
            Point3::new(1e300, 0.0, 0.0),
            Point3::new(-1e300, 1.0, 0.0),
            Point3::new(0.0, 1e300, 0.0),
            Point3::origin(),
            Point3::origin(),
        ];
        let c = [
            Point3::new(f64::NAN, 0.0, 0.0),
            Point3::new(-1e300, 1.0, 0.0),
            Point3::new(0.0, 1e300, 1.0),
            Point3::origin(),
            Point3::origin(),
        ];
        let m = equilibrium_motion(&p, &c, &[true, true, true, false, false]);
        assert_eq!(m.rotation, UnitQuaternion::identity());
    }

    fn pseudo(seed: u64) -> impl FnMut() -> f64 {
        let mut x = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407) | 1;
        move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
    }

    #[test]
    fn a_rigid_motion_of_the_commanded_tips_is_recovered_exactly() {
        let mut r = pseudo(3);
        for n in 1..=5 {
            for _ in 0..20 {
                let mut p = [Point3::origin(); 5];
                let mut active = [false; 5];
                for f in 0..n {
                    p[f] = Point3::new(r() * 40.0, r() * 40.0, r() * 40.0);
                    active[f] = true;
                }
                let motion = if n >= 3 {
                    Isometry3::new(Vector3::new(r(), r(), r()) * 10.0, Vector3::new(r(), r(), r()) * 0.5)
                } else {
                    Isometry3::translation(r() * 10.0, r() * 10.0, r() * 10.0)
                };
                let c = p.map(|x| motion * x);
                let d = equilibrium_motion(&p, &c, &active);
                for f in 0..n {
                    assert!((d * p[f] - c[f]).norm() < 1e-9, "n={n}");
                }
                if n <= 2 {
                    // A pure translation stays a pure translation.
                    assert!(d.rotation.angle() < 1e-12, "n={n}: {}", d.rotation.angle());
                }
            }
        }
    }

    #[test]
    fn two_contacts_never_turn_about_their_line() {
        let mut r = pseudo(7);
        for _ in 0..50 {
            let mut p = [Point3::origin(); 5];
            let mut c = [Point3::origin(); 5];
            let active = [true, true, false, false, false];
            for f in 0..2 {
                p[f] = Point3::new(r() * 30.0, r() * 30.0, r() * 30.0);
                c[f] = p[f] + Vector3::new(r(), r(), r()) * 8.0;
            }
            let d = equilibrium_motion(&p, &c, &active);
            let line = (p[1] - p[0]).normalize();
            if let Some(axis) = d.rotation.axis() {
                assert!(axis.dot(&line).abs() * d.rotation.angle() < 1e-12);
            }
            // The line is turned onto the commanded line and the midpoints agree.
            let (q0, q1) = (d * p[0], d * p[1]);
            assert!(((q1 - q0).normalize() - (c[1] - c[0]).normalize()).norm() < 1e-12);
            assert!((nalgebra::center(&q0, &q1) - nalgebra::center(&c[0], &c[1])).norm() < 1e-12);
        }
    }

    #[test]
    fn the_closed_form_is_the_thesis_fixed_point() {
        let mut r = pseudo(11);
        for n in 2..=5 {
            for _ in 0..10 {
                let pose = Isometry3::new(Vector3::new(60.0, 45.0, -10.0), Vector3::new(r(), r(), r()) * 0.3);
                let mut tips = [Point3::origin(); 5];
                let mut c = [Point3::origin(); 5];
                let mut active = [false; 5];
                for f in 0..n {
                    let dir = Vector3::new(r(), r(), r()).normalize();
                    tips[f] = Point3::from(dir * 33.0);
                    // Squeezed in and perturbed: the springs do not balance at `pose`.
                    c[f] = pose * Point3::from(dir * 30.0) + Vector3::new(r(), r(), r()) * 2.0;
                    active[f] = true;
                }
                let p = tips.map(|x| pose * x);
                let closed = equilibrium_motion(&p, &c, &active) * pose;
                let (iter, its) = thesis_iteration(&pose, &tips, &c, &active, 1.0, 1e-12, 100_000);
                assert!(its < 100_000, "n={n}: the thesis iteration did not converge");
                for f in 0..n {
                    let d = (closed * tips[f] - iter * tips[f]).norm();
                    assert!(d < 1e-7, "n={n}: tip {f} differs by {d}");
                }
                if n >= 3 {
                    assert!(closed.rotation.angle_to(&iter.rotation) < 1e-8);
                    assert!((closed.translation.vector - iter.translation.vector).norm() < 1e-7);
                }
                // Zero net force and moment at the closed form (Eq. 6-1, 6-2).
                let mut force = Vector3::zeros();
                let mut moment = Vector3::zeros();
                for f in 0..n {
                    let q = closed * tips[f];
                    force += c[f] - q;
                    moment += q.coords.cross(&(c[f] - q));
                }
                assert!(force.norm() < 1e-9 && moment.norm() < 1e-7, "{force} {moment}");
            }
        }
    }

    #[test]
    fn collinear_contacts_behave_as_two() {
        let p = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(10.0, 0.0, 0.0),
            Point3::new(20.0, 0.0, 0.0),
            Point3::origin(),
            Point3::origin(),
        ];
        let m = Isometry3::new(Vector3::new(1.0, 2.0, 3.0), Vector3::new(0.0, 0.0, 0.3));
        let c = p.map(|x| m * x);
        let d = equilibrium_motion(&p, &c, &[true, true, true, false, false]);
        for f in 0..3 {
            assert!((d * p[f] - c[f]).norm() < 1e-9);
        }
        let axis = d.rotation.axis().unwrap();
        assert!(axis.x.abs() < 1e-9);
    }
}
