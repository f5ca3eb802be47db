//! The error budget of the tracking on one ideal simulated wearer (`--wearer ideal`; the
//! realistic wearer's budget is `wearer_study`): each of its glove imperfections alone, tracked under the true hand and under the hand calibrated from the wearer's
//! pinches and rods with every imperfection (except on the "all but soft pads" line,
//! whose hand is calibrated from pinches and rods recorded without the pads' deformation).
//!
//! `cargo run --release -p waldo --example wearer_budget -- [SEED] [DEMO...]`

mod common;

use common::{calibrated, track};
use waldo_glove::set::{write_set, SetOptions};
use waldo_glove::wearer::Imperfections;
use waldo_hand::HandProfile;
use waldo_track::TrackOptions;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let seed: u64 = args.first().and_then(|s| s.parse().ok()).unwrap_or(1);
    let demos: Vec<&str> = if args.len() > 1 {
        args[1..].iter().map(|s| s.as_str()).collect()
    } else {
        vec!["sphere", "pencil", "regrasp", "slide"]
    };
    let none = Imperfections::none();
    let cases = [
        ("noise-free", none),
        ("noise only", Imperfections { noise: true, ..none }),
        ("quantisation only", Imperfections { quantisation: true, ..none }),
        ("noise + quantisation", Imperfections { noise: true, quantisation: true, ..none }),
        ("TR saturation only", Imperfections { tr_nonlinear: true, ..none }),
        ("all but soft pads", Imperfections { deformation: false, ..Imperfections::ideal() }),
        ("all", Imperfections::ideal()),
    ];
    let dirs: Vec<_> = cases
        .iter()
        .map(|(_, imp)| {
            let d = tempfile::tempdir().unwrap();
            let mut o = SetOptions::new(seed, false);
            o.imperfections = *imp;
            write_set(d.path(), &o).unwrap();
            d
        })
        .collect();
    let truth = HandProfile::read(&dirs[0].path().join(waldo_io::layout::TRUTH_HAND)).unwrap();
    let cal = calibrated(dirs[6].path());
    let cal_hard = calibrated(dirs[5].path());
    let options = TrackOptions::default();
    println!("seed {seed}: motion-from-start RMS (mm, rad) and slides");
    for name in &demos {
        for (k, (label, _)) in cases.iter().enumerate() {
            let (e, s) = track(dirs[k].path(), name, &truth, options);
            let (c, cs) = track(dirs[k].path(), name, if k == 5 { &cal_hard } else { &cal }, options);
            println!(
                "{name:8} {label:22} true hand {:5.2} mm {:.4} rad ({s:3}) | calibrated {:5.2} mm {:.4} rad ({cs:3})",
                e.motion_rms_all_mm, e.motion_rms_rad, c.motion_rms_all_mm, c.motion_rms_rad
            );
        }
    }
}
