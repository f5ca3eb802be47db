//! The quasi-static solve against the force-based dynamic object (f = ma) on the same
//! inputs (Sec. 6.3.1): the dynamic object overshoots and rings, and at the glove's
//! rate it throws a squeezed object out of the grasp (the "watermelon seed"); the
//! quasi-static object goes straight to the equilibrium. Run with `--nocapture` for
//! the table in `waldo_track::dynamic`.

use nalgebra::{Point3, Vector3};
use waldo_track::dynamic::{DynamicParams, DynamicState};
use waldo_track::*;

use waldo_track::synth::{held_sphere as held, StepResponse as Response};

#[test]
fn a_step_command_overshoots_and_rings_only_in_the_dynamic_object() {
    let (m, mut d) = held([true; 5]);
    let x0 = d.pose.translation.vector.x;
    let shifted = d.commanded.map(|c| c + Vector3::new(5.0, 0.0, 0.0));
    let start = DynamicState::at(d.pose, d.fingers.map(|f| f.contact), d.fingers.map(|f| f.tip_obj));
    let mut qs = Vec::new();
    for _ in 0..100 {
        step_commanded(&m, &mut d, &shifted).unwrap();
        qs.push(d.pose.translation.vector.x - x0);
    }
    let q = Response::of(&qs);
    println!("| model | integration | peak (mm) | overshoot | settles within 0.1 mm | final (mm) |");
    println!(
        "| quasi-static | — | {:.3} | {:.1} % | {} ms | {:.3} |",
        q.peak,
        100.0 * (q.peak - q.final_x) / 5.0,
        q.settle_ms,
        q.final_x
    );
    assert!((qs[0] - q.final_x).abs() < 0.05, "the quasi-static object goes to the equilibrium at once: {qs:?}");
    // Rolling (the fingers' orientations change as their tips translate) settles the
    // last few hundredths of a millimetre over the next records, without overshoot.
    println!("quasi-static, first records: {:?}", &qs[..5]);
    assert!(q.peak - q.final_x < 0.01 && q.ringing < 1e-4 && q.settle_ms <= 10.0, "{:?}", &qs[..10]);
    let mut results = Vec::new();
    for (b, sub) in [(0.002, 10), (0.005, 10), (0.002, 1)] {
        let p = DynamicParams { mass_kg: 0.05, stiffness_n_per_mm: 1.0, damping_ns_per_mm: b, substeps: sub };
        let mut s = start;
        let mut xs = Vec::new();
        for _ in 0..100 {
            s.step(&m.scene, &p, &shifted, &[true; 5], 0.01);
            xs.push(s.pose.translation.vector.x - x0);
        }
        let r = Response::of(&xs);
        let lost = !s.contact.iter().any(|c| *c);
        println!(
            "| dynamic, b = {} N·s/m | {} ms | {} | {} | {} | {} |",
            b * 1000.0,
            10 / sub,
            if lost { "diverges".to_string() } else { format!("{:.2}", r.peak) },
            if lost { "—".to_string() } else { format!("{:.0} %", 100.0 * (r.peak - r.final_x) / 5.0) },
            if lost { "—".to_string() } else { format!("{} ms", r.settle_ms) },
            if lost { "object lost".to_string() } else { format!("{:.3}", r.final_x) }
        );
        results.push((r, lost));
    }
    // Light damping at 1 ms: overshoot; heavier: less; the glove's 10 ms: diverges.
    assert!(results[0].0.peak > results[0].0.final_x + 0.5, "overshoot expected");
    assert!(results[0].0.settle_ms > q.settle_ms * 3.0);
    assert!(results[1].0.peak < results[0].0.peak);
    assert!(!results[0].1 && !results[1].1);
    assert!(results[2].1, "explicit integration at the glove's rate should lose the object");
}

#[test]
fn the_watermelon_seed_is_thrown_out_only_by_the_dynamic_object() {
    // Thumb and index, commanded 20 mm inside the sphere along their line; then the
    // thumb's command moves 2 mm sideways.
    let (m, mut d, _, cmd) = waldo_track::synth::watermelon_seed();
    let settled = d.pose;
    let start = DynamicState::at(d.pose, d.fingers.map(|f| f.contact), d.fingers.map(|f| f.tip_obj));
    let mut qs_move: f64 = 0.0;
    for _ in 0..50 {
        step_commanded(&m, &mut d, &cmd).unwrap();
        qs_move = qs_move.max((d.pose.translation.vector - settled.translation.vector).norm());
    }
    let qs_held = d.fingers[0].contact && d.fingers[1].contact;
    println!("quasi-static: moves {qs_move:.3} mm, held {qs_held}");
    assert!(qs_move < 2.0 && qs_held);
    for sub in [1usize, 10] {
        let p = DynamicParams { mass_kg: 0.02, stiffness_n_per_mm: 1.0, damping_ns_per_mm: 0.002, substeps: sub };
        let mut s = start;
        let mut worst: f64 = 0.0;
        for _ in 0..50 {
            s.step(&m.scene, &p, &cmd, &[true, true, false, false, false], 0.01);
            worst = worst.max((s.pose.translation.vector - settled.translation.vector).norm());
        }
        let held = s.contact[0] && s.contact[1];
        println!("dynamic, {} ms steps: moves up to {:.3e} mm, held {held}", 10 / sub, worst);
        if sub == 1 {
            assert!(!held && worst > 50.0, "the glove-rate dynamic object should be thrown out");
        } else {
            assert!(held);
        }
    }
    let _ = Point3::<f64>::origin();
}
