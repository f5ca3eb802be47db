//! A retargeter: a config and its robot made into an objective, solved frame after frame
//! from the last frame's solution, and low-pass filtered (y ← y + α(x − y)), as
//! dex-retargeting's `retarget()` returns it. Every output lies inside the URDF limits
//! exactly and every mimic joint on its master.

use std::path::Path;

use nalgebra::{DVector, Point3, Vector3};
use waldo_robot::{parse_urdf_with, TreeModel};

use crate::config::{Kind, RetargetConfig};
use crate::error::RetargetError;
use crate::human::HumanFrame;
use crate::objective::{Objective, Term};
use crate::solver::{SolveOptions, SolveReport, Solver};

/// DexPilot's pinch targets (m): a thumb pair is pulled to this, two fingers to that.
const ETA_THUMB: f64 = 1e-4;
const ETA_FINGERS: f64 = 3e-2;

/// A config's robot, objective, solver and filter state.
#[derive(Debug, Clone)]
pub struct Retargeter {
    pub config: RetargetConfig,
    pub model: TreeModel,
    pub objective: Objective,
    solver: Solver,
    /// The optimised coordinates' limits (rad, or m).
    lo: Vec<f64>,
    hi: Vec<f64>,
    pub options: SolveOptions,
    /// The last frame's solution (optimised coordinates), the start of the next solve.
    x: DVector<f64>,
    /// The low-pass filter's state (tree coordinates); `None` before the first frame.
    filtered: Option<Vec<f64>>,
    /// DexPilot: which pairs are projected (a pinch held with hysteresis).
    projected: Vec<bool>,
    /// The last solve.
    pub last_report: SolveReport,
    /// The unfiltered solution's tree coordinates.
    solution_q: Vec<f64>,
    /// The tree coordinates' limits.
    coord_limits: Vec<[f64; 2]>,
}

impl Retargeter {
    /// Build the retargeter of a config: read its URDF and check its links and joints.
    pub fn new(config: RetargetConfig, config_path: &Path) -> Result<Self, RetargetError> {
        let text = waldo_io::read_text(&config.urdf_path)?;
        let model = parse_urdf_with(&text, &config.urdf_path, config.add_dummy_free_joint)?;
        Self::with_model(config, model, config_path)
    }

    /// [`new`](Self::new) with the robot already read.
    pub fn with_model(config: RetargetConfig, model: TreeModel, config_path: &Path) -> Result<Self, RetargetError> {
        let bad =
            |key: &str, msg: String| RetargetError::Config { path: config_path.to_path_buf(), key: key.into(), msg };
        let point = |name: &str| -> Point3<f64> {
            config
                .link_points
                .iter()
                .find(|(n, _)| n == name)
                .map_or(Point3::origin(), |(_, p)| Point3::from(Vector3::from(*p) * 1000.0))
        };
        let link = |name: &str, key: &str| -> Result<(usize, Point3<f64>), RetargetError> {
            let l = model.link(name).ok_or_else(|| bad(key, format!("`{name}` is not a link of {}", model.name)))?;
            Ok((l, point(name)))
        };
        let mut terms = Vec::new();
        match config.kind {
            Kind::Vector | Kind::DexPilot => {
                let (ok, tk) = if config.kind == Kind::Vector {
                    ("target_origin_link_names", "target_task_link_names")
                } else {
                    ("wrist_link_name", "finger_tip_link_names")
                };
                for (o, t) in config.origin_links.iter().zip(&config.task_links) {
                    terms.push(Term { task: link(t, tk)?, origin: Some(link(o, ok)?) });
                }
            }
            Kind::Position => {
                for t in &config.target_links {
                    terms.push(Term { task: link(t, "target_link_names")?, origin: None });
                }
            }
        }
        if let Some((name, _)) = config.link_points.iter().find(|(n, _)| model.link(n).is_none()) {
            return Err(bad("link_points", format!("`{name}` is not a link of {}", model.name)));
        }
        let vars: Vec<usize> = match &config.target_joint_names {
            None => (0..model.dof()).collect(),
            Some(names) => {
                let mut v = Vec::new();
                for n in names {
                    let c = model.coord(n).ok_or_else(|| {
                        let why = if model.joint(n).is_some() { "a fixed or mimic joint" } else { "not a joint" };
                        bad("target_joint_names", format!("`{n}` is {why} of {}", model.name))
                    })?;
                    v.push(c);
                }
                v
            }
        };
        let limits = model.coord_limits();
        let mut objective = Objective::new(
            &model,
            config.kind,
            terms,
            vars.clone(),
            model.neutral(),
            config.huber_delta,
            config.normal_delta,
        );
        let (mut lo, mut hi) = (Vec::new(), Vec::new());
        for (k, &c) in vars.iter().enumerate() {
            let s = objective.var_scale[k];
            lo.push(limits[c][0] / s);
            hi.push(limits[c][1] / s);
            if lo[k] > hi[k] {
                let j = &model.joints[model.coords[c]];
                return Err(bad("target_joint_names", format!("`{}`: its mimic joints leave it no range", j.name)));
            }
        }
        // The first frame starts in the middle of the ranges (0 for an unbounded one).
        let x = DVector::from_iterator(
            vars.len(),
            lo.iter()
                .zip(&hi)
                .map(|(l, h)| if l.is_finite() && h.is_finite() { 0.5 * (l + h) } else { 0.0_f64.clamp(*l, *h) }),
        );
        objective.last.copy_from(&x);
        let n_pairs =
            if config.kind == Kind::DexPilot { config.origin_links.len() - config.finger_tip_links.len() } else { 0 };
        let solution_q = model.neutral();
        Ok(Retargeter {
            solver: Solver::new(vars.len()),
            config,
            objective,
            lo,
            hi,
            options: SolveOptions::default(),
            x,
            filtered: None,
            projected: vec![false; n_pairs],
            last_report: SolveReport { iterations: 0, value: 0.0 },
            solution_q,
            coord_limits: model.coord_limits(),
            model,
        })
    }

    /// The human targets of a frame (m) and, for DexPilot, the weights and projections.
    fn set_targets(&mut self, frame: &HumanFrame) {
        let c = &self.config;
        let s = c.scaling * 1e-3;
        let h = &frame.points;
        match c.kind {
            Kind::Position => {
                for (i, &j) in c.human_indices[0].iter().enumerate() {
                    self.objective.targets[i] = h[j].coords * s;
                }
            }
            Kind::Vector => {
                for i in 0..self.objective.terms.len() {
                    let (o, t) = (c.human_indices[0][i], c.human_indices[1][i]);
                    self.objective.targets[i] = (h[t] - h[o]) * s;
                }
            }
            Kind::DexPilot => {
                let n = c.finger_tip_links.len();
                let n_pairs = self.projected.len();
                let n_thumb = n - 1;
                let human = |i: usize| (h[c.human_indices[1][i]] - h[c.human_indices[0][i]]) * 1e-3;
                // Thumb pairs: a pinch starts under project_dist and ends over escape_dist.
                for i in 0..n_thumb {
                    let d = human(i).norm();
                    if d < c.project_dist {
                        self.projected[i] = true;
                    } else if d > c.escape_dist {
                        self.projected[i] = false;
                    }
                }
                // Finger pairs: both fingers pinched with the thumb, and close.
                let mut k = n_thumb;
                for a in 0..n - 2 {
                    for b in a + 1..n - 1 {
                        self.projected[k] = self.projected[a] && self.projected[b] && human(k).norm() <= 0.03;
                        k += 1;
                    }
                }
                for i in 0..self.objective.terms.len() {
                    let v = human(i);
                    let (target, weight) = if i < n_pairs && self.projected[i] {
                        let eta = if i < n_thumb { ETA_THUMB } else { ETA_FINGERS };
                        (v / (v.norm() + 1e-6) * eta, if i < n_thumb { 200.0 } else { 400.0 })
                    } else if i < n_pairs {
                        (v * c.scaling, 1.0)
                    } else {
                        (v * c.scaling, (n_pairs + n) as f64)
                    };
                    self.objective.targets[i] = target;
                    self.objective.weights[i] = weight;
                }
            }
        }
    }

    /// Retarget one frame: solve from the last frame's solution, filter, and return the
    /// tree coordinates (mm and rad; [`TreeModel::movable_values`] gives every joint).
    pub fn retarget(&mut self, frame: &HumanFrame) -> &[f64] {
        self.set_targets(frame);
        self.objective.last.copy_from(&self.x);
        let mut x = std::mem::replace(&mut self.x, DVector::zeros(0));
        self.last_report =
            self.solver.solve(&self.model, &mut self.objective, &mut x, &self.lo, &self.hi, &self.options);
        self.x = x;
        let q = self.objective.tree_q(&self.x);
        self.solution_q.copy_from_slice(q);
        let alpha = self.config.low_pass_alpha;
        match &mut self.filtered {
            Some(y) if (0.0..=1.0).contains(&alpha) => {
                for (yk, qk) in y.iter_mut().zip(&self.solution_q) {
                    *yk += alpha * (qk - *yk);
                }
            }
            Some(y) => y.copy_from_slice(&self.solution_q),
            None => self.filtered = Some(self.solution_q.clone()),
        }
        // Inside the coordinate limits exactly (the filter's arithmetic may round out).
        let y = self.filtered.as_mut().expect("set above");
        for (yk, l) in y.iter_mut().zip(&self.coord_limits) {
            *yk = yk.clamp(l[0], l[1]);
        }
        y
    }

    /// The optimised coordinates' limits (rad, or m for a prismatic joint).
    pub fn limits(&self) -> (Vec<f64>, Vec<f64>) {
        (self.lo.clone(), self.hi.clone())
    }

    /// Solve the current frame's objective again from `x` (its value at the end), leaving
    /// the retargeter's own state as it was.
    pub fn solve_from(&mut self, x: &mut DVector<f64>) -> f64 {
        self.solver.solve(&self.model, &mut self.objective, x, &self.lo, &self.hi, &self.options).value
    }

    /// The last frame's unfiltered solution (tree coordinates).
    pub fn solution(&self) -> &[f64] {
        &self.solution_q
    }
}
