//! Bad input through the built binary: every case ends quickly with one line on stderr
//! that names the faulty input, leaves no partial output, and never exits 101 (a panic).

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// Run waldo, killing it (and failing the test) if it runs for more than 20 s: a hang
/// must fail, not stall the suite.
fn waldo(args: &[&str]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_waldo"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run waldo");
    let start = Instant::now();
    while child.try_wait().expect("wait for waldo").is_none() {
        if start.elapsed() > Duration::from_secs(20) {
            let _ = child.kill();
            panic!("waldo {args:?} still running after 20 s");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    child.wait_with_output().expect("waldo's output")
}

/// The last line of stderr, after checking that the command failed as a user error: exit
/// 1 (never 101), nothing on stdout, and that line an `error: ` line.
fn refused(o: &Output) -> String {
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(1), "exit {:?}; stderr: {err}", o.status.code());
    assert!(o.stdout.is_empty(), "stdout: {}", String::from_utf8_lossy(&o.stdout));
    let last = err.lines().last().unwrap_or_default().to_string();
    assert!(last.starts_with("error: ") && !err.contains("panicked"), "{err}");
    last
}

/// A finished demo folder, made once for every test of this file.
fn demo() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        // Under the target's own scratch folder, not the system's: nothing is left behind.
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("bad-input-demo");
        let o = waldo(&["demo", "--out", dir.to_str().unwrap(), "--json"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        dir
    })
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `file` of the demo folder with its JSON changed by `edit`, written into `dir`.
fn edited_json(dir: &Path, file: &str, edit: impl FnOnce(&mut serde_json::Value)) -> PathBuf {
    let mut v: serde_json::Value = serde_json::from_slice(&std::fs::read(demo().join(file)).unwrap()).unwrap();
    edit(&mut v);
    let p = dir.join(file);
    std::fs::write(&p, serde_json::to_string(&v).unwrap()).unwrap();
    p
}

#[test]
fn solvers_meet_extreme_values_with_an_error_not_a_hang() {
    let dir = tempfile::tempdir().unwrap();
    let prog = edited_json(dir.path(), "demo_sphere_program.json", |v| v["object"]["radius"] = 1e308.into());
    let out = dir.path().join("run.json");
    let last = refused(&waldo(&["execute", s(&prog), "--out", s(&out)]));
    assert!(last.contains("object.radius") && last.contains("1e308"), "{last}");
    assert!(!out.exists());
    let scene = edited_json(dir.path(), "demo_sphere_scene.json", |v| {
        v["object"] = serde_json::json!({"shape": "ellipsoid", "radii": [25, 1e-300, 25]})
    });
    let traj = dir.path().join("t.csv");
    let last = refused(&waldo(&["track", s(&demo().join("demo_sphere.csv")), "--scene", s(&scene), "--out", s(&traj)]));
    assert!(last.contains("object.radii[1]"), "{last}");
    assert!(!traj.exists());
    let prog =
        edited_json(dir.path(), "demo_sphere_program.json", |v| v["object"]["demonstrated"][1][0] = 1e200.into());
    let last = refused(&waldo(&["execute", s(&prog), "--out", s(&out)]));
    assert!(last.contains("object.demonstrated[1]"), "{last}");
}

#[test]
fn a_failing_standard_output_is_not_a_panic() {
    // A full disk: one line saying so, exit 1.
    let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_waldo")).args(["hand", "show"]).stdout(full).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.trim_end().ends_with("No space left on device (os error 28)") && !err.contains("panicked"), "{err}");
    // A reader that goes away: the command ends quietly.
    let mut child = Command::new(env!("CARGO_BIN_EXE_waldo"))
        .args(["tips", s(&demo().join("calibration.csv"))])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = [0u8; 16];
    child.stdout.as_mut().unwrap().read_exact(&mut first).unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(o.stderr.is_empty(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn profiles_out_of_range_are_refused_where_they_are_read() {
    let dir = tempfile::tempdir().unwrap();
    type Edit = fn(&mut serde_json::Value);
    let cases: [(&str, Edit); 5] = [
        ("thumb.gain.tr", |v| v["thumb"]["gain"]["tr"] = (-1e308).into()),
        ("index.offset.mpj", |v| v["index"]["offset"]["mpj"] = 1e308.into()),
        ("(lengths)", |v| {
            for f in ["thumb", "index", "middle", "ring", "pinky"] {
                v[f]["lengths"] = serde_json::json!([0, 0, 0, 0]);
            }
        }),
        ("(gains)", |v| {
            for f in ["thumb", "index", "middle", "ring", "pinky"] {
                for (_, g) in v[f]["gain"].as_object_mut().unwrap().iter_mut() {
                    *g = 0.into();
                }
            }
        }),
        ("ring.lengths[1]", |v| v["ring"]["lengths"][1] = 1e200.into()),
    ];
    for (field, edit) in cases {
        let hand = edited_json(dir.path(), "hand.json", edit);
        let last = refused(&waldo(&["hand", "show", s(&hand)]));
        assert!(last.contains("hand.json") && last.contains(field), "{field}: {last}");
        let out = dir.path().join("fit.json");
        let last =
            refused(&waldo(&["calibrate", s(&demo().join("calibration.csv")), "--well", s(&hand), "--out", s(&out)]));
        assert!(last.contains(field), "{field}: {last}");
        assert!(!out.exists());
    }
}

#[test]
fn failed_runs_leave_no_partial_output() {
    let dir = tempfile::tempdir().unwrap();
    // An unknown demonstration is refused before any work.
    let out = dir.path().join("demo");
    let start = Instant::now();
    let last = refused(&waldo(&["demo", "--out", s(&out), "--demonstration", "juggling"]));
    assert!(last.contains("juggling") && start.elapsed() < Duration::from_secs(2), "{last}");
    assert!(!out.exists());
    // Plots of a folder whose program is broken: no plot at all, not the first few.
    let folder = dir.path().join("folder");
    std::fs::create_dir(&folder).unwrap();
    for f in ["calibration.csv", "separation_report.json", "hand.json", "demo_sphere.csv", "demo_sphere_truth.csv"] {
        std::fs::copy(demo().join(f), folder.join(f)).unwrap();
    }
    std::fs::write(folder.join("demo_sphere_program.json"), "{\"robot\": \"dexter\"").unwrap();
    let plots = dir.path().join("plots");
    let last = refused(&waldo(&["view", s(&folder), "--plots", s(&plots)]));
    assert!(last.contains("demo_sphere_program.json"), "{last}");
    assert!(!plots.exists());
    // A file where the output folder should be is refused at once.
    std::fs::write(dir.path().join("a-file"), "x").unwrap();
    let last = refused(&waldo(&["simulate", "--out", s(&dir.path().join("a-file/sub"))]));
    assert!(last.contains("a-file"), "{last}");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2, "nothing else was written");
}

#[test]
fn bad_records_and_descriptions_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    // A recording whose time goes back.
    let text = std::fs::read_to_string(demo().join("demo_sphere.csv")).unwrap();
    let mut lines: Vec<String> = text.lines().take(20).map(str::to_string).collect();
    let t_col = lines[0].split(',').position(|c| c == "t").unwrap();
    let mut row: Vec<String> = lines[6].split(',').map(str::to_string).collect();
    row[t_col] = "0".into();
    lines[6] = row.join(",");
    let back = dir.path().join("back.csv");
    std::fs::write(&back, lines.join("\n") + "\n").unwrap();
    let traj = dir.path().join("t.csv");
    let last =
        refused(&waldo(&["track", s(&back), "--scene", s(&demo().join("demo_sphere_scene.json")), "--out", s(&traj)]));
    assert!(last.contains("back.csv") && last.contains("line 7") && last.contains("goes back"), "{last}");
    assert!(!traj.exists());
    // A trajectory with a repeated row is the trajectory's fault, not the program's.
    let text = std::fs::read_to_string(demo().join("demo_sphere_tracked.csv")).unwrap();
    let mut lines: Vec<&str> = text.lines().take(10).collect();
    lines.insert(3, lines[2]);
    let dup = dir.path().join("dup.csv");
    std::fs::write(&dup, lines.join("\n") + "\n").unwrap();
    let prog = dir.path().join("p.json");
    let last = refused(&waldo(&[
        "plan",
        s(&dup),
        "--scene",
        s(&demo().join("demo_sphere_scene.json")),
        "--demo",
        s(&demo().join("demo_sphere.csv")),
        "--out",
        s(&prog),
    ]));
    assert!(last.contains("dup.csv") && last.contains("row 3"), "{last}");
    assert!(!prog.exists());
    // Robots with a negative force range or no servo rate.
    let robot =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../waldo-robot/robots/dexter.json"))
            .unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&robot).unwrap();
    v["force_sensor"]["max_n"] = (-1.0).into();
    let bad = dir.path().join("robot.json");
    std::fs::write(&bad, v.to_string()).unwrap();
    let last = refused(&waldo(&["execute", s(&demo().join("demo_sphere_program.json")), "--robot", s(&bad)]));
    assert!(last.contains("robot.json") && last.contains("force_sensor.max_n"), "{last}");
    v["force_sensor"]["max_n"] = 5.0.into();
    v["servo_hz"] = 0.into();
    std::fs::write(&bad, v.to_string()).unwrap();
    let last = refused(&waldo(&["execute", s(&demo().join("demo_sphere_program.json")), "--robot", s(&bad)]));
    assert!(last.contains("servo_hz"), "{last}");
    // --rods with no rod rows.
    let out = dir.path().join("fit.json");
    let last = refused(&waldo(&[
        "calibrate",
        s(&demo().join("calibration.csv")),
        "--rods",
        s(&demo().join("demo_sphere.csv")),
        "--out",
        s(&out),
    ]));
    assert!(last.contains("demo_sphere.csv") && last.contains("separation_mm"), "{last}");
    assert!(!out.exists());
}

#[test]
fn messages_name_the_real_fault() {
    let dir = tempfile::tempdir().unwrap();
    // A CSV given for a profile.
    let traj = dir.path().join("t.csv");
    let last = refused(&waldo(&[
        "track",
        s(&demo().join("demo_sphere.csv")),
        "--scene",
        s(&demo().join("demo_sphere_scene.json")),
        "--hand",
        s(&demo().join("calibration.csv")),
        "--out",
        s(&traj),
    ]));
    assert!(last.contains("calibration.csv") && last.contains("not a JSON document"), "{last}");
    // A negative value reaches its option.
    let last = refused(&waldo(&[
        "plan",
        s(&demo().join("demo_sphere_tracked.csv")),
        "--scene",
        s(&demo().join("demo_sphere_scene.json")),
        "--demo",
        s(&demo().join("demo_sphere.csv")),
        "--squeeze",
        "-1",
        "--out",
        s(&dir.path().join("p.json")),
    ]));
    assert!(last.contains("--squeeze") && last.contains("non-negative"), "{last}");
    // A write that fails names the file asked for, its cause once, no temporary file.
    let o = waldo(&["hand", "init", "--out", "/no/such/folder/hand.json"]);
    let last = refused(&o);
    assert!(last.contains("/no/such/folder/hand.json") && !last.contains(".tmp"), "{last}");
    assert_eq!(last.matches("os error").count(), 1, "{last}");
    // The shape of a scene the planner cannot use is named, not printed as Rust.
    let scene = edited_json(dir.path(), "demo_sphere_scene.json", |v| {
        v["object"] = serde_json::json!({"shape": "ellipsoid", "radii": [25, 20, 25]})
    });
    let last = refused(&waldo(&[
        "plan",
        s(&demo().join("demo_sphere_tracked.csv")),
        "--scene",
        s(&scene),
        "--demo",
        s(&demo().join("demo_sphere.csv")),
        "--out",
        s(&dir.path().join("p.json")),
    ]));
    assert!(last.contains("ellipsoid") && !last.contains("Ellipsoid {"), "{last}");
}
