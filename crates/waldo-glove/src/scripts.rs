//! The scripted demonstrations (a)–(d), written for the default hand and scaled to the
//! wearer's: the object's initial position scales with the hand's common length factor;
//! contacts are given by their outward normals.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use waldo_hand::{Finger, FingerJoints, HandJoints, ThumbJoints};

use crate::grip::NormalPush;
use crate::script::{ChordScript, ContactScript, Phase, PhaseKind, Script, Wave};
use waldo_scene::{Cylinder, Shape, Sphere};

fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
    Vector3::new(x, y, z).normalize()
}

fn at(x: f64, y: f64, z: f64) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::new(x, y, z), UnitQuaternion::identity())
}

/// The fingers that do not touch the object: curled toward the palm, out of the way.
fn rest() -> HandJoints {
    let curled = FingerJoints { abd: 0.0, mpj: 1.2, pij: 1.5, dij: 1.0 };
    let tucked = FingerJoints { abd: 0.05, mpj: 1.45, pij: 1.7, dij: 1.1 };
    HandJoints {
        thumb: ThumbJoints { tr: 0.8, abd: 0.5, mctwist: 0.52, mpj: 0.3, ij: 0.3 },
        fingers: [curled, curled, tucked, tucked],
    }
}

fn chord(a: Finger, b: Finger, mm: f64) -> ChordScript {
    ChordScript { a, b, mm, released: Vec::new() }
}

/// The pad of a fingertip: palmar and toward the tip end (tip frame).
fn pad() -> Vector3<f64> {
    v(0.45, 0.9, 0.0)
}

fn contact(finger: Finger, normal: Vector3<f64>) -> ContactScript {
    ContactScript { finger, normal, axial: 0.0, site: pad(), phases: Vec::new() }
}

/// Centre and contact normals of the three-fingered grasp on the 50 mm sphere.
pub(crate) const SPHERE_CENTRE: [f64; 3] = [86.0, 70.0, -6.0];

fn tripod_contacts() -> Vec<ContactScript> {
    vec![
        contact(Finger::Thumb, v(-0.88, 0.34, 0.34)),
        contact(Finger::Index, v(0.97, -0.17, 0.18)),
        contact(Finger::Middle, v(0.87, 0.0, -0.50)),
    ]
}

fn wave(axis: Vector3<f64>, rotation: bool, amplitude: f64, period: f64, phase: f64, on: f64, off: f64) -> Wave {
    Wave { axis, rotation, amplitude, period, phase, on, off, fade: 1.5 }
}

/// The 50 mm sphere held in the tripod of thumb, index and middle, still, for `duration`
/// seconds: what the sphere scripts share; each sets its motion, contacts and chords.
fn held_sphere(name: &'static str, description: &'static str, duration: f64) -> Script {
    Script {
        name,
        description,
        shape: Shape::Sphere(Sphere { radius: 25.0 }),
        friction: 1.0,
        duration,
        initial: at(SPHERE_CENTRE[0], SPHERE_CENTRE[1], SPHERE_CENTRE[2]),
        waves: vec![],
        contacts: tripod_contacts(),
        chords: vec![],
        push: None,
        rest: rest(),
        thumb_reference: ThumbJoints { tr: 1.3, abd: 0.4, mctwist: 0.52, mpj: 0.45, ij: 0.4 },
        thumb_min_flex: 0.6,
        reserve_mm: 12.0,
    }
}

/// (a) Sec. 6.4.2: a 50 mm sphere in thumb, index and middle, rotated about y both ways
/// and translated in x and z, for 30 s.
pub(crate) fn sphere() -> Script {
    let (on, off) = (0.5, 30.0);
    Script {
        waves: vec![
            wave(Vector3::y(), true, 0.2, 9.5, 0.0, on, off),
            wave(Vector3::x(), false, 6.0, 7.0, 0.0, on, off),
            wave(Vector3::z(), false, 3.0, 12.5, 0.0, on, off),
        ],
        chords: vec![chord(Finger::Thumb, Finger::Index, 2.5), chord(Finger::Thumb, Finger::Middle, 2.5)],
        ..held_sphere(
            "sphere",
            "Sec. 6.4.2: a 50 mm sphere held by thumb, index and middle, rotated about y both ways and translated in x and z for 30 s",
            30.0,
        )
    }
}

/// (e) The sphere of (a) at a person's brisk pace: the same amplitudes, about five times
/// as fast (turned ±11° about y every 2 s, moved ±6 mm in x every 1.5 s and ±3 mm in z
/// every 2.6 s, for 12 s: peak 0.63 rad/s and 25 mm/s, where (a) moves at 0.13 rad/s
/// and 5 mm/s).
pub(crate) fn brisk() -> Script {
    let (on, off) = (0.5, 12.0);
    Script {
        waves: vec![
            Wave { fade: 0.6, ..wave(Vector3::y(), true, 0.2, 2.0, 0.0, on, off) },
            Wave { fade: 0.6, ..wave(Vector3::x(), false, 6.0, 1.5, 0.0, on, off) },
            Wave { fade: 0.6, ..wave(Vector3::z(), false, 3.0, 2.6, 0.0, on, off) },
        ],
        chords: vec![chord(Finger::Thumb, Finger::Index, 2.5), chord(Finger::Thumb, Finger::Middle, 2.5)],
        ..held_sphere(
            "brisk",
            "the sphere of (a) at a brisk pace: turned ±11° about y every 2 s, moved ±6 mm in x every 1.5 s and ±3 mm in z every 2.6 s, for 12 s",
            12.0,
        )
    }
}

/// (b) A pencil (a 7 mm cylinder) pinched between the thumb's pad and the radial side of
/// the index tip (a lateral pinch) and rolled: turned about its axis both ways and moved
/// across the fingertips.
pub(crate) fn pencil() -> Script {
    // For the default hand: the index curled (MPJ 1.5, PIJ 0.84), the thumb 23 mm (2r +
    // 7 mm) toward its radial side; the pencil stands out of the palm.
    let centre = Vector3::new(54.8, 65.9, 11.5);
    let axis = Vector3::y();
    let rotation = UnitQuaternion::rotation_between(&Vector3::z(), &axis).expect("not opposite");
    let across = -Vector3::z(); // from the thumb to the index
    let roll_dir = axis.cross(&across).normalize();
    let (on, off) = (0.5, 12.0);
    let mut index = contact(Finger::Index, across);
    index.site = v(0.2, 0.3, 0.93); // the radial side of the index tip
    Script {
        name: "pencil",
        description: "a pencil (7 mm cylinder) pinched between the thumb's pad and the index's side and rolled: turned about its axis both ways and moved across the fingertips",
        shape: Shape::Cylinder(Cylinder { radius: 3.5, half_length: 60.0 }),
        friction: 1.0,
        duration: 12.0,
        initial: Isometry3::from_parts(Translation3::from(centre), rotation),
        waves: vec![
            Wave { axis, rotation: true, amplitude: 1.2, period: 4.0, phase: 0.0, on, off, fade: 1.0 },
            Wave { axis: roll_dir, rotation: false, amplitude: 3.0, period: 5.5, phase: 0.0, on, off, fade: 1.0 },
        ],
        contacts: vec![contact(Finger::Thumb, -across), index],
        chords: vec![chord(Finger::Thumb, Finger::Index, 2.5)],
        push: None,
        rest: rest(),
        thumb_reference: ThumbJoints { tr: 0.88, abd: 0.2, mctwist: 0.52, mpj: 0.72, ij: 0.82 },
        thumb_min_flex: 0.6,
        reserve_mm: 6.0,
    }
}

/// (c) A regrasp: the middle lifts off, moves and lands on a new contact while the thumb
/// and index hold the sphere.
pub(crate) fn regrasp() -> Script {
    let mut contacts = tripod_contacts();
    contacts[2].phases.push(Phase {
        t0: 4.0,
        t1: 6.0,
        kind: PhaseKind::Regrasp { away_from: Finger::Index, angle: 0.25, lift: 14.0 },
    });
    let mut tm = chord(Finger::Thumb, Finger::Middle, 3.0);
    tm.released.push((4.0, 6.0));
    Script {
        waves: vec![
            wave(Vector3::y(), true, 0.2, 3.0, 0.0, 0.5, 3.5),
            wave(Vector3::y(), true, 0.2, 3.0, 0.0, 6.5, 9.5),
            wave(Vector3::x(), false, 5.0, 3.0, 0.5, 6.5, 9.5),
        ],
        contacts,
        chords: vec![chord(Finger::Thumb, Finger::Index, 3.0), tm],
        ..held_sphere(
            "regrasp",
            "the sphere in thumb, index and middle; the middle lifts off, moves and lands on a new contact while thumb and index hold",
            10.0,
        )
    }
}

/// (d) A slide: the middle slides along the sphere and back while the thumb and index
/// hold it still. The middle presses 1 mm and, sliding, drags with μ × 1 mm (Coulomb);
/// thumb and index squeeze 4 mm, so that each carries its share of the drag well
/// inside its cone (tan ψ ≤ 0.57 with μ = 1). The path lies in the plane of the three
/// fingertips (the grasp placement puts the middle on its partners' great circle), where
/// the three forces can balance.
pub(crate) fn slide() -> Script {
    let mut contacts = tripod_contacts();
    contacts[2].phases.push(Phase {
        t0: 1.0,
        t1: 3.0,
        kind: PhaseKind::Slide { away_from: Finger::Index, angle: 0.3 },
    });
    contacts[2].phases.push(Phase {
        t0: 4.0,
        t1: 6.0,
        kind: PhaseKind::Slide { away_from: Finger::Index, angle: -0.3 },
    });
    Script {
        contacts,
        chords: vec![chord(Finger::Thumb, Finger::Index, 4.0)],
        push: Some(NormalPush { finger: Finger::Middle, mm: 1.0, partners: [Finger::Thumb, Finger::Index] }),
        ..held_sphere(
            "slide",
            "the sphere held still by thumb and index; the middle slides along its surface and back",
            7.0,
        )
    }
}

/// Every script, in file order.
pub(crate) fn all() -> Vec<Script> {
    vec![sphere(), pencil(), regrasp(), slide(), brisk()]
}
