//! `waldo teleop`: the glove drives Dexter under impedance control, its fingertip forces
//! come back through the CyberGrasp's cables (thesis Ch. 5); `waldo teleop experiment`
//! runs the thesis's experiments on simulated operators.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand, ValueEnum};
use serde_json::{json, Value};
use waldo_teleop::experiments::{force, size, stacking, stiffness};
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
    /// The robot (only Dexter, Sec. 5.2.2.1).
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
}

#[derive(Args)]
pub struct ExperimentArgs {
    /// size, force, stiffness, stacking or knob.
    pub name: String,
    /// Simulated operators (the thesis had 12).
    #[arg(long, default_value_t = 12)]
    pub operators: usize,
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

fn teleop(a: RunArgs) -> Result<()> {
    if a.robot != "dexter" {
        bail!("--robot {}: this build teleoperates only `dexter`", a.robot);
    }
    let glove = GloveChoice::parse(&a.glove).map_err(anyhow::Error::msg)?;
    if !(a.reconnect >= 0.0 && a.reconnect <= 1e5) {
        bail!("--reconnect must be between 0 and 1e5 s, got {}", a.reconnect);
    }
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
        reconnect: std::time::Duration::from_secs_f64(a.reconnect),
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
    let mut session = Session::new(&opts)?;
    let mut log = match &a.log {
        Some(p) => Some(LogFile::create(p)?),
        None => None,
    };
    let report = session.run(&mut |r| {
        if let Some(l) = log.as_mut() {
            l.row(r)
        }
    })?;
    if let Some(l) = log {
        l.finish()?;
    }
    let v = report_json(&report, &opts);
    if a.json {
        print_json(&v)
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

fn report_json(r: &Report, o: &SessionOptions) -> Value {
    json!({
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
        "feedback": o.feedback,
        "realtime": o.run.realtime,
    })
}

fn experiment(e: ExperimentArgs) -> Result<()> {
    if !(1..=100).contains(&e.operators) {
        bail!("--operators must be 1 to 100, got {}", e.operators);
    }
    let v = match e.name.as_str() {
        "size" => {
            let rows = size::run(e.operators, e.seed, true)?;
            if !e.json {
                outln!("size discrimination, {} simulated operators (75 mm against):", e.operators)?;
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
            json!({"experiment": "size", "operators": e.operators, "seed": e.seed, "rows": rows})
        }
        "force" => {
            let rows = force::run(e.operators, e.seed)?;
            if !e.json {
                outln!("force regulation at 2.5 N, {} simulated operators, best 5 s span:", e.operators)?;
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
            json!({"experiment": "force", "operators": e.operators, "seed": e.seed, "rows": rows})
        }
        "stiffness" => {
            let r = stiffness::run(e.operators, e.seed)?;
            if !e.json {
                outln!(
                    "stiffness discrimination (acrylic against 150 N/m foam), {} simulated operators: {}/{} correct, {:.0} %",
                    e.operators,
                    r.correct,
                    r.trials,
                    r.success_rate * 100.0
                )?;
            }
            json!({"experiment": "stiffness", "operators": e.operators, "seed": e.seed, "result": r})
        }
        "stacking" => {
            let (subjects, sum) = stacking::run(e.operators, e.seed)?;
            if !e.json {
                print_stacking(&subjects, &sum, e.operators)?;
            }
            json!({"experiment": "stacking", "operators": e.operators, "seed": e.seed, "subjects": subjects, "summary": sum})
        }
        "knob" => bail!(
            "experiment `{}`: not in this build (it needs the SCARA arm and the rolling task, docs/teleoperation.md)",
            e.name
        ),
        other => bail!("unknown experiment `{other}` (expected size, force, stiffness, stacking or knob)"),
    };
    if e.json {
        print_json(&v)?;
    }
    Ok(())
}

/// Block stacking as text: each subject's best runs and ratio, then the summary.
fn print_stacking(
    subjects: &[waldo_teleop::experiments::timed::SubjectRuns],
    sum: &waldo_teleop::experiments::timed::TimedSummary,
    operators: usize,
) -> Result<()> {
    let secs = |v: Option<f64>| v.map_or_else(|| "—".to_string(), |s| format!("{s:.1} s"));
    outln!("block stacking, {operators} simulated operators, 12 trials each (AAAA-BBBB-AA-BB):")?;
    for s in subjects {
        let fails = s.trials.iter().filter(|t| t.seconds.is_none()).count();
        outln!(
            "  operator {:>2} (first {}): best with feedback {}, without {}, ratio {}{}",
            s.subject + 1,
            if s.first_feedback { "on " } else { "off" },
            secs(s.best_on_s),
            secs(s.best_off_s),
            s.ratio.map_or_else(|| "—".to_string(), |r| format!("{r:.3}")),
            if fails > 0 { format!(", {fails} failed") } else { String::new() }
        )?;
    }
    match (sum.mean_ratio, sum.ratio_ci95) {
        (Some(m), Some([lo, hi])) => outln!(
            "mean time ratio without/with feedback {m:.3} (bootstrap 95 % interval {lo:.3}–{hi:.3}, {} operators)",
            sum.with_ratio
        )?,
        _ => outln!("mean time ratio: no operator succeeded in both conditions")?,
    }
    outln!(
        "failures: {}/{} trials with feedback, {}/{} without (share of resamples with no more failures without: {:.2})",
        sum.failures_on,
        sum.trials_on,
        sum.failures_off,
        sum.trials_off,
        sum.failure_alpha
    )?;
    Ok(())
}
