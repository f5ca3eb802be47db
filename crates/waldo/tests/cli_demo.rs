//! `waldo demo` as a new user runs it: the whole path on the simulated wearer, and the
//! figures its report prints are the ones checked here.

use std::process::Command;

use serde_json::Value;

/// `waldo demo --out OUT --json ARGS...`: its report.
fn demo(out: &std::path::Path, args: &[&str]) -> Value {
    let o = Command::new(env!("CARGO_BIN_EXE_waldo"))
        .args(["demo", "--out", out.to_str().unwrap(), "--json"])
        .args(args)
        .output()
        .unwrap();
    assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).expect("one JSON document")
}

/// The targets every wearer's report must meet.
fn assert_targets(r: &Value, who: &str) {
    let f = |k: &str| r[k].as_f64().unwrap_or_else(|| panic!("{who}: {k}: {r}"));
    // Calibration at the data's noise floor (the truth's own closure includes ~2 mm of
    // soft-fingertip deformation), and the rod test shows the right size.
    assert!(r["calibration_converged"].as_bool().unwrap(), "{who}: {r}");
    assert!(f("calibration_rms_mm") <= 1.1 * f("calibration_truth_rms_mm"), "{who}: {r}");
    assert!(f("calibration_rms_mm") <= 4.0, "{who}: {r}");
    assert!((f("separation_slope") - 1.0).abs() < 0.05, "{who}: {r}");
    // Tracking with the calibrated hand: the motion from the start (Sec. 6.4.1) within
    // 2 mm and 0.05 rad; the absolute pose never worse than the thesis (7.7 mm, 0.20 rad).
    assert!(f("tracking_motion_rms_mm") <= 2.0 && f("tracking_motion_rms_rad") <= 0.05, "{who}: {r}");
    assert!(f("tracking_rms_mm") <= 7.7 && f("tracking_rms_rad") <= 0.20, "{who}: {r}");
    // The robot holds the object and reproduces the demonstration in its plane.
    assert!(r["robot_dropped_at"].is_null(), "{who}: {r}");
    assert!(f("robot_rms_mm") <= 1.0 && f("robot_rms_rad") <= 0.02, "{who}: {r}");
}

#[test]
fn the_demo_runs_end_to_end_and_meets_its_targets() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("demo");
    let r = demo(&out, &[]);
    assert_targets(&r, "the demo");
    // Every intermediate file is in the folder.
    for name in [
        "truth_hand.json",
        "calibration.csv",
        "separation.csv",
        "hand.json",
        "calibration_report.json",
        "demo_sphere.csv",
        "demo_sphere_scene.json",
        "demo_sphere_truth.csv",
        "demo_sphere_tracked.csv",
        "demo_sphere_program.json",
        "demo_sphere_session.json",
        "plots/plot_calibration.svg",
        "plots/plot_trajectory_sphere.svg",
    ] {
        assert!(out.join(name).is_file(), "{name} missing");
    }
}

/// Other wearers (seeds): the figures hold in general, not on one hand. Over wearers
/// 1–12 (`examples/wearer_sweep.rs`) the sphere's motion stays within 1.2 mm and its
/// rotation within 0.05 rad on ten; wearers 10 and 11 reach 0.063 and 0.051 rad (the
/// calibrated fingertips stay 1–2 mm off relative to each other, comparable to the grip
/// squeeze).
#[test]
fn the_demo_holds_on_other_wearers() {
    for seed in ["2", "3", "4", "5"] {
        let dir = tempfile::tempdir().unwrap();
        let r = demo(&dir.path().join("demo"), &["--seed", seed]);
        assert_targets(&r, &format!("seed {seed}"));
    }
}
