//! The figures a real user would get, over many realistic simulated wearers: for each
//! seed and each variant, `waldo demo --json` (the command line itself, so the figures
//! are the command's), then a Markdown table of the means and the worst wearer.
//!
//! Variants: waldo as it ships (rods, re-zero, the linear sensor model), without the
//! re-zero, calibrated from pinches alone (the thesis's method), with the glove's
//! coupling fitted (`--coupling`), the ideal wearer, and the realistic wearer with
//! each imperfection switched off in turn. The true hand's row comes from the shipped
//! runs (the true profile decoding the same recordings: the glove's own floor).
//!
//! `cargo build --release -p waldo && cargo run --release -p waldo --example wearer_study -- [FIRST LAST [JOBS]]`
//! (default wearers 1..=12, 2 jobs at a time).

use std::path::PathBuf;
use std::process::Command;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use serde_json::Value;

/// One run: the variant, the seed, the report or the error's last line.
type Outcome = (usize, u64, Result<Value, String>);

fn waldo() -> PathBuf {
    let exe = std::env::current_exe().expect("the example's own path");
    // target/release/examples/wearer_study → target/release/waldo
    exe.parent().and_then(|p| p.parent()).expect("target/<profile>").join("waldo")
}

fn variants() -> Vec<(String, Vec<String>)> {
    let mut v: Vec<(String, Vec<String>)> = vec![
        ("waldo (rods, re-zero)".into(), vec![]),
        ("without the re-zero".into(), vec!["--no-rezero".into()]),
        ("pinches only (thesis)".into(), vec!["--pinches-only".into()]),
        ("with the coupling fit".into(), vec!["--coupling".into()]),
        ("ideal wearer".into(), vec!["--wearer".into(), "ideal".into()]),
    ];
    for name in waldo_glove::Imperfections::NAMES {
        v.push((format!("without {name}"), vec!["--without".into(), name.into()]));
    }
    v
}

/// The figures of one run, in the table's column order.
fn figures(r: &Value, truth: bool) -> Vec<f64> {
    let f = |k: &str| r[k].as_f64().unwrap_or(f64::NAN);
    let mut v = if truth {
        vec![
            f("calibration_two_finger_truth_rms_mm"),
            f("calibration_truth_rms_mm"),
            f("separation_truth_slope"),
            f64::NAN,
            f("separation_truth_error_mm"),
        ]
    } else {
        vec![
            f("calibration_two_finger_rms_mm"),
            f("calibration_rms_mm"),
            f("separation_slope"),
            f("separation_residual_mm"),
            f("separation_error_mm"),
        ]
    };
    for name in ["sphere", "regrasp", "slide", "pencil", "brisk"] {
        let t = r["tracking"].as_array().and_then(|a| a.iter().find(|t| t["demonstration"] == name));
        let g = |k: &str| t.and_then(|t| t[k].as_f64()).unwrap_or(f64::NAN);
        if truth {
            v.extend([g("truth_motion_rms_mm"), g("truth_motion_rms_rad"), f64::NAN, f64::NAN]);
        } else {
            v.extend([g("motion_rms_mm"), g("motion_rms_rad"), g("rms_mm"), g("rms_rad")]);
        }
    }
    v
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let first: u64 = args.first().and_then(|s| s.parse().ok()).unwrap_or(1);
    let last: u64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(12);
    let jobs: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(2).max(1);
    let bin = waldo();
    assert!(bin.exists(), "build the command line first: cargo build --release -p waldo ({})", bin.display());
    let variants = variants();
    let tasks: Vec<(usize, u64)> = (0..variants.len()).flat_map(|v| (first..=last).map(move |s| (v, s))).collect();
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Outcome>> = Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::SeqCst);
                let Some(&(v, seed)) = tasks.get(i) else { break };
                let dir = tempfile::tempdir().expect("a temporary folder");
                let out = dir.path().join("demo");
                let o = Command::new(&bin)
                    .arg("demo")
                    .arg("--out")
                    .arg(&out)
                    .arg("--seed")
                    .arg(seed.to_string())
                    .arg("--json")
                    .args(&variants[v].1)
                    .output()
                    .expect("waldo runs");
                let r = if o.status.success() {
                    serde_json::from_slice::<Value>(&o.stdout).map_err(|e| e.to_string())
                } else {
                    Err(String::from_utf8_lossy(&o.stderr).lines().last().unwrap_or("").to_string())
                };
                eprintln!("{} seed {seed}: {}", variants[v].0, if r.is_ok() { "ok" } else { "FAILED" });
                results.lock().expect("no poisoned lock").push((v, seed, r));
            });
        }
    });
    let results = results.into_inner().expect("no poisoned lock");
    let n = (last - first + 1) as usize;
    println!("Wearers {first}–{last} ({n}), every figure the mean over the wearers, the worst in brackets;");
    println!("tracking as motion from the start (the thesis's measure) / absolute, mm and rad RMS.\n");
    println!("| variant | 2-finger closure mm | 4-finger closure mm | held-out rod slope | rod residual mm | rod error mm | sphere | regrasp | slide | pencil | brisk | failed |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    let mut rows: Vec<(String, Vec<Vec<f64>>, usize)> = Vec::new();
    for (vi, (label, _)) in variants.iter().enumerate() {
        let mine: Vec<&Value> = results.iter().filter(|r| r.0 == vi).filter_map(|r| r.2.as_ref().ok()).collect();
        let failed = results.iter().filter(|r| r.0 == vi && r.2.is_err()).count();
        for r in results.iter().filter(|r| r.0 == vi) {
            if let Err(e) = &r.2 {
                eprintln!("{label}, seed {}: {e}", r.1);
            }
        }
        if vi == 0 {
            rows.push((
                "true hand (the glove's floor)".into(),
                mine.iter().map(|r| figures(r, true)).collect(),
                failed,
            ));
        }
        rows.push((label.clone(), mine.iter().map(|r| figures(r, false)).collect(), failed));
    }
    for (label, figs, failed) in &rows {
        let col = |k: usize| -> (f64, f64) {
            let v: Vec<f64> = figs.iter().map(|f| f[k]).filter(|x| x.is_finite()).collect();
            if v.is_empty() {
                return (f64::NAN, f64::NAN);
            }
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            // The worst: the largest, or for a slope the farthest from 1.
            let worst = if k == 2 {
                v.iter().copied().fold(1.0f64, |w, x| if (x - 1.0).abs() > (w - 1.0).abs() { x } else { w })
            } else {
                v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            };
            (mean, worst)
        };
        let cell = |k: usize, digits: usize| -> String {
            let (m, w) = col(k);
            if m.is_nan() {
                "–".into()
            } else {
                format!("{m:.digits$} ({w:.digits$})")
            }
        };
        let track = |k: usize| -> String {
            let (a, b, c, d) = (col(k).0, col(k + 1).0, col(k + 2).0, col(k + 3).0);
            if c.is_nan() {
                format!("{a:.2} / {b:.3}")
            } else {
                format!("{a:.2} / {b:.3}; {c:.2} / {d:.3}")
            }
        };
        println!(
            "| {label} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {failed} |",
            cell(0, 2),
            cell(1, 2),
            cell(2, 3),
            cell(3, 2),
            cell(4, 2),
            track(5),
            track(9),
            track(13),
            track(17),
            track(21)
        );
    }
}
