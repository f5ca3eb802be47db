//! The exported file read back by the `mcap` crate's reader, its messages decoded by a
//! CDR reader written here against the message definitions (not the exporter's writer).

use proptest::prelude::*;
use waldo_export::{program_mcap, write_program_mcap, JointProgram, ProgramEvent};

/// A little-endian CDR reader over one message.
struct Cdr<'a> {
    b: &'a [u8],
    pos: usize,
}

impl<'a> Cdr<'a> {
    fn new(b: &'a [u8]) -> Self {
        assert_eq!(&b[..4], &[0, 1, 0, 0], "CDR little-endian encapsulation");
        Cdr { b, pos: 4 }
    }
    fn align(&mut self, n: usize) {
        while (self.pos - 4) & (n - 1) != 0 {
            assert_eq!(self.b[self.pos], 0, "padding is zero");
            self.pos += 1;
        }
    }
    fn u32(&mut self) -> u32 {
        self.align(4);
        let v = u32::from_le_bytes(self.b[self.pos..self.pos + 4].try_into().unwrap());
        self.pos += 4;
        v
    }
    fn i32(&mut self) -> i32 {
        self.u32() as i32
    }
    fn f64(&mut self) -> f64 {
        self.align(8);
        let v = f64::from_le_bytes(self.b[self.pos..self.pos + 8].try_into().unwrap());
        self.pos += 8;
        v
    }
    fn string(&mut self) -> String {
        let n = self.u32() as usize;
        let s = &self.b[self.pos..self.pos + n];
        assert_eq!(s[n - 1], 0);
        self.pos += n;
        String::from_utf8(s[..n - 1].to_vec()).unwrap()
    }
    fn seq<T>(&mut self, f: impl Fn(&mut Self) -> T) -> Vec<T> {
        let n = self.u32() as usize;
        (0..n).map(|_| f(self)).collect()
    }
    /// builtin_interfaces/Time or Duration, in seconds.
    fn time(&mut self) -> (i32, u32) {
        (self.i32(), self.u32())
    }
    fn done(&self) {
        assert_eq!(self.pos, self.b.len(), "the whole message read");
    }
}

fn names() -> Vec<String> {
    ["left_proximal", "left_distal", "right_proximal", "right_distal"].map(String::from).to_vec()
}

/// `events`: (time, kind, finger).
fn check(joints: &[String], samples: &[(f64, Vec<f64>)], events: &[(f64, &str, &str)]) {
    let p = JointProgram {
        robot: "dexter",
        joints,
        samples: samples.iter().map(|(t, q)| (*t, q.as_slice())).collect(),
        events: events.iter().map(|&(t, kind, finger)| ProgramEvent { t, kind, finger }).collect(),
    };
    let bytes = program_mcap(&p).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary section");
    let topics: Vec<(String, String, String, String)> = summary
        .channels
        .values()
        .map(|c| {
            let s = c.schema.as_ref().unwrap();
            (c.topic.clone(), c.message_encoding.clone(), s.name.clone(), s.encoding.clone())
        })
        .collect();
    assert!(topics.contains(&(
        "/joint_trajectory".into(),
        "cdr".into(),
        "trajectory_msgs/msg/JointTrajectory".into(),
        "ros2msg".into()
    )));
    assert!(topics.contains(&(
        "/joint_states".into(),
        "cdr".into(),
        "sensor_msgs/msg/JointState".into(),
        "ros2msg".into()
    )));
    assert!(topics.contains(&("/grasp_events".into(), "cdr".into(), "std_msgs/msg/String".into(), "ros2msg".into())));
    let mut states = Vec::new();
    let mut read_events = Vec::new();
    let mut trajectories = 0;
    let mut last_log_time = 0;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        assert!(m.log_time >= last_log_time, "messages in the order of their log times");
        last_log_time = m.log_time;
        let schema = m.channel.schema.as_ref().unwrap();
        let text = std::str::from_utf8(&schema.data).unwrap();
        let mut r = Cdr::new(&m.data);
        match m.channel.topic.as_str() {
            "/joint_trajectory" => {
                assert!(
                    text.starts_with("std_msgs/Header header\nstring[] joint_names\nJointTrajectoryPoint[] points\n")
                );
                assert!(text.contains("MSG: trajectory_msgs/JointTrajectoryPoint\n"));
                trajectories += 1;
                assert_eq!(r.time(), (0, 0));
                assert_eq!(r.string(), "");
                assert_eq!(r.seq(Cdr::string), joints);
                let points = r.seq(|r| {
                    let pos = r.seq(Cdr::f64);
                    let (vel, acc, eff) = (r.seq(Cdr::f64), r.seq(Cdr::f64), r.seq(Cdr::f64));
                    assert!(vel.is_empty() && acc.is_empty() && eff.is_empty());
                    let (s, ns) = r.time();
                    (s as f64 + ns as f64 * 1e-9, pos)
                });
                r.done();
                assert_eq!(points.len(), samples.len());
                for ((t, q), (want_t, want_q)) in points.iter().zip(samples) {
                    assert!((t - want_t).abs() < 1e-9, "{t} {want_t}");
                    assert_eq!(q, want_q);
                }
            }
            "/joint_states" => {
                assert!(text.starts_with("std_msgs/Header header\nstring[] name\nfloat64[] position\n"));
                let (s, ns) = r.time();
                let stamp = s as f64 + ns as f64 * 1e-9;
                assert_eq!(m.log_time, s as u64 * 1_000_000_000 + ns as u64);
                assert_eq!(r.string(), "");
                assert_eq!(r.seq(Cdr::string), joints);
                let q = r.seq(Cdr::f64);
                assert!(r.seq(Cdr::f64).is_empty() && r.seq(Cdr::f64).is_empty());
                r.done();
                states.push((stamp, q));
            }
            "/grasp_events" => {
                assert_eq!(text, "string data\n");
                let data = r.string();
                r.done();
                read_events.push((m.log_time, data, states.len()));
            }
            other => panic!("unexpected topic {other}"),
        }
    }
    assert_eq!(trajectories, 1);
    // Every event at its time, in time order (the program's order among equal times),
    // each after the joint states up to its time and before the later ones.
    let mut want: Vec<(f64, String)> = events.iter().map(|&(t, k, f)| (t, format!("{k} {f}"))).collect();
    want.sort_by(|a, b| a.0.total_cmp(&b.0));
    assert_eq!(read_events.len(), want.len());
    for ((ns, data, states_before), (t, text)) in read_events.iter().zip(&want) {
        assert_eq!(*ns, (t * 1e9).round() as u64);
        assert_eq!(data, text);
        assert_eq!(*states_before, samples.iter().filter(|s| (s.0 * 1e9).round() as u64 <= *ns).count());
    }
    assert_eq!(states.len(), samples.len());
    for ((t, q), (want_t, want_q)) in states.iter().zip(samples) {
        assert!((t - want_t).abs() < 1e-9);
        assert_eq!(q, want_q);
    }
}

#[test]
fn a_program_reads_back_equal() {
    let samples: Vec<(f64, Vec<f64>)> = (0..250)
        .map(|k| (k as f64 / 100.0, vec![-0.3 + 1e-3 * k as f64, -0.6, 0.3, 0.6 + (k as f64).sin() * 0.1]))
        .collect();
    check(&names(), &samples, &[]);
    let events =
        [(0.5, "grasp", "left"), (0.5, "grasp", "right"), (2.49, "release", "left"), (1.255, "release", "right")];
    check(&names(), &samples, &events);
}

#[test]
fn the_file_is_written_whole_or_not_at_all() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("p.mcap");
    let joints = names();
    let good = [0.0, 0.1, 0.2, 0.3];
    let grasp = ProgramEvent { t: 0.01, kind: "grasp", finger: "left" };
    let p = JointProgram {
        robot: "dexter",
        joints: &joints,
        samples: vec![(0.0, &good[..]), (0.01, &good[..])],
        events: vec![grasp],
    };
    let s = write_program_mcap(&path, &p).unwrap();
    assert_eq!((s.joint_states, s.events), (2, 1));
    assert_eq!(std::fs::read(&path).unwrap().len(), s.bytes);
    let bad = [0.0, f64::NAN, 0.2, 0.3];
    let other = dir.path().join("q.mcap");
    let program = |samples, events| JointProgram { robot: "dexter", joints: &joints, samples, events };
    let e = write_program_mcap(&other, &program(vec![(0.0, &bad[..])], vec![])).unwrap_err().to_string();
    assert_eq!(e, "samples[0].q[1]: not a finite number");
    assert!(!other.exists());
    let e = write_program_mcap(&other, &program(vec![(-1.0, &good[..])], vec![])).unwrap_err().to_string();
    assert!(e.starts_with("samples[0].t: -1 s"), "{e}");
    let late = ProgramEvent { t: f64::NAN, ..grasp };
    let e = write_program_mcap(&other, &program(vec![(0.0, &good[..])], vec![grasp, late])).unwrap_err().to_string();
    assert!(e.starts_with("events[1].t: NaN s"), "{e}");
    let spaced = ProgramEvent { finger: "left tip", ..grasp };
    let e = write_program_mcap(&other, &program(vec![(0.0, &good[..])], vec![spaced])).unwrap_err().to_string();
    assert_eq!(e, "events[0].finger: \"left tip\" is not one word");
    assert!(!other.exists());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "no temporary file left");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn any_program_reads_back_equal(
        width in 1usize..20,
        steps in prop::collection::vec((1u32..1_000_000, prop::collection::vec(-10.0f64..10.0, 20)), 1..40),
        event_times in prop::collection::vec(0.0f64..1.0, 0..6),
    ) {
        let joints: Vec<String> = (0..width).map(|i| format!("joint_{i}")).collect();
        let mut t = 0.0;
        let samples: Vec<(f64, Vec<f64>)> = steps
            .iter()
            .map(|(dt, q)| {
                let s = (t, q[..width].to_vec());
                t += *dt as f64 * 1e-6;
                s
            })
            .collect();
        // Events anywhere in the program's span, on its sample times among them.
        let end = samples.last().unwrap().0;
        let events: Vec<(f64, &str, &str)> = event_times
            .iter()
            .enumerate()
            .map(|(i, f)| {
                let t = if i % 2 == 0 { samples[(f * samples.len() as f64) as usize % samples.len()].0 } else { f * end };
                (t, if i % 3 == 0 { "release" } else { "grasp" }, if i % 2 == 0 { "link_3.0_tip" } else { "thumb" })
            })
            .collect();
        check(&joints, &samples, &events);
    }
}
