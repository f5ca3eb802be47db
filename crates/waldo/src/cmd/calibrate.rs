//! `waldo calibrate` (docs/commands.md: fit a profile to a calibration recording, Sec. 4.2) and
//! `waldo separation` (the rod test of Figure 4-2). The maths is in `waldo-calib`.
//!
//! A fit that stops at the iteration limit still lowered the closure: its profile is
//! written, `converged` is false in the report, a warning goes to stderr, and the exit
//! code is 0. A fit that cannot be done (too few rows, a degenerate recording, a pinky or
//! missing pair, a bad parameter name, no progress at all) is an error and writes nothing.

use std::io::IsTerminal;
use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Args;
use waldo_calib::{
    calibrate_coupled, calibrate_with_progress, parse_param, report_json, separation_test, CalibError, CalibOptions,
    CouplingOptions, Method,
};
use waldo_hand::{Finger, GloveCoupling, GloveRecording, HandProfile};

use waldo_device::recorder::{record_pinches, write_csv, PinchStep};
use waldo_device::Ended;

use crate::cmd::hand::load_profile;
use crate::cmd::record::{open_glove, Prompt};
use crate::output::print_json;

#[derive(Args)]
pub struct CalibrateArgs {
    /// Calibration recording: a glove CSV whose rows name their `pair` (index, middle, ring).
    #[arg(required_unless_present = "glove", conflicts_with = "glove")]
    pub recording: Option<PathBuf>,
    /// A guided session instead of a recording: the glove on this serial port
    /// (serial:PATH[@BAUD]); the terminal prompts the person through the pinches and the
    /// rods, then the fit runs on what was recorded.
    #[arg(long, value_name = "serial:PATH")]
    pub glove: Option<String>,
    /// With --glove: the pinches, in order (default index,middle,ring).
    #[arg(long, value_delimiter = ',', requires = "glove")]
    pub pinches: Vec<Finger>,
    /// With --glove: a rod held between the thumb tip and a finger's tip, as FINGER:MM
    /// (repeatable, e.g. --rod index:30 --rod index:60); the rods give the hand its size,
    /// as --rods does.
    #[arg(long, value_name = "FINGER:MM", requires = "glove", value_parser = parse_rod)]
    pub rod: Vec<(Finger, f64)>,
    /// With --glove: how long each pinch or rod is recorded (s).
    #[arg(long, default_value_t = 20.0, requires = "glove", allow_negative_numbers = true)]
    pub pinch_seconds: f64,
    /// With --glove: the pause to get ready before each (s).
    #[arg(long, default_value_t = 3.0, requires = "glove", allow_negative_numbers = true)]
    pub pause_seconds: f64,
    /// With --glove: also keep the guided recording as a glove CSV.
    #[arg(long, value_name = "REC.csv", requires = "glove")]
    pub save_recording: Option<PathBuf>,
    /// Where to write the fitted profile (waldo-hand/1 JSON).
    #[arg(long)]
    pub out: PathBuf,
    /// Starting profile (default: the defaults).
    #[arg(long)]
    pub initial: Option<PathBuf>,
    /// Centre p0 of the potential well (default: the starting profile).
    #[arg(long)]
    pub well: Option<PathBuf>,
    /// Fit the angular offsets only (Sec. 4.2.1.1); the same as --method offsets.
    #[arg(long)]
    pub offsets_only: bool,
    /// offsets (4.2.1.1), gains (offsets, gains, cross gains) or full (also bone lengths
    /// and knuckle offsets); default full.
    #[arg(long)]
    pub method: Option<Method>,
    /// Calibrate only these pairs, comma-separated (default: every pair in the recording).
    #[arg(long, value_delimiter = ',')]
    pub pairs: Vec<Finger>,
    /// Hold a parameter at its starting value (repeatable), e.g. --fix thumb.L1.
    #[arg(long, value_name = "PARAM")]
    pub fix: Vec<String>,
    /// Fit a parameter the defaults hold (repeatable), e.g. --free thumb.gain.tr.
    #[arg(long, value_name = "PARAM")]
    pub free: Vec<String>,
    /// A rod recording (rows with `separation_mm`, Figure 4-2) to fit with the pinches:
    /// the rods give the hand its size, which pinches alone cannot, so the held length
    /// and gain are then fitted too and the well's lengths follow the hand's size (the
    /// report's `well_scale`; this takes 20 rod rows at two lengths or more, and leaves
    /// an explicit --well as it is). Rod rows in RECORDING itself are fitted as rods,
    /// with the default held parameters and well. The report's `rms_mm` and `pairs` cover the
    /// pinch rows; `rods` the rod rows (distance less rod).
    #[arg(long, value_name = "SEP.csv")]
    pub rods: Option<PathBuf>,
    /// Iteration limit.
    #[arg(long, default_value_t = 200, allow_negative_numbers = true)]
    pub max_iterations: usize,
    /// Also draw the closure per pose and the parameter moves in units of ρ (SVG).
    #[arg(long, value_name = "OUT.svg")]
    pub plot: Option<PathBuf>,
    /// Print one JSON document (the report) on stdout.
    #[arg(long)]
    pub json: bool,
    /// Fit the glove's abduction–flexion coupling too (each abduction sensor's share of
    /// the knuckle flexion beside it, docs/hand.md "Glove coupling"); the profile
    /// then carries a `coupling` block.
    #[arg(long)]
    pub coupling: bool,
}

/// `FINGER:MM`, a rod of MM millimetres held between the thumb tip and FINGER's.
fn parse_rod(text: &str) -> std::result::Result<(Finger, f64), String> {
    let (finger, mm) = text.split_once(':').ok_or_else(|| format!("`{text}`: a rod is FINGER:MM, e.g. index:40"))?;
    let finger: Finger = finger.parse().map_err(|e| format!("`{text}`: {e}"))?;
    if !matches!(finger, Finger::Index | Finger::Middle | Finger::Ring) {
        return Err(format!("`{text}`: a rod is held between the thumb and index, middle or ring"));
    }
    let mm: f64 = mm.parse().map_err(|_| format!("`{text}`: the rod's length must be a number of mm"))?;
    if !(mm > 0.0 && mm <= 300.0) {
        return Err(format!("`{text}`: the rod's length must be in (0, 300] mm"));
    }
    Ok((finger, mm))
}

/// The guided session of `--glove`: the pinches, then the rods, prompted on the terminal
/// and recorded from the serial glove. Ctrl-C or an unplug ends it without a fit (what
/// was recorded is still kept by --save-recording).
fn guided_recording(a: &CalibrateArgs, glove: &str) -> Result<GloveRecording> {
    for (flag, v, zero_ok) in [("--pinch-seconds", a.pinch_seconds, false), ("--pause-seconds", a.pause_seconds, true)]
    {
        if !((v > 0.0 || (zero_ok && v == 0.0)) && v <= 1e5) {
            bail!("{flag}: {v} is not a duration between 0 and 1e5 s");
        }
    }
    let pinches =
        if a.pinches.is_empty() { vec![Finger::Index, Finger::Middle, Finger::Ring] } else { a.pinches.clone() };
    if pinches.iter().any(|p| !matches!(p, Finger::Index | Finger::Middle | Finger::Ring)) {
        bail!("--pinches: a calibration pinch is the thumb against index, middle or ring");
    }
    let step =
        |pair, separation_mm| PinchStep { pair, separation_mm, pause: a.pause_seconds, seconds: a.pinch_seconds };
    let steps: Vec<PinchStep> =
        pinches.iter().map(|&p| step(p, None)).chain(a.rod.iter().map(|&(p, mm)| step(p, Some(mm)))).collect();
    let outputs: Vec<&std::path::Path> =
        std::iter::once(&a.out).chain(a.save_recording.as_ref()).map(|p| p.as_path()).collect();
    let (spec, mut device, interrupt) = open_glove(glove, &outputs, std::time::Duration::ZERO)?;
    errln!(
        "{}: a {}-sensor glove; {} steps of {} s each (Ctrl-C stops)",
        spec.name(),
        device.sensors(),
        steps.len(),
        a.pinch_seconds
    );
    let mut prompt = Prompt::new(&steps);
    let rec = record_pinches(&mut device, &steps, &interrupt, |at| prompt.show(at));
    prompt.finish();
    if let Some(path) = &a.save_recording {
        write_csv(&rec.recording, path)?;
        errln!("kept the guided recording in {}", path.display());
    }
    match rec.ended {
        Ended::Time => Ok(rec.recording),
        Ended::Interrupt => bail!("{}: the guided session was interrupted; no profile written", spec.name()),
        Ended::Disconnected => bail!(
            "{}: {}; the glove was disconnected during the guided session, no profile written",
            spec.name(),
            device.hangup().unwrap_or_else(|| "the line ended".into())
        ),
    }
}

pub fn calibrate(a: CalibrateArgs) -> Result<()> {
    let (mut rec, source) = match (&a.recording, &a.glove) {
        (Some(path), _) => (GloveRecording::read(path)?, path.display().to_string()),
        (None, Some(glove)) => (guided_recording(&a, glove)?, format!("the guided session on {glove}")),
        (None, None) => bail!("give a calibration recording or --glove serial:PATH"),
    };
    if let Some(rods) = &a.rods {
        // A rod row has a known separation and a pair; a file with none is not a rod test.
        rec.rows.extend(waldo_pipeline::batch::rod_rows(rods)?);
    }
    let initial = load_profile(a.initial.as_deref())?;
    let well = a.well.as_deref().map(HandProfile::read).transpose()?;
    let method = match (a.offsets_only, a.method) {
        (true, Some(m)) if m != Method::Offsets => bail!("--offsets-only contradicts --method {}", m.name()),
        (true, _) => Method::Offsets,
        (false, m) => m.unwrap_or_default(),
    };
    let params = |names: &[String], flag: &str| -> Result<Vec<_>> {
        names.iter().map(|n| parse_param(n).with_context(|| format!("--{flag}"))).collect()
    };
    let opts = CalibOptions {
        method,
        pairs: (!a.pairs.is_empty()).then(|| a.pairs.clone()),
        fix: params(&a.fix, "fix")?,
        free: params(&a.free, "free")?,
        well,
        max_iterations: a.max_iterations,
        // The rods of --rods give the hand its size: the held length and gain are fitted
        // then, and the well follows the size.
        rods_scale: a.rods.is_some() || !a.rod.is_empty(),
        ..CalibOptions::default()
    };

    // A spinner on stderr, only for a person at a terminal.
    let spinner = std::io::stderr().is_terminal().then(|| {
        let s = indicatif::ProgressBar::new_spinner();
        s.set_message("calibrating");
        s
    });
    let (result, coupling) = if a.coupling {
        if let Some(s) = &spinner {
            s.set_message("calibrating with the glove's coupling");
        }
        match calibrate_coupled(&rec.rows, &initial, &opts, &CouplingOptions::default()) {
            Ok((fit, report)) => (Ok(fit), Some(report)),
            Err(e) => (Err(e), None),
        }
    } else {
        let fit = calibrate_with_progress(&rec.rows, &initial, &opts, &mut |p| {
            if let Some(s) = &spinner {
                s.set_message(format!("iteration {}: RMS closure {:.3} mm", p.iteration, p.rms_mm));
                s.tick();
            }
        });
        (fit, None)
    };
    if let Some(s) = &spinner {
        s.finish_and_clear();
    }
    // Name the file the fault is in: the starting or well profile, else the recording.
    let fit = result.map_err(|e| {
        let file = match &e {
            CalibError::Profile { what: "starting", .. } | CalibError::Degenerate { zero_length: Some(_), .. } => {
                a.initial.as_deref()
            }
            CalibError::Profile { what: "well-centre", .. } | CalibError::NonFinite { what: "well-centre", .. } => {
                a.well.as_deref()
            }
            _ => None,
        };
        let place = match file {
            Some(f) => format!("calibrating {source} from {}", f.display()),
            None => format!("calibrating from {source}"),
        };
        anyhow::Error::new(e).context(place)
    })?;
    let r = &fit.report;

    fit.profile.write(&a.out)?;
    if let Some(path) = &a.plot {
        let rows: Vec<waldo_plot::ClosureRow> = r
            .rows
            .iter()
            .map(|c| waldo_plot::ClosureRow { pair: c.pair.name().into(), closure_mm: c.closure_mm })
            .collect();
        let names: Vec<String> = r.params.iter().map(|p| p.name.clone()).collect();
        let deviations = [
            waldo_plot::Deviations {
                label: "fitted − start".into(),
                values_rho: r.params.iter().map(|p| p.moved_rho).collect(),
            },
            waldo_plot::Deviations {
                label: "fitted − well centre".into(),
                values_rho: r.params.iter().map(|p| p.from_well_rho).collect(),
            },
        ];
        let title = format!("calibration of {source} (RMS {:.2} mm)", r.rms_mm);
        waldo_plot::calibration_plot(&title, &rows, &names, &deviations).write(path)?;
    }
    if !r.converged {
        errln!(
            "warning: the fit did not converge in {} iterations ({}); the profile was written with RMS closure {:.3} mm",
            r.iterations, r.stop, r.rms_mm
        );
    }
    if a.json {
        let mut v = report_json(r, coupling.as_ref());
        v["out"] = serde_json::Value::String(a.out.display().to_string());
        print_json(&v)
    } else {
        out!("{r}")?;
        if let Some(c) = &coupling {
            let terms: Vec<String> =
                GloveCoupling::NAMES.iter().zip(c.coupling.as_array()).map(|(n, v)| format!("{n} {v:+.4}")).collect();
            out!(
                "glove coupling ({} rounds{}): {}; RMS closure {:.3} mm, {:.3} mm without it",
                c.rounds,
                if c.settled { "" } else { ", not settled" },
                terms.join(", "),
                c.rms_mm,
                c.linear_rms_mm
            )?;
        }
        errln!("wrote {}", a.out.display());
        Ok(())
    }
}

#[derive(Args)]
pub struct SeparationArgs {
    /// Recording whose rows carry `separation_mm` (and `pair`; index when absent).
    pub recording: PathBuf,
    /// Hand profile (default: the defaults).
    #[arg(long)]
    pub hand: Option<PathBuf>,
    /// Draw Figure 4-2 (calculated vs actual separation) as SVG.
    #[arg(long, value_name = "OUT.svg")]
    pub plot: Option<PathBuf>,
    /// Print one JSON document on stdout.
    #[arg(long)]
    pub json: bool,
}

pub fn separation(a: SeparationArgs) -> Result<()> {
    let rec = GloveRecording::read(&a.recording)?;
    let profile = load_profile(a.hand.as_deref())?;
    let report = separation_test(&rec.rows, &profile).with_context(|| format!("{}", a.recording.display()))?;
    if let Some(path) = &a.plot {
        let label = a.hand.as_deref().map_or("default profile".to_string(), |p| p.display().to_string());
        let series = waldo_view::plots::separation_series(&label, &report);
        waldo_plot::separation_plot(&format!("separation test: {}", a.recording.display()), &[series]).write(path)?;
    }
    if a.json {
        print_json(&serde_json::to_value(&report)?)
    } else {
        out!("{report}")?;
        Ok(())
    }
}
