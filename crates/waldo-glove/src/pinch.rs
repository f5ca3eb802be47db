//! Calibration pinches and separation (rod) tests of the simulated wearer.
//!
//! - Calibration (Sec. 4.2.1, 4.2.2): the thumb tip against the index, middle and ring
//!   tips in turn, the fingers rolling over each other while in contact; 80 diverse poses
//!   per pair, the `pair` column filled. Under the true profile the two tip points
//!   coincide, up to the soft fingertips' deformation (Sec. 4.2.1.4).
//! - Separation (Sec. 4.2.1.4, Figure 4-2): rods of 12.5, 25.5, 40.5, 50 and 64 mm held
//!   between the thumb and index pads; under the true profile the tip points are the
//!   rod's length apart (less the pads' compression when deformation is on), the
//!   `separation_mm` column filled.
//!
//! Poses are drawn at random within the biological joint ranges, kept when the pads face
//! each other, then thinned to the most diverse set (farthest-point selection in the
//! space of the glove's readings, decoded under the default profile: what a real system
//! could select by, never the hidden joint angles) and ordered into a short tour, as a person rolling the fingertips would pass
//! through them. The DIJ/PIJ ratio of the touching finger varies pose to pose (0.55 to
//! 0.8 around the model's 2/3), as real fingers do; this also keeps the DIJ and PIJ
//! parameters apart for calibration. The finger's posture is drawn, the thumb's comes
//! from its IK (nearest a random reference, its redundancy giving the variety).

use nalgebra::{Point3, Vector3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use waldo_hand::{
    forward_kinematics, Finger, FingerJoints, FingerLimits, HandData, HandJoints, HandModel, HandProfile,
    ThumbIkOptions, ThumbJoints,
};

use crate::error::GloveError;
use crate::hand::THUMB_RANGES;
use crate::simulated::{Motion, Posture};
use crate::true_hand::{pinky_now, TrueHand};
use crate::wearer::Wearer;

/// The rods of the separation test (mm, Sec. 4.2.1.4).
pub const RODS_MM: [f64; 5] = [12.5, 25.5, 40.5, 50.0, 64.0];

/// Options of the pinch scripts.
#[derive(Debug, Clone, PartialEq)]
pub struct PinchOptions {
    /// Poses per calibration pair (the thesis records 80 over 40 s).
    pub poses_per_pair: usize,
    /// The fingers that pinch the thumb in the calibration recording.
    pub pairs: Vec<Finger>,
    /// Time between calibration poses (s).
    pub period_s: f64,
    /// Poses per rod in the separation test (the thesis's Figure 4-2: 300 in all).
    pub poses_per_rod: usize,
    /// Candidates drawn per kept pose before thinning.
    pub oversample: usize,
}

impl Default for PinchOptions {
    fn default() -> Self {
        PinchOptions {
            poses_per_pair: 80,
            pairs: vec![Finger::Index, Finger::Middle, Finger::Ring],
            period_s: 0.5,
            poses_per_rod: 60,
            oversample: 4,
        }
    }
}

/// The truth of one pinch or rod pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PinchTruth {
    pub pair: Finger,
    /// The rod's length, in a separation test.
    pub separation_mm: Option<f64>,
    /// The true thumb and finger tip points (base frame).
    pub thumb_tip: Point3<f64>,
    pub finger_tip: Point3<f64>,
}

/// A pinch recording's motion and truth.
#[derive(Debug, Clone, PartialEq)]
pub struct PinchSet {
    pub motion: Motion,
    pub truth: Vec<PinchTruth>,
}

fn uniform(rng: &mut ChaCha8Rng, (lo, hi): (f64, f64)) -> f64 {
    rng.gen_range(lo..=hi)
}

/// A relaxed posture for the fingers that are not pinching.
fn relaxed(rng: &mut ChaCha8Rng) -> FingerJoints {
    let pij = uniform(rng, (0.3, 1.4));
    FingerJoints {
        abd: uniform(rng, (-0.1, 0.1)),
        mpj: uniform(rng, (0.3, 1.2)),
        pij,
        dij: pij * uniform(rng, (0.55, 0.8)),
    }
}

/// The thumb posture range the pinches draw from (inside [`THUMB_RANGES`]).
const THUMB_DRAW: [(f64, f64); 4] = [(0.1, 1.6), (-0.3, 1.2), (0.0, 1.2), (0.0, 1.4)];

struct Candidate {
    joints: HandJoints,
    truth: PinchTruth,
    /// Normalised joint coordinates for diversity.
    key: [f64; 8],
}

/// Draw candidate poses until `want` are found (or the attempts run out): the finger's
/// posture at random within its ranges, then the thumb's by IK from a random reference
/// posture (its redundancy gives the thumb's variety).
fn draw_candidates(
    wearer: &Wearer,
    model: &HandModel,
    pair: Finger,
    rod: Option<f64>,
    want: usize,
    rng: &mut ChaCha8Rng,
) -> Vec<Candidate> {
    let limits = FingerLimits::default();
    let mut data = HandData::new();
    // Reachable targets converge in a few tens of iterations; give up early on the rest.
    let opts = ThumbIkOptions { max_iterations: 60, ..ThumbIkOptions::default() };
    let k = pair.parallel_index().expect("a finger pairs with the thumb");
    let quirks = wearer.quirks();
    let hand = TrueHand::new(model, quirks);
    let thumb_reach: f64 = 0.97 * model.profile().thumb.lengths.iter().sum::<f64>();
    let mut out: Vec<Candidate> = Vec::new();
    let max_attempts = want * 100;
    for _ in 0..max_attempts {
        if out.len() >= want {
            break;
        }
        // Fresh draws explore; once some poses are found, most draws perturb one of them
        // (the pinchable region of a small finger is small), which the diversity
        // selection below spreads out again.
        let perturb = if out.len() >= 5 && rng.gen_bool(0.75) { Some(&out[rng.gen_range(0..out.len())]) } else { None };
        let (fj, reference) = match perturb {
            None => {
                let ratio = uniform(rng, (0.55, 0.8));
                let pij = uniform(rng, (0.2, limits.pij.1));
                let fj = FingerJoints {
                    abd: uniform(rng, limits.abd),
                    mpj: uniform(rng, (0.0, limits.mpj.1)),
                    pij,
                    dij: ratio * pij,
                };
                let reference = ThumbJoints {
                    tr: uniform(rng, THUMB_DRAW[0]),
                    abd: uniform(rng, THUMB_DRAW[1]),
                    mctwist: 0.0,
                    mpj: uniform(rng, THUMB_DRAW[2]),
                    ij: uniform(rng, THUMB_DRAW[3]),
                };
                (fj, reference)
            }
            Some(c) => {
                let g = |rng: &mut ChaCha8Rng, sd: f64| -> f64 { sd * rng.gen_range(-1.0..=1.0) };
                let f0 = c.joints.fingers[k];
                let ratio = (f0.dij / f0.pij + g(rng, 0.05)).clamp(0.55, 0.8);
                let pij = (f0.pij + g(rng, 0.2)).clamp(0.2, limits.pij.1);
                let fj = FingerJoints {
                    abd: (f0.abd + g(rng, 0.15)).clamp(limits.abd.0, limits.abd.1),
                    mpj: (f0.mpj + g(rng, 0.2)).clamp(0.0, limits.mpj.1),
                    pij,
                    dij: ratio * pij,
                };
                let t0 = c.joints.thumb;
                let reference = ThumbJoints {
                    tr: t0.tr + g(rng, 0.3),
                    abd: t0.abd + g(rng, 0.3),
                    mctwist: 0.0,
                    mpj: t0.mpj + g(rng, 0.3),
                    ij: t0.ij + g(rng, 0.3),
                };
                (fj, reference)
            }
        };
        let mut joints = HandJoints {
            thumb: ThumbJoints::default(),
            fingers: [relaxed(rng), relaxed(rng), relaxed(rng), relaxed(rng)],
        };
        joints.fingers[k] = fj;
        if !limits.violations(&fj).is_empty() {
            continue;
        }
        forward_kinematics(model, &mut data, &joints);
        let finger_tip = data.tip(pair);
        let finger_pad = data.tip_frame(pair).rotation.matrix().column(1).into_owned();
        // Where the thumb's tip goes: on the finger's tip, or a rod's length away along a
        // direction near the finger pad's normal. Soft fingertips let the measured tips
        // pass each other by the pads' compression and a shear (Sec. 4.2.1.4).
        let (dir, length) = match rod {
            None => (finger_pad, 0.0),
            Some(l) => {
                let jitter =
                    Vector3::new(rng.gen_range(-0.4..=0.4), rng.gen_range(-0.4..=0.4), rng.gen_range(-0.4..=0.4));
                ((finger_pad + jitter).normalize(), l)
            }
        };
        let (mut squeeze, mut shear) = (0.0, Vector3::zeros());
        if wearer.imperfections.deformation {
            (squeeze, shear) = wearer.deformation.draw(&dir, rng);
        }
        let target = finger_tip + dir * (length - squeeze) + shear;
        if target.coords.norm() > thumb_reach {
            continue;
        }
        let Ok(ik) = hand.thumb_ik(&target, &reference, &opts, &mut data) else { continue };
        let th = ik.joints;
        if ![th.tr, th.abd, th.mpj, th.ij].iter().zip(THUMB_DRAW.iter()).all(|(v, (lo, hi))| v >= lo && v <= hi) {
            continue;
        }
        joints.thumb = th;
        let pinky = pinky_now(quirks.pinky_abd, rng);
        let Ok(joints) = hand.posture(&joints, pinky) else { continue };
        forward_kinematics(model, &mut data, &joints);
        let thumb_tip = data.tip(Finger::Thumb);
        let thumb_pad = data.tip_frame(Finger::Thumb).rotation.matrix().column(1).into_owned();
        // The pads face each other (rolling contact), or each faces the rod.
        let facing = match rod {
            None => thumb_pad.dot(&finger_pad) <= 0.0,
            Some(_) => thumb_pad.dot(&-dir) >= 0.3 && finger_pad.dot(&dir) >= 0.5,
        };
        if !facing {
            continue;
        }
        // The diversity key from what a real system has, the glove's readings (decoded
        // under the default profile, noise aside), never the hidden joint angles.
        let Ok(seen) = wearer.sensed(&joints) else { continue };
        let seen = waldo_hand::joints_from_sensors(&HandProfile::default(), &seen);
        let (st, sf) = (seen.thumb, seen.fingers[k]);
        let norm = |v: f64, (lo, hi): (f64, f64)| (v - lo) / (hi - lo);
        let seen_ratio = if sf.pij.abs() > 1e-6 { sf.dij / sf.pij } else { 2.0 / 3.0 };
        let key = [
            norm(st.tr, THUMB_RANGES[0]),
            norm(st.abd, THUMB_RANGES[1]),
            norm(st.mpj, THUMB_RANGES[2]),
            norm(st.ij, THUMB_RANGES[3]),
            norm(sf.abd, limits.abd),
            norm(sf.mpj, limits.mpj),
            norm(sf.pij, limits.pij),
            norm(seen_ratio.clamp(0.4, 1.0), (0.55, 0.8)) * 0.5,
        ];
        out.push(Candidate { joints, truth: PinchTruth { pair, separation_mm: rod, thumb_tip, finger_tip }, key });
    }
    out
}

fn dist2(a: &[f64; 8], b: &[f64; 8]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// The `n` most diverse candidates (farthest-point selection), in a nearest-neighbour
/// tour.
fn diverse(cands: Vec<Candidate>, n: usize) -> Vec<Candidate> {
    if cands.len() <= n {
        return cands;
    }
    let mut chosen: Vec<usize> = vec![0];
    let mut d: Vec<f64> = cands.iter().map(|c| dist2(&c.key, &cands[0].key)).collect();
    while chosen.len() < n {
        let (i, _) = d.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).expect("candidates");
        chosen.push(i);
        for (j, c) in cands.iter().enumerate() {
            d[j] = d[j].min(dist2(&c.key, &cands[i].key));
        }
    }
    // A nearest-neighbour tour through the chosen poses.
    let mut tour = vec![chosen[0]];
    let mut left: Vec<usize> = chosen[1..].to_vec();
    while !left.is_empty() {
        let last = *tour.last().expect("non-empty");
        let (k, _) = left
            .iter()
            .enumerate()
            .min_by(|a, b| {
                dist2(&cands[*a.1].key, &cands[last].key).total_cmp(&dist2(&cands[*b.1].key, &cands[last].key))
            })
            .expect("non-empty");
        tour.push(left.remove(k));
    }
    let mut slots: Vec<Option<Candidate>> = cands.into_iter().map(Some).collect();
    tour.into_iter().map(|i| slots[i].take().expect("chosen once")).collect()
}

/// The calibration recording's motion: each pair in turn, `poses_per_pair` poses each.
pub fn calibration(wearer: &Wearer, opts: &PinchOptions, rng: &mut ChaCha8Rng) -> Result<PinchSet, GloveError> {
    wearer.profile.validate()?;
    let model = HandModel::new(wearer.profile);
    let mut set = PinchSet { motion: Motion::default(), truth: Vec::new() };
    for &pair in &opts.pairs {
        if pair == Finger::Thumb {
            return Err(GloveError::Simulation("the thumb cannot pinch itself".into()));
        }
        add_poses(&mut set, wearer, &model, pair, None, opts.poses_per_pair, opts, rng).map_err(|n| {
            GloveError::Simulation(format!(
                "only {n} of {} thumb–{pair} pinch poses are reachable by this hand",
                opts.poses_per_pair
            ))
        })?;
    }
    Ok(set)
}

/// Append `count` diverse poses of the thumb against `finger` (touching, or holding a
/// rod of `separation` mm) to `set`, 100 Hz apart; `Err(n)` when only n are reachable.
#[allow(clippy::too_many_arguments)]
fn add_poses(
    set: &mut PinchSet,
    wearer: &Wearer,
    model: &HandModel,
    finger: Finger,
    separation: Option<f64>,
    count: usize,
    opts: &PinchOptions,
    rng: &mut ChaCha8Rng,
) -> Result<(), usize> {
    let cands = draw_candidates(wearer, model, finger, separation, count * opts.oversample, rng);
    if cands.len() < count {
        return Err(cands.len());
    }
    for c in diverse(cands, count) {
        let t = set.motion.postures.len() as f64 * opts.period_s;
        set.motion.postures.push(Posture { t, joints: c.joints, pair: Some(finger), separation_mm: separation });
        set.truth.push(c.truth);
    }
    Ok(())
}

/// The fingers that hold the separation test's rods against the thumb. The thesis holds
/// them with the index (Figure 4-2); waldo adds the middle, so that the calibration
/// sees the size of both fingers of a tripod grasp beside the thumb (pinches alone
/// cannot see it; on the simulated wearers the middle's rods lower the noisy sphere's
/// rotation error on most hands, e.g. 0.067 → 0.051 rad on wearer 7).
pub const ROD_FINGERS: [Finger; 2] = [Finger::Index, Finger::Middle];

/// The separation test's motion: every rod of [`RODS_MM`] between the thumb and each
/// of [`ROD_FINGERS`], `poses_per_rod` poses each, 100 Hz apart.
pub fn separation(wearer: &Wearer, opts: &PinchOptions, rng: &mut ChaCha8Rng) -> Result<PinchSet, GloveError> {
    wearer.profile.validate()?;
    let model = HandModel::new(wearer.profile);
    let mut set = PinchSet { motion: Motion::default(), truth: Vec::new() };
    for finger in ROD_FINGERS {
        for rod in RODS_MM {
            add_poses(&mut set, wearer, &model, finger, Some(rod), opts.poses_per_rod, opts, rng).map_err(|n| {
                GloveError::Simulation(format!(
                    "only {n} of {} poses holding the {rod} mm rod between thumb and {finger} are reachable by this hand",
                    opts.poses_per_rod
                ))
            })?;
        }
    }
    Ok(set)
}
