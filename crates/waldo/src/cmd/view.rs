//! `waldo view DIR`: the live 3D view of a folder written by `waldo demo` or `waldo
//! simulate`, served on this machine (127.0.0.1 unless `--bind` says otherwise), and the
//! folder's static plots (`--plots OUT`); `waldo view --urdf HAND.urdf --joints Q.csv
//! [--human HUMAN.csv]`: a URDF robot hand playing a joint trajectory (`waldo retarget`'s)
//! beside the human hand's MediaPipe landmarks.

use std::io::Write;
use std::net::IpAddr;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use waldo_view::{
    serve, serve_with_meshes, session_from_folder, session_from_urdf, write_folder_plots, FolderOptions, Frame,
    Landmarks, LiveSession, MeshFiles, ServeOptions, Session, UrdfOptions, ViewError, DEFAULT_PORT,
};

#[derive(Args)]
pub struct ViewArgs {
    /// A folder written by `waldo demo` or `waldo simulate` (not with --urdf).
    #[arg(required_unless_present = "urdf", conflicts_with = "urdf")]
    pub dir: Option<PathBuf>,
    /// A URDF robot hand to show playing --joints (its OBJ and STL meshes drawn, capsules
    /// where it has none), instead of a folder.
    #[arg(long, value_name = "HAND.urdf", requires = "joints")]
    pub urdf: Option<PathBuf>,
    /// The joint trajectory the --urdf hand plays (`waldo retarget`'s CSV: frame, t, then
    /// its movable joints by name; radians, metres for prismatic joints), or the hand's
    /// program (a `waldo-program/1` JSON file, as `waldo demo --robot` and `waldo plan
    /// --urdf` write it).
    #[arg(long, value_name = "Q.csv|PROGRAM.json", requires = "urdf")]
    pub joints: Option<PathBuf>,
    /// MediaPipe landmarks (CSV frame, joint, x, y, z; metres, wrist frame) drawn as the
    /// human hand's bones beside the --urdf hand, at each row's time.
    #[arg(long, value_name = "HUMAN.csv", requires = "urdf")]
    pub human: Option<PathBuf>,
    /// Which demonstration (NAME of demo_NAME.csv); default: the first with a robot
    /// program, else with a tracked trajectory, else the first by name.
    #[arg(long, conflicts_with = "urdf")]
    pub demo: Option<String>,
    /// The hand profile for the commanded hand (default: the folder's calibrated
    /// profile, else truth_hand.json, else the defaults).
    #[arg(long, value_name = "HAND.json", conflicts_with = "urdf")]
    pub hand: Option<PathBuf>,
    /// The object trajectory to show (default: the demo's tracked one, else its truth).
    #[arg(long, value_name = "TRAJ.csv", conflicts_with = "urdf")]
    pub trajectory: Option<PathBuf>,
    /// A robot program (waldo-program/1) to show beside the hand.
    #[arg(long, value_name = "PROGRAM.json", conflicts_with = "urdf")]
    pub program: Option<PathBuf>,
    /// A waldo-session/1 layer file laid over the session (the folder's, or the --urdf
    /// hand's).
    #[arg(long, value_name = "SESSION.json")]
    pub layer: Option<PathBuf>,
    /// Port to listen on (0: any free port).
    #[arg(long, default_value_t = DEFAULT_PORT, allow_negative_numbers = true)]
    pub port: u16,
    /// Address to listen on. Anything but a loopback address shows the session to the
    /// network.
    #[arg(long, default_value = "127.0.0.1")]
    pub bind: IpAddr,
    /// Do not open a browser.
    #[arg(long)]
    pub no_open: bool,
    /// Write the folder's static plots (SVG) into OUT and exit.
    #[arg(long, value_name = "OUT", conflicts_with = "urdf")]
    pub plots: Option<PathBuf>,
    /// Write the assembled session (waldo-session/1 JSON) to FILE and exit.
    #[arg(long, value_name = "FILE")]
    pub export: Option<PathBuf>,
}

/// The session of `--urdf`, its mesh files, and notes.
fn urdf_session(a: &ViewArgs, urdf: &std::path::Path) -> Result<(Session, MeshFiles, Vec<String>)> {
    let joints = a.joints.as_deref().context("--urdf needs --joints Q.csv or PROGRAM.json")?;
    let human: Option<Vec<Landmarks>> = a
        .human
        .as_deref()
        .map(|p| {
            waldo_retarget::read_landmarks(p)
                .map(|frames| frames.iter().map(|f| Landmarks { t: f.t, points: f.points }).collect())
        })
        .transpose()?;
    let opts = UrdfOptions { urdf, joints, human: human.as_deref().zip(a.human.as_deref()), placement: None };
    let made = session_from_urdf(&opts)?;
    let mut session = made.session;
    if let Some(lp) = &a.layer {
        let layer = Session::read(lp)?;
        session.overlay(&layer);
        // The layer's robot hand, if it has one, must fit the trajectory's frames.
        session.validate().map_err(|m| anyhow::anyhow!("{}: laid over {}: {m}", lp.display(), urdf.display()))?;
        session.header.sources.push(format!("layers: {}", lp.display()));
    }
    Ok((session, made.meshes, made.notes))
}

pub fn run(a: ViewArgs) -> Result<()> {
    if let Some(urdf) = a.urdf.clone() {
        let (session, meshes, notes) = urdf_session(&a, &urdf)?;
        for n in &notes {
            errln!("note: {n}");
        }
        let hand = session.header.robot_hand.as_ref().map(|h| h.name.clone()).unwrap_or_default();
        let what =
            format!("{hand} playing {}", a.joints.as_deref().map(|p| p.display().to_string()).unwrap_or_default());
        return show(&a, session, meshes, &what);
    }
    let dir = a.dir.clone().context("a folder (DIR) or --urdf HAND.urdf --joints Q.csv")?;
    let opts = FolderOptions {
        demo: a.demo.clone(),
        hand: a.hand.clone(),
        trajectory: a.trajectory.clone(),
        program: a.program.clone(),
        layer: a.layer.clone(),
        ..FolderOptions::default()
    };
    if let Some(out) = &a.plots {
        // All the plots, or none: they are drawn into a staging folder, moved into `out`
        // only when every one has been written.
        let stage = waldo_io::StagedDir::new(out)?;
        let written = write_folder_plots(&dir, &opts, stage.path()).context("plots")?;
        if written.is_empty() {
            anyhow::bail!(
                "{}: no data to plot (calibration.csv, separation_report.json, demo_NAME_*.csv)",
                dir.display()
            );
        }
        let written: Vec<_> = written.iter().map(|p| stage.final_path(p)).collect();
        stage.commit()?;
        for p in written {
            outln!("{}", p.display())?;
        }
        return Ok(());
    }
    let folder = session_from_folder(&dir, &opts)?;
    for n in &folder.notes {
        errln!("note: {n}");
    }
    let what = match &folder.demo {
        Some(d) if folder.demos.len() > 1 => format!("demo {d} of {}", folder.demos.join(", ")),
        Some(d) => format!("demo {d}"),
        None => "session".into(),
    };
    show(&a, folder.session, folder.meshes, &what)
}

/// Export the session (`--export`), or serve it until stopped.
fn show(a: &ViewArgs, session: Session, meshes: MeshFiles, what: &str) -> Result<()> {
    if let Some(file) = &a.export {
        session.write(file)?;
        outln!("{}", file.display())?;
        return Ok(());
    }
    let frames = session.frames.len();
    let server =
        serve_with_meshes(LiveSession::finished(session), meshes, &ServeOptions { bind: a.bind, port: a.port })
            .map_err(|e| {
                let in_use =
                    matches!(&e, ViewError::Bind { source, .. } if source.kind() == std::io::ErrorKind::AddrInUse);
                let e = anyhow::Error::new(e);
                if in_use {
                    e.context(format!("port {} is taken (another `waldo view`? --port 0 picks a free one)", a.port))
                } else {
                    e
                }
            })?;
    if !a.bind.is_loopback() {
        errln!("warning: listening on {}: anyone who can reach this machine can see the session", server.addr());
    }
    let url = server.url();
    {
        let mut out = std::io::stdout().lock();
        writeln!(out, "waldo view: {url}  ({what}, {frames} frames; Ctrl-C to stop)")?;
        out.flush()?;
    }
    if !a.no_open {
        open_browser(&url);
    }
    server.wait();
    Ok(())
}

/// Ask the desktop to open the page; say how to open it by hand when it cannot.
fn open_browser(url: &str) {
    let opener = if cfg!(target_os = "macos") { "open" } else { "xdg-open" };
    let started = std::process::Command::new(opener)
        .arg(url)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn();
    if started.is_err() {
        errln!("note: could not start `{opener}`; open {url} in a browser");
    }
}

/// Options of a live view started by another command (`--view`).
#[derive(clap::Args, Clone, Debug)]
pub struct LiveViewArgs {
    /// Watch it in the live 3D view while it runs (served on loopback; Ctrl-C to stop
    /// after the run).
    #[arg(long)]
    pub view: bool,
    /// Port of the live view (0: any free port).
    #[arg(long, default_value_t = DEFAULT_PORT, allow_negative_numbers = true)]
    pub view_port: u16,
}

/// A command's live view (`--view`): a live session served on loopback, fed frames as
/// the run goes; when the run is over it keeps serving until the user stops the program,
/// and a run that fails takes the view down with the command.
pub struct LiveView {
    pub live: waldo_view::LiveSession,
    server: Option<waldo_view::server::ViewServer>,
}

impl LiveView {
    /// Serve a live session of `header` on the port of `args` and say where.
    pub fn start(args: &LiveViewArgs, header: waldo_view::Header) -> Result<Self> {
        let live = waldo_view::LiveSession::new(header);
        let server = waldo_view::server::serve(
            live.clone(),
            &waldo_view::server::ServeOptions { bind: IpAddr::from([127, 0, 0, 1]), port: args.view_port },
        )
        .context("--view-port")?;
        errln!("live view: {}", server.url());
        Ok(LiveView { live, server: Some(server) })
    }

    /// The run is over: keep serving until the user stops the program.
    pub fn finish_and_wait(mut self) {
        self.live.finish();
        if let Some(server) = self.server.take() {
            errln!("live view: the run is over; still serving {} (Ctrl-C to stop)", server.url());
            server.wait();
        }
    }
}

impl Drop for LiveView {
    fn drop(&mut self) {
        // A failed run: the command ends, and the view with it.
        if let Some(server) = self.server.take() {
            server.stop();
        }
    }
}

/// A live view of a tracking run: the commanded hand, the virtual hand's cylispheres,
/// the object and its contacts, frame by frame as the tracker publishes them, paced at
/// the recording's own time so that a person can watch it.
pub struct LiveTrack {
    live: LiveSession,
    server: waldo_view::server::ViewServer,
    data: waldo_hand::HandData,
    scratch: waldo_hand::HandData,
    start: std::time::Instant,
}

impl LiveTrack {
    /// Start serving an empty session for `scene`; prints the address on stderr.
    pub fn start(args: &LiveViewArgs, title: &str, scene: &waldo_scene::Scene) -> Result<Self> {
        let header = waldo_view::Header {
            title: title.to_string(),
            object: Some((&scene.object).into()),
            fingertip_radius: Some(scene.fingertip_radius),
            force_unit: Some("mm".into()),
            ..waldo_view::Header::default()
        };
        let live = LiveSession::new(header);
        let server =
            serve(live.clone(), &ServeOptions { bind: std::net::IpAddr::from([127, 0, 0, 1]), port: args.view_port })
                .context("--view-port")?;
        errln!("live view: {}", server.url());
        Ok(LiveTrack {
            live,
            server,
            data: waldo_hand::HandData::new(),
            scratch: waldo_hand::HandData::new(),
            start: std::time::Instant::now(),
        })
    }

    /// One tracker step's frame; waits until the record's time has come.
    pub fn push(
        &mut self,
        model: &waldo_track::TrackModel,
        row: &waldo_hand::GloveRow,
        k: usize,
        state: &waldo_track::TrackState,
        rec: &waldo_track::StepRecord,
    ) {
        let t = row.t.unwrap_or(k as f64 / 100.0);
        waldo_hand::forward_kinematics_record(&model.hand, &mut self.data, &row.record);
        let frame =
            tracker_frame(model, t, state, rec, &mut self.scratch).with_commanded(&self.data).with_object(&rec.pose);
        self.live.push(frame);
        let due = std::time::Duration::from_secs_f64(t.max(0.0));
        if let Some(wait) = due.checked_sub(self.start.elapsed()) {
            std::thread::sleep(wait.min(std::time::Duration::from_millis(200)));
        }
    }

    /// The run is over: keep serving until the user stops the program.
    pub fn finish_and_wait(self) {
        self.live.finish();
        errln!("live view: the run is over; still serving {} (Ctrl-C to stop)", self.server.url());
        self.server.wait();
    }
}

/// What the tracker knows and a folder does not: the virtual hand's cylispheres and the
/// contacts with their forces, as a frame of a layer (`waldo-session/1`).
pub fn tracker_frame(
    model: &waldo_track::TrackModel,
    t: f64,
    state: &waldo_track::TrackState,
    rec: &waldo_track::StepRecord,
    scratch: &mut waldo_hand::HandData,
) -> Frame {
    let mut frame = Frame::new(t);
    let r = model.scene.fingertip_radius;
    for digit in waldo_track::hand::cylispheres(&model.hand, &state.virtual_joints, r, scratch) {
        for c in digit {
            frame.add_cylisphere(&c.a, &c.b, c.radius);
        }
    }
    for (i, f) in waldo_hand::Finger::ALL.iter().enumerate() {
        if rec.contacts[i] {
            frame.add_contact(f.name(), &rec.contact_points[i], Some(&rec.forces[i]));
        }
    }
    frame
}
