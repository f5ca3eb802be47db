//! Pinches cannot see the hand's size: the length held against the trivial solution
//! fixes it, at whatever value it was held. Rods of known length between the tips make
//! the scale observable (Figure 4-2's test, used as data): with them the calibrated
//! hand has the wearer's size.

use waldo_calib::{calibrate, separation_test, CalibOptions};
use waldo_glove::set::{calibration_set, glove_recording, separation_set, wearer, SetOptions};
use waldo_hand::{Finger, HandProfile, ParamId};

#[test]
fn rods_give_the_calibrated_hand_the_wearers_size() {
    // Seed 1's wearer has a hand about 13% larger than the defaults.
    let opts = SetOptions::new(1, false);
    let w = wearer(&opts);
    let truth = w.profile;
    let index_l1 = ParamId::finger_length(Finger::Index, 1);
    assert!(truth.param(index_l1) / HandProfile::default().param(index_l1) > 1.1);
    let cal = glove_recording(&w, &calibration_set(&w, &opts).unwrap().motion, opts.seed).unwrap();
    let sep = glove_recording(&w, &separation_set(&w, &opts).unwrap().motion, opts.seed + 1).unwrap();

    let pinches = calibrate(&cal.rows, &HandProfile::default(), &CalibOptions::default()).unwrap();
    let mut rows = cal.rows.clone();
    rows.extend(sep.rows.iter().copied());
    let with_rods = calibrate(&rows, &HandProfile::default(), &CalibOptions { rods_scale: true, ..Default::default() }).unwrap();
    // Without the option the default held length stays held, rods or not (spec §6).
    let held = calibrate(&rows, &HandProfile::default(), &CalibOptions::default()).unwrap();
    assert_eq!(held.profile.param(index_l1), 88.0);
    assert!(held.report.fixed.iter().any(|f| f == "index.lengths[0]"), "{:?}", held.report.fixed);
    // The pinch rows' figure is their tip distance; the rods are reported apart.
    let rods = with_rods.report.rods.expect("rod rows are reported");
    assert_eq!(rods.points, sep.rows.len());
    assert_eq!(with_rods.report.pairs.values().map(|p| p.points).sum::<usize>(), cal.rows.len());

    // Pinches alone keep the held index L1 at 88 mm and shrink the rest with it.
    assert_eq!(pinches.profile.param(index_l1), 88.0);
    let slope = |p: &HandProfile| separation_test(&sep.rows, p).unwrap().slope.unwrap();
    let (s_pinch, s_rods) = (slope(&pinches.profile), slope(&with_rods.profile));
    assert!(s_pinch < 0.9, "pinches alone: slope {s_pinch}");
    assert!((s_rods - 1.0).abs() < 0.03, "with rods: slope {s_rods}");
    // The rods free the held length and it finds the wearer's size.
    let l1 = with_rods.profile.param(index_l1);
    assert!((l1 - truth.param(index_l1)).abs() < 0.1 * truth.param(index_l1), "index L1 {l1} vs {}", truth.param(index_l1));
    // Fingertip lengths come out near the truth, not 12% short.
    let len = |p: &HandProfile, f: Finger| -> f64 { (2..=4).map(|k| p.param(ParamId::finger_length(f, k))).sum() };
    for f in [Finger::Index, Finger::Middle, Finger::Ring] {
        let (t, a, b) = (len(&truth, f), len(&pinches.profile, f), len(&with_rods.profile, f));
        assert!((b - t).abs() < (a - t).abs(), "{f}: truth {t:.1}, pinches {a:.1}, rods {b:.1} mm");
    }
    assert!(with_rods.report.converged);
}

/// With rods the scale is observed, so nothing need be held and the well can follow the
/// hand's size: on noise-free records of a hand 11 % larger than the defaults, the rods'
/// calibration recovers the true hand, the thumb's TR gain included. Held at the
/// defaults' size, the well would keep the bones up to 0.84 ρ short of the truth.
#[test]
fn with_rods_the_perfect_data_calibration_finds_a_large_hand() {
    let mut opts = SetOptions::new(1, true);
    opts.pinch.poses_per_pair = 30;
    opts.pinch.poses_per_rod = 20;
    let w = wearer(&opts);
    let truth = w.profile;
    let mut rows = glove_recording(&w, &calibration_set(&w, &opts).unwrap().motion, opts.seed).unwrap().rows;
    rows.extend(glove_recording(&w, &separation_set(&w, &opts).unwrap().motion, opts.seed + 1).unwrap().rows);
    let cal = calibrate(&rows, &HandProfile::default(), &CalibOptions { rods_scale: true, ..Default::default() }).unwrap();
    assert!(cal.report.converged && cal.report.rms_mm < 1e-3, "{} mm", cal.report.rms_mm);
    // Both trivial-solution guards are fitted with rods.
    assert!(cal.report.fixed.is_empty(), "{:?}", cal.report.fixed);
    let tr_gain = ParamId::thumb(5);
    assert!(cal.report.params.iter().any(|p| p.name == tr_gain.field()));
    // The well's lengths scaled to the hand: about its size against the defaults.
    let index_l1 = ParamId::finger_length(Finger::Index, 1);
    let s = cal.report.well_scale.expect("the rods scale the well");
    let size = truth.param(index_l1) / HandProfile::default().param(index_l1);
    assert!(s > 1.05 && (s - size).abs() < 0.05, "well scale {s}, index L1 ratio {size}");
    for p in &cal.report.params {
        let id = ParamId::all().find(|id| id.field() == p.name).unwrap();
        let err = (p.fitted - truth.param(id)) / id.rho();
        assert!(err.abs() < 1e-3, "{}: {} vs truth {} ({err:.2e} ρ)", p.name, p.fitted, truth.param(id));
    }
}
