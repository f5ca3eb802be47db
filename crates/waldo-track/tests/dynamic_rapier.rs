//! The quasi-static solve against the force-based object on a real physics engine
//! (rapier3d-f64, feature `rapier`): the inputs of `tests/dynamic.rs` and the simulated
//! wearer's sphere demonstration. Run with `--nocapture` for the rows of the table in
//! `docs/dynamic.md`.
#![cfg(feature = "rapier")]

use nalgebra::{Isometry3, Point3, Vector3};
use waldo_glove::set::{write_set, SetOptions};
use waldo_hand::{GloveRecording, HandProfile};
use waldo_scene::compare;
use waldo_scene::{Cylinder, Ellipsoid, RoundedBox, Scene, Shape, Sphere, Surface, Trajectory};
use waldo_track::dynamic::{DynamicParams, DynamicState};
use waldo_track::dynamic_rapier::{follow, within_reach, RapierGrasp, RapierParams};
use waldo_track::run::track_rows_with;
use waldo_track::*;

use waldo_track::synth::{held_sphere as held, StepResponse as Response};

#[test]
fn a_step_command_the_rapier_object_creeps_and_settles_slowly() {
    let (m, mut d) = held([true; 5]);
    let c0 = d.pose.translation.vector;
    let start = (d.pose, d.commanded);
    let hand_written = DynamicState::at(d.pose, d.fingers.map(|f| f.contact), d.fingers.map(|f| f.tip_obj));
    let shifted = d.commanded.map(|c| c + Vector3::new(5.0, 0.0, 0.0));
    let mut qs = Vec::new();
    for _ in 0..100 {
        step_commanded(&m, &mut d, &shifted).unwrap();
        qs.push(d.pose.translation.vector.x - c0.x);
    }
    let q = Response::of(&qs);
    // Every commanded tip moved 5 mm along x: the intended motion is that translation.
    let target = c0 + Vector3::new(5.0, 0.0, 0.0);
    let q_off = (d.pose.translation.vector - target).norm();
    let row = |name: &str, rest: f64, r: &Response, off: f64| {
        println!(
            "| {name} | {rest:.2} | {:.3} | {:.0} % | {} ms | {:.3} | {off:.2} |",
            r.peak,
            100.0 * (r.peak - r.final_x) / 5.0,
            r.settle_ms,
            r.final_x
        )
    };
    println!("| model | at rest 0.2 s first: drift (mm) | peak (mm) | overshoot | settles within 0.1 mm | final x (mm) | final off the commanded translation (mm) |");
    row("quasi-static", 0.0, &q, q_off);
    for (b, sub) in [(0.002, 10usize), (0.005, 10), (0.002, 1)] {
        let p = DynamicParams { mass_kg: 0.05, stiffness_n_per_mm: 1.0, damping_ns_per_mm: b, substeps: sub };
        let mut s = hand_written;
        let mut rest: f64 = 0.0;
        for _ in 0..20 {
            s.step(&m.scene, &p, &start.1, &[true; 5], 0.01);
            rest = rest.max((s.pose.translation.vector - c0).norm());
        }
        let mut xs = Vec::new();
        for _ in 0..100 {
            s.step(&m.scene, &p, &shifted, &[true; 5], 0.01);
            xs.push(s.pose.translation.vector.x - c0.x);
        }
        let name = format!("hand-written, b = {} N·s/m, {} ms", b * 1000.0, 10 / sub);
        if s.contact.iter().any(|c| *c) {
            row(&name, rest, &Response::of(&xs), (s.pose.translation.vector - target).norm());
        } else {
            println!("| {name} | diverges, object lost | | | | | |");
        }
    }
    for sub in [10usize, 1] {
        let p = RapierParams { mass_kg: 0.05, substeps: sub, ..RapierParams::default() };
        let mut g = RapierGrasp::new(&m.scene, &p, start.0, &start.1, &[true; 5]).unwrap();
        // Held under the constant squeeze first: the quasi-static object does not move.
        let mut rest: f64 = 0.0;
        for _ in 0..20 {
            g.step(&start.1, 0.01);
            rest = rest.max((g.pose().translation.vector - c0).norm());
        }
        let mut xs = Vec::new();
        for _ in 0..100 {
            g.step(&shifted, 0.01);
            xs.push(g.pose().translation.vector.x - c0.x);
        }
        let r = Response::of(&xs);
        let off = (g.pose().translation.vector - target).norm();
        row(&format!("rapier, {} ms", 10 / sub), rest, &r, off);
        // Still held by all three, but it creeps while held still and settles slowly
        // (where it ends, against the commanded translation, is in the table).
        assert_eq!(within_reach(&m.scene, &g.pose(), &shifted, &[true; 5]), 3);
        assert!(!g.quarantined());
        assert!(rest > 0.1, "the rapier object creeps under a constant squeeze: {rest:.3} mm");
        assert!(r.settle_ms >= 3.0 * q.settle_ms, "{} ms", r.settle_ms);
    }
}

#[test]
fn the_watermelon_seed_is_squeezed_out_of_the_rapier_grasp() {
    // Thumb and index, commanded 20 mm inside the sphere along their line; then the
    // thumb's command moves 2 mm sideways.
    let (m, mut d, squeezed, cmd) = waldo_track::synth::watermelon_seed();
    let radius = m.scene.object.bounding_radius();
    let settled = d.pose;
    let hand_written = DynamicState::at(d.pose, d.fingers.map(|f| f.contact), d.fingers.map(|f| f.tip_obj));
    // The object centre's distance from the line through the two commanded tips.
    let off_line = |c: Vector3<f64>| {
        let a = cmd[0].coords;
        let w = (cmd[1].coords - a).normalize();
        let v = c - a;
        (v - w * v.dot(&w)).norm()
    };
    let mut qs_move: f64 = 0.0;
    for _ in 0..300 {
        step_commanded(&m, &mut d, &cmd).unwrap();
        qs_move = qs_move.max((d.pose.translation.vector - settled.translation.vector).norm());
    }
    let qs_held = d.fingers[0].contact && d.fingers[1].contact;
    let qs_line = off_line(d.pose.translation.vector);
    println!("| model | moves (mm) | centre off the fingers' line (mm) | held |");
    println!("| quasi-static | {qs_move:.2} | {qs_line:.2} | {qs_held} |");
    assert!(qs_move < 2.0 && qs_held);
    let two = [true, true, false, false, false];
    for sub in [10usize, 1] {
        let p = DynamicParams { mass_kg: 0.02, stiffness_n_per_mm: 1.0, damping_ns_per_mm: 0.002, substeps: sub };
        let mut s = hand_written;
        let mut worst: f64 = 0.0;
        for _ in 0..5 {
            s.step(&m.scene, &p, &squeezed, &two, 0.01);
        }
        for _ in 0..300 {
            s.step(&m.scene, &p, &cmd, &two, 0.01);
            worst = worst.max((s.pose.translation.vector - settled.translation.vector).norm());
        }
        let name = format!("hand-written, b = 2 N·s/m, {} ms", 10 / sub);
        if worst < 1e5 {
            println!(
                "| {name} | {worst:.2} | {:.2} | {} |",
                off_line(s.pose.translation.vector),
                s.contact[0] && s.contact[1]
            );
        } else {
            println!("| {name} | diverges, thrown out | | {} |", s.contact[0] && s.contact[1]);
        }
    }
    for sub in [10usize, 1] {
        let p = RapierParams { mass_kg: 0.02, substeps: sub, ..RapierParams::default() };
        let mut g = RapierGrasp::new(&m.scene, &p, settled, &squeezed, &two).unwrap();
        for _ in 0..5 {
            g.step(&squeezed, 0.01);
        }
        let mut worst: f64 = 0.0;
        for _ in 0..300 {
            g.step(&cmd, 0.01);
            worst = worst.max((g.pose().translation.vector - settled.translation.vector).norm());
        }
        let line = off_line(g.pose().translation.vector);
        let contacts = g.contacts();
        println!("| rapier, {} ms | {worst:.2} | {line:.2} | {} |", 10 / sub, contacts[0] && contacts[1]);
        // Squeezed out sideways, five times the quasi-static motion and more, until the
        // line between the two fingertips misses it (the quasi-static object stays
        // where the fingers hold it, the line through it).
        assert!(!g.quarantined());
        assert!(worst > 5.0 * qs_move, "{worst:.2} mm against {qs_move:.2}");
        assert!(
            qs_line < radius && line > radius,
            "{line:.2} mm off the line (quasi-static {qs_line:.2}, radius {radius})"
        );
    }
}

fn poses(t: &Trajectory) -> Vec<Isometry3<f64>> {
    t.rows.iter().map(|r| r.pose).collect()
}

/// One model's result on a demonstration.
struct DemoRow {
    model: String,
    rms_mm: f64,
    rms_rad: f64,
    max_mm: f64,
    /// Records in which fewer than two fingers touch the object, and the first (s).
    loose: usize,
    first_loose_s: Option<f64>,
}

fn demo_rows(noise_free: bool) -> (Vec<DemoRow>, usize) {
    let dir = tempfile::tempdir().unwrap();
    write_set(dir.path(), &SetOptions::new(3, noise_free)).unwrap();
    let profile = HandProfile::read(&dir.path().join("truth_hand.json")).unwrap();
    let scene = Scene::read(&dir.path().join("demo_sphere_scene.json")).unwrap();
    let rec = GloveRecording::read(&dir.path().join("demo_sphere.csv")).unwrap();
    let truth = poses(&Trajectory::read(&dir.path().join("demo_sphere_truth.csv")).unwrap());
    let model = TrackModel::new(scene.clone(), profile, TrackOptions::default());
    let loose = |c: &[[bool; 5]]| c.iter().filter(|c| c.iter().filter(|x| **x).count() < 2).count();
    let row = |name: String, est: &[Isometry3<f64>], contacts: &[[bool; 5]]| {
        let e = compare(est, &truth);
        let first_loose_s = contacts.iter().position(|c| c.iter().filter(|x| **x).count() < 2).map(|k| k as f64 * 0.01);
        DemoRow {
            model: name,
            rms_mm: e.rms_all_mm,
            rms_rad: e.rms_rad,
            max_mm: e.max_mm,
            loose: loose(contacts),
            first_loose_s,
        }
    };
    let mut rows = Vec::new();
    // The quasi-static tracker and, on its commanded hand, the rapier object.
    for sub in [10usize, 1] {
        let p = RapierParams { mass_kg: 0.05, substeps: sub, ..RapierParams::default() };
        let run = follow(&model, &rec.rows, &p).unwrap();
        assert!(!run.quarantined);
        if sub == 10 {
            let qs: Vec<_> = run.quasi_static.trajectory.rows.iter().map(|r| r.contacts).collect();
            rows.push(row("quasi-static".into(), &poses(&run.quasi_static.trajectory), &qs));
        }
        rows.push(row(format!("rapier, {} ms", 10 / sub), &run.poses, &run.contacts));
    }
    // The hand-written integrator on the same commanded hand.
    for (b, sub) in [(0.002, 10usize), (0.005, 10), (0.002, 1)] {
        let p =
            DynamicParams { mass_kg: 0.05, stiffness_n_per_mm: scene.stiffness, damping_ns_per_mm: b, substeps: sub };
        let fingers = model.options.fingers;
        let mut s: Option<DynamicState> = None;
        let (mut est, mut contacts) = (Vec::new(), Vec::new());
        track_rows_with(&model, &rec.rows, &mut |_, state, _| {
            match &mut s {
                None => s = Some(DynamicState::new(&scene, &state.commanded, &fingers)),
                Some(s) => s.step(&scene, &p, &state.commanded, &fingers, 0.01),
            }
            let s = s.as_ref().unwrap();
            est.push(s.pose);
            contacts.push(s.contact);
        })
        .unwrap();
        rows.push(row(format!("hand-written, b = {} N·s/m, {} ms", b * 1000.0, 10 / sub), &est, &contacts));
    }
    (rows, truth.len())
}

#[test]
fn the_simulated_wearers_sphere_moves_unintendedly_only_in_the_dynamic_objects() {
    for noise_free in [true, false] {
        let (rows, n) = demo_rows(noise_free);
        println!(
            "sphere demonstration, {}, {n} records:",
            if noise_free { "noise-free" } else { "with the glove's imperfections" }
        );
        println!("| model | RMS centre error (mm) | RMS rotation error (rad) | largest centre error (mm) | records with < 2 contacts | first (s) |");
        for r in &rows {
            let first = r.first_loose_s.map_or("—".to_string(), |t| format!("{t:.2}"));
            println!("| {} | {:.3} | {:.4} | {:.3} | {} | {first} |", r.model, r.rms_mm, r.rms_rad, r.max_mm, r.loose);
        }
        let by = |name: &str| rows.iter().find(|r| r.model.starts_with(name)).unwrap();
        let (q, r1, r10) = (by("quasi-static"), by("rapier, 1 ms"), by("rapier, 10 ms"));
        assert_eq!(q.loose, 0);
        if noise_free {
            assert!(q.rms_mm < 0.1 && q.rms_rad < 0.005, "{:.3} mm {:.4} rad", q.rms_mm, q.rms_rad);
        } else {
            assert!(q.rms_mm < 0.6 && q.rms_rad < 0.04, "{:.3} mm {:.4} rad", q.rms_mm, q.rms_rad);
        }
        // On the same commanded hand the rapier object wanders: over ten times the
        // quasi-static error in position and rotation, at either step.
        for r in [r1, r10] {
            assert!(
                r.rms_mm > 10.0 * q.rms_mm && r.rms_rad > 10.0 * q.rms_rad,
                "{}: {:.3} mm, {:.4} rad",
                r.model,
                r.rms_mm,
                r.rms_rad
            );
        }
        if !noise_free {
            // With the glove's noise, at 1 ms steps it is lost out of the hand.
            assert!(r1.loose > n / 2 && r1.max_mm > 100.0, "{} loose records, {:.1} mm", r1.loose, r1.max_mm);
        }
    }
}

#[test]
fn every_scene_shape_is_a_rapier_collider_in_the_object_frame() {
    // A fingertip 1 mm into the +z face (the cylinder's cap: waldo's axis is z, rapier's
    // y) pushes the object toward −z; one 1 mm outside the +x side never touches it.
    let shapes = [
        Shape::Sphere(Sphere { radius: 25.0 }),
        Shape::Cylinder(Cylinder { radius: 10.0, half_length: 30.0 }),
        Shape::Box(RoundedBox { half_extents: [10.0, 20.0, 30.0], corner_radius: 2.0 }),
        Shape::Ellipsoid(Ellipsoid { radii: [10.0, 20.0, 30.0] }),
    ];
    for shape in shapes {
        let pose = Isometry3::new(Vector3::new(80.0, 60.0, 0.0), Vector3::new(0.0, 0.0, 0.3));
        let scene = Scene { object: shape, pose, fingertip_radius: 8.0, friction: 1.0, stiffness: 1.0, contacts: None };
        let top = shape.closest(&Point3::new(0.0, 0.0, 100.0)).point.z;
        let side = shape.closest(&Point3::new(100.0, 0.0, 0.0)).point.x;
        let mut cmd = [Point3::new(0.0, 0.0, 500.0); 5];
        cmd[0] = pose * Point3::new(0.0, 0.0, top + 8.0 - 1.0);
        cmd[1] = pose * Point3::new(side + 8.0 + 1.0, 0.0, 0.0);
        let fingers = [true, true, false, false, false];
        let mut g = RapierGrasp::new(&scene, &RapierParams::default(), pose, &cmd, &fingers).unwrap();
        for _ in 0..3 {
            g.step(&cmd, 0.01);
        }
        let moved = pose.inverse_transform_vector(&(g.pose().translation.vector - pose.translation.vector));
        let c = g.contacts();
        assert!(c[0] && !c[1], "{}: contacts {c:?}", shape.name());
        assert!(moved.z < -0.1 && moved.x.abs() < 0.05 && moved.y.abs() < 0.05, "{}: moved {moved:?}", shape.name());
    }
}
