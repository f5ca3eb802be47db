//! The retargeting objective of one frame, as dex-retargeting defines it, with its
//! gradient and a Gauss–Newton Hessian.
//!
//! Residuals are in metres (the unit dex-retargeting's constants are in); the robot's
//! kinematics is in mm and converted here. With x the optimised coordinates (rad, or m
//! for a prismatic joint) and x₀ the last frame's solution:
//!
//! - vector: f = (1/N) Σᵢ H_δ(‖(p_task,i − p_origin,i) − s·vᵢ‖) + λ‖x − x₀‖², vᵢ the human
//!   vector between the config's two landmarks, s the scaling, H_δ the Huber loss
//!   (½r²/δ below δ, r − ½δ above), δ = 0.02 m, λ = 4·10⁻³;
//! - position: f = (1/3N) Σᵢₖ H_δ(p_i,k − s·h_i,k) + λ‖x − x₀‖², the Huber loss on every
//!   coordinate of every link;
//! - DexPilot: f = (1/N) Σᵢ wᵢ H_δ(‖robot vector − target‖) + λ‖x − x₀‖² over the
//!   fingertip pairs and the wrist-to-fingertip vectors (δ = 0.03 m): a pair whose human
//!   distance falls under 3 cm (thumb pairs; released above 5 cm) has the target
//!   shortened to 0.1 mm along the human direction and the weight 200; two fingers both
//!   pinched with the thumb and under 3 cm apart, 30 mm and the weight 400; the wrist
//!   vectors weigh N_pairs + N_fingers.
//!
//! The Hessian is Gauss–Newton with the Huber loss's reweighting (each residual's
//! squared norm weighted by H′(r)/r), plus 2λI: positive definite.

use nalgebra::{DMatrix, DVector, Matrix6xX, Point3, Vector3};
use waldo_robot::{forward_kinematics, point_jacobian, TreeData, TreeModel};

use crate::config::Kind;

/// mm to m.
const M: f64 = 1e-3;

/// One residual's robot side: the point (a link and a point in its frame, mm) whose
/// position, less an origin point's for a vector, is compared with the human target.
#[derive(Debug, Clone, Copy)]
pub struct Term {
    pub task: (usize, Point3<f64>),
    pub origin: Option<(usize, Point3<f64>)>,
}

/// The objective of a robot and a config, and the buffers its evaluation reuses.
#[derive(Debug, Clone)]
pub struct Objective {
    pub kind: Kind,
    pub terms: Vec<Term>,
    /// The tree coordinates optimised, and each one's unit: 1 (rad) or 1000 (mm per m).
    pub vars: Vec<usize>,
    pub var_scale: Vec<f64>,
    /// The tree configuration of the coordinates that are not optimised.
    pub base_q: Vec<f64>,
    pub huber_delta: f64,
    pub normal_delta: f64,
    /// Per term: the target (m) and the weight, set per frame.
    pub targets: Vec<Vector3<f64>>,
    pub weights: Vec<f64>,
    /// The last frame's solution x₀.
    pub last: DVector<f64>,
    // Buffers.
    q: Vec<f64>,
    data: TreeData,
    jac_task: Matrix6xX<f64>,
    jac_origin: Matrix6xX<f64>,
    je: nalgebra::Matrix3xX<f64>,
    row: DVector<f64>,
    dx: DVector<f64>,
}

/// The Huber loss (PyTorch's smooth L1 with β = δ) and its derivative.
#[inline]
pub fn huber(r: f64, delta: f64) -> (f64, f64) {
    if r.abs() < delta {
        (0.5 * r * r / delta, r / delta)
    } else {
        (r.abs() - 0.5 * delta, r.signum())
    }
}

impl Objective {
    /// An objective over `vars` of `model` (every other coordinate held at `base_q`).
    pub fn new(
        model: &TreeModel,
        kind: Kind,
        terms: Vec<Term>,
        vars: Vec<usize>,
        base_q: Vec<f64>,
        huber_delta: f64,
        normal_delta: f64,
    ) -> Self {
        let n = vars.len();
        let var_scale = vars
            .iter()
            .map(
                |&c| if model.joints[model.coords[c]].kind == waldo_robot::JointKind::Prismatic { 1000.0 } else { 1.0 },
            )
            .collect();
        let nt = terms.len();
        Objective {
            kind,
            terms,
            vars,
            var_scale,
            q: base_q.clone(),
            base_q,
            huber_delta,
            normal_delta,
            targets: vec![Vector3::zeros(); nt],
            weights: vec![1.0; nt],
            last: DVector::zeros(n),
            data: TreeData::new(model),
            jac_task: Matrix6xX::zeros(model.dof()),
            jac_origin: Matrix6xX::zeros(model.dof()),
            je: nalgebra::Matrix3xX::zeros(n),
            row: DVector::zeros(n),
            dx: DVector::zeros(n),
        }
    }

    /// The tree configuration of `x`.
    pub fn tree_q<'a>(&'a mut self, x: &DVector<f64>) -> &'a [f64] {
        self.q.copy_from_slice(&self.base_q);
        for (k, &c) in self.vars.iter().enumerate() {
            self.q[c] = x[k] * self.var_scale[k];
        }
        &self.q
    }

    /// The robot side of term i (m) at the configuration of the last forward kinematics.
    fn robot_side(&self, i: usize) -> Vector3<f64> {
        let t = &self.terms[i];
        let p = self.data.point(t.task.0, &t.task.1).coords;
        let o = t.origin.map_or(Vector3::zeros(), |(l, local)| self.data.point(l, &local).coords);
        (p - o) * M
    }

    /// The residual of term i (m).
    pub fn residual(&self, i: usize) -> Vector3<f64> {
        self.robot_side(i) - self.targets[i]
    }

    /// f(x) alone.
    pub fn value(&mut self, model: &TreeModel, x: &DVector<f64>) -> f64 {
        self.tree_q(x);
        forward_kinematics(model, &mut self.data, &self.q);
        let mut f = 0.0;
        let n = self.terms.len() as f64;
        for i in 0..self.terms.len() {
            let e = self.residual(i);
            f += match self.kind {
                Kind::Position => e.iter().map(|v| huber(*v, self.huber_delta).0).sum::<f64>() / (3.0 * n),
                _ => self.weights[i] * huber(e.norm(), self.huber_delta).0 / n,
            };
        }
        self.dx.copy_from(x);
        self.dx -= &self.last;
        f + self.normal_delta * self.dx.norm_squared()
    }

    /// f(x), and its gradient and Gauss–Newton Hessian into `g` and `h`.
    pub fn evaluate(&mut self, model: &TreeModel, x: &DVector<f64>, g: &mut DVector<f64>, h: &mut DMatrix<f64>) -> f64 {
        self.tree_q(x);
        forward_kinematics(model, &mut self.data, &self.q);
        g.fill(0.0);
        h.fill(0.0);
        let n = self.terms.len() as f64;
        let mut f = 0.0;
        for i in 0..self.terms.len() {
            let e = self.residual(i);
            // ∂e/∂x: the task point's linear Jacobian less the origin's, in m per unit x.
            let t = self.terms[i];
            point_jacobian(model, &self.data, t.task.0, &t.task.1, &mut self.jac_task);
            if let Some((l, local)) = t.origin {
                point_jacobian(model, &self.data, l, &local, &mut self.jac_origin);
            }
            for (k, &c) in self.vars.iter().enumerate() {
                let mut col = self.jac_task.fixed_view::<3, 1>(0, c).into_owned();
                if t.origin.is_some() {
                    col -= self.jac_origin.fixed_view::<3, 1>(0, c);
                }
                self.je.set_column(k, &(col * (M * self.var_scale[k])));
            }
            match self.kind {
                Kind::Position => {
                    for a in 0..3 {
                        let (v, d) = huber(e[a], self.huber_delta);
                        let c = 1.0 / (3.0 * n);
                        f += c * v;
                        for k in 0..self.vars.len() {
                            self.row[k] = self.je[(a, k)];
                        }
                        let w = if e[a].abs() < self.huber_delta {
                            1.0 / self.huber_delta
                        } else {
                            1.0 / e[a].abs().max(1e-12)
                        };
                        g.axpy(c * d, &self.row, 1.0);
                        h.ger(c * w, &self.row, &self.row, 1.0);
                    }
                }
                _ => {
                    let r = e.norm();
                    let (v, _) = huber(r, self.huber_delta);
                    let c = self.weights[i] / n;
                    f += c * v;
                    // H′(r)/r: 1/δ inside, 1/r outside.
                    let a = if r < self.huber_delta { 1.0 / self.huber_delta } else { 1.0 / r };
                    g.gemv_tr(c * a, &self.je, &e, 1.0);
                    h.gemm_tr(c * a, &self.je, &self.je, 1.0);
                }
            }
        }
        self.dx.copy_from(x);
        self.dx -= &self.last;
        f += self.normal_delta * self.dx.norm_squared();
        g.axpy(2.0 * self.normal_delta, &self.dx, 1.0);
        for k in 0..x.len() {
            h[(k, k)] += 2.0 * self.normal_delta;
        }
        f
    }
}
