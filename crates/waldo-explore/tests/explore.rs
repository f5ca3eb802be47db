//! The object file, the outline, the simulated world and a whole run on a noiseless circle.

use std::path::Path;

use nalgebra::Point2;
use waldo_explore::world::{TipPose, World, WorldParams};
use waldo_explore::{explore, score, Mode, RunOptions, ShapeSpec};
use waldo_robot::RobotModel;

fn spec(text: &str) -> ShapeSpec {
    ShapeSpec::from_json_str(text, Path::new("shape.json")).unwrap()
}

fn error(text: &str) -> String {
    ShapeSpec::from_json_str(text, Path::new("shape.json")).unwrap_err().to_string()
}

#[test]
fn bad_object_files_name_the_file_and_the_field() {
    let cases = [
        (r#"{"format": "waldo-shape2d/2", "shape": "circle", "radius": 20}"#, "field `format`"),
        (r#"{"format": "waldo-shape2d/1", "shape": "blob", "radius": 20}"#, "field `shape`"),
        (r#"{"format": "waldo-shape2d/1", "shape": "circle", "radius": -3}"#, "field `radius`"),
        (r#"{"format": "waldo-shape2d/1", "shape": "circle"}"#, "field `radius`"),
        (r#"{"format": "waldo-shape2d/1", "shape": "ellipse", "semi_axes": [20, 1e9]}"#, "field `semi_axes[1]`"),
        (
            r#"{"format": "waldo-shape2d/1", "shape": "polygon", "vertices": [[0,0],[0,10],[10,0]]}"#,
            "field `vertices`: not convex and counter-clockwise",
        ),
        (
            r#"{"format": "waldo-shape2d/1", "shape": "polygon", "vertices": [[-5,-5],[5,-5],[5,5],[-5,5]], "corner_radius": 6}"#,
            "field `corner_radius`",
        ),
        (
            r#"{"format": "waldo-shape2d/1", "shape": "polygon", "vertices": [[10,10],[20,10],[20,20],[10,20]]}"#,
            "origin must lie inside",
        ),
        (
            r#"{"format": "waldo-shape2d/1", "shape": "circle", "radius": 20, "features": [{"kind": "ridge", "angle": 1, "height_mm": 0, "width_mm": 4}]}"#,
            "field `features[0].height_mm`",
        ),
        (r#"{"format": "waldo-shape2d/1", "shape": "circle", "radius": 20, "friction": -1}"#, "field `friction`"),
        (r#"{"format": "waldo-shape2d/1", "shape": "circle", "radius": 20, "mass_g": 0}"#, "field `mass_g`"),
        (r#"{"format": "waldo-shape2d/1", "shape": "circle", "radius": 20, "colour": 1}"#, "colour"),
        (r#"{"format": "waldo-shape2d/1", "shape": "circle", "#, "shape.json"),
    ];
    for (text, want) in cases {
        let e = error(text);
        assert!(e.starts_with("shape.json"), "{e}");
        assert!(e.contains(want), "{e} (wanted {want})");
        assert!(!e.contains('\n'), "{e}");
    }
}

#[test]
fn outlines_lie_where_the_file_puts_them() {
    let c = spec(r#"{"format": "waldo-shape2d/1", "shape": "circle", "radius": 20}"#).outline();
    assert!(c.points.iter().all(|p| (p.coords.norm() - 20.0).abs() < 1e-9));
    assert!((c.length - 2.0 * std::f64::consts::PI * 20.0).abs() < 0.01);
    let e = spec(r#"{"format": "waldo-shape2d/1", "shape": "ellipse", "semi_axes": [30, 10]}"#).outline();
    assert!(e.points.iter().all(|p| ((p.x / 30.0).powi(2) + (p.y / 10.0).powi(2) - 1.0).abs() < 1e-9));
    // A rounded square inside the square, touching the middle of every edge; its corners
    // are arcs of the corner radius.
    let s = spec(
        r#"{"format": "waldo-shape2d/1", "shape": "polygon", "vertices": [[-20,-15],[20,-15],[20,15],[-20,15]], "corner_radius": 3}"#,
    )
    .outline();
    assert!(s.points.iter().all(|p| p.x.abs() <= 20.0 + 1e-9 && p.y.abs() <= 15.0 + 1e-9));
    for q in [Point2::new(20.0, 0.0), Point2::new(0.0, 15.0), Point2::new(-20.0, 0.0), Point2::new(0.0, -15.0)] {
        assert!(s.nearest(&q).distance.abs() < 1e-6, "{q}");
    }
    let corner = s.nearest(&Point2::new(30.0, 25.0));
    assert!((corner.point - Point2::new(17.0 + 3.0 / 2f64.sqrt(), 12.0 + 3.0 / 2f64.sqrt())).norm() < 0.01);
    let perimeter = 2.0 * (34.0 + 24.0) + 2.0 * std::f64::consts::PI * 3.0;
    assert!((s.length - perimeter).abs() < 0.01, "{}", s.length);
    // Signed distances: outside positive, inside negative, normals outward.
    let n = s.nearest(&Point2::new(25.0, 1.0));
    assert!((n.distance - 5.0).abs() < 1e-9 && (n.normal.x - 1.0).abs() < 1e-9);
    assert!((s.nearest(&Point2::new(18.0, 0.0)).distance + 2.0).abs() < 1e-9);
}

#[test]
fn a_ridge_is_a_raised_cosine_at_its_angle() {
    let sp = spec(
        r#"{"format": "waldo-shape2d/1", "shape": "circle", "radius": 20, "features": [{"kind": "ridge", "angle": 1.2, "height_mm": 1.5, "width_mm": 4.0}]}"#,
    );
    let o = sp.outline();
    let crest = sp.ridge_points()[0];
    assert!((crest.coords.norm() - 21.5).abs() < 1e-3 && (crest.y.atan2(crest.x) - 1.2).abs() < 1e-3);
    assert!((o.bounding_radius() - 21.5).abs() < 1e-3);
    // 2 mm along the outline from the crest the bump has ended; 1 mm along, half height.
    for (ds, h) in [(1.0, 0.75), (2.0, 0.0), (3.0, 0.0)] {
        let a = 1.2 + ds / 20.0;
        let p = o.points.iter().min_by(|p, q| {
            let d = |x: &Point2<f64>| (x.y.atan2(x.x) - a).abs();
            d(p).total_cmp(&d(q))
        });
        assert!((p.unwrap().coords.norm() - 20.0 - h).abs() < 0.05, "{ds}");
    }
}

#[test]
fn an_object_left_alone_rests_on_the_palm() {
    let sp = spec(
        r#"{"format": "waldo-shape2d/1", "shape": "polygon", "vertices": [[-20,-15],[20,-15],[20,15],[-20,15]], "corner_radius": 3}"#,
    );
    let away = [
        TipPose { centre: Point2::new(-80.0, 100.0), phi: 0.0 },
        TipPose { centre: Point2::new(80.0, 100.0), phi: 0.0 },
    ];
    let mut w = World::new(sp.outline(), 1.0, 50.0, WorldParams::default(), away, [8.0, 8.0]);
    let start = w.pose;
    for _ in 0..100 {
        w.step(away);
    }
    // It sinks into the rubber palm until the palm carries its weight, and no further.
    assert!((w.contacts[2].normal_force - 0.05 * 9.81).abs() < 1e-3, "{}", w.contacts[2].normal_force);
    assert!((w.pose.translation.vector - start.translation.vector).norm() < 0.1);
    assert!(w.pose.rotation.angle().abs() < 1e-6 && !w.fallen);
}

#[test]
fn a_noiseless_circle_is_traversed_and_its_ridge_found() {
    let sp = spec(
        r#"{"format": "waldo-shape2d/1", "shape": "circle", "radius": 20, "features": [{"kind": "ridge", "angle": 1.2, "height_mm": 1.5, "width_mm": 4.0}]}"#,
    );
    let r = explore(&sp, &RobotModel::explorer(), RunOptions { seed: 0, noise: false, mode: Mode::Thesis });
    assert!(r.circumnavigated, "{:?}", r.rows);
    assert!(!r.dropped);
    let (rms, found, false_ridges) = score(&sp, &r, 3.0);
    assert!(rms < 1.5, "outline RMS {rms} mm");
    assert_eq!((found, false_ridges), (1, 0), "{:?}", r.ridges);
    assert_eq!(r.rows.last().unwrap().event, waldo_explore::Event::Done);
    assert!(r.turned_rad < -1.0, "turned clockwise: {}", r.turned_rad);
    // One pose error a row; the first phase 1 (pure rolling assumed) leaves the estimate
    // within a millimetre and a degree of the truth on a noiseless circle.
    assert_eq!(r.pose_errors.len(), r.rows.len());
    assert!(r.pose_errors.iter().flatten().all(|v| v.is_finite()));
    let first = r.pose_errors[0];
    // The noiseless circle's outline truly covered, not only in the procedure's frame.
    let c = waldo_explore::true_coverage(&sp, &r, 2.0);
    assert!(c > 0.9, "true coverage {c}");
    // Half of it covers about half; all of it moved 8 mm off, only where the two circles cross.
    let mut half = r.clone();
    half.contour.retain(|p| p.y > 0.0);
    let h = waldo_explore::true_coverage(&sp, &half, 2.0);
    assert!((h - 0.5).abs() < 0.1, "half: {h}");
    let mut off = r.clone();
    off.contour.iter_mut().for_each(|p| p.x += 8.0);
    assert!(waldo_explore::true_coverage(&sp, &off, 2.0) < 0.3);
    assert!(first[0].hypot(first[1]) < 1.0 && first[2].abs() < 1f64.to_radians(), "{first:?}");
    // Repeatable.
    let again = explore(&sp, &RobotModel::explorer(), RunOptions { seed: 0, noise: false, mode: Mode::Thesis });
    assert_eq!(again, r);
}

#[test]
fn waldos_procedure_grasps_the_soft_square_afresh_where_the_thesis_stops() {
    // The thesis's cycle runs out of stable grasps on the noiseless soft square and ends;
    // waldo's lets go, grasps it afresh for a phase 1, goes on and measures more of it.
    let square = spec(
        r#"{"format": "waldo-shape2d/1", "shape": "polygon", "vertices": [[-17,-17],[17,-17],[17,17],[-17,17]], "corner_radius": 4.0}"#,
    );
    let run = |mode| explore(&square, &RobotModel::explorer(), RunOptions { seed: 0, noise: false, mode });
    let (thesis, waldo) = (run(Mode::Thesis), run(Mode::Recovering));
    assert!(!thesis.circumnavigated && thesis.recoveries == 0, "{:?}", thesis.rows);
    assert_eq!(thesis.rows.last().unwrap().event, waldo_explore::Event::Unstable);
    assert!(!waldo.dropped && waldo.recoveries > 0, "{:?}", waldo.rows);
    assert!(waldo.rows.iter().any(|row| row.event == waldo_explore::Event::Recovered && row.phase == 1));
    let cover = |r| waldo_explore::true_coverage(&square, r, 2.0);
    assert!(cover(&waldo) > cover(&thesis), "{} against {}", cover(&waldo), cover(&thesis));
}

/// A procedure that has measured `outline` (object frame) all round, its object estimated
/// at `origin`, and the readings of a fresh grasp of that outline at `truth`: each tip 2 N
/// into it from either side at the height of its origin, where it is `half_width` wide.
fn fresh_grasp(
    outline: &waldo_explore::shape::Outline,
    half_width: f64,
    origin: Point2<f64>,
    truth: nalgebra::Isometry2<f64>,
) -> (waldo_explore::phases::Procedure, waldo_explore::sensors::Readings) {
    use nalgebra::Vector2;
    let mut proc = waldo_explore::phases::Procedure::new(Mode::Recovering, RobotModel::explorer(), origin, 30.0, 0.0);
    for p in outline.points.iter().step_by(5) {
        let n = outline.nearest(p).normal;
        let a = n.y.atan2(n.x);
        proc.touches.push(waldo_explore::estimate::Touch { point: *p, normal_angle: a, pass: 0, centre: *p });
    }
    // Each tip's centre 6 mm (its 8 mm radius less 2 mm pressed in) off the true outline,
    // `half_width` either side of its origin.
    let tip = |dir: f64| TipPose {
        centre: truth * Point2::new(0.0, 0.0) + Vector2::new(dir * (half_width + 6.0), 0.0),
        phi: 0.0,
    };
    let r = waldo_explore::sensors::Readings {
        tips: [tip(-1.0), tip(1.0)],
        force: [Vector2::new(-2.0, 0.0), Vector2::new(2.0, 0.0)],
    };
    (proc, r)
}

#[test]
fn a_fresh_grasp_finds_how_far_the_object_rolled_or_slid_on_the_palm() {
    use nalgebra::{Isometry2, Vector2};
    // A 20 mm circle let go rolls on the palm: turned by 0.25 rad, it moved 5 mm the other
    // way. Its outline alone cannot tell the turning; the rolling ties it to the move.
    let circle = spec(r#"{"format": "waldo-shape2d/1", "shape": "circle", "radius": 20}"#).outline();
    let origin = Point2::new(0.0, 20.0);
    let truth = Isometry2::new(Vector2::new(-5.0, 20.0), 0.25);
    let (mut proc, r) = fresh_grasp(&circle, 20.0, origin, truth);
    assert!(proc.relocate_on_grasp(&r));
    // (Tips beside it see its height only roughly.)
    let d = proc.pose.translation.vector - truth.translation.vector;
    assert!(d.x.abs() < 0.05 && d.y.abs() < 0.2, "{}", proc.pose);
    assert!((proc.pose.rotation.angle() - 0.25).abs() < 0.003, "{}", proc.pose.rotation.angle());
    assert!((proc.turned - 0.25).abs() < 0.003);
    // A square pushed 3 mm along the palm slides without turning: rolled, its sides would
    // tilt away from the tips.
    let square = spec(
        r#"{"format": "waldo-shape2d/1", "shape": "polygon", "vertices": [[-17,-17],[17,-17],[17,17],[-17,17]], "corner_radius": 4.0}"#,
    )
    .outline();
    let origin = Point2::new(0.0, 17.0);
    let truth = Isometry2::new(Vector2::new(3.0, 17.0), 0.0);
    let (mut proc, r) = fresh_grasp(&square, 17.0, origin, truth);
    assert!(proc.relocate_on_grasp(&r));
    let d = proc.pose.translation.vector - truth.translation.vector;
    assert!(d.x.abs() < 0.05 && d.y.abs() < 0.2, "{} {}", proc.pose, proc.pose.rotation.angle());
    assert!(proc.pose.rotation.angle().abs() < 1e-9);
    // Tips that fit no shift of the outline leave the estimate as it was.
    let (mut proc, mut r) = fresh_grasp(&square, 17.0, origin, truth);
    r.tips[1].centre.x += 9.0;
    assert!(!proc.relocate_on_grasp(&r));
    assert_eq!(proc.pose.translation.vector, origin.coords);
}

/// The simulated world seen through the sensors, as a run drives it.
struct Bench {
    world: World,
    sensors: waldo_explore::sensors::Sensors,
}

impl waldo_explore::phases::Plant for Bench {
    fn step(&mut self, cmd: [TipPose; 2]) -> waldo_explore::sensors::Readings {
        let actual = self.sensors.actuate(cmd);
        self.world.step(actual);
        self.sensors.read(&self.world)
    }
}

#[test]
fn letting_go_after_a_turn_leaves_the_object_where_it_was_set() {
    // A phase 1 turns the thin rectangle a little and sets it down; the fingers then let go.
    // They ease off slowly with their orientation held: the object only tips back by the
    // little it was turned. (Turning the tips while still pressing rolled it 32 mm along
    // the palm in this run, with noise and seed 1.)
    let sp = spec(
        r#"{"format": "waldo-shape2d/1", "shape": "polygon", "vertices": [[-28,-6],[28,-6],[28,6],[-28,6]], "corner_radius": 2.0}"#,
    );
    let robot = RobotModel::explorer();
    let palm = robot.palm.unwrap();
    let params = WorldParams {
        palm_y: 0.5 * (palm.from.y + palm.to.y),
        palm_x: [palm.from.x.min(palm.to.x), palm.from.x.max(palm.to.x)],
        ..WorldParams::default()
    };
    let far = |i: usize| {
        let (centre, phi) = robot.fingers[i].tip(&robot.fingers[i].mid_range());
        TipPose { centre, phi }
    };
    let radius = [robot.fingers[0].tip_radius, robot.fingers[1].tip_radius];
    let world = World::new(sp.outline(), 1.0, 50.0, params, [far(0), far(1)], radius);
    let origin = Point2::from(world.pose.translation.vector);
    let bound = (sp.outline().bounding_radius() * 1.05).ceil();
    let mut plant = Bench { world, sensors: waldo_explore::sensors::Sensors::new(1, true) };
    let mut proc = waldo_explore::phases::Procedure::new(Mode::Recovering, robot.clone(), origin, bound, params.palm_y);
    let mut now = 0.0;
    use waldo_explore::phases::Plant;
    plant.step([far(0), far(1)]);
    let r = proc.approach(&mut plant, &mut now).expect("grasped");
    let (_, r) = proc.phase1(&mut plant, r, &mut now);
    let set = plant.world.pose;
    assert!(set.rotation.angle() < -1f64.to_radians(), "turned: {}", set.rotation.angle());
    proc.release(&mut plant, r, &mut now);
    let after = plant.world.pose;
    let moved = (after.translation.vector - set.translation.vector).norm();
    let turned = (after.rotation.angle() - set.rotation.angle()).abs();
    assert!(moved < 1.5 && turned <= set.rotation.angle().abs() + 0.01, "moved {moved} mm, turned {turned} rad");
    assert!(!plant.world.fallen);
}

/// A watched run (`explore_with`) is the same run, step for step: its report equals the
/// unwatched one's bit for bit, with the sensors' noise and the regrasps on; and what the
/// watcher is shown adds up to the report.
#[test]
fn watching_a_run_changes_nothing_and_shows_every_step() {
    let circle = spec(
        r#"{"format": "waldo-shape2d/1", "shape": "circle", "radius": 14, "features": [{"kind": "ridge", "angle": -1.0, "height_mm": 1.0, "width_mm": 4.0}]}"#,
    );
    let robot = RobotModel::explorer();
    let opts = RunOptions { seed: 2, noise: true, mode: Mode::Recovering };
    let plain = explore(&circle, &robot, opts);
    let (mut views, mut last_t, mut last_len) = (0usize, -1.0, 0usize);
    let mut stages = Vec::new();
    // How far the estimate turned during phase 1 steps (the rolling plan, step by step).
    let mut phase1_turn: Option<(f64, f64)> = None;
    let mut end = None;
    let watched = waldo_explore::explore_with(&circle, &robot, opts, &mut |v| {
        views += 1;
        assert!(v.t >= last_t, "time goes on: {} after {last_t}", v.t);
        assert!(v.contour.len() >= last_len, "the measured outline only grows");
        last_t = v.t;
        last_len = v.contour.len();
        assert_eq!(v.outline.len(), circle.outline().points.len());
        assert!(v.tips.iter().all(|t| t.centre.x.is_finite() && t.centre.y.is_finite()));
        if stages.last() != Some(&v.stage) {
            stages.push(v.stage);
        }
        if v.stage == waldo_explore::Stage::Phase(1) {
            let a = v.estimate.rotation.angle();
            phase1_turn = Some(phase1_turn.map_or((a, a), |(lo, hi)| (lo.min(a), hi.max(a))));
        }
        if v.stage == waldo_explore::Stage::Ended {
            end = Some((v.contour.to_vec(), v.rows.to_vec(), v.estimate));
        }
    });
    assert_eq!(watched, plain, "the watcher changed the run");
    // One view per control step (10 ms) and one for the end.
    assert!(views as f64 >= plain.seconds / 0.01, "{views} views of {} s", plain.seconds);
    assert_eq!(stages.first(), Some(&waldo_explore::Stage::Grasp));
    assert_eq!(stages.last(), Some(&waldo_explore::Stage::Ended));
    for phase in 1..=3u8 {
        let seen = stages.contains(&waldo_explore::Stage::Phase(phase));
        let ran = phase == 1 || plain.rows.iter().any(|r| r.phase == phase);
        assert_eq!(seen, ran, "phase {phase}: {stages:?}");
    }
    // The estimate turns during phase 1, not only between phases.
    let (lo, hi) = phase1_turn.unwrap();
    assert!(hi - lo > 5f64.to_radians(), "phase 1 turned the estimate by {} rad", hi - lo);
    let (contour, rows, _) = end.expect("a view of the end");
    assert_eq!(contour, plain.contour);
    assert_eq!(rows, plain.rows);
}
