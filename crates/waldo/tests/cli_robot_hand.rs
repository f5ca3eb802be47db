//! `waldo demo --robot allegro`, `waldo plan --robot leap` on its folder, and `waldo
//! export` of the programs, through the built binary: waldo's goals on the
//! simulated wearer's sphere demonstration (the object motion where the hand follows
//! within 1 mm and 0.02 rad RMS, force closure at every sample).

use std::path::Path;
use std::process::{Command, Output};

use serde_json::Value;

fn waldo(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_waldo")).args(args).output().expect("run waldo")
}

fn json_of(o: &Output, what: &str) -> Value {
    assert!(o.status.success(), "{what}: {}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).expect("one JSON document")
}

/// The hand report's figures: held, within 1 mm and 0.02 rad where it follows, ε > 0 at
/// every sample, the program inside the URDF's limits (the export validates it).
fn assert_hand(h: &Value, who: &str) {
    let run = &h["run"];
    let f = |v: &Value, k: &str| v[k].as_f64().unwrap_or_else(|| panic!("{who}: {k}: {h}"));
    assert!(run["dropped_at"].is_null(), "{who}: {h}");
    let followed = &run["against_demonstration_where_followed"];
    assert!(followed["samples"].as_u64().unwrap() > 1000, "{who}: {h}");
    assert!(f(followed, "rms_mm") <= 1.0 && f(followed, "rms_rad") <= 0.02, "{who}: {h}");
    assert!(f(run, "min_epsilon") > 0.0, "{who}: {h}");
    assert!(f(&h["plan"], "epsilon") > 0.0, "{who}: {h}");
}

fn export(program: &Path, dir: &Path, extra: &[&str]) -> Value {
    let mcap = dir.join("p.mcap");
    let mut args = vec!["export", program.to_str().unwrap(), "--mcap", mcap.to_str().unwrap(), "--json"];
    args.extend_from_slice(extra);
    json_of(&waldo(&args), "export")
}

#[test]
fn the_demo_programs_allegro_and_leap_and_the_programs_export() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("demo");
    let out_s = out.to_str().unwrap();
    let r = json_of(&waldo(&["demo", "--out", out_s, "--robot", "allegro", "--json"]), "demo");
    assert_eq!(r["robot"], "allegro_right", "{r}");
    assert_hand(&r["hand"], "allegro");
    assert!(r["robot_dropped_at"].is_null() && r["robot_rms_mm"].as_f64().unwrap() <= 1.0, "{r}");
    // The hand's program sits beside the folder's files under its own name; Dexter's is
    // not written.
    let program = out.join("demo_sphere_allegro_program.json");
    assert!(program.is_file() && !out.join("demo_sphere_program.json").exists());
    let e = export(&program, dir.path(), &[]);
    let text = std::fs::read_to_string(&program).unwrap();
    let p: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(e["joint_states"].as_u64().unwrap() as usize, p["samples"].as_array().unwrap().len());
    assert_eq!(e["joints"].as_array().unwrap().len(), 16);
    // The same with the URDF file named.
    let urdf = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/robots/allegro_hand/allegro_hand_right.urdf");
    export(&program, dir.path(), &["--urdf", urdf.to_str().unwrap()]);
    // A value beyond its joint's URDF limit is refused, naming the sample and the joint.
    let mut bad = p.clone();
    bad["samples"][3]["q"][1] = Value::from(9.0);
    let bad_path = dir.path().join("bad_program.json");
    std::fs::write(&bad_path, serde_json::to_string(&bad).unwrap()).unwrap();
    let o = waldo(&["export", bad_path.to_str().unwrap(), "--mcap", dir.path().join("b.mcap").to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("samples[3].q[1] (joint_1.0)") && err.contains("URDF range"), "{err}");

    // LEAP from the same folder's tracked demonstration, with `waldo plan`.
    let f = |n: &str| out.join(n).to_str().unwrap().to_string();
    let leap = dir.path().join("leap_program.json");
    let args = [
        "plan",
        &f("demo_sphere_tracked.csv"),
        "--scene",
        &f("demo_sphere_scene.json"),
        "--demo",
        &f("demo_sphere.csv"),
        "--hand",
        &f("demo_sphere_hand.json"),
        "--robot",
        "leap",
        "--out",
        leap.to_str().unwrap(),
        "--json",
    ];
    let h = json_of(&waldo(&args), "plan --robot leap");
    assert_eq!(h["plan"]["robot"], "leap_right");
    assert_hand(&h, "leap");
    // The tracked demonstration is smoothed before planning, and says by how much.
    let sm = &h["plan"]["smoothing"];
    assert!(sm["window_s"].as_f64() == Some(0.1) && sm["rms_mm"].as_f64().unwrap() > 0.0, "{sm}");
    export(&leap, dir.path(), &[]);
    // The dynamic check needs the rapier engine built in; without it, a one-line error
    // before anything is written.
    if !cfg!(feature = "rapier") {
        let other = dir.path().join("rapier_program.json");
        let mut with = args.to_vec();
        let at = with.iter().position(|a| *a == leap.to_str().unwrap()).unwrap();
        with[at] = other.to_str().unwrap();
        with.push("--rapier");
        let o = waldo(&with);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains("--rapier") && err.contains("--features rapier"), "{err}");
        assert!(err.trim().lines().count() == 1 && !other.exists(), "{err}");
    }
    // A robot that is neither Dexter nor a shipped hand is a one-line error.
    let o = waldo(&["demo", "--out", out_s, "--robot", "nohand"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("--robot") && err.trim().lines().count() == 1, "{err}");
}

/// The simulated wearer's regrasp (the middle lifts off the sphere and lands on a new
/// contact while thumb and index hold): LEAP gaits its middle over the same span, with
/// its ring added to the grasp so that force closure holds at every sample, and the
/// program holds the middle's release and its grasp again.
#[test]
fn the_demo_regrasp_makes_leap_gait_in_force_closure() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("demo");
    let args = ["demo", "--out", out.to_str().unwrap(), "--robot", "leap", "--demonstration", "regrasp", "--json"];
    let r = json_of(&waldo(&args), "demo --demonstration regrasp");
    let h = &r["hand"];
    assert_hand(h, "leap regrasp");
    let plan = &h["plan"];
    assert_eq!(plan["added_for_gaits"], "ring_tip_head", "{plan}");
    let gaits = plan["gaits"].as_array().unwrap();
    assert_eq!(gaits.len(), 1, "{plan}");
    let g = &gaits[0];
    assert_eq!((g["finger"].as_str(), g["cause"].as_str()), (Some("middle_tip_head"), Some("demonstrated")), "{g}");
    let (lift, land) = (g["lift_t"].as_f64().unwrap(), g["land_t"].as_f64().unwrap());
    // The person's middle is off the sphere from 4 to 6 s of the script.
    assert!((3.9..5.0).contains(&lift) && (5.5..6.5).contains(&land), "{g}");
    assert!(g["moved_mm"].as_f64().unwrap() > 5.0 && g["holding_epsilon"].as_f64().unwrap() > 0.1, "{g}");
    assert!(h["run"]["lost"].as_array().unwrap().is_empty(), "{h}");
    assert!(h["run"]["min_epsilon"].as_f64().unwrap() > 0.1, "{h}");
    let text = std::fs::read_to_string(out.join("demo_regrasp_leap_program.json")).unwrap();
    let p: Value = serde_json::from_str(&text).unwrap();
    let middle: Vec<(&str, f64)> = p["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["finger"] == "middle_tip_head")
        .map(|e| (e["kind"].as_str().unwrap(), e["t"].as_f64().unwrap()))
        .collect();
    assert_eq!(middle.iter().map(|e| e.0).collect::<Vec<_>>(), ["grasp", "release", "grasp"], "{middle:?}");
    assert!((middle[1].1 - lift).abs() < 0.02 && middle[2].1 > land, "{middle:?}");
    // The MCAP holds the middle's events on /grasp_events at their times, after the
    // joint state of the same time.
    let e = export(&out.join("demo_regrasp_leap_program.json"), dir.path(), &[]);
    assert_eq!(e["events"].as_u64().unwrap() as usize, p["events"].as_array().unwrap().len(), "{e}");
    let bytes = std::fs::read(dir.path().join("p.mcap")).unwrap();
    let mut on_channel = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic == "/grasp_events" {
            // std_msgs/msg/String in CDR: the encapsulation, the length with the NUL, the text.
            let n = u32::from_le_bytes(m.data[4..8].try_into().unwrap()) as usize;
            let text = std::str::from_utf8(&m.data[8..8 + n - 1]).unwrap().to_string();
            if text.ends_with(" middle_tip_head") {
                on_channel.push((text, m.log_time));
            }
        }
    }
    let want: Vec<(String, u64)> =
        middle.iter().map(|(k, t)| (format!("{k} middle_tip_head"), (t * 1e9).round() as u64)).collect();
    assert_eq!(on_channel, want);
}
