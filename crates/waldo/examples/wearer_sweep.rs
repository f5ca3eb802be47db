//! The tracking errors of many ideal simulated wearers (seeds; `--wearer ideal`, every
//! imperfection of that glove on; the realistic wearers are `wearer_study`'s),
//! under the hand calibrated from each wearer's own pinches and rods (as `waldo demo`
//! does), for the tracker's option variants: how general a figure measured on one
//! wearer is.
//!
//! `cargo run --release -p waldo --example wearer_sweep -- FIRST LAST [DEMO...]`
//! (default seeds 1..=12, the sphere).

mod common;

use common::{calibrated, track};
use waldo_glove::set::{write_set, SetOptions};
use waldo_track::SlideTo;
use waldo_track::TrackOptions;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let first: u64 = args.first().and_then(|s| s.parse().ok()).unwrap_or(1);
    let last: u64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(12);
    let demos: Vec<&str> = if args.len() > 2 { args[2..].iter().map(|s| s.as_str()).collect() } else { vec!["sphere"] };
    let d = TrackOptions::default();
    let variants = [
        ("default", d),
        ("slide ψ=0", TrackOptions { slide_to: SlideTo::Normal, ..d }),
        ("no predict", TrackOptions { predict_rolling: false, ..d }),
        ("ψ=0, no predict", TrackOptions { slide_to: SlideTo::Normal, predict_rolling: false, ..d }),
    ];
    println!("motion-from-start RMS (mm, rad) and slides; noisy records, calibrated hand");
    let mut worst = vec![(0.0f64, 0.0f64); variants.len() * demos.len()];
    for seed in first..=last {
        let dir = tempfile::tempdir().unwrap();
        write_set(dir.path(), &SetOptions::new(seed, false)).unwrap();
        let cal = calibrated(dir.path());
        for (di, name) in demos.iter().enumerate() {
            let mut line = format!("seed {seed:2} {name:8}");
            for (vi, (label, o)) in variants.iter().enumerate() {
                let (e, slides) = track(dir.path(), name, &cal, *o);
                line += &format!(" | {label}: {:5.2} {:.3} ({slides})", e.motion_rms_all_mm, e.motion_rms_rad);
                let w = &mut worst[di * variants.len() + vi];
                w.0 = w.0.max(e.motion_rms_all_mm);
                w.1 = w.1.max(e.motion_rms_rad);
            }
            println!("{line}");
        }
    }
    for (di, name) in demos.iter().enumerate() {
        let mut line = format!("worst   {name:8}");
        for (vi, (label, _)) in variants.iter().enumerate() {
            let w = worst[di * variants.len() + vi];
            line += &format!(" | {label}: {:5.2} {:.3}", w.0, w.1);
        }
        println!("{line}");
    }
}
