//! Writes one example of every stage figure, from made-up data, into a folder:
//! `cargo run -p waldo-plot --example gallery -- OUT_DIR`.

use waldo_plot::*;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::path::PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| ".".into()));
    std::fs::create_dir_all(&out)?;
    let pose = |t: f64, dx: f64, dr: f64| {
        let h = (0.3 * (t * 0.9).sin() + dr) / 2.0;
        PoseSample::new(
            t,
            [60.0 + 10.0 * (t * 0.5).sin() + dx, 45.0 + 0.3 * t, -10.0 + 5.0 * (t * 0.7).sin()],
            [h.cos(), 0.0, h.sin(), 0.0],
        )
    };
    let truth: Vec<_> = (0..600).map(|i| pose(i as f64 / 20.0, 0.0, 0.0)).collect();
    let tracked: Vec<_> = (0..600).map(|i| pose(i as f64 / 20.0, 1.5 * (i as f64 / 50.0).sin(), 0.03)).collect();
    trajectory_plot("object trajectory", &tracked, &truth).write(&out.join("trajectory.svg"))?;
    let rows: Vec<ClosureRow> = (0..240)
        .map(|i| ClosureRow {
            pair: ["index", "middle", "ring"][i / 80].into(),
            closure_mm: (2.0 + (i as f64 * 0.37).sin()).abs(),
        })
        .collect();
    let params: Vec<String> = (0..30).map(|i| format!("thumb.offset.p{i}")).collect();
    let devs = vec![
        Deviations {
            label: "fitted − start".into(),
            values_rho: (0..30).map(|i| (i as f64 * 0.3).sin() * 1.1).collect(),
        },
        Deviations {
            label: "fitted − truth".into(),
            values_rho: (0..30).map(|i| (i as f64 * 0.2).cos() * 0.3).collect(),
        },
    ];
    calibration_plot("calibration", &rows, &params, &devs).write(&out.join("calibration.svg"))?;
    let rods = |k: f64, b: f64| {
        [12.5, 25.5, 40.5, 50.0, 64.0]
            .iter()
            .map(|&x| RodPoint { known_mm: x, mean_mm: x * k + b, sd_mm: 1.5 + x * 0.03 })
            .collect()
    };
    separation_plot(
        "separation test",
        &[
            SeparationSeries { label: "full calibration".into(), rods: rods(1.01, 0.4), slope: Some(1.02) },
            SeparationSeries { label: "offsets only".into(), rods: rods(0.8, 6.0), slope: Some(0.93) },
        ],
    )
    .write(&out.join("separation.svg"))?;
    let path = |dx: f64, e: f64| {
        (0..100)
            .map(|i| (dx + (i as f64 * 0.05).cos() * 20.0 + e, 150.0 + (i as f64 * 0.05).sin() * 10.0))
            .collect::<Vec<_>>()
    };
    let paths = vec![
        FingerPath { finger: "left".into(), planned: path(-40.0, 0.0), executed: path(-40.0, 1.0) },
        FingerPath { finger: "right".into(), planned: path(40.0, 0.0), executed: path(40.0, -1.0) },
    ];
    let ch = |n: &str, u: &str, f: fn(f64) -> f64| Channel {
        name: n.into(),
        unit: u.into(),
        demonstrated: (0..100).map(|i| (i as f64 * 0.05, f(i as f64 * 0.05))).collect(),
        planned: (0..100).map(|i| (i as f64 * 0.05, f(i as f64 * 0.05).clamp(-4.0, 4.0))).collect(),
        executed: (0..100).map(|i| (i as f64 * 0.05, f(i as f64 * 0.05 - 0.1).clamp(-4.0, 4.0))).collect(),
    };
    robot_reproduction_plot(
        "robot reproduction",
        &paths,
        &[ch("object x", "mm", |t| 5.0 * t.sin()), ch("object rotation", "rad", |t| 0.2 * t.cos())],
    )
    .write(&out.join("robot.svg"))?;
    Ok(())
}
