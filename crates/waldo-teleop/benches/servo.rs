//! One servo tick squeezing the soft block (target ≤ 50 µs, docs/teleoperation.md): on
//! Dexter, and on the Ch. 3 robot (three joints a finger, its null-space posture).

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use nalgebra::Point2;
use waldo_teleop::robot::Robot;
use waldo_teleop::servo::{refresh_kinematics, servo_tick, ServoData, Setup};
use waldo_teleop::ObjectSpec;

fn tick(c: &mut Criterion) {
    let setup = Setup::dexter(Some(ObjectSpec::soft_block(75.0, 150.0)), 525.0, true);
    let open = [Point2::new(-47.5, 150.0), Point2::new(47.5, 150.0)];
    let squeeze = [Point2::new(-40.0, 150.0), Point2::new(40.0, 150.0)];
    let mut d = ServoData::new(&setup, &open, Point2::new(0.0, 150.0), 1).unwrap();
    for k in 0..500u64 {
        if k % 5 == 0 {
            refresh_kinematics(&setup, &mut d);
        }
        servo_tick(&setup, &mut d, &squeeze, k as f64 * 1e-3, 0.0);
    }
    let mut t = 0.5;
    c.bench_function("servo tick, soft block in contact", |b| {
        b.iter(|| {
            t += 1e-3;
            black_box(servo_tick(&setup, &mut d, black_box(&squeeze), t, 0.0))
        })
    });
    let setup = Setup::new(Robot::explorer(), Some(ObjectSpec::soft_block(60.0, 150.0)), 525.0, true);
    let open = [Point2::new(-40.0, 40.0), Point2::new(40.0, 40.0)];
    let squeeze = [Point2::new(-33.0, 40.0), Point2::new(33.0, 40.0)];
    let mut d = ServoData::new(&setup, &open, Point2::new(0.0, 40.0), 1).unwrap();
    for k in 0..500u64 {
        if k % 5 == 0 {
            refresh_kinematics(&setup, &mut d);
        }
        servo_tick(&setup, &mut d, &squeeze, k as f64 * 1e-3, 0.0);
    }
    c.bench_function("servo tick, three-joint robot, soft block in contact", |b| {
        b.iter(|| {
            t += 1e-3;
            black_box(servo_tick(&setup, &mut d, black_box(&squeeze), t, 0.0))
        })
    });
}

criterion_group!(benches, tick);
criterion_main!(benches);
