//! A URDF robot hand's session: a small hand-made URDF with a box, a mesh named twice (by
//! a relative path and by `package://`), a missing mesh, a file that is not a mesh and a
//! link without visual; the poses of every frame against forward kinematics and against
//! poses worked out by hand; the mesh allow-list, directly and over the server; and the
//! joint trajectory read strictly.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::path::{Path, PathBuf};
use std::time::Duration;

use waldo_robot::{forward_kinematics, read_urdf, TreeData};
use waldo_view::robot_hand::parse_joint_trajectory;
use waldo_view::{
    hand_layer, pose7, resolve_mesh, serve_with_meshes, session_from_urdf, HandGeometry, HandVisual, Landmarks,
    LiveSession, ServeOptions, Session, UrdfOptions,
};

const STL: &str = "solid t\nfacet normal 0 0 1\n outer loop\n  vertex 0 0 0\n  vertex 0.01 0 0\n  vertex 0 0.01 0\n endloop\nendfacet\nendsolid t\n";

const URDF: &str = r#"<robot name="tiny">
  <link name="palm"><visual><origin xyz="0 0 0.01"/><geometry><box size="0.08 0.02 0.1"/></geometry></visual></link>
  <link name="proximal"><visual><geometry><mesh filename="meshes/finger.stl" scale="1 1 2"/></geometry></visual></link>
  <link name="middle"><visual><geometry><mesh filename="meshes/gone.obj"/></geometry></visual></link>
  <link name="distal"/>
  <link name="tip"><visual><geometry><mesh filename="package://tinyhand/meshes/finger.stl"/></geometry></visual></link>
  <link name="thumb"><visual><geometry><mesh filename="../outside.txt"/></geometry></visual></link>
  <joint name="knuckle" type="revolute"><parent link="palm"/><child link="proximal"/>
    <origin xyz="0 0 0.05"/><axis xyz="1 0 0"/><limit lower="-0.5" upper="1.5"/></joint>
  <joint name="pip" type="revolute"><parent link="proximal"/><child link="middle"/>
    <origin xyz="0 0 0.04"/><axis xyz="1 0 0"/><limit lower="0" upper="1.6"/></joint>
  <joint name="dip" type="revolute"><parent link="middle"/><child link="distal"/>
    <origin xyz="0 0 0.03"/><axis xyz="1 0 0"/><limit lower="0" upper="1.6"/></joint>
  <joint name="tip_joint" type="fixed"><parent link="distal"/><child link="tip"/><origin xyz="0 0 0.02"/></joint>
  <joint name="slide" type="prismatic"><parent link="palm"/><child link="thumb"/>
    <origin xyz="0.03 0 0"/><axis xyz="0 1 0"/><limit lower="0" upper="0.01"/></joint>
</robot>"#;

const Q: &str = "frame,t,knuckle,pip,dip,slide\n0,0,0,0,0,0\n1,0.1,0.5,0.3,0.2,0.005\n2,0.2,1.5,1.6,1.6,0.01\n";

/// `ROOT/tinyhand/hand.urdf` with its mesh, `ROOT/outside.txt` beside the folder, and
/// `ROOT/tinyhand/q.csv`; returns the URDF's path.
fn tiny_hand(root: &Path) -> PathBuf {
    let dir = root.join("tinyhand");
    std::fs::create_dir_all(dir.join("meshes")).unwrap();
    std::fs::write(dir.join("meshes/finger.stl"), STL).unwrap();
    std::fs::write(root.join("outside.txt"), "a secret").unwrap();
    std::fs::write(dir.join("hand.urdf"), URDF).unwrap();
    std::fs::write(dir.join("q.csv"), Q).unwrap();
    dir.join("hand.urdf")
}

/// A path with its symbolic links resolved (a temporary folder may be under one).
fn canon(p: PathBuf) -> PathBuf {
    p.canonicalize().unwrap()
}

fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol)
}

#[test]
fn poses_follow_forward_kinematics_and_visuals_fall_back() {
    let root = tempfile::tempdir().unwrap();
    let urdf = tiny_hand(root.path());
    let joints = urdf.with_file_name("q.csv");
    let made = session_from_urdf(&UrdfOptions { urdf: &urdf, joints: &joints, human: None, placement: None }).unwrap();
    let s = &made.session;
    s.validate().unwrap();
    let hand = s.header.robot_hand.as_ref().unwrap();
    let names: Vec<&str> = hand.links.iter().map(|l| l.name.as_str()).collect();
    assert_eq!(names, ["palm", "proximal", "middle", "distal", "tip", "thumb"]);
    assert_eq!(hand.links[0].parent, None);
    assert_eq!(hand.links[4].parent, Some(3));

    // The box as the URDF gives it, in mm.
    let palm = &hand.links[0].visuals;
    assert_eq!(palm.len(), 1);
    assert_eq!(palm[0].geometry, HandGeometry::Box { size: [80.0, 20.0, 100.0] });
    assert_eq!(palm[0].origin, [0.0, 0.0, 10.0, 1.0, 0.0, 0.0, 0.0]);
    // One mesh file, named by a relative path and by package://, listed once.
    assert_eq!(made.meshes.len(), 1, "{:?}", made.meshes);
    let mesh = |l: usize| match &hand.links[l].visuals[..] {
        [v] => match &v.geometry {
            HandGeometry::Mesh { url, scale, file, .. } => (url.clone(), *scale, file.clone()),
            other => panic!("link {l}: {other:?}"),
        },
        other => panic!("link {l}: {other:?}"),
    };
    let (url, scale, file) = mesh(1);
    assert_eq!(
        (url.as_str(), scale, file.as_str()),
        ("/mesh/0/finger.stl", [1000.0, 1000.0, 2000.0], "meshes/finger.stl")
    );
    assert_eq!(mesh(4).0, url);
    let listed = made.meshes.get(&url).unwrap();
    assert_eq!(listed.path, urdf.parent().unwrap().join("meshes/finger.stl").canonicalize().unwrap());
    // The missing mesh: a capsule along the link to its child joint (30 mm up z), and a note.
    match &hand.links[2].visuals[..] {
        [v] => {
            assert_eq!(v.geometry, HandGeometry::Capsule { radius: 4.5, length: 30.0 });
            assert!(close(&v.origin, &[0.0, 0.0, 15.0, 1.0, 0.0, 0.0, 0.0], 1e-9), "{:?}", v.origin);
        }
        other => panic!("{other:?}"),
    }
    // No visual at all: a capsule to the child joint (20 mm).
    assert!(
        matches!(hand.links[3].visuals[..], [HandVisual { geometry: HandGeometry::Capsule { length, .. }, .. }] if length == 20.0)
    );
    // Not a mesh format (and outside the folder): a ball, never listed.
    assert!(
        matches!(hand.links[5].visuals[..], [HandVisual { geometry: HandGeometry::Capsule { length, .. }, .. }] if length == 0.0)
    );
    assert!(made.meshes.files().iter().all(|f| !f.path.ends_with("outside.txt")));
    let notes = made.notes.join("\n");
    assert!(notes.contains("meshes/gone.obj") && notes.contains("middle") && notes.contains("no such file"), "{notes}");
    assert!(notes.contains("../outside.txt") && notes.contains("not an OBJ or STL"), "{notes}");

    // Every frame's poses are forward kinematics of its row.
    let model = read_urdf(&urdf).unwrap();
    let mut data = TreeData::new(&model);
    let rows = [[0.0, 0.0, 0.0, 0.0], [0.5, 0.3, 0.2, 5.0], [1.5, 1.6, 1.6, 10.0]];
    assert_eq!(s.frames.len(), 3);
    for (k, q) in rows.iter().enumerate() {
        assert_eq!(s.frames[k].t, k as f64 * 0.1);
        forward_kinematics(&model, &mut data, q);
        let poses = &s.frames[k].robot_hand;
        assert_eq!(poses.len(), 6);
        for (i, p) in poses.iter().enumerate() {
            assert!(close(p, &pose7(&data.link_poses[i]), 1e-12), "frame {k} link {i}: {p:?}");
        }
        // And by hand: the finger turns about x, its links 50, 40, 30, 20 mm up z.
        let (a1, a2, a3) = (q[0], q[0] + q[1], q[0] + q[1] + q[2]);
        let y = -(40.0 * a1.sin() + 30.0 * a2.sin() + 20.0 * a3.sin());
        let z = 50.0 + 40.0 * a1.cos() + 30.0 * a2.cos() + 20.0 * a3.cos();
        assert!(close(&poses[4][..3], &[0.0, y, z], 0.006), "frame {k} tip {:?} vs {y}, {z}", &poses[4][..3]);
        assert!(close(&poses[5][..3], &[30.0, q[3], 0.0], 1e-9), "frame {k} thumb");
    }
    // The header's placement: the default, beside the human hand.
    assert_eq!(hand.placement, waldo_view::default_hand_placement());
    // The session survives JSON.
    let text = serde_json::to_string(s).unwrap();
    assert!(text.contains(r#""shape":"mesh","url":"/mesh/0/finger.stl","format":"stl""#), "{}", &text[..600]);
    let back: Session = serde_json::from_str(&text).unwrap();
    assert_eq!(&back, s);
}

#[test]
fn package_uris_are_searched_up_from_the_urdf() {
    let root = tempfile::tempdir().unwrap();
    let ws = root.path().join("ws");
    // A ROS package layout: ws/src/pkg/{urdf/hand.urdf, meshes/a.stl}, and a shared
    // folder ws/shared/meshes/b.stl found as `shared/meshes/b.stl` by its package name.
    std::fs::create_dir_all(ws.join("src/pkg/urdf")).unwrap();
    std::fs::create_dir_all(ws.join("src/pkg/meshes")).unwrap();
    std::fs::create_dir_all(ws.join("shared/meshes")).unwrap();
    std::fs::write(ws.join("src/pkg/meshes/a.stl"), STL).unwrap();
    std::fs::write(ws.join("shared/meshes/b.stl"), STL).unwrap();
    let dir = ws.join("src/pkg/urdf");
    // `rest` under a folder above: pkg/meshes/a.stl.
    assert_eq!(
        resolve_mesh(&dir, "package://pkg/meshes/a.stl").map(canon),
        Some(canon(ws.join("src/pkg/meshes/a.stl")))
    );
    // `NAME/rest` under a folder above: ws/shared/meshes/b.stl.
    assert_eq!(
        resolve_mesh(&dir, "package://shared/meshes/b.stl").map(canon),
        Some(canon(ws.join("shared/meshes/b.stl")))
    );
    assert_eq!(resolve_mesh(&dir, "package://pkg/meshes/none.stl"), None);
    // A package path cannot climb out of the folder it is looked for in.
    assert_eq!(resolve_mesh(&dir, "package://pkg/../meshes/a.stl"), None);
    assert_eq!(resolve_mesh(&dir, "package://pkg"), None);
    // Relative to the URDF's folder, file:// and absolute paths.
    assert_eq!(resolve_mesh(&dir, "../meshes/a.stl"), Some(dir.join("../meshes/a.stl")));
    let abs = ws.join("shared/meshes/b.stl");
    assert_eq!(resolve_mesh(&dir, &format!("file://{}", abs.display())), Some(abs.clone()));
    assert_eq!(resolve_mesh(&dir, abs.to_str().unwrap()), Some(abs));

    // A URDF of that layout: both meshes drawn, from the allow-list.
    let urdf = dir.join("hand.urdf");
    std::fs::write(
        &urdf,
        r#"<robot name="r"><link name="a"><visual><geometry><mesh filename="package://pkg/meshes/a.stl"/></geometry></visual>
           <visual><geometry><mesh filename="package://shared/meshes/b.stl"/></geometry></visual></link></robot>"#,
    )
    .unwrap();
    let model = read_urdf(&urdf).unwrap();
    let layer = hand_layer(&model, &urdf, waldo_view::default_hand_placement());
    assert!(layer.notes.is_empty(), "{:?}", layer.notes);
    assert_eq!(layer.meshes.len(), 2);
    assert_eq!(layer.meshes.files()[1].url, "/mesh/1/b.stl");
}

/// Send one GET and read the code and body.
fn get(addr: SocketAddr, path: &str) -> (u16, Vec<u8>) {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    write!(s, "GET {path} HTTP/1.1\r\nHost: 127.0.0.1:{}\r\nConnection: close\r\n\r\n", addr.port()).unwrap();
    let mut buf = Vec::new();
    let _ = s.read_to_end(&mut buf);
    let split = buf.windows(4).position(|w| w == b"\r\n\r\n").expect("a response head");
    let head = String::from_utf8_lossy(&buf[..split]).to_string();
    (head.split_whitespace().nth(1).unwrap().parse().unwrap(), buf[split + 4..].to_vec())
}

#[test]
fn the_server_sends_listed_meshes_and_nothing_else() {
    let root = tempfile::tempdir().unwrap();
    let urdf = tiny_hand(root.path());
    let joints = urdf.with_file_name("q.csv");
    let made = session_from_urdf(&UrdfOptions { urdf: &urdf, joints: &joints, human: None, placement: None }).unwrap();
    let meshes = made.meshes.clone();
    // Directly: exactly the listed URL, nothing near it.
    assert!(meshes.get("/mesh/0/finger.stl").is_some());
    for bad in [
        "/mesh/0/../../outside.txt",
        "/mesh/0/finger.stl/../../hand.urdf",
        "/mesh/1/finger.stl",
        "/mesh/0/FINGER.STL",
        "/mesh/0",
        "/mesh/",
        "/outside.txt",
        "/hand.urdf",
        "/meshes/finger.stl",
    ] {
        assert!(meshes.get(bad).is_none(), "{bad}");
    }
    // Over the server.
    let server =
        serve_with_meshes(LiveSession::finished(made.session), meshes, &ServeOptions { port: 0, ..Default::default() })
            .unwrap();
    let addr = server.addr();
    assert_eq!(get(addr, "/mesh/0/finger.stl"), (200, STL.as_bytes().to_vec()));
    assert_eq!(get(addr, "/mesh/0/finger.stl?x=1").0, 200);
    for bad in [
        "/mesh/0/../../outside.txt",
        "/mesh/0/%2e%2e/%2e%2e/outside.txt",
        "/mesh/0/finger.stl/../../hand.urdf",
        "/mesh/1/outside.txt",
        "/mesh/1/gone.obj",
        "/../outside.txt",
        "/hand.urdf",
        "/q.csv",
        "/mesh/0/finger.stl%00",
    ] {
        let (code, body) = get(addr, bad);
        assert_eq!(code, 404, "{bad}");
        assert!(!String::from_utf8_lossy(&body).contains("secret"), "{bad}");
    }
    // The session names the URL the server answers.
    let (code, body) = get(addr, "/session.json");
    assert_eq!(code, 200);
    assert!(String::from_utf8_lossy(&body).contains("\"/mesh/0/finger.stl\""));
    server.stop();
}

#[test]
fn human_landmarks_are_drawn_at_each_frames_time() {
    let root = tempfile::tempdir().unwrap();
    let urdf = tiny_hand(root.path());
    let joints = urdf.with_file_name("q.csv");
    let mut p = [nalgebra::Point3::origin(); 21];
    let human: Vec<Landmarks> = (0..3)
        .map(|k| {
            p[8] = nalgebra::Point3::new(0.0, 0.0, 150.0 + k as f64); // index tip: up the fingers
            Landmarks { t: k as f64 * 0.1 + 0.05, points: p }
        })
        .collect();
    let from = Path::new("human.csv");
    let opts = UrdfOptions { urdf: &urdf, joints: &joints, human: Some((&human, from)), placement: None };
    let made = session_from_urdf(&opts).unwrap();
    let f = &made.session.frames;
    // t = 0 is before the first landmarks; t = 0.1 shows those of 0.05, t = 0.2 those of 0.15.
    assert!(f[0].commanded.is_empty());
    assert_eq!(f[1].commanded.len(), 6);
    assert_eq!(&f[1].commanded[1][12..15], &[150.0, 0.0, 0.0]);
    assert_eq!(&f[2].commanded[1][12..15], &[151.0, 0.0, 0.0]);
    assert!(made.notes.iter().any(|n| n.contains("human.csv starts at")), "{:?}", made.notes);
    assert!(made.session.header.sources.iter().any(|s| s.contains("human.csv")));
}

#[test]
fn joint_trajectories_are_read_strictly() {
    let root = tempfile::tempdir().unwrap();
    let urdf = tiny_hand(root.path());
    let model = read_urdf(&urdf).unwrap();
    let path = Path::new("q.csv");
    let read = |text: &str| parse_joint_trajectory(text.as_bytes(), path, &model);
    let ok = read("t,slide,dip,pip,knuckle\n0,0.01,0,0,1.5\n").unwrap();
    assert_eq!(ok.rows, vec![(0.0, vec![1.5, 0.0, 0.0, 10.0])]);
    let err = |text: &str| read(text).unwrap_err().to_string();
    let cases = [
        ("frame,t,knuckle,pip,dip,slide,wrist\n", "line 1, column `wrist`: not a joint of `tiny`"),
        ("frame,t,knuckle,pip,dip,slide,tip_joint\n", "line 1, column `tip_joint`: a fixed joint"),
        ("frame,t,knuckle,pip,dip\n0,0,0,0,0\n", "line 1, column `slide`: the column of joint `slide` is missing"),
        ("frame,knuckle,pip,dip,slide\n", "line 1, column `t`: the column is missing"),
        ("t,knuckle,pip,dip,slide,pip\n", "line 1, column `pip`: a second column"),
        (
            "t,knuckle,pip,dip,slide\n0,0,0,0,0\n0.1,1.6,0,0,0\n",
            "line 3, column `knuckle`: 1.6 rad is outside the joint's limits [-0.5, 1.5]",
        ),
        (
            "t,knuckle,pip,dip,slide\n0,0,0,0,0.02\n",
            "line 2, column `slide`: 0.02 m is outside the joint's limits [0, 0.01]",
        ),
        ("t,knuckle,pip,dip,slide\n0,0,NaN,0,0\n", "line 2, column `pip`: `NaN` is not a finite number"),
        ("t,knuckle,pip,dip,slide\n0,0,0,,0\n", "line 2, column `dip`: the value is empty"),
        ("t,knuckle,pip,dip,slide\n0,0,0,0,0\n0,0,0,0,0\n", "line 3, column `t`: t = 0 s does not follow"),
        ("frame,t,knuckle,pip,dip,slide\nx,0,0,0,0,0\n", "line 2, column `frame`: `x` is not a frame number"),
        ("t,knuckle,pip,dip,slide\n0,0,0,0\n", "line 2, column `slide`: the row has 4 fields"),
        ("t,knuckle,pip,dip,slide\n", "line 1, column `(row)`: no row"),
    ];
    for (text, want) in cases {
        let e = err(text);
        assert!(e.starts_with("q.csv: ") && e.contains(want) && !e.contains('\n'), "{text:?}: {e}");
    }
}

#[test]
fn a_mimic_column_must_follow_its_master() {
    let urdf = r#"<robot name="m"><link name="a"/><link name="b"/><link name="c"/>
      <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><limit lower="0" upper="1"/></joint>
      <joint name="j2" type="revolute"><parent link="b"/><child link="c"/><limit lower="0" upper="2"/>
        <mimic joint="j1" multiplier="2"/></joint></robot>"#;
    let model = waldo_robot::parse_urdf(urdf, Path::new("m.urdf")).unwrap();
    let path = Path::new("q.csv");
    // Without the mimic's column, and with it agreeing.
    assert!(parse_joint_trajectory(b"t,j1\n0,0.5\n", path, &model).is_ok());
    assert!(parse_joint_trajectory(b"t,j1,j2\n0,0.5,1\n", path, &model).is_ok());
    let e = parse_joint_trajectory(b"t,j1,j2\n0,0.5,0.9\n", path, &model).unwrap_err().to_string();
    assert!(e.contains("line 2, column `j2`") && e.contains("does not follow its master `j1`"), "{e}");
}

#[test]
fn robot_hand_sessions_are_validated() {
    let root = tempfile::tempdir().unwrap();
    let urdf = tiny_hand(root.path());
    let joints = urdf.with_file_name("q.csv");
    let good =
        session_from_urdf(&UrdfOptions { urdf: &urdf, joints: &joints, human: None, placement: None }).unwrap().session;
    let check = |f: &dyn Fn(&mut Session)| {
        let mut s = good.clone();
        f(&mut s);
        s.validate().unwrap_err()
    };
    let e = check(&|s| {
        s.frames[1].robot_hand.pop();
    });
    assert!(e.contains("frames[1].robot_hand") && e.contains("5 poses for the 6 links"), "{e}");
    let e = check(&|s| s.frames[2].robot_hand[3] = [0.0; 7]);
    assert!(e.contains("frames[2].robot_hand[3]"), "{e}");
    let e = check(&|s| s.frames[0].robot_hand[0][1] = f64::NAN);
    assert!(e.contains("frames[0].robot_hand[0]"), "{e}");
    let e = check(&|s| s.header.robot_hand = None);
    assert!(e.contains("frames[0].robot_hand: the header has no `robot_hand`"), "{e}");
    let e = check(&|s| s.header.robot_hand.as_mut().unwrap().placement[3..].fill(0.0));
    assert!(e.contains("robot_hand.placement"), "{e}");
    let e = check(&|s| s.header.robot_hand.as_mut().unwrap().links[1].parent = Some(9));
    assert!(e.contains("robot_hand.links[1].parent"), "{e}");
    let e = check(&|s| {
        s.header.robot_hand.as_mut().unwrap().links[0].visuals[0].geometry =
            HandGeometry::Box { size: [1.0, -1.0, 1.0] }
    });
    assert!(e.contains("robot_hand.links[0].visuals[0]"), "{e}");
    let e = check(&|s| {
        if let HandGeometry::Mesh { url, .. } = &mut s.header.robot_hand.as_mut().unwrap().links[1].visuals[0].geometry
        {
            *url = "http://elsewhere.example/x.stl".into();
        }
    });
    assert!(e.contains("robot_hand.links[1].visuals[0].url"), "{e}");

    // Read from a file, quaternions of any scale come out unit.
    let mut s = good.clone();
    s.frames[1].robot_hand[2][3..].copy_from_slice(&[2.0, 0.0, 0.0, 0.0]);
    let path = root.path().join("s.json");
    s.write(&path).unwrap();
    let back = Session::read(&path).unwrap();
    assert_eq!(back.frames[1].robot_hand[2][3..], [1.0, 0.0, 0.0, 0.0]);
}

#[test]
fn a_program_for_the_hand_plays_as_its_joint_trajectory_does() {
    // The same three configurations as q.csv, as a `waldo-program/1` for the hand: its
    // movable joints in URDF order and units (metres for the slide).
    let root = tempfile::tempdir().unwrap();
    let urdf = tiny_hand(root.path());
    let program = |q2: f64| {
        format!(
            r#"{{"format": "waldo-program/1", "robot": "tiny", "joints": ["knuckle", "pip", "dip", "slide"],
  "samples": [{{"t": 0, "q": [0, 0, 0, 0]}}, {{"t": 0.1, "q": [0.5, 0.3, 0.2, 0.005]}}, {{"t": 0.2, "q": [1.5, {q2}, 1.6, 0.01]}}]}}"#
        )
    };
    let pp = urdf.with_file_name("program.json");
    std::fs::write(&pp, program(1.6)).unwrap();
    let csv = urdf.with_file_name("q.csv");
    let opts = |joints| UrdfOptions { urdf: &urdf, joints, human: None, placement: None };
    let from_program = session_from_urdf(&opts(&pp)).unwrap().session;
    let from_csv = session_from_urdf(&opts(&csv)).unwrap().session;
    from_program.validate().unwrap();
    assert_eq!(from_program.frames.len(), 3);
    for (a, b) in from_program.frames.iter().zip(&from_csv.frames) {
        assert_eq!(a.t, b.t);
        assert_eq!(a.robot_hand, b.robot_hand);
    }
    // And against forward kinematics of the last sample, the slide in mm.
    let model = read_urdf(&urdf).unwrap();
    let mut data = TreeData::new(&model);
    forward_kinematics(&model, &mut data, &[1.5, 1.6, 1.6, 10.0]);
    let poses: Vec<[f64; 7]> = data.link_poses.iter().map(pose7).collect();
    assert_eq!(from_program.frames[2].robot_hand, poses);
    // A program the hand cannot play is refused, naming the sample and joint.
    std::fs::write(&pp, program(1.7)).unwrap();
    let err = session_from_urdf(&opts(&pp)).unwrap_err().to_string();
    assert!(err.contains("program.json") && err.contains("samples[2].q[1] (pip)"), "{err}");
}
