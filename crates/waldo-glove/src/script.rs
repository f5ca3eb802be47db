//! A scripted demonstration as data: the object's motion (a sum of faded sinusoids), the
//! digits that touch it with what each does when (roll, slide, lift off and land), and
//! the grip's squeezes, as they are at a time t: the object's scripted pose
//! ([`wave_pose`]), a chord's squeeze ([`ChordScript::value`]), a sliding pusher's drag
//! ([`drag`]). The scripts themselves are in the `scripts` module; the grasp placement
//! and the playback read them.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use waldo_hand::{Finger, HandJoints, ThumbJoints};
use waldo_scene::Shape;

use crate::grip::NormalPush;

/// A smooth step from 0 at τ ≤ 0 to 1 at τ ≥ 1 with zero first and second derivatives
/// at both ends.
pub(crate) fn ramp(tau: f64) -> f64 {
    let x = tau.clamp(0.0, 1.0);
    x * x * x * (10.0 + x * (-15.0 + 6.0 * x))
}

/// One term of an object motion: a sinusoid of a translation or a rotation, faded in
/// and out.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Wave {
    /// Translation direction or rotation axis (base frame).
    pub axis: Vector3<f64>,
    pub rotation: bool,
    /// mm or rad.
    pub amplitude: f64,
    pub period: f64,
    pub phase: f64,
    /// Active from `on` to `off` with `fade` seconds of fade at each end.
    pub on: f64,
    pub off: f64,
    pub fade: f64,
}

impl Wave {
    fn value(&self, t: f64) -> f64 {
        if t <= self.on || t >= self.off {
            return 0.0;
        }
        let env = ramp((t - self.on) / self.fade) * ramp((self.off - t) / self.fade);
        self.amplitude * env * (std::f64::consts::TAU * (t - self.on) / self.period + self.phase).sin()
    }
}

/// The object's pose at t: the initial pose displaced by the waves (rotations about the
/// object's centre, base-frame axes).
pub(crate) fn wave_pose(initial: &Isometry3<f64>, waves: &[Wave], t: f64) -> Isometry3<f64> {
    let mut dx = Vector3::zeros();
    let mut rv = Vector3::zeros();
    for w in waves {
        if w.rotation {
            rv += w.axis * w.value(t);
        } else {
            dx += w.axis * w.value(t);
        }
    }
    Isometry3::from_parts(
        Translation3::from(initial.translation.vector + dx),
        UnitQuaternion::from_scaled_axis(rv) * initial.rotation,
    )
}

/// What a contact digit does between t0 and t1. Both move the contact along the great
/// circle through it and another finger's contact, by `angle` away from that finger
/// (negative: toward it), starting from where the contact is at t0.
#[derive(Debug, Clone, Copy)]
pub(crate) enum PhaseKind {
    /// The contact slides over the surface (Sec. 6.3.3).
    Slide { away_from: Finger, angle: f64 },
    /// The finger lifts off, rises `lift` mm above its contact distance, travels and
    /// lands again (a regrasp, Sec. 6.3.2).
    Regrasp { away_from: Finger, angle: f64, lift: f64 },
}

#[derive(Debug, Clone, Copy)]
pub(crate) struct Phase {
    pub t0: f64,
    pub t1: f64,
    pub kind: PhaseKind,
}

/// A digit that touches the object.
#[derive(Debug, Clone)]
pub(crate) struct ContactScript {
    pub finger: Finger,
    /// Outward normal at the initial contact (base frame, at the initial pose).
    pub normal: Vector3<f64>,
    /// Cylinders: the contact's object-frame z.
    pub axial: f64,
    /// Where on the fingertip the contact should be: a direction in the tip frame (the
    /// pad is toward +y, the side toward which the digit flexes; the index's radial side
    /// toward +z).
    pub site: Vector3<f64>,
    pub phases: Vec<Phase>,
}

/// A chord squeeze with the intervals in which it is let go (0.3 s fades outside them).
#[derive(Debug, Clone)]
pub(crate) struct ChordScript {
    pub a: Finger,
    pub b: Finger,
    pub mm: f64,
    pub released: Vec<(f64, f64)>,
}

/// Fade time of a squeeze being let go or taken up (s).
const GRIP_FADE: f64 = 0.3;

impl ChordScript {
    pub(crate) fn value(&self, t: f64) -> f64 {
        let mut g = 1.0;
        for &(off, on) in &self.released {
            if t >= off && t <= on {
                return 0.0;
            }
            g *= 1.0 - ramp((t - (off - GRIP_FADE)) / GRIP_FADE) * (1.0 - ramp((t - on) / GRIP_FADE));
        }
        self.mm * g
    }
}

/// The pusher's tangential squeeze at t (base frame, mm): Coulomb's kinetic friction
/// while it slides, μ times its normal push along its motion over the object (the
/// force on the cone's edge, Eq. 6-3), taken up in the [`GRIP_FADE`] before a slide
/// and let go in the one after while the finger sticks (inside the cone).
pub(crate) fn drag(script: &Script, t: f64, normals: &[Vector3<f64>; 5]) -> Vector3<f64> {
    let Some(p) = script.push else { return Vector3::zeros() };
    let Some(c) = script.contacts.iter().find(|c| c.finger == p.finger) else { return Vector3::zeros() };
    let mut best = (0.0, Vector3::zeros());
    for ph in &c.phases {
        let PhaseKind::Slide { away_from, angle } = ph.kind else { continue };
        let g = if t < ph.t0 {
            ramp((t - (ph.t0 - GRIP_FADE)) / GRIP_FADE)
        } else if t <= ph.t1 {
            1.0
        } else {
            1.0 - ramp((t - ph.t1) / GRIP_FADE)
        };
        if g > best.0 {
            // The slide turns the normal about n_other × n, by `angle` away from the other.
            let n = normals[p.finger.index()];
            let along = normals[away_from.index()].cross(&n).cross(&n) * angle.signum();
            best = (g, along.try_normalize(1e-12).unwrap_or_else(Vector3::zeros));
        }
    }
    best.1 * (script.friction * p.mm * best.0)
}

/// A scripted demonstration (internal).
pub(crate) struct Script {
    pub name: &'static str,
    pub description: &'static str,
    pub shape: Shape,
    pub friction: f64,
    pub duration: f64,
    /// Initial object pose for the default hand; its position scales with the true hand.
    pub initial: Isometry3<f64>,
    pub waves: Vec<Wave>,
    pub contacts: Vec<ContactScript>,
    pub chords: Vec<ChordScript>,
    pub push: Option<NormalPush>,
    /// Posture of the fingers not touching the object, and the thumb IK reference.
    pub rest: HandJoints,
    pub thumb_reference: ThumbJoints,
    /// Grasp placement hints: the thumb's least MPJ + IJ flexion, and the reach each digit
    /// must have to spare beyond its contact (mm), for the motion and the squeeze.
    pub thumb_min_flex: f64,
    pub reserve_mm: f64,
}

// Where a script's contacts are. Distances and normals are the scene's
// (`waldo_scene::Surface`, posed queries); what follows is how a script names a point of
// a sphere, or of a cylinder's lateral surface, where every contact of a script lies.

/// Why the functions below need a sphere or a cylinder.
const UNSCRIPTED: &str = "scripts hold spheres and cylinders only (checked by `scriptable`)";

/// Whether a shape can be scripted: a sphere, or a cylinder touched on its lateral surface.
pub(crate) fn scriptable(shape: &Shape) -> bool {
    matches!(shape, Shape::Sphere(_) | Shape::Cylinder(_))
}

/// The outward normal (object frame) of the contact a script gives by the direction `n`:
/// `n` itself on a sphere; on a cylinder `n` less its axial part, normalised (the lateral
/// surface's normals turn about the axis only).
pub(crate) fn contact_normal(shape: &Shape, n: &Vector3<f64>) -> Vector3<f64> {
    match shape {
        Shape::Sphere(_) => *n,
        Shape::Cylinder(_) => Vector3::new(n.x, n.y, 0.0).normalize(),
        _ => unreachable!("{UNSCRIPTED}"),
    }
}

/// The point at distance `d` outside the surface along the outward normal `n` (object
/// frame) of a contact: on a sphere `n` alone fixes the point; on a cylinder `axial` is
/// the point's z.
pub(crate) fn offset_point(shape: &Shape, n: &Vector3<f64>, axial: f64, d: f64) -> Point3<f64> {
    match shape {
        Shape::Sphere(s) => Point3::from(n * (s.radius + d)),
        Shape::Cylinder(c) => Point3::from(contact_normal(shape, n) * (c.radius + d) + Vector3::z() * axial),
        _ => unreachable!("{UNSCRIPTED}"),
    }
}

/// Whether a base-frame point `p` lies on the part of the surface placed by `pose` that
/// contacts may use: all of a sphere; a cylinder's lateral surface, |z| ≤ half_length
/// (where the scene's cylinder, exact with its caps, is its lateral surface).
pub(crate) fn in_contact_band(shape: &Shape, pose: &Isometry3<f64>, p: &Point3<f64>) -> bool {
    match shape {
        Shape::Sphere(_) => true,
        Shape::Cylinder(c) => pose.inverse_transform_point(p).z.abs() <= c.half_length,
        _ => unreachable!("{UNSCRIPTED}"),
    }
}

/// The outward direction (object frame) of a surface point `p`: from a sphere's centre,
/// from a cylinder's axis.
pub(crate) fn radial(shape: &Shape, p: &Point3<f64>) -> Vector3<f64> {
    match shape {
        Shape::Sphere(_) => p.coords.normalize(),
        Shape::Cylinder(_) => Vector3::new(p.x, p.y, 0.0).normalize(),
        _ => unreachable!("{UNSCRIPTED}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use waldo_scene::{Cylinder, Sphere, Surface};

    #[test]
    fn sphere_and_cylinder_distances() {
        let s = Shape::Sphere(Sphere { radius: 25.0 });
        let at = s.closest(&Point3::new(0.0, 33.0, 0.0));
        let (n, d) = (at.normal, at.distance);
        assert!((d - 8.0).abs() < 1e-12 && (n - Vector3::y()).norm() < 1e-12);
        let c = Shape::Cylinder(Cylinder { radius: 3.5, half_length: 60.0 });
        let at = c.closest(&Point3::new(-11.5, 0.0, 20.0));
        let (n, d) = (at.normal, at.distance);
        assert!((d - 8.0).abs() < 1e-12 && (n + Vector3::x()).norm() < 1e-12);
        let p = offset_point(&c, &Vector3::new(0.0, 1.0, 0.0), 7.0, 8.0);
        assert_eq!(p, Point3::new(0.0, 11.5, 7.0));
        let pose =
            Isometry3::from_parts(Translation3::new(1.0, 2.0, 3.0), UnitQuaternion::from_euler_angles(0.3, -0.2, 0.1));
        let q = pose * Point3::new(0.0, 0.0, 30.0);
        let at = s.closest_posed(&pose, &q);
        let (n, d) = (at.normal, at.distance);
        assert!((d - 5.0).abs() < 1e-12 && (n - pose.rotation * Vector3::z()).norm() < 1e-12);
    }
}
