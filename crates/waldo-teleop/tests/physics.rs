//! The physics invariants of the robot side, from the servo's own rows: the impedance
//! law in contact, three springs in series, passivity of the damped law, the cable's
//! bounds and lag, nothing rendered with the feedback off.

use nalgebra::Point2;
use proptest::prelude::*;
use waldo_teleop::cybergrasp::{CableModel, CableState, MAX_TENSION_N};
use waldo_teleop::impedance::{torque, Posture};
use waldo_teleop::log::LogRow;
use waldo_teleop::mapping::Command;
use waldo_teleop::robot::{kinetic_energy, tip, Robot};
use waldo_teleop::servo::{refresh_kinematics, servo_tick, ServoData, Setup};
use waldo_teleop::ObjectSpec;

const Y: f64 = 150.0;

fn cmd(surface_gap: f64) -> Command {
    let r = 10.0;
    [Point2::new(-surface_gap / 2.0 - r, Y), Point2::new(surface_gap / 2.0 + r, Y)]
}

/// Run the servo toward `target` from an open start for `ticks`; the rows.
fn hold(setup: &Setup, target: &Command, ticks: u64) -> Vec<LogRow> {
    hold_from(setup, &cmd(100.0), Y, target, ticks).0
}

/// Run the servo toward `target` from rest at `start` (the object on the line at
/// height `y`) for `ticks`; the rows and the servo's state.
fn hold_from<const N: usize>(
    setup: &Setup<N>,
    start: &Command,
    y: f64,
    target: &Command,
    ticks: u64,
) -> (Vec<LogRow>, ServoData<N>) {
    let mut d = ServoData::new(setup, start, Point2::new(0.0, y), 3).unwrap();
    let rows = (0..ticks)
        .map(|k| {
            if k % 5 == 0 {
                refresh_kinematics(setup, &mut d);
            }
            servo_tick(setup, &mut d, target, k as f64 * 1e-3, 0.0)
        })
        .collect();
    (rows, d)
}

/// The Ch. 3 robot's pinch line, and a command `surface_gap` apart for its 8 mm tips.
const EY: f64 = 40.0;
fn explorer_cmd(surface_gap: f64) -> Command {
    let r = 8.0;
    [Point2::new(-surface_gap / 2.0 - r, EY), Point2::new(surface_gap / 2.0 + r, EY)]
}

/// [`hold`] on the Ch. 3 robot (three joints a finger), from 80 mm open.
fn hold_explorer(setup: &Setup<3>, target: &Command, ticks: u64) -> (Vec<LogRow>, ServoData<3>) {
    hold_from(setup, &explorer_cmd(80.0), EY, target, ticks)
}

#[test]
fn on_the_three_joint_robot_the_sensed_force_is_the_impedance_law() {
    for k in [300.0, 525.0, 1000.0] {
        let setup = Setup::new(Robot::explorer(), Some(ObjectSpec::rigid_block(60.0)), k, true);
        let (rows, _) = hold_explorer(&setup, &explorer_cmd(45.0), 1500);
        assert_impedance_law(&rows, k);
    }
}

/// The third joint's posture acts in the null space of the tip: the free tips settle on
/// their commands (to the encoders' rounding) although the fingers had to leave their
/// start posture to get there, and the motion the tips do not see comes to rest.
#[test]
fn the_three_joint_posture_does_not_push_the_tip() {
    let mut setup = Setup::new(Robot::explorer(), None, 525.0, true);
    setup.robot.encoder_step = 1e-12;
    let target = [Point2::new(-30.0, 60.0), Point2::new(25.0, 25.0)];
    let (rows, d) = hold_explorer(&setup, &target, 3000);
    for i in 0..2 {
        let err = (tip(&setup.robot, i, &d.truth.q[i]) - target[i]).norm();
        assert!(err < 0.01, "finger {i}: the tip rests {err} mm from its command");
        assert!((d.truth.q[i] - d.rest[i]).norm() > 0.05, "finger {i} did not have to move");
        assert!(d.truth.qd[i].norm() < 1e-3, "finger {i} still moves: {}", d.truth.qd[i]);
    }
    assert!(rows.iter().all(|r| r.force.iter().all(|f| f.norm() < 0.5)), "nothing touched");
}

/// Over the last 300 rows, each fingertip's sensed force over its command's offset is
/// the stiffness `k` (N/m) within 3 %: the tip pushes the object away from itself (the
/// left tip toward +x), toward where it is commanded.
fn assert_impedance_law(rows: &[LogRow], k: f64) {
    for i in 0..2 {
        let f = mean_last(rows, 300, |r| r.force[i].x);
        let dx = mean_last(rows, 300, |r| r.cmd[i].x - r.pos[i].x);
        let ratio = f / dx * 1e3;
        assert!((ratio - k).abs() < 0.03 * k, "K = {k}: finger {i}: {f} N over {dx} mm = {ratio} N/m");
    }
}

/// Mean of the last `n` rows of `f`.
fn mean_last(rows: &[LogRow], n: usize, f: impl Fn(&LogRow) -> f64) -> f64 {
    rows[rows.len() - n..].iter().map(f).sum::<f64>() / n as f64
}

#[test]
fn in_contact_the_sensed_force_is_the_impedance_law() {
    for k in [300.0, 525.0, 1000.0] {
        let setup = Setup::dexter(Some(ObjectSpec::rigid_block(75.0)), k, true);
        let rows = hold(&setup, &cmd(55.0), 1500);
        assert_impedance_law(&rows, k);
    }
}

#[test]
fn squeezing_the_soft_block_is_three_springs_in_series() {
    let (k_robot, k_block, w) = (525.0, 150.0, 75.0);
    let setup = Setup::dexter(Some(ObjectSpec::soft_block(w, k_block)), k_robot, true);
    for gap in [65.0, 55.0, 45.0] {
        let rows = hold(&setup, &cmd(gap), 3000);
        let f = mean_last(&rows, 500, |r| -r.force[1].x);
        let series = 1.0 / (2.0 / k_robot + 1.0 / k_block);
        let want = series * (w - gap) * 1e-3;
        assert!((f - want).abs() < 0.03 * want, "gap {gap}: {f} N, three springs give {want} N");
        // Not the rigid block's two springs.
        assert!(f < 0.5 * k_robot / 2.0 * (w - gap) * 1e-3);
    }
}

#[test]
fn the_damped_law_is_passive_and_settles_without_ringing() {
    // The law itself, on exact encoders: their rounding is a small noise force of its own.
    let mut setup = Setup::dexter(None, 525.0, true);
    setup.robot.encoder_step = 1e-12;
    let target = cmd(60.0);
    let mut d = ServoData::new(&setup, &cmd(100.0), Point2::new(0.0, Y), 1).unwrap();
    let spring = |d: &ServoData| {
        (0..2).map(|i| (target[i] - tip(&setup.robot, i, &d.truth.q[i])).norm_squared()).sum::<f64>()
            * 0.5
            * setup.gains.stiffness
            * 1e-3
    };
    let e0 = kinetic_energy(&setup.robot, &d.truth) + spring(&d);
    let mut prev = e0;
    let mut overshoot: f64 = 0.0;
    for k in 0..1000 {
        if k % 5 == 0 {
            refresh_kinematics(&setup, &mut d);
        }
        servo_tick(&setup, &mut d, &target, k as f64 * 1e-3, 0.0);
        let e = kinetic_energy(&setup.robot, &d.truth) + spring(&d);
        assert!(e <= prev + 1e-9 * e0, "tick {k}: energy rose from {prev} to {e}");
        prev = e;
        // The right tip closes toward −x: passing its target is going below it.
        overshoot = overshoot.max(target[1].x - tip(&setup.robot, 1, &d.truth.q[1]).x);
    }
    assert!(prev < 1e-3 * e0, "{e0} J → {prev} J");
    // Critically damped: the tip closes without passing its target by more than the
    // encoders' resolution and the 200 Hz kinematics' lag allow.
    assert!(overshoot < 0.2, "passed the target by {overshoot} mm");
}

#[test]
fn with_feedback_off_nothing_is_rendered() {
    let setup = Setup::dexter(Some(ObjectSpec::rigid_block(75.0)), 525.0, false);
    let rows = hold(&setup, &cmd(55.0), 800);
    assert!(rows.iter().any(|r| r.force[0].norm() > 4.0));
    assert!(rows.iter().all(|r| r.render == [0.0, 0.0] && r.delivered == [0.0, 0.0]));
}

#[test]
fn delivered_tension_is_a_lagging_copy_of_the_render() {
    let setup = Setup::dexter(Some(ObjectSpec::rigid_block(75.0)), 525.0, true);
    let rows = hold(&setup, &cmd(60.0), 1500);
    // At the first render, nothing is delivered yet; later the delivered follows within
    // the capstan band.
    let first = rows.iter().position(|r| r.render[0] > 1.0).unwrap();
    assert!(rows[first].delivered[0] < 0.5 * rows[first].render[0]);
    let last = rows.last().unwrap();
    assert!(last.delivered[0] > 0.7 * last.render[0] && last.delivered[0] <= 1.3 * last.render[0]);
    assert!(rows.iter().all(|r| r.is_finite()));
}

proptest! {
    #[test]
    fn the_cable_is_unipolar_and_bounded(us in prop::collection::vec(-50.0f64..50.0, 1..400), flex in 0usize..3) {
        use waldo_teleop::cybergrasp::Sheath;
        let sheath = [Sheath::Unflexed, Sheath::SlightlyFlexed, Sheath::SeverelyFlexed][flex];
        let c = CableModel::with(20.0, 40.0, 0.15, sheath, 1.0, 1e-3);
        let mut s = CableState::default();
        for u in us {
            let r = c.render(&nalgebra::Vector2::new(u, 0.3 * u));
            prop_assert!((0.0..=MAX_TENSION_N).contains(&r));
            let d = c.step(&mut s, r);
            prop_assert!((0.0..=MAX_TENSION_N).contains(&d));
        }
    }

    #[test]
    fn the_impedance_torque_is_bounded_and_finite(dx in -500.0f64..500.0, dy in -500.0f64..500.0) {
        let setup = Setup::dexter(None, 525.0, true);
        let d = ServoData::new(&setup, &cmd(60.0), Point2::new(0.0, Y), 1).unwrap();
        let k = &d.kin[0];
        let c = Point2::new(d.x[0].x + dx, d.x[0].y + dy);
        let posture = Posture { rest: &d.rest[0], q: &d.q[0], qd: &d.qd[0] };
        let tau = torque(&setup.robot, &setup.gains, k, &c, &d.x[0], &nalgebra::Vector2::zeros(), posture);
        prop_assert!(tau.iter().all(|t| t.is_finite() && t.abs() <= setup.robot.dynamics.torque_max_nmm));
        // The Ch. 3 robot, its posture far from where the finger is.
        let setup = Setup::new(Robot::explorer(), None, 525.0, true);
        let d = ServoData::new(&setup, &explorer_cmd(60.0), Point2::new(0.0, EY), 1).unwrap();
        let rest = d.rest[1] + nalgebra::Vector3::new(dx, -dy, dx + dy) * 1e-2;
        let posture = Posture { rest: &rest, q: &d.q[1], qd: &d.qd[1] };
        let c = Point2::new(d.x[1].x + dx, d.x[1].y + dy);
        let tau = torque(&setup.robot, &setup.gains, &d.kin[1], &c, &d.x[1], &nalgebra::Vector2::zeros(), posture);
        prop_assert!(tau.iter().all(|t| t.is_finite() && t.abs() <= setup.robot.dynamics.torque_max_nmm));
    }
}
