//! Minimising a retargeting objective inside box limits: a projected Newton method
//! (Bertsekas 1982). At each iteration the coordinates held at a limit by the gradient
//! are fixed, the Gauss–Newton step is solved on the others (Cholesky of the reduced
//! Hessian), and the step is projected back onto the box with an Armijo backtracking on
//! the true objective. Every iterate lies inside the limits exactly (the projection is a
//! clamp), so no solution can leave them, not even by rounding.

use nalgebra::{DMatrix, DVector};
use waldo_robot::TreeModel;

use crate::objective::Objective;

/// When to stop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveOptions {
    pub max_iterations: usize,
    /// Stop when an iteration lowers f by less than this (absolute).
    pub f_tolerance: f64,
    /// Stop when the projected gradient's largest entry is below this.
    pub g_tolerance: f64,
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions { max_iterations: 50, f_tolerance: 1e-12, g_tolerance: 1e-10 }
    }
}

/// The buffers of a solve, reused from frame to frame.
#[derive(Debug, Clone)]
pub struct Solver {
    g: DVector<f64>,
    h: DMatrix<f64>,
    reduced: DMatrix<f64>,
    step: DVector<f64>,
    trial: DVector<f64>,
    free: Vec<usize>,
}

/// What a solve did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveReport {
    pub iterations: usize,
    pub value: f64,
}

impl Solver {
    pub fn new(n: usize) -> Self {
        Solver {
            g: DVector::zeros(n),
            h: DMatrix::zeros(n, n),
            reduced: DMatrix::zeros(n, n),
            step: DVector::zeros(n),
            trial: DVector::zeros(n),
            free: Vec::with_capacity(n),
        }
    }

    /// Minimise `obj` over `x` (updated in place, starting where it is, clamped first)
    /// within `lo ≤ x ≤ hi`.
    pub fn solve(
        &mut self,
        model: &TreeModel,
        obj: &mut Objective,
        x: &mut DVector<f64>,
        lo: &[f64],
        hi: &[f64],
        opts: &SolveOptions,
    ) -> SolveReport {
        let n = x.len();
        for k in 0..n {
            x[k] = x[k].clamp(lo[k], hi[k]);
        }
        let mut f = obj.evaluate(model, x, &mut self.g, &mut self.h);
        let mut iterations = 0;
        while iterations < opts.max_iterations {
            iterations += 1;
            // The free set: not held at a limit by the gradient.
            self.free.clear();
            let mut pg: f64 = 0.0;
            for k in 0..n {
                let at_lo = x[k] <= lo[k] && self.g[k] > 0.0;
                let at_hi = x[k] >= hi[k] && self.g[k] < 0.0;
                if !(at_lo || at_hi) {
                    self.free.push(k);
                    pg = pg.max(self.g[k].abs());
                }
            }
            if pg < opts.g_tolerance || self.free.is_empty() {
                break;
            }
            // The reduced Newton step: the free block of the Hessian, the identity on the
            // held coordinates (whose step is then 0), factored in place.
            let mut work = std::mem::replace(&mut self.reduced, DMatrix::zeros(0, 0));
            work.copy_from(&self.h);
            for k in 0..n {
                if self.free.binary_search(&k).is_err() {
                    work.row_mut(k).fill(0.0);
                    work.column_mut(k).fill(0.0);
                    work[(k, k)] = 1.0;
                    self.step[k] = 0.0;
                } else {
                    self.step[k] = -self.g[k];
                }
            }
            let Some(chol) = nalgebra::Cholesky::new(work) else {
                self.reduced = DMatrix::zeros(n, n);
                break;
            };
            chol.solve_mut(&mut self.step);
            self.reduced = chol.unpack_dirty();
            // Projected Armijo backtracking.
            let mut alpha = 1.0;
            let mut accepted = None;
            while alpha > 1e-8 {
                let mut decrease = 0.0;
                for k in 0..n {
                    self.trial[k] = (x[k] + alpha * self.step[k]).clamp(lo[k], hi[k]);
                    decrease += self.g[k] * (self.trial[k] - x[k]);
                }
                let ft = obj.value(model, &self.trial);
                if ft <= f + 1e-4 * decrease {
                    accepted = Some(ft);
                    break;
                }
                alpha *= 0.5;
            }
            let Some(ft) = accepted else { break };
            x.copy_from(&self.trial);
            let improvement = f - ft;
            f = obj.evaluate(model, x, &mut self.g, &mut self.h);
            if improvement < opts.f_tolerance {
                break;
            }
        }
        SolveReport { iterations, value: f }
    }
}
