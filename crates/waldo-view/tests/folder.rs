//! A session assembled from a folder: the commanded hand under the folder's profile, the
//! object and its ghost, contacts with the virtual spring's force, the robot from its
//! program, and layer files laid over it.

use std::path::Path;

use waldo_hand::{
    forward_kinematics_record, Finger, GloveRecord, GloveRecording, GloveRow, HandData, HandModel, HandProfile,
};
use waldo_view::{segment_count, session_from_folder, write_folder_plots, FolderOptions, ObjectShape};

const HEADER: &str = "t,x,y,z,qw,qx,qy,qz,contact_thumb,contact_index,contact_middle,contact_ring,contact_pinky\n";

fn folder(dir: &Path) -> [f64; 3] {
    let profile = HandProfile::default();
    profile.write(&dir.join("truth_hand.json")).unwrap();
    let rec = GloveRecording {
        rows: (0..3)
            .map(|k| GloveRow { t: Some(k as f64 * 0.01), record: GloveRecord::default(), ..GloveRow::default() })
            .collect(),
    };
    rec.write(&dir.join("demo_roll.csv")).unwrap();
    let model = HandModel::new(profile);
    let mut data = HandData::new();
    forward_kinematics_record(&model, &mut data, &GloveRecord::default());
    let tip = data.tip(Finger::Index);
    // A ball of radius 20 whose surface is 5 mm from the index tip: closer than the
    // fingertip radius 8, so the spring pushes with k · 3 (k = 2).
    let c = [tip.x, tip.y + 25.0, tip.z];
    std::fs::write(
        dir.join("demo_roll_scene.json"),
        format!(
            r#"{{"format": "waldo-scene/1", "object": {{"shape": "sphere", "radius": 20}}, "pose": {{"position": [{}, {}, {}], "quaternion": [1,0,0,0]}}, "fingertip_radius": 8, "friction": 1, "stiffness": 2}}"#,
            c[0], c[1], c[2]
        ),
    )
    .unwrap();
    let mut truth = HEADER.to_string();
    let mut tracked = HEADER.to_string();
    for k in 0..3 {
        truth.push_str(&format!("{},{},{},{},1,0,0,0,0,1,0,0,0\n", k as f64 * 0.01, c[0] + k as f64, c[1], c[2]));
        tracked.push_str(&format!("{},{},{},{},1,0,0,0,0,1,0,0,0\n", k as f64 * 0.01, c[0], c[1], c[2]));
    }
    std::fs::write(dir.join("demo_roll_truth.csv"), truth).unwrap();
    std::fs::write(dir.join("demo_roll_tracked.csv"), tracked).unwrap();
    std::fs::write(
        dir.join("demo_roll_program.json"),
        r#"{"format": "waldo-program/1", "robot": "dexter",
            "joints": ["left_proximal", "left_distal", "right_proximal", "right_distal"],
            "samples": [{"t": 0, "q": [0.6, -1.4, -0.6, 1.4]}, {"t": 0.02, "q": [0.62, -1.4, -0.58, 1.4]}],
            "object": {"radius": 15, "planned": [[0, 150, 0], [1, 150, 0]], "demonstrated": [[0, 150, 0], [1, 150, 0]]}}"#,
    )
    .unwrap();
    // The program's run, recorded beside it as `waldo execute` records it.
    let robot = waldo_robot::RobotModel::dexter();
    let program = waldo_plan::Program::read(&dir.join("demo_roll_program.json"), &robot).unwrap();
    waldo_plan::run_program(&program, &robot).unwrap().write(&dir.join("demo_roll_execution.json")).unwrap();
    c
}

#[test]
fn a_demo_folder_becomes_a_session() {
    let dir = tempfile::tempdir().unwrap();
    let c = folder(dir.path());
    let f = session_from_folder(dir.path(), &FolderOptions::default()).unwrap();
    assert_eq!(f.demo.as_deref(), Some("roll"));
    let s = &f.session;
    s.validate().unwrap();
    assert_eq!(s.frames.len(), 3);
    assert_eq!(s.header.object, Some(ObjectShape::Sphere { radius: 20.0 }));
    assert!(
        s.header.sources.iter().any(|x| x == "commanded hand: demo_roll.csv under truth_hand.json"),
        "{:?}",
        s.header.sources
    );
    let f0 = &s.frames[0];
    assert_eq!(segment_count(&f0.commanded), 23);
    // Tracked pose drawn, the truth as the ghost.
    assert_eq!(f0.object.unwrap()[0], (c[0] * 100.0).round() / 100.0);
    assert!((s.frames[2].truth.unwrap()[0] - (c[0] + 2.0)).abs() < 0.01);
    // The index's contact on the surface, pushed by the spring: k · (r − distance) = 6 along +y.
    assert_eq!(f0.contacts.len(), 1);
    let contact = &f0.contacts[0];
    assert_eq!(contact.finger, "index");
    assert!((contact.point[1] - (c[1] - 20.0)).abs() < 0.01);
    let force = contact.force.unwrap();
    assert!((force[1] - 6.0).abs() < 0.01 && force[0].abs() < 0.01, "{force:?}");
    // The robot: two chains of base, joint and tip, and the object of its simulated run.
    let robot = s.header.robot.as_ref().unwrap();
    assert_eq!(robot.fingers, ["left", "right"]);
    assert_eq!(robot.object_radius, Some(15.0));
    assert_eq!(f0.robot.len(), 2);
    assert_eq!(f0.robot[0].len(), 9);
    assert!(f0.robot_object.is_some());
    // Frame 1 (t = 0.01) lies halfway between the program's two samples.
    let tip_x = |k: usize| s.frames[k].robot[0][6];
    assert!((tip_x(1) - (tip_x(0) + tip_x(2)) / 2.0).abs() < 0.05, "{} {} {}", tip_x(0), tip_x(1), tip_x(2));
    assert!(tip_x(2) != tip_x(0));
    assert!(f.notes.is_empty(), "{:?}", f.notes);
    // A multi-fingered hand's program beside the planar one is named, with the option
    // that shows it.
    let (pp, _) = allegro_program(dir.path(), "roll");
    let f = session_from_folder(dir.path(), &FolderOptions::default()).unwrap();
    assert_eq!(
        f.notes,
        [format!("demo_roll_allegro_program.json is not shown: `--program {}` shows it", pp.display())]
    );
    // Without a robot program, the demonstration with a hand's program is the one shown.
    let other = tempfile::tempdir().unwrap();
    for d in ["alpha", "roll"] {
        std::fs::copy(dir.path().join("demo_roll.csv"), other.path().join(format!("demo_{d}.csv"))).unwrap();
    }
    std::fs::copy(dir.path().join("truth_hand.json"), other.path().join("truth_hand.json")).unwrap();
    let shown = |p: &Path| session_from_folder(p, &FolderOptions::default()).unwrap().demo;
    assert_eq!(shown(other.path()).as_deref(), Some("alpha"));
    allegro_program(other.path(), "roll");
    assert_eq!(shown(other.path()).as_deref(), Some("roll"));
}

/// An Allegro program of demonstration `name`, `demo_NAME_allegro_program.json`: two
/// samples 0.02 s apart, the index's base turning by 0.05 rad.
fn allegro_program(dir: &Path, name: &str) -> (std::path::PathBuf, waldo_plan::Program) {
    let hand = waldo_plan::hand::ShippedHand::find("allegro").unwrap().hand().unwrap();
    let mut values = Vec::new();
    hand.joint_values(&hand.mid_range(), &mut values);
    let mut bent = values.clone();
    bent[1] += 0.05;
    let program = waldo_plan::Program {
        format: waldo_plan::PROGRAM_FORMAT.into(),
        robot: "allegro_right".into(),
        joints: hand.joint_names(),
        samples: vec![waldo_plan::Sample { t: 0.0, q: values }, waldo_plan::Sample { t: 0.02, q: bent }],
        events: vec![],
        squeeze_mm: 2.0,
        object: None,
    };
    let pp = dir.join(format!("demo_{name}_allegro_program.json"));
    program.write_urdf(&pp, &hand.model).unwrap();
    (pp, program)
}

/// A shipped hand's program (`waldo demo --robot allegro`): the URDF hand beside the
/// human one, every link posed at every frame from the program (linearly between its
/// samples), its meshes on the server's list, and the layer of its run laid over it.
#[test]
fn a_hands_program_is_drawn_as_the_urdf_hand_with_its_run() {
    let dir = tempfile::tempdir().unwrap();
    folder(dir.path());
    std::fs::remove_file(dir.path().join("demo_roll_program.json")).unwrap();
    let (pp, program) = allegro_program(dir.path(), "roll");
    let f = session_from_folder(dir.path(), &FolderOptions::default()).unwrap();
    assert_eq!(
        f.notes,
        ["no record of the hand's run (demo_roll_allegro_session.json): `waldo demo --robot allegro` writes one"]
    );
    let s = &f.session;
    let rh = s.header.robot_hand.as_ref().expect("the robot hand");
    assert_eq!((rh.name.as_str(), rh.links.len()), ("allegro_right", 23));
    assert_eq!(f.meshes.len(), 10, "the Allegro's mesh files");
    assert!(s.header.robot.is_none());
    assert_eq!(s.frames.len(), 3);
    let tip = rh.links.iter().position(|l| l.name == "link_3.0_tip").unwrap();
    let at = |k: usize| s.frames[k].robot_hand[tip];
    for fr in &s.frames {
        assert_eq!(fr.robot_hand.len(), 23);
    }
    // Frame 1 (t = 0.01) between the samples: the index tip moved, and halfway (to the
    // rounding, over a small turn).
    assert!((0..3).map(|i| (at(2)[i] - at(0)[i]).abs()).sum::<f64>() > 3.0);
    for i in 0..3 {
        assert!((at(1)[i] - (at(0)[i] + at(2)[i]) / 2.0).abs() < 0.05, "{:?} {:?} {:?}", at(0), at(1), at(2));
    }
    // The run's layer, a frame per program sample (0 and 0.02 s): the object in the
    // hand's frame and a label, each folder frame taking the sample at or before it.
    std::fs::write(
        dir.path().join("demo_roll_allegro_session.json"),
        r#"{"format": "waldo-session/1", "frames": [{"t": 0, "robot_object": [80,20,30, 1,0,0,0]},
            {"t": 0.02, "robot_object": [81,20,30, 1,0,0,0], "label": "link_7.0_tip gaits"}]}"#,
    )
    .unwrap();
    let f = session_from_folder(dir.path(), &FolderOptions::default()).unwrap();
    assert!(f.notes.is_empty(), "{:?}", f.notes);
    let s = &f.session;
    let x = |k: usize| s.frames[k].robot_object.map(|p| p[0]);
    assert_eq!((x(0), x(1), x(2)), (Some(80.0), Some(80.0), Some(81.0)));
    assert_eq!(s.frames[2].label.as_deref(), Some("link_7.0_tip gaits"));
    assert!(s.frames[1].label.is_none());
    // A layer whose frames are not the program's samples is not laid over.
    std::fs::write(
        dir.path().join("demo_roll_allegro_session.json"),
        r#"{"format": "waldo-session/1", "frames": [{"t": 0, "robot_object": [80,20,30, 1,0,0,0]},
            {"t": 0.5, "robot_object": [81,20,30, 1,0,0,0]}]}"#,
    )
    .unwrap();
    let f = session_from_folder(dir.path(), &FolderOptions::default()).unwrap();
    assert!(f.session.frames.iter().all(|fr| fr.robot_object.is_none()));
    assert_eq!(f.notes, ["demo_roll_allegro_session.json is not shown: its frames are not the program's samples"]);
    // A program outside the hand's limits is refused, naming the file.
    let mut wild = program.clone();
    wild.samples[1].q[1] = 9.0;
    std::fs::write(&pp, serde_json::to_string(&wild).unwrap()).unwrap();
    let e = session_from_folder(dir.path(), &FolderOptions::default()).unwrap_err().to_string();
    assert!(e.contains("demo_roll_allegro_program.json") && e.contains("samples[1]"), "{e}");
}

#[test]
fn layer_files_replace_what_they_give() {
    let dir = tempfile::tempdir().unwrap();
    folder(dir.path());
    std::fs::write(
        dir.path().join("demo_roll_session.json"),
        r#"{"format": "waldo-session/1", "force_unit": "N", "frames": [
            {"t": 0, "virtual": [[0,0,0, 10,0,0, 8]], "contacts": [{"finger": "thumb", "point": [1,2,3], "force": [0,0,1]}]}]}"#,
    )
    .unwrap();
    let s = session_from_folder(dir.path(), &FolderOptions::default()).unwrap().session;
    assert_eq!(s.header.force_unit.as_deref(), Some("N"));
    assert_eq!(s.frames[0].virtual_hand.len(), 1);
    assert_eq!(s.frames[0].contacts[0].finger, "thumb");
    assert_eq!(s.frames[1].contacts[0].finger, "index", "frames the layer leaves out keep theirs");

    std::fs::write(
        dir.path().join("demo_roll_session.json"),
        r#"{"format": "waldo-session/1", "frames": [{"t": 0, "commanded": [[1, 2]]}]}"#,
    )
    .unwrap();
    let e = session_from_folder(dir.path(), &FolderOptions::default()).unwrap_err().to_string();
    assert!(e.contains("demo_roll_session.json") && e.contains("frames[0].commanded[0]"), "{e}");
}

#[test]
fn a_missing_demo_names_the_ones_there() {
    let dir = tempfile::tempdir().unwrap();
    folder(dir.path());
    let e = session_from_folder(dir.path(), &FolderOptions { demo: Some("pinch".into()), ..FolderOptions::default() })
        .unwrap_err();
    assert!(e.to_string().contains("no demonstration `pinch`") && e.to_string().contains("roll"), "{e}");
}

#[test]
fn folder_plots_are_written() {
    let dir = tempfile::tempdir().unwrap();
    folder(dir.path());
    let out = dir.path().join("plots");
    let written = write_folder_plots(dir.path(), &FolderOptions::default(), &out).unwrap();
    let names: Vec<String> = written.iter().map(|p| p.file_name().unwrap().to_string_lossy().into_owned()).collect();
    assert_eq!(names, ["plot_trajectory_roll.svg", "plot_robot_roll.svg"]);
    for p in &written {
        assert!(std::fs::read_to_string(p).unwrap().starts_with("<?xml"));
    }
}
