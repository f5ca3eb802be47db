//! A program run against the object it names, and the record of that run as a file
//! (`waldo-execution/1` JSON) that `waldo demo` and `waldo execute` write and the plots and
//! the viewer read, so that neither runs the simulation again.
//!
//! The run starts the object where the plan puts it at the first sample, and compares
//! the motion it gets with the plan and with the demonstration brought into the robot's
//! plane ([`planar_errors`]).

use std::path::Path;

use serde::{Deserialize, Serialize};
use waldo_io::FileError;
use waldo_robot::RobotModel;
use waldo_scene::{TrajectoryErrors, MAX_LENGTH_MM, MAX_POSITION_MM, MIN_LENGTH_MM};

use crate::execute::{execute, planar_errors, ExecuteError, Execution};
use crate::planner::Pose2;
use crate::program::{Program, MAX_OBJECT_TURN_RAD};

/// The `format` of an execution file.
pub const EXECUTION_FORMAT: &str = "waldo-execution/1";

/// Why a program cannot be run against its object.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("the program names no object to run against (plan it with `waldo plan`)")]
    NoObject,
    #[error(transparent)]
    Execute(#[from] ExecuteError),
}

/// Position and rotation errors of the run in the robot's plane: RMS and largest.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlanarErrors {
    pub rms_mm: f64,
    pub rms_rad: f64,
    pub max_mm: f64,
    pub max_rad: f64,
}

impl From<TrajectoryErrors> for PlanarErrors {
    fn from(e: TrajectoryErrors) -> Self {
        PlanarErrors { rms_mm: e.rms_all_mm, rms_rad: e.rms_rad, max_mm: e.max_mm, max_rad: e.max_rad }
    }
}

/// The record of one simulated run of a program (`waldo-execution/1`): the run itself
/// ([`Execution`], its fields at the top level of the file) and how it compares.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExecutionRecord {
    pub format: String,
    /// The robot it ran on.
    pub robot: String,
    /// The object's radius (mm).
    pub object_radius: f64,
    #[serde(flatten)]
    pub run: Execution,
    /// The object's motion against the plan and against the demonstration.
    pub against_plan: PlanarErrors,
    pub against_demonstration: PlanarErrors,
}

/// Run `program` on `robot` against the object it names, from the planned start, and
/// compare the object's motion with the plan and the demonstration.
pub fn run_program(program: &Program, robot: &RobotModel) -> Result<ExecutionRecord, RunError> {
    let obj = program.object.as_ref().ok_or(RunError::NoObject)?;
    let pose = |p: &[f64; 3]| Pose2 { x: p[0], y: p[1], theta: p[2] };
    let planned: Vec<Pose2> = obj.planned.iter().map(pose).collect();
    let demonstrated: Vec<Pose2> = obj.demonstrated.iter().map(pose).collect();
    let start = *planned.first().ok_or(RunError::NoObject)?;
    let run = execute(program, robot, obj.radius, start)?;
    Ok(ExecutionRecord {
        format: EXECUTION_FORMAT.into(),
        robot: robot.name.clone(),
        object_radius: obj.radius,
        against_plan: planar_errors(&run.poses, &planned).into(),
        against_demonstration: planar_errors(&run.poses, &demonstrated).into(),
        run,
    })
}

impl ExecutionRecord {
    /// The object's pose at program sample `i`, when the run got that far.
    pub fn pose(&self, i: usize) -> Option<Pose2> {
        self.run.poses.get(i).copied()
    }

    /// Read an execution file: its format checked, every number finite.
    pub fn read(path: &Path) -> Result<Self, FileError> {
        let text = waldo_io::read_text(path)?;
        let text = waldo_io::strip_bom(&text);
        let r: ExecutionRecord = serde_json::from_str(text).map_err(|e| FileError::json(path, text, &e))?;
        let field = |field: String, msg: &str| FileError::field(path, field, msg);
        waldo_io::check_format_name(&r.format, EXECUTION_FORMAT).map_err(|m| field("format".into(), &m))?;
        if !(r.object_radius.is_finite() && (MIN_LENGTH_MM..=MAX_LENGTH_MM).contains(&r.object_radius)) {
            return Err(field(
                "object_radius".into(),
                &format!("must be a size from {MIN_LENGTH_MM} to {MAX_LENGTH_MM:e} mm, got {}", r.object_radius),
            ));
        }
        let e = &r.run;
        if let Some(i) = e.poses.iter().position(|p| ![p.x, p.y, p.theta].iter().all(|v| v.is_finite())) {
            return Err(field(format!("poses[{i}]"), "not a finite number"));
        }
        if let Some(i) = e.poses.iter().position(|p| p.x.abs().max(p.y.abs()) > MAX_POSITION_MM) {
            return Err(field(format!("poses[{i}]"), &format!("a position beyond ±{MAX_POSITION_MM:e} mm")));
        }
        if let Some(i) = e.poses.iter().position(|p| p.theta.abs() > MAX_OBJECT_TURN_RAD) {
            return Err(field(format!("poses[{i}]"), &format!("an orientation beyond ±{MAX_OBJECT_TURN_RAD:e} rad")));
        }
        let figures = [
            ("max_out_of_plane_mm", e.max_out_of_plane_mm),
            ("max_tilt_rad", e.max_tilt_rad),
            ("max_force_n", e.max_force_n),
            ("dropped_at", e.dropped_at.unwrap_or(0.0)),
            ("first_slide_t", e.first_slide_t.unwrap_or(0.0)),
        ];
        if let Some((name, _)) = figures.iter().find(|(_, v)| !v.is_finite()) {
            return Err(field((*name).into(), "not a finite number"));
        }
        Ok(r)
    }

    /// Write atomically, compact JSON (one line).
    pub fn write(&self, path: &Path) -> Result<(), FileError> {
        waldo_io::write_atomic(path, self.to_json_string().as_bytes())
    }

    /// The file's text: compact JSON on one line, a final newline.
    pub fn to_json_string(&self) -> String {
        let mut text = serde_json::to_string(self).expect("an execution record serialises");
        text.push('\n');
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record() -> ExecutionRecord {
        let e = PlanarErrors { rms_mm: 0.1, rms_rad: 0.01, max_mm: 0.2, max_rad: 0.02 };
        ExecutionRecord {
            format: EXECUTION_FORMAT.into(),
            robot: "dexter".into(),
            object_radius: 25.0,
            run: Execution {
                poses: vec![[0.0, 150.0, 0.0].into(), [0.5, 150.0, 0.1].into()],
                dropped_at: None,
                slides: 0,
                first_slide_t: None,
                max_out_of_plane_mm: 0.0,
                max_tilt_rad: 0.0,
                max_force_n: 1.0,
            },
            against_plan: e,
            against_demonstration: e,
        }
    }

    #[test]
    fn a_record_reads_back_exactly_and_bad_ones_name_their_field() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("demo_x_execution.json");
        let r = record();
        r.write(&p).unwrap();
        assert_eq!(ExecutionRecord::read(&p).unwrap(), r);
        assert_eq!(r.pose(1), Some(Pose2 { x: 0.5, y: 150.0, theta: 0.1 }));
        assert_eq!(r.pose(2), None);
        let text = std::fs::read_to_string(&p).unwrap();
        std::fs::write(&p, text.replace("waldo-execution/1", "waldo-execution/2")).unwrap();
        let e = ExecutionRecord::read(&p).unwrap_err().to_string();
        assert!(e.contains("field `format`") && e.contains("waldo-execution/2"), "{e}");
        std::fs::write(&p, text.replace("\"object_radius\":25.0", "\"object_radius\":-1.0")).unwrap();
        assert!(ExecutionRecord::read(&p).unwrap_err().to_string().contains("object_radius"));
        // A pose beyond the bounds of a position or a turn names its index.
        for (from, to) in [("[0.5,150.0,0.1]", "[0.5,2e9,0.1]"), ("[0.5,150.0,0.1]", "[0.5,150.0,-2e6]")] {
            assert!(text.contains(from), "{text}");
            std::fs::write(&p, text.replace(from, to)).unwrap();
            let e = ExecutionRecord::read(&p).unwrap_err().to_string();
            assert!(e.contains("field `poses[1]`") && e.contains("beyond"), "{e}");
        }
        std::fs::write(&p, "{").unwrap();
        assert!(ExecutionRecord::read(&p).unwrap_err().to_string().contains("line 1"));
    }
}
