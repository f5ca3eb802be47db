//! The documented failures: each is a typed error, and no profile comes out of it.

use waldo_calib::synth::{pinch_recording, SynthOptions};
use waldo_calib::{calibrate, parse_param, CalibError, CalibOptions};
use waldo_hand::{Finger, GloveRow, HandProfile};

fn index_rows(n: usize) -> Vec<GloveRow> {
    pinch_recording(
        &HandProfile::default(),
        &[Finger::Index],
        &SynthOptions { rows_per_pair: n, seed: 31, ..Default::default() },
    )
    .rows
}

fn fit(rows: &[GloveRow], opts: &CalibOptions) -> CalibError {
    calibrate(rows, &HandProfile::default(), opts).expect_err("the fit must fail")
}

#[test]
fn too_few_rows() {
    // 27 free parameters in the two-finger full calibration need at least 9 rows (27
    // equations).
    let e = fit(&index_rows(8), &CalibOptions::default());
    assert!(matches!(e, CalibError::TooFewRows { rows: 8, free: 27, needed: 9 }), "{e}");
    assert!(e.to_string().contains("too few rows"), "{e}");
    assert!(calibrate(&index_rows(10), &HandProfile::default(), &CalibOptions::default()).is_ok());
    // The offsets-only calibration has 9 free parameters: 3 rows are enough for it.
    let opts = CalibOptions { method: waldo_calib::Method::Offsets, ..Default::default() };
    assert!(calibrate(&index_rows(3), &HandProfile::default(), &opts).is_ok());
}

#[test]
fn degenerate_recording() {
    // Every pose alike: nothing tells gains from offsets.
    let one = index_rows(1)[0];
    let rows: Vec<GloveRow> = (0..80).map(|i| GloveRow { line: i + 2, ..one }).collect();
    let e = fit(&rows, &CalibOptions::default());
    assert!(matches!(e, CalibError::Degenerate { .. }), "{e}");
    assert!(e.to_string().contains("degenerate"), "{e}");
    // A free parameter that no recorded tip depends on is degenerate too.
    let opts = CalibOptions { free: vec![parse_param("pinky.gain.mpj").unwrap()], ..Default::default() };
    let e = fit(&index_rows(80), &opts);
    assert!(matches!(e, CalibError::Degenerate { ref weakest, .. } if weakest.contains("pinky.gain.mpj")), "{e}");
}

#[test]
fn pinky_and_missing_pairs() {
    let mut rows = index_rows(40);
    for r in rows.iter_mut().skip(30) {
        r.pair = Some(Finger::Pinky);
    }
    let e = fit(&rows, &CalibOptions::default());
    assert!(matches!(e, CalibError::PinkyPair { line: 32 }), "{e}");
    assert!(e.to_string().contains("not calibrated"), "{e}");
    // Asking for the index alone ignores the pinky rows.
    let opts = CalibOptions { pairs: Some(vec![Finger::Index]), ..Default::default() };
    let ok = calibrate(&rows, &HandProfile::default(), &opts).unwrap();
    assert_eq!(ok.report.skipped_rows, 10);
    // A pair asked for but absent.
    let opts = CalibOptions { pairs: Some(vec![Finger::Index, Finger::Ring]), ..Default::default() };
    assert!(matches!(fit(&index_rows(40), &opts), CalibError::PairMissing { pair: Finger::Ring }));
    // No pair at all.
    let rows: Vec<GloveRow> = index_rows(40).into_iter().map(|r| GloveRow { pair: None, ..r }).collect();
    assert!(matches!(fit(&rows, &CalibOptions::default()), CalibError::NoPairs));
}

#[test]
fn bad_parameters_and_profiles() {
    let opts = CalibOptions { free: vec![parse_param("index.base_z").unwrap()], ..Default::default() };
    let e = fit(&index_rows(40), &opts);
    assert!(matches!(e, CalibError::BadParam { .. }) && e.to_string().contains("index.base_z"), "{e}");
    assert!(parse_param("index.L5").is_err());
    let mut bad = HandProfile::default();
    bad.thumb.lengths[1] = -3.0;
    let e = calibrate(&index_rows(40), &bad, &CalibOptions::default()).unwrap_err();
    assert!(e.to_string().contains("thumb.lengths[1]"), "{e}");
    let e = fit(&index_rows(40), &CalibOptions { well: Some(bad), ..Default::default() });
    assert!(e.to_string().contains("well"), "{e}");
}

#[test]
fn the_iteration_limit_is_not_an_error() {
    // A fit cut short still lowered the closure: it returns its profile, not converged.
    let mut start = HandProfile::default();
    start.index.offset.mpj += 0.1;
    start.thumb.lengths[2] += 2.0;
    let opts = CalibOptions { max_iterations: 2, ..Default::default() };
    let fit = calibrate(&index_rows(80), &start, &opts).unwrap();
    assert!(!fit.report.converged);
    assert_eq!(fit.report.stop, waldo_calib::Stop::IterationLimit);
    assert_eq!(fit.report.iterations, 2);
    assert!(fit.report.rms_mm < fit.report.initial_rms_mm);
    // Given room, the same fit converges.
    let fit = calibrate(&index_rows(80), &start, &CalibOptions::default()).unwrap();
    assert!(fit.report.converged && fit.report.rms_mm < 1e-3, "{:?} {}", fit.report.stop, fit.report.rms_mm);
}

#[test]
fn a_hand_too_large_to_compute_is_refused_naming_its_field() {
    // A bone of 1e200 mm would square to infinity in the closures: the profile is refused
    // at the boundary, as the starting profile of a fit and as the hand of a rod test,
    // with the field named and on one line.
    let mut big = HandProfile::default();
    big.index.lengths[1] = 1e200;
    let rows = index_rows(40);
    let e = calibrate(&rows, &big, &CalibOptions::default()).expect_err("the fit must fail");
    let msg = e.to_string();
    assert!(matches!(e, CalibError::Profile { what: "starting", .. }), "{msg}");
    assert!(msg.contains("index.lengths[1]") && msg.contains("1e200") && !msg.contains('\n'), "{msg}");
    let mut sep = index_rows(3);
    for r in &mut sep {
        r.separation_mm = Some(20.0);
    }
    let msg = waldo_calib::separation_test(&sep, &big).expect_err("the test must fail").to_string();
    assert!(msg.contains("index.lengths[1]") && !msg.contains('\n'), "{msg}");
    // A well centre whose gain would overflow the well is refused, never "converged".
    let mut far = HandProfile::default();
    far.index.gain.mpj = -1e308;
    let opts = CalibOptions { well: Some(far), ..Default::default() };
    let e = calibrate(&rows, &HandProfile::default(), &opts).expect_err("the fit must fail");
    let msg = e.to_string();
    assert!(matches!(e, CalibError::Profile { what: "well-centre", .. }), "{msg}");
    assert!(msg.contains("index.gain.mpj"), "{msg}");
}

#[test]
fn a_zero_bone_of_the_starting_profile_is_named() {
    let rows = pinch_recording(
        &HandProfile::default(),
        &[Finger::Ring],
        &SynthOptions { rows_per_pair: 80, seed: 5, ..Default::default() },
    )
    .rows;
    let mut zero = HandProfile::default();
    zero.ring.lengths[2] = 0.0;
    let e = calibrate(&rows, &zero, &CalibOptions::default()).expect_err("the fit must fail");
    let msg = e.to_string();
    assert!(matches!(e, CalibError::Degenerate { zero_length: Some(ref f), .. } if f == "ring.lengths[2]"), "{msg}");
    assert!(
        msg.contains("ring.lengths[2] is 0") && !msg.contains("record more varied poses") && !msg.contains('\n'),
        "{msg}"
    );
    // The same recording with a real bone calibrates.
    assert!(calibrate(&rows, &HandProfile::default(), &CalibOptions::default()).is_ok());
}
