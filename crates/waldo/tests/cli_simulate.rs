//! `waldo simulate` through the built binary: a complete, deterministic set.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Output};

use serde_json::Value;

fn waldo(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_waldo")).args(args).output().expect("run waldo")
}

fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (e.file_name().to_string_lossy().into_owned(), std::fs::read(e.path()).unwrap())
        })
        .collect()
}

#[test]
fn simulate_writes_the_same_set_for_the_same_seed() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let o = waldo(&["simulate", "--out", a.to_str().unwrap(), "--seed", "11", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).expect("one JSON document on stdout");
    assert_eq!(v["seed"], 11);
    // Two sessions: calibration, rods, a flat hand; then each demonstration after a flat
    // hand, and a flat hand and the held-out rods.
    assert_eq!(v["files"].as_array().unwrap().len(), 27);
    assert_eq!(v["wearer"], "realistic");
    assert_eq!(v["imperfections"].as_array().unwrap().len(), 14);
    // The realistic glove is not its linear model: the true hand no longer closes the
    // pinches to the soft pads' floor.
    let truth = v["calibration_truth_rms_mm"].as_f64().unwrap();
    assert!((4.0..30.0).contains(&truth), "{truth}");
    assert_eq!(v["demos"].as_array().unwrap().len(), 5);
    let o = waldo(&["simulate", "--out", b.to_str().unwrap(), "--seed", "11"]);
    assert!(o.status.success());
    let (fa, fb) = (files(&a), files(&b));
    assert_eq!(fa.len(), 27);
    for (name, bytes) in &fa {
        assert!(fb[name] == *bytes, "{name} differs between two runs of the same seed");
    }
    // The calibration recording is a valid glove CSV for the rest of the tool chain.
    let o = waldo(&[
        "tips",
        a.join("calibration.csv").to_str().unwrap(),
        "--hand",
        a.join("truth_hand.json").to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["rows"].as_array().unwrap().len(), 240);
    // The ideal wearer: the true hand closes the pinches to the soft pads' floor.
    let c = dir.path().join("c");
    let o = waldo(&["simulate", "--out", c.to_str().unwrap(), "--seed", "11", "--wearer", "ideal", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["wearer"], "ideal");
    assert!(v["calibration_truth_rms_mm"].as_f64().unwrap() < 4.0);
}

#[test]
fn simulate_into_an_unusable_folder_fails_with_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    let o = waldo(&["simulate", "--out", file.join("sub").to_str().unwrap()]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    let last = err.lines().last().unwrap_or_default();
    assert!(last.starts_with("error:") && last.contains("a-file"), "{err}");
}
