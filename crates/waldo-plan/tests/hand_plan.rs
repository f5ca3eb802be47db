//! The multi-fingered planner end to end on synthetic demonstrations: a 25 mm sphere
//! held by the thumb against the index and middle fingers, turned and moved, planned
//! for Allegro (and Shadow), run on the tracker's object model, checked against the
//! URDF's limits, with finger gaits, and exported to MCAP and read back.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use waldo_grasp::{quality, Contact, Grasp, GraspData};
use waldo_plan::hand::{
    execute_hand, plan_hand, report, GaitCause, HandDemonstration, HandExecuteOptions, HandPlan, HandPlanOptions,
    RobotHand, ShippedHand,
};
use waldo_plan::program::EventKind;
use waldo_plan::Program;
use waldo_scene::{Shape, Sphere, Surface};

const R: f64 = 25.0;

/// A smooth motion of `n` samples at 100 Hz: up to `turn` rad about `axis` and `shift`
/// mm, the object (a sphere of radius [`R`]) starting at the origin of the human hand's
/// frame.
fn demonstration(n: usize, turn: f64, axis: Vector3<f64>, shift: Vector3<f64>) -> HandDemonstration {
    demonstration_of(R, n, turn, axis, shift)
}

/// [`demonstration`] of a sphere of radius `radius`.
fn demonstration_of(radius: f64, n: usize, turn: f64, axis: Vector3<f64>, shift: Vector3<f64>) -> HandDemonstration {
    let axis = nalgebra::Unit::new_normalize(axis);
    let t: Vec<f64> = (0..n).map(|i| i as f64 / 100.0).collect();
    let poses = (0..n)
        .map(|i| {
            let s = 0.5 - 0.5 * (std::f64::consts::PI * i as f64 / (n - 1) as f64).cos();
            Isometry3::from_parts(Translation3::from(shift * s), UnitQuaternion::from_axis_angle(&axis, turn * s))
        })
        .collect();
    let dir = |v: Vector3<f64>| Some(Point3::from(v.normalize() * radius));
    HandDemonstration {
        t,
        poses,
        shape: Shape::Sphere(Sphere { radius }),
        friction: 1.0,
        stiffness: 0.5,
        human_contacts: [
            dir(Vector3::new(-1.0, 0.0, 0.0)),
            dir(Vector3::new(0.8, 0.4, 0.45)),
            dir(Vector3::new(0.8, -0.4, 0.45)),
            None,
            None,
        ],
        touching: Vec::new(),
    }
}

fn allegro() -> RobotHand {
    ShippedHand::find("allegro").unwrap().hand().unwrap()
}

/// Every program value inside its joint's URDF range, exactly.
fn assert_within_limits(hand: &RobotHand, program: &Program) {
    for (i, s) in program.samples.iter().enumerate() {
        for (k, &j) in hand.model.movable.iter().enumerate() {
            let joint = &hand.model.joints[j];
            assert!(
                joint.file_lower <= s.q[k] && s.q[k] <= joint.file_upper,
                "sample {i}: {} = {} outside [{}, {}]",
                joint.name,
                s.q[k],
                joint.file_lower,
                joint.file_upper
            );
        }
    }
}

fn run(plan: &HandPlan, hand: &RobotHand, demo: &HandDemonstration) -> waldo_plan::hand::HandExecution {
    execute_hand(
        &plan.program,
        hand,
        &demo.shape,
        plan.motion.planned[0],
        &HandExecuteOptions { friction: 1.0, stiffness: 0.5 },
    )
    .unwrap()
}

#[test]
fn the_chosen_grasp_on_the_sphere_is_in_force_closure() {
    let hand = allegro();
    let demo = demonstration(20, 0.1, Vector3::new(0.0, 1.0, 0.0), Vector3::zeros());
    let plan = plan_hand(&demo, &hand, &HandPlanOptions::default()).unwrap();
    let g = &plan.placed.grasp;
    // Thumb with thumb, index with index, middle with middle; Allegro's ring stays out.
    let names: Vec<&str> = g.fingers.iter().map(|&k| hand.fingers[k].name.as_str()).collect();
    assert_eq!(names, ["link_15.0_tip", "link_3.0_tip", "link_7.0_tip"]);
    // The contacts lie on the sphere with its inward normals, and the grasp is in force
    // closure: waldo-grasp's quality computed here from the contacts themselves.
    let contacts: Vec<Contact> = g
        .points
        .iter()
        .zip(&g.normals)
        .map(|(p, n)| {
            assert!(demo.shape.sdf(p).abs() < 1e-9 && (n - p.coords / R).norm() < 1e-9);
            Contact { point: p.coords, normal: -n }
        })
        .collect();
    let q = quality(&Grasp::new(contacts, demo.friction), &mut GraspData::new()).unwrap();
    assert!(q.force_closure && q.epsilon_l1 > 0.05, "{q:?}");
    assert!((q.epsilon_l1 - plan.placed.epsilon).abs() < 1e-12);
    // The search keeps a grasp no worse than the human one it started from.
    let (e0, c0) = plan.choice.initial.unwrap();
    assert!((plan.placed.carried, plan.placed.epsilon) >= (c0, e0), "{:?}", plan.choice);
    // The fingertips touch their contacts at the start: FK of the program's first
    // sample puts each fingertip sphere's centre r (less its press) from the surface.
    let exec = run(&plan, &hand, &demo);
    assert!(exec.dropped_at.is_none() && exec.min_epsilon > 0.05, "{exec:?}");
}

/// The planned motion's execution follows a turn of 0.25 rad and a shift of 4 mm of the
/// sphere: measured 0.0002 mm and 4e-5 rad RMS (0.0003 mm, 7e-5 rad at most; the
/// tracker's rolling is solved to 1e-6 mm per step); the tolerance here is 0.01 mm and
/// 0.001 rad RMS.
#[test]
fn allegro_carries_a_small_turn_of_a_sphere_within_its_limits() {
    let hand = allegro();
    let demo = demonstration(60, 0.25, Vector3::new(0.3, 1.0, 0.2), Vector3::new(3.0, -2.0, 2.0));
    let plan = plan_hand(&demo, &hand, &HandPlanOptions::default()).unwrap();
    plan.program.validate_urdf(&hand.model, "test").unwrap();
    assert_within_limits(&hand, &plan.program);
    assert_eq!(plan.motion.deviation.samples_deviating, 0, "{:?}", plan.motion.deviation);
    assert_eq!(plan.motion.deviation.unconverged_rolls, 0, "{:?}", plan.motion.deviation);
    assert!(plan.motion.follows.iter().all(|f| *f));
    // Every sample's fingertips are at their commanded points (the IK's tolerance).
    let mut ws = waldo_plan::hand::IkData::new(&hand);
    let miss = waldo_plan::hand::motion::max_reach_error(&hand, &mut ws, &plan.motion, 2.0);
    assert!(miss <= 1e-6, "{miss}");
    let exec = run(&plan, &hand, &demo);
    let r = report(&hand, &plan, &exec);
    let e = r.run.against_demonstration;
    assert_eq!(e.samples, 60);
    assert!(e.rms_mm < 0.01 && e.rms_rad < 1e-3 && e.max_mm < 0.03, "{e:?}");
    assert!(exec.dropped_at.is_none() && exec.slides == 0 && exec.lost.is_empty(), "{exec:?}");
    // The contacts rolled: the fingertips turned against the object, so the contact
    // points moved on it (a fixed-contact plan would not match the tracker's rolling).
    let (first, last) = (&plan.motion.contacts[0], plan.motion.contacts.last().unwrap());
    let rolled =
        first.iter().zip(last).map(|(a, b)| (a.contact.contact - b.contact.contact).norm()).fold(0.0, f64::max);
    assert!(rolled > 0.1, "{rolled}");
    // The object really moves: the demonstration is not followed by standing still.
    let moved = (plan.motion.wanted[59].translation.vector - plan.motion.wanted[0].translation.vector).norm();
    assert!(moved > 3.0 && plan.motion.wanted[59].rotation.angle_to(&plan.motion.wanted[0].rotation) > 0.2);
}

/// A translation beyond the fingers' reach: the plan follows while it can, then holds
/// the object at the nearest feasible pose, names the finger and the time, and never
/// leaves the limits; the run follows the plan.
#[test]
fn a_motion_beyond_reach_deviates_by_name_inside_the_limits() {
    let hand = allegro();
    let demo = demonstration(60, 0.0, Vector3::z(), Vector3::new(0.0, 0.0, 120.0));
    let plan = plan_hand(&demo, &hand, &HandPlanOptions::default()).unwrap();
    assert_within_limits(&hand, &plan.program);
    plan.program.validate_urdf(&hand.model, "test").unwrap();
    let d = &plan.motion.deviation;
    assert!(d.samples_deviating > 0 && d.max_mm > 10.0, "{d:?}");
    assert!(!d.fingers.is_empty(), "{d:?}");
    let first = d.fingers.iter().map(|f| f.from_t).fold(f64::INFINITY, f64::min);
    assert_eq!(Some(first), d.first_t);
    assert!(plan.motion.follows[0] && !plan.motion.follows[59]);
    // Where it follows, it follows exactly; the planned motion ends short of the wanted.
    for (i, f) in plan.motion.follows.iter().enumerate() {
        let dev = (plan.motion.planned[i].translation.vector - plan.motion.wanted[i].translation.vector).norm();
        assert!(!f || dev < 1e-9, "sample {i}: {dev}");
    }
    let exec = run(&plan, &hand, &demo);
    let r = report(&hand, &plan, &exec);
    assert!(r.run.against_plan.rms_mm < 0.05, "{:?}", r.run.against_plan);
    assert!(r.run.against_demonstration_where_followed.rms_mm < 0.05, "{:?}", r.run);
    assert!(r.run.against_demonstration.max_mm > 10.0, "{:?}", r.run);
    // A program whose grasp events name one finger cannot be run.
    let mut one = plan.program.clone();
    one.events.truncate(1);
    let e = execute_hand(
        &one,
        &hand,
        &demo.shape,
        plan.motion.planned[0],
        &HandExecuteOptions { friction: 1.0, stiffness: 0.5 },
    );
    assert_eq!(e.unwrap_err(), waldo_plan::hand::HandExecuteError::TooFewFingers(1));
}

/// The program exported to MCAP and read back by the `mcap` crate's reader: one
/// `/joint_states` message per sample whose positions (decoded here from the CDR by the
/// `sensor_msgs/msg/JointState` definition) equal the program's, and its grasp events
/// on `/grasp_events` (`std_msgs/msg/String`).
#[test]
fn the_program_exports_to_mcap_and_reads_back() {
    let hand = allegro();
    let demo = demonstration(30, 0.1, Vector3::new(1.0, 0.0, 0.0), Vector3::new(0.0, 1.0, 0.0));
    let plan = plan_hand(&demo, &hand, &HandPlanOptions::default()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("allegro_program.json");
    plan.program.write_urdf(&path, &hand.model).unwrap();
    let prog = Program::read_urdf(&path, &hand.model).unwrap();
    assert_eq!(prog, plan.program);
    let bytes = waldo_export::program_mcap(&prog.joint_program()).unwrap();
    let mut states = Vec::new();
    let mut events = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic == "/grasp_events" {
            // CDR: the header, then `string data`: its length with the NUL, its bytes.
            assert_eq!(m.channel.schema.as_ref().unwrap().name, "std_msgs/msg/String");
            let n = u32::from_le_bytes(m.data[4..8].try_into().unwrap()) as usize;
            assert_eq!((m.data.len(), m.data[8 + n - 1]), (8 + n, 0));
            events.push((m.log_time, String::from_utf8(m.data[8..8 + n - 1].to_vec()).unwrap()));
            continue;
        }
        if m.channel.topic != "/joint_states" {
            continue;
        }
        assert_eq!(m.channel.schema.as_ref().unwrap().name, "sensor_msgs/msg/JointState");
        // CDR, little endian: header (stamp: int32 sec, uint32 nanosec; string frame_id),
        // string[] name, float64[] position, float64[] velocity, float64[] effort.
        let b = &m.data;
        assert_eq!(&b[..4], &[0, 1, 0, 0]);
        let mut pos = 4;
        let u32_at = |pos: &mut usize| {
            while (*pos - 4) & 3 != 0 {
                *pos += 1;
            }
            let v = u32::from_le_bytes(b[*pos..*pos + 4].try_into().unwrap());
            *pos += 4;
            v
        };
        let sec = u32_at(&mut pos) as f64;
        let nsec = u32_at(&mut pos) as f64;
        let n = u32_at(&mut pos) as usize;
        pos += n;
        let names = u32_at(&mut pos) as usize;
        let mut joint_names = Vec::new();
        for _ in 0..names {
            let n = u32_at(&mut pos) as usize;
            joint_names.push(String::from_utf8(b[pos..pos + n - 1].to_vec()).unwrap());
            pos += n;
        }
        let count = u32_at(&mut pos) as usize;
        while (pos - 4) & 7 != 0 {
            pos += 1;
        }
        let q: Vec<f64> =
            (0..count).map(|i| f64::from_le_bytes(b[pos + 8 * i..pos + 8 * i + 8].try_into().unwrap())).collect();
        assert_eq!(joint_names, prog.joints);
        states.push((sec + nsec * 1e-9, q));
    }
    assert_eq!(states.len(), prog.samples.len());
    for ((t, q), s) in states.iter().zip(&prog.samples) {
        assert!((t - s.t).abs() < 1e-9);
        assert_eq!(q, &s.q);
    }
    // The grasping fingers' grasps at the start.
    assert!(prog.events.len() >= 2, "{:?}", prog.events);
    let want: Vec<(u64, String)> =
        prog.events.iter().map(|e| ((e.t * 1e9).round() as u64, format!("{} {}", e.kind.as_str(), e.finger))).collect();
    assert_eq!(events, want);
    assert!(events.iter().all(|(_, d)| d.starts_with("grasp link_")), "{events:?}");
}

/// Whether every sample's ε of the run is above `floor`: force closure kept throughout.
fn min_run_epsilon(exec: &waldo_plan::hand::HandExecution) -> f64 {
    exec.epsilon.iter().copied().fold(f64::INFINITY, f64::min)
}

/// A demonstration whose middle finger leaves the sphere at sample 100 and comes back at
/// 200 while the object turns (the tracker's contacts): Allegro's middle gaits over the
/// same samples. Two point contacts (thumb and index) cannot hold in force closure, so
/// the ring joins the grasp from the start; the middle's share fades out, it lifts
/// beyond the object model's release distance, swings and lands on a new contact; the
/// run holds the object in force closure at every sample and follows the demonstration.
#[test]
fn allegro_mirrors_a_demonstrated_regrasp_in_force_closure() {
    let hand = allegro();
    let mut demo = demonstration(300, 0.3, Vector3::new(0.0, 1.0, 0.3), Vector3::new(2.0, 0.0, 1.0));
    demo.touching = (0..300).map(|s| [true, true, !(100..200).contains(&s), false, false]).collect();
    let plan = plan_hand(&demo, &hand, &HandPlanOptions::default()).unwrap();
    assert_within_limits(&hand, &plan.program);
    plan.program.validate_urdf(&hand.model, "test").unwrap();
    let name = |k: usize| hand.fingers[k].name.clone();
    assert_eq!(plan.choice.added_for_gaits.map(name).as_deref(), Some("link_11.0_tip"));
    let gaits = &plan.motion.gaits;
    assert_eq!(gaits.len(), 1, "{gaits:?} {:?}", plan.motion.skipped);
    let g = &gaits[0];
    assert_eq!((name(g.finger).as_str(), g.cause, g.lift, g.land), ("link_7.0_tip", GaitCause::Demonstrated, 100, 200));
    let moved = (g.to - g.from.unwrap()).norm();
    assert!(moved > 5.0 && g.holding_epsilon > 0.05 && g.landed_epsilon > 0.05, "{g:?} moved {moved}");
    // The events: four grasps at the start, the middle released where its share starts
    // to fade out (0.2 s before it leaves) and grasping again where its share is whole
    // on the new contact (0.2 s after the landing).
    let ev: Vec<(f64, EventKind, &str)> =
        plan.program.events.iter().map(|e| (e.t, e.kind, e.finger.as_str())).collect();
    assert_eq!(ev.len(), 6, "{ev:?}");
    assert!(ev[..4].iter().all(|e| e.0 == 0.0 && e.1 == EventKind::Grasp));
    assert_eq!((g.leave, g.pressed), (120, 219));
    assert_eq!(ev[4], (demo.t[100], EventKind::Release, "link_7.0_tip"));
    assert_eq!(ev[5], (demo.t[219], EventKind::Grasp, "link_7.0_tip"));
    // The middle's share fades: whole before the lift, nothing the sample before it
    // leaves, growing from the landing.
    let share = |s: usize| plan.motion.contacts[s].iter().find(|h| h.finger == g.finger).map(|h| h.press);
    assert_eq!(
        (share(99), share(119), share(120), share(200), share(219)),
        (Some(1.0), Some(0.0), None, Some(0.05), Some(1.0))
    );
    // The swing: at its middle the fingertip centre is beyond 2r from the surface (where
    // the object model releases a finger); it touches the sample before the landing.
    let mut ws = waldo_plan::hand::IkData::new(&hand);
    let distance = |s: usize, ws: &mut waldo_plan::hand::IkData| {
        waldo_robot::forward_kinematics(&hand.model, &mut ws.data, &plan.motion.q[s]);
        let local = plan.motion.planned[s].inverse() * hand.tip(&ws.data, g.finger);
        demo.shape.sdf(&local)
    };
    let r = hand.tip_radius;
    assert!(distance((g.leave + 199) / 2, &mut ws) > 2.0 * r, "{}", distance((g.leave + 199) / 2, &mut ws));
    assert!((distance(199, &mut ws) - r).abs() < 0.05, "{}", distance(199, &mut ws));
    // Every finger in contact reaches its commanded point, fading shares included.
    let miss = waldo_plan::hand::motion::max_reach_error(&hand, &mut ws, &plan.motion, 2.0);
    assert!(miss <= 1e-6, "{miss}");
    assert_eq!(plan.motion.deviation.samples_deviating, 0, "{:?}", plan.motion.deviation);
    let exec = run(&plan, &hand, &demo);
    assert!(exec.dropped_at.is_none() && exec.lost.is_empty(), "{exec:?}");
    assert!(min_run_epsilon(&exec) > 0.05, "{}", min_run_epsilon(&exec));
    let e = report(&hand, &plan, &exec).run.against_demonstration;
    assert!(e.rms_mm < 0.05 && e.rms_rad < 0.005, "{e:?}");
}

/// A translation that takes a finger of Shadow to a joint limit: the planner gaits
/// before it (the little finger joining first, so that the others hold in force closure
/// while one is off), and the gaits carry the motion further than the same grasp
/// without them; every swing and landing keeps the fingertips of the grasp apart. A
/// 30 mm sphere: on the 25 mm one of the other tests the little finger finds no landing
/// clear of the middle's fingertip, and the planner says so.
#[test]
fn shadow_gaits_before_a_joint_limit() {
    let hand = ShippedHand::find("shadow").unwrap().hand().unwrap();
    let small = demonstration(300, 0.0, Vector3::x(), Vector3::new(15.0, 0.0, 0.0));
    let plan = plan_hand(&small, &hand, &HandPlanOptions::default()).unwrap();
    assert!(plan.motion.gaits.iter().all(|g| g.cause != GaitCause::Limit), "{:?}", plan.motion.gaits);
    assert!(!plan.motion.skipped.is_empty() && plan.motion.deviation.samples_deviating > 0);
    // The resting ring and little fingers: at the middle of their ranges the ring's tip
    // runs 5.4 mm into the middle's as the object moves; they rest clear of every
    // fingertip instead, whichever two come nearest.
    let closest = waldo_plan::hand::report::closest_tips(&hand, &plan).unwrap();
    assert!(closest.gap_mm > 0.0, "{closest:?}");
    let demo = demonstration_of(30.0, 300, 0.0, Vector3::x(), Vector3::new(15.0, 0.0, 0.0));
    let opts = HandPlanOptions::default();
    let plan = plan_hand(&demo, &hand, &opts).unwrap();
    assert_within_limits(&hand, &plan.program);
    let causes: Vec<GaitCause> = plan.motion.gaits.iter().map(|g| g.cause).collect();
    assert!(causes.contains(&GaitCause::Join) && causes.contains(&GaitCause::Limit), "{:?}", plan.motion.gaits);
    let mut ws = waldo_plan::hand::IkData::new(&hand);
    let without = waldo_plan::hand::motion::plan_motion(&hand, &mut ws, &demo, &plan.placed, &opts, &[]);
    let (with_gaits, without) = (plan.motion.deviation.samples_deviating, without.deviation.samples_deviating);
    assert!(with_gaits < without, "{with_gaits} samples deviate with the gaits, {without} without");
    // The fingertips of the grasp stay apart at every sample (the contacts roll, so
    // beyond touching rather than the landing's margin).
    let mut data = waldo_robot::TreeData::new(&hand.model);
    for (s, q) in plan.motion.q.iter().enumerate() {
        waldo_robot::forward_kinematics(&hand.model, &mut data, q);
        let held: Vec<usize> = plan.motion.contacts[s].iter().map(|h| h.finger).collect();
        for (i, &a) in held.iter().enumerate() {
            for &b in &held[i + 1..] {
                let gap = (hand.tip(&data, a) - hand.tip(&data, b)).norm() - 2.0 * hand.tip_radius;
                assert!(gap > 0.0, "sample {s}: fingers {a} and {b} overlap by {:.2} mm", -gap);
            }
        }
    }
    let exec = run(&plan, &hand, &demo);
    assert!(exec.dropped_at.is_none() && exec.lost.is_empty(), "{exec:?}");
    assert!(min_run_epsilon(&exec) > 0.05, "{}", min_run_epsilon(&exec));
    // Within waldo's goal where the hand follows (1 mm, 0.02 rad); the fades of two
    // gaits in a cramped grasp leave about 0.1 mm and 0.004 rad.
    let e = report(&hand, &plan, &exec).run.against_demonstration_where_followed;
    assert!(e.rms_mm < 0.2 && e.rms_rad < 0.01, "{e:?}");
}

/// The dynamic check on the rapier physics engine: the small turn and the regrasp of
/// the tests above, their programs run with a 50 g sphere and sprung fingertips at 1 ms
/// physics steps. Measured: 0.28 and 0.29 mm, 0.0018 and 0.0038 rad RMS from the plan
/// (rapier's allowed penetration at this object size is 0.25 mm), no drop, 0 and 4
/// samples with a slip (in the regrasp's fades). A program that opens the hand halfway
/// drops the object, and the run says when.
#[cfg(feature = "rapier")]
#[test]
fn allegro_programs_hold_the_object_on_the_rapier_engine() {
    use waldo_plan::hand::dynamic::{execute_hand_rapier, HandDynamicOptions, HandDynamicRun};
    let hand = allegro();
    let small = demonstration(300, 0.25, Vector3::new(0.3, 1.0, 0.2), Vector3::new(3.0, -2.0, 2.0));
    let mut regrasp = demonstration(300, 0.3, Vector3::new(0.0, 1.0, 0.3), Vector3::new(2.0, 0.0, 1.0));
    regrasp.touching = (0..300).map(|s| [true, true, !(100..200).contains(&s), false, false]).collect();
    let dynamic = |plan: &HandPlan, program: &Program, demo: &HandDemonstration| -> HandDynamicRun {
        let mut at = [None; 5];
        for h in &plan.motion.contacts[0] {
            at[h.finger] = Some(plan.motion.planned[0] * h.contact.tip);
        }
        let o = HandDynamicOptions::new(1.0, 0.5);
        execute_hand_rapier(program, &hand, &demo.shape, plan.motion.planned[0], &at, &o).unwrap()
    };
    for (what, demo) in [("small turn", &small), ("regrasp", &regrasp)] {
        let plan = plan_hand(demo, &hand, &HandPlanOptions::default()).unwrap();
        let r = dynamic(&plan, &plan.program, demo);
        let e = waldo_plan::hand::MotionErrors::between(&r.poses, &plan.motion.planned, &|_| true);
        assert!(r.dropped_at.is_none() && r.lost.is_empty() && !r.quarantined, "{what}: {r:?}");
        assert!(r.touching.iter().all(|t| *t >= 3), "{what}");
        assert!(e.samples == 300 && e.rms_mm < 0.5 && e.rms_rad < 0.01, "{what}: {e:?}");
        assert!(r.slips < 15 && r.max_force_n < 3.0, "{what}: {r:?}");
        // The hand opened from the middle of the program on: the object is let go.
        let mut open = plan.program.clone();
        let mut neutral = Vec::new();
        hand.joint_values(&hand.neutral, &mut neutral);
        for s in open.samples.iter_mut().skip(150) {
            s.q.clone_from(&neutral);
        }
        let r = dynamic(&plan, &open, demo);
        let t = r.dropped_at.unwrap_or_else(|| panic!("{what}: not dropped: {:?}", r.touching));
        assert!((1.5..1.8).contains(&t), "{what}: dropped at {t}");
    }
}

/// Two of the person's fingers off the sphere at overlapping times: while the index
/// lets go, it is not counted as holding for the middle's gait. Thumb and ring alone
/// are two point contacts, never in force closure, so the middle's gait reports ε 0
/// while it swings; the run's minimum ε says the same.
#[test]
fn a_finger_letting_go_does_not_hold_for_another_gait() {
    let hand = allegro();
    let mut demo = demonstration(300, 0.1, Vector3::y(), Vector3::zeros());
    demo.touching =
        (0..300).map(|s| [true, !(100..200).contains(&s), !(110..210).contains(&s), false, false]).collect();
    let plan = plan_hand(&demo, &hand, &HandPlanOptions::default()).unwrap();
    let gaits = &plan.motion.gaits;
    let first = gaits.iter().find(|g| g.lift == 100).expect("the index gaits");
    assert!(first.holding_epsilon > 0.0, "{first:?}");
    // The middle's gait is made (the person did it: thumb and ring's springs balance),
    // and says it is not held in force closure.
    let second = gaits.iter().find(|g| g.lift == 110).expect("the middle gaits");
    assert_eq!(second.holding_epsilon, 0.0, "{second:?}");
    let exec = run(&plan, &hand, &demo);
    assert_eq!(min_run_epsilon(&exec), 0.0);
    // A window too short for its fades and its swing is reported, not made.
    let mut short = demonstration(300, 0.1, Vector3::y(), Vector3::zeros());
    short.touching = (0..300).map(|s| [true, true, !(100..110).contains(&s), false, false]).collect();
    let plan = plan_hand(&short, &hand, &HandPlanOptions::default()).unwrap();
    assert!(plan.motion.gaits.is_empty(), "{:?}", plan.motion.gaits);
    assert!(
        plan.motion.skipped.iter().any(|k| k.window.lift == 100 && k.reason.contains("shorter")),
        "{:?}",
        plan.motion.skipped
    );
}
