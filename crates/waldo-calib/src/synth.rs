//! Simulated calibration recordings, for tests and benchmarks (feature `synth`).
//!
//! A known hand ("the truth") pinches: for each row the thumb takes a random posture
//! and the paired finger's tip is put on the thumb's tip by inverse kinematics,
//! optionally displaced by a random soft-contact offset; the joint angles, optionally
//! with sensor noise, are turned into raw glove values through the truth's sensor model. With zero
//! noise and zero offset the truth closes every row exactly: the perfect data of
//! Sec. 4.2.1.4. Every random choice comes from one seed.

use nalgebra::{Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use waldo_hand::{
    forward_kinematics, sensors_from_joints, thumb_mctwist_of, Finger, FingerJoints, GloveRecording, GloveRow,
    HandData, HandJoints, HandModel, HandProfile, ParamId, ThumbJoints,
};

use crate::select::Selection;

/// How to simulate a recording.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SynthOptions {
    /// Rows per pair (the thesis records 80).
    pub rows_per_pair: usize,
    /// Standard deviation of the noise on every sensed joint angle (rad).
    pub joint_noise_rad: f64,
    /// RMS length of the random 3-D offset between the two tips (soft contact, mm).
    pub contact_rms_mm: f64,
    pub seed: u64,
}

impl Default for SynthOptions {
    fn default() -> Self {
        SynthOptions { rows_per_pair: 80, joint_noise_rad: 0.0, contact_rms_mm: 0.0, seed: 1 }
    }
}

impl SynthOptions {
    /// The realistic case of Sec. 4.2.1.4: 0.5° of joint noise and about 2 mm RMS of
    /// contact deformation.
    pub fn realistic(seed: u64) -> Self {
        SynthOptions { rows_per_pair: 80, joint_noise_rad: 0.5f64.to_radians(), contact_rms_mm: 2.0, seed }
    }
}

/// A hand that differs from `base` in the parameters `selection` frees, each by a
/// uniform random amount in ±`scale_rho`·ρ; the others keep `base`'s values.
pub fn perturbed_profile(base: &HandProfile, selection: &Selection, scale_rho: f64, seed: u64) -> HandProfile {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x005e_ed0f_7e57);
    let mut p = *base;
    for id in ParamId::all() {
        let u: f64 = rng.gen_range(-1.0..1.0);
        if selection.is_free(id) {
            p.set_param(id, p.param(id) + u * scale_rho * id.rho());
        }
    }
    p
}

/// A calibration recording of `truth` with `rows_per_pair` rows for each pair, in pair
/// order. Rows carry `pair` and a line number as if read from a file.
///
/// Each row draws a thumb posture (TR, ABD, MPJ, IJ; MCtwist follows the sensor model)
/// and puts the paired fingertip on the thumb tip (less the contact offset) by a finger
/// inverse kinematics with a random DIJ/PIJ ratio; postures whose finger joints leave a
/// plausible range are drawn again. Drawing the thumb first keeps the thumb's four
/// sensed joints independent of one another, as the cross gains need.
pub fn pinch_recording(truth: &HandProfile, pairs: &[Finger], opts: &SynthOptions) -> GloveRecording {
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let model = HandModel::new(*truth);
    let mut data = HandData::new();
    let noise = Normal::new(0.0, opts.joint_noise_rad.max(0.0)).expect("finite noise");
    let contact = Normal::new(0.0, opts.contact_rms_mm.max(0.0) / 3f64.sqrt()).expect("finite contact");
    let mut rows = Vec::new();
    for &pair in pairs {
        let k = pair.parallel_index().expect("a parallel finger pairs with the thumb");
        let mut made = 0;
        while made < opts.rows_per_pair {
            let (tr, abd) = (rng.gen_range(-1.2..1.6), rng.gen_range(-0.3..1.6));
            let (mctwist, _, _) =
                thumb_mctwist_of(model.profile(), tr, abd).expect("the truth's thumb gains are invertible");
            let thumb = ThumbJoints { tr, abd, mctwist, mpj: rng.gen_range(-0.2..1.5), ij: rng.gen_range(-0.2..1.5) };
            let mut joints = HandJoints { thumb, ..HandJoints::default() };
            // The other fingers rest, curled, nearly still (Sec. 4.2.2.2 asks the wearer
            // to keep them so).
            for (i, f) in joints.fingers.iter_mut().enumerate() {
                *f = FingerJoints {
                    abd: 0.03 * (1.5 - i as f64) + rng.gen_range(-0.03..0.03),
                    mpj: 0.9 + rng.gen_range(-0.05..0.05),
                    pij: 1.0 + rng.gen_range(-0.05..0.05),
                    dij: 0.6 + rng.gen_range(-0.05..0.05),
                };
            }
            forward_kinematics(&model, &mut data, &joints);
            let offset = Vector3::new(contact.sample(&mut rng), contact.sample(&mut rng), contact.sample(&mut rng));
            let target: Point3<f64> = data.tip(Finger::Thumb) - offset;
            let ratio = rng.gen_range(0.3..1.0);
            let Some(fj) = finger_ik_with_ratio(truth, pair, &target, ratio) else { continue };
            joints.fingers[k] = fj;
            forward_kinematics(&model, &mut data, &joints);
            if (data.tip(pair) - target).norm() > 1e-9 {
                continue; // the bisection found no exact reach (never seen; kept as a guard)
            }
            // Sensor noise on every sensed joint.
            let mut noisy = joints;
            for v in [&mut noisy.thumb.tr, &mut noisy.thumb.abd, &mut noisy.thumb.mpj, &mut noisy.thumb.ij] {
                *v += noise.sample(&mut rng);
            }
            for f in noisy.fingers.iter_mut() {
                for v in [&mut f.abd, &mut f.mpj, &mut f.pij, &mut f.dij] {
                    *v += noise.sample(&mut rng);
                }
            }
            let unused = [rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)];
            let record = sensors_from_joints(truth, &noisy, unused).expect("the truth's gains are invertible");
            made += 1;
            rows.push(GloveRow { pair: Some(pair), record, line: rows.len() as u64 + 2, ..GloveRow::default() });
        }
    }
    GloveRecording { rows }
}

/// The joints of a parallel finger, with DIJ = `ratio`·PIJ, whose tip is at `tip`
/// (`waldo_hand::finger_ik_ratio`, Sec. 4.3), if they lie in a plausible range and the
/// tip is not straight above the knuckle (where the abduction is indeterminate).
fn finger_ik_with_ratio(p: &HandProfile, f: Finger, tip: &Point3<f64>, ratio: f64) -> Option<FingerJoints> {
    let fp = p.finger(f);
    let d = tip.coords - Vector3::new(fp.lengths[0], 0.0, fp.base_z);
    if d.x.hypot(d.z) < 1.0 || d.x == 0.0 {
        return None;
    }
    let j = waldo_hand::finger_ik_ratio(&HandModel::new(*p), f, tip, 0.0, ratio).ok()?.joints;
    let ok = j.pij <= 1.9 && j.abd.abs() <= 0.35 && (-0.3..=1.6).contains(&j.mpj);
    ok.then_some(j)
}

#[cfg(test)]
mod tests {
    use super::*;
    use waldo_hand::forward_kinematics_record;

    #[test]
    fn perfect_data_closes_under_the_truth() {
        let truth = HandProfile::default();
        let rec = pinch_recording(
            &truth,
            &[Finger::Index, Finger::Ring],
            &SynthOptions { rows_per_pair: 20, ..Default::default() },
        );
        assert_eq!(rec.rows.len(), 40);
        let model = HandModel::new(truth);
        let mut d = HandData::new();
        for r in &rec.rows {
            forward_kinematics_record(&model, &mut d, &r.record);
            let gap = (d.tip(Finger::Thumb) - d.tip(r.pair.unwrap())).norm();
            assert!(gap < 1e-8, "{gap}");
        }
    }
}
