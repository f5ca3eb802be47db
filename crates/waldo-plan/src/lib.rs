//! # waldo-plan
//!
//! From a demonstrated object motion to a robot hand program (thesis Ch. 7, Sec. 7.2), and
//! the simulated execution of that program.
//!
//! - [`program`]: the `waldo-program/1` file: joint trajectory and grasp/release events,
//!   validated on reading (finite, monotone time, within the robot's joint limits).
//! - [`planner`]: the first planner, for planar two-fingered hands such as Dexter: the
//!   virtual-finger grasp mapping, the demonstration brought into the robot's plane and
//!   workspace, rolling fingertips, and the nearest feasible motion under per-axis
//!   priority weights where the demonstration cannot be followed.
//! - [`execute`]: the program run against the tracker's quasi-static object model
//!   (`waldo_track`, driven by the robot's fingertips), compared with the
//!   demonstration; dropped grasps and slides are noticed.
//! - [`hand`]: the planner for multi-fingered hands described by URDF (Allegro, LEAP,
//!   Shadow): the grasp chosen from the human one by virtual fingers, Ferrari–Canny
//!   quality and how far the demonstrated motion can be carried; rolling fingertips by
//!   damped-least-squares IK inside the exact joint limits; the nearest feasible motion
//!   where a finger cannot follow; the simulated run on the tracker's object model.
//! - [`run`]: a program run against the object it names, compared with the plan and the
//!   demonstration, and the `waldo-execution/1` file that records the run.

pub mod execute;
pub mod hand;
pub mod planner;
pub mod program;
pub mod run;

pub use execute::{execute, execute_with, planar_errors, ExecuteError, ExecuteOptions, Execution, RobotTipFrames};
pub use planner::{plan, Demonstration, Deviation, Plan, PlanError, PlanOptions, PlaneMapping, Pose2, Priority};
pub use program::{
    Event, EventKind, Program, ProgramError, ProgramObject, Sample, MAX_OBJECT_TURN_RAD, PROGRAM_FORMAT,
};
pub use run::{run_program, ExecutionRecord, PlanarErrors, RunError, EXECUTION_FORMAT};
