//! The perfect-data test of Sec. 4.2.1.4 (the first of the two tests that decide a doubt in docs/thesis-corrections.md): data made from
//! a known profile with zero error calibrates back to that profile, from the defaults and
//! from the truth itself, when the truth is the centre of the potential well; with the
//! well left at the defaults the closure still vanishes.

use waldo_calib::synth::{perturbed_profile, pinch_recording, SynthOptions};
use waldo_calib::{calibrate, CalibOptions, Method, Selection};
use waldo_hand::{Finger, HandProfile, ParamId};

fn worst_rho(a: &HandProfile, b: &HandProfile, ids: &[ParamId]) -> (f64, String) {
    ids.iter()
        .map(|id| (((a.param(*id) - b.param(*id)) / id.rho()).abs(), id.field()))
        .fold((0.0, String::new()), |acc, v| if v.0 > acc.0 { v } else { acc })
}

fn perfect_case(pairs: &[Finger], seed: u64) {
    let defaults = HandProfile::default();
    let selection = Selection::for_pairs(pairs, Method::Full);
    let free = selection.free_ids();
    // A non-default hand, realistic distances from the defaults.
    let truth = perturbed_profile(&defaults, &selection, 0.4, seed);
    let (spread, _) = worst_rho(&truth, &defaults, &free);
    assert!(spread > 0.3, "the truth should differ from the defaults ({spread})");
    let mut rec = pinch_recording(&truth, pairs, &SynthOptions { rows_per_pair: 80, seed, ..Default::default() });
    // Exact only to the precision of the input, as real data are (the thesis's point:
    // at the truth the closure is then not exactly zero, and a fit without the fixed
    // gain and length drifts toward the trivial solution from there).
    for r in rec.rows.iter_mut() {
        for v in r.record.0.iter_mut() {
            *v = (*v * 1e8).round() / 1e8;
        }
    }

    for (label, start) in [("defaults", defaults), ("truth", truth)] {
        let opts = CalibOptions { well: Some(truth), ..Default::default() };
        let fit = calibrate(&rec.rows, &start, &opts).unwrap();
        assert!(fit.report.converged, "from the {label}: {:?}", fit.report.stop);
        let (worst, name) = worst_rho(&fit.profile, &truth, &free);
        assert!(worst < 1e-4, "from the {label}: {name} is {worst:e} ρ from the truth");
        assert!(fit.report.rms_mm < 1e-5, "from the {label}: closure {}", fit.report.rms_mm);
        assert!(fit.report.iterations > 0, "from the {label}: the fit must have iterated");
        // Nothing outside the selection moved.
        for id in ParamId::all().filter(|id| !selection.is_free(*id)) {
            assert_eq!(fit.profile.param(id), start.param(id), "{id} is fixed");
        }
        eprintln!("{pairs:?} from the {label}: worst {name} {worst:.1e} ρ, {} iterations", fit.report.iterations);
    }

    // The well at the defaults (the CLI's default): a slight pull, no closure left.
    let fit = calibrate(&rec.rows, &defaults, &CalibOptions::default()).unwrap();
    assert!(fit.report.converged);
    assert!(fit.report.rms_mm < 0.01, "closure {} mm", fit.report.rms_mm);
    assert_eq!(fit.report.pairs.len(), pairs.len());
    for f in pairs {
        assert_eq!(fit.report.pairs[f.name()].points, 80);
    }
    eprintln!(
        "{pairs:?} well at the defaults: RMS {:.1e} mm, initial {:.2} mm",
        fit.report.rms_mm, fit.report.initial_rms_mm
    );
}

#[test]
fn two_finger_perfect_data_recovers_the_truth() {
    perfect_case(&[Finger::Index], 11);
}

#[test]
fn four_finger_perfect_data_recovers_the_truth() {
    perfect_case(&[Finger::Index, Finger::Middle, Finger::Ring], 12);
}

#[test]
fn the_fixed_gain_and_length_decide_the_solution() {
    // With the thumb's TR gain held at a wrong value, the fit cannot reach the truth:
    // what is held really is held, and the perfect data do not hide it.
    let pairs = [Finger::Index];
    let defaults = HandProfile::default();
    let selection = Selection::for_pairs(&pairs, Method::Full);
    let truth = perturbed_profile(&defaults, &selection, 0.4, 13);
    let rec = pinch_recording(&truth, &pairs, &SynthOptions { rows_per_pair: 80, seed: 13, ..Default::default() });
    let mut start = defaults;
    start.thumb.gain.tr += 0.1;
    let fit = calibrate(&rec.rows, &start, &CalibOptions { well: Some(truth), ..Default::default() }).unwrap();
    assert_eq!(fit.profile.thumb.gain.tr, start.thumb.gain.tr);
    assert!(fit.report.rms_mm > 0.05, "closure {}", fit.report.rms_mm);
}

#[test]
fn few_rows_of_perfect_data_recover_the_truth_too() {
    // 15 poses per pair, three pairs: 135 equations for the free parameters, fewer rows
    // than a thesis session records but enough to determine them.
    let pairs = [Finger::Index, Finger::Middle, Finger::Ring];
    let defaults = HandProfile::default();
    let selection = Selection::for_pairs(&pairs, Method::Full);
    let free = selection.free_ids();
    assert!(3 * 15 * pairs.len() > free.len());
    let truth = perturbed_profile(&defaults, &selection, 0.4, 14);
    let rec = pinch_recording(&truth, &pairs, &SynthOptions { rows_per_pair: 15, seed: 14, ..Default::default() });
    let fit = calibrate(&rec.rows, &defaults, &CalibOptions { well: Some(truth), ..Default::default() }).unwrap();
    assert!(fit.report.converged, "{:?}", fit.report.stop);
    let (worst, name) = worst_rho(&fit.profile, &truth, &free);
    assert!(worst < 1e-4, "{name} is {worst:e} ρ from the truth");
}
