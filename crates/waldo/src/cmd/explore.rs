//! `waldo explore`: the two-fingered hand of Ch. 3 explores a simulated planar object it
//! knows only approximately, and writes the outline, the ridges and the phases it went
//! through; with `--view` the run is shown live in the browser view, and with
//! `--session` written beside the outputs for `waldo view DIR`.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Args;
use serde_json::json;
use waldo_explore::{explore, explore_with, Event, Mode, Report, RunOptions, ShapeSpec, Stage, StepView};
use waldo_robot::RobotModel;

use crate::output::print_json;

#[derive(Args)]
pub struct ExploreArgs {
    /// The object (`waldo-shape2d/1` JSON).
    #[arg(long)]
    pub object: PathBuf,
    /// The hand: `explorer` (the shipped Ch. 3 hand) or a `waldo-robot/1` file of two
    /// three-joint fingers and a palm.
    #[arg(long, default_value = "explorer")]
    pub robot: String,
    /// Seed of the sensor noise and control error.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Add the sensors' noise and imperfect control.
    #[arg(long)]
    pub noise: bool,
    /// The thesis's procedure alone, without the slip and recovery states.
    #[arg(long)]
    pub thesis: bool,
    /// Folder for contour.csv, features.json and phases.csv.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// With --out: also write DIR/session.json, the run for `waldo view DIR` (the hand,
    /// the true object, the outline as measured in the procedure's estimated frame, the
    /// phases), 30 frames a simulated second.
    #[arg(long, requires = "out")]
    pub session: bool,
    /// Print one JSON document.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub view: crate::cmd::view::LiveViewArgs,
    /// With --view: simulated seconds shown per second (the run is paced to the wall
    /// clock; 1 is real time).
    #[arg(long, default_value_t = 1.0, value_name = "X", requires = "view", allow_negative_numbers = true)]
    pub view_speed: f64,
}

fn robot(name: &str) -> Result<RobotModel> {
    let m = match RobotModel::builtin(name) {
        Some(m) => m,
        None => RobotModel::read(std::path::Path::new(name))?,
    };
    let ok = m.fingers.len() == 2 && m.fingers.iter().all(|f| f.dof() == 3) && m.palm.is_some();
    if !ok {
        bail!("{name}: exploring needs two fingers of three joints each and a palm");
    }
    Ok(m)
}

fn finite(v: f64) -> f64 {
    if v.is_finite() {
        v
    } else {
        0.0
    }
}

/// `contour.csv`: `x,y`, mm, in the procedure's object frame.
pub fn contour_csv(r: &Report) -> String {
    let mut s = String::from("x,y\n");
    for p in r.contour.iter().filter(|p| p.x.is_finite() && p.y.is_finite()) {
        let _ = writeln!(s, "{:.3},{:.3}", p.x, p.y);
    }
    s
}

/// `features.json`: the ridges found.
pub fn features_json(r: &Report) -> serde_json::Value {
    let list: Vec<_> = r
        .ridges
        .iter()
        .filter(|p| p.x.is_finite() && p.y.is_finite())
        .map(|p| json!({"kind": "ridge", "position": [round3(p.x), round3(p.y)]}))
        .collect();
    serde_json::Value::Array(list)
}

fn round3(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}

/// `phases.csv`: `t,phase,event`.
pub fn phases_csv(r: &Report) -> String {
    let mut s = String::from("t,phase,event\n");
    for row in &r.rows {
        let _ = writeln!(s, "{:.3},{},{}", finite(row.t), row.phase, row.event.name());
    }
    s
}

pub fn run(a: ExploreArgs) -> Result<()> {
    if !(a.view_speed > 0.0 && a.view_speed <= 1000.0) {
        bail!("--view-speed must be in (0, 1000], got {}", a.view_speed);
    }
    let spec = ShapeSpec::read(&a.object)?;
    let hand = robot(&a.robot)?;
    // Staged before the run, so that a bad folder is refused before any work.
    let stage = match &a.out {
        Some(out) => Some(waldo_io::StagedDir::new(out)?),
        None => None,
    };
    let mode = if a.thesis { Mode::Thesis } else { Mode::Recovering };
    let opts = RunOptions { seed: a.seed, noise: a.noise, mode };
    let title = format!("waldo explore: {}", a.object.file_name().map(|n| n.to_string_lossy()).unwrap_or_default());
    let header = explore_header(&title, &hand, &spec);
    let mut live =
        if a.view.view { Some(LiveExplore::start(&a.view, header.clone(), &hand, a.view_speed)?) } else { None };
    let mut recorded = a.session.then(|| (ExploreFrames::new(&hand, 1.0 / VIEW_HZ), Vec::new()));
    let report = if live.is_some() || recorded.is_some() {
        explore_with(&spec, &hand, opts, &mut |v| {
            if let Some(l) = live.as_mut() {
                l.push(v);
            }
            if let Some((frames, list)) = recorded.as_mut() {
                list.extend(frames.next(v));
            }
        })
    } else {
        explore(&spec, &hand, opts)
    };
    // The ridges are found from the whole outline once the run is over: a last frame.
    if let Some(l) = live.as_mut() {
        l.view.live.extend(l.frames.found(&report));
    }
    if let Some((frames, list)) = recorded.as_mut() {
        list.extend(frames.found(&report));
    }
    if let (Some(stage), Some(out)) = (stage, &a.out) {
        let dir = stage.path().to_path_buf();
        let write = |name: &str, text: &str| -> Result<()> {
            waldo_io::write_atomic(&dir.join(name), text.as_bytes())?;
            Ok(())
        };
        write("contour.csv", &contour_csv(&report))?;
        write("features.json", &(serde_json::to_string_pretty(&features_json(&report))? + "\n"))?;
        write("phases.csv", &phases_csv(&report))?;
        if let Some((_, frames)) = recorded.take() {
            let session = waldo_view::Session { header: header.clone(), frames };
            session.write(&dir.join("session.json"))?;
        }
        stage.commit().with_context(|| format!("writing {}", out.display()))?;
    }
    if a.json {
        print_json(&json!({
            "circumnavigated": report.circumnavigated,
            "dropped": report.dropped,
            "phases": report.phases,
            "skips": report.skips,
            "slips": report.slips,
            "recoveries": report.recoveries,
            "turned_rad": (finite(report.turned_rad) * 1e6).round() / 1e6,
            "seconds": round3(finite(report.seconds)),
            "points": report.contour.iter().filter(|p| p.x.is_finite() && p.y.is_finite()).count(),
            "ridges": report.ridges.len(),
        }))?;
        if let Some(l) = live {
            l.finish_and_wait();
        }
        return Ok(());
    }
    outln!(
        "{}: {} outline points, {} ridge(s), {} phases ({} skipped), {} slip(s), {} recovered, turned {:.1}°, {:.1} s{}{}",
        a.object.display(),
        report.contour.len(),
        report.ridges.len(),
        report.phases,
        report.skips,
        report.slips,
        report.recoveries,
        finite(report.turned_rad).to_degrees(),
        finite(report.seconds),
        if report.circumnavigated { ", circumnavigated" } else { ", not circumnavigated" },
        if report.dropped { ", dropped" } else { "" },
    )?;
    if let Some(l) = live {
        l.finish_and_wait();
    }
    Ok(())
}

/// Frames a simulated second of the exploration's view.
const VIEW_HZ: f64 = 30.0;

/// Half the thickness the planar object is drawn with (mm).
const SLAB_MM: f64 = 6.0;

/// The view's header for an exploration: the hand's two fingers (round tips) and its palm,
/// the object's true outline (a slab in the fingers' plane).
fn explore_header(title: &str, robot: &RobotModel, spec: &ShapeSpec) -> waldo_view::Header {
    let outline = spec.outline();
    // Every 0.5 mm of the dense outline is plenty to draw.
    let step = ((0.5 / waldo_explore::shape::SPACING_MM).round() as usize).max(1);
    let points: Vec<f64> = outline
        .points
        .iter()
        .step_by(step)
        .filter(|p| p.x.is_finite() && p.y.is_finite())
        .flat_map(|p| [waldo_view::session::round2(p.x), waldo_view::session::round2(p.y)])
        .collect();
    waldo_view::Header {
        title: title.into(),
        sources: vec![
            "hand: the fingers where they are (truth), round tips; the palm below".into(),
            "object: the simulator's true outline at its true pose (for display only)".into(),
            "measured outline (green): the contacts the procedure measured, in its own estimate of the object's frame (its axes)".into(),
            "arrows: the force each fingertip sensor reads, on the object".into(),
        ],
        object: Some(waldo_view::ObjectShape::Outline { points, half_length: SLAB_MM }),
        force_unit: Some("N".into()),
        robot: Some(waldo_view::RobotInfo {
            name: robot.name.clone(),
            fingers: robot.fingers.iter().map(|f| f.name.clone()).collect(),
            tip_radius: robot.fingers.iter().map(|f| f.tip_radius).collect(),
            link_radius: 3.0,
            placement: waldo_view::default_placement(),
            object_radius: None,
            palm: robot.palm.map(|p| [p.from.x, p.from.y, p.to.x, p.to.y]),
        }),
        ..waldo_view::Header::default()
    }
}

/// A planar pose as the view's `[x, y, z, qw, qx, qy, qz]` (about z), or none when not
/// finite.
fn pose_2d(p: &nalgebra::Isometry2<f64>) -> Option<[f64; 7]> {
    let (x, y, a) = (p.translation.x, p.translation.y, p.rotation.angle());
    if !(x.is_finite() && y.is_finite() && a.is_finite()) {
        return None;
    }
    let iso = nalgebra::Isometry3::new(nalgebra::Vector3::new(x, y, 0.0), nalgebra::Vector3::z() * a);
    Some(waldo_view::pose7(&iso))
}

/// What the run is doing, for the page: the stage, the last transition, the counts.
fn explore_label(v: &StepView) -> String {
    let mut s = match v.stage {
        Stage::Grasp if v.rows.is_empty() => "grasping the object".to_string(),
        Stage::Grasp => "grasping the object afresh".to_string(),
        Stage::Phase(1) => "phase 1: turning the object between the fingers (pure rolling)".to_string(),
        Stage::Phase(2) => "phase 2: the left finger holds, the right one explores".to_string(),
        Stage::Phase(3) => "phase 3: the right finger holds, the left one explores".to_string(),
        Stage::Phase(p) => format!("phase {p}"),
        Stage::Retrace(p) => format!("phase {p}: slip; tracing back to find the object again"),
        Stage::Release => "letting go, for a fresh grasp".to_string(),
        Stage::Ended => match v.rows.last().map(|r| r.event) {
            Some(Event::Done) => "done: the outline is traversed".to_string(),
            Some(Event::Dropped) => "ended: the object was dropped".to_string(),
            _ => "ended: no stable grasp".to_string(),
        },
    };
    if let Some(r) = v.rows.last() {
        let _ = write!(s, " · last event {} at {:.2} s (phase {})", r.event.name(), finite(r.t), r.phase);
    }
    let count = |e: Event| v.rows.iter().filter(|r| r.event == e).count();
    let _ = write!(
        s,
        " · skips {}, slips {}, recovered {}, {} points measured",
        count(Event::Skip),
        count(Event::Slip),
        count(Event::Recovered),
        v.contour.len()
    );
    s
}

/// Turns a run's steps into view frames, one each `every` simulated seconds (and the
/// last): the fingers by inverse kinematics from the tips' true poses, the true and the
/// estimated object, the outline points measured since the last frame, the sensed forces.
struct ExploreFrames {
    robot: RobotModel,
    every: f64,
    next_t: f64,
    sent: usize,
    q: [Vec<f64>; 2],
    points: Vec<nalgebra::Point2<f64>>,
    last: Option<waldo_view::Frame>,
}

impl ExploreFrames {
    fn new(robot: &RobotModel, every: f64) -> Self {
        ExploreFrames {
            robot: robot.clone(),
            every,
            next_t: 0.0,
            sent: 0,
            q: [robot.fingers[0].mid_range(), robot.fingers[1].mid_range()],
            points: Vec::new(),
            last: None,
        }
    }

    /// The last frame again with the ridges the run found (none without a last frame).
    fn found(&mut self, report: &Report) -> Option<waldo_view::Frame> {
        let mut f = self.last.take()?;
        f.measured.clear();
        f.measured_keep = None;
        f.features = report
            .ridges
            .iter()
            .filter(|p| p.x.is_finite() && p.y.is_finite())
            .flat_map(|p| [waldo_view::session::round2(p.x), waldo_view::session::round2(p.y)])
            .collect();
        let n = f.features.len() / 2;
        if let Some(l) = f.label.as_mut() {
            let _ = write!(l, " · {n} ridge{} found", if n == 1 { "" } else { "s" });
        }
        Some(f)
    }

    /// The frame of this step, if one is due.
    fn next(&mut self, v: &StepView) -> Option<waldo_view::Frame> {
        if v.t + 1e-9 < self.next_t && v.stage != Stage::Ended {
            return None;
        }
        // On a fixed schedule, catching up after a gap.
        let next = self.next_t + self.every;
        self.next_t = if next < v.t { v.t + self.every } else { next };
        Some(self.frame(v))
    }

    fn frame(&mut self, v: &StepView) -> waldo_view::Frame {
        use nalgebra::Point3;
        let mut f = waldo_view::Frame::new(v.t);
        for (i, finger) in self.robot.fingers.iter().enumerate().take(2) {
            let tip = v.tips[i];
            let prev = self.q[i].clone();
            // The tip's pose; its position alone when the orientation is just out of the
            // joints' ranges (a joint at its limit).
            if finger.ik_pose(tip.centre, tip.phi, &prev, &mut self.q[i]).is_ok()
                || finger.ik(tip.centre, &prev, &mut self.q[i]).is_ok()
            {
                finger.points(&self.q[i], &mut self.points);
                f.add_robot_chain(self.points.iter().map(|p| Point3::new(p.x, p.y, 0.0)));
            } else {
                self.q[i] = prev;
                f.add_robot_chain([Point3::new(tip.centre.x, tip.centre.y, 0.0)]);
            }
            // The sensed force, on the object, at the contact: the tip's radius from its
            // centre, against the force on the tip.
            let on_tip = v.readings.force[i];
            if let Some(dir) = on_tip.try_normalize(1e-9).filter(|_| on_tip.norm() > 0.05) {
                let p = tip.centre - dir * v.tip_radius[i];
                f.robot_contacts.push(waldo_view::Contact {
                    finger: finger.name.clone(),
                    point: [p.x, p.y, 0.0].map(waldo_view::session::round2),
                    force: Some([-on_tip.x, -on_tip.y, 0.0].map(waldo_view::session::round2)),
                });
            }
        }
        f.robot.retain(|l| l.iter().all(|x| x.is_finite()));
        f.robot_contacts.retain(|c| c.point.iter().chain(c.force.iter().flatten()).all(|x| x.is_finite()));
        f.robot_object = pose_2d(&v.object_pose);
        f.robot_estimate = pose_2d(&v.estimate);
        if v.contour.len() < self.sent {
            f.measured_keep = Some(0);
            self.sent = 0;
        }
        f.measured = v.contour[self.sent..]
            .iter()
            .filter(|p| p.x.is_finite() && p.y.is_finite())
            .flat_map(|p| [waldo_view::session::round2(p.x), waldo_view::session::round2(p.y)])
            .collect();
        self.sent = v.contour.len();
        f.label = Some(explore_label(v));
        self.last = Some(f.clone());
        f
    }
}

/// The live view of an exploration (`waldo explore --view`), paced to the wall clock at
/// `speed` simulated seconds a second, 30 frames a second.
struct LiveExplore {
    view: crate::cmd::view::LiveView,
    frames: ExploreFrames,
    speed: f64,
    start: std::time::Instant,
}

impl LiveExplore {
    fn start(
        args: &crate::cmd::view::LiveViewArgs,
        header: waldo_view::Header,
        robot: &RobotModel,
        speed: f64,
    ) -> Result<Self> {
        Ok(LiveExplore {
            view: crate::cmd::view::LiveView::start(args, header)?,
            frames: ExploreFrames::new(robot, speed / VIEW_HZ),
            speed,
            start: std::time::Instant::now(),
        })
    }

    fn push(&mut self, v: &StepView) {
        let Some(frame) = self.frames.next(v) else { return };
        self.view.live.push(frame);
        let due = std::time::Duration::from_secs_f64((v.t / self.speed).max(0.0));
        if let Some(wait) = due.checked_sub(self.start.elapsed()) {
            std::thread::sleep(wait.min(std::time::Duration::from_millis(200)));
        }
    }

    /// The run is over: keep serving until the user stops the program.
    fn finish_and_wait(self) {
        self.view.finish_and_wait();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::{Read, Write};

    fn circle() -> ShapeSpec {
        ShapeSpec::from_json_str(
            r#"{"format": "waldo-shape2d/1", "shape": "circle", "radius": 20,
                "features": [{"kind": "ridge", "angle": 1.2, "height_mm": 1.5, "width_mm": 4.0}]}"#,
            std::path::Path::new("circle.json"),
        )
        .unwrap()
    }

    /// The measured outline at every frame, from the frames' additions.
    fn measured(frames: &[waldo_view::Frame]) -> Vec<Vec<f64>> {
        let mut now: Vec<f64> = Vec::new();
        frames
            .iter()
            .map(|f| {
                if let Some(k) = f.measured_keep {
                    now.truncate(2 * k);
                }
                now.extend_from_slice(&f.measured);
                now.clone()
            })
            .collect()
    }

    /// A noiseless 20 mm circle explored by the thesis's procedure, shown as the view
    /// shows it: the header has the hand's two fingers, its palm and the circle's true
    /// outline; every frame the two fingers (base, two joints, the tip where the
    /// simulation has it), the true and the estimated object, and the outline measured so
    /// far, which at the end is the report's contour; a label names the phases as the
    /// report's rows do.
    #[test]
    fn an_exploration_becomes_view_frames_with_fingers_object_and_measured_outline() {
        let spec = circle();
        let robot = RobotModel::explorer();
        let header = explore_header("t", &robot, &spec);
        let Some(waldo_view::ObjectShape::Outline { points, half_length }) = &header.object else {
            panic!("{:?}", header.object)
        };
        assert_eq!(*half_length, SLAB_MM);
        assert!(points.len() > 400);
        let radii: Vec<f64> = points.chunks(2).map(|p| p[0].hypot(p[1])).collect();
        assert!(radii.iter().all(|r| (19.99..21.51).contains(r)), "the true circle and its ridge");
        assert!(radii.iter().filter(|r| (*r - 20.0).abs() < 0.01).count() > radii.len() * 9 / 10);
        let info = header.robot.as_ref().unwrap();
        assert_eq!(info.tip_radius, [8.0, 8.0]);
        let palm = robot.palm.unwrap();
        assert_eq!(info.palm, Some([palm.from.x, palm.from.y, palm.to.x, palm.to.y]));

        let mut frames = ExploreFrames::new(&robot, 1.0 / VIEW_HZ);
        let mut list = Vec::new();
        let mut steps = Vec::new();
        let opts = RunOptions { seed: 0, noise: false, mode: Mode::Thesis };
        let report = explore_with(&spec, &robot, opts, &mut |v| {
            if let Some(f) = frames.next(v) {
                list.push(f);
                steps.push((v.tips, v.object_pose, v.estimate, v.readings.force));
            }
        });
        // 30 frames a simulated second, and the last.
        let expected = report.seconds * VIEW_HZ;
        assert!((list.len() as f64 - expected).abs() < 3.0, "{} frames for {} s", list.len(), report.seconds);
        for (f, (tips, truth, estimate, force)) in list.iter().zip(&steps) {
            assert_eq!(f.robot.len(), 2);
            for (i, chain) in f.robot.iter().enumerate() {
                assert_eq!(chain.len(), 12, "base, two joints, tip: {chain:?}");
                let base = robot.fingers[i].base;
                assert!((chain[0] - base.x).abs() < 0.01 && (chain[1] - base.y).abs() < 0.01);
                assert!((chain[9] - tips[i].centre.x).abs() < 0.01 && (chain[10] - tips[i].centre.y).abs() < 0.01);
                // Links of the description's lengths.
                for (k, l) in robot.fingers[i].links.iter().enumerate() {
                    let d = (chain[3 * k + 3] - chain[3 * k]).hypot(chain[3 * k + 4] - chain[3 * k + 1]);
                    assert!((d - l).abs() < 0.05, "link {k}: {d} mm for {l}");
                }
            }
            let o = f.robot_object.unwrap();
            assert!((o[0] - truth.translation.x).abs() < 0.01 && (o[1] - truth.translation.y).abs() < 0.01);
            assert!((2.0 * o[6].atan2(o[3]) - truth.rotation.angle()).abs() < 1e-4);
            let e = f.robot_estimate.unwrap();
            assert!(
                (e[0] - estimate.translation.x).abs() < 0.01
                    && (2.0 * e[6].atan2(e[3]) - estimate.rotation.angle()).abs() < 1e-4
            );
            // Each contact's force is the sensed one turned onto the object, a tip's
            // radius from its centre.
            for c in &f.robot_contacts {
                let i = robot.fingers.iter().position(|fi| fi.name == c.finger).unwrap();
                let fo = c.force.unwrap();
                assert!((fo[0] + force[i].x).abs() < 0.01 && (fo[1] + force[i].y).abs() < 0.01);
                let r = (c.point[0] - tips[i].centre.x).hypot(c.point[1] - tips[i].centre.y);
                assert!((r - 8.0).abs() < 0.02, "{r}");
            }
            assert!(f.label.as_deref().map_or(false, |l| l.contains("points measured")));
        }
        assert!(list.iter().any(|f| f.robot_contacts.len() == 2), "both fingers hold the object at some time");
        // The measured outline grows to the report's contour.
        let m = measured(&list);
        assert!(m.windows(2).all(|w| w[1].len() >= w[0].len()));
        let last = m.last().unwrap();
        assert_eq!(last.len(), 2 * report.contour.len());
        for (p, q) in last.chunks(2).zip(&report.contour) {
            assert!((p[0] - q.x).abs() < 0.006 && (p[1] - q.y).abs() < 0.006);
        }
        assert!(m[list.len() / 2].len() < last.len(), "the outline is measured along the run, not at its end");
        // The phases as the report has them, and the end.
        let labels: Vec<&str> = list.iter().map(|f| f.label.as_deref().unwrap()).collect();
        assert!(labels[0].starts_with("grasping"));
        for row in &report.rows[..report.rows.len() - 1] {
            let phase = format!("phase {}:", row.phase);
            assert!(labels.iter().any(|l| l.starts_with(&phase)), "{phase} {:?}", report.rows);
        }
        assert_eq!(report.rows.last().unwrap().event, Event::Done);
        assert!(labels.last().unwrap().starts_with("done"), "{}", labels.last().unwrap());
        // Then the ridges found, in the estimated frame, on a copy of the last frame.
        let found = frames.found(&report).unwrap();
        assert!(!report.ridges.is_empty());
        assert_eq!(found.features.len(), 2 * report.ridges.len());
        for (p, q) in found.features.chunks(2).zip(&report.ridges) {
            assert!((p[0] - q.x).abs() < 0.006 && (p[1] - q.y).abs() < 0.006);
        }
        assert!(found.measured.is_empty() && found.robot_estimate == list.last().unwrap().robot_estimate);
        assert!(found.label.as_deref().unwrap().ends_with("1 ridge found"), "{:?}", found.label);
        assert!(frames.found(&report).is_none(), "once");
        list.push(found);
        // A valid waldo-session/1 document, and the live session serves it.
        let session = waldo_view::Session { header: header.clone(), frames: list.clone() };
        session.validate().unwrap();
        let back: waldo_view::Session = serde_json::from_str(&serde_json::to_string(&session).unwrap()).unwrap();
        assert_eq!(back, session);
        let live = waldo_view::LiveSession::new(header);
        live.extend(list.iter().cloned());
        live.finish();
        let server = waldo_view::serve(live, &waldo_view::ServeOptions { port: 0, ..Default::default() }).unwrap();
        let mut s = std::net::TcpStream::connect(server.addr()).unwrap();
        write!(s, "GET /session.json?since=0 HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n").unwrap();
        let mut text = String::new();
        s.read_to_string(&mut text).unwrap();
        let body = &text[text.find("\r\n\r\n").unwrap() + 4..];
        let v: serde_json::Value = serde_json::from_str(body).unwrap();
        assert_eq!(v["object"]["shape"], "outline");
        assert_eq!(v["done"], true);
        assert_eq!(v["frames"].as_array().unwrap().len(), list.len());
        server.stop();
    }
}
