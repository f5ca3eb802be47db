//! `waldo calibrate` and `waldo separation` through the built binary (docs/commands.md).

use std::path::Path;
use std::process::{Command, Output};

use serde_json::Value;
use waldo_calib::synth::{pinch_recording, SynthOptions};
use waldo_hand::{forward_kinematics_record, Finger, GloveRecording, HandData, HandModel, HandProfile};

fn waldo(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_waldo")).args(args).output().expect("run waldo")
}

fn recording(dir: &Path, name: &str, pairs: &[Finger], rows: usize) -> String {
    let rec = pinch_recording(
        &HandProfile::default(),
        pairs,
        &SynthOptions { rows_per_pair: rows, ..SynthOptions::realistic(41) },
    );
    let path = dir.join(name);
    rec.write(&path).unwrap();
    path.display().to_string()
}

fn last_stderr_line(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).lines().last().unwrap_or_default().to_string()
}

#[test]
fn calibrate_prints_the_report_and_writes_the_profile() {
    let dir = tempfile::tempdir().unwrap();
    let rec = recording(dir.path(), "rec.csv", &[Finger::Index, Finger::Middle], 80);
    let out = dir.path().join("hand.json");
    let o = waldo(&["calibrate", &rec, "--out", out.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).expect("one JSON document on stdout");
    assert!(v["rms_mm"].as_f64().unwrap() < 4.0, "{}", v["rms_mm"]);
    assert!(v["iterations"].as_u64().unwrap() > 0);
    assert_eq!(v["converged"], Value::Bool(true));
    for pair in ["index", "middle"] {
        assert_eq!(v["pairs"][pair]["points"], 80, "{pair}");
        assert!(v["pairs"][pair]["rms_mm"].as_f64().unwrap() < 4.0);
    }
    assert!(v["pairs"].get("ring").is_none());
    let fitted = HandProfile::read(&out).expect("the profile parses");
    assert_ne!(fitted, HandProfile::default());
    // rms_mm is the closure under the written profile.
    let rows = GloveRecording::read(Path::new(&rec)).unwrap().rows;
    let dist = waldo_hand::pair_distances(&fitted, &rows);
    assert_eq!(dist.len(), rows.len());
    let ss: f64 = dist.iter().map(|(_, x, _)| x * x).sum();
    assert!(((ss / rows.len() as f64).sqrt() - v["rms_mm"].as_f64().unwrap()).abs() < 1e-9);

    // Offsets only, with a plot; the text report goes to stdout.
    let out2 = dir.path().join("offsets.json");
    let svg = dir.path().join("calib.svg");
    let o =
        waldo(&["calibrate", &rec, "--out", out2.to_str().unwrap(), "--offsets-only", "--plot", svg.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("method offsets") && text.contains("RMS closure"), "{text}");
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
    assert!(HandProfile::read(&out2).is_ok());
}

#[test]
fn a_fit_cut_short_is_written_but_not_converged() {
    let dir = tempfile::tempdir().unwrap();
    let rec = recording(dir.path(), "rec.csv", &[Finger::Index], 80);
    let mut start = HandProfile::default();
    start.index.offset.mpj += 0.1;
    let initial = dir.path().join("start.json");
    start.write(&initial).unwrap();
    let out = dir.path().join("hand.json");
    let o = waldo(&[
        "calibrate",
        &rec,
        "--out",
        out.to_str().unwrap(),
        "--initial",
        initial.to_str().unwrap(),
        "--max-iterations",
        "1",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["converged"], Value::Bool(false));
    assert_eq!(v["iterations"], 1);
    assert!(last_stderr_line(&o).starts_with("warning:"), "{}", last_stderr_line(&o));
    assert!(HandProfile::read(&out).is_ok());
}

#[test]
fn failed_calibrations_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("hand.json");
    let out_s = out.to_str().unwrap();
    // Too few rows for 27 free parameters.
    let few = recording(dir.path(), "few.csv", &[Finger::Index], 5);
    let o = waldo(&["calibrate", &few, "--out", out_s, "--json"]);
    assert!(!o.status.success());
    assert!(o.stdout.is_empty());
    let e = last_stderr_line(&o);
    assert!(e.starts_with("error:") && e.contains("too few rows"), "{e}");
    assert!(!out.exists());
    // A pinky pair.
    let text = std::fs::read_to_string(recording(dir.path(), "p.csv", &[Finger::Index], 40)).unwrap();
    let pinky = dir.path().join("pinky.csv");
    std::fs::write(&pinky, text.replace(",index\n", ",pinky\n")).unwrap();
    let o = waldo(&["calibrate", pinky.to_str().unwrap(), "--out", out_s]);
    assert!(!o.status.success());
    assert!(last_stderr_line(&o).contains("not calibrated"), "{}", last_stderr_line(&o));
    assert!(!out.exists());
    // A parameter name that names nothing.
    let rec = recording(dir.path(), "rec.csv", &[Finger::Index], 40);
    let o = waldo(&["calibrate", &rec, "--out", out_s, "--fix", "thumb.L9"]);
    assert!(!o.status.success());
    assert!(last_stderr_line(&o).contains("thumb.L9"), "{}", last_stderr_line(&o));
    assert!(!out.exists());
    // No file left behind in the folder either (atomic writes leave no temporaries).
    let names: Vec<String> =
        std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert!(names.iter().all(|n| n.ends_with(".csv")), "{names:?}");
}

#[test]
fn separation_reports_rods_and_draws_figure_4_2() {
    let dir = tempfile::tempdir().unwrap();
    // Tips held apart by "rods": the known separation is the default hand's own
    // distance rounded to the nearest 10 mm, so the slope is close to 1.
    let mut rec = pinch_recording(
        &HandProfile::default(),
        &[Finger::Index],
        &SynthOptions { rows_per_pair: 60, contact_rms_mm: 35.0, seed: 42, ..Default::default() },
    );
    let model = HandModel::new(HandProfile::default());
    let mut d = HandData::new();
    for r in rec.rows.iter_mut() {
        forward_kinematics_record(&model, &mut d, &r.record);
        let gap = (d.tip(Finger::Thumb) - d.tip(Finger::Index)).norm();
        r.separation_mm = Some(((gap / 10.0).round() * 10.0).max(10.0));
        r.pair = None; // the index by default
    }
    let path = dir.path().join("rods.csv");
    rec.write(&path).unwrap();
    let svg = dir.path().join("sep.svg");
    let o = waldo(&["separation", path.to_str().unwrap(), "--plot", svg.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["points"], 60);
    let slope = v["slope"].as_f64().unwrap();
    assert!((slope - 1.0).abs() < 0.1, "{slope}");
    let rods = v["rods"].as_array().unwrap();
    assert!(rods.len() >= 3, "{rods:?}");
    for r in rods {
        assert!(r["sd_mm"].as_f64().unwrap() <= 5.0 && r["points"].as_u64().unwrap() >= 1);
    }
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
    // No rows with a separation: an error.
    let plain = recording(dir.path(), "plain.csv", &[Finger::Index], 10);
    let o = waldo(&["separation", &plain]);
    assert!(!o.status.success());
    assert!(last_stderr_line(&o).contains("separation_mm"), "{}", last_stderr_line(&o));
}

/// `--coupling`: on the realistic simulated wearer (abduction sensors that read part of
/// the flexion beside them) the fit finds a coupling that lowers the closure, reports it,
/// and writes it into the profile; the closure reported is the written profile's. Without
/// the flag the profile has no coupling block.
#[test]
fn calibrate_with_coupling_fits_the_glove_and_writes_it() {
    use waldo_glove::set::{calibration_set, glove_recording, wearer, SetOptions};
    let dir = tempfile::tempdir().unwrap();
    let opts = SetOptions::realistic(3);
    let w = wearer(&opts);
    let rec = glove_recording(&w, &calibration_set(&w, &opts).unwrap().motion, 5).unwrap();
    let path = dir.path().join("cal.csv");
    rec.write(&path).unwrap();
    let (plain, coupled) = (dir.path().join("plain.json"), dir.path().join("coupled.json"));
    let run = |out: &Path, extra: &[&str]| -> Value {
        let mut args = vec!["calibrate", path.to_str().unwrap(), "--out", out.to_str().unwrap(), "--json"];
        args.extend_from_slice(extra);
        let o = waldo(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let a = run(&plain, &[]);
    let b = run(&coupled, &["--coupling"]);
    assert!(a.get("coupling").is_none());
    assert!(!std::fs::read_to_string(&plain).unwrap().contains("coupling"));
    let c = &b["coupling"];
    let (lin, fit) = (c["linear_rms_mm"].as_f64().unwrap(), c["rms_mm"].as_f64().unwrap());
    eprintln!("closure {lin:.3} mm linear, {fit:.3} mm coupled: {c}");
    assert!((lin - a["rms_mm"].as_f64().unwrap()).abs() < 1e-9);
    assert!(fit < 0.95 * lin, "{c}");
    assert!((fit - b["rms_mm"].as_f64().unwrap()).abs() < 1e-9);
    let p = HandProfile::read(&coupled).unwrap();
    assert!(!p.coupling.is_zero());
    let rows = GloveRecording::read(&path).unwrap().rows;
    let d = waldo_hand::pair_distances(&p, &rows);
    let rms = (d.iter().map(|x| x.1 * x.1).sum::<f64>() / d.len() as f64).sqrt();
    assert!((rms - fit).abs() < 1e-9, "{rms} vs {fit}");
    // The thumb–index sensor reads the index's flexion on every simulated glove (5–15 %).
    assert!(p.coupling.thumb_index_abduction > 0.02, "{:?}", p.coupling);
}
