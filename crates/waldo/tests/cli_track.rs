//! `waldo track` as a user runs it, on a synthetic demonstration with ground truth.

use std::path::Path;
use std::process::{Command, Output};

use serde_json::Value;
use waldo_hand::{GloveRecording, GloveRow};
use waldo_scene::{Trajectory, TrajectoryRow};
use waldo_track::synth::{make_demo, sphere_grasp, SynthOptions};

fn waldo(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_waldo")).args(args).output().expect("run waldo")
}

fn write_demo(dir: &Path, with_t: bool) -> (String, String, String) {
    let grasp = sphere_grasp(false);
    let demo = make_demo(&grasp, &SynthOptions { seconds: 1.0, ..SynthOptions::default() }).unwrap();
    let rec = GloveRecording {
        rows: demo
            .records
            .iter()
            .zip(&demo.times)
            .map(|(r, t)| GloveRow { t: if with_t { Some(*t) } else { None }, record: *r, ..Default::default() })
            .collect(),
    };
    let (rec_p, scene_p, truth_p) = (dir.join("demo.csv"), dir.join("scene.json"), dir.join("truth.csv"));
    rec.write(&rec_p).unwrap();
    demo.scene.write(&scene_p).unwrap();
    let truth = Trajectory {
        rows: demo.truth.iter().zip(&demo.times).map(|(p, t)| TrajectoryRow { t: *t, pose: *p, contacts: [true, true, true, false, false] }).collect(),
    };
    truth.write(&truth_p).unwrap();
    let s = |p: std::path::PathBuf| p.to_str().unwrap().to_string();
    (s(rec_p), s(scene_p), s(truth_p))
}

#[test]
fn track_writes_one_row_per_record_and_reports_the_error() {
    let dir = tempfile::tempdir().unwrap();
    let (rec, scene, truth) = write_demo(dir.path(), true);
    let out = dir.path().join("traj.csv");
    let o = waldo(&["track", &rec, "--scene", &scene, "--out", out.to_str().unwrap(), "--truth", &truth, "--json", "--filter", "none"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).expect("one JSON document");
    assert_eq!(v["rows"], 100);
    assert!(v["rms_mm"]["all"].as_f64().unwrap() < 0.5, "{v}");
    assert!(v["rms_rad"].as_f64().unwrap() < 0.01, "{v}");
    for k in ["x", "y", "z"] {
        assert!(v["rms_mm"][k].as_f64().unwrap() >= 0.0);
    }
    assert!(v["us_per_step"].as_f64().unwrap() > 0.0);
    let traj = Trajectory::read(&out).unwrap();
    assert_eq!(traj.rows.len(), 100);
    assert_eq!(traj.rows[0].contacts, [true, true, true, false, false]);
    assert!((traj.rows[50].t - 0.5).abs() < 1e-12);
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.starts_with("t,x,y,z,qw,qx,qy,qz,contact_thumb,contact_index,contact_middle,contact_ring,contact_pinky\n"));
}

#[test]
fn without_truth_or_times() {
    let dir = tempfile::tempdir().unwrap();
    let (rec, scene, _) = write_demo(dir.path(), false);
    let out = dir.path().join("traj.csv");
    let o = waldo(&["track", &rec, "--scene", &scene, "--out", out.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["rows"], 100);
    assert!(v["rms_mm"].is_null() && v["rms_rad"].is_null());
    let traj = Trajectory::read(&out).unwrap();
    assert!((traj.rows[7].t - 0.07).abs() < 1e-12);
}

#[test]
fn bad_inputs_are_one_line_errors() {
    let dir = tempfile::tempdir().unwrap();
    let (rec, scene, _) = write_demo(dir.path(), true);
    let out = dir.path().join("traj.csv");
    let bad_scene = dir.path().join("bad.json");
    std::fs::write(&bad_scene, std::fs::read_to_string(&scene).unwrap().replace("\"radius\": 25.0", "\"radius\": -2.0")).unwrap();
    let o = waldo(&["track", &rec, "--scene", bad_scene.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    let last = err.lines().last().unwrap();
    assert!(last.contains("bad.json") && last.contains("object.radius"), "{last}");
    // A NaN in the recording names its line.
    let text = std::fs::read_to_string(&rec).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut cells: Vec<String> = lines[4].split(',').map(String::from).collect();
    cells[3] = "NaN".into();
    lines[4] = cells.join(",");
    let nan = dir.path().join("nan.csv");
    std::fs::write(&nan, lines.join("\n")).unwrap();
    let o = waldo(&["track", nan.to_str().unwrap(), "--scene", &scene, "--out", out.to_str().unwrap()]);
    assert!(!o.status.success());
    let last = String::from_utf8_lossy(&o.stderr).lines().last().unwrap().to_string();
    assert!(last.contains("nan.csv") && last.contains("line 5"), "{last}");
    assert!(!out.exists());
}
