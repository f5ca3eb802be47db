//! The commands' file inputs downstream of parsing: what each command computes from the
//! files it read, called as the command calls it, with the checks the command makes
//! before it computes (those that live in the binary are repeated here, so that what
//! the command refuses is an `Err` here too). Everything the command would write or
//! print is checked to be finite.

use waldo_calib::{calibrate, separation_test, CalibOptions};
use waldo_hand::{forward_kinematics_record, Finger, HandData, HandModel, HandProfile};
use waldo_plan::{plan, run_program, Demonstration, PlanOptions, Program};
use waldo_robot::RobotModel;
use waldo_scene::{compare, MAX_POSITION_MM};
use waldo_track::run::{track_rows, TrackRun};
use waldo_track::{TrackModel, TrackOptions};
use waldo_view::{session_from_folder, write_folder_plots, FolderOptions};

use super::parsers::{
    read_glove, read_grasp, read_profile, read_robot, read_scene, read_trajectory, GLOVES, GRASPS, PROFILES, SCENES,
    TRAJECTORIES,
};
use super::{Inputs, Outcome, Scratch, Slot, Stage, Target};
use crate::finite::{first_non_finite, Finite};

/// `?` for the `Err` outcome: a refusal ends the case.
macro_rules! refused {
    ($e:expr) => {
        match $e {
            Ok(v) => v,
            Err(e) => return Outcome::err(e),
        }
    };
}

/// The iteration limit of the calibration target (the command's default is 200; a few
/// iterations reach every stage of the fit).
pub const CALIBRATE_ITERATIONS: usize = 6;

/// The folder's files that `waldo view` reads to assemble its session.
const VIEW_FILES: &[Slot] = &[
    Slot { name: "hand.json", seeds: &["folder/hand.json"] },
    Slot { name: "demo_sphere.csv", seeds: &["folder/demo_sphere.csv"] },
    Slot { name: "demo_sphere_scene.json", seeds: &["folder/demo_sphere_scene.json"] },
    Slot { name: "demo_sphere_tracked.csv", seeds: &["folder/demo_sphere_tracked.csv"] },
    Slot { name: "demo_sphere_truth.csv", seeds: &["folder/demo_sphere_truth.csv"] },
    Slot { name: "demo_sphere_program.json", seeds: &["folder/demo_sphere_program.json"] },
    Slot { name: "demo_sphere_execution.json", seeds: &["folder/demo_sphere_execution.json"] },
    Slot { name: "demo_sphere_session.json", seeds: &["folder/demo_sphere_session.json"] },
];

/// The folder's files that `waldo view --plots` reads.
const PLOT_FILES: &[Slot] = &[
    Slot { name: "hand.json", seeds: &["folder/hand.json"] },
    Slot { name: "truth_hand.json", seeds: &["folder/truth_hand.json"] },
    Slot { name: "calibration.csv", seeds: &["folder/calibration.csv"] },
    Slot { name: "separation_report.json", seeds: &["folder/separation_report.json"] },
    Slot { name: "demo_sphere_tracked.csv", seeds: &["folder/demo_sphere_tracked.csv"] },
    Slot { name: "demo_sphere_truth.csv", seeds: &["folder/demo_sphere_truth.csv"] },
    Slot { name: "demo_sphere_program.json", seeds: &["folder/demo_sphere_program.json"] },
    Slot { name: "demo_sphere_execution.json", seeds: &["folder/demo_sphere_execution.json"] },
];

/// The command targets.
pub const TARGETS: &[Target] = &[
    Target {
        name: "tips",
        about: "waldo tips: the fingertips of every row of a recording under a profile",
        stage: Stage::Command,
        slots: &[Slot { name: "glove.csv", seeds: GLOVES }, Slot { name: "hand.json", seeds: PROFILES }],
        run: tips,
    },
    Target {
        name: "separation",
        about: "waldo separation: waldo_calib::separation_test of a rod recording under a profile",
        stage: Stage::Command,
        slots: &[
            Slot { name: "rods.csv", seeds: &["folder/separation.csv"] },
            Slot { name: "hand.json", seeds: PROFILES },
        ],
        run: separation,
    },
    Target {
        name: "calibrate",
        about: "waldo calibrate: waldo_calib::calibrate of a calibration recording, a few iterations",
        stage: Stage::Command,
        slots: &[
            Slot { name: "calibration.csv", seeds: &["folder/calibration.csv"] },
            Slot { name: "initial.json", seeds: PROFILES },
        ],
        run: calibration,
    },
    Target {
        name: "track",
        about: "waldo track: waldo_track::run::track_rows of a recording on a scene, and the error against a truth",
        stage: Stage::Command,
        slots: &[
            Slot { name: "glove.csv", seeds: &["folder/demo_sphere.csv"] },
            Slot { name: "scene.json", seeds: SCENES },
            Slot { name: "hand.json", seeds: PROFILES },
            Slot { name: "truth.csv", seeds: &["folder/demo_sphere_truth.csv"] },
        ],
        run: track,
    },
    Target {
        name: "plan",
        about: "waldo plan: waldo_plan::plan of a trajectory, its scene and recording, for Dexter",
        stage: Stage::Command,
        slots: &[
            Slot { name: "trajectory.csv", seeds: TRAJECTORIES },
            Slot { name: "scene.json", seeds: &["folder/demo_sphere_scene.json"] },
            Slot { name: "glove.csv", seeds: &["folder/demo_sphere.csv"] },
            Slot { name: "hand.json", seeds: &["folder/hand.json"] },
        ],
        run: planning,
    },
    Target {
        name: "execute",
        about: "waldo execute: waldo_plan::run_program of a program on a robot description",
        stage: Stage::Command,
        slots: &[
            Slot { name: "program.json", seeds: &["folder/demo_sphere_program.json"] },
            Slot { name: "robot.json", seeds: &["robots/dexter.json"] },
        ],
        run: execute,
    },
    Target {
        name: "grasp",
        about: "waldo grasp: force closure and both Ferrari–Canny qualities of a grasp file",
        stage: Stage::Command,
        slots: &[Slot { name: "grasp.json", seeds: GRASPS }],
        run: grasp,
    },
    Target {
        name: "export",
        about: "waldo export: a program checked against Dexter and written as a ROS 2 MCAP recording",
        stage: Stage::Command,
        slots: &[Slot { name: "program.json", seeds: &["folder/demo_sphere_program.json"] }],
        run: export,
    },
    Target {
        name: "view-folder",
        about: "waldo view: waldo_view::session_from_folder of a demo folder with one file mutated",
        stage: Stage::Command,
        slots: VIEW_FILES,
        run: view_folder,
    },
    Target {
        name: "view-plots",
        about: "waldo view --plots: waldo_view::write_folder_plots of a demo folder with one file mutated",
        stage: Stage::Command,
        slots: PLOT_FILES,
        run: view_plots,
    },
];

/// The tips of every row, refused as `waldo tips` refuses a row whose tip is not finite.
fn tips(scratch: &mut Scratch, inputs: &Inputs) -> Outcome {
    let profile = refused!(read_profile(scratch, inputs, "hand.json"));
    let rec = refused!(read_glove(inputs, "glove.csv"));
    let model = HandModel::new(profile);
    let mut data = HandData::new();
    for r in &rec.rows {
        forward_kinematics_record(&model, &mut data, &r.record);
        let tips = data.tips();
        if let Some(f) = Finger::ALL.into_iter().find(|f| !tips[f.index()].coords.iter().all(|v| v.is_finite())) {
            return Outcome::Err(format!("line {}: the {f} fingertip is not a finite point", r.line));
        }
    }
    Outcome::Ok
}

fn separation(scratch: &mut Scratch, inputs: &Inputs) -> Outcome {
    let rec = refused!(read_glove(inputs, "rods.csv"));
    let profile = refused!(read_profile(scratch, inputs, "hand.json"));
    let report = refused!(separation_test(&rec.rows, &profile));
    Outcome::finite(first_non_finite(&report))
}

fn calibration(scratch: &mut Scratch, inputs: &Inputs) -> Outcome {
    let rec = refused!(read_glove(inputs, "calibration.csv"));
    let initial = refused!(read_profile(scratch, inputs, "initial.json"));
    let opts = CalibOptions { max_iterations: CALIBRATE_ITERATIONS, ..CalibOptions::default() };
    let fit = refused!(calibrate(&rec.rows, &initial, &opts));
    // The command writes the profile only when it validates.
    refused!(fit.profile.validate());
    let mut f = Finite::new();
    f.value("profile", &fit.profile).value("report", &fit.report);
    Outcome::finite(f.into_first())
}

/// `waldo track`'s refusal of a profile whose reach the tracker cannot compute with.
fn check_reach(profile: &HandProfile) -> Result<(), String> {
    for f in Finger::ALL {
        let (lengths, base_z) = match f {
            Finger::Thumb => (profile.thumb.lengths, 0.0),
            _ => (profile.finger(f).lengths, profile.finger(f).base_z),
        };
        let reach = lengths.iter().sum::<f64>() + f64::abs(base_z);
        if reach.is_nan() || reach > MAX_POSITION_MM {
            return Err(format!("the {f}'s reach of {reach:e} mm is beyond what the tracker computes with"));
        }
    }
    Ok(())
}

/// Check what `waldo track` writes (the trajectory) and what `waldo demo` draws from
/// each step (the virtual and commanded tips, the contacts' points, normals and forces).
fn check_run(f: &mut Finite, run: &TrackRun) {
    super::parsers::check_trajectory(f, &run.trajectory);
    f.num(|| "us_per_step".into(), run.us_per_step);
    for (k, r) in run.records.iter().enumerate() {
        for d in 0..5 {
            f.point(|| format!("records[{k}].virtual_tips[{d}]"), &r.virtual_tips[d]);
            f.point(|| format!("records[{k}].commanded_tips[{d}]"), &r.commanded_tips[d]);
            if r.contacts[d] {
                f.point(|| format!("records[{k}].contact_points[{d}]"), &r.contact_points[d]);
                f.vector(|| format!("records[{k}].normals[{d}]"), &r.normals[d]);
                f.vector(|| format!("records[{k}].forces[{d}]"), &r.forces[d]);
            }
        }
    }
}

fn track(scratch: &mut Scratch, inputs: &Inputs) -> Outcome {
    let profile = refused!(read_profile(scratch, inputs, "hand.json"));
    refused!(check_reach(&profile));
    let scene = refused!(read_scene(scratch, inputs, "scene.json"));
    let rec = refused!(read_glove(inputs, "glove.csv"));
    let truth = refused!(read_trajectory(inputs, "truth.csv"));
    let model = TrackModel::new(scene, profile, TrackOptions::default());
    let run = refused!(track_rows(&model, &rec.rows));
    let mut f = Finite::new();
    check_run(&mut f, &run);
    if truth.rows.len() == rec.rows.len() {
        let est: Vec<_> = run.trajectory.rows.iter().map(|r| r.pose).collect();
        let tru: Vec<_> = truth.rows.iter().map(|r| r.pose).collect();
        let e = compare(&est, &tru);
        f.nums(|| "errors.rms_mm".into(), &e.rms_mm).nums(|| "errors.motion_rms_mm".into(), &e.motion_rms_mm).nums(
            || "errors".into(),
            &[e.rms_all_mm, e.rms_rad, e.motion_rms_all_mm, e.motion_rms_rad, e.max_mm, e.max_rad],
        );
    }
    Outcome::finite(f.into_first())
}

/// `waldo plan` on Dexter with the command's defaults (priority 1, 1, 1; squeeze 2 mm).
fn planning(scratch: &mut Scratch, inputs: &Inputs) -> Outcome {
    let traj = refused!(read_trajectory(inputs, "trajectory.csv"));
    let scene = refused!(read_scene(scratch, inputs, "scene.json"));
    let rec = refused!(read_glove(inputs, "glove.csv"));
    let Some(first) = rec.rows.first() else { return Outcome::Err("the recording has no rows".into()) };
    let model = HandModel::new(refused!(read_profile(scratch, inputs, "hand.json")));
    let mut data = HandData::new();
    forward_kinematics_record(&model, &mut data, &first.record);
    let demo = refused!(Demonstration::from_trajectory(&traj, &scene, &data.tips()));
    let robot = RobotModel::dexter();
    let opts = PlanOptions { squeeze_mm: 2.0, ..PlanOptions::default() };
    let p = refused!(plan(&demo, &robot, &opts));
    // The command writes the program only when it validates.
    refused!(p.program.validate(&robot, "program.json"));
    let m = &p.mapping;
    let d = &p.deviation;
    let mut f = Finite::new();
    f.value("program", &p.program)
        .vector(|| "mapping.normal".into(), &m.normal)
        .vector(|| "mapping.e1".into(), &m.e1)
        .nums(|| "mapping".into(), &[m.start.x, m.start.y, m.out_of_plane_rms_mm, m.off_axis_rotation_rms_rad])
        .nums(|| "deviation".into(), &[d.rms_x_mm, d.rms_y_mm, d.rms_rot_rad, d.max_x_mm, d.max_y_mm, d.max_rot_rad])
        .num(|| "deviation.first_t".into(), d.first_deviation_t.unwrap_or(0.0));
    Outcome::finite(f.into_first())
}

fn execute(scratch: &mut Scratch, inputs: &Inputs) -> Outcome {
    let robot = refused!(read_robot(scratch, inputs, "robot.json"));
    let path = scratch.file("program.json", inputs.get("program.json"));
    let program = refused!(Program::read(&path, &robot));
    let record = refused!(run_program(&program, &robot));
    Outcome::finite(first_non_finite(&record))
}

fn grasp(scratch: &mut Scratch, inputs: &Inputs) -> Outcome {
    let g = refused!(read_grasp(scratch, inputs, "grasp.json"));
    let q = refused!(waldo_grasp::quality(&g, &mut waldo_grasp::GraspData::new()));
    let mut f = Finite::new();
    f.num(|| "epsilon_l1".into(), q.epsilon_l1).num(|| "epsilon_linf".into(), q.epsilon_linf);
    if q.force_closure != (q.epsilon_l1 > 0.0) || q.epsilon_linf + 1e-12 < q.epsilon_l1 {
        return Outcome::finite(Some(format!("quality {q:?} breaks epsilon_linf >= epsilon_l1 > 0 iff force closure")));
    }
    Outcome::finite(f.into_first())
}

fn export(scratch: &mut Scratch, inputs: &Inputs) -> Outcome {
    let path = scratch.file("program.json", inputs.get("program.json"));
    let program = refused!(Program::read(&path, &RobotModel::dexter()));
    refused!(waldo_export::program_mcap(&program.joint_program()));
    Outcome::Ok
}

fn view_folder(scratch: &mut Scratch, inputs: &Inputs) -> Outcome {
    let dir = scratch.folder(inputs);
    let s = refused!(session_from_folder(&dir, &FolderOptions::default()));
    Outcome::finite(first_non_finite(&s.session))
}

/// A number token of an SVG that is not finite: `NaN` or `inf` standing alone.
fn svg_non_finite(text: &str) -> Option<String> {
    let bytes = text.as_bytes();
    let word =
        |i: Option<usize>| i.is_some_and(|i| i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_'));
    for token in ["NaN", "inf"] {
        let mut from = 0;
        while let Some(at) = text[from..].find(token).map(|i| i + from) {
            if !word(at.checked_sub(1)) && !word(Some(at + token.len())) {
                let start = text[..at].rfind('\n').map_or(0, |i| i + 1);
                let end = text[at..].find('\n').map_or(text.len(), |i| i + at);
                return Some(text[start..end].chars().take(200).collect());
            }
            from = at + token.len();
        }
    }
    None
}

fn view_plots(scratch: &mut Scratch, inputs: &Inputs) -> Outcome {
    let dir = scratch.folder(inputs);
    let out = scratch.root().join("plots");
    let written = refused!(write_folder_plots(&dir, &FolderOptions::default(), &out));
    for path in written {
        let text = std::fs::read_to_string(&path).unwrap_or_default();
        if let Some(line) = svg_non_finite(&text) {
            let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            return Outcome::NonFinite(format!("{name}: {line}"));
        }
    }
    Outcome::Ok
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn svg_tokens() {
        assert_eq!(svg_non_finite("<text>info</text>\n<path d=\"M 0 0\"/>"), None);
        assert_eq!(svg_non_finite("a\n<text>rms NaN mm</text>\nb").as_deref(), Some("<text>rms NaN mm</text>"));
        assert!(svg_non_finite("x=\"-inf\"").is_some());
    }
}
