//! Step C of Sec. 6.3.5, sliding (Sec. 6.3.3, Eq. 6-3, 6-4): pose, forces, normals ⇒ at
//! most one finger, the one whose spring leaves its friction cone with the largest
//! tangential force, moved to the cone's edge (ψ = atan μ, the pose solved again for it)
//! or to ψ = 0 ([`SlideTo`]).

use nalgebra::Vector3;
use waldo_scene::{Surface, SurfacePoint};

use crate::contacts::touch_at;
use crate::model::{SlideTo, TrackModel};
use crate::pose::solve_pose;
use crate::state::TrackState;

/// Step C, sliding (Sec. 6.3.3): a pushing finger whose spring force leaves the
/// friction cone, ψ > atan μ with ψ the angle between the force and the inward normal
/// (Eq. 6-3), may slide; only the one with the largest tangential force
/// k‖d_comm − d_curr‖ sin ψ slides (Eq. 6-4 — the text prints cos ψ, which is the
/// normal part). The thesis moves it to the nearest place where it touches the object
/// with ψ = 0: where its commanded tip projects onto the offset surface
/// ([`SlideTo::Normal`]); by default it stops on the way there where ψ = atan μ
/// ([`SlideTo::ConeEdge`], see `slide_to_cone_edge`; the pose is then solved again
/// for it). Returns whether one slid.
pub fn slide(m: &TrackModel, d: &mut TrackState) -> bool {
    let cone = m.scene.friction.atan();
    let mut best: Option<(usize, f64)> = None;
    for i in 0..5 {
        let st = &d.fingers[i];
        if !(st.contact && st.pushing) {
            continue;
        }
        let spring = d.commanded[i] - d.pose * st.tip_obj;
        let len = spring.norm();
        if !(len > 1e-12) {
            continue;
        }
        let inward = -(d.pose.rotation * st.normal_obj);
        let cos_psi = (spring.dot(&inward) / len).clamp(-1.0, 1.0); // Eq. 6-3
        let psi = cos_psi.acos();
        if psi > cone + 1e-12 {
            let tangential = m.scene.stiffness * len * psi.sin(); // Eq. 6-4 (sin ψ)
            #[allow(clippy::unnecessary_map_or)] // is_none_or needs Rust 1.82
            if best.map_or(true, |(_, t)| tangential > t) {
                best = Some((i, tangential));
            }
        }
    }
    let Some((i, _)) = best else { return false };
    let local = d.pose.inverse_transform_point(&d.commanded[i]);
    let r = m.scene.fingertip_radius;
    let sp = m.scene.object.closest(&local);
    match m.options.slide_to {
        SlideTo::Normal => touch_at(&mut d.fingers[i], &sp, r),
        SlideTo::ConeEdge => {
            if !slide_to_cone_edge(m, d, i, cone, &sp) {
                return false;
            }
        }
    }
    let st = &mut d.fingers[i];
    st.slid = true;
    st.force = if st.pushing || m.options.slide_to == SlideTo::Normal {
        (d.commanded[i] - d.pose * st.tip_obj) * m.scene.stiffness
    } else {
        Vector3::zeros()
    };
    d.stats.slides += 1;
    true
}

/// The angle ψ between finger i's spring and the inward normal (Eq. 6-3) at the current
/// pose; 0 for a spring of zero length.
fn spring_psi(d: &TrackState, i: usize) -> f64 {
    let st = &d.fingers[i];
    let spring = d.commanded[i] - d.pose * st.tip_obj;
    let len = spring.norm();
    if !(len > 1e-12) {
        return 0.0;
    }
    let inward = -(d.pose.rotation * st.normal_obj);
    (spring.dot(&inward) / len).clamp(-1.0, 1.0).acos()
}

/// [`SlideTo::ConeEdge`]: finger i slides from where it is toward `normal_place` (its
/// ψ = 0 place at the current pose, object frame), along the chord between the two
/// fingertip points projected onto the offset surface (on a sphere, a great circle),
/// to the place where, with the pose solved again (Step A), its spring is on the
/// friction cone's edge: g(λ) = ψ − atan μ = 0 for the fraction λ of the way. That is
/// the fixed point which repeated returns from D to A would approach (each return
/// shrinking the excess by a constant factor, about a half on the simulated wearer's
/// slide, so some forty returns to reach rounding); a bracketed root search (regula
/// falsi, Illinois variant) on g reaches it in a few pose solves. g(0) > 0 after Step
/// A (else the finger need not slide: `false`, the finger where it was and the pose
/// solved); g(1) < 0 in all but odd cases (if not, the finger stays at the ψ = 0 place, λ = 1,
/// as the thesis's rule puts it). Ends with
/// the finger placed inside the cone (ψ ≤ atan μ, by at most 1e-10 rad) and the pose
/// solved for it; a finger that no longer pushes there ends the search.
fn slide_to_cone_edge(m: &TrackModel, d: &mut TrackState, i: usize, cone: f64, normal_place: &SurfacePoint) -> bool {
    const TOL: f64 = 1e-10;
    let r = m.scene.fingertip_radius;
    let from = d.fingers[i].tip_obj;
    let to = normal_place.point + normal_place.normal * r;
    let eval = |d: &mut TrackState, lambda: f64| -> f64 {
        let sp = m.scene.object.closest(&(from + (to - from) * lambda));
        touch_at(&mut d.fingers[i], &sp, r);
        solve_pose(m, d);
        if d.fingers[i].pushing {
            spring_psi(d, i) - cone
        } else {
            -cone
        }
    };
    let saved = d.fingers[i];
    let g0 = eval(d, 0.0);
    if g0 <= 1e-12 {
        d.fingers[i] = saved;
        solve_pose(m, d);
        return false;
    }
    let (mut a, mut ga) = (0.0_f64, g0);
    let (mut b, mut gb) = (1.0_f64, eval(d, 1.0));
    if gb > 0.0 {
        // Outside the cone even at the ψ = 0 place (the pose moved with it): a finger
        // slides no farther than that place (the thesis's rule; the next pass through C
        // may slide it on). A search beyond it could put the finger across the object
        // from where it was: on a noisy record, a 14 mm jump of the object in one step.
        return true;
    }
    let mut at = b;
    let mut inside = gb; // g(b) itself; gb is the working value Illinois may halve
    let mut kept = 0i8; // which end the last step replaced: 1 the outside, −1 the inside
    for _ in 0..40 {
        if inside > -TOL || (b - a).abs() < 1e-15 {
            break;
        }
        let c = b - gb * (b - a) / (gb - ga);
        let gc = eval(d, c);
        at = c;
        if gc > 0.0 {
            (a, ga) = (c, gc);
            if kept == 1 {
                gb *= 0.5;
            }
            kept = 1;
        } else {
            (b, gb, inside) = (c, gc, gc);
            if kept == -1 {
                ga *= 0.5;
            }
            kept = -1;
        }
    }
    if at != b {
        eval(d, b);
    }
    true
}
