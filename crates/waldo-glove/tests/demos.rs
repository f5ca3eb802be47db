//! The demonstrations' physics: fingertips on the surface, rolling without slipping,
//! convergence of the fine-step integration, a balanced grip squeeze.

use nalgebra::Vector3;
use waldo_glove::demo::{self, Demo, DemoOptions};
use waldo_glove::set::{glove_recording, wearer, SetOptions};
use waldo_glove::{Imperfections, Trajectory};
use waldo_hand::{forward_kinematics, joints_from_sensors, Finger, HandData, HandModel};

fn model(seed: u64) -> (waldo_glove::Wearer, HandModel) {
    let mut o = SetOptions::new(seed, true);
    o.imperfections = Imperfections::none();
    let w = wearer(&o);
    let m = HandModel::new(w.profile);
    (w, m)
}

type Build = fn(&HandModel, &DemoOptions) -> Result<Demo, waldo_glove::GloveError>;

fn each() -> [(&'static str, Build); 5] {
    [
        ("sphere", demo::sphere),
        ("pencil", demo::pencil),
        ("regrasp", demo::regrasp),
        ("slide", demo::slide),
        ("brisk", demo::brisk),
    ]
}

/// The true fingertip points stay at r from the surface while touching (≤ 0.01 mm), and
/// the contacts travel equal distances on fingertip and object (Eq. 6-11) within 1%.
#[test]
fn true_fingertips_stay_on_the_surface_and_roll_without_slipping() {
    for seed in [1, 5] {
        let (_, m) = model(seed);
        for (name, build) in each() {
            let d = build(&m, &DemoOptions::default()).unwrap();
            let r = &d.report;
            eprintln!(
                "seed {seed} {name}: gap {:.2e} mm, tan ψ ≤ {:.2}, squeeze {:.2}..{:.2} mm, tip separation ≥ {:.1} mm, free clearance ≥ {:.1} mm",
                r.max_gap_mm, r.max_tan_psi, r.squeeze_range_mm.0, r.squeeze_range_mm.1, r.min_tip_separation_mm, r.min_free_clearance_mm
            );
            assert!(r.max_gap_mm <= 0.01, "{name}: gap {}", r.max_gap_mm);
            for p in &r.rolling {
                eprintln!(
                    "    {}: on the object {:.3} mm, on the fingertip {:.3} mm, ratio − 1 = {:.1e}",
                    p.finger,
                    p.on_object_mm,
                    p.on_tip_mm,
                    p.mismatch()
                );
                if p.on_object_mm.max(p.on_tip_mm) >= 0.1 {
                    assert!(p.mismatch() <= 0.01, "{name} {}: {p:?}", p.finger);
                }
            }
            // The squeeze stays well inside the friction cone of every gripping finger.
            assert!(r.max_tan_psi <= 0.6 * d.scene.friction, "{name}: tan ψ {}", r.max_tan_psi);
            assert!(r.min_tip_separation_mm >= 2.0 * d.scene.fingertip_radius, "{name}: fingertip caps overlap");
            assert!(r.max_ik_residual_mm < 1e-6, "{name}: commanded IK residual {}", r.max_ik_residual_mm);
        }
    }
}

/// Halving the integration step changes the true trajectory (object and fingertips) by
/// less than 0.01 mm.
#[test]
fn halving_the_integration_step_changes_little() {
    let (_, m) = model(2);
    for (name, build) in each() {
        let a = build(&m, &DemoOptions::default()).unwrap();
        let b = build(&m, &DemoOptions { substeps: 20, ..DemoOptions::default() }).unwrap();
        assert_eq!(a.truth.rows.len(), b.truth.rows.len());
        let mut worst: f64 = 0.0;
        for ((ra, rb), (pa, pb)) in a.truth.rows.iter().zip(&b.truth.rows).zip(a.true_tips.iter().zip(&b.true_tips)) {
            worst = worst.max((ra.pose.translation.vector - rb.pose.translation.vector).norm());
            for (ta, tb) in pa.iter().zip(pb.iter()) {
                worst = worst.max((ta - tb).norm());
            }
        }
        eprintln!("{name}: halving the step moves the truth by {worst:.2e} mm at most");
        assert!(worst < 0.01, "{name}: {worst}");
    }
}

/// The measured (commanded) tips sit inside the true ones by a squeeze whose forces and
/// moments balance, so the true pose is the virtual springs' equilibrium (Eq. 6-1, 6-2);
/// noise-free records decode to exactly those commanded tips.
#[test]
fn the_grip_squeeze_balances_and_noise_free_records_decode_to_it() {
    let (w, m) = model(3);
    let mut data = HandData::new();
    for (name, build) in each() {
        let d = build(&m, &DemoOptions::default()).unwrap();
        let rec = glove_recording(&w, &d.motion, 9).unwrap();
        assert_eq!(rec.rows.len(), d.truth.rows.len());
        let (mut worst_f, mut worst_m, mut worst_decode): (f64, f64, f64) = (0.0, 0.0, 0.0);
        let mut squeezed = 0;
        for (((row, truth), posture), glove) in
            d.truth.rows.iter().zip(&d.true_tips).zip(&d.motion.postures).zip(&rec.rows)
        {
            forward_kinematics(&m, &mut data, &posture.joints);
            let commanded = data.tips();
            forward_kinematics(&m, &mut data, &joints_from_sensors(&w.profile, &glove.record));
            let decoded = data.tips();
            let o = row.pose.translation.vector;
            let (mut f, mut mo) = (Vector3::zeros(), Vector3::zeros());
            for i in 0..5 {
                let wi: Vector3<f64> = commanded[i] - truth[i];
                if wi.norm() > 1e-9 {
                    squeezed += 1;
                }
                f += wi;
                mo += (truth[i].coords - o).cross(&wi);
                worst_decode = worst_decode.max((decoded[i] - commanded[i]).norm());
            }
            worst_f = worst_f.max(f.norm());
            worst_m = worst_m.max(mo.norm());
        }
        eprintln!(
            "{name}: |ΣF| ≤ {worst_f:.1e} mm, |ΣM| ≤ {worst_m:.1e} mm², noise-free decode ≤ {worst_decode:.1e} mm"
        );
        assert!(squeezed > 0);
        assert!(worst_f < 1e-6 && worst_m < 1e-4, "{name}: {worst_f} {worst_m}");
        assert!(worst_decode < 1e-6, "{name}: {worst_decode}");
    }
}

/// The contact flags follow the script: the holding fingers stay in contact, the
/// regrasping finger lets go and comes back, the fingers at rest never touch.
#[test]
fn contact_flags_follow_the_script() {
    let (_, m) = model(1);
    let flags = |d: &Demo, f: Finger| -> Vec<bool> { d.truth.rows.iter().map(|r| r.contacts[f.index()]).collect() };
    let sphere = demo::sphere(&m, &DemoOptions::default()).unwrap();
    for f in [Finger::Thumb, Finger::Index, Finger::Middle] {
        assert!(flags(&sphere, f).iter().all(|c| *c), "{f}");
    }
    for f in [Finger::Ring, Finger::Pinky] {
        assert!(flags(&sphere, f).iter().all(|c| !*c), "{f}");
    }
    assert_eq!(sphere.truth.rows.len(), 3001);
    assert!((sphere.truth.rows[3000].t - 30.0).abs() < 1e-12);
    let regrasp = demo::regrasp(&m, &DemoOptions::default()).unwrap();
    let mid = flags(&regrasp, Finger::Middle);
    let off = mid.iter().filter(|c| !**c).count();
    assert!(off > 50 && mid[0] && *mid.last().unwrap(), "the middle is off for {off} records");
    assert!(flags(&regrasp, Finger::Thumb).iter().all(|c| *c) && flags(&regrasp, Finger::Index).iter().all(|c| *c));
    let pencil = demo::pencil(&m, &DemoOptions::default()).unwrap();
    assert!(flags(&pencil, Finger::Middle).iter().all(|c| !*c));
    assert_eq!(pencil.scene.object.name(), "cylinder");
}

/// Scene and trajectory files written by a demonstration read back as they were.
#[test]
fn scene_and_truth_files_round_trip() {
    let (_, m) = model(1);
    let d = demo::slide(&m, &DemoOptions::default()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (sp, tp) = (dir.path().join("scene.json"), dir.path().join("truth.csv"));
    d.scene.write(&sp).unwrap();
    d.write_truth(&tp).unwrap();
    assert_eq!(waldo_glove::Scene::read(&sp).unwrap(), d.scene);
    assert_eq!(d.scene.contacts, Some([true, true, true, false, false]));
    // The trajectory reader takes the trajectory and ignores the fingertip columns.
    assert_eq!(Trajectory::read(&tp).unwrap(), d.truth);
    assert_eq!(waldo_scene::truth::read_true_tips(&tp).unwrap(), d.true_tips);
}

/// A person's varying squeeze: the object's true motion is the script's, the squeeze
/// stays balanced, and the measured fingertips sit deeper or shallower with the factor.
#[test]
fn a_varying_squeeze_keeps_the_truth_and_stays_balanced() {
    let (_, m) = model(3);
    let opts = DemoOptions { substeps: 4, ..DemoOptions::default() };
    let v = waldo_glove::SqueezeVariation { factor: 1.2, wander: 0.15, phases: [0.3, 1.1, 2.0] };
    let plain = demo::sphere(&m, &opts).unwrap();
    let varied = demo::sphere(&m, &DemoOptions { squeeze: Some(v), ..opts }).unwrap();
    assert_eq!(plain.truth, varied.truth, "the true object motion does not change");
    assert_eq!(plain.true_tips, varied.true_tips);
    let mut data = HandData::new();
    let (mut worst_f, mut ratios) = (0.0f64, Vec::new());
    for k in 0..plain.truth.rows.len() {
        let tips = |d: &Demo, data: &mut HandData| {
            forward_kinematics(&m, data, &d.motion.postures[k].joints);
            data.tips()
        };
        let (a, b) = (tips(&plain, &mut data), tips(&varied, &mut data));
        let truth = &plain.true_tips[k];
        let mut f = Vector3::zeros();
        for i in 0..5 {
            let (wa, wb) = (a[i] - truth[i], b[i] - truth[i]);
            f += wb;
            if wa.norm() > 0.5 {
                ratios.push((wb.norm() / wa.norm(), v.at(plain.truth.rows[k].t)));
            }
        }
        worst_f = worst_f.max(f.norm());
    }
    assert!(worst_f < 1e-5, "unbalanced by {worst_f} mm");
    assert!(!ratios.is_empty());
    for (got, want) in ratios {
        assert!((got - want).abs() < 0.02 * want, "squeeze ratio {got} vs the factor {want}");
    }
}

/// A hand that departs from the model's kinematics (each finger's own DIJ/PIJ ratio, a
/// bent thumb twist, the little finger's own abduction): the true fingertips still roll
/// on the surface without slipping, the true joints carry the departures, and the glove
/// reads only the sensed joints, so the model decodes the posture without them.
#[test]
fn a_hand_unlike_the_model_still_rolls_and_its_departures_are_unsensed() {
    use waldo_glove::true_hand::{HandQuirks, PinkyWander, TrueHand};
    let (w, m) = model(2);
    let quirks =
        HandQuirks { dij_per_pij: [0.58, 0.74, 0.62, 0.7], twist_tr2: 0.1, twist_tr_abd: -0.09, pinky_abd: 0.07 };
    let opts = DemoOptions {
        substeps: 4,
        hand: quirks,
        pinky: Some(PinkyWander { amplitude: 0.07, phases: [0.4, 2.0] }),
        ..DemoOptions::default()
    };
    let plain = demo::sphere(&m, &DemoOptions { substeps: 4, ..DemoOptions::default() }).unwrap();
    let d = demo::sphere(&m, &opts).unwrap();
    let r = &d.report;
    assert!(r.max_gap_mm <= 0.01, "gap {}", r.max_gap_mm);
    for p in &r.rolling {
        if p.on_object_mm.max(p.on_tip_mm) >= 0.1 {
            assert!(p.mismatch() <= 0.01, "{}: {p:?}", p.finger);
        }
    }
    assert!(r.max_ik_residual_mm < 1e-6, "commanded IK residual {}", r.max_ik_residual_mm);
    let hand = TrueHand::new(&m, quirks);
    let (mut pinky_max, mut bend_max) = (0.0f64, 0.0f64);
    for (k, j) in d.true_joints.iter().enumerate() {
        for i in 0..3 {
            if j.fingers[i].pij > 0.05 {
                assert!((j.fingers[i].dij / j.fingers[i].pij - quirks.dij_per_pij[i]).abs() < 1e-9);
            }
        }
        // The glove's view of the posture: the model's unsensed joints.
        let seen = joints_from_sensors(&w.profile, &w.sensed(j).unwrap());
        let t = d.truth.rows[k].t;
        assert!((j.fingers[3].abd - seen.fingers[3].abd - opts.pinky.unwrap().at(t)).abs() < 1e-9);
        let (tw, _, _) = hand.twist(j.thumb.tr, j.thumb.abd).unwrap();
        assert!((j.thumb.mctwist - tw).abs() < 1e-9);
        pinky_max = pinky_max.max((j.fingers[3].abd - seen.fingers[3].abd).abs());
        bend_max = bend_max.max((j.thumb.mctwist - seen.thumb.mctwist).abs());
    }
    eprintln!(
        "pinky's own abduction up to {:.2}°, thumb bend up to {:.2}°",
        pinky_max.to_degrees(),
        bend_max.to_degrees()
    );
    assert!(pinky_max > 0.02 && bend_max > 0.002);
    // The same object motion takes other joints than on the model's hand: the
    // departures are not cosmetic.
    let moved = plain
        .true_joints
        .iter()
        .zip(&d.true_joints)
        .map(|(a, b)| (a.fingers[0].pij - b.fingers[0].pij).abs().max((a.thumb.tr - b.thumb.tr).abs()))
        .fold(0.0, f64::max);
    eprintln!("joints moved by up to {moved:.3} rad");
    assert!(moved > 0.01, "the joints moved by at most {moved} rad");
}
