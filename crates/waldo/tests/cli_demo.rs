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

/// The targets the ideal wearer's report must meet (a glove that the calibration's
/// linear model describes: the figures of a perfect calibration at the data's floor).
fn assert_ideal_targets(r: &Value, who: &str) {
    let f = |k: &str| r[k].as_f64().unwrap_or_else(|| panic!("{who}: {k}: {r}"));
    // Calibration at the data's noise floor (the truth's own closure includes ~2 mm of
    // soft-fingertip deformation), and the held-out rod test shows the right size.
    assert!(r["calibration_converged"].as_bool().unwrap(), "{who}: {r}");
    assert!(f("calibration_rms_mm") <= 1.1 * f("calibration_truth_rms_mm"), "{who}: {r}");
    assert!(f("calibration_rms_mm") <= 4.0, "{who}: {r}");
    assert!((f("separation_slope") - 1.0).abs() < 0.05, "{who}: {r}");
    // Tracking with the calibrated hand: the motion from the start (Sec. 6.4.1) within
    // 2 mm and 0.05 rad; the absolute pose never worse than the thesis (7.7 mm, 0.20 rad).
    assert!(f("tracking_motion_rms_mm") <= 2.0 && f("tracking_motion_rms_rad") <= 0.05, "{who}: {r}");
    assert!(f("tracking_rms_mm") <= 7.7 && f("tracking_rms_rad") <= 0.20, "{who}: {r}");
    assert_robot(r, who);
}

/// The robot holds the object and reproduces the demonstration in its plane.
fn assert_robot(r: &Value, who: &str) {
    let f = |k: &str| r[k].as_f64().unwrap_or_else(|| panic!("{who}: {k}: {r}"));
    assert!(r["robot_dropped_at"].is_null(), "{who}: {r}");
    assert!(f("robot_rms_mm") <= 1.0 && f("robot_rms_rad") <= 0.02, "{who}: {r}");
}

/// The realistic wearer (the default): every figure within about 1.5× of what wearers
/// 1–5 give today (docs/wearer.md), so that a regression of a few times fails. Over
/// wearers 1–5, with the linear sensor model (the default): pinch closure 2.3–3.4 mm
/// (two-finger 2.0–2.2), held-out rod slope 0.97–1.05 with 2.0–3.3 mm error; motion from
/// the start on the sphere 1.4–2.7 mm and 0.07–0.12 rad, the regrasp 1.1–2.7 mm /
/// 0.05–0.08, the slide 1.3–3.3 mm / 0.09–0.20, the brisk sphere 1.6–3.2 mm / 0.06–0.11,
/// the pencil 1.0–9.8 mm (its roll, 0.24–1.18 rad, is below the glove's resolution:
/// docs/limits.md; the pencil of wearers 1 and 2 needs the coupling fit, below).
fn assert_realistic_targets(r: &Value, who: &str) {
    let f = |k: &str| r[k].as_f64().unwrap_or_else(|| panic!("{who}: {k}: {r}"));
    assert_eq!(r["wearer"], "realistic", "{who}");
    assert!(f("calibration_rms_mm") <= 4.5, "{who}: {r}");
    assert!(f("calibration_two_finger_rms_mm") <= 3.5, "{who}: {r}");
    assert!((f("separation_slope") - 1.0).abs() <= 0.08, "{who}: {r}");
    assert!(f("separation_error_mm") <= 5.0, "{who}: {r}");
    // The true hand's own rod error on the same held-out rows is larger: the glove is not
    // its linear model, and waldo's calibration describes it better.
    assert!(f("separation_error_mm") < f("separation_truth_error_mm"), "{who}: {r}");
    let limits = [
        ("sphere", 3.5, 0.16),
        ("regrasp", 4.5, 0.17),
        ("slide", 4.5, 0.3),
        ("brisk", 4.5, 0.2),
        ("pencil", 15.0, 1.8),
    ];
    let tracking = r["tracking"].as_array().unwrap();
    assert_eq!(tracking.len(), 5, "{who}: {r}");
    for (name, mm, rad) in limits {
        let t = tracking.iter().find(|t| t["demonstration"] == name).unwrap_or_else(|| panic!("{who}: {name}"));
        let g = |k: &str| t[k].as_f64().unwrap_or_else(|| panic!("{who}: {name}: {k}"));
        assert!(g("motion_rms_mm") <= mm && g("motion_rms_rad") <= rad, "{who}: {name}: {t}");
        assert!(g("rms_mm") <= mm + 1.5 && g("rms_rad") <= rad + 0.02, "{who}: {name}: {t}");
    }
    // The chosen demonstration's figures are the sphere's, and never worse than the thesis.
    assert!(f("tracking_rms_mm") <= 7.7 && f("tracking_rms_rad") <= 0.20, "{who}: {r}");
    assert_robot(r, who);
}

#[test]
fn the_demo_runs_end_to_end_and_meets_its_targets() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("demo");
    let r = demo(&out, &[]);
    assert_realistic_targets(&r, "the demo");
    // Every intermediate file is in the folder.
    for name in [
        "truth_hand.json",
        "calibration.csv",
        "separation.csv",
        "flat.csv",
        "separation_holdout.csv",
        "separation_holdout_flat.csv",
        "hand.json",
        "hand_holdout.json",
        "calibration_report.json",
        "separation_report.json",
        "demo_sphere.csv",
        "demo_sphere_flat.csv",
        "demo_sphere_hand.json",
        "demo_sphere_scene.json",
        "demo_sphere_truth.csv",
        "demo_sphere_tracked.csv",
        "demo_slide_tracked.csv",
        "demo_sphere_program.json",
        "demo_sphere_session.json",
        "plots/plot_calibration.svg",
        "plots/plot_trajectory_sphere.svg",
    ] {
        assert!(out.join(name).is_file(), "{name} missing");
    }
    // The re-zero is what keeps the later session's rods right: without it the held-out
    // rod error is several times larger (wearer 1: 8.2 against 2.6 mm).
    let plain = demo(&dir.path().join("plain"), &["--no-rezero"]);
    let e = |r: &Value| r["separation_error_mm"].as_f64().unwrap();
    assert!(e(&plain) >= 2.0 * e(&r), "re-zero {} mm, without {} mm", e(&r), e(&plain));
    assert!(plain["rezero_max_shift_deg"].is_null() && r["rezero_max_shift_deg"].as_f64().unwrap() > 1.0);
    // The profiles are the linear sensor model's (no coupling block) unless the coupling
    // is asked for; fitted, it closes the pinches better and tracks wearer 1's pencil to a
    // third (2.1 against 7.6 mm).
    assert!(r["calibration_coupling"].is_null());
    assert!(!std::fs::read_to_string(out.join("hand.json")).unwrap().contains("coupling"));
    let coupled = demo(&dir.path().join("coupled"), &["--coupling"]);
    assert_eq!(coupled["calibration_coupling"].as_array().map(|c| c.len()), Some(4), "{coupled}");
    assert!(std::fs::read_to_string(dir.path().join("coupled/hand.json")).unwrap().contains("coupling"));
    let f = |r: &Value, k: &str| r[k].as_f64().unwrap();
    assert!(f(&coupled, "calibration_rms_mm") < f(&r, "calibration_rms_mm"), "{coupled}");
    let pencil = |r: &Value| {
        r["tracking"].as_array().unwrap().iter().find(|t| t["demonstration"] == "pencil").unwrap()["motion_rms_mm"]
            .as_f64()
            .unwrap()
    };
    assert!(pencil(&coupled) < 0.5 * pencil(&r), "{} against {}", pencil(&coupled), pencil(&r));
}

/// The ideal wearer keeps the figures of a glove that the calibration's model
/// describes.
#[test]
fn the_ideal_wearer_meets_the_floor_targets() {
    let dir = tempfile::tempdir().unwrap();
    let r = demo(&dir.path().join("demo"), &["--wearer", "ideal"]);
    assert_eq!(r["wearer"], "ideal");
    assert_ideal_targets(&r, "the ideal wearer");
    // An unknown wearer or imperfection is a one-line error.
    for (args, want) in
        [(["--wearer", "perfect"], "no wearer `perfect`"), (["--without", "jitter"], "no imperfection `jitter`")]
    {
        let o = Command::new(env!("CARGO_BIN_EXE_waldo"))
            .args(["demo", "--out", dir.path().join("bad").to_str().unwrap()])
            .args(args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(want), "{args:?}: {err}");
        assert!(!dir.path().join("bad").exists());
    }
}

/// Other wearers (seeds): the figures hold in general, not on one hand (over wearers
/// 1–12, `examples/wearer_study.rs` and docs/wearer.md).
#[test]
fn the_demo_holds_on_other_wearers() {
    for seed in ["2", "3", "4", "5"] {
        let dir = tempfile::tempdir().unwrap();
        let r = demo(&dir.path().join("demo"), &["--seed", seed]);
        assert_realistic_targets(&r, &format!("seed {seed}"));
    }
}
