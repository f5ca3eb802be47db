//! The ROS 2 messages a robot program becomes, and their `ros2msg` schemas: each
//! schema is the message's own definition followed by each type it uses, after a line
//! of 80 `=` and `MSG: package/Type`, as ROS 2 bags store them.

use crate::cdr::{CdrWriter, Stamp};

/// `trajectory_msgs/msg/JointTrajectory`.
pub const JOINT_TRAJECTORY: &str = "trajectory_msgs/msg/JointTrajectory";
/// `sensor_msgs/msg/JointState`.
pub const JOINT_STATE: &str = "sensor_msgs/msg/JointState";
/// `std_msgs/msg/String`.
pub const STRING: &str = "std_msgs/msg/String";

const HEADER: &str = "builtin_interfaces/Time stamp\nstring frame_id\n";
const TIME: &str = "int32 sec\nuint32 nanosec\n";
const DURATION: &str = "int32 sec\nuint32 nanosec\n";
const POINT: &str = "float64[] positions\nfloat64[] velocities\nfloat64[] accelerations\nfloat64[] effort\nbuiltin_interfaces/Duration time_from_start\n";

fn dependency(out: &mut String, name: &str, text: &str) {
    out.push_str(&"=".repeat(80));
    out.push('\n');
    out.push_str("MSG: ");
    out.push_str(name);
    out.push('\n');
    out.push_str(text);
}

/// The `ros2msg` schema of `trajectory_msgs/msg/JointTrajectory`.
pub fn joint_trajectory_schema() -> String {
    let mut s = String::from("std_msgs/Header header\nstring[] joint_names\nJointTrajectoryPoint[] points\n");
    dependency(&mut s, "std_msgs/Header", HEADER);
    dependency(&mut s, "builtin_interfaces/Time", TIME);
    dependency(&mut s, "trajectory_msgs/JointTrajectoryPoint", POINT);
    dependency(&mut s, "builtin_interfaces/Duration", DURATION);
    s
}

/// The `ros2msg` schema of `sensor_msgs/msg/JointState`.
pub fn joint_state_schema() -> String {
    let mut s = String::from(
        "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n",
    );
    dependency(&mut s, "std_msgs/Header", HEADER);
    dependency(&mut s, "builtin_interfaces/Time", TIME);
    s
}

/// The `ros2msg` schema of `std_msgs/msg/String`.
pub fn string_schema() -> String {
    String::from("string data\n")
}

/// A `std_msgs/msg/String`.
pub fn string(data: &str) -> Vec<u8> {
    let mut w = CdrWriter::new();
    w.string(data);
    w.into_bytes()
}

/// A `JointTrajectory` of every sample: positions and `time_from_start`, the other
/// arrays empty (the program holds positions only), stamped at the start.
pub fn joint_trajectory(frame_id: &str, joints: &[String], samples: &[(u64, &[f64])]) -> Vec<u8> {
    let mut w = CdrWriter::new();
    w.time(Stamp::from_nanos(0));
    w.string(frame_id);
    w.strings(joints);
    w.u32(samples.len() as u32);
    for (ns, q) in samples {
        w.f64s(q);
        w.f64s(&[]);
        w.f64s(&[]);
        w.f64s(&[]);
        w.time(Stamp::from_nanos(*ns));
    }
    w.into_bytes()
}

/// A `JointState` of one sample, stamped with its time; velocity and effort empty.
pub fn joint_state(frame_id: &str, joints: &[String], ns: u64, q: &[f64]) -> Vec<u8> {
    let mut w = CdrWriter::new();
    w.time(Stamp::from_nanos(ns));
    w.string(frame_id);
    w.strings(joints);
    w.f64s(q);
    w.f64s(&[]);
    w.f64s(&[]);
    w.into_bytes()
}
