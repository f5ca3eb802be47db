//! The multi-fingered planner end to end on a synthetic demonstration: a 25 mm sphere
//! held by the thumb against the index and middle fingers, turned and moved a little.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use waldo_plan::hand::{execute_hand, plan_hand, HandDemonstration, HandExecuteOptions, HandPlanOptions, ShippedHand};
use waldo_scene::{compare, Shape, Sphere};

const R: f64 = 25.0;

/// A smooth motion of `n` samples at 100 Hz: up to `turn` rad about `axis` and `shift`
/// mm, the object starting at the origin of the human hand's frame.
fn demonstration(n: usize, turn: f64, axis: Vector3<f64>, shift: Vector3<f64>) -> HandDemonstration {
    let axis = nalgebra::Unit::new_normalize(axis);
    let t: Vec<f64> = (0..n).map(|i| i as f64 / 100.0).collect();
    let poses = (0..n)
        .map(|i| {
            let s = 0.5 - 0.5 * (std::f64::consts::PI * i as f64 / (n - 1) as f64).cos();
            Isometry3::from_parts(Translation3::from(shift * s), UnitQuaternion::from_axis_angle(&axis, turn * s))
        })
        .collect();
    let dir = |v: Vector3<f64>| Some(Point3::from(v.normalize() * R));
    HandDemonstration {
        t,
        poses,
        shape: Shape::Sphere(Sphere { radius: R }),
        friction: 1.0,
        stiffness: 0.5,
        human_contacts: [
            dir(Vector3::new(-1.0, 0.0, 0.0)),
            dir(Vector3::new(0.8, 0.4, 0.45)),
            dir(Vector3::new(0.8, -0.4, 0.45)),
            None,
            None,
        ],
    }
}

#[test]
fn allegro_carries_a_small_turn_of_a_sphere_within_its_limits() {
    let hand = ShippedHand::find("allegro").unwrap().hand().unwrap();
    let demo = demonstration(40, 0.15, Vector3::new(0.3, 1.0, 0.2), Vector3::new(3.0, -2.0, 2.0));
    let opts = HandPlanOptions::default();
    let plan = plan_hand(&demo, &hand, &opts).unwrap();
    eprintln!("choice {:?} eps {} carried {}", plan.choice, plan.placed.epsilon, plan.placed.carried);
    eprintln!("deviation {:?}", plan.motion.deviation);
    plan.program.validate_urdf(&hand.model, "test").unwrap();
    let exec = execute_hand(
        &plan.program,
        &hand,
        &demo.shape,
        plan.motion.planned[0],
        &HandExecuteOptions { friction: 1.0, stiffness: 0.5 },
    )
    .unwrap();
    let e = compare(&exec.poses, &plan.motion.wanted);
    eprintln!("exec {:?} min eps {} slides {} lost {:?}", e, exec.min_epsilon, exec.slides, exec.lost);
    assert!(exec.dropped_at.is_none());
}
