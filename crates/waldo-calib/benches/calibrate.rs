//! Four-finger simultaneous calibration, 3 × 80 poses, from the defaults to convergence
//! (DESIGN.md target: ≤ 100 ms; the thesis took minutes).

use criterion::{criterion_group, criterion_main, Criterion};
use waldo_calib::synth::{perturbed_profile, pinch_recording, SynthOptions};
use waldo_calib::{calibrate, CalibOptions, Method, Selection};
use waldo_hand::{Finger, HandProfile};

fn bench(c: &mut Criterion) {
    let pairs = [Finger::Index, Finger::Middle, Finger::Ring];
    let defaults = HandProfile::default();
    let truth = perturbed_profile(&defaults, &Selection::for_pairs(&pairs, Method::Full), 0.4, 22);
    let realistic = pinch_recording(&truth, &pairs, &SynthOptions::realistic(22));
    let perfect = pinch_recording(&truth, &pairs, &SynthOptions { seed: 22, ..Default::default() });
    let opts = CalibOptions::default();
    for (name, rec) in [("realistic", &realistic), ("perfect", &perfect)] {
        let fit = calibrate(&rec.rows, &defaults, &opts).unwrap();
        eprintln!(
            "{name}: {} iterations, RMS {:.3} mm, converged {}",
            fit.report.iterations, fit.report.rms_mm, fit.report.converged
        );
        c.bench_function(&format!("calibrate_four_finger_3x80_{name}"), |b| {
            b.iter(|| calibrate(std::hint::black_box(&rec.rows), &defaults, &opts).unwrap())
        });
    }
    let two = pinch_recording(&truth, &pairs[..1], &SynthOptions::realistic(23));
    c.bench_function("calibrate_two_finger_80_realistic", |b| {
        b.iter(|| calibrate(&two.rows, &defaults, &opts).unwrap())
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
