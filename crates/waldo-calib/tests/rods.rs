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
    let with_rods =
        calibrate(&rows, &HandProfile::default(), &CalibOptions { rods_scale: true, ..Default::default() }).unwrap();
    // Without the option the default held length stays held, rods or not (docs/commands.md).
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
    assert!(
        (l1 - truth.param(index_l1)).abs() < 0.1 * truth.param(index_l1),
        "index L1 {l1} vs {}",
        truth.param(index_l1)
    );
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
    let cal =
        calibrate(&rows, &HandProfile::default(), &CalibOptions { rods_scale: true, ..Default::default() }).unwrap();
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

/// A handful of rods cannot fix the hand's size: with both guards free and the well
/// following the fitted size, one rod row once shrank the hand to a quarter. Below
/// MIN_SCALE_ROD_ROWS rows, or at a single length, the rods are fitted as rows and the
/// guards stay held. An explicit well centre is not rescaled, and the rounds share one
/// iteration budget.
#[test]
fn too_few_rods_leave_the_guards_held_and_the_well_where_it_is() {
    use waldo_calib::{Stop, MIN_SCALE_ROD_ROWS};
    let opts = SetOptions::new(1, false);
    let w = wearer(&opts);
    let cal = glove_recording(&w, &calibration_set(&w, &opts).unwrap().motion, opts.seed).unwrap();
    let sep = glove_recording(&w, &separation_set(&w, &opts).unwrap().motion, opts.seed + 1).unwrap();
    let index_l1 = ParamId::finger_length(Finger::Index, 1);
    let rods = CalibOptions { rods_scale: true, ..Default::default() };
    let with = |sep_rows: &[waldo_hand::GloveRow], o: &CalibOptions| {
        let mut rows = cal.rows.clone();
        rows.extend(sep_rows.iter().copied());
        calibrate(&rows, &HandProfile::default(), o).unwrap()
    };
    for few in [1, 5, MIN_SCALE_ROD_ROWS - 1] {
        let c = with(&sep.rows[..few], &rods);
        assert_eq!(c.profile.param(index_l1), 88.0, "{few} rod rows");
        assert!(c.report.fixed.iter().any(|f| f == "thumb.gain.tr"), "{few}: {:?}", c.report.fixed);
        assert!(c.report.well_scale.is_none() && !c.report.rods.unwrap().fix_scale);
    }
    // Many rows at one length do not fix the size either.
    let first_len = sep.rows[0].separation_mm.unwrap();
    let one_length: Vec<_> = sep.rows.iter().copied().filter(|r| r.separation_mm == Some(first_len)).collect();
    assert!(one_length.len() >= MIN_SCALE_ROD_ROWS);
    assert!(with(&one_length, &rods).report.well_scale.is_none());
    // Enough rods: the size is found, the scale within its range.
    let c = with(&sep.rows, &rods);
    assert!(c.report.rods.unwrap().fix_scale);
    let s = c.report.well_scale.unwrap();
    assert!(s > 1.05 && s < 1.2, "{s}");
    // An explicit well is the user's: not rescaled, the guards still free.
    let c = with(&sep.rows, &CalibOptions { well: Some(HandProfile::default()), ..rods.clone() });
    assert!(c.report.well_scale.is_none() && c.report.fixed.is_empty());
    assert!(c
        .report
        .params
        .iter()
        .filter(|p| p.name.contains("lengths"))
        .all(|p| p.well == HandProfile::default().param(ParamId::all().find(|id| id.field() == p.name).unwrap())));
    // One iteration budget for every round.
    let c = with(&sep.rows, &CalibOptions { max_iterations: 3, ..rods.clone() });
    assert!(
        c.report.iterations <= 3 && !c.report.converged && c.report.stop == Stop::IterationLimit,
        "{} {:?}",
        c.report.iterations,
        c.report.stop
    );
}

/// A rod row whose tips meet under the profile (the wearer's thumb pressed onto the
/// finger past a short rod, or a fit that brought them together) is no rank loss: its
/// residual ‖Δd‖ − rod has a bounded derivative there. Fitted as the vector Δd − s·u,
/// the row's Jacobian grew as rod/‖Δd‖ and took the Marquardt scale of every column: a
/// real recording whose fit brought one 12.5 mm rod row to 1e-10 mm failed as
/// degenerate (σmin/σmax 3.7e-14). Here the row starts at about 1e-9 mm.
#[test]
fn a_rod_row_whose_tips_meet_is_not_degenerate() {
    use waldo_calib::synth::{pinch_recording, SynthOptions};
    let start = HandProfile::default();
    let synth = |n, seed| SynthOptions { rows_per_pair: n, seed, ..Default::default() };
    let mut rows = pinch_recording(&start, &[Finger::Index], &synth(40, 5)).rows;
    // A perfect pinch under the starting profile, recorded as a 12.5 mm rod.
    let mut rod = pinch_recording(&start, &[Finger::Index], &synth(1, 6)).rows[0];
    rod.separation_mm = Some(12.5);
    rod.line = rows.len() as u64 + 2;
    rows.push(rod);
    let cal = calibrate(&rows, &start, &CalibOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    assert!(cal.report.singular_ratio > 1e-6, "σmin/σmax {:e}", cal.report.singular_ratio);
    // The fit leaves the rod row's cusp (its error is 12.5 mm there) rather than settling
    // on it.
    let r = cal.report.rows.iter().find(|r| r.separation_mm.is_some()).unwrap();
    assert!(r.closure_mm < 12.0, "rod row error {} mm", r.closure_mm);
    assert!(cal.report.converged, "{:?}", cal.report.stop);
}
