//! The wearer's hand where it departs from the model's kinematics (`docs/wearer.md`).
//!
//! The model ties the distal joint to the proximal one for its IK (DIJ = 2/3 PIJ,
//! Eq. 4-24), makes the thumb's unsensed MCtwist a linear function of its TR and ABD
//! sensors (Eq. 4-12), and moves the little finger's abduction with the ring's through
//! their shared sensor (Sec. 4.2.2.2). A person's hand does none of these exactly:
//!
//! - each finger has its own DIJ/PIJ ratio, which differs between grasps ([`HandQuirks::dij_per_pij`]);
//! - the thumb's pronation bends away from the linear law, quadratically about the working
//!   posture ([`HandQuirks::twist_tr2`], [`HandQuirks::twist_tr_abd`]);
//! - the little finger abducts partly on its own, unseen by the glove ([`HandQuirks::pinky_abd`]).
//!
//! [`TrueHand`] is the model's kinematics with these departures: its digits' joints, the
//! tip Jacobians of the rolling integrator and the IK that places the scripted fingertips
//! all honour them, so the simulated person's tips are where the departures put them
//! while the glove reports only what its sensors see.

use nalgebra::{Point3, Vector4};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use waldo_hand::{
    finger_ik_ratio, thumb_ik_with, thumb_mctwist_of, Finger, FingerIk, FingerJoints, HandData, HandJoints, HandModel,
    IkError, ThumbIk, ThumbIkOptions, ThumbJoints,
};

use crate::wearer::{Imperfections, TWIST_REFERENCE};

/// The model's DIJ/PIJ ratio (Eq. 4-24).
pub const MODEL_DIJ_PER_PIJ: f64 = 2.0 / 3.0;

/// How a hand departs from the model's kinematics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandQuirks {
    /// Per parallel finger (index .. little): DIJ = this × PIJ.
    pub dij_per_pij: [f64; 4],
    /// MCtwist beyond the sensor model's: `twist_tr2`·ΔTR² + `twist_tr_abd`·ΔTR·ΔABD (rad),
    /// Δ from the working posture [`TWIST_REFERENCE`].
    pub twist_tr2: f64,
    pub twist_tr_abd: f64,
    /// The little finger's own abduction beyond the ring's chain (rad).
    pub pinky_abd: f64,
}

impl HandQuirks {
    /// The model's own hand: no departure.
    pub const fn model() -> Self {
        HandQuirks { dij_per_pij: [MODEL_DIJ_PER_PIJ; 4], twist_tr2: 0.0, twist_tr_abd: 0.0, pinky_abd: 0.0 }
    }

    /// These departures with the ones switched off in `imp` taken back to the model's.
    pub fn switched(&self, imp: &Imperfections) -> HandQuirks {
        let model = HandQuirks::model();
        HandQuirks {
            dij_per_pij: if imp.dij_ratio { self.dij_per_pij } else { model.dij_per_pij },
            twist_tr2: if imp.thumb_twist { self.twist_tr2 } else { 0.0 },
            twist_tr_abd: if imp.thumb_twist { self.twist_tr_abd } else { 0.0 },
            pinky_abd: if imp.pinky_abduction { self.pinky_abd } else { 0.0 },
        }
    }

    /// The departure of MCtwist at (TR, ABD), with its partial derivatives.
    pub fn twist_bend(&self, tr: f64, abd: f64) -> (f64, f64, f64) {
        let (a, b) = (tr - TWIST_REFERENCE.0, abd - TWIST_REFERENCE.1);
        let (c2, cx) = (self.twist_tr2, self.twist_tr_abd);
        (c2 * a * a + cx * a * b, 2.0 * c2 * a + cx * b, cx * a)
    }
}

impl Default for HandQuirks {
    fn default() -> Self {
        Self::model()
    }
}

/// The ranges a person's departures are drawn in (uniform; signs at random).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandDraw {
    /// A finger's own mean DIJ/PIJ ratio.
    pub dij_per_pij: (f64, f64),
    /// How far one grasp's ratio strays from the finger's mean (±), and the bounds it stays in.
    pub dij_per_grasp: f64,
    pub dij_bounds: (f64, f64),
    /// |twist_tr2| and |twist_tr_abd| (rad/rad²): up to about 5° of bend across the thumb's
    /// working range.
    pub twist: (f64, f64),
    /// The amplitude of the little finger's own abduction (rad): 3–5°.
    pub pinky_abd: (f64, f64),
}

impl Default for HandDraw {
    fn default() -> Self {
        HandDraw {
            dij_per_pij: (0.6, 0.75),
            dij_per_grasp: 0.05,
            dij_bounds: (0.55, 0.8),
            twist: (0.05, 0.12),
            pinky_abd: (3f64.to_radians(), 5f64.to_radians()),
        }
    }
}

/// A person's departures: each finger's mean ratio, the thumb's bend, and the amplitude of
/// the little finger's own abduction (its value at any moment is drawn by [`pinky_now`] or
/// [`PinkyWander`]).
pub fn draw_quirks(draw: &HandDraw, rng: &mut ChaCha8Rng) -> HandQuirks {
    let signed = |rng: &mut ChaCha8Rng, (lo, hi): (f64, f64)| {
        let m = rng.gen_range(lo..=hi);
        if rng.gen_bool(0.5) {
            m
        } else {
            -m
        }
    };
    let dij_per_pij = [(); 4].map(|_| rng.gen_range(draw.dij_per_pij.0..=draw.dij_per_pij.1));
    let twist_tr2 = signed(rng, draw.twist);
    let twist_tr_abd = signed(rng, draw.twist);
    let pinky_abd = rng.gen_range(draw.pinky_abd.0..=draw.pinky_abd.1);
    HandQuirks { dij_per_pij, twist_tr2, twist_tr_abd, pinky_abd }
}

/// One grasp's ratios: each finger's mean ± `dij_per_grasp`, within `dij_bounds`.
pub fn grasp_ratios(person: &HandQuirks, draw: &HandDraw, rng: &mut ChaCha8Rng) -> [f64; 4] {
    person.dij_per_pij.map(|k| {
        let d = rng.gen_range(-draw.dij_per_grasp..=draw.dij_per_grasp);
        (k + d).clamp(draw.dij_bounds.0, draw.dij_bounds.1)
    })
}

/// The little finger's own abduction in one held pose: uniform within ± the amplitude.
pub fn pinky_now(amplitude: f64, rng: &mut ChaCha8Rng) -> f64 {
    if amplitude > 0.0 {
        rng.gen_range(-amplitude..=amplitude)
    } else {
        0.0
    }
}

/// The little finger's own abduction over a demonstration: a slow wander of the person's
/// amplitude (two sines at 0.13 and 0.29 Hz with random phases).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PinkyWander {
    pub amplitude: f64,
    pub phases: [f64; 2],
}

impl PinkyWander {
    pub fn draw(amplitude: f64, rng: &mut ChaCha8Rng) -> Self {
        PinkyWander { amplitude, phases: [(); 2].map(|_| rng.gen_range(0.0..std::f64::consts::TAU)) }
    }

    /// The abduction at time t (s), within ± the amplitude.
    pub fn at(&self, t: f64) -> f64 {
        use std::f64::consts::TAU;
        let [a, b] = self.phases;
        self.amplitude * (0.6 * (TAU * 0.13 * t + a).sin() + 0.4 * (TAU * 0.29 * t + b).sin())
    }
}

/// The model's kinematics with a hand's departures.
#[derive(Debug, Clone, Copy)]
pub struct TrueHand<'a> {
    pub model: &'a HandModel,
    pub quirks: HandQuirks,
}

impl<'a> TrueHand<'a> {
    pub fn new(model: &'a HandModel, quirks: HandQuirks) -> Self {
        TrueHand { model, quirks }
    }

    /// MCtwist at (TR, ABD): the sensor model's plus the bend, with ∂/∂TR and ∂/∂ABD.
    pub fn twist(&self, tr: f64, abd: f64) -> Option<(f64, f64, f64)> {
        let (tw, dtr, dabd) = thumb_mctwist_of(self.model.profile(), tr, abd)?;
        let (b, btr, babd) = self.quirks.twist_bend(tr, abd);
        Some((tw + b, dtr + btr, dabd + babd))
    }

    /// The thumb joints of q = (TR, ABD, MPJ, IJ), with ∂MCtwist/∂TR and ∂/∂ABD.
    pub fn thumb_joints(&self, q: &Vector4<f64>) -> (ThumbJoints, f64, f64) {
        let (tw, dtr, dabd) = self.twist(q[0], q[1]).expect("validated profiles have a regular thumb gain matrix");
        (ThumbJoints { tr: q[0], abd: q[1], mctwist: tw, mpj: q[2], ij: q[3] }, dtr, dabd)
    }

    /// The DIJ/PIJ ratio of parallel finger k.
    pub fn ratio(&self, k: usize) -> f64 {
        self.quirks.dij_per_pij[k]
    }

    /// The joints of parallel finger k at q = (ABD, MPJ, PIJ).
    pub fn finger_joints(&self, k: usize, q: &Vector4<f64>) -> FingerJoints {
        FingerJoints { abd: q[0], mpj: q[1], pij: q[2], dij: self.ratio(k) * q[2] }
    }

    /// The thumb posture nearest `reference` whose tip is at `tip` (Sec. 4.3.2, with the bend).
    pub fn thumb_ik(
        &self,
        tip: &Point3<f64>,
        reference: &ThumbJoints,
        opts: &ThumbIkOptions,
        data: &mut HandData,
    ) -> Result<ThumbIk, IkError> {
        thumb_ik_with(self.model, &|tr, abd| self.twist(tr, abd), tip, reference, opts, data)
    }

    /// The finger posture, at the finger's own DIJ/PIJ ratio, whose tip is at `tip` (Sec. 4.3.1).
    pub fn finger_ik(&self, f: Finger, tip: &Point3<f64>, last_abd: f64) -> Result<FingerIk, IkError> {
        let k = f.parallel_index().expect("finger_ik is for the parallel fingers");
        finger_ik_ratio(self.model, f, tip, last_abd, self.ratio(k))
    }

    /// A posture as this hand holds it: the sensed joints as they are, the unsensed ones
    /// from the sensors (as [`crate::hand::canonical`]) plus this hand's departures, the
    /// thumb's bend and the little finger's own abduction `pinky`.
    pub fn posture(&self, joints: &HandJoints, pinky: f64) -> Result<HandJoints, String> {
        let mut j = crate::hand::canonical(self.model, joints)?;
        j.thumb.mctwist += self.quirks.twist_bend(j.thumb.tr, j.thumb.abd).0;
        j.fingers[3].abd += pinky;
        Ok(j)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use waldo_hand::{forward_kinematics, HandProfile};

    #[test]
    fn the_model_hand_departs_from_nothing() {
        let model = HandModel::new(HandProfile::default());
        let hand = TrueHand::new(&model, HandQuirks::model());
        let (tw, _, _) = hand.twist(0.7, 0.3).unwrap();
        assert_eq!(tw, thumb_mctwist_of(model.profile(), 0.7, 0.3).unwrap().0);
        let j = hand.finger_joints(1, &Vector4::new(0.1, 0.5, 0.9, 0.0));
        assert!((j.dij - 0.6).abs() < 1e-15);
    }

    #[test]
    fn the_bend_derivatives_are_its_slopes_and_the_ik_honours_it() {
        let model = HandModel::new(HandProfile::default());
        let q = draw_quirks(&HandDraw::default(), &mut ChaCha8Rng::seed_from_u64(4));
        let hand = TrueHand::new(&model, q);
        let (tr, abd, h) = (0.6, 0.2, 1e-6);
        let (_, dtr, dabd) = hand.twist(tr, abd).unwrap();
        let fd_tr = (hand.twist(tr + h, abd).unwrap().0 - hand.twist(tr - h, abd).unwrap().0) / (2.0 * h);
        let fd_abd = (hand.twist(tr, abd + h).unwrap().0 - hand.twist(tr, abd - h).unwrap().0) / (2.0 * h);
        assert!((dtr - fd_tr).abs() < 1e-8 && (dabd - fd_abd).abs() < 1e-8);
        // At ΔTR = 0.6, ΔABD = 0.5 the bend is |c2|·0.36 ± |cx|·0.3, each c in 0.05..0.12.
        let (b, _, _) = q.twist_bend(TWIST_REFERENCE.0 - 0.6, TWIST_REFERENCE.1 - 0.5);
        assert!(b.abs() <= 0.12 * 0.36 + 0.12 * 0.3 + 1e-12 && b != 0.0);
        // The IK puts the bent thumb's tip where asked; the model's IK would miss.
        let mut data = HandData::new();
        let (j, _, _) = hand.thumb_joints(&Vector4::new(0.4, 0.1, 0.5, 0.5));
        let joints = HandJoints { thumb: j, ..Default::default() };
        forward_kinematics(&model, &mut data, &joints);
        let target = data.tip(Finger::Thumb);
        let reference = ThumbJoints { tr: 0.45, ..j };
        let ik = hand.thumb_ik(&target, &reference, &ThumbIkOptions::default(), &mut data).unwrap();
        let back = HandJoints { thumb: ik.joints, ..Default::default() };
        forward_kinematics(&model, &mut data, &back);
        assert!((data.tip(Finger::Thumb) - target).norm() < 1e-9);
        let plain = waldo_hand::thumb_ik(&model, &target, &reference, &ThumbIkOptions::default(), &mut data).unwrap();
        assert!((plain.joints.tr - ik.joints.tr).abs() + (plain.joints.abd - ik.joints.abd).abs() > 1e-4);
    }

    #[test]
    fn posture_keeps_the_sensed_joints_and_adds_the_departures() {
        let model = HandModel::new(HandProfile::default());
        let q = draw_quirks(&HandDraw::default(), &mut ChaCha8Rng::seed_from_u64(9));
        let hand = TrueHand::new(&model, q);
        let mut j = HandJoints {
            thumb: ThumbJoints { tr: 0.8, abd: 0.4, mctwist: 0.0, mpj: 0.3, ij: 0.4 },
            ..Default::default()
        };
        j.fingers[2].abd = 0.05;
        let base = crate::hand::canonical(&model, &j).unwrap();
        let p = hand.posture(&j, 0.07).unwrap();
        assert!((p.fingers[3].abd - base.fingers[3].abd - 0.07).abs() < 1e-15);
        assert!((p.thumb.mctwist - base.thumb.mctwist - q.twist_bend(0.8, 0.4).0).abs() < 1e-15);
        assert_eq!((p.thumb.tr, p.fingers[2].abd), (base.thumb.tr, base.fingers[2].abd));
        // The glove reads the same for both: the departures are unsensed.
        let s = |j: &HandJoints| waldo_hand::sensors_from_joints(model.profile(), j, [0.0; 3]).unwrap();
        assert_eq!(s(&p), s(&base));
    }

    #[test]
    fn draws_are_in_their_ranges() {
        let d = HandDraw::default();
        for seed in 0..20 {
            let rng = &mut ChaCha8Rng::seed_from_u64(seed);
            let q = draw_quirks(&d, rng);
            assert!(q.dij_per_pij.iter().all(|k| (0.6..=0.75).contains(k)));
            assert!((0.05..=0.12).contains(&q.twist_tr2.abs()) && (0.05..=0.12).contains(&q.twist_tr_abd.abs()));
            assert!((3f64.to_radians()..=5f64.to_radians()).contains(&q.pinky_abd));
            let g = grasp_ratios(&q, &d, rng);
            for (a, b) in g.iter().zip(q.dij_per_pij) {
                assert!((a - b).abs() <= 0.05 + 1e-12 && (0.55..=0.8).contains(a));
            }
            let w = PinkyWander::draw(q.pinky_abd, rng);
            assert!((0..200).all(|i| w.at(i as f64 * 0.1).abs() <= q.pinky_abd + 1e-12));
        }
    }
}
