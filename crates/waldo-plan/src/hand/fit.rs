//! The hand and the object solved together: the fingers' coordinates and the object's
//! pose (six more unknowns, a twist applied on the left) such that every grasping
//! finger's fingertip centre is at its commanded point on the object, with a
//! regulariser that picks one answer among many.
//!
//! Residuals: per finger k, r_k = FK_k(q) − X·c_k (mm), with c_k the commanded point in
//! the object frame; ∂r_k/∂q is the point Jacobian, and for X ← exp(δ)·X with
//! δ = (v, ω), ∂(X·c_k)/∂δ = [I, −[X·c_k]×]. The regulariser is one of
//!
//! - [`Regulariser::MidRange`] (the grasp's placement, [`super::grasp`]): w·(q − q_mid)
//!   (mm per rad of each coordinate from the middle of its range), so that among the
//!   object placements where the fingers close on their contacts the one with the
//!   fingers farthest inside their ranges is taken;
//! - [`Regulariser::Pose`] (the nearest feasible pose, [`super::motion`]): the object's
//!   translation from the wanted pose (mm, weight `w_mm`) and its rotation as arc length
//!   at the object's bounding radius (weight `w_rot`); the fingers' residuals weigh
//!   [`REACH_WEIGHT`] times more, so the fingers reach and the object comes as near the
//!   wanted pose as the joint ranges let it (Sec. 7.2.1's "best alternative").
//!
//! Levenberg–Marquardt, every iterate's coordinates clamped into their ranges.

use nalgebra::{DMatrix, DVector, Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use waldo_robot::{forward_kinematics, point_jacobian};

use super::ik::IkData;
use super::model::RobotHand;

/// How much more a fingertip's miss weighs than the object's deviation (nearest pose).
pub const REACH_WEIGHT: f64 = 100.0;

/// Which answer the fit prefers (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Regulariser {
    MidRange { weight: f64 },
    Pose { want: Isometry3<f64>, w_mm: f64, w_rot: f64, radius: f64 },
}

/// The grasp held in the fit: finger indices and their commanded points (object frame).
pub struct FitGrasp<'a> {
    pub fingers: &'a [usize],
    pub commanded: &'a [Point3<f64>],
}

/// The largest fingertip miss (mm) at the fit's answer.
pub fn fit(
    hand: &RobotHand,
    ws: &mut IkData,
    g: &FitGrasp,
    reg: &Regulariser,
    x: &mut Isometry3<f64>,
    q: &mut [f64],
    iterations: usize,
) -> f64 {
    let cols: Vec<usize> = g.fingers.iter().flat_map(|&k| hand.fingers[k].coords.iter().copied()).collect();
    let n = cols.len() + 6;
    let reach_w = match reg {
        Regulariser::MidRange { .. } => 1.0,
        Regulariser::Pose { .. } => REACH_WEIGHT,
    };
    let mid = hand.mid_range();
    let m = 3 * g.fingers.len() + if matches!(reg, Regulariser::MidRange { .. }) { cols.len() } else { 6 };
    let mut jac = DMatrix::<f64>::zeros(m, n);
    let mut res = DVector::<f64>::zeros(m);
    let mut eval = |q: &[f64], x: &Isometry3<f64>, jac: Option<&mut DMatrix<f64>>, res: &mut DVector<f64>| -> f64 {
        forward_kinematics(&hand.model, &mut ws.data, q);
        let mut jac = jac;
        if let Some(j) = jac.as_deref_mut() {
            j.fill(0.0);
        }
        for (i, (&k, c)) in g.fingers.iter().zip(g.commanded).enumerate() {
            let p = x * c;
            let r = hand.tip(&ws.data, k) - p;
            for a in 0..3 {
                res[3 * i + a] = reach_w * r[a];
            }
            if let Some(j) = jac.as_deref_mut() {
                let f = &hand.fingers[k];
                point_jacobian(&hand.model, &ws.data, f.link, &f.centre, &mut ws.jac);
                for (ci, &c) in cols.iter().enumerate() {
                    for a in 0..3 {
                        j[(3 * i + a, ci)] = reach_w * ws.jac[(a, c)];
                    }
                }
                // −∂(X·c)/∂δ = −[I, −[p]×] = [−I, [p]×].
                let px = p.coords.cross_matrix();
                for a in 0..3 {
                    j[(3 * i + a, cols.len() + a)] = -reach_w;
                    for b in 0..3 {
                        j[(3 * i + a, cols.len() + 3 + b)] = reach_w * px[(a, b)];
                    }
                }
            }
        }
        let base = 3 * g.fingers.len();
        match reg {
            Regulariser::MidRange { weight } => {
                for (ci, &c) in cols.iter().enumerate() {
                    res[base + ci] = weight * (q[c] - mid[c]);
                    if let Some(j) = jac.as_deref_mut() {
                        j[(base + ci, ci)] = *weight;
                    }
                }
            }
            Regulariser::Pose { want, w_mm, w_rot, radius } => {
                let dt = x.translation.vector - want.translation.vector;
                let dr = (x.rotation * want.rotation.inverse()).scaled_axis();
                let tx = x.translation.vector.cross_matrix();
                for a in 0..3 {
                    res[base + a] = w_mm * dt[a];
                    res[base + 3 + a] = w_rot * radius * dr[a];
                    if let Some(j) = jac.as_deref_mut() {
                        j[(base + a, cols.len() + a)] = *w_mm;
                        for b in 0..3 {
                            // t' = R_ω t + v: ∂t/∂ω = −[t]×.
                            j[(base + a, cols.len() + 3 + b)] = -w_mm * tx[(a, b)];
                        }
                        j[(base + 3 + a, cols.len() + 3 + a)] = w_rot * radius;
                    }
                }
            }
        }
        res.norm_squared()
    };
    let mut cost = eval(q, x, Some(&mut jac), &mut res);
    let mut mu = 1e-3;
    let mut trial_q = q.to_vec();
    let mut trial_res = res.clone();
    for _ in 0..iterations {
        let jt = jac.transpose();
        let jtj = &jt * &jac;
        let g_vec = &jt * &res;
        if g_vec.norm() < 1e-12 {
            break;
        }
        let mut improved = false;
        for _ in 0..10 {
            let mut a = jtj.clone();
            for d in 0..n {
                a[(d, d)] += mu * (1.0 + jtj[(d, d)]);
            }
            let Some(step) = a.cholesky().map(|c| c.solve(&(-&g_vec))) else {
                mu *= 10.0;
                continue;
            };
            trial_q.copy_from_slice(q);
            for (ci, &c) in cols.iter().enumerate() {
                let [lo, hi] = hand.limits[c];
                trial_q[c] = (q[c] + step[ci]).clamp(lo, hi);
            }
            let v = Vector3::new(step[cols.len()], step[cols.len() + 1], step[cols.len() + 2]);
            let w = Vector3::new(step[cols.len() + 3], step[cols.len() + 4], step[cols.len() + 5]);
            let r = UnitQuaternion::from_scaled_axis(w);
            let trial_x = Isometry3::from_parts(Translation3::from(r * x.translation.vector + v), r * x.rotation);
            let c_new = eval(&trial_q, &trial_x, None, &mut trial_res);
            if c_new < cost {
                q.copy_from_slice(&trial_q);
                *x = trial_x;
                cost = eval(q, x, Some(&mut jac), &mut res);
                mu = (mu * 0.3).max(1e-9);
                improved = true;
                break;
            }
            mu *= 10.0;
        }
        if !improved {
            break;
        }
    }
    // The largest fingertip miss at the answer.
    forward_kinematics(&hand.model, &mut ws.data, q);
    g.fingers.iter().zip(g.commanded).map(|(&k, c)| (hand.tip(&ws.data, k) - *x * c).norm()).fold(0.0, f64::max)
}
