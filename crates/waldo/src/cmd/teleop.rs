//! `waldo teleop`: the glove drives Dexter (or the Ch. 3 robot) under impedance control,
//! its fingertip forces come back through the CyberGrasp's cables (thesis Ch. 5); `waldo
//! teleop experiment` runs the thesis's experiments on simulated operators.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand, ValueEnum};
use serde_json::{json, Value};
use waldo_teleop::experiments::timed::{SubjectRuns, TimedSummary};
use waldo_teleop::experiments::{force, knob, size, stacking, stiffness};
use waldo_teleop::log::HEADER;
use waldo_teleop::mapping::MappingKind;
use waldo_teleop::{GloveChoice, ObjectSpec, Report, RunOptions, Session, SessionOptions};

use crate::output::print_json;

#[derive(Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct TeleopArgs {
    #[command(subcommand)]
    pub command: Option<TeleopCommand>,
    #[command(flatten)]
    pub run: RunArgs,
}

#[derive(Subcommand)]
pub enum TeleopCommand {
    /// Run one of the thesis's experiments (size, force, stiffness, stacking, knob) on
    /// simulated operators.
    Experiment(ExperimentArgs),
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum OnOff {
    On,
    Off,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MappingArg {
    /// Thumb–middle distance → fingertip surface distance, both fingers.
    Distance,
    /// The middle finger drives the right fingertip against a wall (needs a block).
    Single,
}

#[derive(Args)]
pub struct RunArgs {
    /// The robot: `dexter` (Sec. 5.2.2.1, two joints a finger) or `explorer` (the Ch. 3
    /// exploration hand, three joints a finger).
    #[arg(long, default_value = "dexter")]
    pub robot: String,
    /// The glove: sim[:SEED] (the simulated wearer), file:REC.csv or serial:PATH[@BAUD].
    #[arg(long, default_value = "sim")]
    pub glove: String,
    /// With a serial glove: how long an unplugged glove is waited for, the robot held,
    /// before the run ends (s).
    #[arg(long, value_name = "SECONDS", default_value_t = 30.0, allow_negative_numbers = true)]
    pub reconnect: f64,
    /// The person's calibrated hand profile (default: the simulated wearer's glove
    /// calibrated from its pinches, or the default hand for a recording).
    #[arg(long)]
    pub hand: Option<PathBuf>,
    /// The object between the fingers (waldo-teleop-object/1 JSON; default: the
    /// thesis's 75 mm acrylic block).
    #[arg(long)]
    pub object: Option<PathBuf>,
    /// Force feedback through the CyberGrasp.
    #[arg(long, value_enum, default_value = "on")]
    pub feedback: OnOff,
    /// Length of the run (s).
    #[arg(long, default_value_t = 10.0)]
    pub seconds: f64,
    /// Run the loops as threads on the wall clock.
    #[arg(long)]
    pub realtime: bool,
    /// The servo log (CSV, one row per tick).
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// The impedance law's stiffness (N/m).
    #[arg(long, default_value_t = 525.0)]
    pub impedance: f64,
    /// The mapping of Sec. 5.1.1.
    #[arg(long, value_enum, default_value = "distance")]
    pub mapping: MappingArg,
    /// Print one JSON document.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub view: crate::cmd::view::LiveViewArgs,
}

#[derive(Args)]
pub struct ExperimentArgs {
    /// size, force, stiffness, stacking or knob.
    pub name: String,
    /// Simulated operators (default 12, as the thesis had for Sec. 5.1.2).
    #[arg(long)]
    pub operators: Option<usize>,
    /// With a person: the protocol run with their glove, the person answering on the
    /// terminal (prompts on stderr, answers on stdin).
    #[arg(long)]
    pub interactive: bool,
    /// With --interactive: the person's glove, serial:PATH[@BAUD] or file:REC.csv (a
    /// recording standing in for the hand).
    #[arg(long)]
    pub glove: Option<String>,
    /// With --interactive: the person's calibrated hand profile (default: the default
    /// hand).
    #[arg(long)]
    pub hand: Option<PathBuf>,
    /// With a serial glove: how long an unplugged glove is waited for (s).
    #[arg(long, value_name = "SECONDS", default_value_t = 30.0)]
    pub reconnect: f64,
    /// Seed of the operators' hands, noise and orders.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print one JSON document.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: TeleopArgs) -> Result<()> {
    match a.command {
        Some(TeleopCommand::Experiment(e)) => experiment(e),
        None => teleop(a.run),
    }
}

/// `--reconnect S`: how long a lost glove is waited for.
fn reconnect_window(seconds: f64) -> Result<std::time::Duration> {
    if !(0.0..=1e5).contains(&seconds) {
        bail!("--reconnect must be between 0 and 1e5 s, got {seconds}");
    }
    Ok(std::time::Duration::from_secs_f64(seconds))
}

fn teleop(a: RunArgs) -> Result<()> {
    if !matches!(a.robot.as_str(), "dexter" | "explorer") {
        bail!("--robot {}: expected `dexter` or `explorer` (the Ch. 3 robot)", a.robot);
    }
    let glove = GloveChoice::parse(&a.glove).map_err(anyhow::Error::msg)?;
    let reconnect = reconnect_window(a.reconnect)?;
    let hand = match &a.hand {
        Some(p) => Some(waldo_hand::HandProfile::read(p)?),
        None => None,
    };
    let object = match &a.object {
        Some(p) => ObjectSpec::read(p)?,
        None => ObjectSpec::rigid_block(75.0),
    };
    if !(a.seconds > 0.0 && a.seconds <= 1e6) {
        bail!("--seconds must be in (0, 1e6], got {}", a.seconds);
    }
    let opts = SessionOptions {
        glove,
        reconnect,
        hand,
        object: Some(object),
        feedback: a.feedback == OnOff::On,
        stiffness_n_per_m: a.impedance,
        mapping: match a.mapping {
            MappingArg::Distance => MappingKind::Distance,
            MappingArg::Single => MappingKind::Single,
        },
        run: RunOptions { seconds: a.seconds, realtime: a.realtime, ..RunOptions::default() },
        ..SessionOptions::default()
    };
    let (report, live) = match a.robot.as_str() {
        "explorer" => run_session(Session::with_robot(waldo_teleop::robot::Robot::explorer(), &opts)?, &a, &object)?,
        _ => run_session(Session::new(&opts)?, &a, &object)?,
    };
    let v = report_json(&report, &opts, &a.robot);
    print_report(&v, &report, &a)?;
    if let Some(v) = live {
        v.finish_and_wait();
    }
    Ok(())
}

/// Run a session, the log streamed and the view (when asked for) fed; the view is
/// returned to keep serving.
fn run_session<const N: usize>(
    mut session: Session<N>,
    a: &RunArgs,
    object: &ObjectSpec,
) -> Result<(Report, Option<LiveTeleop>)> {
    let mut log = match &a.log {
        Some(p) => Some(LogFile::create(p)?),
        None => None,
    };
    let mut live = if a.view.view {
        Some(LiveTeleop::start(&a.view, session.setup.robot.model.clone(), object, a.realtime)?)
    } else {
        None
    };
    let report = session.run(&mut |r| {
        if let Some(l) = log.as_mut() {
            l.row(r)
        }
        if let Some(v) = live.as_mut() {
            v.push(r);
        }
    })?;
    if let Some(l) = log {
        l.finish()?;
    }
    Ok((report, live))
}

fn print_report(v: &Value, report: &Report, a: &RunArgs) -> Result<()> {
    if a.json {
        print_json(v)
    } else {
        outln!(
            "{} servo ticks at {} Hz{}: {} deadline misses, glove-to-command latency p50 {:.3} / p99 {:.3} / max {:.3} ms",
            report.ticks,
            report.servo_hz,
            if a.realtime { " on the wall clock" } else { " on simulated time" },
            report.deadline_misses,
            report.latency_p50_ms,
            report.latency_p99_ms,
            report.latency_max_ms
        )?;
        outln!(
            "impedance {} N/m; largest sensed force {:.2} N, rendered {:.2} N, delivered {:.2} N; safe holds {}",
            report.impedance_n_per_m,
            report.max_force_n,
            report.max_render_n,
            report.max_delivered_n,
            report.holds
        )?;
        Ok(())
    }
}

/// The live view of a teleoperation run (`waldo teleop --view`): the robot's fingers as the
/// encoders put them, the commanded fingertips (small balls), the object, and each
/// fingertip's sensed force at its contact, at 30 frames a second; a run on simulated
/// time is paced to the wall clock so that it can be watched.
struct LiveTeleop {
    view: crate::cmd::view::LiveView,
    robot: waldo_robot::RobotModel,
    object: ObjectSpec,
    realtime: bool,
    start: std::time::Instant,
    next_t: f64,
    q: Vec<f64>,
    points: Vec<nalgebra::Point2<f64>>,
}

/// Frames a second of the teleoperation view (Sec. 5.2.3: the view at 30 Hz or more).
const VIEW_HZ: f64 = 30.0;

impl LiveTeleop {
    fn start(
        args: &crate::cmd::view::LiveViewArgs,
        robot: waldo_robot::RobotModel,
        object: &ObjectSpec,
        realtime: bool,
    ) -> Result<Self> {
        let header = teleop_header(&robot, object);
        let view = crate::cmd::view::LiveView::start(args, header)?;
        Ok(LiveTeleop {
            view,
            robot,
            object: *object,
            realtime,
            start: std::time::Instant::now(),
            next_t: 0.0,
            q: Vec::new(),
            points: Vec::new(),
        })
    }

    fn push(&mut self, r: &waldo_teleop::log::LogRow) {
        if r.t + 1e-9 < self.next_t {
            return;
        }
        // On a fixed schedule of frames (not from the row drawn, which would lose the
        // part of a tick each frame), catching up after a gap.
        let next = self.next_t + 1.0 / VIEW_HZ;
        self.next_t = if next < r.t { r.t + 1.0 / VIEW_HZ } else { next };
        let frame = teleop_frame(&self.robot, &self.object, r, &mut self.q, &mut self.points);
        self.view.live.push(frame);
        if !self.realtime {
            if let Some(wait) = std::time::Duration::from_secs_f64(r.t.max(0.0)).checked_sub(self.start.elapsed()) {
                std::thread::sleep(wait.min(std::time::Duration::from_millis(200)));
            }
        }
    }
}

impl LiveTeleop {
    /// The run is over: keep serving until the user stops the program.
    fn finish_and_wait(self) {
        self.view.finish_and_wait();
    }
}

/// The view's header for the robot and `object`: the robot's two fingers and the two
/// commanded fingertips as chains, the object's shape in the robot's plane (a block
/// 50 mm deep, the knob 400 mm long across the plane).
fn teleop_header(robot: &waldo_robot::RobotModel, object: &ObjectSpec) -> waldo_view::Header {
    let mut fingers: Vec<String> = robot.fingers.iter().map(|f| f.name.clone()).collect();
    let mut tip_radius: Vec<f64> = robot.fingers.iter().map(|f| f.tip_radius).collect();
    for f in &robot.fingers {
        fingers.push(format!("{} command", f.name));
        tip_radius.push(3.0);
    }
    let shape = match object.shape {
        waldo_teleop::Shape::Block { width_mm, .. } => {
            waldo_view::ObjectShape::Box { half_extents: [width_mm / 2.0, width_mm / 2.0, 25.0], corner_radius: 1.0 }
        }
        waldo_teleop::Shape::Cylinder { radius_mm } => {
            waldo_view::ObjectShape::Cylinder { radius: radius_mm, half_length: 200.0 }
        }
    };
    waldo_view::Header {
        title: format!("waldo teleop: {}", robot.name),
        object: Some(shape),
        force_unit: Some("N".into()),
        robot: Some(waldo_view::RobotInfo {
            name: robot.name.clone(),
            fingers,
            tip_radius,
            link_radius: 5.0,
            placement: waldo_view::default_placement(),
            object_radius: None,
            palm: None,
        }),
        ..waldo_view::Header::default()
    }
}

/// One servo row as a view frame (robot frame): each finger's chain at its encoders'
/// joints, the commanded fingertips, the object's pose, each
/// touching fingertip's sensed force at its contact, and the CyberGrasp's delivered cable
/// tension on the person's thumb and middle finger, drawn at the commanded fingertips
/// they move, pulling them open (away from the object); the label gives the rendered
/// (commanded) and delivered tensions.
fn teleop_frame(
    robot: &waldo_robot::RobotModel,
    object: &ObjectSpec,
    r: &waldo_teleop::log::LogRow,
    q: &mut Vec<f64>,
    points: &mut Vec<nalgebra::Point2<f64>>,
) -> waldo_view::Frame {
    use nalgebra::Point3;
    let mut f = waldo_view::Frame::new(r.t);
    for (i, finger) in robot.fingers.iter().enumerate() {
        // The encoders' joints (a finger of more joints than the row keeps: its tip).
        let n = finger.dof();
        if n <= r.joints[i].len() {
            q.clear();
            q.extend_from_slice(&r.joints[i][..n]);
            finger.points(q, points);
            f.add_robot_chain(points.iter().map(|p| Point3::new(p.x, p.y, 0.0)));
        } else {
            f.add_robot_chain([Point3::new(r.pos[i].x, r.pos[i].y, 0.0)]);
        }
    }
    for c in &r.cmd {
        f.add_robot_chain([Point3::new(c.x, c.y, 0.0)]);
    }
    let half = 0.5 * r.object_angle;
    f.robot_object = Some([r.object_centre.x, r.object_centre.y, 0.0, half.cos(), 0.0, 0.0, half.sin()]);
    for (i, finger) in robot.fingers.iter().enumerate() {
        if !r.touching[i] {
            continue;
        }
        let toward = -away_from(object, r, &r.pos[i]);
        let p = r.pos[i] + toward * finger.tip_radius;
        f.robot_contacts.push(waldo_view::Contact {
            finger: finger.name.clone(),
            point: [p.x, p.y, 0.0],
            force: Some([r.force[i].x, r.force[i].y, 0.0]),
        });
    }
    // The cables: thumb on the left fingertip's command, middle on the right's.
    for (i, name) in ["thumb cable", "middle cable"].into_iter().enumerate() {
        if !(r.delivered[i] > 0.0) {
            continue;
        }
        let pull = away_from(object, r, &r.cmd[i]) * r.delivered[i];
        f.robot_contacts.push(waldo_view::Contact {
            finger: name.into(),
            point: [r.cmd[i].x, r.cmd[i].y, 0.0],
            force: Some([pull.x, pull.y, 0.0]),
        });
    }
    f.label = Some(format!(
        "cable tension, rendered / delivered: thumb {:.2} / {:.2} N, middle {:.2} / {:.2} N",
        r.render[0], r.delivered[0], r.render[1], r.delivered[1]
    ));
    f
}

/// The direction from the object toward `p` that its surface faces there: along x for a
/// block (its faces are square to x), radial for the cylinder.
fn away_from(object: &ObjectSpec, r: &waldo_teleop::log::LogRow, p: &nalgebra::Point2<f64>) -> nalgebra::Vector2<f64> {
    let away = (p - r.object_centre).try_normalize(1e-9).unwrap_or_else(nalgebra::Vector2::zeros);
    match object.shape {
        waldo_teleop::Shape::Block { .. } => nalgebra::Vector2::new(away.x.signum(), 0.0),
        waldo_teleop::Shape::Cylinder { .. } => away,
    }
}

/// The servo log, streamed to a temporary file beside the target and renamed over it
/// when the run has ended well (nothing half-written; memory flat however long the run).
struct LogFile {
    path: PathBuf,
    tmp: PathBuf,
    out: Option<BufWriter<File>>,
    line: String,
    error: Option<std::io::Error>,
}

impl LogFile {
    fn create(path: &Path) -> Result<Self> {
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "log".into());
        let tmp = path.with_file_name(format!(".{name}.{}.tmp", std::process::id()));
        let file = File::create(&tmp).with_context(|| format!("writing the log {}", path.display()))?;
        let mut out = BufWriter::new(file);
        let error = writeln!(out, "{HEADER}").err();
        Ok(LogFile { path: path.to_path_buf(), tmp, out: Some(out), line: String::with_capacity(256), error })
    }

    fn row(&mut self, r: &waldo_teleop::log::LogRow) {
        if self.error.is_some() {
            return;
        }
        self.line.clear();
        r.write_csv(&mut self.line);
        if let Some(out) = self.out.as_mut() {
            self.error = out.write_all(self.line.as_bytes()).err();
        }
    }

    fn finish(mut self) -> Result<()> {
        let out = self.out.take().expect("the log is open until it is finished");
        let done = match self.error.take() {
            Some(e) => Err(e),
            None => out.into_inner().map_err(|e| e.into_error()).and_then(|f| f.sync_all()),
        };
        done.and_then(|()| std::fs::rename(&self.tmp, &self.path))
            .with_context(|| format!("writing the log {}", self.path.display()))
    }
}

impl Drop for LogFile {
    fn drop(&mut self) {
        // Not finished (an error, or finished and renamed): no temporary file stays.
        let _ = std::fs::remove_file(&self.tmp);
    }
}

fn report_json(r: &Report, o: &SessionOptions, robot: &str) -> Value {
    json!({
        "robot": robot,
        "ticks": r.ticks,
        "servo_hz": r.servo_hz,
        "deadline_misses": r.deadline_misses,
        "latency_ms": {"p50": r.latency_p50_ms, "p99": r.latency_p99_ms, "max": r.latency_max_ms},
        "impedance_n_per_m": r.impedance_n_per_m,
        "max_force_n": r.max_force_n,
        "max_render_n": r.max_render_n,
        "max_delivered_n": r.max_delivered_n,
        "lateness_ms": {"p99": r.lateness_p99_ms, "max": r.lateness_max_ms},
        "glove_records": r.glove_records,
        "glove_errors": r.glove_errors,
        "holds": r.holds,
        "hold_ticks": r.hold_ticks,
        "log_dropped": r.log_dropped,
        "servo_priority": if r.servo_fifo { "fifo" } else { "normal" },
        "feedback": o.feedback,
        "realtime": o.run.realtime,
    })
}

/// The text report of a timed task (Sec. 5.2.4): each subject's best runs and ratio,
/// then the mean ratio with its interval and the failures.
fn print_timed(subjects: &[SubjectRuns], s: &TimedSummary) -> Result<()> {
    let secs = |v: Option<f64>| v.map_or("—".to_string(), |t| format!("{t:.1} s"));
    for r in subjects {
        outln!(
            "  operator {:>2} (first {}): best with feedback {}, without {}, ratio {}; failures {} with, {} without",
            r.subject + 1,
            if r.first_feedback { "with" } else { "without" },
            secs(r.best_on_s),
            secs(r.best_off_s),
            r.ratio.map_or("—".to_string(), |v| format!("{v:.2}")),
            r.failures(true),
            r.failures(false)
        )?;
    }
    match (s.mean_ratio, s.ratio_ci95) {
        (Some(m), Some([lo, hi])) => outln!(
            "mean time ratio (best without / best with feedback) {m:.2}, bootstrap 95 % interval {lo:.2}..{hi:.2} ({} operators)",
            s.with_ratio
        )?,
        _ => outln!("no operator finished in both conditions: no time ratio")?,
    }
    outln!(
        "failed trials: {}/{} with feedback, {}/{} without (bootstrap α of more failures without: {:.2})",
        s.failures_on,
        s.trials_on,
        s.failures_off,
        s.trials_off,
        s.failure_alpha
    )?;
    Ok(())
}

/// The person's terminal: prompts on stderr, answers from stdin.
struct StdTerminal;

impl waldo_teleop::experiments::person::Terminal for StdTerminal {
    fn say(&mut self, text: &str) -> Result<(), waldo_teleop::TeleopError> {
        eprintln!("{text}");
        Ok(())
    }
    fn ask(&mut self, question: &str) -> Result<String, waldo_teleop::TeleopError> {
        use std::io::BufRead;
        eprint!("{question} ");
        let _ = std::io::stderr().flush();
        let mut line = String::new();
        match std::io::stdin().lock().read_line(&mut line) {
            Ok(0) => Err(waldo_teleop::TeleopError::Options("no answer: the input ended".into())),
            Ok(_) => Ok(line.trim_end_matches(['\n', '\r']).to_string()),
            Err(e) => Err(waldo_teleop::TeleopError::Options(format!("reading the answer: {e}"))),
        }
    }
}

/// An experiment with a person at the terminal.
fn interactive(e: &ExperimentArgs) -> Result<Value> {
    use waldo_teleop::experiments::person::{self, Lab};
    if e.operators.is_some() {
        bail!("--operators is for the simulated operators; with --interactive the person is the one operator");
    }
    let Some(glove) = &e.glove else {
        bail!("--interactive needs the person's glove: --glove serial:PATH[@BAUD] or --glove file:REC.csv");
    };
    let glove = GloveChoice::parse(glove).map_err(anyhow::Error::msg)?;
    let reconnect = reconnect_window(e.reconnect)?;
    let hand = match &e.hand {
        Some(p) => waldo_hand::HandProfile::read(p)?,
        None => waldo_hand::HandProfile::default(),
    };
    let mut term = StdTerminal;
    let mut lab = Lab::new(glove, hand, reconnect, &mut term)?;
    let head = |name: &str| json!({"experiment": name, "operators": 1, "seed": e.seed, "interactive": true});
    let mut v = head(&e.name);
    match e.name.as_str() {
        "size" => {
            let rows = person::size(&mut lab, e.seed)?;
            if !e.json {
                outln!("size discrimination, with a person (75 mm against):")?;
                for r in &rows {
                    outln!(
                        "  {:>5.1} mm ({:>2.0} %): {}/{} correct",
                        r.other_mm,
                        r.difference_percent,
                        r.correct,
                        r.trials
                    )?;
                }
            }
            v["rows"] = json!(rows);
        }
        "force" => {
            let rows = person::force(&mut lab)?;
            if !e.json {
                outln!("force regulation at 2.5 N, with a person, best 5 s span:")?;
                for r in &rows {
                    outln!(
                        "  feedback {}: SD {:.3} N, |offset| {:.3} N",
                        if r.feedback { "on " } else { "off" },
                        r.best_sd_n,
                        r.mean_offset_n
                    )?;
                }
            }
            v["rows"] = json!(rows);
        }
        "stiffness" => {
            let r = person::stiffness(&mut lab, e.seed)?;
            if !e.json {
                outln!("stiffness discrimination, with a person: {}/{} correct", r.correct, r.trials)?;
            }
            v["result"] = json!(r);
        }
        "knob" => {
            let (subjects, summary) = person::knob(&mut lab, e.seed)?;
            if !e.json {
                outln!("knob turning, with a person, 12 trials:")?;
                print_timed(&subjects, &summary)?;
            }
            v["subjects"] = json!(subjects);
            v["summary"] = json!(summary);
        }
        "stacking" => bail!("experiment `stacking`: no interactive protocol in this build (the simulated operators run it without --interactive)"),
        other => bail!("unknown experiment `{other}` (expected size, force, stiffness, stacking or knob)"),
    }
    Ok(v)
}

fn experiment(e: ExperimentArgs) -> Result<()> {
    if e.interactive {
        let v = interactive(&e)?;
        if e.json {
            print_json(&v)?;
        }
        return Ok(());
    }
    if e.glove.is_some() || e.hand.is_some() {
        bail!("--glove and --hand are for --interactive: the simulated operators wear their own gloves");
    }
    let operators = e.operators.unwrap_or(12);
    if !(1..=100).contains(&operators) {
        bail!("--operators must be 1 to 100, got {operators}");
    }
    let v = match e.name.as_str() {
        "size" => {
            let rows = size::run(operators, e.seed, true)?;
            if !e.json {
                outln!("size discrimination, {} simulated operators (75 mm against):", operators)?;
                for r in &rows {
                    outln!(
                        "  {:>5.1} mm ({:>2.0} %): {}/{} correct, {:.0} %",
                        r.other_mm,
                        r.difference_percent,
                        r.correct,
                        r.trials,
                        r.success_rate * 100.0
                    )?;
                }
            }
            json!({"experiment": "size", "operators": operators, "seed": e.seed, "rows": rows})
        }
        "force" => {
            let rows = force::run(operators, e.seed)?;
            if !e.json {
                outln!("force regulation at 2.5 N, {} simulated operators, best 5 s span:", operators)?;
                for r in &rows {
                    outln!(
                        "  feedback {}: best SD {:.3} N, mean of best SDs {:.3} N, mean |offset| {:.3} N",
                        if r.feedback { "on " } else { "off" },
                        r.best_sd_n,
                        r.mean_best_sd_n,
                        r.mean_offset_n
                    )?;
                }
            }
            json!({"experiment": "force", "operators": operators, "seed": e.seed, "rows": rows})
        }
        "stiffness" => {
            let r = stiffness::run(operators, e.seed)?;
            if !e.json {
                outln!(
                    "stiffness discrimination (acrylic against 150 N/m foam), {} simulated operators: {}/{} correct, {:.0} %",
                    operators,
                    r.correct,
                    r.trials,
                    r.success_rate * 100.0
                )?;
            }
            json!({"experiment": "stiffness", "operators": operators, "seed": e.seed, "result": r})
        }
        "knob" => {
            let (subjects, summary) = knob::run(operators, e.seed)?;
            if !e.json {
                outln!(
                    "knob turning (a full clockwise turn of the 50 mm cylinder), {} simulated operators, 12 trials each:",
                    operators
                )?;
                print_timed(&subjects, &summary)?;
            }
            json!({"experiment": "knob", "operators": operators, "seed": e.seed, "subjects": subjects, "summary": summary})
        }
        "stacking" => {
            let (subjects, summary) = stacking::run(operators, e.seed)?;
            if !e.json {
                outln!(
                    "block stacking (a tower of four 50 mm blocks), {operators} simulated operators, 12 trials each:"
                )?;
                print_timed(&subjects, &summary)?;
            }
            json!({"experiment": "stacking", "operators": operators, "seed": e.seed, "subjects": subjects, "summary": summary})
        }
        other => bail!("unknown experiment `{other}` (expected size, force, stiffness, stacking or knob)"),
    };
    if e.json {
        print_json(&v)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Point2, Vector2};
    use waldo_teleop::log::LogRow;

    /// A row of Dexter squeezing the 75 mm block with its right fingertip only: the
    /// frame's chains end at the measured fingertips, the commands are single points,
    /// the object sits at its centre turned by its angle, the touching fingertip's
    /// sensed force is drawn at its contact on the block's face, and the middle's cable
    /// tension at the right command.
    #[test]
    fn a_servo_row_becomes_a_view_frame() {
        let robot = waldo_robot::RobotModel::dexter();
        let object = ObjectSpec::rigid_block(75.0);
        let h = teleop_header(&robot, &object);
        let info = h.robot.as_ref().unwrap();
        assert_eq!(info.fingers, ["left", "right", "left command", "right command"]);
        assert_eq!(info.tip_radius, [10.0, 10.0, 3.0, 3.0]);
        let row = LogRow {
            t: 0.5,
            glove_t: 0.49,
            cmd: [Point2::new(-50.0, 150.0), Point2::new(45.0, 150.0)],
            pos: [Point2::new(-52.0, 150.0), Point2::new(47.4, 150.5)],
            force: [Vector2::zeros(), Vector2::new(-1.2, 0.1)],
            render: [0.0, 1.2],
            delivered: [0.0, 0.9],
            hold: false,
            object_angle: 0.2,
            object_force: Vector2::new(-1.2, 0.1),
            object_centre: Point2::new(2.0, 150.0),
            touching: [false, true],
            joints: [[0.0; 3]; 2],
        };
        // The encoders' joints of the measured fingertips.
        let mut row = row;
        for i in 0..2 {
            let mut q = [0.0; 2];
            robot.fingers[i].ik(row.pos[i], &robot.fingers[i].mid_range(), &mut q).unwrap();
            row.joints[i][..2].copy_from_slice(&q);
        }
        let (mut q, mut pts) = (Vec::new(), Vec::new());
        let f = teleop_frame(&robot, &object, &row, &mut q, &mut pts);
        assert_eq!(f.robot.len(), 4);
        for i in 0..2 {
            let c = &f.robot[i];
            assert_eq!(c.len(), 9, "base, joint, tip");
            assert!((c[6] - row.pos[i].x).abs() < 1e-6 && (c[7] - row.pos[i].y).abs() < 1e-6, "{c:?}");
            assert_eq!(f.robot[2 + i], vec![row.cmd[i].x, row.cmd[i].y, 0.0]);
        }
        let o = f.robot_object.unwrap();
        assert_eq!((o[0], o[1]), (2.0, 150.0));
        assert!((2.0 * o[6].atan2(o[3]) - 0.2).abs() < 1e-12);
        assert_eq!(f.robot_contacts.len(), 2);
        let c = &f.robot_contacts[0];
        assert_eq!(c.finger, "right");
        assert!((c.point[0] - 37.4).abs() < 1e-9 && (c.point[1] - 150.5).abs() < 1e-9, "{c:?}");
        assert_eq!(c.force, Some([-1.2, 0.1, 0.0]));
        // The middle's cable, delivering 0.9 N, pulls the right command open (+x, away
        // from the block); the thumb's, slack, is not drawn.
        let cable = &f.robot_contacts[1];
        assert_eq!(cable.finger, "middle cable");
        assert_eq!((cable.point, cable.force), ([45.0, 150.0, 0.0], Some([0.9, 0.0, 0.0])));
        assert_eq!(
            f.label.as_deref(),
            Some("cable tension, rendered / delivered: thumb 0.00 / 0.00 N, middle 1.20 / 0.90 N")
        );
    }
}
