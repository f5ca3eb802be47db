//! `write_set`: a complete, deterministic data set; its recordings replay byte for byte.

use std::collections::BTreeMap;
use std::path::Path;

use waldo_glove::set::{write_set, SetOptions};
use waldo_glove::{record_to_csv, Pacing, ReplaySource, Scene, Trajectory};
use waldo_hand::{GloveRecording, HandProfile};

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
fn a_set_is_complete_deterministic_and_replays_exactly() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    // Coarser integration steps than the default (the physics tests check convergence);
    // the set is otherwise the default.
    let mut opts = SetOptions::realistic(7);
    opts.demo.substeps = 4;
    let summary = write_set(a.path(), &opts).unwrap();
    write_set(b.path(), &opts).unwrap();
    let (fa, fb) = (files(a.path()), files(b.path()));
    let mut want = vec![
        "README.md",
        "calibration.csv",
        "flat.csv",
        "separation.csv",
        "separation_holdout.csv",
        "separation_holdout_flat.csv",
        "truth_hand.json",
    ];
    for name in waldo_glove::demo::DEMO_NAMES {
        want.push(Box::leak(format!("demo_{name}.csv").into_boxed_str()));
        want.push(Box::leak(format!("demo_{name}_flat.csv").into_boxed_str()));
        want.push(Box::leak(format!("demo_{name}_scene.json").into_boxed_str()));
        want.push(Box::leak(format!("demo_{name}_truth.csv").into_boxed_str()));
    }
    want.sort();
    assert_eq!(fa.keys().map(|s| s.as_str()).collect::<Vec<_>>(), want);
    for (name, bytes) in &fa {
        assert!(fb[name] == *bytes, "{name}: the same seed must give the same bytes");
    }
    // One README line per other file.
    let readme = String::from_utf8(fa["README.md"].clone()).unwrap();
    for name in &want {
        if *name != "README.md" {
            assert_eq!(readme.lines().filter(|l| l.starts_with(&format!("- `{name}`"))).count(), 1, "{name}");
        }
    }
    // Every file reads back; every recording replays byte for byte.
    assert_eq!(HandProfile::read(&a.path().join("truth_hand.json")).unwrap(), summary.profile);
    for (name, bytes) in &fa {
        let path = a.path().join(name);
        if name.ends_with("_scene.json") {
            Scene::read(&path).unwrap();
        } else if name.ends_with("_truth.csv") {
            let demo = summary.demos.iter().find(|d| name == &format!("demo_{}_truth.csv", d.name)).unwrap();
            assert!(demo.truth_csv_string().as_bytes() == bytes.as_slice(), "{name}");
            assert_eq!(Trajectory::read(&path).unwrap(), demo.truth, "{name} reads back exactly");
            assert_eq!(waldo_scene::truth::read_true_tips(&path).unwrap(), demo.true_tips);
        } else if name.ends_with(".csv") {
            GloveRecording::read(&path).unwrap();
            let copy = b.path().join(format!("replayed_{name}"));
            let mut src = ReplaySource::open(&path, Pacing::AsFastAsPossible).unwrap();
            let sum = record_to_csv(&mut src, &copy, None).unwrap();
            assert_eq!((sum.dropped, sum.corrupt), (0, 0));
            assert!(std::fs::read(&copy).unwrap() == *bytes, "{name} replays byte for byte");
        }
    }
    eprintln!(
        "seed 7: calibration under the truth {:.3} mm RMS, separation {:.3} mm RMS",
        summary.calibration_truth_rms_mm, summary.separation_truth_rms_mm
    );
    // Another seed, another wearer.
    let c = tempfile::tempdir().unwrap();
    let mut other = SetOptions::new(8, true);
    other.demo.substeps = 2;
    write_set(c.path(), &other).unwrap();
    let fc = files(c.path());
    assert!(fc["truth_hand.json"] != fa["truth_hand.json"] && fc["calibration.csv"] != fa["calibration.csv"]);
    assert!(String::from_utf8(fc["README.md"].clone()).unwrap().contains("--wearer noise-free"));
    assert!(readme.contains("Two sessions of the glove"), "{readme}");
}
