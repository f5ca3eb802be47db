//! The hand commands as a user runs them: `waldo tips`, `waldo ik`, `waldo hand`.

use std::path::Path;
use std::process::{Command, Output};

use serde_json::Value;
use waldo_hand::{
    forward_kinematics, forward_kinematics_record, Finger, FingerJoints, HandData, HandJoints, HandModel, HandProfile,
    SENSOR_NAMES,
};

fn waldo(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_waldo")).args(args).output().expect("run waldo")
}

fn stdout_json(o: &Output) -> Value {
    assert!(o.status.success(), "stderr: {}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).expect("one JSON document on stdout")
}

fn last_stderr_line(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).lines().last().unwrap_or_default().to_string()
}

fn write(path: &Path, text: &str) {
    std::fs::write(path, text).unwrap();
}

#[test]
fn tips_prints_every_row_in_order() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("rec.csv");
    let mut text = format!("t,{}\n", SENSOR_NAMES.join(","));
    for i in 0..3 {
        let vals: Vec<String> = (0..22).map(|k| format!("{}", 0.01 * (i * 22 + k) as f64)).collect();
        text += &format!("{},{}\n", i as f64 * 0.01, vals.join(","));
    }
    write(&csv, &text);
    let v = stdout_json(&waldo(&["tips", csv.to_str().unwrap(), "--json"]));
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 3);
    // Same numbers as the library.
    let rec = waldo_hand::GloveRecording::read(&csv).unwrap();
    let model = HandModel::new(HandProfile::default());
    let mut d = HandData::new();
    for (row, r) in rows.iter().zip(&rec.rows) {
        forward_kinematics_record(&model, &mut d, &r.record);
        for f in Finger::ALL {
            let p = d.tip(f);
            let got: Vec<f64> = row[f.name()].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
            let want = [p.x, p.y, p.z];
            // Optimisation levels may round the last bit differently.
            assert!(got.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-9), "{f}: {got:?} vs {want:?}");
        }
    }
    // A profile changes the answer.
    let hand = dir.path().join("hand.json");
    write(&hand, r#"{"format":"waldo-hand/1","index":{"lengths":[90,43.5,24.7,19.7]}}"#);
    let v2 = stdout_json(&waldo(&["tips", csv.to_str().unwrap(), "--hand", hand.to_str().unwrap(), "--json"]));
    let x1 = v["rows"][0]["index"][0].as_f64().unwrap();
    let x2 = v2["rows"][0]["index"][0].as_f64().unwrap();
    assert!((x2 - x1 - 2.0).abs() < 1e-9);
}

#[test]
fn bad_inputs_fail_with_one_line_naming_the_place() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("bad.csv");
    let mut vals = vec!["0"; 22];
    vals[7] = "oops";
    write(&csv, &format!("{}\n{}\n", SENSOR_NAMES.join(","), vals.join(",")));
    let o = waldo(&["tips", csv.to_str().unwrap(), "--json"]);
    assert!(!o.status.success());
    assert!(o.stdout.is_empty());
    let line = last_stderr_line(&o);
    assert!(line.contains("bad.csv") && line.contains("line 2") && line.contains("middle_mpj"), "{line}");

    let hand = dir.path().join("hand.json");
    write(&hand, r#"{"format":"waldo-hand/1","thumb":{"lengths":[10,-40,32,28]}}"#);
    let good = dir.path().join("good.csv");
    write(&good, &format!("{}\n{}\n", SENSOR_NAMES.join(","), vec!["0"; 22].join(",")));
    let o = waldo(&["tips", good.to_str().unwrap(), "--hand", hand.to_str().unwrap(), "--json"]);
    assert!(!o.status.success());
    let line = last_stderr_line(&o);
    assert!(line.contains("hand.json") && line.contains("thumb.lengths[1]"), "{line}");

    let o = waldo(&["tips", dir.path().join("missing.csv").to_str().unwrap(), "--json"]);
    assert!(!o.status.success());
    assert!(last_stderr_line(&o).contains("missing.csv"));
}

#[test]
fn ik_round_trips_and_accepts_negative_coordinates() {
    let model = HandModel::new(HandProfile::default());
    let mut d = HandData::new();
    let mut j = HandJoints::default();
    j.fingers[1] = FingerJoints { abd: -0.12, mpj: 1.2, pij: 0.9, dij: 0.6 };
    forward_kinematics(&model, &mut d, &j);
    let t = d.tip(Finger::Middle);
    assert!(t.z < 0.0);
    let tip = format!("{},{},{}", t.x, t.y, t.z);
    for args in [
        vec!["ik", "--finger", "middle", "--tip", tip.as_str(), "--json"],
        vec!["ik", "--finger", "middle", &format!("--tip={tip}"), "--json"],
    ] {
        let v = stdout_json(&waldo(&args));
        for (k, want) in [("abd", -0.12), ("mpj", 1.2), ("pij", 0.9), ("dij", 0.6)] {
            assert!((v[k].as_f64().unwrap() - want).abs() < 1e-9, "{k}: {v}");
        }
    }
    // A point with a negative x, reachable by a strongly flexed index.
    let mut j = HandJoints::default();
    j.fingers[0] = FingerJoints { abd: 0.05, mpj: 1.6, pij: 1.5, dij: 1.0 };
    forward_kinematics(&model, &mut d, &j);
    let t = d.tip(Finger::Index);
    let v = stdout_json(&waldo(&["ik", "--finger", "index", "--tip", &format!("{},{},{}", t.x, t.y, t.z), "--json"]));
    assert!((v["pij"].as_f64().unwrap() - 1.5).abs() < 1e-9, "{v}");

    let o = waldo(&["ik", "--finger", "index", "--tip", "-5,40,-3", "--json"]);
    assert!(!o.status.success());
    assert!(o.stdout.is_empty());
    assert!(last_stderr_line(&o).contains("unreachable"), "{}", last_stderr_line(&o));
    let o = waldo(&["ik", "--finger", "elbow", "--tip", "1,2,3", "--json"]);
    assert!(!o.status.success());
    assert!(last_stderr_line(&o).contains("elbow"));
    let o = waldo(&["ik", "--finger", "index", "--tip", "1,2", "--json"]);
    assert!(!o.status.success());
}

#[test]
fn hand_init_writes_the_defaults_and_show_reads_them() {
    let dir = tempfile::tempdir().unwrap();
    let hand = dir.path().join("h.json");
    assert!(waldo(&["hand", "init", "--out", hand.to_str().unwrap()]).status.success());
    assert_eq!(HandProfile::read(&hand).unwrap(), HandProfile::default());
    let v = stdout_json(&waldo(&["hand", "show", hand.to_str().unwrap(), "--json"]));
    assert_eq!(v["format"], "waldo-hand/1");
    assert_eq!(v["middle"]["base_z"], -20.0);
}

fn zeros_csv(dir: &Path) -> String {
    let csv = dir.join("rec.csv");
    write(&csv, &format!("{}\n{}\n", SENSOR_NAMES.join(","), vec!["0.1"; 22].join(",")));
    csv.to_str().unwrap().to_string()
}

#[test]
fn overflowing_results_are_errors_not_nulls() {
    let dir = tempfile::tempdir().unwrap();
    let csv = zeros_csv(dir.path());
    let hand = dir.path().join("maxlen.json");
    write(&hand, r#"{"format":"waldo-hand/1","thumb":{"lengths":[1.7e308,1.7e308,1.7e308,1.7e308]}}"#);
    for json in [true, false] {
        let mut args = vec!["tips", &csv, "--hand", hand.to_str().unwrap()];
        if json {
            args.push("--json");
        }
        let o = waldo(&args);
        assert!(!o.status.success() && o.stdout.is_empty(), "{}", String::from_utf8_lossy(&o.stdout));
        // A bone too long to compute with is refused where it is read, the field named.
        let last = last_stderr_line(&o);
        assert!(
            last.contains("maxlen.json") && last.contains("thumb.lengths[0]") && last.contains("1.7e308"),
            "{last}"
        );
    }
    let hand2 = dir.path().join("maxlen2.json");
    write(&hand2, r#"{"format":"waldo-hand/1","index":{"lengths":[1.7e308,1.7e308,1.7e308,1.7e308]}}"#);
    for tip in ["--tip=100,40,-20", "--tip=1e308,0,0"] {
        let o = waldo(&["ik", "--finger", "index", tip, "--hand", hand2.to_str().unwrap(), "--json"]);
        assert!(!o.status.success() && o.stdout.is_empty(), "{tip}: {}", String::from_utf8_lossy(&o.stdout));
        let last = last_stderr_line(&o);
        assert!(last.starts_with("error: ") && last.contains("index"), "{tip}: {last}");
    }
}

#[test]
fn zero_lengths_work_in_the_hand_commands() {
    let dir = tempfile::tempdir().unwrap();
    let csv = zeros_csv(dir.path());
    for lengths in ["[88,43.5,0,19.7]", "[88,43.5,-0.0,19.7]", "[0,0,0,0]"] {
        let hand = dir.path().join("zero.json");
        write(
            &hand,
            &format!(r#"{{"format":"waldo-hand/1","thumb":{{"lengths":{lengths}}},"ring":{{"lengths":{lengths}}}}}"#),
        );
        let h = hand.to_str().unwrap();
        let v = stdout_json(&waldo(&["tips", &csv, "--hand", h, "--json"]));
        for f in Finger::ALL {
            assert!(
                v["rows"][0][f.name()].as_array().unwrap().iter().all(|x| x.as_f64().is_some_and(f64::is_finite)),
                "{lengths}: {v}"
            );
        }
        // IK: a solution with finite joints, or a one-line error; never a null.
        for (finger, tip) in [("ring", "--tip=120,30,-38"), ("ring", "--tip=88,0,-38"), ("thumb", "--tip=20,30,40")] {
            let o = waldo(&["ik", "--finger", finger, tip, "--hand", h, "--json"]);
            if o.status.success() {
                let v: Value = serde_json::from_slice(&o.stdout).unwrap();
                assert!(
                    v.as_object().unwrap().values().all(|x| x.as_f64().is_some_and(f64::is_finite)),
                    "{lengths} {finger}: {v}"
                );
            } else {
                let err = String::from_utf8_lossy(&o.stderr);
                assert!(err.lines().count() == 1 && err.starts_with("error: "), "{lengths} {finger}: {err}");
            }
        }
    }
    // The fingertip of a finger with every length zero sits on the base frame origin.
    let hand = dir.path().join("zero.json");
    write(&hand, r#"{"format":"waldo-hand/1","index":{"lengths":[0,0,0,0]}}"#);
    let v = stdout_json(&waldo(&["tips", &csv, "--hand", hand.to_str().unwrap(), "--json"]));
    assert_eq!(v["rows"][0]["index"], serde_json::json!([0.0, 0.0, 0.0]));
}

#[test]
fn a_missing_argument_is_named_on_one_line() {
    let o = waldo(&["hand", "init"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("required") && err.contains("--out"), "{err}");
}

#[test]
fn crlf_and_cr_recordings_give_the_files_line() {
    let dir = tempfile::tempdir().unwrap();
    let mut bad = vec!["0.1"; 22];
    bad[6] = "NaN";
    for (eol, name) in [("\n", "lf.csv"), ("\r\n", "crlf.csv"), ("\r", "cr.csv")] {
        let csv = dir.path().join(name);
        let lines = [SENSOR_NAMES.join(","), vec!["0.1"; 22].join(","), "   ".into(), bad.join(",")];
        write(&csv, &(lines.join(eol) + eol));
        let o = waldo(&["tips", csv.to_str().unwrap(), "--json"]);
        let last = last_stderr_line(&o);
        assert!(!o.status.success() && last.contains("line 4,") && last.contains(SENSOR_NAMES[6]), "{name}: {last}");
    }
}
