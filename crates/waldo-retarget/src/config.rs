//! A retargeting config in dex-retargeting's YAML format: a top-level `retargeting` key
//! with the optimiser's `type` (`vector`, `position` or `DexPilot`), the robot's
//! `urdf_path`, the links whose motion follows the human's and the landmarks they follow.
//!
//! Every key dex-retargeting knows is read; a key waldo does not know is a warning, and
//! ignored. Two keys cannot change what waldo guarantees: `has_joint_limits: false` and
//! `ignore_mimic_joint: true` are warned about, and the limits and the mimic relations
//! are kept.

use std::path::{Path, PathBuf};

use serde::Deserialize;
use serde_norway::Value;

use crate::error::RetargetError;

/// The kind of objective.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Vectors between robot links against scaled vectors between human landmarks.
    Vector,
    /// Robot link positions against scaled landmark positions.
    Position,
    /// Fingertip-to-fingertip and wrist-to-fingertip vectors, pinches projected closer
    /// (Handa et al., DexPilot, 2020, as dex-retargeting implements it).
    DexPilot,
}

impl Kind {
    /// The name as a config writes it.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Vector => "vector",
            Kind::Position => "position",
            Kind::DexPilot => "DexPilot",
        }
    }
}

/// A retargeting config, read and checked (links and joints are checked against the
/// robot when the retargeter is built).
#[derive(Debug, Clone, PartialEq)]
pub struct RetargetConfig {
    pub kind: Kind,
    /// The robot's URDF, resolved: relative to `--urdf-dir` when given, else to the
    /// config's folder.
    pub urdf_path: PathBuf,
    /// The joints the optimiser moves; `None`: every coordinate of the robot.
    pub target_joint_names: Option<Vec<String>>,
    /// Vector: the origin and task link of each vector, and for each the human landmarks
    /// `[origins, tasks]`.
    pub origin_links: Vec<String>,
    pub task_links: Vec<String>,
    /// The landmark indices: two rows (origins, tasks) for vector and DexPilot, one for
    /// position.
    pub human_indices: Vec<Vec<usize>>,
    /// Position: the links that follow the landmarks.
    pub target_links: Vec<String>,
    /// DexPilot: the wrist and the fingertips (thumb first).
    pub wrist_link: Option<String>,
    pub finger_tip_links: Vec<String>,
    pub scaling: f64,
    /// The low-pass filter's α (y ← y + α(x − y)); outside [0, 1]: no filter.
    pub low_pass_alpha: f64,
    /// Six free joints in front of the robot's root.
    pub add_dummy_free_joint: bool,
    /// The weight of the change from the last frame, λ of λ‖q − q_last‖².
    pub normal_delta: f64,
    /// The Huber loss's δ (m).
    pub huber_delta: f64,
    /// DexPilot: the pinch distances (m) under which a pair's vector is projected, and
    /// over which it is released.
    pub project_dist: f64,
    pub escape_dist: f64,
    /// waldo's own key `link_points`: for a link named here, the point (m, in the link's
    /// frame) that stands for it in the objective instead of its origin, e.g. the centre
    /// of a fingertip's pad rather than the link's frame origin.
    pub link_points: Vec<(String, [f64; 3])>,
}

/// What dex-retargeting reads from a config, as it is written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Raw {
    #[serde(rename = "type")]
    kind: String,
    urdf_path: String,
    #[serde(default)]
    add_dummy_free_joint: bool,
    target_link_human_indices: Option<Value>,
    wrist_link_name: Option<String>,
    target_link_names: Option<Vec<String>>,
    target_joint_names: Option<Vec<String>>,
    target_origin_link_names: Option<Vec<String>>,
    target_task_link_names: Option<Vec<String>>,
    finger_tip_link_names: Option<Vec<String>>,
    scaling_factor: Option<f64>,
    normal_delta: Option<f64>,
    huber_delta: Option<f64>,
    project_dist: Option<f64>,
    escape_dist: Option<f64>,
    has_joint_limits: Option<bool>,
    ignore_mimic_joint: Option<bool>,
    low_pass_alpha: Option<f64>,
    link_points: Option<std::collections::BTreeMap<String, [f64; 3]>>,
}

/// The keys of a config's `retargeting` mapping that waldo reads.
const KNOWN: [&str; 19] = [
    "link_points",
    "type",
    "urdf_path",
    "add_dummy_free_joint",
    "target_link_human_indices",
    "wrist_link_name",
    "target_link_names",
    "target_joint_names",
    "target_origin_link_names",
    "target_task_link_names",
    "finger_tip_link_names",
    "scaling_factor",
    "normal_delta",
    "huber_delta",
    "project_dist",
    "escape_dist",
    "has_joint_limits",
    "ignore_mimic_joint",
    "low_pass_alpha",
];

impl RetargetConfig {
    /// Read a config file; `urdf_dir` is the folder `urdf_path` is relative to (default:
    /// the config's own folder). Warnings (unknown keys, keys waldo overrides) go to
    /// `warnings`.
    pub fn read(path: &Path, urdf_dir: Option<&Path>, warnings: &mut Vec<String>) -> Result<Self, RetargetError> {
        let text = waldo_io::read_text(path)?;
        Self::parse(&text, path, urdf_dir, warnings)
    }

    /// Read config text; `path` names it in errors and places a relative `urdf_path`.
    pub fn parse(
        text: &str,
        path: &Path,
        urdf_dir: Option<&Path>,
        warnings: &mut Vec<String>,
    ) -> Result<Self, RetargetError> {
        let field = |f: &str, msg: String| RetargetError::from(waldo_io::FileError::field(path, f, msg));
        let top: Value = serde_norway::from_str(waldo_io::strip_bom(text)).map_err(|e| {
            let at = e.location().map(|l| format!("line {}, column {}: ", l.line(), l.column())).unwrap_or_default();
            RetargetError::Yaml { path: path.to_path_buf(), msg: format!("{at}{}", first_line(&e.to_string())) }
        })?;
        let Some(mut body) = top.get("retargeting").cloned() else {
            return Err(field("retargeting", "missing (a retargeting config is a `retargeting:` mapping)".into()));
        };
        let Value::Mapping(map) = &mut body else {
            return Err(field("retargeting", "must be a mapping of keys".into()));
        };
        let unknown: Vec<String> =
            map.keys().filter_map(|k| k.as_str()).filter(|k| !KNOWN.contains(k)).map(str::to_string).collect();
        for k in &unknown {
            warnings.push(format!("{}: `retargeting.{k}` is not a key waldo knows; ignored", path.display()));
            map.remove(k.as_str());
        }
        let raw: Raw = serde_norway::from_value(body).map_err(|e| field("retargeting", first_line(&e.to_string())))?;
        if raw.has_joint_limits == Some(false) {
            warnings.push(format!(
                "{}: `has_joint_limits: false` is ignored: waldo keeps every joint inside its URDF limits",
                path.display()
            ));
        }
        if raw.ignore_mimic_joint == Some(true) {
            warnings.push(format!(
                "{}: `ignore_mimic_joint: true` is ignored: waldo keeps every mimic joint on its master",
                path.display()
            ));
        }
        let kind = match raw.kind.to_lowercase().as_str() {
            "vector" => Kind::Vector,
            "position" => Kind::Position,
            "dexpilot" => Kind::DexPilot,
            other => return Err(field("retargeting.type", format!("`{other}` is not vector, position or DexPilot"))),
        };
        let base = match urdf_dir {
            Some(d) => d.to_path_buf(),
            None => path.parent().map(Path::to_path_buf).unwrap_or_default(),
        };
        let urdf_path = if Path::new(&raw.urdf_path).is_absolute() {
            PathBuf::from(&raw.urdf_path)
        } else {
            base.join(&raw.urdf_path)
        };
        let indices = |v: &Value| -> Result<Vec<Vec<usize>>, RetargetError> {
            let bad =
                || field("retargeting.target_link_human_indices", "must be lists of landmark numbers 0..20".into());
            let as_row = |r: &Value| -> Option<Vec<usize>> {
                r.as_sequence()?.iter().map(|x| x.as_u64().filter(|i| *i <= 20).map(|i| i as usize)).collect()
            };
            match v.as_sequence() {
                Some(rows) if rows.iter().all(|r| r.is_sequence()) => {
                    rows.iter().map(|r| as_row(r).ok_or_else(bad)).collect()
                }
                Some(_) => Ok(vec![as_row(v).ok_or_else(bad)?]),
                None => Err(bad()),
            }
        };
        let human = raw.target_link_human_indices.as_ref().map(indices).transpose()?;
        let positive = |v: Option<f64>, default: f64, name: &str| -> Result<f64, RetargetError> {
            let v = v.unwrap_or(default);
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(field(&format!("retargeting.{name}"), format!("must be a positive number, got {v}")))
            }
        };
        let mut c = RetargetConfig {
            kind,
            urdf_path,
            target_joint_names: raw.target_joint_names,
            origin_links: Vec::new(),
            task_links: Vec::new(),
            human_indices: Vec::new(),
            target_links: Vec::new(),
            wrist_link: None,
            finger_tip_links: Vec::new(),
            scaling: positive(raw.scaling_factor, 1.0, "scaling_factor")?,
            low_pass_alpha: raw.low_pass_alpha.unwrap_or(0.1),
            add_dummy_free_joint: raw.add_dummy_free_joint,
            normal_delta: raw.normal_delta.unwrap_or(4e-3),
            huber_delta: positive(raw.huber_delta, if kind == Kind::DexPilot { 0.03 } else { 0.02 }, "huber_delta")?,
            project_dist: positive(raw.project_dist, 0.03, "project_dist")?,
            escape_dist: positive(raw.escape_dist, 0.05, "escape_dist")?,
            link_points: raw.link_points.unwrap_or_default().into_iter().collect(),
        };
        if let Some((name, _)) = c.link_points.iter().find(|(_, p)| !p.iter().all(|v| v.is_finite() && v.abs() <= 1.0))
        {
            return Err(field(
                &format!("retargeting.link_points.{name}"),
                "must be three finite numbers within 1 m".into(),
            ));
        }
        if !(c.normal_delta.is_finite() && c.normal_delta >= 0.0) {
            return Err(field(
                "retargeting.normal_delta",
                format!("must be a non-negative number, got {}", c.normal_delta),
            ));
        }
        if !c.low_pass_alpha.is_finite() {
            return Err(field("retargeting.low_pass_alpha", "must be a number".into()));
        }
        let need = |v: Option<Vec<String>>, name: &str| {
            v.ok_or_else(|| {
                field(&format!("retargeting.{name}"), format!("missing (a {} config needs it)", kind.name()))
            })
        };
        match kind {
            Kind::Vector => {
                c.origin_links = need(raw.target_origin_link_names, "target_origin_link_names")?;
                c.task_links = need(raw.target_task_link_names, "target_task_link_names")?;
                let h = human.ok_or_else(|| {
                    field("retargeting.target_link_human_indices", "missing (a vector config needs it)".into())
                })?;
                if c.origin_links.len() != c.task_links.len()
                    || h.len() != 2
                    || h.iter().any(|r| r.len() != c.task_links.len())
                {
                    return Err(field(
                        "retargeting.target_link_human_indices",
                        format!("needs two rows of {} landmarks, one per origin and task link", c.task_links.len()),
                    ));
                }
                c.human_indices = h;
            }
            Kind::Position => {
                c.target_links = need(raw.target_link_names, "target_link_names")?;
                let h = human.ok_or_else(|| {
                    field("retargeting.target_link_human_indices", "missing (a position config needs it)".into())
                })?;
                let row: Vec<usize> = h.into_iter().flatten().collect();
                if row.len() != c.target_links.len() {
                    return Err(field(
                        "retargeting.target_link_human_indices",
                        format!("needs {} landmarks, one per target link", c.target_links.len()),
                    ));
                }
                c.human_indices = vec![row];
            }
            Kind::DexPilot => {
                c.wrist_link = Some(raw.wrist_link_name.ok_or_else(|| {
                    field("retargeting.wrist_link_name", "missing (a DexPilot config needs it)".into())
                })?);
                c.finger_tip_links = need(raw.finger_tip_link_names, "finger_tip_link_names")?;
                let n = c.finger_tip_links.len();
                if !(2..=5).contains(&n) {
                    return Err(field(
                        "retargeting.finger_tip_link_names",
                        format!("DexPilot takes 2 to 5 fingertips, got {n}"),
                    ));
                }
                let (origins, tasks) = dexpilot_pairs(n);
                c.human_indices = match human {
                    Some(h) => {
                        if h.len() != 2 || h.iter().any(|r| r.len() != origins.len()) {
                            return Err(field(
                                "retargeting.target_link_human_indices",
                                format!("needs two rows of {} landmarks", origins.len()),
                            ));
                        }
                        h
                    }
                    // The wrist is landmark 0, fingertip k is landmark 4k.
                    None => vec![origins.iter().map(|i| 4 * i).collect(), tasks.iter().map(|i| 4 * i).collect()],
                };
                let names: Vec<String> = std::iter::once(c.wrist_link.clone().unwrap_or_default())
                    .chain(c.finger_tip_links.iter().cloned())
                    .collect();
                c.origin_links = origins.iter().map(|&i| names[i].clone()).collect();
                c.task_links = tasks.iter().map(|&i| names[i].clone()).collect();
            }
        }
        Ok(c)
    }
}

/// DexPilot's vectors among `n` fingertips (1..=n) and the wrist (0): every pair of
/// fingertips (j → i for i < j), then the wrist to each fingertip; (origins, tasks).
pub fn dexpilot_pairs(n: usize) -> (Vec<usize>, Vec<usize>) {
    let (mut origins, mut tasks) = (Vec::new(), Vec::new());
    for i in 1..n {
        for j in i + 1..=n {
            origins.push(j);
            tasks.push(i);
        }
    }
    for i in 1..=n {
        origins.push(0);
        tasks.push(i);
    }
    (origins, tasks)
}

fn first_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}
