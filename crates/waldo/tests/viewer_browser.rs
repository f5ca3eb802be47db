//! The live view in a real browser (Debian's headless Chromium, WebGL by SwiftShader).
//!
//! The test writes a small demo folder (a pinch of a ball between thumb and index made
//! with the hand model's own inverse kinematics, the ball's true and "tracked"
//! trajectories, a Dexter program, and a layer file with the virtual hand and contact
//! forces), starts `waldo view DIR --port 0 --no-open`, and has Chromium load the page at
//! two frames. It checks that the page is ready (not an error page), that the
//! commanded hand, virtual hand, object, contacts and robot are drawn, that scrubbing the
//! timeline moves the object (in the scene and on screen), and that the screenshot is
//! not blank and shows the object's colour where the page says the object is.
//!
//! A third test shows the Allegro hand of the fixtures (`waldo view --urdf … --joints Q.csv
//! --human HUMAN.csv`) playing a short joint trajectory it writes, and checks that the
//! page loaded and drew the hand's OBJ meshes, posed every link, drew the human hand's
//! bones, and that scrubbing the timeline moves a fingertip link; a fourth, without the
//! browser, checks the exported session and the strict reading of Q.csv.
//!
//! Without Chromium the test fails under `CI=true` (`.ci/run` installs it) and is
//! skipped, loudly, elsewhere. `WALDO_VIEW_DIR=DIR` shows that folder instead of the
//! made-up one (a `waldo demo` run); `WALDO_WRITE_DOCS=NAME` also writes the screenshots
//! as `docs/NAME.png` and `docs/NAME-start.png`, and a real folder's plots into
//! `docs/plots` (`docs/make-pictures.sh` does both).

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use nalgebra::{Point3, UnitQuaternion, Vector3};
use waldo_hand::{
    forward_kinematics, sensors_from_joints, thumb_ik, Finger, GloveRecording, GloveRow, HandData, HandJoints,
    HandModel, HandProfile, ThumbIkOptions, ThumbJoints,
};

const FRAMES: usize = 240;
const FINGERTIP_R: f64 = 8.0;

// ------------------------------------------------------------------ the demo folder

fn truth_profile() -> HandProfile {
    let mut p = HandProfile::default();
    p.thumb.lengths[1] += 2.0;
    p.thumb.offset.mpj += 0.05;
    p.index.lengths[1] -= 1.5;
    p.index.offset.pij += 0.04;
    p.middle.lengths[2] += 1.0;
    p
}

/// Flexed index joints at phase s ∈ [0, 1]; the other fingers curled out of the way.
fn finger_joints(s: f64, which: usize) -> HandJoints {
    let mut j = HandJoints::default();
    for (k, f) in j.fingers.iter_mut().enumerate() {
        let (mpj, pij) = if k == which {
            (0.85 + 0.15 * (s * std::f64::consts::TAU).sin(), 1.0 + 0.12 * (s * 4.1).cos())
        } else {
            (1.2, 1.4)
        };
        f.mpj = mpj;
        f.pij = pij;
        f.dij = pij * 2.0 / 3.0;
    }
    j.thumb = ThumbJoints { tr: 0.9, abd: 0.6, mctwist: 0.52, mpj: 0.3, ij: 0.13 };
    j
}

/// Put the thumb tip `sep` mm from finger `f`'s tip along roughly (−0.5, 0, 1).
fn pinch(model: &HandModel, data: &mut HandData, j: &mut HandJoints, f: Finger, sep: f64, wobble: f64) -> bool {
    forward_kinematics(model, data, j);
    let u = Vector3::new(-0.5 + 0.15 * wobble, 0.1 * wobble, 1.0).normalize();
    let target = data.tip(f) + u * sep;
    match thumb_ik(model, &target, &j.thumb, &ThumbIkOptions::default(), data) {
        Ok(ik) if ik.residual_mm < 1e-6 => {
            j.thumb = ik.joints;
            forward_kinematics(model, data, j);
            true
        }
        _ => false,
    }
}

fn glove_row(p: &HandProfile, j: &HandJoints, t: Option<f64>, noise: f64) -> GloveRow {
    let mut record = sensors_from_joints(p, j, [0.0; 3]).expect("invertible profile");
    // Deterministic "sensor noise".
    for (k, v) in record.0.iter_mut().enumerate() {
        *v += noise * ((k as f64 * 12.9898 + t.unwrap_or(0.0) * 78.233 + *v * 3.7).sin() * 43758.5453).fract();
    }
    GloveRow { t, record, ..GloveRow::default() }
}

fn pose_row(t: f64, c: &Point3<f64>, q: &UnitQuaternion<f64>, contacts: &str) -> String {
    format!("{t},{},{},{},{},{},{},{},{contacts}\n", c.x, c.y, c.z, q.w, q.i, q.j, q.k)
}

/// Two-link planar IK (l1 = l2 = 100 mm) of a Dexter finger: joint angles relative to
/// its 90° base direction; `elbow` picks the bend's sign.
fn dexter_ik(base_x: f64, tx: f64, ty: f64, elbow: f64) -> (f64, f64) {
    let (dx, dy) = (tx - base_x, ty);
    let d2 = dx * dx + dy * dy;
    let q2 = elbow * ((d2 - 2.0e4) / 2.0e4).clamp(-1.0, 1.0).acos();
    let q1 = dy.atan2(dx) - (100.0 * q2.sin()).atan2(100.0 + 100.0 * q2.cos()) - std::f64::consts::FRAC_PI_2;
    (q1, q2)
}

/// A folder as `waldo demo` would leave it, from known motion.
fn write_demo_folder(dir: &Path) -> f64 {
    let truth = truth_profile();
    truth.write(&dir.join("truth_hand.json")).unwrap();
    // The "calibrated" profile: the truth a little off, as a calibration leaves it.
    let mut cal = truth;
    cal.thumb.lengths[2] += 1.2;
    cal.thumb.offset.ij -= 0.08;
    cal.index.gain.pij += 0.03;
    cal.write(&dir.join("hand.json")).unwrap();
    let model = HandModel::new(truth);
    let mut data = HandData::new();

    // The demonstration: a ball pinched between thumb and index, rolled and moved.
    let mut glove = GloveRecording::default();
    let (mut truth_csv, mut tracked_csv) = (String::new(), String::new());
    let header = "t,x,y,z,qw,qx,qy,qz,contact_thumb,contact_index,contact_middle,contact_ring,contact_pinky\n";
    truth_csv.push_str(header);
    tracked_csv.push_str(header);
    let mut j = finger_joints(0.0, 0);
    let mut radius = 0.0;
    let mut start = [0.0; 3];
    let mut virtual_frames = Vec::new();
    for k in 0..FRAMES {
        let t = k as f64 / 100.0;
        let s = k as f64 / FRAMES as f64;
        let thumb = j.thumb;
        j = finger_joints(s, 0);
        j.thumb = thumb;
        let sep = 44.0 + 2.0 * (s * 9.0).sin();
        pinch(&model, &mut data, &mut j, Finger::Index, sep, (s * std::f64::consts::TAU).sin());
        let (a, b) = (data.tip(Finger::Thumb), data.tip(Finger::Index));
        let centre = Point3::from((a.coords + b.coords) / 2.0);
        if k == 0 {
            radius = ((a - b).norm() / 2.0 - FINGERTIP_R + 1.0).max(8.0);
            start = [centre.x, centre.y, centre.z];
        }
        let q = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.6 * (s * std::f64::consts::TAU).sin());
        truth_csv.push_str(&pose_row(t, &centre, &q, "1,1,0,0,0"));
        let err = Vector3::new(1.5 * (s * 5.0).sin(), 0.5, -(s * 3.0).cos());
        let qe = q * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.05);
        tracked_csv.push_str(&pose_row(t, &(centre + err), &qe, "1,1,0,0,0"));
        glove.rows.push(glove_row(&truth, &j, Some(t), 0.0));
        // The virtual hand (layer file): the commanded bones as cylispheres, the two
        // pinching tips held on the ball's surface.
        let mut caps = Vec::new();
        let chains: Vec<Vec<Point3<f64>>> =
            std::iter::once(data.thumb.iter().map(|f| Point3::from(f.translation.vector)).collect())
                .chain(
                    data.fingers.iter().map(|c| c.iter().skip(1).map(|f| Point3::from(f.translation.vector)).collect()),
                )
                .collect();
        for (d, chain) in chains.iter().enumerate() {
            for w in chain.windows(2) {
                let mut b = w[1];
                if (d == 0 || d == 1) && std::ptr::eq(&w[1], chain.last().unwrap()) {
                    let n = (b - (centre + err)).normalize();
                    b = centre + err + n * (radius + FINGERTIP_R);
                }
                if (w[0] - b).norm() > 1e-6 {
                    caps.push(format!(
                        "[{:.2},{:.2},{:.2},{:.2},{:.2},{:.2},{}]",
                        w[0].x,
                        w[0].y,
                        w[0].z,
                        b.x,
                        b.y,
                        b.z,
                        if d == 0 { 9.0 } else { 7.5 }
                    ));
                }
            }
        }
        virtual_frames.push(caps);
    }
    glove.write(&dir.join("demo_pinch.csv")).unwrap();
    std::fs::write(dir.join("demo_pinch_truth.csv"), truth_csv).unwrap();
    std::fs::write(dir.join("demo_pinch_tracked.csv"), tracked_csv).unwrap();
    let [x0, y0, z0] = start;
    let scene = format!(
        r#"{{"format": "waldo-scene/1", "object": {{"shape": "sphere", "radius": {radius}}},
            "pose": {{"position": [{x0}, {y0}, {z0}], "quaternion": [1, 0, 0, 0]}},
            "fingertip_radius": {FINGERTIP_R}, "friction": 1.0, "stiffness": 1.0}}"#
    );
    std::fs::write(dir.join("demo_pinch_scene.json"), scene).unwrap();

    // The robot: Dexter holding a ball of the same size between its tips and moving it
    // (the program names the ball, so the view shows its simulated run).
    let (mut samples, mut planned, mut demonstrated) = (Vec::new(), Vec::new(), Vec::new());
    let mut layer_frames = Vec::new();
    for (k, caps) in virtual_frames.iter().enumerate() {
        let t = k as f64 / 100.0;
        let s = k as f64 / FRAMES as f64;
        let (cx, cy) = (12.0 * (s * std::f64::consts::TAU).sin(), 150.0 + 10.0 * (s * std::f64::consts::PI).sin());
        let half = radius + 10.0 - 0.5;
        let (l1, l2) = dexter_ik(-30.0, cx - half, cy, -1.0);
        let (r1, r2) = dexter_ik(30.0, cx + half, cy, 1.0);
        samples.push(format!(r#"{{"t": {t}, "q": [{l1}, {l2}, {r1}, {r2}]}}"#));
        let theta = 0.6 * (s * std::f64::consts::TAU).sin();
        planned.push(format!("[{cx}, {cy}, {theta}]"));
        demonstrated.push(format!("[{}, {cy}, {theta}]", cx * 1.1));
        // Each robot tip presses on the ball toward its centre.
        let contact = |finger: &str, x: f64, dir: f64| {
            format!(r#"{{"finger": "{finger}", "point": [{:.2}, {cy:.2}, 0], "force": [{:.1}, 0, 0]}}"#, x, dir * 2.0)
        };
        layer_frames.push(format!(
            r#"{{"t": {t}, "virtual": [{}], "robot_contacts": [{}, {}]}}"#,
            caps.join(","),
            contact("left", cx - radius, 1.0),
            contact("right", cx + radius, -1.0)
        ));
    }
    let program = format!(
        r#"{{"format": "waldo-program/1", "robot": "dexter",
            "joints": ["left_proximal", "left_distal", "right_proximal", "right_distal"],
            "samples": [{}], "events": [], "squeeze_mm": 1.0,
            "object": {{"radius": {radius}, "planned": [{}], "demonstrated": [{}]}}}}"#,
        samples.join(","),
        planned.join(","),
        demonstrated.join(",")
    );
    std::fs::write(dir.join("demo_pinch_program.json"), program).unwrap();
    // The program's run, recorded beside it as `waldo demo` and `waldo execute` record it.
    let robot = waldo_robot::RobotModel::dexter();
    let prog = waldo_plan::Program::read(&dir.join("demo_pinch_program.json"), &robot).unwrap();
    waldo_plan::run_program(&prog, &robot).unwrap().write(&dir.join("demo_pinch_execution.json")).unwrap();
    let layer = format!(
        r#"{{"format": "waldo-session/1", "sources": ["virtual hand, robot contacts: made up by the browser test"], "frames": [{}]}}"#,
        layer_frames.join(",")
    );
    std::fs::write(dir.join("demo_pinch_session.json"), layer).unwrap();

    // Calibration poses (thumb tip on a finger tip) and the rod test, under the truth.
    let mut calib = GloveRecording::default();
    for (pi, f) in [Finger::Index, Finger::Middle, Finger::Ring].iter().enumerate() {
        let mut jj = finger_joints(0.0, pi);
        for k in 0..60 {
            let thumb = jj.thumb;
            jj = finger_joints(k as f64 / 60.0 + pi as f64 * 0.3, pi);
            jj.thumb = thumb;
            if pinch(&model, &mut data, &mut jj, *f, 0.0, (k as f64 * 0.7).sin()) {
                let mut row = glove_row(&truth, &jj, None, 0.01);
                row.pair = Some(*f);
                calib.rows.push(row);
            }
        }
    }
    calib.write(&dir.join("calibration.csv")).unwrap();
    let mut sep = GloveRecording::default();
    for rod in [12.5, 25.5, 40.5, 50.0, 64.0] {
        let mut jj = finger_joints(0.0, 0);
        for k in 0..30 {
            let thumb = jj.thumb;
            jj = finger_joints(k as f64 / 30.0, 0);
            jj.thumb = thumb;
            if pinch(&model, &mut data, &mut jj, Finger::Index, rod, (k as f64 * 0.9).sin()) {
                let mut row = glove_row(&truth, &jj, None, 0.015);
                row.pair = Some(Finger::Index);
                row.separation_mm = Some(rod);
                sep.rows.push(row);
            }
        }
    }
    sep.write(&dir.join("separation.csv")).unwrap();
    radius
}

// ------------------------------------------------------------------ processes

/// A child process killed when dropped (by its own handle, never by name).
struct Reaped(Child);

impl Drop for Reaped {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// `waldo view ARGS --port 0 --no-open` started, and the address it prints first.
fn serve_view(args: &[&str]) -> (Reaped, String) {
    let mut server = Reaped(
        Command::new(env!("CARGO_BIN_EXE_waldo"))
            .arg("view")
            .args(args)
            .args(["--port", "0", "--no-open"])
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .unwrap(),
    );
    let mut first = String::new();
    BufReader::new(server.0.stdout.take().unwrap()).read_line(&mut first).unwrap();
    let url = first
        .split_whitespace()
        .find(|w| w.starts_with("http://127.0.0.1:"))
        .unwrap_or_else(|| panic!("no URL in: {first:?}"))
        .to_string();
    (server, url)
}

fn chromium() -> Option<PathBuf> {
    if let Ok(p) = std::env::var("CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    for c in ["/usr/bin/chromium", "/usr/bin/chromium-browser", "/usr/bin/google-chrome"] {
        if Path::new(c).is_file() {
            return Some(PathBuf::from(c));
        }
    }
    None
}

/// Run headless Chromium on `url` with extra arguments; returns stdout. Each run gets a
/// fresh profile folder, and is killed if it takes longer than 60 s.
fn run_chromium(bin: &Path, extra: &[String], url: &str) -> String {
    let profile = tempfile::tempdir().unwrap();
    let mut cmd = Command::new(bin);
    cmd.args([
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--enable-unsafe-swiftshader",
        "--use-angle=swiftshader",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--hide-scrollbars",
        "--window-size=1280,800",
    ])
    .args((!extra.iter().any(|a| a.starts_with("--virtual-time-budget"))).then_some("--virtual-time-budget=6000"))
    .arg(format!("--user-data-dir={}", profile.path().display()))
    .args(extra)
    .arg(url)
    .stdin(Stdio::null())
    .stdout(Stdio::piped())
    .stderr(Stdio::null());
    let mut child = Reaped(cmd.spawn().expect("start chromium"));
    let deadline = Instant::now() + Duration::from_secs(60);
    let mut out = String::new();
    let stdout = child.0.stdout.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = std::io::Read::read_to_string(&mut BufReader::new(stdout), &mut s);
        s
    });
    loop {
        if let Some(_status) = child.0.try_wait().unwrap() {
            break;
        }
        assert!(Instant::now() < deadline, "chromium took longer than 60 s on {url}");
        std::thread::sleep(Duration::from_millis(50));
    }
    out.push_str(&reader.join().unwrap());
    out
}

/// The page's own report (`<pre id="state">`), from a dumped DOM.
fn page_state(dom: &str) -> serde_json::Value {
    let start =
        dom.find("id=\"state\"").unwrap_or_else(|| panic!("no #state in the page:\n{}", &dom[..dom.len().min(2000)]));
    let open = start + dom[start..].find('>').unwrap() + 1;
    let close = open + dom[open..].find("</pre>").unwrap();
    let text = dom[open..close].replace("&quot;", "\"").replace("&lt;", "<").replace("&gt;", ">").replace("&amp;", "&");
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("#state is not JSON ({e}): {text}"))
}

fn decode_png(path: &Path) -> (usize, usize, Vec<[u8; 3]>) {
    let dec = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let ch = match info.color_type {
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        other => panic!("unexpected PNG colour type {other:?}"),
    };
    let px = buf[..info.buffer_size()].chunks(ch).map(|c| [c[0], c[1], c[2]]).collect();
    (info.width as usize, info.height as usize, px)
}

fn is_orange(p: [u8; 3]) -> bool {
    let [r, g, b] = p.map(|v| v as i32);
    r > 150 && r - b > 50 && r > g && g > b
}

fn is_blue(p: [u8; 3]) -> bool {
    let [r, g, b] = p.map(|v| v as i32);
    b > 90 && b - r > 50 && b > g
}

fn is_dark(p: [u8; 3]) -> bool {
    p.iter().all(|v| *v < 60)
}

// ------------------------------------------------------------------ the test

/// Chromium, or `None` (skip) outside CI; under `CI=true` a missing browser fails.
fn chromium_or_skip() -> Option<PathBuf> {
    let bin = chromium();
    if bin.is_none() {
        if std::env::var("CI").map(|v| v == "true").unwrap_or(false) {
            panic!("chromium is not installed (apt-get install chromium); the viewer's browser test cannot run");
        }
        eprintln!(
            "SKIPPED: chromium is not installed (apt-get install chromium); the viewer's browser test did not run"
        );
    }
    bin
}

#[test]
fn a_live_session_is_followed_as_it_grows() {
    use waldo_view::{serve, Frame, Header, LiveSession, ObjectShape, ServeOptions};
    let Some(bin) = chromium_or_skip() else { return };
    // Frame k: the hand closing a little, the object 1 mm further along x.
    fn frame(k: usize) -> Frame {
        let model = HandModel::new(HandProfile::default());
        let mut data = HandData::new();
        let mut j = finger_joints(k as f64 / 40.0, 0);
        j.thumb.mpj = 0.3 + 0.01 * k as f64;
        forward_kinematics(&model, &mut data, &j);
        Frame::new(k as f64 / 100.0).with_commanded(&data).with_object(&nalgebra::Isometry3::translation(
            60.0 + k as f64,
            45.0,
            0.0,
        ))
    }
    let live = LiveSession::new(Header {
        title: "live".into(),
        object: Some(ObjectShape::Sphere { radius: 20.0 }),
        ..Header::default()
    });
    live.extend((0..10).map(frame));
    let server = serve(live.clone(), &ServeOptions { port: 0, ..ServeOptions::default() }).unwrap();
    // The producer goes on once the page has the first frames (as `--view` runs do).
    let producer = {
        let live = live.clone();
        std::thread::spawn(move || {
            let deadline = Instant::now() + Duration::from_secs(60);
            while live.reads() == 0 && Instant::now() < deadline {
                std::thread::sleep(Duration::from_millis(1));
            }
            for k in 10..40 {
                live.push(frame(k));
            }
            // Finish only once the page has asked twice more: it saw the session live.
            let seen = live.reads();
            while live.reads() < seen + 2 && Instant::now() < deadline {
                std::thread::sleep(Duration::from_millis(1));
            }
            live.finish();
        })
    };
    // Virtual time for ~75 polls: far more than the producer needs.
    let s =
        page_state(&run_chromium(&bin, &["--dump-dom".into(), "--virtual-time-budget=30000".into()], &server.url()));
    producer.join().unwrap();
    eprintln!("live: {s}");
    assert_eq!(s["status"], "ready", "{s}");
    assert_eq!(s["frames"], 40, "the page fetched the frames that came after it opened: {s}");
    assert_eq!(s["done"], true);
    assert_eq!(s["frame"], 39, "the page follows the newest frame: {s}");
    assert_eq!(s["objectPosition"][0], 99.0);
    assert!(s["handSegments"].as_u64().unwrap() >= 20);
    server.stop();
}

#[test]
fn the_view_draws_hand_object_and_robot_and_scrubbing_moves_the_object() {
    let Some(bin) = chromium_or_skip() else { return };
    let made = tempfile::tempdir().unwrap();
    let dir = match std::env::var("WALDO_VIEW_DIR") {
        Ok(d) => PathBuf::from(d),
        Err(_) => {
            // A folder named as `waldo demo --out demo` would name it (the page's title).
            let demo = made.path().join("demo");
            std::fs::create_dir(&demo).unwrap();
            write_demo_folder(&demo);
            if let Ok(keep) = std::env::var("WALDO_VIEW_KEEP") {
                std::fs::create_dir_all(&keep).unwrap();
                write_demo_folder(Path::new(&keep));
            }
            demo
        }
    };

    let (server, url) = serve_view(&[dir.to_str().unwrap()]);

    // Frame 0 and a later frame (150 of the made-up folder's 240).
    let s0 = page_state(&run_chromium(&bin, &["--dump-dom".into()], &format!("{url}?frame=0")));
    let k = s0["frames"].as_u64().unwrap_or(0) as usize * 5 / 8;
    let sk = page_state(&run_chromium(&bin, &["--dump-dom".into()], &format!("{url}?frame={k}")));
    eprintln!("frame 0: {s0}\nframe {k}: {sk}");
    for s in [&s0, &sk] {
        assert_eq!(s["status"], "ready", "the page is not ready: {s}");
        assert!(s["handSegments"].as_u64().unwrap() >= 20, "commanded hand: {s}");
        assert!(s["objects"].as_u64().unwrap() >= 1, "object: {s}");
        assert!(s["robotLinks"].as_u64().unwrap() >= 4, "robot: {s}");
        if std::env::var("WALDO_VIEW_DIR").is_err() {
            assert!(s["virtualCapsules"].as_u64().unwrap() >= 15, "virtual hand: {s}");
            assert!(s["contacts"].as_u64().unwrap() >= 2, "contacts: {s}");
        }
    }
    assert_eq!(s0["frame"], 0);
    assert_eq!(sk["frame"], k);
    let pos = |s: &serde_json::Value| -> Vec<f64> {
        s["objectPosition"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect()
    };
    let scr = |s: &serde_json::Value| -> Vec<i64> {
        s["objectScreen"].as_array().unwrap().iter().map(|v| v.as_i64().unwrap()).collect()
    };
    let moved: f64 = pos(&s0).iter().zip(pos(&sk)).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt();
    assert!(moved > 2.0, "scrubbing to frame {k} moved the object only {moved} mm");
    let (p0, pk) = (scr(&s0), scr(&sk));
    assert!(p0 != pk, "the object stays at the same place on screen: {p0:?}");

    // The screenshot is a drawn scene, and the object is where the page says.
    let shots = tempfile::tempdir().unwrap();
    let shot = shots.path().join("view.png");
    run_chromium(&bin, &[format!("--screenshot={}", shot.display())], &format!("{url}?frame={k}"));
    let (w, h, px) = decode_png(&shot);
    assert_eq!((w, h), (1280, 800));
    let mean: f64 = px.iter().map(|p| p.iter().map(|v| *v as f64).sum::<f64>() / 3.0).sum::<f64>() / px.len() as f64;
    let var: f64 = px.iter().map(|p| (p.iter().map(|v| *v as f64).sum::<f64>() / 3.0 - mean).powi(2)).sum::<f64>()
        / px.len() as f64;
    assert!(var.sqrt() > 8.0, "the screenshot is (nearly) blank: sd {:.1}", var.sqrt());
    let (ox, oy) = (pk[0] as usize, pk[1] as usize);
    assert!(ox < w && oy < h, "the object is off screen at {pk:?}");
    let near = |r: usize, f: fn([u8; 3]) -> bool| {
        (oy.saturating_sub(r)..(oy + r).min(h))
            .flat_map(|y| (ox.saturating_sub(r)..(ox + r).min(w)).map(move |x| (x, y)))
            .filter(|&(x, y)| f(px[y * w + x]))
            .count()
    };
    assert!(near(12, is_orange) > 20, "no object colour around its screen position {pk:?}");
    assert!(px.iter().filter(|p| is_blue(**p)).count() > 200, "no robot colour in the screenshot");
    assert!(px.iter().filter(|p| is_dark(**p)).count() > 100, "no commanded-hand lines in the screenshot");

    // WALDO_WRITE_DOCS=NAME (1: "view"): docs/NAME.png (this frame), docs/NAME-start.png
    // (frame 0) and, for a real folder (WALDO_VIEW_DIR), its plots in docs/plots.
    if let Ok(name) = std::env::var("WALDO_WRITE_DOCS") {
        let name = if name == "1" { "view".to_string() } else { name };
        let docs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs");
        std::fs::create_dir_all(&docs).unwrap();
        std::fs::copy(&shot, docs.join(format!("{name}.png"))).unwrap();
        run_chromium(
            &bin,
            &[format!("--screenshot={}", docs.join(format!("{name}-start.png")).display())],
            &format!("{url}?frame=0"),
        );
        eprintln!("wrote docs/{name}.png, docs/{name}-start.png");
        if std::env::var("WALDO_VIEW_DIR").is_ok() {
            let out = Command::new(env!("CARGO_BIN_EXE_waldo"))
                .args(["view", dir.to_str().unwrap(), "--plots", docs.join("plots").to_str().unwrap()])
                .output()
                .unwrap();
            assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
            eprintln!("and:\n{}", String::from_utf8_lossy(&out.stdout));
        }
    }
    drop(server);
}

// ------------------------------------------------------------------ a URDF robot hand

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures")
}

const ALLEGRO: &str = "robots/allegro_hand/allegro_hand_right.urdf";
const HUMAN: &str = "human/mediapipe_right_sequence.csv";
const Q_ROWS: usize = 20;

/// The Allegro fixture (in the repository's `fixtures/`).
fn allegro_or_skip() -> Option<PathBuf> {
    let p = fixtures().join(ALLEGRO);
    assert!(p.is_file(), "the fixture {} is missing", p.display());
    Some(p)
}

/// A short joint trajectory of a URDF hand as `waldo retarget` writes it: every movable
/// joint from 10 % to 70 % of its range over `Q_ROWS` rows at 30 Hz.
fn write_q(urdf: &Path, out: &Path) {
    let model = waldo_robot::read_urdf(urdf).unwrap();
    let mut text = String::from("frame,t");
    for &j in &model.movable {
        text.push(',');
        text.push_str(&model.joints[j].name);
    }
    text.push('\n');
    for k in 0..Q_ROWS {
        let s = k as f64 / (Q_ROWS - 1) as f64;
        text.push_str(&format!("{k},{}", k as f64 / 30.0));
        for &j in &model.movable {
            let joint = &model.joints[j];
            let (lo, hi) = (joint.file_lower, joint.file_upper);
            text.push_str(&format!(",{}", lo + (hi - lo) * (0.1 + 0.6 * s)));
        }
        text.push('\n');
    }
    std::fs::write(out, text).unwrap();
}

#[test]
fn a_urdf_hand_is_drawn_with_its_meshes_and_scrubbing_moves_a_fingertip() {
    let Some(bin) = chromium_or_skip() else { return };
    let Some(urdf) = allegro_or_skip() else { return };
    let dir = tempfile::tempdir().unwrap();
    let q = dir.path().join("q.csv");
    write_q(&urdf, &q);
    let human = fixtures().join(HUMAN);
    let (server, url) = serve_view(&[
        "--urdf",
        urdf.to_str().unwrap(),
        "--joints",
        q.to_str().unwrap(),
        "--human",
        human.to_str().unwrap(),
    ]);

    let last = Q_ROWS - 1;
    let s0 = page_state(&run_chromium(&bin, &["--dump-dom".into()], &format!("{url}?frame=0")));
    let sk = page_state(&run_chromium(&bin, &["--dump-dom".into()], &format!("{url}?frame={last}")));
    eprintln!("frame 0: {s0}\nframe {last}: {sk}");
    for s in [&s0, &sk] {
        assert_eq!(s["status"], "ready", "the page is not ready: {s}");
        assert_eq!(s["frames"], Q_ROWS, "{s}");
        assert_eq!(s["robotHandLinks"], 23, "every link of the Allegro hand is posed: {s}");
        assert_eq!((s["meshesPending"].as_u64(), s["meshesFailed"].as_u64()), (Some(0), Some(0)), "{s}");
        // 21 visuals with a mesh (10 files, fetched once each).
        assert!(s["robotHandMeshes"].as_u64().unwrap() >= 21, "the meshes were not drawn: {s}");
        assert_eq!(s["handSegments"], 23, "the human hand's bones: {s}");
    }
    assert_eq!((s0["frame"].as_u64(), sk["frame"].as_u64()), (Some(0), Some(last as u64)));
    let tip = |s: &serde_json::Value| -> Vec<f64> {
        let p = &s["robotHandLeaves"]["link_3.0_tip"];
        p.as_array()
            .unwrap_or_else(|| panic!("no index fingertip in {s}"))
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    let moved: f64 = tip(&s0).iter().zip(tip(&sk)).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt();
    assert!(moved > 20.0, "scrubbing to frame {last} moved the index fingertip only {moved} mm");
    // The hand stands beside the human hand, beyond its little finger (−z).
    assert!(tip(&s0)[2] < -60.0, "{:?}", tip(&s0));

    // The screenshot is a drawn scene.
    let shots = tempfile::tempdir().unwrap();
    let shot = shots.path().join("hand.png");
    run_chromium(&bin, &[format!("--screenshot={}", shot.display())], &format!("{url}?frame={last}"));
    let (w, h, px) = decode_png(&shot);
    assert_eq!((w, h), (1280, 800));
    let grey_blue = |p: &[u8; 3]| {
        let [r, g, b] = p.map(|v| v as i32);
        b > r + 20 && b > g && b > 60
    };
    assert!(px.iter().filter(|p| grey_blue(p)).count() > 5000, "no robot hand colour in the screenshot");
    assert!(px.iter().filter(|p| is_dark(**p)).count() > 100, "no human hand lines in the screenshot");
    drop(server);
}

/// `waldo demo --robot allegro --demonstration regrasp` played back by `waldo view DIR`:
/// the human hand and its object, and beside them the Allegro hand (its meshes) playing
/// its program, holding the object where its run moved it, with the gait's label while
/// its middle finger swings. `WALDO_WRITE_DOCS=1` also writes docs/view-hand-program.png.
#[test]
fn a_demo_folder_draws_the_hands_program_holding_its_object() {
    let Some(bin) = chromium_or_skip() else { return };
    let Some(_) = allegro_or_skip() else { return };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("demo");
    let o = Command::new(env!("CARGO_BIN_EXE_waldo"))
        .args(["demo", "--out", out.to_str().unwrap(), "--robot", "allegro", "--demonstration", "regrasp"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let layer = out.join("demo_regrasp_allegro_session.json");
    let s: serde_json::Value = serde_json::from_slice(&std::fs::read(&layer).unwrap()).unwrap();
    let frames = s["frames"].as_array().unwrap();
    // The middle's gait: the first and last frames that say so.
    let gait: Vec<usize> = (0..frames.len()).filter(|&k| frames[k]["label"].is_string()).collect();
    assert!(!gait.is_empty(), "no gait in the run's layer");
    let swing = gait[gait.len() / 2];

    let (server, url) = serve_view(&[out.to_str().unwrap()]);
    let states: Vec<serde_json::Value> = [0, swing]
        .iter()
        .map(|k| page_state(&run_chromium(&bin, &["--dump-dom".into()], &format!("{url}?frame={k}"))))
        .collect();
    for (s, k) in states.iter().zip([0, swing]) {
        eprintln!("frame {k}: {s}");
        assert_eq!(s["status"], "ready", "the page is not ready: {s}");
        assert_eq!(s["frames"].as_u64(), Some(frames.len() as u64), "{s}");
        assert_eq!(s["robotHandLinks"], 23, "every link of the Allegro hand is posed: {s}");
        assert_eq!((s["meshesPending"].as_u64(), s["meshesFailed"].as_u64()), (Some(0), Some(0)), "{s}");
        assert!(s["robotHandMeshes"].as_u64().unwrap() >= 21, "the meshes were not drawn: {s}");
        assert!(s["handSegments"].as_u64().unwrap() > 10, "the human hand: {s}");
        // The tracked object, its true pose and the robot's object.
        assert_eq!(s["objects"], 3, "{s}");
        let v =
            |x: &serde_json::Value| -> Vec<f64> { x.as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect() };
        let held = v(&s["robotObjectPosition"]);
        let human = v(&s["objectPosition"]);
        // The robot's object is in the robot's hand, among its fingertips (the sphere's
        // radius plus the fingertip's from the thumb's and the index's tips), beside
        // the human hand's.
        for tip in ["link_15.0_tip", "link_3.0_tip"] {
            let p = v(&s["robotHandLeaves"][tip]);
            let d: f64 = p.iter().zip(&held).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt();
            assert!(d < 60.0, "{tip} is {d} mm from the robot's object: {s}");
        }
        let apart: f64 = human.iter().zip(&held).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt();
        assert!(apart > 100.0, "the robot's object is {apart} mm from the human's: {s}");
    }
    let label = states[1]["label"].as_str().unwrap();
    assert!(label.starts_with("link_7.0_tip gaits: lets go at"), "{label}");
    assert_eq!(states[0]["label"], "");
    // The screenshot: the hand's colour and both objects' orange.
    let shots = tempfile::tempdir().unwrap();
    let shot = shots.path().join("view-hand-program.png");
    run_chromium(&bin, &[format!("--screenshot={}", shot.display())], &format!("{url}?frame={swing}"));
    let (_, _, px) = decode_png(&shot);
    assert!(px.iter().filter(|p| is_orange(**p)).count() > 4000, "no objects in the screenshot");
    if std::env::var("WALDO_WRITE_DOCS").is_ok() {
        let docs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs");
        std::fs::copy(&shot, docs.join("view-hand-program.png")).unwrap();
    }
    drop(server);
}

#[test]
fn a_urdf_view_exports_its_session_and_reads_q_strictly() {
    let Some(urdf) = allegro_or_skip() else { return };
    let dir = tempfile::tempdir().unwrap();
    let q = dir.path().join("q.csv");
    write_q(&urdf, &q);
    let human = fixtures().join(HUMAN);
    let out = dir.path().join("s.json");
    let run = |args: &[&str]| Command::new(env!("CARGO_BIN_EXE_waldo")).arg("view").args(args).output().unwrap();
    let (u, qs, hs, os) = (urdf.to_str().unwrap(), q.to_str().unwrap(), human.to_str().unwrap(), out.to_str().unwrap());
    let o = run(&["--urdf", u, "--joints", qs, "--human", hs, "--export", os]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s: serde_json::Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    assert_eq!(s["format"], "waldo-session/1");
    let hand = &s["robot_hand"];
    assert_eq!((hand["name"].as_str(), hand["links"].as_array().unwrap().len()), (Some("allegro_right"), 23));
    let urls: std::collections::BTreeSet<&str> = hand["links"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|l| l["visuals"].as_array().into_iter().flatten())
        .filter_map(|v| v["url"].as_str())
        .collect();
    assert_eq!(urls.len(), 10, "{urls:?}");
    assert!(urls.iter().all(|u| u.starts_with("/mesh/") && u.ends_with(".obj")), "{urls:?}");
    let frames = s["frames"].as_array().unwrap();
    assert_eq!(frames.len(), Q_ROWS);
    for f in frames {
        assert_eq!(f["robot_hand"].as_array().unwrap().len(), 23);
        assert_eq!(f["commanded"].as_array().unwrap().len(), 6, "the human hand's bones");
    }
    // The human hand's frame at t = k / 30 is landmark frame k: its wrist at the origin,
    // its middle knuckle up the view's x.
    let middle = frames[5]["commanded"][2].as_array().unwrap();
    let m: Vec<f64> = middle.iter().map(|v| v.as_f64().unwrap()).collect();
    assert_eq!(&m[..3], &[0.0, 0.0, 0.0]);
    assert!(m[3] > 60.0 && m[4].abs() < 1e-9 && m[5].abs() < 1e-9, "{m:?}");

    // Q.csv read strictly: one line naming the file, its line and column.
    let text = std::fs::read_to_string(&q).unwrap();
    let bad = dir.path().join("bad.csv");
    let refused = |content: String, want: &str| {
        std::fs::write(&bad, content).unwrap();
        let o = run(&["--urdf", u, "--joints", bad.to_str().unwrap(), "--export", os]);
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert_eq!(o.status.code(), Some(1), "{err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.starts_with("error: ") && err.contains("bad.csv: ") && err.contains(want), "{err}");
    };
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut row: Vec<String> = lines[3].split(',').map(str::to_string).collect();
    row[3] = "1.9".into(); // joint_1.0 (upper limit 1.61)
    lines[3] = row.join(",");
    refused(lines.join("\n"), "line 4, column `joint_1.0`: 1.9 rad is outside the joint's limits");
    refused(text.replacen("joint_3.0", "joint_3.0_tip", 1), "line 1, column `joint_3.0_tip`: a fixed joint");
    refused(text.replacen("joint_3.0", "pinky", 1), "line 1, column `pinky`: not a joint of `allegro_right`");
    refused(text.replacen(",0.1,", ",inf,", 1), "is not a finite number");
    // A DIR and --urdf, or --urdf without --joints: a usage error.
    let o = run(&["somewhere", "--urdf", u, "--joints", qs]);
    assert_eq!(o.status.code(), Some(2));
    let o = run(&["--urdf", u]);
    assert_eq!(o.status.code(), Some(2));
}

fn is_green(p: [u8; 3]) -> bool {
    let [r, g, b] = p.map(|v| v as i32);
    g > 100 && g - r > 50 && g - b > 30
}

/// `waldo explore --out DIR --session` played back by `waldo view DIR`: the hand's two
/// fingers (three links each) and palm, the true object, the outline measured so far (none
/// at the start, much of it later) with the procedure's estimated frame, the sensed forces
/// at the contacts, and the phase on the page; the screenshot has the measured points'
/// green and the object's orange. `WALDO_WRITE_DOCS=1` also writes docs/view-explore.png.
#[test]
fn an_exploration_is_drawn_with_its_fingers_true_object_and_measured_outline() {
    let Some(bin) = chromium_or_skip() else { return };
    let made = tempfile::tempdir().unwrap();
    let object = made.path().join("circle.json");
    std::fs::write(
        &object,
        r#"{"format": "waldo-shape2d/1", "shape": "circle", "radius": 20,
            "features": [{"kind": "ridge", "angle": 1.2, "height_mm": 1.5, "width_mm": 4.0}]}"#,
    )
    .unwrap();
    let dir = made.path().join("explore-circle");
    let o = Command::new(env!("CARGO_BIN_EXE_waldo"))
        .args(["explore", "--object", object.to_str().unwrap(), "--noise", "--seed", "2"])
        .args(["--out", dir.to_str().unwrap(), "--session"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (_server, url) = serve_view(&[dir.to_str().unwrap()]);
    let s0 = page_state(&run_chromium(&bin, &["--dump-dom".into()], &format!("{url}?frame=0")));
    let k = s0["frames"].as_u64().unwrap() as usize * 4 / 9;
    let sk = page_state(&run_chromium(&bin, &["--dump-dom".into()], &format!("{url}?frame={k}")));
    eprintln!("frame 0: {s0}\nframe {k}: {sk}");
    for s in [&s0, &sk] {
        assert_eq!(s["status"], "ready", "{s}");
        assert_eq!(s["robotLinks"], 6, "two fingers of three links: {s}");
        assert_eq!(s["objects"], 1, "the true object: {s}");
        assert_eq!(s["palm"], true, "{s}");
        assert!(s["estimatePosition"].is_array(), "the estimated frame: {s}");
    }
    assert_eq!(s0["measuredPoints"], 0, "nothing measured at the start: {s0}");
    assert!(sk["measuredPoints"].as_u64().unwrap() > 100, "{sk}");
    assert!(sk["contacts"].as_u64().unwrap() >= 1, "a sensed force: {sk}");
    assert!(s0["label"].as_str().unwrap().starts_with("grasping"), "{s0}");
    assert!(sk["label"].as_str().unwrap().starts_with("phase "), "{sk}");
    assert_eq!(sk["features"], 0, "ridges are found at the end: {sk}");
    let last = s0["frames"].as_u64().unwrap() - 1;
    let se = page_state(&run_chromium(&bin, &["--dump-dom".into()], &format!("{url}?frame={last}")));
    let ridges = std::fs::read_to_string(dir.join("features.json")).unwrap().matches("ridge").count();
    assert!(ridges > 0);
    assert_eq!(se["features"], ridges, "the ridges found: {se}");
    assert!(se["measuredPoints"].as_u64().unwrap() > sk["measuredPoints"].as_u64().unwrap(), "{se}");

    let shots = tempfile::tempdir().unwrap();
    let shot = shots.path().join("view-explore.png");
    run_chromium(&bin, &[format!("--screenshot={}", shot.display())], &format!("{url}?frame={k}"));
    let (_, _, px) = decode_png(&shot);
    assert!(px.iter().filter(|p| is_green(**p)).count() > 100, "no measured points in the screenshot");
    assert!(px.iter().filter(|p| is_orange(**p)).count() > 2000, "no object in the screenshot");
    assert!(px.iter().filter(|p| is_blue(**p)).count() > 2000, "no fingers in the screenshot");
    if std::env::var("WALDO_WRITE_DOCS").is_ok() {
        let docs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs");
        std::fs::copy(&shot, docs.join("view-explore.png")).unwrap();
    }
}
