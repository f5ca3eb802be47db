//! `waldo view DIR`: the live 3D view of a folder written by `waldo demo` or `waldo
//! simulate`, served on this machine (127.0.0.1 unless `--bind` says otherwise), and the
//! folder's static plots (`--plots OUT`).

use std::io::Write;
use std::net::IpAddr;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use waldo_view::{serve, session_from_folder, write_folder_plots, FolderOptions, LiveSession, ServeOptions, ViewError, DEFAULT_PORT};

#[derive(Args)]
pub struct ViewArgs {
    /// A folder written by `waldo demo` or `waldo simulate`.
    pub dir: PathBuf,
    /// Which demonstration (NAME of demo_NAME.csv); default: the first with a robot
    /// program, else with a tracked trajectory, else the first by name.
    #[arg(long)]
    pub demo: Option<String>,
    /// The hand profile for the commanded hand (default: the folder's calibrated
    /// profile, else truth_hand.json, else the defaults).
    #[arg(long, value_name = "HAND.json")]
    pub hand: Option<PathBuf>,
    /// The object trajectory to show (default: the demo's tracked one, else its truth).
    #[arg(long, value_name = "TRAJ.csv")]
    pub trajectory: Option<PathBuf>,
    /// A robot program (waldo-program/1) to show beside the hand.
    #[arg(long, value_name = "PROGRAM.json")]
    pub program: Option<PathBuf>,
    /// A waldo-session/1 layer file laid over the folder's session.
    #[arg(long, value_name = "SESSION.json")]
    pub layer: Option<PathBuf>,
    /// Port to listen on (0: any free port).
    #[arg(long, default_value_t = DEFAULT_PORT)]
    pub port: u16,
    /// Address to listen on. Anything but a loopback address shows the session to the
    /// network.
    #[arg(long, default_value = "127.0.0.1")]
    pub bind: IpAddr,
    /// Do not open a browser.
    #[arg(long)]
    pub no_open: bool,
    /// Write the folder's static plots (SVG) into OUT and exit.
    #[arg(long, value_name = "OUT")]
    pub plots: Option<PathBuf>,
    /// Write the assembled session (waldo-session/1 JSON) to FILE and exit.
    #[arg(long, value_name = "FILE")]
    pub export: Option<PathBuf>,
}

pub fn run(a: ViewArgs) -> Result<()> {
    let opts = FolderOptions {
        demo: a.demo.clone(),
        hand: a.hand.clone(),
        trajectory: a.trajectory.clone(),
        program: a.program.clone(),
        layer: a.layer.clone(),
        ..FolderOptions::default()
    };
    if let Some(out) = &a.plots {
        let written = write_folder_plots(&a.dir, &opts, out).context("plots")?;
        if written.is_empty() {
            anyhow::bail!("{}: no data to plot (calibration.csv, separation.csv, demo_NAME_*.csv)", a.dir.display());
        }
        for p in written {
            println!("{}", p.display());
        }
        return Ok(());
    }
    let folder = session_from_folder(&a.dir, &opts)?;
    for n in &folder.notes {
        eprintln!("note: {n}");
    }
    if let Some(file) = &a.export {
        folder.session.write(file)?;
        println!("{}", file.display());
        return Ok(());
    }
    let frames = folder.session.frames.len();
    let what = match &folder.demo {
        Some(d) if folder.demos.len() > 1 => format!("demo {d} of {}", folder.demos.join(", ")),
        Some(d) => format!("demo {d}"),
        None => "session".into(),
    };
    let server = serve(LiveSession::finished(folder.session), &ServeOptions { bind: a.bind, port: a.port }).map_err(|e| {
        let in_use = matches!(&e, ViewError::Bind { source, .. } if source.kind() == std::io::ErrorKind::AddrInUse);
        let e = anyhow::Error::new(e);
        if in_use {
            e.context(format!("port {} is taken (another `waldo view`? --port 0 picks a free one)", a.port))
        } else {
            e
        }
    })?;
    if !a.bind.is_loopback() {
        eprintln!("warning: listening on {}: anyone who can reach this machine can see the session", server.addr());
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
        eprintln!("note: could not start `{opener}`; open {url} in a browser");
    }
}
