//! # waldo-export
//!
//! A robot program as the robot ecosystem reads it: an MCAP recording with the ROS 2
//! profile, its messages CDR-encoded and their `ros2msg` schemas embedded, so that
//! `ros2 bag play` plays it into a ROS 2 system and Foxglove or Rerun open it, and no
//! ROS installation is needed to write or read it.
//!
//! - channel `/joint_trajectory`, `trajectory_msgs/msg/JointTrajectory`: one message
//!   holding the whole program (joint names; each sample a point with its positions and
//!   `time_from_start`), logged at time 0;
//! - channel `/joint_states`, `sensor_msgs/msg/JointState`: one message per sample, its
//!   `header.stamp` and log time the sample's time;
//! - channel `/grasp_events`, `std_msgs/msg/String`: one message per grasp or release
//!   event, logged at its time, its `data` the event's kind and finger, `grasp FINGER`
//!   or `release FINGER` (a program without events leaves the channel empty).
//!
//! The messages are written in the order of their log times (an event after the joint
//! state of the same time).
//!
//! Times are the program's, in nanoseconds from the file's start (time 0); positions are
//! the program's radians (metres for a prismatic joint). The file's metadata record
//! `waldo` names the robot.
//!
//! - [`cdr`]: the CDR encoding.
//! - [`ros2`]: the messages and their schemas.

pub mod cdr;
pub mod ros2;

use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::Path;

/// The topic of the whole program.
pub const TRAJECTORY_TOPIC: &str = "/joint_trajectory";
/// The topic of the per-sample joint states.
pub const STATES_TOPIC: &str = "/joint_states";
/// The topic of the grasp and release events.
pub const EVENTS_TOPIC: &str = "/grasp_events";

/// The largest time (s) a ROS 2 stamp holds: its seconds are an `int32`.
pub const MAX_STAMP_S: f64 = i32::MAX as f64;

/// A program to export: joint names, samples of a time (s) and a position per joint,
/// and the fingers' grasp and release events.
pub struct JointProgram<'a> {
    pub robot: &'a str,
    pub joints: &'a [String],
    pub samples: Vec<(f64, &'a [f64])>,
    pub events: Vec<ProgramEvent<'a>>,
}

/// A grasp or release event: its time (s), its kind (`grasp` or `release`) and the
/// finger (the robot's name for it: a fingertip link, or Dexter's `left` / `right`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProgramEvent<'a> {
    pub t: f64,
    pub kind: &'a str,
    pub finger: &'a str,
}

/// Why a program could not be exported.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    #[error("samples[{index}].t: {msg}")]
    Time { index: usize, msg: String },
    #[error("events[{index}].t: {msg}")]
    EventTime { index: usize, msg: String },
    #[error("events[{index}].{field}: {msg}")]
    Event { index: usize, field: &'static str, msg: String },
    #[error("samples[{index}]: {got} positions for {want} joints")]
    Width { index: usize, got: usize, want: usize },
    #[error("samples[{index}].q[{joint}]: not a finite number")]
    NotFinite { index: usize, joint: usize },
    #[error("the program has no samples")]
    Empty,
    #[error("MCAP: {0}")]
    Mcap(#[from] mcap::McapError),
    #[error(transparent)]
    File(#[from] waldo_io::FileError),
}

/// What was written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ExportSummary {
    pub joint_states: usize,
    pub events: usize,
    pub bytes: usize,
}

/// A time in nanoseconds, checked to fit a ROS 2 stamp (the message of the error).
fn nanos(t: f64) -> Result<u64, String> {
    if !(0.0..=MAX_STAMP_S).contains(&t) {
        return Err(format!("{t} s is not a time from 0 to {MAX_STAMP_S} s that a ROS 2 stamp holds"));
    }
    Ok((t * 1e9).round() as u64)
}

/// An event's message: its kind and finger, each a word of printable ASCII or more.
fn event_text(index: usize, e: &ProgramEvent) -> Result<String, ExportError> {
    let word = |field: &'static str, v: &str| {
        if v.is_empty() || v.chars().any(|c| c.is_whitespace() || c.is_control()) {
            Err(ExportError::Event { index, field, msg: format!("{v:?} is not one word") })
        } else {
            Ok(())
        }
    };
    word("kind", e.kind)?;
    word("finger", e.finger)?;
    Ok(format!("{} {}", e.kind, e.finger))
}

/// The MCAP file's bytes.
pub fn program_mcap(p: &JointProgram) -> Result<Vec<u8>, ExportError> {
    if p.samples.is_empty() {
        return Err(ExportError::Empty);
    }
    let mut timed = Vec::with_capacity(p.samples.len());
    for (i, (t, q)) in p.samples.iter().enumerate() {
        if q.len() != p.joints.len() {
            return Err(ExportError::Width { index: i, got: q.len(), want: p.joints.len() });
        }
        if let Some(j) = q.iter().position(|v| !v.is_finite()) {
            return Err(ExportError::NotFinite { index: i, joint: j });
        }
        timed.push((nanos(*t).map_err(|msg| ExportError::Time { index: i, msg })?, *q));
    }
    let mut events = Vec::with_capacity(p.events.len());
    for (i, e) in p.events.iter().enumerate() {
        let ns = nanos(e.t).map_err(|msg| ExportError::EventTime { index: i, msg })?;
        events.push((ns, event_text(i, e)?));
    }
    // In time order, the program's order kept among events of the same time.
    events.sort_by_key(|e| e.0);
    let mut w = mcap::WriteOptions::new()
        .profile("ros2")
        .library(concat!("waldo-export ", env!("CARGO_PKG_VERSION")))
        .compression(None)
        .create(Cursor::new(Vec::new()))?;
    let none = BTreeMap::new();
    let traj_schema = w.add_schema(ros2::JOINT_TRAJECTORY, "ros2msg", ros2::joint_trajectory_schema().as_bytes())?;
    let state_schema = w.add_schema(ros2::JOINT_STATE, "ros2msg", ros2::joint_state_schema().as_bytes())?;
    let string_schema = w.add_schema(ros2::STRING, "ros2msg", ros2::string_schema().as_bytes())?;
    let traj = w.add_channel(traj_schema, TRAJECTORY_TOPIC, "cdr", &none)?;
    let states = w.add_channel(state_schema, STATES_TOPIC, "cdr", &none)?;
    let event_channel = w.add_channel(string_schema, EVENTS_TOPIC, "cdr", &none)?;
    let header =
        |channel_id, sequence, t| mcap::records::MessageHeader { channel_id, sequence, log_time: t, publish_time: t };
    w.write_to_known_channel(&header(traj, 0, 0), &ros2::joint_trajectory("", p.joints, &timed))?;
    let mut next_event = events.iter().enumerate().peekable();
    for (k, (ns, q)) in timed.iter().enumerate() {
        // The events before this sample's time.
        while let Some((e, (ens, text))) = next_event.next_if(|(_, (ens, _))| ens < ns) {
            w.write_to_known_channel(&header(event_channel, e as u32, *ens), &ros2::string(text))?;
        }
        w.write_to_known_channel(&header(states, k as u32, *ns), &ros2::joint_state("", p.joints, *ns, q))?;
    }
    for (e, (ens, text)) in next_event {
        w.write_to_known_channel(&header(event_channel, e as u32, *ens), &ros2::string(text))?;
    }
    let mut meta = BTreeMap::new();
    meta.insert("robot".to_string(), p.robot.to_string());
    meta.insert("joints".to_string(), p.joints.join(","));
    w.write_metadata(&mcap::records::Metadata { name: "waldo".into(), metadata: meta })?;
    w.finish()?;
    Ok(w.into_inner().into_inner())
}

/// Write the program's MCAP file atomically: nothing is left at `path` on failure.
pub fn write_program_mcap(path: &Path, p: &JointProgram) -> Result<ExportSummary, ExportError> {
    let bytes = program_mcap(p)?;
    waldo_io::write_atomic(path, &bytes)?;
    Ok(ExportSummary { joint_states: p.samples.len(), events: p.events.len(), bytes: bytes.len() })
}
