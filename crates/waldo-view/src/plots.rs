//! The static plots of a folder, from the files `waldo demo` / `waldo simulate` write
//! (names as in [`crate::folder`]), drawn with [`waldo_plot`]:
//!
//! | file written | from | figure |
//! |---|---|---|
//! | `plot_calibration.svg` | `calibration.csv` under the folder's profile | closure per pose; parameter deviations in ρ: calibrated − defaults (how far the fit moved) and calibrated − truth (its error), for the paired digits |
//! | `plot_separation.svg` | `separation_report.json` (the rod test as `waldo demo` or `waldo simulate` ran it) | Figure 4-2, one series per hand the report holds (calibrated, true hand) |
//! | `plot_trajectory_NAME.svg` | `demo_NAME_{tracked…}.csv`, `demo_NAME_truth.csv` | Figure 6-7 |
//! | `plot_robot_NAME.svg` | a planar robot's `demo_NAME_program.json` or `program.json`, and the run recorded beside it (`demo_NAME_execution.json`) | the programmed fingertip paths; the object's x, y, rotation in the robot's plane: demonstrated, planned, and the program's simulated run (when recorded) |
//!
//! The plots draw what the files hold: the rod test and the robot's run are read from
//! the reports the commands wrote, never run again here; only forward kinematics of the
//! recorded glove and program joints is computed, to place what is drawn. The commands
//! that produce each input may call the same [`waldo_plot`] functions directly; this
//! module is what `waldo view DIR --plots` runs on a finished folder.

use std::path::{Path, PathBuf};

use waldo_calib::{SeparationFile, SeparationReport};
use waldo_hand::{Finger, GloveRecording, HandProfile, ParamId};
use waldo_io::{layout, Plot};
use waldo_plan::{ExecutionRecord, Program};
use waldo_plot::{
    calibration_plot, robot_reproduction_plot, separation_plot, trajectory_plot, Channel, ClosureRow, Deviations,
    FingerPath, PoseSample, RodPoint, SeparationSeries,
};
use waldo_robot::RobotModel;
use waldo_scene::{Trajectory, TrajectoryRow};

use crate::error::ViewError;
use crate::folder::{
    demos_in, folder_profile, program_file, read_execution, read_program, trajectory_files, FolderOptions,
};

fn samples(t: &Trajectory) -> Vec<PoseSample> {
    t.rows.iter().map(|r: &TrajectoryRow| PoseSample { t: r.t, pose: r.pose }).collect()
}

/// Distance between the thumb tip and the `pair` tip (default index) of every row.
fn pair_distances(rec: &GloveRecording, profile: &HandProfile) -> Vec<(Finger, f64)> {
    waldo_hand::pair_distances(profile, &rec.rows).into_iter().map(|(f, d, _)| (f, d)).collect()
}

/// A rod test's report as a plot series (Figure 4-2).
pub fn separation_series(label: &str, r: &SeparationReport) -> SeparationSeries {
    SeparationSeries {
        label: label.into(),
        rods: r
            .rods
            .iter()
            .map(|r| RodPoint { known_mm: r.separation_mm, mean_mm: r.mean_mm, sd_mm: r.sd_mm })
            .collect(),
        slope: r.slope,
    }
}

/// Write every plot the folder has data for into `out` (created if missing); returns the
/// files written.
pub fn write_folder_plots(dir: &Path, opts: &FolderOptions, out: &Path) -> Result<Vec<PathBuf>, ViewError> {
    std::fs::create_dir_all(out).map_err(|e| waldo_io::FileError::io(out, e))?;
    let mut written = Vec::new();
    let (profile, profile_from) = folder_profile(dir, opts.hand.as_deref())?;
    let truth_path = dir.join(layout::TRUTH_HAND);
    let truth = if truth_path.is_file() { Some(HandProfile::read(&truth_path)?) } else { None };
    let calibrated = profile_from != layout::TRUTH_HAND && profile_from != "the default profile";

    // Calibration: closure per pose, parameter deviations in ρ.
    let cal = dir.join(layout::CALIBRATION);
    if cal.is_file() {
        let rec = GloveRecording::read(&cal)?;
        let rows: Vec<ClosureRow> = pair_distances(&rec, &profile)
            .into_iter()
            .zip(&rec.rows)
            .filter(|(_, r)| r.pair.is_some())
            .map(|((f, d), _)| ClosureRow { pair: f.name().into(), closure_mm: d })
            .collect();
        let mut digits = vec![Finger::Thumb];
        for r in &rec.rows {
            if let Some(f) = r.pair {
                if !digits.contains(&f) {
                    digits.push(f);
                }
            }
        }
        let ids: Vec<ParamId> = digits.iter().flat_map(|f| ParamId::of(*f)).filter(|p| !p.is_definitional()).collect();
        let dev = |a: &HandProfile, b: &HandProfile| {
            ids.iter().map(|id| (a.param(*id) - b.param(*id)) / id.rho()).collect::<Vec<_>>()
        };
        let defaults = HandProfile::default();
        let mut devs = Vec::new();
        if calibrated {
            devs.push(Deviations {
                label: format!("{profile_from} − defaults"), values_rho: dev(&profile, &defaults)
            });
            if let Some(t) = &truth {
                devs.push(Deviations { label: format!("{profile_from} − truth"), values_rho: dev(&profile, t) });
            }
        } else if let Some(t) = &truth {
            devs.push(Deviations { label: "truth − defaults".into(), values_rho: dev(t, &defaults) });
        }
        let names: Vec<String> = ids.iter().map(|id| id.field()).collect();
        let path = out.join(Plot::Calibration.name());
        calibration_plot(&format!("calibration closure under {profile_from}"), &rows, &names, &devs).write(&path)?;
        written.push(path);
    }

    // The separation test (Figure 4-2), as `waldo demo` or `waldo simulate` reported it.
    let sep = dir.join(layout::SEPARATION_REPORT);
    if sep.is_file() {
        let report = SeparationFile::read(&sep)?;
        let series: Vec<SeparationSeries> =
            report.series.iter().map(|s| separation_series(&s.label, &s.report)).collect();
        if !series.is_empty() {
            let path = out.join(Plot::Separation.name());
            separation_plot("separation test (Fig. 4-2)", &series).write(&path)?;
            written.push(path);
        }
    }

    // Trajectories (Figure 6-7) and the robot, per demonstration.
    let demos = match &opts.demo {
        Some(d) => vec![d.clone()],
        None => demos_in(dir)?,
    };
    for name in &demos {
        let (tracked, truth_traj) = trajectory_files(dir, name);
        let tracked = match opts.trajectory.as_deref().or(tracked.as_deref()) {
            Some(p) => samples(&Trajectory::read(p)?),
            None => vec![],
        };
        let truth_s = match opts.truth.as_deref().or(truth_traj.as_deref()) {
            Some(p) => samples(&Trajectory::read(p)?),
            None => vec![],
        };
        if !tracked.is_empty() || !truth_s.is_empty() {
            let path = out.join(Plot::Trajectory(name).name());
            trajectory_plot(&format!("object trajectory, demo {name}"), &tracked, &truth_s).write(&path)?;
            written.push(path);
        }
        // A planar robot's program (a hand's is drawn by the 3D view only).
        let planar = |pp: &PathBuf| !crate::folder::names_shipped_hand(pp);
        if let Some(pp) = opts.program.clone().or_else(|| program_file(dir, Some(name))).filter(planar) {
            let (robot, program) = read_program(dir, &pp)?;
            let run = read_execution(&pp, &robot, &program, &mut Vec::new())?.map(|(_, r)| r);
            let path = out.join(Plot::Robot(name).name());
            robot_plot(&robot, &program, run.as_ref(), name).write(&path)?;
            written.push(path);
        }
    }
    Ok(written)
}

/// The robot's reproduction of a demonstration: the programmed fingertip paths, and the
/// object's x, y and rotation in the robot's plane as demonstrated, as planned and as the
/// simulated run moves it (when the program names its object).
fn robot_plot(robot: &RobotModel, program: &Program, run: Option<&ExecutionRecord>, name: &str) -> waldo_plot::Svg {
    let paths: Vec<FingerPath> = {
        let mut k = 0;
        robot
            .fingers
            .iter()
            .map(|f| {
                let planned =
                    program.samples.iter().map(|s| f.tip(&s.q[k..k + f.dof()]).0).map(|p| (p.x, p.y)).collect();
                k += f.dof();
                FingerPath { finger: f.name.clone(), planned, executed: vec![] }
            })
            .collect()
    };
    let mut channels = Vec::new();
    if let Some(obj) = &program.object {
        let t: Vec<f64> = program.samples.iter().map(|s| s.t).collect();
        for (a, (axis, unit)) in [("x", "mm"), ("y", "mm"), ("rotation", "rad")].iter().enumerate() {
            let series = |v: &[[f64; 3]]| t.iter().zip(v).map(|(t, p)| (*t, p[a])).collect::<Vec<_>>();
            channels.push(Channel {
                name: format!("object {axis}"),
                unit: unit.to_string(),
                demonstrated: series(&obj.demonstrated),
                planned: series(&obj.planned),
                executed: run
                    .map(|r| t.iter().zip(&r.run.poses).map(|(t, p)| (*t, <[f64; 3]>::from(*p)[a])).collect())
                    .unwrap_or_default(),
            });
        }
    }
    robot_reproduction_plot(&format!("robot {} reproducing demo {name}", robot.name), &paths, &channels)
}
