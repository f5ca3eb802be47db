//! The first planner on Dexter: a demonstration inside the workspace is reproduced; one
//! that leaves it is followed as well as the priority weights say, and reported.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use waldo_plan::{execute, plan, planar_errors, Demonstration, PlanOptions, Pose2, Priority, Program};
use waldo_robot::RobotModel;

/// A Sec. 6.4.2-style demonstration: a 50 mm sphere in thumb, index and middle, rotated
/// about the palm normal y and translated in x and z (the palm plane).
fn sphere_demo(rot_amp: f64, trans_amp: f64, seconds: f64) -> Demonstration {
    let n = (seconds * 100.0) as usize;
    let start = Vector3::new(60.0, 45.0, -10.0);
    let mut t = Vec::new();
    let mut poses = Vec::new();
    let mut contacts = Vec::new();
    for i in 0..n {
        let s = i as f64 / 100.0;
        let w = 2.0 * std::f64::consts::PI / seconds;
        let rot = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), rot_amp * (w * s).sin());
        let p = start + Vector3::new(trans_amp * (2.0 * w * s).sin(), 0.0, trans_amp * 0.7 * (w * s).sin());
        t.push(s);
        poses.push(Isometry3::from_parts(Translation3::from(p), rot));
        contacts.push([true, true, true, false, false]);
    }
    // Thumb on the +z side, index and middle opposite.
    Demonstration { t, poses, contacts, radius: 25.0, grasp_axis: Vector3::new(0.2, 0.0, -1.0) }
}

fn start_of(p: &waldo_plan::Plan) -> Pose2 {
    p.planned[0]
}

#[test]
fn a_demonstration_inside_the_workspace_is_reproduced() {
    let robot = RobotModel::dexter();
    let demo = sphere_demo(0.25, 8.0, 10.0);
    let plan = plan(&demo, &robot, &PlanOptions::default()).unwrap();
    // The plane normal is the palm normal, up to sign.
    assert!(plan.mapping.normal.y.abs() > 0.999, "{:?}", plan.mapping.normal);
    assert!(plan.mapping.out_of_plane_rms_mm < 1e-9);
    assert_eq!(plan.deviation.frames_deviating, 0, "{:?}", plan.deviation);
    // The program is valid for the robot (limits, time order).
    plan.program.validate(&robot, "plan").unwrap();
    // Running it moves the object as demonstrated.
    let run = execute(&plan.program, &robot, demo.radius, start_of(&plan)).unwrap();
    assert!(run.dropped_at.is_none());
    let r = planar_errors(&run.poses, &plan.demo);
    assert!(r.max_mm < 1.0 && r.max_rad < 0.02, "{r:?}");
    // The rotation is really there: the demonstration turns by ±0.25 rad.
    let max_theta = plan.demo.iter().map(|p| p.theta.abs()).fold(0.0, f64::max);
    assert!(max_theta > 0.24);
}

#[test]
fn priority_weights_choose_which_axes_are_kept() {
    let robot = RobotModel::dexter();
    // Far more rotation than the fingers can roll through, with a translation.
    let demo = sphere_demo(1.4, 15.0, 4.0);
    let keep_rot =
        plan(&demo, &robot, &PlanOptions { priority: Priority { x: 1.0, y: 1.0, rot: 100.0 }, ..Default::default() })
            .unwrap();
    let keep_pos =
        plan(&demo, &robot, &PlanOptions { priority: Priority { x: 100.0, y: 100.0, rot: 1.0 }, ..Default::default() })
            .unwrap();
    for p in [&keep_rot, &keep_pos] {
        assert!(p.deviation.frames_deviating > 0, "the demonstration must leave the workspace");
        p.program.validate(&robot, "plan").unwrap();
    }
    let (a, b) = (keep_rot.deviation, keep_pos.deviation);
    let pos = |d: &waldo_plan::Deviation| (d.rms_x_mm.powi(2) + d.rms_y_mm.powi(2)).sqrt();
    assert!(a.rms_rot_rad < b.rms_rot_rad, "rotation kept better when it weighs more: {a:?} vs {b:?}");
    assert!(pos(&b) < pos(&a), "position kept better when it weighs more: {a:?} vs {b:?}");
    // Each plan still runs without dropping the object.
    for p in [&keep_rot, &keep_pos] {
        let run = execute(&p.program, &robot, demo.radius, p.planned[0]).unwrap();
        assert!(run.dropped_at.is_none());
        let r = planar_errors(&run.poses, &p.planned);
        assert!(r.max_mm < 1.0 && r.max_rad < 0.02, "the robot does what was planned: {r:?}");
    }
}

#[test]
fn releasing_the_fingers_is_an_event_and_opening_drops_the_object() {
    let robot = RobotModel::dexter();
    let mut demo = sphere_demo(0.1, 3.0, 2.0);
    for c in demo.contacts.iter_mut().skip(150) {
        c[1] = false;
        c[2] = false;
    }
    let p = plan(&demo, &robot, &PlanOptions::default()).unwrap();
    let rel: Vec<_> = p.program.events.iter().filter(|e| e.kind == waldo_plan::EventKind::Release).collect();
    assert_eq!(rel.len(), 1);
    assert_eq!(rel[0].finger, "right");
    assert!((rel[0].t - 1.5).abs() < 1e-9);
    // A program whose fingers open wide drops the object, and the run says when.
    let mut prog: Program = p.program.clone();
    let f = &robot.fingers[1];
    for s in prog.samples.iter_mut().skip(100) {
        s.q[2] = f.joints[0].max;
        s.q[3] = f.joints[1].min;
    }
    let run = execute(&prog, &robot, demo.radius, p.planned[0]).unwrap();
    assert!((run.dropped_at.unwrap() - 1.0).abs() < 1e-9, "{:?}", run.dropped_at);
}

#[test]
fn the_run_is_the_trackers_object_model_and_notices_slides() {
    let robot = RobotModel::dexter();
    let demo = sphere_demo(0.25, 8.0, 10.0);
    let p = plan(&demo, &robot, &PlanOptions::default()).unwrap();
    // Rubber pads: the fingers roll, nothing slides, the object stays in the plane and
    // the grip force is the impedance times the squeeze, inside Dexter's 5 N.
    let run = execute(&p.program, &robot, demo.radius, p.planned[0]).unwrap();
    assert_eq!(run.slides, 0);
    assert!(
        run.max_out_of_plane_mm < 1e-9 && run.max_tilt_rad < 1e-9,
        "{} mm, {} rad",
        run.max_out_of_plane_mm,
        run.max_tilt_rad
    );
    let k = waldo_plan::ExecuteOptions::default().stiffness;
    assert!(
        (run.max_force_n - k * p.program.squeeze_mm).abs() < 0.05 * k * p.program.squeeze_mm,
        "{}",
        run.max_force_n
    );
    assert!(run.max_force_n <= robot.force_max_n);
    // Nearly frictionless pads: the contacts leave the friction cone once the rolling
    // turns them off the line through the centre, and the run says so.
    let slippery = waldo_plan::ExecuteOptions { friction: 0.005, ..Default::default() };
    let run = waldo_plan::execute_with(&p.program, &robot, demo.radius, p.planned[0], &slippery).unwrap();
    assert!(run.slides > 0, "no slide with μ = 0.005 (dropped at {:?})", run.dropped_at);
    assert!(run.first_slide_t.unwrap() > 0.0);
    // A hand the run cannot model is refused in one line.
    let err = execute(&p.program, &RobotModel::explorer(), demo.radius, p.planned[0]).unwrap_err();
    assert!(err.to_string().contains("two joints"), "{err}");
}
