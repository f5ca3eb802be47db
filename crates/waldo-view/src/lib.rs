//! # waldo-view
//!
//! The live 3D view of waldo (thesis Sec. 6.2, Figure 6-1): in a web browser, served on
//! this machine, the **commanded hand** (what the glove measures, fitted to the
//! calibrated model: black lines), the **virtual hand** (the model hand that touches the
//! object: cylispheres), the **object** (and its true pose, when known, as a grey ghost),
//! **contacts** with their **forces**, the **robot hand** with its **fingertip
//! paths**, and any **robot hand read from URDF**, link by link with its meshes; a
//! timeline scrubs a recorded session and plays it at any speed, and a live session grows
//! while the command that makes it runs.
//!
//! - [`Session`], [`Frame`], [`Header`]: the `waldo-session/1` document (below).
//! - [`session_from_folder`]: a session assembled from a folder that `waldo demo` or
//!   `waldo simulate` wrote ([`folder`] says which files it reads).
//! - [`session_from_urdf`]: a URDF robot hand playing a joint trajectory (`waldo
//!   retarget`'s), beside a human hand's MediaPipe landmarks ([`robot_hand`] says how
//!   meshes are found and the trajectory is read).
//! - [`LiveSession`] + [`serve`]: a shared, appendable session and the HTTP server that
//!   shows it; [`ViewServer`] stops when dropped. [`serve_with_meshes`] also sends the
//!   mesh files of a robot hand's [`MeshFiles`] allow-list, and no other file.
//! - [`write_folder_plots`]: the static SVG plots of a folder ([`plots`]).
//!
//! ## Feeding the view from a running command (`--view`)
//!
//! ```no_run
//! use waldo_view::{serve, Frame, Header, LiveSession, ObjectShape, ServeOptions};
//! # fn run(model: &waldo_hand::HandModel, rec: &waldo_hand::GloveRecording) -> Result<(), waldo_view::ViewError> {
//! let live = LiveSession::new(Header {
//!     title: "waldo track".into(),
//!     object: Some(ObjectShape::Sphere { radius: 25.0 }),
//!     ..Header::default()
//! });
//! let server = serve(live.clone(), &ServeOptions { port: 0, ..ServeOptions::default() })?;
//! eprintln!("view: {}", server.url());
//! let mut data = waldo_hand::HandData::new();
//! for (k, row) in rec.rows.iter().enumerate() {
//!     waldo_hand::forward_kinematics_record(model, &mut data, &row.record);
//!     let pose = nalgebra::Isometry3::identity(); // the tracker's object pose
//!     live.push(Frame::new(k as f64 / 100.0).with_commanded(&data).with_object(&pose));
//! }
//! live.finish(); // the page stops polling; keep `server` alive while someone watches
//! # Ok(()) }
//! ```
//!
//! The page polls `/session.json?since=N` every 0.4 s while the session is not finished
//! and follows the newest frame (unless the reader scrubs).
//!
//! ## The `waldo-session/1` document
//!
//! Units mm and s. A pose is `[x, y, z, qw, qx, qy, qz]`; a polyline is a flat list
//! `[x0, y0, z0, x1, y1, z1, …]`.
//!
//! ```json
//! {
//!   "format": "waldo-session/1",
//!   "title": "demo roll",
//!   "sources": ["commanded hand: demo_roll.csv under hand.json"],
//!   "object": {"shape": "sphere", "radius": 25.0},
//!   "fingertip_radius": 8.0,
//!   "force_unit": "N",
//!   "robot": {"name": "dexter", "fingers": ["left", "right"], "tip_radius": [10, 10],
//!             "link_radius": 5, "placement": [-40, 0, -200, 0.5, -0.5, -0.5, -0.5]},
//!   "robot_hand": {"name": "allegro_right", "placement": [0, 0, -200, 0.5, 0.5, 0.5, 0.5],
//!     "links": [
//!       {"name": "base_link", "visuals": [{"shape": "mesh", "url": "/mesh/0/base_link.obj",
//!         "format": "obj", "scale": [1000, 1000, 1000], "file": "meshes/visual/base_link.obj",
//!         "origin": [0,0,0, 1,0,0,0]}]},
//!       {"name": "palm", "parent": 0, "visuals": [{"shape": "capsule", "radius": 4.5,
//!         "length": 30, "origin": [0,0,-15, 0,1,0,0]}]},
//!       {"name": "link_0.0", "parent": 0, "visuals": [{"shape": "box", "size": [20, 27, 16],
//!         "origin": [0,0,8, 1,0,0,0]}]}, ...]},
//!   "frames": [
//!     {"t": 0.0,
//!      "commanded": [[0,0,0, 10,0,0, 50,5,20], ...],
//!      "virtual": [[ax,ay,az, bx,by,bz, r], ...],
//!      "object": [60,45,-10, 1,0,0,0],
//!      "truth": [60,45,-10, 1,0,0,0],
//!      "contacts": [{"finger": "index", "point": [x,y,z], "force": [fx,fy,fz]}],
//!      "robot": [[-30,0,0, -30,100,0, -30,200,0], [30,0,0, ...]],
//!      "robot_object": [0,180,0, 1,0,0,0],
//!      "robot_contacts": [{"finger": "left", "point": [x,y,0], "force": [fx,fy,0]}],
//!      "robot_hand": [[0,0,0, 1,0,0,0], [0,0,-65, 1,0,0,0], [0,43.5,-1.5, 0.99,-0.04,0,0], ...]}
//!   ]
//! }
//! ```
//!
//! Every field of a frame but `t` is optional, and so is every header field but
//! `format`. `commanded`, `virtual`, `object`, `truth` and `contacts` are in the hand's
//! base frame; `robot`, `robot_object` and `robot_contacts` in the robot's frame, which
//! `robot.placement` puts into the view (default: [`default_placement`], beside the
//! hand). The server adds `first`, `total` and `done` to what it sends.
//!
//! **A planar robot exploring an object** (`waldo explore --view`): the header's object
//! may be an `outline` (`{"shape": "outline", "points": [x0, y0, …], "half_length": H}`,
//! a closed outline in the object's x–y plane extruded ±H), and `robot.palm` a segment
//! `[x0, y0, x1, y1]` drawn as a slab; a frame's `robot_estimate` is where the robot
//! believes its object is (robot frame), `measured` the outline points it has measured
//! since the previous frame (flat x, y pairs in the estimated object frame; the outline
//! at frame k is frame k − 1's, cut to its first `measured_keep` points when that is
//! given, then these), `features` what it found on the object (x, y pairs in the same
//! frame: the crests of ridges), and `label` a line of text the page shows with the
//! frame.
//!
//! **The URDF robot hand** (`robot_hand`, optional). The header lists the hand's links in
//! a fixed order, each with its `parent` (an index; absent for the root) and its
//! `visuals`: a `shape` — `mesh` (`url` on the view's server, `format` `obj` or `stl`,
//! `scale` from the file's units to mm, i.e. the URDF's scale × 1000, and the `file` as
//! the URDF names it), `box` (`size`, full, centred), `cylinder` and `capsule` (`radius`,
//! `length` of the cylinder, along z, centred; a capsule adds a half ball on each end),
//! `sphere` (`radius`) — placed by `origin` (visual → link frame). Frame k's
//! `robot_hand` is every link's pose (link → the hand's root frame), one per link in the
//! header's order; `robot_hand.placement` puts the root frame into the view (default
//! [`default_hand_placement`]: beside the hand, beyond its little finger). Read
//! sessions are checked: finite numbers, non-negative sizes, quaternions that can be made
//! unit (they are then made unit), parents that are other links, mesh URLs that are
//! paths on the server, and as many poses per frame as the header has links (none in a
//! document without `robot_hand`).
//!
//! **Layer files.** A command that knows more than the folder's standard files (the
//! tracker's virtual hand and contact forces, the robot's contacts)
//! writes a `waldo-session/1` file `demo_NAME_session.json` (or `session.json`) beside
//! them: frame k of the layer is laid over frame k of the assembled session, each
//! non-empty field replacing the assembled one ([`Session::overlay`]).

pub mod assets;
pub mod error;
pub mod folder;
pub mod live;
pub mod plots;
pub mod robot_hand;
pub mod server;
pub mod session;

pub use error::ViewError;
pub use folder::{demos_in, session_from_folder, FolderOptions, FolderSession};
pub use live::LiveSession;
pub use plots::write_folder_plots;
pub use robot_hand::{
    hand_layer, landmark_polylines, read_joint_trajectory, resolve_mesh, session_from_urdf, HandLayer, JointTrajectory,
    Landmarks, MeshFile, MeshFiles, UrdfOptions, UrdfSession,
};
pub use server::{serve, serve_with_meshes, ServeOptions, ViewServer, DEFAULT_PORT};
pub use session::{
    commanded_polylines, default_hand_placement, default_placement, pose7, segment_count, Contact, Frame, HandGeometry,
    HandLink, HandVisual, Header, MeshFormat, ObjectShape, RobotHandInfo, RobotInfo, Session, SESSION_FORMAT,
};
