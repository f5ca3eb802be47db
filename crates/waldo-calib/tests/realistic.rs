//! Calibration on realistic simulated data: 0.5° of noise on every joint and about 2 mm
//! RMS of soft-contact deformation between the tips (Sec. 4.2.1.4 expects 2–4 mm from an
//! ideal calibration). The full calibration reaches the truth's own closure on the same
//! data; the offsets-only calibration does not; the method progression is ordered.

use waldo_calib::synth::{perturbed_profile, pinch_recording, SynthOptions};
use waldo_calib::{calibrate, CalibOptions, Method, Selection};
use waldo_hand::{Finger, GloveRow, HandProfile};

fn rms_under(profile: &HandProfile, rows: &[GloveRow]) -> f64 {
    let d = waldo_hand::pair_distances(profile, rows);
    (d.iter().map(|(_, x, _)| x * x).sum::<f64>() / d.len() as f64).sqrt()
}

fn fit_rms(rows: &[GloveRow], method: Method) -> f64 {
    let opts = CalibOptions { method, ..Default::default() };
    let fit = calibrate(rows, &HandProfile::default(), &opts).unwrap();
    assert!(fit.report.converged, "{method:?}: {:?}", fit.report.stop);
    // The report's RMS is the closure under the profile it returns.
    assert!((fit.report.rms_mm - rms_under(&fit.profile, rows)).abs() < 1e-9);
    fit.report.rms_mm
}

#[test]
fn two_finger_calibration_reaches_the_noise_floor() {
    let pairs = [Finger::Index];
    let defaults = HandProfile::default();
    let truth = perturbed_profile(&defaults, &Selection::for_pairs(&pairs, Method::Full), 0.4, 21);
    let rec = pinch_recording(&truth, &pairs, &SynthOptions::realistic(21));
    let truth_rms = rms_under(&truth, &rec.rows);
    let start_rms = rms_under(&defaults, &rec.rows);
    let full = fit_rms(&rec.rows, Method::Full);
    let gains = fit_rms(&rec.rows, Method::Gains);
    let offsets = fit_rms(&rec.rows, Method::Offsets);
    eprintln!("two-finger: start {start_rms:.3}  truth {truth_rms:.3}  full {full:.3}  gains {gains:.3}  offsets-only {offsets:.3} mm");
    // At the noise floor: no worse than the truth by more than 10% ...
    assert!(full <= 1.10 * truth_rms, "full {full} vs truth {truth_rms}");
    // ... and not a collapse toward a trivial solution (the noise pulls the fit somewhat
    // below the truth's own closure: least squares fits part of it).
    assert!(full >= 0.70 * truth_rms, "full {full} vs truth {truth_rms}");
    // Offsets alone are much worse; gains in between (Sec. 4.2.1.1 → 4.2.1.2).
    assert!(offsets > 2.0 * full, "offsets-only {offsets} vs full {full}");
    assert!(offsets > gains && gains > full, "offsets {offsets} > gains {gains} > full {full}");
    assert!(start_rms > offsets, "the defaults are the worst: {start_rms} vs {offsets}");
}

#[test]
fn four_finger_simultaneous_calibration_is_within_4_mm() {
    let pairs = [Finger::Index, Finger::Middle, Finger::Ring];
    let defaults = HandProfile::default();
    let truth = perturbed_profile(&defaults, &Selection::for_pairs(&pairs, Method::Full), 0.4, 22);
    let rec = pinch_recording(&truth, &pairs, &SynthOptions::realistic(22));
    let truth_rms = rms_under(&truth, &rec.rows);
    let fit = calibrate(&rec.rows, &defaults, &CalibOptions::default()).unwrap();
    let r = &fit.report;
    eprintln!(
        "four-finger: start {:.3}  truth {truth_rms:.3}  full {:.3} mm ({} iterations); per pair {:?}",
        r.initial_rms_mm,
        r.rms_mm,
        r.iterations,
        r.pairs.iter().map(|(k, v)| (k.clone(), (v.rms_mm * 1000.0).round() / 1000.0)).collect::<Vec<_>>()
    );
    assert!(r.converged);
    assert!(r.rms_mm <= 4.0, "{}", r.rms_mm);
    assert!(r.rms_mm <= 1.10 * truth_rms, "full {} vs truth {truth_rms}", r.rms_mm);
    for p in r.pairs.values() {
        assert!(p.rms_mm <= 4.0 && p.points == 80);
    }
    let offsets = fit_rms(&rec.rows, Method::Offsets);
    eprintln!("four-finger offsets-only {offsets:.3} mm");
    assert!(offsets > 2.0 * r.rms_mm);
}
