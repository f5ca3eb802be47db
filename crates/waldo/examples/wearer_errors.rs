//! Tracking errors on the simulated wearer's demonstrations against their truth:
//! noise-free records under the true profile (the default options, and unfiltered: the
//! algorithm's own error), and records with every imperfection of the ideal wearer's
//! glove (`--wearer ideal`) under the profile
//! calibrated from the wearer's own pinches and rods (as `waldo demo` does).
//!
//! `cargo run --release -p waldo --example wearer_errors -- [SEED]` (default 3, the
//! seed of waldo-track's simulated-wearer test; `waldo demo` uses 1).

mod common;

use common::{calibrated, track};
use waldo_glove::set::{write_set, SetOptions};
use waldo_hand::HandProfile;
use waldo_track::{TipFilter, TrackOptions};

fn main() {
    let seed: u64 = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(3);
    let (clean, noisy) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    write_set(clean.path(), &SetOptions::new(seed, true)).unwrap();
    write_set(noisy.path(), &SetOptions::new(seed, false)).unwrap();
    let truth = HandProfile::read(&clean.path().join(waldo_io::layout::TRUTH_HAND)).unwrap();
    let cal = calibrated(noisy.path());
    let unfiltered = TrackOptions { filter: TipFilter::None, ..TrackOptions::default() };
    println!("seed {seed}: RMS error, motion from the start | absolute");
    for name in ["sphere", "pencil", "regrasp", "slide"] {
        for (label, dir, profile, options) in [
            ("noise-free, true hand       ", clean.path(), &truth, TrackOptions::default()),
            ("noise-free, true, unfiltered", clean.path(), &truth, unfiltered),
            ("noisy, calibrated hand      ", noisy.path(), &cal, TrackOptions::default()),
        ] {
            let (e, _) = track(dir, name, profile, options);
            println!(
                "{name:8} {label} {:6.3} mm {:6.4} rad | {:6.3} mm {:6.4} rad",
                e.motion_rms_all_mm, e.motion_rms_rad, e.rms_all_mm, e.rms_rad
            );
        }
    }
}
