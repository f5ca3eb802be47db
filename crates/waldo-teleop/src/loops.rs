//! The loops (Sec. 5.2.3): the servo at 1 kHz, the robot's kinematics at 200 Hz, the
//! glove at its own rate, each glove record used from the first servo tick after it
//! arrives; and the watchdog.
//!
//! [`run`] without `realtime` interleaves them on simulated time, repeatably: the
//! glove's records arrive on the servo's clock after the serial frame's transport time,
//! from a glove whose clock runs a little apart from the servo's. With `realtime` they
//! are threads on the wall clock: the glove thread (the source, blocking as a serial
//! read does, and the mapping), the kinematics thread and the servo thread, joined by
//! bounded lock-free queues (crossbeam's `ArrayQueue`); a logger thread writes the rows.
//! The servo path allocates nothing and takes no lock.
//!
//! The watchdog holds the robot safely (its fingertips where they are, nothing
//! rendered) when the newest glove record is older than `stale_s`, and for `hold_s`
//! after a servo tick starts more than `overrun_s` late.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use crossbeam_queue::ArrayQueue;
use nalgebra::SVector;
use waldo_glove::{GloveSource, SourceError};
use waldo_hand::HandData;

use crate::error::TeleopError;
use crate::impedance::{kinematics, Kinematics};
use crate::log::LogRow;
use crate::mapping::{Command, Mapping};
use crate::operator::Feel;
use crate::servo::{refresh_kinematics, servo_tick, ServoData, Setup};
use crate::stats::Histogram;

/// How a run goes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunOptions {
    /// Length of the run (s).
    pub seconds: f64,
    pub realtime: bool,
    /// Watchdog: glove data older than this holds the robot (s).
    pub stale_s: f64,
    /// Watchdog: a tick starting this late holds the robot for `hold_s` (s).
    pub overrun_s: f64,
    pub hold_s: f64,
    /// Simulated time: the glove record's transport (s) and the glove's clock rate
    /// against the servo's.
    pub transport_s: f64,
    pub glove_clock: f64,
    /// A seed for the sensors' noise.
    pub seed: u64,
    /// End the run when the glove source ends (an experiment's trial that is over),
    /// rather than holding the robot until `seconds`.
    pub end_with_source: bool,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            seconds: 10.0,
            realtime: false,
            stale_s: 0.1,
            overrun_s: 0.005,
            hold_s: 0.1,
            // A 22-sensor record over a 115200 baud line.
            transport_s: 0.0019,
            glove_clock: 1.0 + 3e-5,
            seed: 1,
            end_with_source: false,
        }
    }
}

/// A tick that starts more than this late is a deadline miss (s, the contract's 0.5 ms).
pub const DEADLINE_S: f64 = 0.0005;
/// The kinematics run every this many servo ticks (200 Hz at 1 kHz).
pub const KINEMATICS_EVERY: u64 = 5;
/// Recoverable glove errors tolerated in a row before the source is given up.
const MAX_GLOVE_ERRORS: usize = 1000;

/// A run's figures (the `--json` report).
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    pub ticks: u64,
    pub servo_hz: f64,
    pub deadline_misses: u64,
    /// Glove record arrival → the first robot command computed from it (ms).
    pub latency_p50_ms: f64,
    pub latency_p99_ms: f64,
    pub latency_max_ms: f64,
    /// How late ticks started (ms).
    pub lateness_p99_ms: f64,
    pub lateness_max_ms: f64,
    pub impedance_n_per_m: f64,
    pub max_force_n: f64,
    pub max_render_n: f64,
    pub max_delivered_n: f64,
    pub glove_records: u64,
    pub glove_errors: u64,
    /// Ticks under the watchdog's safe hold, and how often it began.
    pub hold_ticks: u64,
    pub holds: u64,
    /// Rows the logger could not keep up with (realtime only).
    pub log_dropped: u64,
    /// Whether the servo thread ran at real-time priority (realtime only).
    pub servo_fifo: bool,
}

/// What the loops keep count of.
#[derive(Default)]
struct Tally {
    latency: Histogram,
    lateness: Histogram,
    misses: u64,
    max_force: f64,
    max_render: f64,
    max_delivered: f64,
    records: u64,
    errors: u64,
    hold_ticks: u64,
    holds: u64,
    ticks: u64,
    was_holding: bool,
}

impl Tally {
    fn row(&mut self, r: &LogRow) {
        self.ticks += 1;
        for i in 0..2 {
            self.max_force = self.max_force.max(r.force[i].norm());
            self.max_render = self.max_render.max(r.render[i]);
            self.max_delivered = self.max_delivered.max(r.delivered[i]);
        }
        if r.hold {
            self.hold_ticks += 1;
            if !self.was_holding {
                self.holds += 1;
            }
        }
        self.was_holding = r.hold;
    }

    fn report<const N: usize>(&self, setup: &Setup<N>, log_dropped: u64) -> Report {
        Report {
            ticks: self.ticks,
            servo_hz: 1.0 / setup.dt,
            deadline_misses: self.misses,
            latency_p50_ms: self.latency.quantile_ms(0.5),
            latency_p99_ms: self.latency.quantile_ms(0.99),
            latency_max_ms: self.latency.max_ms(),
            lateness_p99_ms: self.lateness.quantile_ms(0.99),
            lateness_max_ms: self.lateness.max_ms(),
            impedance_n_per_m: setup.gains.stiffness * 1e3,
            max_force_n: self.max_force,
            max_render_n: self.max_render,
            max_delivered_n: self.max_delivered,
            glove_records: self.records,
            glove_errors: self.errors,
            hold_ticks: self.hold_ticks,
            holds: self.holds,
            log_dropped,
            servo_fifo: false,
        }
    }
}

/// The next usable record of a source mapped to a command: (glove time, command), or
/// `None` at the end of the stream. Recoverable errors are counted and skipped.
fn next_command(
    source: &mut dyn GloveSource,
    mapping: &Mapping,
    data: &mut HandData,
    last_t: &mut Option<f64>,
    errors: &mut u64,
) -> Result<Option<(f64, Option<Command>)>, TeleopError> {
    for _ in 0..MAX_GLOVE_ERRORS {
        match source.next_record() {
            Ok(Some(r)) => {
                // A record without a time stamp comes 1/100 s after the one before.
                let t = r.t.unwrap_or_else(|| last_t.map_or(0.0, |t| t + 0.01));
                *last_t = Some(t);
                return Ok(Some((t, mapping.map(data, &r.record))));
            }
            Ok(None) => return Ok(None),
            Err(e) if e.is_recoverable() => *errors += 1,
            Err(e) => return Err(TeleopError::Glove(e)),
        }
    }
    Err(TeleopError::Glove(SourceError::Failed {
        source_name: source.name().into(),
        source: format!("{MAX_GLOVE_ERRORS} bad records in a row").into(),
    }))
}

/// Run the loops from `start` (the robot at rest there) for `opts.seconds`, feeding
/// `feel` (what the person feels) and `sink` (each row).
pub fn run<const N: usize>(
    setup: &Setup<N>,
    mapping: &Mapping,
    source: &mut (dyn GloveSource + Send),
    feel: Option<&Feel>,
    opts: &RunOptions,
    sink: &mut (dyn FnMut(&LogRow) + Send),
) -> Result<Report, TeleopError> {
    if !(opts.seconds > 0.0 && opts.seconds <= 1e6) {
        return Err(TeleopError::Options(format!("--seconds must be in (0, 1e6], got {}", opts.seconds)));
    }
    let mut hand = HandData::new();
    let mut last_t = None;
    let mut tally = Tally::default();
    let Some((t0, first)) = next_command(source, mapping, &mut hand, &mut last_t, &mut tally.errors)? else {
        return Err(TeleopError::Options(format!("{}: no glove records", source.name())));
    };
    let start = first.unwrap_or_else(|| mapping.command(40.0));
    let centre = nalgebra::Point2::new(mapping.centre_x, mapping.line_y);
    let centre = match setup.object.and_then(|o| o.position_mm) {
        Some(p) => nalgebra::Point2::new(p[0], p[1]),
        None => centre,
    };
    let mut data = ServoData::new(setup, &start, centre, opts.seed).map_err(TeleopError::Options)?;
    tally.records += 1;
    if opts.realtime {
        run_realtime(setup, mapping, source, feel, opts, sink, data, start, t0, tally)
    } else {
        let n = (opts.seconds / setup.dt).round() as u64;
        let arrive = |tg: f64| (tg - t0) * opts.glove_clock + opts.transport_s;
        let mut cur = (0.0, start);
        let mut pending = Some((arrive(t0), t0, first));
        // The robot starts at the first record's command: fresh from t = 0.
        let mut last_arrival = 0.0;
        for k in 0..n {
            let t = k as f64 * setup.dt;
            while let Some((arrival, tg, cmd)) = pending {
                if arrival > t + 1e-12 {
                    break;
                }
                if let Some(c) = cmd {
                    cur = (tg - t0, c);
                }
                tally.latency.add(t - arrival);
                last_arrival = arrival;
                pending = next_command(source, mapping, &mut hand, &mut last_t, &mut tally.errors)?
                    .map(|(tg, c)| (arrive(tg), tg, c));
                if pending.is_some() {
                    tally.records += 1;
                }
            }
            if pending.is_none() && opts.end_with_source {
                break;
            }
            let stale = t - last_arrival > opts.stale_s;
            if stale {
                data.start_hold();
            } else {
                data.end_hold();
            }
            if k % KINEMATICS_EVERY == 0 {
                refresh_kinematics(setup, &mut data);
            }
            let row = servo_tick(setup, &mut data, &cur.1, t, cur.0);
            if !row.is_finite() {
                return Err(TeleopError::NonFinite(t));
            }
            if let Some(f) = feel {
                f.set(row.delivered[0], row.delivered[1], row.display_force());
                f.set_scene(row.object_angle, row.touching[0] && row.touching[1]);
            }
            tally.row(&row);
            sink(&row);
        }
        Ok(tally.report(setup, 0))
    }
}

/// How long before a tick the servo thread stops sleeping and spins: the scheduler
/// wakes a sleeping thread up to a few hundred microseconds late, a spinning one is
/// already running (common real-time practice; it costs a fifth of a core).
const SPIN: Duration = Duration::from_micros(200);

/// Wait until `due`: sleep to [`SPIN`] before it, then spin.
fn wait_until(due: Instant) {
    let now = Instant::now();
    if due > now + SPIN {
        std::thread::sleep(due - now - SPIN);
    }
    while Instant::now() < due {
        std::hint::spin_loop();
    }
}

/// A glove record on its way to the servo.
#[derive(Clone, Copy)]
struct GloveMsg {
    glove_t: f64,
    cmd: Option<Command>,
    arrived: Instant,
}

#[allow(clippy::too_many_arguments)]
fn run_realtime<const N: usize>(
    setup: &Setup<N>,
    mapping: &Mapping,
    source: &mut (dyn GloveSource + Send),
    feel: Option<&Feel>,
    opts: &RunOptions,
    sink: &mut (dyn FnMut(&LogRow) + Send),
    mut data: ServoData<N>,
    start: Command,
    t0: f64,
    mut tally: Tally,
) -> Result<Report, TeleopError> {
    let glove_q: ArrayQueue<GloveMsg> = ArrayQueue::new(64);
    let q_out: ArrayQueue<[SVector<f64, N>; 2]> = ArrayQueue::new(4);
    let kin_in: ArrayQueue<Kinematics<N>> = ArrayQueue::new(4);
    let log_q: ArrayQueue<LogRow> = ArrayQueue::new(16_384);
    let stop = AtomicBool::new(false);
    let servo_done = AtomicBool::new(false);
    let source_ended = AtomicBool::new(false);
    let glove_result: std::sync::Mutex<Result<(u64, u64), TeleopError>> = std::sync::Mutex::new(Ok((0, 0)));
    let log_dropped = std::sync::atomic::AtomicU64::new(0);
    let n = (opts.seconds / setup.dt).round() as u64;
    let epoch = Instant::now();
    let mut servo_err = None;
    let mut fifo = false;
    std::thread::scope(|s| {
        // The glove: blocking reads at the device's pace, mapped at once.
        s.spawn(|| {
            let mut hand = HandData::new();
            let mut last_t = Some(t0);
            let (mut records, mut errors) = (0u64, 0u64);
            while !stop.load(Ordering::Relaxed) {
                match next_command(source, mapping, &mut hand, &mut last_t, &mut errors) {
                    Ok(Some((tg, cmd))) => {
                        records += 1;
                        glove_q.force_push(GloveMsg { glove_t: tg - t0, cmd, arrived: Instant::now() });
                    }
                    Ok(None) => {
                        source_ended.store(true, Ordering::Release);
                        break;
                    }
                    Err(e) => {
                        *glove_result.lock().unwrap_or_else(|p| p.into_inner()) = Err(e);
                        return;
                    }
                }
            }
            *glove_result.lock().unwrap_or_else(|p| p.into_inner()) = Ok((records, errors));
        });
        // The kinematics at 200 Hz from the servo's newest joints.
        s.spawn(|| {
            let period = Duration::from_secs_f64(setup.dt * KINEMATICS_EVERY as f64);
            let mut next = Instant::now();
            while !servo_done.load(Ordering::Relaxed) {
                if let Some(q) = q_out.pop() {
                    kin_in.force_push(kinematics(&setup.robot, &setup.gains, &q));
                }
                next += period;
                let now = Instant::now();
                if next > now {
                    std::thread::sleep(next - now);
                } else {
                    next = now;
                }
            }
        });
        // The logger.
        s.spawn(|| loop {
            match log_q.pop() {
                Some(r) => sink(&r),
                None if servo_done.load(Ordering::Acquire) => {
                    while let Some(r) = log_q.pop() {
                        sink(&r);
                    }
                    break;
                }
                None => std::thread::sleep(Duration::from_millis(2)),
            }
        });
        // The servo, on this thread, at real-time priority where the system grants it.
        let before = current_priority();
        fifo = realtime_priority();
        let period = Duration::from_secs_f64(setup.dt);
        let mut cur = (0.0, start);
        let mut last_arrival = Instant::now();
        let mut hold_until: Option<Instant> = None;
        let mut unmeasured: [Option<Instant>; 64] = [None; 64];
        for k in 0..n {
            if opts.end_with_source && source_ended.load(Ordering::Acquire) && glove_q.is_empty() {
                break;
            }
            let due = epoch + period * k as u32;
            wait_until(due);
            let began = Instant::now();
            let late = began.saturating_duration_since(due).as_secs_f64();
            tally.lateness.add(late);
            if late > DEADLINE_S {
                tally.misses += 1;
            }
            if late > opts.overrun_s {
                hold_until = Some(began + Duration::from_secs_f64(opts.hold_s));
            }
            let mut waiting = 0;
            while let Some(m) = glove_q.pop() {
                if let Some(c) = m.cmd {
                    cur = (m.glove_t, c);
                }
                last_arrival = m.arrived;
                if waiting < unmeasured.len() {
                    unmeasured[waiting] = Some(m.arrived);
                    waiting += 1;
                }
            }
            if let Some(kin) = kin_in.pop() {
                data.kin = kin;
            }
            let stale = began.saturating_duration_since(last_arrival).as_secs_f64() > opts.stale_s;
            let overrun = hold_until.is_some_and(|u| began < u);
            if stale || overrun {
                data.start_hold();
            } else {
                data.end_hold();
            }
            let t = began.duration_since(epoch).as_secs_f64();
            let row = servo_tick(setup, &mut data, &cur.1, t, cur.0);
            let computed = Instant::now();
            for a in unmeasured.iter_mut().take(waiting) {
                if let Some(a) = a.take() {
                    tally.latency.add(computed.saturating_duration_since(a).as_secs_f64());
                }
            }
            if !row.is_finite() {
                servo_err = Some(TeleopError::NonFinite(t));
                break;
            }
            if k % KINEMATICS_EVERY == 0 {
                q_out.force_push(data.q);
            }
            if let Some(f) = feel {
                f.set(row.delivered[0], row.delivered[1], row.display_force());
                f.set_scene(row.object_angle, row.touching[0] && row.touching[1]);
            }
            tally.row(&row);
            if log_q.push(row).is_err() {
                log_dropped.fetch_add(1, Ordering::Relaxed);
            }
        }
        if fifo {
            restore_priority(before);
        }
        stop.store(true, Ordering::Relaxed);
        servo_done.store(true, Ordering::Release);
    });
    if let Some(e) = servo_err {
        return Err(e);
    }
    let (records, errors) =
        std::mem::replace(&mut *glove_result.lock().unwrap_or_else(|p| p.into_inner()), Ok((0, 0)))?;
    tally.records += records;
    tally.errors += errors;
    Ok(Report { servo_fifo: fifo, ..tally.report(setup, log_dropped.load(Ordering::Relaxed)) })
}

/// Ask the scheduler to run the calling thread before every ordinary one: SCHED_FIFO at
/// priority 50 (Sec. 5.2.3: the thesis's servo ran at high priority under QNX). Granted
/// to root, to a process with CAP_SYS_NICE, or under an `rtprio` limit; otherwise the
/// thread keeps its ordinary priority. The servo sleeps most of each period, so it never
/// holds a core.
fn realtime_priority() -> bool {
    #[cfg(target_os = "linux")]
    {
        let param = libc::sched_param { sched_priority: 50 };
        // SAFETY: sched_setscheduler reads `param` and changes only the calling thread's
        // policy (pid 0); it has no other effect on memory.
        unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) == 0 }
    }
    #[cfg(not(target_os = "linux"))]
    {
        false
    }
}

/// The calling thread's scheduling policy and priority, to restore after the servo.
fn current_priority() -> (i32, i32) {
    #[cfg(target_os = "linux")]
    {
        let mut param = libc::sched_param { sched_priority: 0 };
        // SAFETY: both calls read the calling thread's scheduling (pid 0); the second
        // writes only into `param`.
        unsafe {
            let policy = libc::sched_getscheduler(0);
            libc::sched_getparam(0, &mut param);
            (policy.max(0), param.sched_priority)
        }
    }
    #[cfg(not(target_os = "linux"))]
    {
        (0, 0)
    }
}

/// Back to the scheduling the thread had before the servo (the thread goes on with the
/// report).
fn restore_priority((policy, priority): (i32, i32)) {
    #[cfg(target_os = "linux")]
    {
        let param = libc::sched_param { sched_priority: priority };
        // SAFETY: as in `realtime_priority`.
        unsafe {
            libc::sched_setscheduler(0, policy, &param);
        }
    }
    #[cfg(not(target_os = "linux"))]
    {
        let _ = (policy, priority);
    }
}
