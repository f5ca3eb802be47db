//! `waldo grasp` and `waldo export` through the built binary.

use std::path::Path;
use std::process::{Command, Output};

use serde_json::Value;

fn waldo(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_waldo")).args(args).output().expect("run waldo")
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

fn json_of(o: &Output) -> Value {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn grasp_reports_force_closure_and_the_qualities() {
    let dir = tempfile::tempdir().unwrap();
    // Three fingers at 120° on a 20 mm disc.
    let ring: Vec<String> = (0..3)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 3.0;
            let (x, y) = (20.0 * a.cos(), 20.0 * a.sin());
            format!(r#"{{"point": [{x}, {y}, 0], "normal": [{}, {}, 0]}}"#, -x, -y)
        })
        .collect();
    let g = write(
        dir.path(),
        "ring.json",
        &format!(r#"{{"format": "waldo-grasp/1", "friction": 0.5, "contacts": [{}]}}"#, ring.join(",")),
    );
    let v = json_of(&waldo(&["grasp", &g, "--json"]));
    assert_eq!(v["force_closure"], true);
    let e = v["epsilon_l1"].as_f64().unwrap();
    assert!(e > 0.0 && e < 1.0, "{v}");
    assert!(v["epsilon_linf"].as_f64().unwrap() >= e);
    assert_eq!((v["cone_edges"].as_u64(), v["wrenches"].as_u64()), (Some(8), Some(24)));
    assert!((v["torque_scale_mm"].as_f64().unwrap() - 20.0).abs() < 1e-9);
    // More edges, another torque scale: the file's values are used.
    let g2 = write(
        dir.path(),
        "ring16.json",
        &format!(
            r#"{{"format": "waldo-grasp/1", "friction": 0.5, "cone_edges": 16, "torque_scale": 40, "contacts": [{}]}}"#,
            ring.join(",")
        ),
    );
    let v2 = json_of(&waldo(&["grasp", &g2, "--json"]));
    assert_eq!((v2["cone_edges"].as_u64(), v2["torque_scale_mm"].as_f64()), (Some(16), Some(40.0)));
    assert_ne!(v2["epsilon_l1"], v["epsilon_l1"]);
    // Two antipodal fingers: not in force closure, quality 0.
    let a = write(
        dir.path(),
        "pinch.json",
        r#"{"format": "waldo-grasp/1", "friction": 1.0, "contacts": [{"point": [20,0,0], "normal": [-1,0,0]}, {"point": [-20,0,0], "normal": [1,0,0]}]}"#,
    );
    let v = json_of(&waldo(&["grasp", &a, "--json"]));
    assert_eq!((v["force_closure"].as_bool(), v["epsilon_l1"].as_f64()), (Some(false), Some(0.0)));
    let text = waldo(&["grasp", &a]);
    assert!(String::from_utf8_lossy(&text.stdout).contains("force closure: no"));
    // A bad field: one line naming the file and the field.
    let bad = write(
        dir.path(),
        "bad.json",
        r#"{"format": "waldo-grasp/1", "friction": 0.5, "contacts": [{"point": [0,0,0], "normal": [0,0,0]}]}"#,
    );
    let o = waldo(&["grasp", &bad]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("bad.json: field `contacts[0].normal`"), "{err}");
}

const PROGRAM: &str = r#"{"format": "waldo-program/1", "robot": "dexter",
  "joints": ["left_proximal", "left_distal", "right_proximal", "right_distal"],
  "samples": [{"t": 0.0, "q": [0.33, -0.64, -0.34, 0.64]}, {"t": 0.01, "q": [0.331, -0.641, -0.341, 0.641]},
              {"t": 0.02, "q": [0.332, -0.642, -0.342, 0.642]}],
  "events": [], "squeeze_mm": 2.0}"#;

#[test]
fn export_writes_a_ros2_mcap_of_the_program() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "p.json", PROGRAM);
    let out = dir.path().join("p.mcap");
    let v = json_of(&waldo(&["export", &p, "--mcap", out.to_str().unwrap(), "--json"]));
    assert_eq!((v["joint_states"].as_u64(), v["robot"].as_str()), (Some(3), Some("dexter")));
    let bytes = std::fs::read(&out).unwrap();
    let mut topics: Vec<(String, u64)> = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        topics.push((m.channel.topic.clone(), m.log_time));
    }
    assert_eq!(
        topics,
        [("/joint_trajectory", 0), ("/joint_states", 0), ("/joint_states", 10_000_000), ("/joint_states", 20_000_000)]
            .map(|(t, n)| (t.to_string(), n))
    );
    // A program outside the robot's joint range is refused, and nothing is written.
    let bad = write(dir.path(), "bad.json", &PROGRAM.replace("0.332, -0.642", "3.0, -0.642"));
    let out2 = dir.path().join("bad.mcap");
    let o = waldo(&["export", &bad, "--mcap", out2.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("bad.json") && err.contains("samples[2].q[0]"), "{err}");
    assert!(!out2.exists());
    // An unknown robot names the program and the way out.
    let other = write(dir.path(), "other.json", &PROGRAM.replace("\"dexter\"", "\"nohand\""));
    let o = waldo(&["export", &other, "--mcap", out2.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("other.json: the program's robot `nohand`") && err.contains("--robot"), "{err}");
    // A shipped hand by its short name is checked against that hand's URDF: Dexter's
    // joints are not Allegro's.
    let allegro = write(dir.path(), "allegro.json", &PROGRAM.replace("\"dexter\"", "\"allegro_right\""));
    let o = waldo(&["export", &allegro, "--mcap", out2.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("allegro.json: field `joints`") && !out2.exists(), "{err}");
}
