//! One exploration run's phases, each row with how far the procedure's pose estimate is
//! from the truth at that moment, and the run's score: for finding where a run goes wrong.
//!
//!     cargo run --release -p waldo-explore --example trace -- OBJECT.json [SEED] [--thesis] [--noiseless]

use std::io::Write;

use waldo_explore::{explore, score, true_coverage, Mode, RunOptions, ShapeSpec};
use waldo_robot::RobotModel;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(path) = args.iter().find(|a| a.ends_with(".json")) else {
        eprintln!("usage: trace OBJECT.json [SEED] [--thesis] [--noiseless]");
        std::process::exit(2);
    };
    let seed = args.iter().find_map(|a| a.parse::<u64>().ok()).unwrap_or(1);
    let mode = if args.iter().any(|a| a == "--thesis") { Mode::Thesis } else { Mode::Recovering };
    let noise = !args.iter().any(|a| a == "--noiseless");
    let spec = match ShapeSpec::read(std::path::Path::new(path)) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    };
    let r = explore(&spec, &RobotModel::explorer(), RunOptions { seed, noise, mode });
    // A closed pipe (`| head`) ends the listing quietly.
    let _ = print(&spec, &r);
}

fn print(spec: &ShapeSpec, r: &waldo_explore::Report) -> std::io::Result<()> {
    let mut out = std::io::stdout().lock();
    writeln!(out, "t,phase,event,err_x,err_y,err_deg")?;
    for (row, e) in r.rows.iter().zip(&r.pose_errors) {
        writeln!(
            out,
            "{:.2},{},{},{:.2},{:.2},{:.1}",
            row.t,
            row.phase,
            row.event.name(),
            e[0],
            e[1],
            e[2].to_degrees()
        )?;
    }
    let (rms, found, false_) = score(spec, r, 3.0);
    writeln!(
        out,
        "circumnavigated {} dropped {} rms {rms:.2} true coverage {:.2} ridges {found}/{} false {false_} slips {} recoveries {} points {}",
        r.circumnavigated,
        r.dropped,
        true_coverage(spec, r, 2.0),
        spec.ridges.len(),
        r.slips,
        r.recoveries,
        r.contour.len()
    )
}
