//! `waldo` for Python: the library on numpy arrays (docs/python.md).
//!
//! Thin by design, as the command line is: every function converts its arrays, calls
//! the library function the matching `waldo` command calls, and converts back. Long
//! work runs with the GIL released. A failure raises [`WaldoError`] carrying the
//! command's one-line message (without its `error: ` prefix); a malformed array raises
//! `ValueError`.

use std::borrow::Cow;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Point3, Translation3};
use numpy::ndarray::{Array1, Array2, ArrayD, IxDyn};
use numpy::{IntoPyArray, PyArrayDyn, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use waldo_hand::{
    forward_kinematics, joints_from_sensors, Finger, FingerJoints, GloveRecord, GloveRecording, GloveRow, HandData,
    HandJoints, HandModel, HandProfile, ThumbJoints, MAX_RAW_SENSOR, SENSOR_COUNT, SENSOR_NAMES,
};
use waldo_scene::{Scene, Trajectory, TrajectoryRow};

pyo3::create_exception!(
    waldo,
    WaldoError,
    PyException,
    "A failure of waldo, with the one-line message the command line prints (without `error: `)."
);

/// Joint angles per record: the thumb's tr, abd, mctwist, mpj, ij, then abd, mpj,
/// pij, dij of the index, middle, ring and pinky.
const JOINT_COUNT: usize = 21;

/// Above this many records, kinematics runs with the GIL released (below it the
/// release costs more than it gives).
const RELEASE_GIL_RECORDS: usize = 256;

/// An error chain as the command line's one line, as a [`WaldoError`].
fn fail(e: &(dyn std::error::Error + 'static)) -> PyErr {
    WaldoError::new_err(waldo_io::one_line(e))
}

fn fail_msg(msg: impl Into<String>) -> PyErr {
    WaldoError::new_err(msg.into())
}

fn value_error(msg: impl Into<String>) -> PyErr {
    PyValueError::new_err(msg.into())
}

/// A JSON document as Python objects (through `json.loads`, which reads every number
/// serde_json wrote back to the same float).
fn json_to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(v).map_err(|e| fail(&e))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// A hand profile: one person's calibrated parameters (waldo-hand/1 JSON, docs/formats.md).
#[pyclass(name = "HandProfile", module = "waldo", eq, frozen)]
#[derive(Clone)]
struct Profile {
    inner: HandProfile,
    /// Built once (its reach minima take a search), used by every kinematics call.
    model: HandModel,
}

impl PartialEq for Profile {
    fn eq(&self, other: &Self) -> bool {
        self.inner == other.inner
    }
}

impl Profile {
    fn of(inner: HandProfile) -> Self {
        Profile { inner, model: HandModel::new(inner) }
    }
}

/// The model of the default profile, for calls given none.
fn default_model() -> &'static HandModel {
    static MODEL: std::sync::OnceLock<HandModel> = std::sync::OnceLock::new();
    MODEL.get_or_init(|| HandModel::new(HandProfile::default()))
}

fn model_of<'a>(p: Option<&'a Bound<'_, Profile>>) -> &'a HandModel {
    match p {
        Some(p) => &p.get().model,
        None => default_model(),
    }
}

#[pymethods]
impl Profile {
    /// The default profile (the starting point of calibration).
    #[new]
    fn new() -> Self {
        Profile::of(HandProfile::default())
    }

    /// Read a profile file (`waldo hand show` reads the same).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        HandProfile::read(&path).map(Profile::of).map_err(|e| fail(&e))
    }

    /// A profile from its JSON text.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        HandProfile::from_json_str(text).map(Profile::of).map_err(|e| fail(&e))
    }

    /// Write the profile file atomically (the bytes `waldo calibrate --out` writes).
    fn save(&self, path: PathBuf) -> PyResult<()> {
        self.inner.write(&path).map_err(|e| fail(&e))
    }

    /// The complete, normalised profile as JSON text (`waldo hand show --json`).
    fn to_json(&self) -> String {
        self.inner.to_json_string()
    }

    /// One parameter by its name in the report, e.g. `index.L1`, `thumb.gain.tr`.
    fn param(&self, name: &str) -> PyResult<f64> {
        waldo_calib::parse_param(name).map(|id| self.inner.param(id)).map_err(|e| fail(&e))
    }

    fn __repr__(&self) -> String {
        let d = HandProfile::default();
        let moved = waldo_hand::ParamId::all().filter(|&id| self.inner.param(id) != d.param(id)).count();
        format!("HandProfile({moved} parameters away from the defaults)")
    }
}

fn profile_of(p: Option<&Bound<'_, Profile>>) -> HandProfile {
    p.map_or_else(HandProfile::default, |p| p.get().inner)
}

/// The records of an (N, 22) array (or one (22,) record), as a flat slice read in
/// place when C-contiguous; every value finite and within ±MAX_RAW_SENSOR, as a glove
/// file's are.
fn records<'a>(a: &'a PyReadonlyArrayDyn<'_, f64>) -> PyResult<(Cow<'a, [f64]>, bool)> {
    let shape = a.shape();
    let single = match shape {
        [n] if *n == SENSOR_COUNT => true,
        [_, n] if *n == SENSOR_COUNT => false,
        _ => {
            return Err(value_error(format!(
                "sensors: expected an (N, {SENSOR_COUNT}) array of raw sensor values (or one record of {SENSOR_COUNT}), got shape {shape:?}"
            )))
        }
    };
    // In place only in row-major order (`as_slice` also takes a Fortran-order array).
    let flat: Cow<'a, [f64]> = match a.as_slice() {
        Ok(s) if a.is_c_contiguous() => Cow::Borrowed(s),
        _ => Cow::Owned(a.as_array().iter().copied().collect()),
    };
    if let Some(i) = flat.iter().position(|v| !(v.abs() <= MAX_RAW_SENSOR)) {
        return Err(value_error(format!(
            "sensors: row {}, column {} ({}): {} is not a finite sensor value within ±{MAX_RAW_SENSOR:e}",
            i / SENSOR_COUNT + 1,
            i % SENSOR_COUNT + 1,
            SENSOR_NAMES[i % SENSOR_COUNT],
            flat[i]
        )));
    }
    Ok((flat, single))
}

fn record(chunk: &[f64]) -> GloveRecord {
    let mut r = [0.0; SENSOR_COUNT];
    r.copy_from_slice(chunk);
    GloveRecord(r)
}

/// Run `f` without the GIL when the work is large enough to be worth it.
fn maybe_without_gil<T: Send>(py: Python<'_>, big: bool, f: impl FnOnce() -> T + Send) -> T {
    if big {
        py.allow_threads(f)
    } else {
        f()
    }
}

fn tips_of(model: &HandModel, flat: &[f64]) -> Result<Vec<f64>, String> {
    let mut data = HandData::new();
    let mut out = Vec::with_capacity(flat.len() / SENSOR_COUNT * 15);
    for (k, chunk) in flat.chunks_exact(SENSOR_COUNT).enumerate() {
        match waldo_pipeline::finite_tips(model, &mut data, &record(chunk)) {
            Ok(t) => {
                for p in t {
                    out.extend_from_slice(&[p.x, p.y, p.z]);
                }
            }
            Err(f) => {
                return Err(format!(
                    "row {}: the {f} fingertip is not a finite point under the profile (its lengths or gains overflow the computation)",
                    k + 1
                ))
            }
        }
    }
    Ok(out)
}

/// Fingertip points (mm, base frame), thumb first: (N, 5, 3) for (N, 22) sensors, (5, 3)
/// for one record (`waldo tips`).
#[pyfunction]
#[pyo3(signature = (sensors, profile=None))]
fn tips<'py>(
    py: Python<'py>,
    sensors: PyReadonlyArrayDyn<'py, f64>,
    profile: Option<&Bound<'py, Profile>>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let (flat, single) = records(&sensors)?;
    let model = model_of(profile);
    let n = flat.len() / SENSOR_COUNT;
    let out = maybe_without_gil(py, n >= RELEASE_GIL_RECORDS, || tips_of(model, &flat)).map_err(fail_msg)?;
    let shape: &[usize] = if single { &[5, 3] } else { &[n, 5, 3] };
    Ok(ArrayD::from_shape_vec(IxDyn(shape), out).expect("15 values per record").into_pyarray(py))
}

fn joints_array(j: &HandJoints, out: &mut Vec<f64>) {
    out.extend_from_slice(&j.thumb.to_array());
    for f in &j.fingers {
        out.extend_from_slice(&f.to_array());
    }
}

/// Joint angles (rad) of the sensor model: (N, 21) for (N, 22) sensors, (21,) for one
/// record. Columns: thumb tr, abd, mctwist, mpj, ij; then abd, mpj, pij, dij of the
/// index, middle, ring and pinky (docs/hand.md).
#[pyfunction]
#[pyo3(signature = (sensors, profile=None))]
fn joints<'py>(
    py: Python<'py>,
    sensors: PyReadonlyArrayDyn<'py, f64>,
    profile: Option<&Bound<'py, Profile>>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let (flat, single) = records(&sensors)?;
    let p = profile_of(profile);
    let n = flat.len() / SENSOR_COUNT;
    let out = maybe_without_gil(py, n >= RELEASE_GIL_RECORDS, || {
        let mut out = Vec::with_capacity(n * JOINT_COUNT);
        for chunk in flat.chunks_exact(SENSOR_COUNT) {
            joints_array(&joints_from_sensors(&p, &record(chunk)), &mut out);
        }
        out
    });
    if let Some(i) = out.iter().position(|v| !v.is_finite()) {
        return Err(fail_msg(format!(
            "row {}: a joint angle is not finite under the profile (its gains overflow the computation)",
            i / JOINT_COUNT + 1
        )));
    }
    let shape: &[usize] = if single { &[JOINT_COUNT] } else { &[n, JOINT_COUNT] };
    Ok(ArrayD::from_shape_vec(IxDyn(shape), out).expect("21 values per record").into_pyarray(py))
}

/// Fingertip points (mm) of joint angles: (N, 5, 3) for (N, 21) joints (the columns of
/// `joints`), (5, 3) for one posture. `forward_kinematics(joints(s))` equals `tips(s)`.
#[pyfunction]
#[pyo3(signature = (joints, profile=None))]
#[pyo3(name = "forward_kinematics")]
fn forward_kinematics_tips<'py>(
    py: Python<'py>,
    joints: PyReadonlyArrayDyn<'py, f64>,
    profile: Option<&Bound<'py, Profile>>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let shape = joints.shape().to_vec();
    let single = match shape[..] {
        [n] if n == JOINT_COUNT => true,
        [_, n] if n == JOINT_COUNT => false,
        _ => return Err(value_error(format!("joints: expected an (N, {JOINT_COUNT}) array, got shape {shape:?}"))),
    };
    let flat: Vec<f64> = joints.as_array().iter().copied().collect();
    if flat.iter().any(|v| !v.is_finite()) {
        return Err(value_error("joints: every angle must be a finite number"));
    }
    let model = model_of(profile);
    let n = flat.len() / JOINT_COUNT;
    let out = maybe_without_gil(py, n >= RELEASE_GIL_RECORDS, || {
        let mut data = HandData::new();
        let mut out = Vec::with_capacity(n * 15);
        for c in flat.chunks_exact(JOINT_COUNT) {
            let f = |k: usize| FingerJoints::from_array([c[k], c[k + 1], c[k + 2], c[k + 3]]);
            let j = HandJoints {
                thumb: ThumbJoints::from_array([c[0], c[1], c[2], c[3], c[4]]),
                fingers: [f(5), f(9), f(13), f(17)],
            };
            forward_kinematics(model, &mut data, &j);
            for p in data.tips() {
                out.extend_from_slice(&[p.x, p.y, p.z]);
            }
        }
        out
    });
    if out.iter().any(|v| !v.is_finite()) {
        return Err(fail_msg("a fingertip is not a finite point under the profile"));
    }
    let shape: &[usize] = if single { &[5, 3] } else { &[n, 5, 3] };
    Ok(ArrayD::from_shape_vec(IxDyn(shape), out).expect("15 values per posture").into_pyarray(py))
}

/// A glove recording (glove CSV, docs/formats.md) as arrays: `sensors` (N, 22), `t`
/// (N,) or None when a row has no time, `pair` and `separation_mm` (lists, None where
/// empty) and `line` (each row's line in the file). Every key is a keyword of
/// `calibrate` and `track`: `waldo.calibrate(**waldo.read_recording(path))`.
#[pyfunction]
fn read_recording<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let rec = py.allow_threads(|| GloveRecording::read(&path)).map_err(|e| fail(&e))?;
    let n = rec.rows.len();
    let mut sensors = Vec::with_capacity(n * SENSOR_COUNT);
    for r in &rec.rows {
        sensors.extend_from_slice(&r.record.0);
    }
    let d = PyDict::new(py);
    d.set_item("sensors", Array2::from_shape_vec((n, SENSOR_COUNT), sensors).expect("22 per row").into_pyarray(py))?;
    let t: Option<Vec<f64>> = rec.rows.iter().map(|r| r.t).collect();
    d.set_item("t", t.map(|t| t.into_pyarray(py)))?;
    d.set_item("pair", rec.rows.iter().map(|r| r.pair.map(|f| f.name())).collect::<Vec<_>>())?;
    d.set_item("separation_mm", rec.rows.iter().map(|r| r.separation_mm).collect::<Vec<_>>())?;
    d.set_item("line", rec.rows.iter().map(|r| r.line).collect::<Vec<_>>().into_pyarray(py))?;
    Ok(d)
}

/// Glove rows from arrays: row k is on line `line[k]` (default k + 2, a glove CSV's
/// line under its header).
fn glove_rows(
    sensors: &PyReadonlyArrayDyn<'_, f64>,
    t: Option<PyReadonlyArray1<'_, f64>>,
    pair: Option<Vec<Option<String>>>,
    separation_mm: Option<Vec<Option<f64>>>,
    line: Option<Vec<u64>>,
) -> PyResult<Vec<GloveRow>> {
    let (flat, single) = records(sensors)?;
    if single {
        return Err(value_error(format!("sensors: expected an (N, {SENSOR_COUNT}) array of records")));
    }
    let n = flat.len() / SENSOR_COUNT;
    let length = |what: &str, len: usize| {
        if len == n {
            Ok(())
        } else {
            Err(value_error(format!("{what}: {len} values for {n} records")))
        }
    };
    let t: Option<Vec<f64>> = t.map(|t| t.as_array().to_vec());
    if let Some(t) = &t {
        length("t", t.len())?;
        if let Some(k) = t.iter().position(|v| !(v.abs() <= waldo_io::MAX_TIME_S)) {
            return Err(value_error(format!(
                "t: row {}: {} is not a finite time within ±{:e} s",
                k + 1,
                t[k],
                waldo_io::MAX_TIME_S
            )));
        }
    }
    let pairs: Vec<Option<Finger>> = match pair {
        None => vec![None; n],
        Some(p) => {
            length("pair", p.len())?;
            p.iter()
                .enumerate()
                .map(|(k, s)| match s.as_deref().map(str::trim) {
                    None | Some("") => Ok(None),
                    Some(s) => {
                        s.parse().map(Some).map_err(|e: String| value_error(format!("pair: row {}: {e}", k + 1)))
                    }
                })
                .collect::<PyResult<_>>()?
        }
    };
    let separation = match separation_mm {
        None => vec![None; n],
        Some(s) => {
            length("separation_mm", s.len())?;
            if let Some(k) =
                s.iter().position(|v| v.is_some_and(|v| !(0.0..=waldo_hand::MAX_SEPARATION_MM).contains(&v)))
            {
                return Err(value_error(format!(
                    "separation_mm: row {}: not a separation from 0 to {:e} mm",
                    k + 1,
                    waldo_hand::MAX_SEPARATION_MM
                )));
            }
            s
        }
    };
    if let Some(l) = &line {
        length("line", l.len())?;
    }
    Ok(flat
        .chunks_exact(SENSOR_COUNT)
        .enumerate()
        .map(|(k, c)| GloveRow {
            t: t.as_ref().map(|t| t[k]),
            pair: pairs[k],
            separation_mm: separation[k],
            record: record(c),
            line: line.as_ref().map_or(k as u64 + 2, |l| l[k]),
        })
        .collect())
}

/// Fit a hand profile to calibration rows (`waldo calibrate`, Sec. 4.2): rows whose
/// `pair` names index, middle or ring are pinches, rows that also carry
/// `separation_mm` are rods. Returns the fitted profile and the report (the document
/// of `waldo calibrate --json`, without `out`). A fit that stops at the iteration limit
/// still returns its profile, with `converged` false. `coupling` also fits the glove's
/// abduction–flexion coupling (`waldo calibrate --coupling`); the report then carries
/// `coupling`.
#[pyfunction]
#[pyo3(signature = (sensors, pair, separation_mm=None, t=None, line=None, initial=None, well=None, method="full", pairs=None, fix=vec![], free=vec![], max_iterations=200, rods_scale=false, coupling=false))]
#[allow(clippy::too_many_arguments)]
fn calibrate<'py>(
    py: Python<'py>,
    sensors: PyReadonlyArrayDyn<'py, f64>,
    pair: Vec<Option<String>>,
    separation_mm: Option<Vec<Option<f64>>>,
    t: Option<PyReadonlyArray1<'py, f64>>,
    line: Option<Vec<u64>>,
    initial: Option<&Bound<'py, Profile>>,
    well: Option<&Bound<'py, Profile>>,
    method: &str,
    pairs: Option<Vec<String>>,
    fix: Vec<String>,
    free: Vec<String>,
    max_iterations: usize,
    rods_scale: bool,
    coupling: bool,
) -> PyResult<(Profile, Bound<'py, PyAny>)> {
    let rows = glove_rows(&sensors, t, Some(pair), separation_mm, line)?;
    let method: waldo_calib::Method = method.parse().map_err(|e: String| fail_msg(format!("method: {e}")))?;
    let params = |names: &[String], what: &str| -> PyResult<Vec<_>> {
        names.iter().map(|n| waldo_calib::parse_param(n).map_err(|e| fail_msg(format!("{what}: {e}")))).collect()
    };
    let pairs = pairs
        .map(|p| p.iter().map(|s| s.parse::<Finger>().map_err(|e| fail_msg(format!("pairs: {e}")))).collect())
        .transpose()?;
    let opts = waldo_calib::CalibOptions {
        method,
        pairs,
        fix: params(&fix, "fix")?,
        free: params(&free, "free")?,
        well: well.map(|w| w.get().inner),
        max_iterations,
        rods_scale,
        ..waldo_calib::CalibOptions::default()
    };
    let initial = profile_of(initial);
    if coupling {
        let copts = waldo_calib::CouplingOptions::default();
        let (fit, c) = py
            .allow_threads(|| waldo_calib::calibrate_coupled(&rows, &initial, &opts, &copts))
            .map_err(|e| fail(&e))?;
        let v = waldo_calib::report_json(&fit.report, Some(&c));
        return Ok((Profile::of(fit.profile), json_to_py(py, &v)?));
    }
    let fit = py.allow_threads(|| waldo_calib::calibrate(&rows, &initial, &opts)).map_err(|e| fail(&e))?;
    Ok((Profile::of(fit.profile), json_to_py(py, &fit.report.to_json())?))
}

fn trajectory_dict<'py>(py: Python<'py>, traj: &Trajectory) -> PyResult<Bound<'py, PyDict>> {
    let n = traj.rows.len();
    let (mut t, mut pos, mut quat, mut contacts) =
        (Vec::with_capacity(n), Vec::with_capacity(3 * n), Vec::with_capacity(4 * n), Vec::with_capacity(5 * n));
    for r in &traj.rows {
        t.push(r.t);
        let p = r.pose.translation.vector;
        pos.extend_from_slice(&[p.x, p.y, p.z]);
        let q = r.pose.rotation.quaternion();
        quat.extend_from_slice(&[q.w, q.i, q.j, q.k]);
        contacts.extend_from_slice(&r.contacts);
    }
    let d = PyDict::new(py);
    d.set_item("t", Array1::from(t).into_pyarray(py))?;
    d.set_item("position", Array2::from_shape_vec((n, 3), pos).expect("3 per row").into_pyarray(py))?;
    d.set_item("quaternion", Array2::from_shape_vec((n, 4), quat).expect("4 per row").into_pyarray(py))?;
    d.set_item("contacts", Array2::from_shape_vec((n, 5), contacts).expect("5 per row").into_pyarray(py))?;
    Ok(d)
}

/// A trajectory CSV (docs/formats.md) as arrays: `t` (N,), `position` (N, 3) mm,
/// `quaternion` (N, 4) as w, x, y, z, `contacts` (N, 5) bool, thumb first.
#[pyfunction]
fn read_trajectory<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let traj = py.allow_threads(|| Trajectory::read(&path)).map_err(|e| fail(&e))?;
    trajectory_dict(py, &traj)
}

/// Track a recording against a scene (`waldo track`, Ch. 6): the object trajectory as
/// arrays (those of `read_trajectory`) and the contact events.
#[pyfunction]
#[pyo3(signature = (sensors, scene, profile=None, t=None, line=None, pair=None, separation_mm=None, filter="zero-lag", filter_ms=None, roll_passes=None, initial_offsets="compensate", start_ms=None))]
#[allow(clippy::too_many_arguments)]
fn track<'py>(
    py: Python<'py>,
    sensors: PyReadonlyArrayDyn<'py, f64>,
    scene: PathBuf,
    profile: Option<&Bound<'py, Profile>>,
    t: Option<PyReadonlyArray1<'py, f64>>,
    line: Option<Vec<u64>>,
    pair: Option<Vec<Option<String>>>,
    separation_mm: Option<Vec<Option<f64>>>,
    filter: &str,
    filter_ms: Option<f64>,
    roll_passes: Option<usize>,
    initial_offsets: &str,
    start_ms: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let defaults = waldo_pipeline::TrackSettings::default();
    let settings = waldo_pipeline::TrackSettings {
        filter: waldo_pipeline::FilterKind::parse(filter).ok_or_else(|| {
            fail_msg(format!("filter: no filter `{filter}` (one of {})", waldo_pipeline::FilterKind::NAMES.join(", ")))
        })?,
        filter_ms,
        roll_passes: roll_passes.unwrap_or(defaults.roll_passes),
        compensate_offsets: match initial_offsets {
            "compensate" => true,
            "keep" => false,
            other => return Err(fail_msg(format!("initial_offsets: `{other}` is neither compensate nor keep"))),
        },
        start_ms: start_ms.unwrap_or(defaults.start_ms),
    };
    let options = waldo_pipeline::track_options(&settings).map_err(|e| fail(&e))?;
    let profile = profile_of(profile);
    waldo_pipeline::check_reach(&profile).map_err(|e| fail(&e))?;
    let rows = glove_rows(&sensors, t, pair, separation_mm, line)?;
    let run = py
        .allow_threads(|| -> Result<_, Box<dyn std::error::Error + Send + Sync>> {
            let scene = Scene::read(&scene)?;
            let model = waldo_track::TrackModel::new(scene, profile, options);
            Ok(waldo_track::run::track_rows(&model, &rows)?)
        })
        .map_err(|e| fail(e.as_ref()))?;
    let d = trajectory_dict(py, &run.trajectory)?;
    d.set_item("acquisitions", run.stats.acquisitions)?;
    d.set_item("releases", run.stats.releases)?;
    d.set_item("slides", run.stats.slides)?;
    d.set_item("us_per_step", run.us_per_step)?;
    Ok(d)
}

/// A trajectory from `read_trajectory`'s arrays; each quaternion normalised as the
/// file reader does.
fn trajectory_of(d: &Bound<'_, PyAny>) -> PyResult<Trajectory> {
    let t: PyReadonlyArray1<f64> = d.get_item("t")?.extract()?;
    let pos: PyReadonlyArray2<f64> = d.get_item("position")?.extract()?;
    let quat: PyReadonlyArray2<f64> = d.get_item("quaternion")?.extract()?;
    let contacts: PyReadonlyArray2<bool> = d.get_item("contacts")?.extract()?;
    let (t, pos, quat, contacts) = (t.as_array(), pos.as_array(), quat.as_array(), contacts.as_array());
    let n = t.len();
    if pos.shape() != [n, 3] || quat.shape() != [n, 4] || contacts.shape() != [n, 5] {
        return Err(value_error(format!(
            "trajectory: expected t (N,), position (N, 3), quaternion (N, 4), contacts (N, 5) with N = {n}"
        )));
    }
    let mut rows = Vec::with_capacity(n);
    for k in 0..n {
        let p = [pos[[k, 0]], pos[[k, 1]], pos[[k, 2]]];
        let q = [quat[[k, 0]], quat[[k, 1]], quat[[k, 2]], quat[[k, 3]]];
        if !(t[k].is_finite() && p.iter().chain(&q).all(|v| v.is_finite())) {
            return Err(value_error(format!("trajectory: row {}: not a finite number", k + 1)));
        }
        if p.iter().any(|v| v.abs() > waldo_scene::MAX_POSITION_MM) {
            return Err(value_error(format!(
                "trajectory: row {}: a coordinate beyond ±{:e} mm",
                k + 1,
                waldo_scene::MAX_POSITION_MM
            )));
        }
        let rotation = waldo_scene::unit_quaternion(q)
            .map_err(|_| value_error(format!("trajectory: row {}: the quaternion (w, x, y, z) is zero", k + 1)))?;
        rows.push(TrajectoryRow {
            t: t[k],
            pose: Isometry3::from_parts(Translation3::new(p[0], p[1], p[2]), rotation),
            contacts: [0, 1, 2, 3, 4].map(|f| contacts[[k, f]]),
        });
    }
    Ok(Trajectory { rows })
}

/// A demonstration into a robot program (`waldo plan`, Ch. 7): `trajectory` as
/// `track` or `read_trajectory` give it, the grasp taken from the first record of
/// `sensors` (the demonstration's recording). Returns the program file's text and the
/// figures of `waldo plan --json`.
#[pyfunction]
#[pyo3(signature = (trajectory, scene, sensors, profile=None, robot="dexter", priority=(1.0, 1.0, 1.0), squeeze_mm=2.0))]
#[allow(clippy::too_many_arguments)]
fn plan<'py>(
    py: Python<'py>,
    trajectory: &Bound<'py, PyAny>,
    scene: PathBuf,
    sensors: PyReadonlyArrayDyn<'py, f64>,
    profile: Option<&Bound<'py, Profile>>,
    robot: &str,
    priority: (f64, f64, f64),
    squeeze_mm: f64,
) -> PyResult<(String, Bound<'py, PyAny>)> {
    let traj = trajectory_of(trajectory)?;
    let (flat, _) = records(&sensors)?;
    let first = flat.get(..SENSOR_COUNT).map(record).ok_or_else(|| fail_msg("the recording has no rows"))?;
    let profile = profile_of(profile);
    let robot_spec = robot.to_string();
    let opts = waldo_pipeline::plan_options(
        waldo_plan::Priority { x: priority.0, y: priority.1, rot: priority.2 },
        squeeze_mm,
    )
    .map_err(|e| fail(&e))?;
    let (text, summary) = py
        .allow_threads(|| -> Result<_, Box<dyn std::error::Error + Send + Sync>> {
            let robot = waldo_pipeline::load_robot(&robot_spec)?;
            let scene = Scene::read(&scene)?;
            let d = waldo_pipeline::demonstration(&traj, &scene, &profile, &first)?;
            let p = waldo_plan::plan(&d, &robot, &opts)?;
            Ok((p.program.to_json_string(&robot, "the program")?, waldo_pipeline::plan_summary(&p)))
        })
        .map_err(|e| fail(e.as_ref()))?;
    Ok((text, json_to_py(py, &summary)?))
}

/// Run a program (its JSON text, from `plan`) in simulation (`waldo execute`). Returns
/// the execution file's text and the figures of `waldo execute --json`, without `out`.
#[pyfunction]
#[pyo3(signature = (program, robot="dexter"))]
fn execute<'py>(py: Python<'py>, program: &str, robot: &str) -> PyResult<(String, Bound<'py, PyAny>)> {
    let (text, summary) = py
        .allow_threads(|| -> Result<_, Box<dyn std::error::Error + Send + Sync>> {
            let robot = waldo_pipeline::load_robot(robot)?;
            let prog = waldo_plan::Program::from_json_str(program, Path::new("the program"), &robot)?;
            let record = waldo_plan::run_program(&prog, &robot)?;
            Ok((record.to_json_string(), waldo_pipeline::execution_summary(&record)))
        })
        .map_err(|e| fail(e.as_ref()))?;
    Ok((text, json_to_py(py, &summary)?))
}

/// Human keypoints onto a URDF robot hand with a dex-retargeting config (`waldo
/// retarget`). Keeps its state from call to call (each frame's solve starts from the
/// last, the low-pass filter runs on), as a stream of frames needs.
#[pyclass(name = "Retargeter", module = "waldo")]
struct PyRetargeter {
    inner: waldo_retarget::Retargeter,
    frames: u64,
}

/// MediaPipe keypoints (metres, wrist frame) as frames in mm.
fn human_frames(
    keypoints: &PyReadonlyArrayDyn<'_, f64>,
    t: Option<Vec<f64>>,
    first_frame: u64,
) -> PyResult<(Vec<waldo_retarget::HumanFrame>, bool)> {
    let shape = keypoints.shape().to_vec();
    let single = match shape[..] {
        [21, 3] => true,
        [_, 21, 3] => false,
        _ => return Err(value_error(format!("keypoints: expected an (N, 21, 3) array (metres), got shape {shape:?}"))),
    };
    let flat: Cow<[f64]> = match keypoints.as_slice() {
        Ok(s) if keypoints.is_c_contiguous() => Cow::Borrowed(s),
        _ => Cow::Owned(keypoints.as_array().iter().copied().collect()),
    };
    let n = flat.len() / 63;
    if let Some(t) = &t {
        if t.len() != n || t.iter().any(|v| !v.is_finite()) {
            return Err(value_error(format!("t: expected {n} finite times")));
        }
    }
    let max = waldo_keypoints::read::MAX_COORDINATE_M;
    if let Some(i) = flat.iter().position(|v| !(v.abs() <= max)) {
        return Err(value_error(format!(
            "keypoints: frame {}, point {}: {} is not a finite coordinate within ±{max:e} m",
            i / 63 + 1,
            i % 63 / 3,
            flat[i]
        )));
    }
    let frames = flat
        .chunks_exact(63)
        .enumerate()
        .map(|(k, c)| {
            let frame = first_frame + k as u64;
            let mut points = [Point3::origin(); 21];
            for (j, p) in points.iter_mut().enumerate() {
                // The same product as the landmark CSV reader's (metres → mm).
                *p = Point3::new(c[3 * j], c[3 * j + 1], c[3 * j + 2]) * 1000.0;
            }
            let t = t.as_ref().map_or(frame as f64 / waldo_retarget::human::DEFAULT_FPS, |t| t[k]);
            waldo_retarget::HumanFrame { frame, t, points }
        })
        .collect();
    Ok((frames, single))
}

#[pymethods]
impl PyRetargeter {
    /// Read a dex-retargeting config and its URDF (`urdf_dir`: the folder the config's
    /// `urdf_path` is relative to; default the config's folder).
    #[new]
    #[pyo3(signature = (config, urdf_dir=None))]
    fn new(config: PathBuf, urdf_dir: Option<PathBuf>) -> PyResult<Self> {
        let mut warnings = Vec::new();
        let c =
            waldo_retarget::RetargetConfig::read(&config, urdf_dir.as_deref(), &mut warnings).map_err(|e| fail(&e))?;
        let inner = waldo_retarget::Retargeter::new(c, &config).map_err(|e| fail(&e))?;
        Ok(PyRetargeter { inner, frames: 0 })
    }

    /// The movable joints, in the URDF's order: the columns of `retarget`.
    #[getter]
    fn joints(&self) -> Vec<String> {
        let m = &self.inner.model;
        m.movable.iter().map(|&j| m.joints[j].name.clone()).collect()
    }

    /// The robot's name.
    #[getter]
    fn robot(&self) -> String {
        self.inner.model.name.clone()
    }

    /// Retarget frames in order: (N, joints) values (rad, or m for a prismatic joint)
    /// for (N, 21, 3) keypoints, (joints,) for one (21, 3) frame. `t` are the frames'
    /// times (default frame / 30 s); `filter` false gives each frame's own solution
    /// without the low-pass filter.
    #[pyo3(signature = (keypoints, t=None, filter=true))]
    fn retarget<'py>(
        &mut self,
        py: Python<'py>,
        keypoints: PyReadonlyArrayDyn<'py, f64>,
        t: Option<Vec<f64>>,
        filter: bool,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (frames, single) = human_frames(&keypoints, t, self.frames)?;
        let inner = &mut self.inner;
        let n = inner.model.movable.len();
        let mut values = Vec::with_capacity(frames.len() * n);
        let mut times = Vec::with_capacity(frames.len());
        maybe_without_gil(py, frames.len() > 1, || {
            waldo_retarget::retarget_frames_into(inner, &frames, filter, &mut values, &mut times)
        })
        .map_err(|e| fail(&e))?;
        self.frames += frames.len() as u64;
        let shape: &[usize] = if single { &[n] } else { &[frames.len(), n] };
        Ok(ArrayD::from_shape_vec(IxDyn(shape), values).expect("joints per frame").into_pyarray(py))
    }
}

/// Retarget a whole sequence with a fresh retargeter (`waldo retarget`): (N, joints)
/// values for (N, 21, 3) keypoints (metres, MediaPipe's wrist frame).
#[pyfunction]
#[pyo3(signature = (keypoints, config, urdf_dir=None, t=None, filter=true))]
fn retarget<'py>(
    py: Python<'py>,
    keypoints: PyReadonlyArrayDyn<'py, f64>,
    config: PathBuf,
    urdf_dir: Option<PathBuf>,
    t: Option<Vec<f64>>,
    filter: bool,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    PyRetargeter::new(config, urdf_dir)?.retarget(py, keypoints, t, filter)
}

/// A simulated data set in `out` (`waldo simulate`): the simulated glove wearer's true
/// hand, recordings and demonstrations with their truth. Returns `waldo simulate
/// --json`'s document.
#[pyfunction]
#[pyo3(signature = (out, seed=1, wearer="realistic", without=vec![]))]
fn simulate<'py>(
    py: Python<'py>,
    out: PathBuf,
    seed: u64,
    wearer: &str,
    without: Vec<String>,
) -> PyResult<Bound<'py, PyAny>> {
    use waldo_glove::set::WearerKind;
    let kind = WearerKind::from_name(wearer).map_err(|e| fail_msg(format!("wearer: {e}")))?;
    let opts = kind.options_without(seed, &without).map_err(|e| fail_msg(format!("without: {e}")))?;
    let s = py.allow_threads(|| waldo_glove::set::simulate_set(&out, &opts)).map_err(|e| fail(&e))?;
    json_to_py(py, &s.to_json(&opts, kind))
}

/// Many recordings through calibrate → track → plan on every core (`waldo batch`,
/// docs/commands.md): one dict per manifest row, in order, `ok` false and `error` its
/// one-line message for an item that failed. `jobs`: worker threads (default one per
/// core).
#[pyfunction]
#[pyo3(signature = (manifest, out, jobs=None))]
fn batch<'py>(py: Python<'py>, manifest: PathBuf, out: PathBuf, jobs: Option<usize>) -> PyResult<Bound<'py, PyList>> {
    if jobs == Some(0) {
        return Err(fail_msg("jobs must be at least 1 (None for one per core)"));
    }
    let items = waldo_pipeline::batch::read_manifest(&manifest).map_err(|e| fail(&e))?;
    let outcomes =
        py.allow_threads(|| waldo_pipeline::batch::run_batch(&items, &out, jobs, &|_| {})).map_err(|e| fail(&e))?;
    let list = PyList::empty(py);
    for o in &outcomes {
        list.append(json_to_py(py, &o.to_json())?)?;
    }
    Ok(list)
}

/// One batch item (a manifest row's fields), run where it is called: the unit to hand
/// to Ray or Dask (docs/python.md). Returns the item's dict as `batch` gives it.
#[pyfunction]
#[pyo3(signature = (name, calibration, demo, scene, out, rods=None, robot="dexter"))]
#[allow(clippy::too_many_arguments)]
fn run_item<'py>(
    py: Python<'py>,
    name: String,
    calibration: PathBuf,
    demo: PathBuf,
    scene: PathBuf,
    out: PathBuf,
    rods: Option<PathBuf>,
    robot: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let item =
        waldo_pipeline::batch::BatchItem { name, line: 0, calibration, demo, scene, rods, robot: robot.to_string() };
    let outcomes =
        py.allow_threads(|| waldo_pipeline::batch::run_batch(std::slice::from_ref(&item), &out, Some(1), &|_| {}));
    let outcomes = outcomes.map_err(|e| fail(&e))?;
    json_to_py(py, &outcomes[0].to_json())
}

/// waldo: program a dexterous robot hand by demonstration, on numpy arrays.
#[pymodule]
fn waldo(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("WaldoError", m.py().get_type::<WaldoError>())?;
    m.add("SENSOR_NAMES", SENSOR_NAMES.to_vec())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<Profile>()?;
    m.add_class::<PyRetargeter>()?;
    m.add_function(wrap_pyfunction!(tips, m)?)?;
    m.add_function(wrap_pyfunction!(joints, m)?)?;
    m.add_function(wrap_pyfunction!(forward_kinematics_tips, m)?)?;
    m.add_function(wrap_pyfunction!(read_recording, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate, m)?)?;
    m.add_function(wrap_pyfunction!(read_trajectory, m)?)?;
    m.add_function(wrap_pyfunction!(track, m)?)?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(execute, m)?)?;
    m.add_function(wrap_pyfunction!(retarget, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(batch, m)?)?;
    m.add_function(wrap_pyfunction!(run_item, m)?)?;
    Ok(())
}
