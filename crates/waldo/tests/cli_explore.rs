//! `waldo explore` through the built binary: the three files and the JSON document of the
//! contract on a circle with a ridge, and one-line refusals of bad input that write nothing.

use std::path::Path;
use std::process::{Command, Output};

use serde_json::Value;

fn waldo(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_waldo")).args(args).output().expect("run waldo")
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

const CIRCLE: &str = r#"{"format": "waldo-shape2d/1", "shape": "circle", "radius": 20,
  "features": [{"kind": "ridge", "angle": 1.2, "height_mm": 1.5, "width_mm": 4.0}]}"#;

#[test]
fn a_circle_is_explored_into_the_three_files_and_the_json_document() {
    let dir = tempfile::tempdir().unwrap();
    let object = dir.path().join("circle.json");
    std::fs::write(&object, CIRCLE).unwrap();
    let out = dir.path().join("run");
    let o = waldo(&["explore", "--object", s(&object), "--seed", "3", "--out", s(&out), "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    for key in ["circumnavigated", "dropped"] {
        assert!(v[key].is_boolean(), "{key}: {v}");
    }
    for key in ["phases", "skips", "slips", "recoveries"] {
        assert!(v[key].is_u64(), "{key}: {v}");
    }
    assert!(v["turned_rad"].as_f64().unwrap() < -1.0, "turned clockwise: {v}");
    assert!(v["seconds"].as_f64().unwrap() > 0.0);
    assert_eq!(v["circumnavigated"], true, "{v}");
    assert_eq!(v["dropped"], false);

    // contour.csv: x,y in the procedure's object frame, near the circle of radius 20 (the
    // ridge adds up to 1.5 mm).
    let contour = std::fs::read_to_string(out.join("contour.csv")).unwrap();
    let mut lines = contour.lines();
    assert_eq!(lines.next(), Some("x,y"));
    let radii: Vec<f64> = lines
        .map(|l| {
            let (x, y) = l.split_once(',').unwrap();
            x.parse::<f64>().unwrap().hypot(y.parse().unwrap())
        })
        .collect();
    assert!(radii.len() > 100);
    let rms = (radii.iter().map(|r| (r - 20.0).powi(2)).sum::<f64>() / radii.len() as f64).sqrt();
    assert!(rms < 2.0, "radial RMS {rms} mm");

    // features.json: the ridge near its crest (angle 1.2 rad, radius 21.5 mm).
    let features: Value = serde_json::from_str(&std::fs::read_to_string(out.join("features.json")).unwrap()).unwrap();
    let list = features.as_array().unwrap();
    assert!(list.iter().all(|f| f["kind"] == "ridge" && f["position"].as_array().map_or(false, |p| p.len() == 2)));
    let crest = (21.5 * 1.2f64.cos(), 21.5 * 1.2f64.sin());
    assert!(
        list.iter().any(|f| {
            let p = f["position"].as_array().unwrap();
            (p[0].as_f64().unwrap() - crest.0).hypot(p[1].as_f64().unwrap() - crest.1) < 4.0
        }),
        "{features}"
    );

    // phases.csv: t,phase,event; phases 1 to 3, only the contract's events, time not going
    // back, ending in done.
    let phases = std::fs::read_to_string(out.join("phases.csv")).unwrap();
    let mut rows = phases.lines();
    assert_eq!(rows.next(), Some("t,phase,event"));
    let mut last_t = 0.0;
    let mut last_event = String::new();
    let mut count = 0;
    for row in rows {
        let f: Vec<&str> = row.split(',').collect();
        let t: f64 = f[0].parse().unwrap();
        assert!(t >= last_t, "{row}");
        last_t = t;
        assert!(["1", "2", "3"].contains(&f[1]), "{row}");
        assert!(["workspace", "unstable", "skip", "slip", "recovered", "dropped", "done"].contains(&f[2]), "{row}");
        last_event = f[2].to_string();
        count += 1;
    }
    assert_eq!(last_event, "done");
    assert!(count >= 4);

    // The same seed, the same run.
    let again = waldo(&["explore", "--object", s(&object), "--seed", "3", "--json"]);
    assert_eq!(again.stdout, o.stdout);
    // Without --json, one line.
    let text = waldo(&["explore", "--object", s(&object), "--seed", "3"]);
    assert!(String::from_utf8_lossy(&text.stdout).contains("circumnavigated"));
}

#[test]
fn bad_input_is_one_line_naming_the_file_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let bad = dir.path().join("shape.json");
    std::fs::write(&bad, r#"{"format": "waldo-shape2d/1", "shape": "polygon", "vertices": [[0,0],[0,10],[10,0]]}"#)
        .unwrap();
    let o = waldo(&["explore", "--object", s(&bad), "--out", s(&out)]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("shape.json: field `vertices`: not convex and counter-clockwise"), "{err}");
    assert!(!out.exists());
    let missing = waldo(&["explore", "--object", s(&dir.path().join("none.json"))]);
    assert!(!missing.status.success());
    assert!(String::from_utf8_lossy(&missing.stderr).contains("none.json"));
    std::fs::write(&bad, CIRCLE).unwrap();
    let robot = waldo(&["explore", "--object", s(&bad), "--robot", "dexter"]);
    assert!(!robot.status.success());
    assert!(
        String::from_utf8_lossy(&robot.stderr).contains("three joints"),
        "{}",
        String::from_utf8_lossy(&robot.stderr)
    );
    // A view's speed that is not a speed is refused before the view starts or anything
    // is written; --session needs a folder to write into.
    for speed in ["0", "-1", "nan", "1e9"] {
        let o = waldo(&["explore", "--object", s(&bad), "--out", s(&out), "--view", "--view-speed", speed]);
        assert!(!o.status.success(), "{speed}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(err.contains("--view-speed"), "{err}");
        assert!(!out.exists());
    }
    let o = waldo(&["explore", "--object", s(&bad), "--session"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--out"), "{}", String::from_utf8_lossy(&o.stderr));
}

/// A child process killed and reaped however the test ends.
struct Reaped(std::process::Child);

impl Drop for Reaped {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn http_get(addr: &str, path: &str) -> Value {
    use std::io::{Read, Write};
    let mut s = std::net::TcpStream::connect(addr).unwrap();
    write!(s, "GET {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n").unwrap();
    let mut text = String::new();
    s.read_to_string(&mut text).unwrap();
    assert!(text.starts_with("HTTP/1.1 200"), "{}", text.lines().next().unwrap_or(""));
    serde_json::from_str(&text[text.find("\r\n\r\n").unwrap() + 4..]).unwrap()
}

/// `waldo explore --view`: the live view's address on stderr, the run's session served
/// while it grows and finished when the run is over (the fingers, the true outline, the
/// outline measured, the phases), the report printed as without the view; the command
/// then serves on until stopped. `--session` writes the same run into DIR, which
/// `waldo view DIR` reads.
#[test]
fn an_exploration_is_served_live_and_written_for_the_view() {
    use std::io::BufRead;
    let dir = tempfile::tempdir().unwrap();
    let object = dir.path().join("circle.json");
    std::fs::write(&object, r#"{"format": "waldo-shape2d/1", "shape": "circle", "radius": 20}"#).unwrap();
    let out = dir.path().join("run");
    let args = ["explore", "--object", s(&object), "--thesis", "--json"];
    let plain = waldo(&args);
    assert!(plain.status.success(), "{}", String::from_utf8_lossy(&plain.stderr));
    let mut child = Reaped(
        Command::new(env!("CARGO_BIN_EXE_waldo"))
            .args(args)
            .args(["--view", "--view-port", "0", "--view-speed", "20", "--out", s(&out), "--session"])
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap(),
    );
    let mut err = std::io::BufReader::new(child.0.stderr.take().unwrap());
    let mut line = String::new();
    err.read_line(&mut line).unwrap();
    let url = line.trim().strip_prefix("live view: ").unwrap_or_else(|| panic!("{line:?}")).to_string();
    let addr = url.trim_start_matches("http://").trim_end_matches('/').to_string();
    // Polled while the run goes on, as the page does.
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(300);
    let (mut live_seen, mut total) = (false, 0);
    let last = loop {
        let v = http_get(&addr, &format!("/session.json?since={total}"));
        assert_eq!(v["first"], total);
        total = v["total"].as_u64().unwrap() as usize;
        if v["done"] == true {
            break v;
        }
        live_seen |= total > 0;
        assert!(std::time::Instant::now() < deadline, "the run did not end");
        std::thread::sleep(std::time::Duration::from_millis(50));
    };
    line.clear();
    err.read_line(&mut line).unwrap();
    assert!(line.contains("the run is over; still serving"), "{line:?}");
    assert!(live_seen, "the session was served while it grew");
    let v = http_get(&addr, "/session.json?since=0");
    assert_eq!(v["object"]["shape"], "outline");
    assert_eq!(v["robot"]["name"], "explorer");
    assert!(v["robot"]["palm"].is_array());
    let frames = v["frames"].as_array().unwrap();
    assert_eq!(frames.len(), total);
    assert!(frames.iter().all(|f| f["robot"].as_array().map_or(false, |r| r.len() == 2)));
    assert!(frames.iter().all(|f| f["robot_object"].is_array() && f["robot_estimate"].is_array()));
    let report: Value = serde_json::from_slice(&plain.stdout).unwrap();
    let seconds = report["seconds"].as_f64().unwrap();
    // 30 frames a second of the wall clock, at 20 simulated seconds a second, from t = 0;
    // then the end, and the ridges found.
    let expected = (seconds * 30.0 / 20.0).floor() + 3.0;
    assert!((frames.len() as f64 - expected).abs() <= 1.0, "{} frames of {seconds} s", frames.len());
    let measured = |frames: &[Value]| -> usize {
        frames.iter().map(|f| f["measured"].as_array().map_or(0, |m| m.len() / 2)).sum()
    };
    assert_eq!(measured(frames), report["points"].as_u64().unwrap() as usize, "the whole outline measured, once");
    let label = frames.last().unwrap()["label"].as_str().unwrap();
    assert!(label.starts_with("done") || label.starts_with("ended"), "{label}");
    let ridges = report_ridges(&plain);
    assert!(label.ends_with(&format!("{ridges} ridge{} found", if ridges == 1 { "" } else { "s" })), "{label}");
    assert_eq!(frames.last().unwrap()["features"].as_array().map_or(0, |f| f.len() / 2), ridges);
    let _ = last;
    // Stopped (the test's Ctrl-C): the report is the one without the view, and the
    // contract's three files and session.json are there.
    let _ = child.0.kill();
    let o = child.0.wait_with_output_after_kill();
    assert_eq!(o, String::from_utf8_lossy(&plain.stdout));
    for f in ["contour.csv", "features.json", "phases.csv", "session.json"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let export = dir.path().join("export.json");
    let o = waldo(&["view", s(&out), "--export", s(&export)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let e: Value = serde_json::from_str(&std::fs::read_to_string(&export).unwrap()).unwrap();
    let written = e["frames"].as_array().unwrap();
    // 30 frames a simulated second.
    let expected = (seconds * 30.0).floor() + 3.0;
    assert!((written.len() as f64 - expected).abs() <= 1.0, "{} frames of {seconds} s", written.len());
    assert_eq!(measured(written), measured(frames));
    assert_eq!(written.last().unwrap()["label"], frames.last().unwrap()["label"]);
    assert_eq!(e["object"], v["object"]);
}

fn report_ridges(o: &Output) -> usize {
    serde_json::from_slice::<Value>(&o.stdout).unwrap()["ridges"].as_u64().unwrap() as usize
}

trait AfterKill {
    fn wait_with_output_after_kill(&mut self) -> String;
}

impl AfterKill for std::process::Child {
    fn wait_with_output_after_kill(&mut self) -> String {
        use std::io::Read;
        let _ = self.wait();
        let mut s = String::new();
        self.stdout.take().unwrap().read_to_string(&mut s).unwrap();
        s
    }
}
