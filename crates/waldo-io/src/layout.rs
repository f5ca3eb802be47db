//! The layout of a demo folder: the files `waldo simulate` and `waldo demo` write and
//! `waldo view` reads, as typed names instead of string literals in every crate.
//!
//! | file | written by | holds |
//! |---|---|---|
//! | `truth_hand.json` | simulate | the simulated wearer's true hand (`waldo-hand/1`) |
//! | `calibration.csv` | simulate | the calibration pinches (glove CSV, `pair` filled) |
//! | `separation.csv` | simulate | the rod test (glove CSV, `separation_mm` filled) |
//! | `flat.csv` | simulate | the flat hand at the end of the calibration session |
//! | `separation_holdout.csv`, `separation_holdout_flat.csv` | simulate | a rod test of a later session, held out from the fit, and the flat hand before it |
//! | `demo_NAME_flat.csv` | simulate | the flat hand just before the demonstration |
//! | `demo_NAME.csv` | simulate | a demonstration's glove recording |
//! | `demo_NAME_scene.json` | simulate | its scene (`waldo-scene/1`) |
//! | `demo_NAME_truth.csv` | simulate | its true object trajectory, with the true fingertips |
//! | `README.md` | simulate | what each file is |
//! | `hand.json` | demo | the calibrated hand |
//! | `calibration_report.json` | demo | the calibration's report |
//! | `hand_holdout.json`, `demo_NAME_hand.json` | demo, rezero | the hand re-zeroed for the held-out rods, for a demonstration |
//! | `separation_report.json` | demo | the rod test under each hand the folder holds |
//! | `demo_NAME_tracked.csv` | demo | the tracked object trajectory |
//! | `demo_NAME_session.json` | demo | the virtual hand and contact forces (`waldo-session/1` layer) |
//! | `demo_NAME_program.json` | demo | the robot program (`waldo-program/1`) |
//! | `demo_NAME_execution.json` | demo, execute | the program's simulated run |
//! | `plots/plot_*.svg` | demo, view | the static plots |

use std::path::{Path, PathBuf};

/// The simulated wearer's true hand profile.
pub const TRUTH_HAND: &str = "truth_hand.json";
/// The calibrated hand profile.
pub const HAND: &str = "hand.json";
/// Names a calibrated profile is looked for under, in order (the first is the one
/// waldo writes).
pub const HAND_NAMES: [&str; 3] = [HAND, "calibrated_hand.json", "hand_calibrated.json"];
/// The calibration pinches.
pub const CALIBRATION: &str = "calibration.csv";
/// The calibration's report.
pub const CALIBRATION_REPORT: &str = "calibration_report.json";
/// The rod recording.
pub const SEPARATION: &str = "separation.csv";
/// The rod test's report.
pub const SEPARATION_REPORT: &str = "separation_report.json";
/// The flat hand recorded at the end of the calibration session: the reference of a
/// re-zero (`waldo rezero`).
pub const FLAT: &str = "flat.csv";
/// A rod recording of a later session, held out from the calibration.
pub const SEPARATION_HOLDOUT: &str = "separation_holdout.csv";
/// The flat hand recorded just before [`SEPARATION_HOLDOUT`].
pub const SEPARATION_HOLDOUT_FLAT: &str = "separation_holdout_flat.csv";
/// The hand profile re-zeroed for [`SEPARATION_HOLDOUT`].
pub const HAND_HOLDOUT: &str = "hand_holdout.json";
/// What each file of a simulated set is.
pub const README: &str = "README.md";
/// The folder of static plots.
pub const PLOTS: &str = "plots";
/// A robot program for any demonstration of the folder.
pub const PROGRAM: &str = "program.json";
/// A robot description for a program whose robot is not a shipped model.
pub const ROBOT: &str = "robot.json";
/// A view layer for any demonstration of the folder.
pub const SESSION: &str = "session.json";

/// Every demonstration's glove recording is `demo_NAME.csv`; its companions extend it.
const DEMO_PREFIX: &str = "demo_";

/// One of the files that belong to demonstration `NAME`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DemoFile {
    /// `demo_NAME.csv`: the glove recording.
    Glove,
    /// `demo_NAME_scene.json`.
    Scene,
    /// `demo_NAME_truth.csv`: the true object trajectory.
    Truth,
    /// `demo_NAME_tracked.csv`: the tracked object trajectory.
    Tracked,
    /// `demo_NAME_program.json`.
    Program,
    /// `demo_NAME_session.json`: a view layer.
    Session,
    /// `demo_NAME_execution.json`: the program's simulated run.
    Execution,
    /// `demo_NAME_flat.csv`: the flat hand recorded just before the demonstration, for
    /// a re-zero against [`FLAT`].
    Flat,
    /// `demo_NAME_hand.json`: the hand profile re-zeroed for the demonstration.
    Hand,
}

impl DemoFile {
    /// The suffix after `demo_NAME`.
    pub fn suffix(self) -> &'static str {
        match self {
            DemoFile::Glove => ".csv",
            DemoFile::Scene => "_scene.json",
            DemoFile::Truth => "_truth.csv",
            DemoFile::Tracked => "_tracked.csv",
            DemoFile::Program => "_program.json",
            DemoFile::Session => "_session.json",
            DemoFile::Execution => "_execution.json",
            DemoFile::Flat => "_flat.csv",
            DemoFile::Hand => "_hand.json",
        }
    }

    /// The file name for demonstration `demo`.
    pub fn name(self, demo: &str) -> String {
        format!("{DEMO_PREFIX}{demo}{}", self.suffix())
    }
}

/// Where the simulated run of the program at `program` is recorded: beside it, its
/// `_program.json` (or `.json`) replaced by `_execution.json` (`demo_NAME_program.json` →
/// `demo_NAME_execution.json`, `program.json` → `program_execution.json`).
pub fn execution_beside(program: &Path) -> PathBuf {
    beside(program, DemoFile::Execution)
}

/// `program`'s companion `which`: its `_program.json` (or `.json`) replaced by the
/// companion's suffix.
fn beside(program: &Path, which: DemoFile) -> PathBuf {
    let name = program.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let stem = name.strip_suffix(DemoFile::Program.suffix()).or_else(|| name.strip_suffix(".json")).unwrap_or(&name);
    program.with_file_name(format!("{stem}{}", which.suffix()))
}

/// Where the view layer of the run of the program at `program` is written: beside it,
/// its `_program.json` (or `.json`) replaced by `_session.json`
/// (`demo_NAME_HAND_program.json` → `demo_NAME_HAND_session.json`).
pub fn session_beside(program: &Path) -> PathBuf {
    beside(program, DemoFile::Session)
}

/// Suffixes a tracked trajectory is looked for under, in order (the first is the one
/// waldo writes).
pub const TRACKED_SUFFIXES: [&str; 4] = ["_tracked.csv", "_track.csv", "_traj.csv", "_trajectory.csv"];

/// The names a tracked trajectory of demonstration `demo` is looked for under, in order.
pub fn tracked_names(demo: &str) -> [String; 4] {
    TRACKED_SUFFIXES.map(|s| format!("{DEMO_PREFIX}{demo}{s}"))
}

/// `NAME` when `file_name` is `demo_NAME.csv` with a non-empty `NAME` (a companion such
/// as `demo_NAME_truth.csv` also matches, as the demonstration `NAME_truth`: telling
/// them apart needs the whole folder, see [`demo_names`]).
pub fn demo_stem(file_name: &str) -> Option<&str> {
    file_name.strip_prefix(DEMO_PREFIX)?.strip_suffix(DemoFile::Glove.suffix()).filter(|s| !s.is_empty())
}

/// The demonstrations among a folder's file names: the stems of `demo_NAME.csv` that do
/// not extend another stem (`demo_NAME_truth.csv` belongs to `demo_NAME`), sorted.
pub fn demo_names<'a>(file_names: impl IntoIterator<Item = &'a str>) -> Vec<String> {
    let mut stems: Vec<String> = file_names.into_iter().filter_map(demo_stem).map(str::to_string).collect();
    stems.sort();
    stems.dedup();
    let all = stems.clone();
    stems.retain(|s| !all.iter().any(|o| o != s && s.starts_with(&format!("{o}_"))));
    stems
}

/// A static plot of a folder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Plot<'a> {
    /// `plot_calibration.svg`.
    Calibration,
    /// `plot_separation.svg`.
    Separation,
    /// `plot_trajectory_NAME.svg`.
    Trajectory(&'a str),
    /// `plot_robot_NAME.svg`.
    Robot(&'a str),
}

impl Plot<'_> {
    /// The plot's file name.
    pub fn name(&self) -> String {
        match self {
            Plot::Calibration => "plot_calibration.svg".into(),
            Plot::Separation => "plot_separation.svg".into(),
            Plot::Trajectory(d) => format!("plot_trajectory_{d}.svg"),
            Plot::Robot(d) => format!("plot_robot_{d}.svg"),
        }
    }
}

/// A demo folder: the paths of its files.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DemoFolder {
    dir: PathBuf,
}

impl DemoFolder {
    /// The folder at `dir`.
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        DemoFolder { dir: dir.into() }
    }

    /// The folder itself.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// A file of the folder by name (one of this module's constants).
    pub fn file(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// A file of demonstration `demo`.
    pub fn demo(&self, demo: &str, which: DemoFile) -> PathBuf {
        self.dir.join(which.name(demo))
    }

    /// The folder of static plots.
    pub fn plots(&self) -> PathBuf {
        self.dir.join(PLOTS)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn demonstrations_are_stems_that_extend_no_other() {
        let names =
            ["demo_roll.csv", "demo_roll_truth.csv", "demo_roll_tracked.csv", "demo_a_b.csv", "demo_.csv", "x.csv"];
        assert_eq!(demo_names(names), vec!["a_b".to_string(), "roll".to_string()]);
        assert_eq!(DemoFile::Truth.name("roll"), "demo_roll_truth.csv");
        assert_eq!(TRACKED_SUFFIXES[0], DemoFile::Tracked.suffix());
        assert_eq!(tracked_names("s")[0], DemoFile::Tracked.name("s"));
        assert_eq!(HAND_NAMES[0], HAND);
        assert_eq!(Plot::Robot("sphere").name(), "plot_robot_sphere.svg");
        let f = DemoFolder::new("/d");
        assert_eq!(f.demo("sphere", DemoFile::Scene), Path::new("/d/demo_sphere_scene.json"));
        assert_eq!(f.file(CALIBRATION), Path::new("/d/calibration.csv"));
        assert_eq!(execution_beside(Path::new("/d/demo_s_program.json")), Path::new("/d/demo_s_execution.json"));
        assert_eq!(execution_beside(Path::new("program.json")), Path::new("program_execution.json"));
        assert_eq!(execution_beside(Path::new("/d/p")), Path::new("/d/p_execution.json"));
        assert_eq!(session_beside(Path::new("/d/demo_s_leap_program.json")), Path::new("/d/demo_s_leap_session.json"));
        assert_eq!(session_beside(Path::new("p.json")), Path::new("p_session.json"));
    }
}
