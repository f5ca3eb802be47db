//! The rod test (Figure 4-2): exact for the true hand; for a hand calibrated on noisy
//! closures it measures the scale the calibration settled on.

use waldo_calib::synth::{perturbed_profile, pinch_recording, SynthOptions};
use waldo_calib::{calibrate, separation_test, CalibError, CalibOptions, Method, Selection};
use waldo_hand::{forward_kinematics_record, Finger, HandData, HandModel, HandProfile};

#[test]
fn rods_measured_by_the_true_hand_and_by_a_calibrated_one() {
    let pairs = [Finger::Index];
    let defaults = HandProfile::default();
    let truth = perturbed_profile(&defaults, &Selection::for_pairs(&pairs, Method::Full), 0.4, 51);
    // Rod rows: the tips held 10–60 mm apart; the known separation is the true one.
    let mut rods = pinch_recording(
        &truth,
        &pairs,
        &SynthOptions { rows_per_pair: 120, contact_rms_mm: 40.0, seed: 51, ..Default::default() },
    );
    let model = HandModel::new(truth);
    let mut d = HandData::new();
    for r in rods.rows.iter_mut() {
        forward_kinematics_record(&model, &mut d, &r.record);
        r.separation_mm = Some((d.tip(Finger::Thumb) - d.tip(Finger::Index)).norm());
    }
    let exact = separation_test(&rods.rows, &truth).unwrap();
    assert_eq!(exact.points, 120);
    assert!((exact.slope.unwrap() - 1.0).abs() < 1e-12 && exact.rms_residual_mm < 1e-9 && exact.rms_error_mm < 1e-9);

    let closures = pinch_recording(&truth, &pairs, &SynthOptions::realistic(52));
    let fit = calibrate(&closures.rows, &defaults, &CalibOptions::default()).unwrap();
    let calibrated = separation_test(&rods.rows, &fit.profile).unwrap();
    let uncalibrated = separation_test(&rods.rows, &defaults).unwrap();
    eprintln!(
        "rod test: calibrated slope {:.3}, RMS residual {:.2} mm, RMS error {:.2} mm; defaults slope {:.3}, RMS error {:.2} mm",
        calibrated.slope.unwrap(),
        calibrated.rms_residual_mm,
        calibrated.rms_error_mm,
        uncalibrated.slope.unwrap(),
        uncalibrated.rms_error_mm
    );
    assert!(calibrated.rms_error_mm < uncalibrated.rms_error_mm);
    assert!((calibrated.slope.unwrap() - 1.0).abs() < 0.25);

    let no_rods: Vec<_> = closures.rows.clone();
    assert!(matches!(separation_test(&no_rods, &truth), Err(CalibError::NoSeparations)));
}
