//! `waldo teleop` through the built binary: the report, the log's header and physics,
//! feedback off, the object file's errors, the glove's syntax, the experiments.

use std::path::Path;
use std::process::{Command, Output};
use std::time::Duration;

use serde_json::Value;

fn waldo(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_waldo")).args(args).output().expect("run waldo")
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

const HEADER: &str = "t,glove_t,cmd_left_x,cmd_left_y,cmd_right_x,cmd_right_y,pos_left_x,pos_left_y,pos_right_x,pos_right_y,force_left_x,force_left_y,force_right_x,force_right_y,render_thumb,render_middle,delivered_thumb,delivered_middle";

/// The log's rows as numbers by column name.
fn read_log(p: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(p).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines.map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect()).collect();
    (header, rows)
}

fn col(header: &[String], name: &str) -> usize {
    header.iter().position(|h| h == name).unwrap()
}

/// The least-squares slope (N/m) of a fingertip's sensed force against its command's
/// offset from it, over the rows in contact.
fn impedance_slope(header: &[String], rows: &[Vec<f64>], side: &str) -> f64 {
    let (f, c, p) = (
        col(header, &format!("force_{side}_x")),
        col(header, &format!("cmd_{side}_x")),
        col(header, &format!("pos_{side}_x")),
    );
    let (mut num, mut den) = (0.0, 0.0);
    for r in rows.iter().filter(|r| r[f].abs() > 0.5) {
        num += r[f] * (r[c] - r[p]);
        den += (r[c] - r[p]).powi(2);
    }
    num / den * 1e3
}

/// The least-squares slope (N/m) of the right fingertip's force against the squeeze of a
/// block `width` wide between fingertips of radius `tip`.
fn squeeze_slope(header: &[String], rows: &[Vec<f64>], width: f64, tip: f64) -> f64 {
    let (fr, cl, cr) = (col(header, "force_right_x"), col(header, "cmd_left_x"), col(header, "cmd_right_x"));
    let (mut num, mut den) = (0.0, 0.0);
    for r in rows {
        let squeeze = width - (r[cr] - r[cl] - 2.0 * tip);
        if -r[fr] > 0.5 && squeeze > 0.0 {
            num += -r[fr] * squeeze;
            den += squeeze * squeeze;
        }
    }
    num / den * 1e3
}

#[test]
fn a_soft_block_squeezed_by_the_simulated_wearer() {
    let dir = tempfile::tempdir().unwrap();
    let obj = dir.path().join("foam.json");
    std::fs::write(
        &obj,
        r#"{"format": "waldo-teleop-object/1", "shape": "block", "width_mm": 75, "stiffness_n_per_m": 150, "position_mm": [0, 150]}"#,
    )
    .unwrap();
    let log = dir.path().join("log.csv");
    let o = waldo(&["teleop", "--object", s(&obj), "--seconds", "6", "--log", s(&log), "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["ticks"], 6000);
    assert_eq!(v["servo_hz"], 1000.0);
    assert_eq!(v["impedance_n_per_m"], 525.0);
    for k in ["p50", "p99", "max"] {
        assert!(v["latency_ms"][k].as_f64().unwrap() <= 1.0, "{v}");
    }
    let (header, rows) = read_log(&log);
    assert_eq!(header[..18].join(","), HEADER);
    assert_eq!(rows.len(), 6000);
    assert!(rows.iter().all(|r| r.iter().all(|x| x.is_finite())));
    let (rt, dt) = (col(&header, "render_thumb"), col(&header, "delivered_thumb"));
    assert!(rows.iter().all(|r| (0.0..=12.0).contains(&r[rt]) && (0.0..=12.0).contains(&r[dt])));
    // The person squeezed: forces were felt and rendered.
    let max_force = v["max_force_n"].as_f64().unwrap();
    assert!(max_force > 1.0 && max_force < 12.0, "{max_force}");
    assert!(rows.iter().any(|r| r[rt] > 1.0));
    // In contact, force/(cmd − pos) is the stiffness (a least-squares slope over the
    // rows in contact, each fingertip).
    for side in ["left", "right"] {
        let k = impedance_slope(&header, &rows, side);
        assert!((k - 525.0).abs() < 0.03 * 525.0, "{side}: {k} N/m");
    }
    // The squeeze against the commanded surface distance is three springs in series:
    // 1/(1/525 + 1/150 + 1/525) N/m, not the rigid block's two.
    let k = squeeze_slope(&header, &rows, 75.0, 10.0);
    let series = 1.0 / (2.0 / 525.0 + 1.0 / 150.0);
    assert!((k - series).abs() < 0.05 * series, "{k} N/m against {series}");
}

/// The Ch. 3 robot (three joints a finger, 8 mm tips) as the teleoperated robot: the
/// simulated wearer squeezes a 60 mm foam block 40 mm above its palm; in contact the
/// sensed force is the impedance law, and the squeeze three springs in series.
#[test]
fn the_three_joint_robot_squeezes_a_soft_block() {
    let dir = tempfile::tempdir().unwrap();
    let obj = dir.path().join("foam.json");
    std::fs::write(
        &obj,
        r#"{"format": "waldo-teleop-object/1", "shape": "block", "width_mm": 60, "stiffness_n_per_m": 150, "position_mm": [0, 40]}"#,
    )
    .unwrap();
    let log = dir.path().join("log.csv");
    let o =
        waldo(&["teleop", "--robot", "explorer", "--object", s(&obj), "--seconds", "6", "--log", s(&log), "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!((v["robot"].as_str(), v["ticks"].as_u64()), (Some("explorer"), Some(6000)), "{v}");
    let (header, rows) = read_log(&log);
    assert!(rows.iter().all(|r| r.iter().all(|x| x.is_finite())));
    let max_force = v["max_force_n"].as_f64().unwrap();
    assert!(max_force > 1.0 && max_force < 12.0, "{max_force}");
    for side in ["left", "right"] {
        let k = impedance_slope(&header, &rows, side);
        assert!((k - 525.0).abs() < 0.03 * 525.0, "{side}: {k} N/m");
    }
    let k = squeeze_slope(&header, &rows, 60.0, 8.0);
    let series = 1.0 / (2.0 / 525.0 + 1.0 / 150.0);
    assert!((k - series).abs() < 0.05 * series, "{k} N/m against {series}");
    // A robot waldo does not teleoperate: one line naming the choices.
    let o = waldo(&["teleop", "--robot", "allegro", "--seconds", "1"]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && e.contains("`dexter` or `explorer`") && e.trim().lines().count() == 1, "{e}");
}

#[test]
fn feedback_off_renders_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log.csv");
    let o = waldo(&["teleop", "--feedback", "off", "--seconds", "4", "--log", s(&log), "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (header, rows) = read_log(&log);
    for c in ["render_thumb", "render_middle", "delivered_thumb", "delivered_middle"] {
        let k = col(&header, c);
        assert!(rows.iter().all(|r| r[k] == 0.0), "{c}");
    }
    // Without feeling the block, the wearer pinches hard.
    let fx = col(&header, "force_right_x");
    assert!(rows.iter().any(|r| r[fx].abs() > 5.0));
}

#[test]
fn bad_input_is_one_line_naming_the_file_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let obj = dir.path().join("bad.json");
    std::fs::write(&obj, r#"{"format": "waldo-teleop-object/1", "shape": "block", "width_mm": -3}"#).unwrap();
    let log = dir.path().join("never.csv");
    let o = waldo(&["teleop", "--object", s(&obj), "--log", s(&log)]);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("bad.json") && e.contains("width_mm") && e.trim().lines().count() == 1, "{e}");
    assert!(!log.exists());
    let o = waldo(&["teleop", "--glove", "serial:/nonexistent/ttyUSB9"]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && e.contains("/nonexistent/ttyUSB9") && e.trim().lines().count() == 1, "{e}");
    let o = waldo(&["teleop", "--glove", "serial:/dev/ttyUSB9@fast"]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && e.contains("baud") && e.trim().lines().count() == 1, "{e}");
    let o = waldo(&["teleop", "--glove", "file:/nonexistent/rec.csv"]);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("rec.csv"));
    // A recording with a bad value is refused whole, naming its line and column.
    let rec = dir.path().join("bad_rec.csv");
    let mut csv = String::from("t,thumb_rotation,thumb_mpj,thumb_ij,thumb_index_abduction,index_mpj,index_pij,index_dij,middle_mpj,middle_pij,middle_dij,middle_index_abduction,ring_mpj,ring_pij,ring_dij,ring_middle_abduction,pinky_mpj,pinky_pij,pinky_dij,pinky_ring_abduction,palm_arch,wrist_pitch,wrist_yaw\n");
    for k in 0..6 {
        let v = if k == 4 { "abc".to_string() } else { "0.3".to_string() };
        csv.push_str(&format!("{},0.3,0.3,{v}{}\n", k as f64 / 100.0, ",0.3".repeat(19)));
    }
    std::fs::write(&rec, csv).unwrap();
    let o = waldo(&["teleop", "--glove", &format!("file:{}", s(&rec)), "--seconds", "0.5", "--log", s(&log)]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && e.contains("bad_rec.csv") && e.contains("line 6") && e.contains("thumb_ij"), "{e}");
    assert!(e.trim().lines().count() == 1 && !log.exists(), "{e}");
    let o = waldo(&["teleop", "--seconds", "nan"]);
    assert!(!o.status.success());
    let o = waldo(&["teleop", "--seconds", "1", "--log", "/nonexistent/folder/run.csv"]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && e.contains("run.csv") && e.trim().lines().count() == 1, "{e}");
    // Nothing but the inputs and the finished log is left in the folder.
    let log = dir.path().join("run.csv");
    let o = waldo(&["teleop", "--seconds", "1", "--log", s(&log)]);
    assert!(o.status.success());
    let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names.len(), 3, "{names:?}");
}

/// The sensor bytes of a hand held still, thumb and middle finger apart: the nominal map
/// of docs/devices.md, s = (b − 1)·π/508, about 0.3 rad at every flexion.
fn still_hand() -> Vec<u8> {
    vec![50; 22]
}

#[test]
fn a_glove_on_a_serial_port_drives_the_robot_and_an_unplug_stops_the_run_cleanly() {
    use waldo_device::{EmulatorOptions, GloveEmulator, Item, Then};
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("serial.csv");
    // Two seconds of records at 200 per second; the run takes one.
    let script = (0..400).map(|_| Item::Record(still_hand())).collect();
    let emu =
        GloveEmulator::start(EmulatorOptions { sensors: 22, rate_hz: 200.0, script, then: Then::Silence }).unwrap();
    let glove = format!("serial:{}", emu.path().display());
    let o = waldo(&["teleop", "--glove", &glove, "--seconds", "1", "--log", s(&log), "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["ticks"], 1000);
    // Records arrive on the host's clock at 200/s: about 200 are used in a second.
    let records = v["glove_records"].as_u64().unwrap();
    assert!((150..=260).contains(&records), "{records}");
    let (header, rows) = read_log(&log);
    let g = col(&header, "glove_t");
    assert!(rows.windows(2).all(|w| w[1][g] >= w[0][g]));
    assert!(rows.last().unwrap()[g] > 0.5, "the glove's time advanced");
    assert!(rows.iter().flatten().all(|x| x.is_finite()));
    drop(emu);

    // Unplugged after half a second: one line naming the port, and no log left.
    let mut script: Vec<Item> = (0..100).map(|_| Item::Record(still_hand())).collect();
    script.push(Item::Unplug);
    let emu =
        GloveEmulator::start(EmulatorOptions { sensors: 22, rate_hz: 200.0, script, then: Then::Silence }).unwrap();
    let glove = format!("serial:{}", emu.path().display());
    let gone = dir.path().join("unplugged.csv");
    let o = waldo(&["teleop", "--glove", &glove, "--seconds", "2", "--reconnect", "0.5", "--log", s(&gone)]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && e.contains("unplugged") && e.trim().lines().count() == 1, "{e}");
    assert!(!gone.exists());
    drop(emu);

    // Unplugged for 0.6 s and back: the robot is held through the gap, and the run goes on.
    let mut script: Vec<Item> = (0..100).map(|_| Item::Record(still_hand())).collect();
    script.push(Item::Unplug);
    script.push(Item::Replug { after: Duration::from_millis(600) });
    script.extend((0..400).map(|_| Item::Record(still_hand())));
    let emu =
        GloveEmulator::start(EmulatorOptions { sensors: 22, rate_hz: 200.0, script, then: Then::Silence }).unwrap();
    let glove = format!("serial:{}", emu.path().display());
    let o = waldo(&["teleop", "--glove", &glove, "--seconds", "1.5", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["holds"].as_u64().unwrap() >= 1 && v["hold_ticks"].as_u64().unwrap() >= 300, "{v}");
    assert_eq!(emu.log().replugs, 1);
}

#[test]
fn the_size_experiment_reports_every_difference() {
    let o = waldo(&["teleop", "experiment", "size", "--operators", "1", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    let rows = v["rows"].as_array().unwrap();
    let diffs: Vec<f64> = rows.iter().map(|r| r["difference_percent"].as_f64().unwrap()).collect();
    assert_eq!(diffs, [17.0, 13.0, 10.0, 7.0, 3.0]);
    assert!(rows.iter().all(|r| r["trials"] == 2));
}

/// Knob turning: twelve trials of one operator in the pattern AAAA-BBBB-AA-BB, six in
/// each condition, the best runs and their ratio, the summary's interval about its mean.
#[test]
fn the_knob_experiment_times_twelve_trials() {
    let o = waldo(&["teleop", "experiment", "knob", "--operators", "1", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["experiment"], "knob");
    let s = &v["subjects"][0];
    let trials = s["trials"].as_array().unwrap();
    assert_eq!(trials.len(), 12);
    let on: Vec<bool> = trials.iter().map(|t| t["feedback"].as_bool().unwrap()).collect();
    let a = on[0];
    assert_eq!(on, [a, a, a, a, !a, !a, !a, !a, a, a, !a, !a]);
    for t in trials {
        assert!(t["seconds"].as_f64().map_or(true, |x| x > 0.0 && x < 90.0), "{t}");
        assert_eq!(t["seconds"].is_null(), t["failure"].is_string(), "{t}");
    }
    let sum = &v["summary"];
    assert_eq!((sum["trials_on"].as_u64(), sum["trials_off"].as_u64()), (Some(6), Some(6)));
    // This operator turns the knob in both conditions (docs/teleoperation.md: operator 1
    // of seed 1, best 21.8 s with feedback and 17.4 s without).
    assert_eq!(sum["with_ratio"], 1, "{v}");
    let r = s["ratio"].as_f64().unwrap();
    let want = s["best_off_s"].as_f64().unwrap() / s["best_on_s"].as_f64().unwrap();
    assert!((r - want).abs() < 1e-12);
    assert_eq!(sum["mean_ratio"].as_f64(), Some(r));
    assert_eq!(sum["ratio_ci95"][0].as_f64(), Some(r), "one operator: no spread");
}

/// A person's experiment, with a recording standing in for the hand and the answers on
/// stdin: the prompts go to stderr, the JSON to stdout; an answer that is not 1 or 2 is
/// asked again; the run fails with one line when the answers end; `--interactive` needs
/// a person's glove and refuses `--operators`.
#[test]
fn the_stiffness_experiment_with_a_person_reads_the_answers() {
    use std::io::Write;
    use std::process::Stdio;
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("person.csv");
    let mut csv = String::from("t,thumb_rotation,thumb_mpj,thumb_ij,thumb_index_abduction,index_mpj,index_pij,index_dij,middle_mpj,middle_pij,middle_dij,middle_index_abduction,ring_mpj,ring_pij,ring_dij,ring_middle_abduction,pinky_mpj,pinky_pij,pinky_dij,pinky_ring_abduction,palm_arch,wrist_pitch,wrist_yaw\n");
    for k in 0..300 {
        let mut row = vec![format!("{}", k as f64 / 100.0)];
        row.extend((0..22).map(|j| format!("{}", 0.2 + 0.01 * j as f64)));
        csv.push_str(&row.join(","));
        csv.push('\n');
    }
    std::fs::write(&rec, csv).unwrap();
    let glove = format!("file:{}", s(&rec));
    let run = |input: &str| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_waldo"))
            .args(["teleop", "experiment", "stiffness", "--interactive", "--glove", &glove, "--json"])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        c.stdin.take().unwrap().write_all(input.as_bytes()).unwrap();
        c.wait_with_output().unwrap()
    };
    let o = run("\n1\nmaybe\n2\n1\n2\n");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!((v["experiment"].as_str(), v["interactive"].as_bool()), (Some("stiffness"), Some(true)));
    assert_eq!(v["result"]["trials"], 4);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("middle finger") && err.contains("softer") && err.contains("answer 1 or 2"), "{err}");
    let o = run("\n1\n");
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.lines().last().unwrap().contains("the input ended"), "{err}");
    let o = waldo(&["teleop", "experiment", "size", "--interactive"]);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("--glove"));
    let o = waldo(&["teleop", "experiment", "size", "--interactive", "--glove", "sim"]);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("person"));
    let o = waldo(&["teleop", "experiment", "size", "--interactive", "--glove", &glove, "--operators", "2"]);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("--operators"));
    let o = waldo(&["teleop", "experiment", "size", "--glove", &glove]);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("--interactive"));
}

/// Block stacking on one operator: twelve trials in the thesis's pattern, six with
/// feedback and six without, each a complete tower in a plausible time, the ratio of
/// the best runs and its interval in the summary.
#[test]
fn the_stacking_experiment_reports_best_runs_and_the_ratio() {
    let o = waldo(&["teleop", "experiment", "stacking", "--operators", "1", "--seed", "2", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        (v["experiment"].as_str(), v["operators"].as_u64(), v["seed"].as_u64()),
        (Some("stacking"), Some(1), Some(2))
    );
    let s = &v["subjects"][0];
    let trials = s["trials"].as_array().unwrap();
    assert_eq!(trials.len(), 12);
    let first = s["first_feedback"].as_bool().unwrap();
    let on: Vec<bool> = trials.iter().map(|t| t["feedback"].as_bool().unwrap()).collect();
    let a = [true, true, true, true, false, false, false, false, true, true, false, false];
    assert_eq!(on, a.map(|x| x == first));
    for t in trials {
        let secs = t["seconds"].as_f64().unwrap_or_else(|| panic!("{t}"));
        assert!((30.0..80.0).contains(&secs), "{t}");
    }
    let (b_on, b_off) = (s["best_on_s"].as_f64().unwrap(), s["best_off_s"].as_f64().unwrap());
    assert!((s["ratio"].as_f64().unwrap() - b_off / b_on).abs() < 1e-12);
    let sum = &v["summary"];
    assert_eq!((sum["trials_on"].as_u64(), sum["trials_off"].as_u64()), (Some(6), Some(6)));
    assert_eq!(sum["mean_ratio"], s["ratio"]);
    let ci = sum["ratio_ci95"].as_array().unwrap();
    assert_eq!(ci[0], ci[1], "one subject: the interval is the point");
    let o = waldo(&["teleop", "experiment", "stacking", "--operators", "1"]);
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("mean time ratio") && text.contains("failed trials:"), "{text}");
}
