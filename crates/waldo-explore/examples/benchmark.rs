//! The exploration benchmark of docs/exploration.md: every object of `benchmark/` over
//! seeds 1 to 3 with sensor noise and control error on, with the thesis's procedure alone
//! and with waldo's (slip states, planned rolling, regrasps); prints a Markdown table per
//! object and the totals. A run counts as traversed when the procedure's own outline leaves
//! no gap (the contract's `circumnavigated`); the second count keeps only those whose
//! outline also lies within 1 mm RMS of the truth. The final pose error is how far the
//! procedure's estimate of the object's pose is from the truth when the run ends (mean
//! over the seeds): the drift that the outline RMS mostly is.
//!
//!     cargo run --release -p waldo-explore --example benchmark [--noiseless] [--dir DIR] [NAME]

use std::path::Path;
use std::time::Instant;

use waldo_explore::{explore, score, true_coverage, Mode, RunOptions, ShapeSpec};
use waldo_robot::RobotModel;

/// Per procedure: runs traversed, runs, ridges found, ridges, false ridges, outline RMS of
/// each run, runs traversed within 1 mm RMS, runs truly covering 95 % of the outline, the
/// sum of the runs' true coverages.
type Totals = (usize, usize, usize, usize, usize, Vec<f64>, usize, usize, f64);

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    // `--dir DIR`: the objects of another folder.
    let dir = match args.iter().position(|a| a == "--dir") {
        Some(k) => std::path::PathBuf::from(args.get(k + 1).expect("--dir DIR")),
        None => Path::new(env!("CARGO_MANIFEST_DIR")).join("benchmark"),
    };
    let mut files: Vec<_> = std::fs::read_dir(&dir).expect("benchmark folder").flatten().map(|e| e.path()).collect();
    files.retain(|f| f.extension().map_or(false, |e| e == "json"));
    files.sort();
    // `--noiseless`: exact sensors and control, one run each; any other argument keeps
    // only the objects whose name contains it.
    let noise = !args.iter().any(|a| a == "--noiseless");
    let dir_arg = args.iter().position(|a| a == "--dir").map(|k| k + 1);
    for (_, only) in args.iter().enumerate().filter(|(k, a)| !a.starts_with("--") && Some(*k) != dir_arg) {
        files.retain(|f| f.to_string_lossy().contains(only.as_str()));
    }
    let seeds: u64 = if noise { 3 } else { 1 };
    let robot = RobotModel::explorer();
    println!("| object | procedure | traversed (of those, RMS ≤ 1 mm) | outline RMS (mm) | ridges found / false | slips seen / recovered (simulator's slips) | truly covered (≥ 95 %) | final pose error (mm, °) | simulated s | wall s |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let mut totals: [Totals; 2] = Default::default();
    for f in &files {
        let spec = ShapeSpec::read(f).expect("benchmark object");
        for (m, mode) in [(0, Mode::Thesis), (1, Mode::Recovering)] {
            let mut close = 0;
            let (mut trav, mut rms, mut found, mut false_, mut slips, mut rec, mut truth, mut sim, mut wall) =
                (0, Vec::new(), 0, 0, 0, 0, 0, 0.0, 0.0);
            // The pose estimate's error at the run's end: translation and turning.
            let (mut pose_mm, mut pose_deg) = (0.0, 0.0);
            // Share of the true outline within 2 mm of a measured point, and the runs
            // covering at least 95 % of it.
            let (mut cover, mut covered) = (0.0, 0);
            for seed in 1..=seeds {
                let t = Instant::now();
                let r = explore(&spec, &robot, RunOptions { seed, noise, mode });
                wall += t.elapsed().as_secs_f64();
                let (e, fo, fa) = score(&spec, &r, 3.0);
                trav += r.circumnavigated as usize;
                close += (r.circumnavigated && e <= 1.0) as usize;
                if e.is_finite() {
                    rms.push(e);
                }
                found += fo;
                false_ += fa;
                slips += r.slips;
                rec += r.recoveries;
                truth += r.true_slips;
                sim += r.seconds;
                let c = true_coverage(&spec, &r, 2.0);
                cover += c;
                covered += (c >= 0.95) as usize;
                if let Some(e) = r.pose_errors.last() {
                    pose_mm += e[0].hypot(e[1]);
                    pose_deg += e[2].abs().to_degrees();
                }
            }
            // No outline measured at all: no RMS to give.
            let mean = if rms.is_empty() {
                "–".to_string()
            } else {
                format!("{:.2}", rms.iter().sum::<f64>() / rms.len() as f64)
            };
            let name = f.file_stem().unwrap().to_string_lossy();
            let proc_name = if m == 0 { "thesis" } else { "waldo" };
            println!(
                "| {name} | {proc_name} | {trav}/{seeds} ({close}) | {mean} | {found}/{} / {false_} | {slips} / {rec} ({truth}) | {:.0} % ({covered}) | {:.1}, {:.0} | {:.1} | {:.2} |",
                spec.ridges.len() * seeds as usize,
                100.0 * cover / seeds as f64,
                pose_mm / seeds as f64,
                pose_deg / seeds as f64,
                sim / seeds as f64,
                wall / seeds as f64
            );
            let tt = &mut totals[m];
            tt.0 += trav;
            tt.1 += seeds as usize;
            tt.2 += found;
            tt.3 += spec.ridges.len() * seeds as usize;
            tt.4 += false_;
            tt.5.extend(rms);
            tt.6 += close;
            tt.7 += covered;
            tt.8 += cover;
        }
    }
    for (m, t) in totals.iter().enumerate() {
        let mean = t.5.iter().sum::<f64>() / t.5.len().max(1) as f64;
        println!(
            "\n{}: traversed {}/{} ({:.0} %; within 1 mm RMS {}; truly covered {}), mean outline RMS {:.2} mm, mean true coverage {:.0} %, ridges found {}/{}, false {}",
            if m == 0 { "thesis" } else { "waldo" },
            t.0,
            t.1,
            100.0 * t.0 as f64 / t.1 as f64,
            t.6,
            t.7,
            mean,
            100.0 * t.8 / t.1 as f64,
            t.2,
            t.3,
            t.4
        );
    }
}
