//! Batches (`waldo batch MANIFEST`, docs/commands.md): many recordings through
//! calibrate → track → plan, spread over every core with rayon.
//!
//! The manifest is a CSV file, one item a row:
//!
//! | column        | required | meaning                                                        |
//! |---------------|----------|----------------------------------------------------------------|
//! | `name`        | yes      | the item's name: its files are `NAME_hand.json`, `NAME_trajectory.csv`, `NAME_program.json` |
//! | `calibration` | yes      | the calibration recording (glove CSV with `pair`)              |
//! | `demo`        | yes      | the demonstration's glove recording                            |
//! | `scene`       | yes      | the virtual object (waldo-scene/1 JSON)                        |
//! | `rods`        | no       | a rod recording fitted with the pinches (`waldo calibrate --rods`) |
//! | `robot`       | no       | `dexter` (when empty), `explorer`, or a robot description file |
//!
//! Relative paths are taken from the manifest's folder. Every item runs with the
//! commands' defaults: `waldo calibrate REC [--rods SEP] --out NAME_hand.json`, then
//! `waldo track DEMO --scene SCENE --hand NAME_hand.json --out NAME_trajectory.csv`,
//! then `waldo plan NAME_trajectory.csv --scene SCENE --demo DEMO --hand NAME_hand.json
//! --robot ROBOT --out NAME_program.json`, and gives the same files. An item that
//! fails (a missing or broken file, a fit that cannot be done, a tracking step that
//! fails) gets its one-line error in its outcome; the others run on.

use std::collections::HashSet;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use rayon::prelude::*;
use serde_json::{json, Value};
use waldo_calib::{calibrate, CalibOptions};
use waldo_hand::{GloveRecording, GloveRow, HandProfile};
use waldo_io::FileError;
use waldo_plan::{plan, PlanOptions};
use waldo_scene::{Scene, Trajectory};
use waldo_track::run::track_rows;
use waldo_track::TrackModel;

use crate::{check_reach, demonstration, load_robot, plan_summary, track_options, TrackSettings};

/// The manifest's columns, required first.
pub const MANIFEST_COLUMNS: [&str; 6] = ["name", "calibration", "demo", "scene", "rods", "robot"];

/// One row of a manifest, its paths resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct BatchItem {
    pub name: String,
    /// The manifest line it came from.
    pub line: u64,
    pub calibration: PathBuf,
    pub demo: PathBuf,
    pub scene: PathBuf,
    pub rods: Option<PathBuf>,
    pub robot: String,
}

/// Read a manifest: every required column, names that are unique and usable in a file
/// name, no empty required field.
pub fn read_manifest(path: &Path) -> Result<Vec<BatchItem>, FileError> {
    let bytes = waldo_io::read_bytes(path)?;
    parse_manifest(&bytes, path)
}

/// [`read_manifest`] from bytes; `path` names them in errors and its folder is where
/// relative paths start.
pub fn parse_manifest(bytes: &[u8], path: &Path) -> Result<Vec<BatchItem>, FileError> {
    let problem = |p: waldo_io::CsvProblem| FileError::csv(path, p);
    let err = |line: u64, column: &str, msg: String| {
        FileError::csv(path, waldo_io::CsvProblem { line, column: column.into(), msg })
    };
    let mut csv = waldo_io::CsvRecords::new(bytes).map_err(problem)?;
    let mut col = [usize::MAX; 6];
    for (i, name) in csv.headers().iter().enumerate() {
        if let Some(k) = MANIFEST_COLUMNS.iter().position(|n| *n == name.trim()) {
            if col[k] != usize::MAX {
                return Err(problem(csv.header_problem(name, "the column appears twice in the header")));
            }
            col[k] = i;
        }
    }
    if let Some(k) = col[..4].iter().position(|c| *c == usize::MAX) {
        return Err(problem(csv.header_problem(MANIFEST_COLUMNS[k], "the column is missing from the header")));
    }
    let base = path.parent().unwrap_or(Path::new(""));
    let mut items = Vec::new();
    let mut names = HashSet::new();
    while let Some((line, rec)) = csv.next_record().map_err(problem)? {
        let field = |k: usize| rec.get(col[k]).map(str::trim).unwrap_or("");
        let mut required = [""; 4];
        for k in 0..4 {
            required[k] = field(k);
            if required[k].is_empty() {
                return Err(err(line, MANIFEST_COLUMNS[k], "the field is empty".into()));
            }
        }
        let name = required[0];
        if name.contains(['/', '\\']) || name.starts_with('.') || name.chars().any(char::is_control) {
            return Err(err(
                line,
                "name",
                format!("`{name}` cannot name files (no slash, no leading dot, no control character)"),
            ));
        }
        if !names.insert(name.to_string()) {
            return Err(err(line, "name", format!("`{name}` names an earlier item too; names must be unique")));
        }
        let at = |p: &str| base.join(p);
        let optional = |k: usize| if col[k] == usize::MAX { "" } else { field(k) };
        items.push(BatchItem {
            name: name.to_string(),
            line,
            calibration: at(required[1]),
            demo: at(required[2]),
            scene: at(required[3]),
            rods: Some(optional(4)).filter(|s| !s.is_empty()).map(at),
            robot: match optional(5) {
                "" => "dexter".to_string(),
                r if waldo_robot::RobotModel::builtin(r).is_some() => r.to_string(),
                r => at(r).display().to_string(),
            },
        });
    }
    Ok(items)
}

/// The files an item wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct ItemFiles {
    pub hand: PathBuf,
    pub trajectory: PathBuf,
    pub program: PathBuf,
}

impl ItemFiles {
    /// `DIR/NAME_hand.json`, `DIR/NAME_trajectory.csv`, `DIR/NAME_program.json`.
    pub fn new(dir: &Path, name: &str) -> Self {
        ItemFiles {
            hand: dir.join(format!("{name}_hand.json")),
            trajectory: dir.join(format!("{name}_trajectory.csv")),
            program: dir.join(format!("{name}_program.json")),
        }
    }
}

/// What an item that ran through gives.
#[derive(Debug, Clone)]
pub struct ItemSummary {
    pub files: ItemFiles,
    pub calibration_rms_mm: f64,
    pub calibration_converged: bool,
    pub calibration_iterations: usize,
    pub tracked_rows: usize,
    pub acquisitions: u64,
    pub releases: u64,
    pub slides: u64,
    /// `waldo plan --json`'s figures.
    pub plan: Value,
}

/// One item's outcome: its summary, or its one-line error.
#[derive(Debug, Clone)]
pub struct ItemOutcome {
    pub name: String,
    pub line: u64,
    pub result: Result<ItemSummary, String>,
}

impl ItemOutcome {
    /// `{"name", "line", "ok", "error", "calibration": {..}, "track": {..}, "plan": {..},
    /// "files": {..}}`; a failed item has `ok` false, its `error`, and nulls elsewhere.
    pub fn to_json(&self) -> Value {
        match &self.result {
            Ok(s) => json!({
                "name": self.name,
                "line": self.line,
                "ok": true,
                "error": null,
                "calibration": {"rms_mm": s.calibration_rms_mm, "converged": s.calibration_converged, "iterations": s.calibration_iterations},
                "track": {"rows": s.tracked_rows, "acquisitions": s.acquisitions, "releases": s.releases, "slides": s.slides},
                "plan": s.plan,
                "files": {
                    "hand": s.files.hand.display().to_string(),
                    "trajectory": s.files.trajectory.display().to_string(),
                    "program": s.files.program.display().to_string(),
                },
            }),
            Err(e) => json!({
                "name": self.name, "line": self.line, "ok": false, "error": e,
                "calibration": null, "track": null, "plan": null, "files": null,
            }),
        }
    }
}

/// A rod recording's rows (`--rods`): refused when no row has both a pair and a
/// separation.
pub fn rod_rows(path: &Path) -> Result<Vec<GloveRow>> {
    let rows = GloveRecording::read(path)?.rows;
    if !rows.iter().any(|r| r.separation_mm.is_some() && r.pair.is_some()) {
        bail!(
            "{}: --rods: no row has both a `pair` and a `separation_mm` (a rod recording names the finger and the rod's length in every row)",
            path.display()
        );
    }
    Ok(rows)
}

/// Run one item with the commands' defaults, writing its files into `dir`.
pub fn run_item(item: &BatchItem, dir: &Path) -> Result<ItemSummary> {
    let files = ItemFiles::new(dir, &item.name);
    let mut rows = GloveRecording::read(&item.calibration)?.rows;
    if let Some(rods) = &item.rods {
        rows.extend(rod_rows(rods)?);
    }
    let opts = CalibOptions { rods_scale: item.rods.is_some(), ..CalibOptions::default() };
    let fit = calibrate(&rows, &HandProfile::default(), &opts)
        .with_context(|| format!("calibrating from {}", item.calibration.display()))?;
    fit.profile.write(&files.hand)?;
    let profile = fit.profile;
    check_reach(&profile).with_context(|| files.hand.display().to_string())?;
    let scene = Scene::read(&item.scene)?;
    let demo = GloveRecording::read(&item.demo)?;
    let model = TrackModel::new(scene.clone(), profile, track_options(&TrackSettings::default())?);
    let run = track_rows(&model, &demo.rows).with_context(|| item.demo.display().to_string())?;
    run.trajectory.write(&files.trajectory)?;
    let robot = load_robot(&item.robot)?;
    let Some(first) = demo.rows.first() else { bail!("{}: the recording has no rows", item.demo.display()) };
    // The plan starts from the trajectory as written, as `waldo plan` would read it (the
    // file's quaternions are normalised again on reading).
    let trajectory = Trajectory::read(&files.trajectory)?;
    let d = demonstration(&trajectory, &scene, &profile, &first.record)
        .with_context(|| files.trajectory.display().to_string())?;
    let p = plan(&d, &robot, &PlanOptions::default())?;
    p.program.write(&files.program, &robot)?;
    let r = &fit.report;
    Ok(ItemSummary {
        calibration_rms_mm: r.rms_mm,
        calibration_converged: r.converged,
        calibration_iterations: r.iterations,
        tracked_rows: run.trajectory.rows.len(),
        acquisitions: run.stats.acquisitions,
        releases: run.stats.releases,
        slides: run.stats.slides,
        plan: plan_summary(&p),
        files,
    })
}

/// The batch could not start (its folder, its threads).
#[derive(Debug, thiserror::Error)]
pub enum BatchError {
    #[error(transparent)]
    Dir(#[from] FileError),
    #[error("starting {jobs} worker threads: {source}")]
    Threads {
        jobs: usize,
        #[source]
        source: rayon::ThreadPoolBuildError,
    },
}

/// Run every item on `jobs` threads (`None` or 0: one per core), writing into `dir`
/// (created when missing). Outcomes come back in the items' order; `on_done` is called
/// as each item ends, from the thread it ran on.
pub fn run_batch(
    items: &[BatchItem],
    dir: &Path,
    jobs: Option<usize>,
    on_done: &(dyn Fn(&ItemOutcome) + Sync),
) -> Result<Vec<ItemOutcome>, BatchError> {
    std::fs::create_dir_all(dir).map_err(|e| FileError::io(dir, e))?;
    let jobs = jobs.unwrap_or(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|source| BatchError::Threads { jobs, source })?;
    Ok(pool.install(|| {
        items
            .par_iter()
            .map(|item| {
                let result = match catch_unwind(AssertUnwindSafe(|| run_item(item, dir))) {
                    Ok(Ok(s)) => Ok(s),
                    Ok(Err(e)) => Err(waldo_io::one_line(e.as_ref())),
                    Err(_) => Err(format!("{}: an internal error stopped this item", item.name)),
                };
                let outcome = ItemOutcome { name: item.name.clone(), line: item.line, result };
                on_done(&outcome);
                outcome
            })
            .collect()
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_manifest_resolves_paths_from_its_folder_and_keeps_defaults() {
        let text = "name,calibration,demo,scene,rods,robot\na,c.csv,d.csv,s.json,,\nb,/abs/c.csv,d.csv,s.json,r.csv,explorer\n";
        let items = parse_manifest(text.as_bytes(), Path::new("/data/m.csv")).unwrap();
        assert_eq!(items.len(), 2);
        assert_eq!(items[0].calibration, PathBuf::from("/data/c.csv"));
        assert_eq!(items[0].rods, None);
        assert_eq!(items[0].robot, "dexter");
        assert_eq!(items[0].line, 2);
        assert_eq!(items[1].calibration, PathBuf::from("/abs/c.csv"));
        assert_eq!(items[1].rods, Some(PathBuf::from("/data/r.csv")));
        assert_eq!(items[1].robot, "explorer");
    }

    #[test]
    fn a_bad_manifest_names_its_line_and_column() {
        let e = |text: &str| parse_manifest(text.as_bytes(), Path::new("m.csv")).unwrap_err().to_string();
        let m = e("name,calibration,demo\na,c,d\n");
        assert!(m.contains("m.csv") && m.contains("scene") && m.contains("missing"), "{m}");
        let m = e("name,calibration,demo,scene\na,c,,s\n");
        assert!(m.contains("line 2") && m.contains("demo") && m.contains("empty"), "{m}");
        let m = e("name,calibration,demo,scene\na,c,d,s\na,c,d,s\n");
        assert!(m.contains("line 3") && m.contains("unique"), "{m}");
        let m = e("name,calibration,demo,scene\n../x,c,d,s\n");
        assert!(m.contains("line 2") && m.contains("name"), "{m}");
    }

    #[test]
    fn a_failing_item_is_reported_and_the_others_run() {
        let dir = tempfile::tempdir().unwrap();
        let set = dir.path().join("set");
        let opts = waldo_glove::set::WearerKind::Ideal.options(3);
        waldo_glove::set::write_set(&set, &opts).unwrap();
        let demo = std::fs::read_dir(&set)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .find(|n| n.ends_with("_scene.json"))
            .unwrap()
            .trim_end_matches("_scene.json")
            .to_string();
        let manifest = dir.path().join("m.csv");
        std::fs::write(
            &manifest,
            format!(
                "name,calibration,demo,scene\ngood,set/calibration.csv,set/{demo}.csv,set/{demo}_scene.json\nbad,set/none.csv,set/{demo}.csv,set/{demo}_scene.json\n"
            ),
        )
        .unwrap();
        let items = read_manifest(&manifest).unwrap();
        let out = dir.path().join("out");
        let seen = std::sync::atomic::AtomicUsize::new(0);
        let outcomes = run_batch(&items, &out, Some(2), &|_| {
            seen.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        })
        .unwrap();
        assert_eq!(seen.into_inner(), 2);
        assert_eq!(outcomes[0].name, "good");
        let s = outcomes[0].result.as_ref().unwrap();
        assert!(s.files.program.exists() && s.tracked_rows > 0);
        let e = outcomes[1].result.as_ref().unwrap_err();
        assert!(e.contains("none.csv") && !e.contains('\n'), "{e}");
        assert_eq!(outcomes[1].to_json()["ok"], false);
    }
}
