//! The simulated wearer's pinch recordings against their truth.

use waldo_glove::set::{calibration_set, glove_recording, pinch_distances, separation_set, wearer, SetOptions};
use waldo_glove::Imperfections;
use waldo_hand::Finger;

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

fn options(seed: u64, imperfections: Imperfections) -> SetOptions {
    let mut o = SetOptions::new(seed, false);
    o.imperfections = imperfections;
    o
}

#[test]
fn truth_closes_the_pinches_exactly_without_deformation_and_to_the_floor_with_it() {
    for seed in [1, 2] {
        // Noise-free: the true profile closes every pinch to rounding.
        let o = options(seed, Imperfections::none());
        let w = wearer(&o);
        let cal = calibration_set(&w, &o).unwrap();
        let rec = glove_recording(&w, &cal.motion, 1).unwrap();
        assert_eq!(rec.rows.len(), 240);
        let d = pinch_distances(&w.profile, &rec);
        for pair in [Finger::Index, Finger::Middle, Finger::Ring] {
            assert_eq!(d.iter().filter(|x| x.0 == pair).count(), 80);
        }
        let worst = d.iter().map(|x| x.1).fold(0.0, f64::max);
        assert!(worst < 1e-6, "seed {seed}: noise-free pinch closes to {worst} mm");

        // Soft fingertips only: the floor of Sec. 4.2.1.4, ≈ 2 mm RMS, ≈ 3 mm peak.
        let o = options(seed, Imperfections { deformation: true, ..Imperfections::none() });
        let w = wearer(&o);
        let cal = calibration_set(&w, &o).unwrap();
        let rec = glove_recording(&w, &cal.motion, 1).unwrap();
        let d: Vec<f64> = pinch_distances(&w.profile, &rec).iter().map(|x| x.1).collect();
        let (r, peak) = (rms(&d), d.iter().cloned().fold(0.0, f64::max));
        eprintln!("seed {seed}: deformation only: RMS {r:.3} mm, peak {peak:.3} mm");
        assert!((1.6..=2.4).contains(&r) && peak <= 3.5, "RMS {r}, peak {peak}");

        // The ideal wearer: noise, quantisation and the TR saturation on top.
        let o = options(seed, Imperfections::ideal());
        let w = wearer(&o);
        let cal = calibration_set(&w, &o).unwrap();
        let rec = glove_recording(&w, &cal.motion, 1).unwrap();
        let d: Vec<f64> = pinch_distances(&w.profile, &rec).iter().map(|x| x.1).collect();
        eprintln!("seed {seed}: all imperfections: RMS {:.3} mm", rms(&d));
        assert!(rms(&d) < 4.0);
    }
}

#[test]
fn separation_rows_have_their_rod_lengths_under_the_truth() {
    let o = options(3, Imperfections::none());
    let w = wearer(&o);
    let sep = separation_set(&w, &o).unwrap();
    let rec = glove_recording(&w, &sep.motion, 2).unwrap();
    assert_eq!(rec.rows.len(), 600);
    let d = pinch_distances(&w.profile, &rec);
    for (_, dist, rod) in &d {
        assert!((dist - rod.unwrap()).abs() < 1e-6, "{dist} vs {rod:?}");
    }
    for finger in [Finger::Index, Finger::Middle] {
        for rod in waldo_glove::pinch::RODS_MM {
            assert_eq!(d.iter().filter(|x| x.0 == finger && x.2 == Some(rod)).count(), 60, "{finger} {rod}");
        }
    }
    // With soft fingertips the pads compress: the tips come closer by a millimetre or two.
    let o = options(3, Imperfections { deformation: true, ..Imperfections::none() });
    let w = wearer(&o);
    let rec = glove_recording(&w, &separation_set(&w, &o).unwrap().motion, 2).unwrap();
    let err: Vec<f64> = pinch_distances(&w.profile, &rec).iter().map(|x| x.1 - x.2.unwrap()).collect();
    eprintln!("separation with deformation: RMS error {:.3} mm", rms(&err));
    assert!(rms(&err) < 3.0 && rms(&err) > 0.5);
}

#[test]
fn pinch_poses_are_diverse() {
    let o = options(4, Imperfections::none());
    let w = wearer(&o);
    let cal = calibration_set(&w, &o).unwrap();
    // The thumb's joints spread over a good part of their ranges within each pair.
    for pair in [Finger::Index, Finger::Middle, Finger::Ring] {
        let rows: Vec<_> = cal.motion.postures.iter().filter(|p| p.pair == Some(pair)).collect();
        let spread = |f: &dyn Fn(&waldo_glove::Posture) -> f64| {
            let v: Vec<f64> = rows.iter().map(|p| f(p)).collect();
            v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min)
        };
        let tr = spread(&|p| p.joints.thumb.tr);
        let mpj = spread(&|p| p.joints.thumb.mpj);
        let k = pair.parallel_index().unwrap();
        let fm = spread(&|p| p.joints.fingers[k].mpj);
        eprintln!("{pair}: spreads thumb tr {tr:.2}, thumb mpj {mpj:.2}, finger mpj {fm:.2} rad");
        // The thumb meets the ring only across the palm: a smaller region (Sec. 4.2.2.3).
        let least = if pair == Finger::Ring { 0.2 } else { 0.4 };
        assert!(tr > least && mpj > least && fm > least, "{pair}: {tr} {mpj} {fm}");
    }
}

#[test]
fn every_imperfection_of_the_realistic_wearer_is_wired_and_the_glove_is_not_the_model() {
    use rand::SeedableRng;
    use waldo_glove::set::session_recording;
    use waldo_glove::GloveSession;
    let base = SetOptions::realistic(5);
    let recording = |imp: Imperfections| {
        let o = SetOptions { imperfections: imp, ..base.clone() };
        let w = wearer(&o);
        let cal = calibration_set(&w, &o).unwrap();
        // A later session (re-seated), so that every effect of the glove shows.
        let mut session = GloveSession::new(&w, 1, &mut rand_chacha::ChaCha8Rng::seed_from_u64(11));
        (w.profile, session_recording(&w, &mut session, &cal.motion, 3, 0.0).unwrap())
    };
    let (_, none) = recording(Imperfections::none());
    for name in Imperfections::NAMES {
        // The demonstrations' (tests/demos.rs); the little finger's own abduction is unseen
        // by the glove and the pinches do not use the little finger.
        if ["squeeze-variation", "dij-ratio", "pinky-abduction"].contains(&name) {
            continue;
        }
        let mut imp = Imperfections::none();
        *imp.switch(name).unwrap() = true;
        let (_, rec) = recording(imp);
        assert!(rec.rows != none.rows, "{name} alone changes nothing");
    }
    // With every imperfection on, the true profile no longer describes the glove: its
    // closure of the pinches is far above the soft pads' 2 mm, as the thesis's
    // offsets-only calibrations were (Sec. 4.2.1.4: 11–25 mm).
    let (truth, all) = recording(Imperfections::all());
    let d: Vec<f64> = pinch_distances(&truth, &all).iter().map(|x| x.1).collect();
    eprintln!("the realistic wearer's pinches under the true hand: {:.2} mm RMS", rms(&d));
    assert!((4.0..30.0).contains(&rms(&d)), "{}", rms(&d));
}
