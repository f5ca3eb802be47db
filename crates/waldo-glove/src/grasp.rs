//! The wearer's grasp placed on the object: candidate placements of each digit's
//! contact, their inverse kinematics, and a score of each combination.
//!
//! People hold an object where their fingers reach it comfortably; a script gives the
//! grasp for the default hand (object position, contact normals, where on each fingertip
//! the contact should be, a thumb posture to start from) and this module adapts it to
//! the wearer's true hand: the object's position scales with the hand, and for a few
//! nearby object positions each digit's contact is searched in a cone around its nominal
//! normal (the thumb also over its redundant posture family) for a comfortable one: the
//! contact at its site on the fingertip, joints away from their limits, reach to spare
//! for the motion and the squeeze. A finger that pushes along its normal only (the
//! slider) is placed on the great circle of its two partners, where such a push can be
//! balanced (see [`crate::grip`]). Candidates come out best first; the playback takes
//! the first that plays through.

use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3, Vector4};
use waldo_hand::{Finger, FingerLimits, HandData, ThumbIkOptions, ThumbJoints};
use waldo_scene::Shape;

use crate::digit::{finger_q, thumb_q};
use crate::grip::{squeeze, tan_psi, Chord};
use crate::hand::{hand_scale, THUMB_RANGES};
use crate::rolling::tip_motion;
use crate::script::{contact_normal, offset_point, scriptable, ContactScript, Script};
use crate::true_hand::TrueHand;

/// One way of holding the object at the start of a demonstration.
#[derive(Debug, Clone)]
pub(crate) struct Grasp {
    /// The object's initial pose.
    pub initial: Isometry3<f64>,
    /// The initial q of each contact digit, in the script's contact order.
    pub q: Vec<Vector4<f64>>,
    pub score: f64,
}

/// A candidate contact of one digit.
#[derive(Debug, Clone, Copy)]
struct Placement {
    q: Vector4<f64>,
    tip: Point3<f64>,
    normal: Vector3<f64>,
    score: f64,
}

/// How many placements of each digit are combined.
const KEEP: usize = 3;

/// Unit vectors in cones around `n`: the axis and rings of 8 at the given angles.
fn cone(n: &Vector3<f64>, rings_deg: &[f64]) -> Vec<Vector3<f64>> {
    let n = n.normalize();
    let helper = if n.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
    let e1 = n.cross(&helper).normalize();
    let mut out = vec![n];
    for &a in rings_deg {
        for k in 0..8 {
            let phi = std::f64::consts::TAU * k as f64 / 8.0;
            let axis = Unit::new_normalize(e1 * phi.cos() + n.cross(&e1) * phi.sin());
            out.push(UnitQuaternion::from_axis_angle(&axis, a.to_radians()) * n);
        }
    }
    out
}

/// Distance of a value from the nearer end of a range (negative outside).
fn margin(v: f64, (lo, hi): (f64, f64)) -> f64 {
    (v - lo).min(hi - v)
}

/// How close the contact is to the wanted site on the fingertip: the cosine between the
/// contact direction (tip frame) and the site direction.
fn site_alignment(hand: &TrueHand, f: Finger, q: &Vector4<f64>, normal: &Vector3<f64>, site: &Vector3<f64>) -> f64 {
    let k = tip_motion(hand, f, q);
    -(k.rot.transpose() * normal).dot(&site.normalize())
}

/// The search for one script's grasp on one hand.
struct Placer<'a> {
    script: &'a Script,
    hand: TrueHand<'a>,
    r: f64,
    limits: FingerLimits,
    opts: ThumbIkOptions,
    data: HandData,
}

impl Placer<'_> {
    /// The best placements of one digit over candidate normals (base frame).
    fn place(&mut self, initial: &Isometry3<f64>, c: &ContactScript, normals: &[Vector3<f64>]) -> Vec<Placement> {
        let mut out = Vec::new();
        for n in normals {
            let n_obj = initial.rotation.inverse() * n;
            let tip = initial * offset_point(&self.script.shape, &n_obj, c.axial, self.r);
            let n = initial.rotation * contact_normal(&self.script.shape, &n_obj);
            let p =
                if c.finger == Finger::Thumb { self.place_thumb(c, &tip, &n) } else { self.place_finger(c, &tip, &n) };
            out.extend(p);
        }
        out.sort_by(|a, b| b.score.total_cmp(&a.score));
        out.truncate(KEEP);
        out
    }

    /// The thumb: the best of its redundant postures at this contact.
    fn place_thumb(&mut self, c: &ContactScript, tip: &Point3<f64>, n: &Vector3<f64>) -> Option<Placement> {
        let (hand, opts, script) = (self.hand, self.opts, self.script);
        let r0 = script.thumb_reference;
        let mut best: Option<Placement> = None;
        for (dtr, dabd) in [
            (0.0, 0.0),
            (0.3, 0.0),
            (-0.3, 0.0),
            (0.0, 0.3),
            (0.0, -0.3),
            (0.3, 0.3),
            (-0.3, -0.3),
            (0.3, -0.3),
            (-0.3, 0.3),
        ] {
            let reference = ThumbJoints { tr: r0.tr + dtr, abd: r0.abd + dabd, ..r0 };
            let Ok(ik) = hand.thumb_ik(tip, &reference, &opts, &mut self.data) else { continue };
            let j = ik.joints;
            let m = [j.tr, j.abd, j.mpj, j.ij]
                .iter()
                .zip(THUMB_RANGES.iter())
                .map(|(v, rg)| margin(*v, *rg))
                .fold(f64::INFINITY, f64::min);
            let flex = j.mpj + j.ij;
            if m < 0.1 || flex < script.thumb_min_flex {
                continue;
            }
            // Reach to spare: into the object (the squeeze, the object moving away) and
            // along +x (the object's translations).
            let res = script.reserve_mm;
            if hand.thumb_ik(&(tip - n * res), &j, &opts, &mut self.data).is_err()
                || hand
                    .thumb_ik(&(tip + Vector3::x() * (0.8 * res) - n * (0.4 * res)), &j, &opts, &mut self.data)
                    .is_err()
            {
                continue;
            }
            let q = thumb_q(&j);
            let site = site_alignment(&hand, Finger::Thumb, &q, n, &c.site);
            if site < 0.3 {
                continue;
            }
            let score = site + 0.5 * m.min(0.4) + 0.8 * flex.clamp(0.0, 1.2);
            if best.map_or(true, |b| score > b.score) {
                best = Some(Placement { q, tip: *tip, normal: *n, score });
            }
        }
        best
    }

    /// A parallel finger: its IK (the finger has no redundancy).
    fn place_finger(&mut self, c: &ContactScript, tip: &Point3<f64>, n: &Vector3<f64>) -> Option<Placement> {
        let (hand, limits, res) = (self.hand, self.limits, self.script.reserve_mm);
        let j = hand.finger_ik(c.finger, tip, 0.0).ok()?.joints;
        if !limits.violations(&j).is_empty() {
            return None;
        }
        let m = margin(j.mpj, limits.mpj).min(margin(j.pij, limits.pij)).min(margin(j.dij, limits.dij));
        if m < 0.15 || j.abd.abs() > 0.3 {
            return None;
        }
        if hand.finger_ik(c.finger, &(tip - n * (0.8 * res)), j.abd).is_err()
            || hand.finger_ik(c.finger, &(tip + n * (0.5 * res)), j.abd).is_err()
        {
            return None;
        }
        // The lever of the abduction: how far the tip is from the knuckle's y line; a
        // short lever turns small sideways motions into large abductions.
        let fp = hand.model.profile().finger(c.finger);
        let lever = (tip.x - fp.lengths[0]).hypot(tip.z - fp.base_z);
        let q = finger_q(&j);
        let site = site_alignment(&hand, c.finger, &q, n, &c.site);
        if site < 0.4 || lever < 24.0 {
            return None;
        }
        let score = site + 0.5 * m.min(0.4) - 1.5 * j.abd.abs() + 0.03 * lever.min(45.0);
        Some(Placement { q, tip: *tip, normal: *n, score })
    }

    /// Candidate normals of a contact around its nominal one.
    fn candidate_normals(&self, initial: &Isometry3<f64>, c: &ContactScript) -> Vec<Vector3<f64>> {
        match self.script.shape {
            // A cylinder's normals turn about its axis only.
            Shape::Cylinder(_) => {
                let axis = Unit::new_normalize(initial.rotation * Vector3::z());
                [-30.0f64, -20.0, -10.0, 0.0, 10.0, 20.0, 30.0]
                    .iter()
                    .map(|a| UnitQuaternion::from_axis_angle(&axis, a.to_radians()) * c.normal.normalize())
                    .collect()
            }
            _ if c.finger == Finger::Thumb => cone(&c.normal, &[8.0, 16.0, 24.0, 32.0]),
            _ => cone(&c.normal, &[8.0, 16.0, 24.0]),
        }
    }
}

/// Grasp candidates for a script on a hand, best first.
pub(crate) fn candidates(script: &Script, hand: TrueHand, r: f64) -> Vec<Grasp> {
    if !scriptable(&script.shape) {
        return Vec::new();
    }
    let mut placer = Placer {
        script,
        hand,
        r,
        limits: FingerLimits::default(),
        opts: ThumbIkOptions::default(),
        data: HandData::new(),
    };
    let base = script.initial.translation.vector * hand_scale(hand.model.profile());
    let offsets = [
        Vector3::zeros(),
        Vector3::new(-5.0, 0.0, 0.0),
        Vector3::new(5.0, 0.0, 0.0),
        Vector3::new(0.0, -5.0, 0.0),
        Vector3::new(0.0, 5.0, 0.0),
        Vector3::new(0.0, 0.0, -5.0),
        Vector3::new(0.0, 0.0, 5.0),
    ];
    let pusher = script.push.map(|p| p.finger);
    let mut out = Vec::new();
    for off in offsets {
        let initial = Isometry3::from_parts(Translation3::from(base + off), script.initial.rotation);
        // Every digit but the pusher, independently.
        let mut per_digit: Vec<Vec<Placement>> = Vec::new();
        for c in &script.contacts {
            if Some(c.finger) == pusher {
                per_digit.push(Vec::new());
            } else {
                let normals = placer.candidate_normals(&initial, c);
                per_digit.push(placer.place(&initial, c, &normals));
            }
        }
        let slots: Vec<usize> = (0..per_digit.len()).filter(|&i| Some(script.contacts[i].finger) != pusher).collect();
        if slots.iter().any(|&i| per_digit[i].is_empty()) {
            continue;
        }
        for pick in combinations(&per_digit, &slots) {
            let mut pick = pick;
            if let Some(p) = script.push {
                // The pusher on its partners' great circle, near its nominal normal.
                let i = script.contacts.iter().position(|c| c.finger == p.finger).expect("the pusher touches");
                let partner = |f: Finger| script.contacts.iter().position(|c| c.finger == f).and_then(|k| pick[k]);
                let (Some(a), Some(b)) = (partner(p.partners[0]), partner(p.partners[1])) else { continue };
                let k = a.normal.cross(&b.normal).normalize();
                let n0 = script.contacts[i].normal.normalize();
                let on = (n0 - k * n0.dot(&k)).normalize();
                let normals: Vec<Vector3<f64>> = [0.0f64, -6.0, 6.0, -12.0, 12.0, -18.0, 18.0]
                    .iter()
                    .map(|d| UnitQuaternion::from_axis_angle(&Unit::new_normalize(k), d.to_radians()) * on)
                    .collect();
                let placed = placer.place(&initial, &script.contacts[i], &normals);
                let Some(best) = placed.first() else { continue };
                pick[i] = Some(*best);
            }
            let pick: Vec<Placement> = pick.into_iter().map(|p| p.expect("every digit placed")).collect();
            if let Some(score) = combination_score(script, &pick, r) {
                out.push(Grasp { initial, q: pick.iter().map(|p| p.q).collect(), score: score - 0.01 * off.norm() });
            }
        }
    }
    out.sort_by(|a, b| b.score.total_cmp(&a.score));
    out
}

/// Every combination of the placements in `slots` (the other entries `None`).
fn combinations(per_digit: &[Vec<Placement>], slots: &[usize]) -> Vec<Vec<Option<Placement>>> {
    let mut out = vec![vec![None; per_digit.len()]];
    for &s in slots {
        let mut next = Vec::new();
        for partial in &out {
            for p in &per_digit[s] {
                let mut v = partial.clone();
                v[s] = Some(*p);
                next.push(v);
            }
        }
        out = next;
    }
    out
}

/// The score of a set of contacts together, or `None` when the fingertips overlap or
/// the squeeze would leave a friction cone (or a push, or a sliding pusher's drag,
/// cannot be balanced).
fn combination_score(script: &Script, pick: &[Placement], r: f64) -> Option<f64> {
    let mut tips = [Point3::origin(); 5];
    let mut normals = [Vector3::zeros(); 5];
    for (c, p) in script.contacts.iter().zip(pick) {
        tips[c.finger.index()] = p.tip;
        normals[c.finger.index()] = p.normal;
    }
    for (i, a) in pick.iter().enumerate() {
        for b in &pick[i + 1..] {
            if (a.tip - b.tip).norm() < 2.0 * r + 2.0 {
                return None;
            }
        }
    }
    let chords: Vec<Chord> = script.chords.iter().map(|c| Chord { a: c.a, b: c.b, mm: c.mm }).collect();
    // A pusher may slide either way along its partners' great circle, dragging with
    // kinetic friction (see `crate::grip`): the partners must hold against that too.
    let mut drags = vec![Vector3::zeros()];
    if let Some(p) = script.push {
        let n = normals[p.finger.index()];
        let k = normals[p.partners[0].index()].cross(&normals[p.partners[1].index()]);
        if let Some(t) = k.cross(&n).try_normalize(1e-9) {
            drags.push(t * (script.friction * p.mm));
            drags.push(-t * (script.friction * p.mm));
        }
    }
    let mut worst: f64 = 0.0;
    for drag in drags {
        let w = squeeze(&tips, &normals, &chords, script.push, drag).ok()?;
        for c in &script.contacts {
            let i = c.finger.index();
            if w[i].norm() > 0.0 && script.push.map(|p| p.finger) != Some(c.finger) {
                worst = worst.max(tan_psi(&w[i], &normals[i]));
            }
        }
    }
    if worst > 0.6 * script.friction {
        return None;
    }
    Some(pick.iter().map(|p| p.score).sum::<f64>() - worst)
}
