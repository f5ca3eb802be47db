//! Fingertip inverse kinematics: the finger's coordinates that put its fingertip
//! sphere's centre at a target point, inside the URDF's joint limits exactly.
//!
//! Damped least squares on the analytic point Jacobian (`waldo_robot::point_jacobian`,
//! mimic joints included), the step Δq = Jᵀ(JJᵀ + λ²I)⁻¹e projected onto the joint
//! ranges: a coordinate at a limit that the step would push beyond is held there and the
//! others solve without it (an active set), and every iterate is clamped into the ranges,
//! so the solver never leaves them. λ adapts (Levenberg–Marquardt): halved after a step
//! that reduces the error, quadrupled and the step retried after one that does not,
//! until λ is so large (10⁹ mm) that the step vanishes: then no step reduces the error.
//!
//! The answer is the configuration nearest the target that the iteration reaches from
//! its start; for a target out of reach it is a local minimum of the distance at the
//! limits or at full stretch, and [`IkOutcome::error_mm`] says how far it is.
//! [`solve_restarts`] adds deterministic restarts for a start far from the answer: the
//! distance has several local minima under the limits (a side joint turned either way
//! under a strongly flexed base), and one start does not find them all.

use nalgebra::{Matrix3, Matrix6xX, Point3, Vector3};
use waldo_robot::{forward_kinematics, point_jacobian, TreeData};

use super::model::RobotHand;

/// Controls of the fingertip IK.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkOptions {
    /// Converged when the fingertip is this close to the target (mm).
    pub tolerance_mm: f64,
    pub max_iterations: usize,
    /// The starting damping λ (mm).
    pub damping_mm: f64,
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions { tolerance_mm: 1e-6, max_iterations: 100, damping_mm: 1.0 }
    }
}

/// How an IK solve ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkOutcome {
    /// The fingertip's distance from the target at the answer (mm).
    pub error_mm: f64,
    pub iterations: usize,
    pub converged: bool,
}

/// Scratch space of the IK, allocated once per hand.
pub struct IkData {
    pub data: TreeData,
    pub(crate) jac: Matrix6xX<f64>,
    trial: Vec<f64>,
}

impl IkData {
    pub fn new(hand: &RobotHand) -> Self {
        IkData {
            data: TreeData::new(&hand.model),
            jac: Matrix6xX::zeros(hand.model.dof()),
            trial: hand.neutral.clone(),
        }
    }
}

/// Clamp finger `k`'s coordinates of `q` into their ranges.
pub fn clamp_finger(hand: &RobotHand, k: usize, q: &mut [f64]) {
    for &c in &hand.fingers[k].coords {
        let [lo, hi] = hand.limits[c];
        q[c] = q[c].clamp(lo, hi);
    }
}

fn tip_error(hand: &RobotHand, d: &mut TreeData, k: usize, q: &[f64], target: &Point3<f64>) -> Vector3<f64> {
    forward_kinematics(&hand.model, d, q);
    target - hand.tip(d, k)
}

/// Move finger `k`'s coordinates of `q` (the others are left alone) so that its
/// fingertip centre reaches `target`, starting from `q` as it is (clamped into the
/// ranges first).
pub fn solve(
    hand: &RobotHand,
    ws: &mut IkData,
    k: usize,
    target: &Point3<f64>,
    q: &mut [f64],
    opts: &IkOptions,
) -> IkOutcome {
    clamp_finger(hand, k, q);
    let finger = &hand.fingers[k];
    let mut e = tip_error(hand, &mut ws.data, k, q, target);
    let mut err = e.norm();
    let mut lambda = opts.damping_mm;
    let mut it = 0;
    while it < opts.max_iterations && err > opts.tolerance_mm {
        it += 1;
        point_jacobian(&hand.model, &ws.data, finger.link, &finger.centre, &mut ws.jac);
        // The active set: a coordinate at a limit whose gradient Jᵀe points outward.
        let free = |c: usize, jac: &Matrix6xX<f64>| {
            let g = jac[(0, c)] * e.x + jac[(1, c)] * e.y + jac[(2, c)] * e.z;
            let [lo, hi] = hand.limits[c];
            !((q[c] <= lo && g < 0.0) || (q[c] >= hi && g > 0.0))
        };
        let mut jjt = Matrix3::zeros();
        for &c in &finger.coords {
            if free(c, &ws.jac) {
                let col = Vector3::new(ws.jac[(0, c)], ws.jac[(1, c)], ws.jac[(2, c)]);
                jjt += col * col.transpose();
            }
        }
        let mut improved = false;
        while lambda < 1e9 {
            let Some(y) = (jjt + Matrix3::identity() * lambda * lambda).cholesky().map(|ch| ch.solve(&e)) else {
                lambda *= 4.0;
                continue;
            };
            ws.trial.copy_from_slice(q);
            for &c in &finger.coords {
                if free(c, &ws.jac) {
                    let [lo, hi] = hand.limits[c];
                    let dq = ws.jac[(0, c)] * y.x + ws.jac[(1, c)] * y.y + ws.jac[(2, c)] * y.z;
                    ws.trial[c] = (q[c] + dq).clamp(lo, hi);
                }
            }
            let e_new = tip_error(hand, &mut ws.data, k, &ws.trial, target);
            if e_new.norm() < err {
                q.copy_from_slice(&ws.trial);
                e = e_new;
                err = e.norm();
                lambda = (lambda * 0.5).max(1e-6);
                improved = true;
                break;
            }
            lambda *= 4.0;
        }
        if !improved {
            // No step reduces the error: a minimum at the limits or out of reach.
            break;
        }
    }
    // Leave `data` at the answer.
    forward_kinematics(&hand.model, &mut ws.data, q);
    IkOutcome { error_mm: err, iterations: it, converged: err <= opts.tolerance_mm }
}

/// The evenly spread starts [`solve_restarts`] tries last.
const HALTON_STARTS: usize = 24;
const PRIMES: [usize; 8] = [2, 3, 5, 7, 11, 13, 17, 19];

/// The `n`-th element of the van der Corput sequence in base `b`, in (0, 1).
fn halton(mut n: usize, b: usize) -> f64 {
    let (mut f, mut r) = (1.0, 0.0);
    while n > 0 {
        f /= b as f64;
        r += f * (n % b) as f64;
        n /= b;
    }
    r
}

/// [`solve`] from `q`, and when that does not converge, from the middle of the ranges
/// and from the quarter points (all coordinates at 1/4, then at 3/4 of their ranges,
/// then at 1/10 and 9/10), then from the best answer with each coordinate in turn
/// reflected about the middle of its range, then from up to 24 points of a Halton
/// sequence through the ranges; the best answer is kept.
pub fn solve_restarts(
    hand: &RobotHand,
    ws: &mut IkData,
    k: usize,
    target: &Point3<f64>,
    q: &mut [f64],
    opts: &IkOptions,
) -> IkOutcome {
    let first = solve(hand, ws, k, target, q, opts);
    if first.converged {
        return first;
    }
    let mut best = (first, q.to_vec());
    for frac in [0.5, 0.25, 0.75, 0.1, 0.9] {
        let mut s = q.to_vec();
        for &c in &hand.fingers[k].coords {
            let [lo, hi] = hand.limits[c];
            if lo.is_finite() && hi.is_finite() {
                s[c] = lo + frac * (hi - lo);
            }
        }
        let o = solve(hand, ws, k, target, &mut s, opts);
        if o.error_mm < best.0.error_mm {
            best = (o, s);
        }
        if o.converged {
            break;
        }
    }
    // Local minima of the distance come in mirror pairs (a side joint turned one way
    // or the other under a strongly flexed base) and at different limits: from the
    // best answer with each coordinate in turn reflected about the middle of its
    // range, then from points spread evenly through the ranges (a Halton sequence).
    let coords = &hand.fingers[k].coords;
    let bounded = |c: usize| hand.limits[c][0].is_finite() && hand.limits[c][1].is_finite();
    if !best.0.converged {
        let from = best.1.clone();
        for &c in coords.iter().filter(|&&c| bounded(c)) {
            let [lo, hi] = hand.limits[c];
            let mut s = from.clone();
            s[c] = lo + hi - from[c];
            let o = solve(hand, ws, k, target, &mut s, opts);
            if o.error_mm < best.0.error_mm {
                best = (o, s);
            }
            if o.converged {
                break;
            }
        }
    }
    let mut n = 1;
    while !best.0.converged && n <= HALTON_STARTS {
        let mut s = q.to_vec();
        for (i, &c) in coords.iter().enumerate().filter(|(_, &c)| bounded(c)) {
            let [lo, hi] = hand.limits[c];
            s[c] = lo + halton(n, PRIMES[i % PRIMES.len()]) * (hi - lo);
        }
        let o = solve(hand, ws, k, target, &mut s, opts);
        if o.error_mm < best.0.error_mm {
            best = (o, s);
        }
        n += 1;
    }
    q.copy_from_slice(&best.1);
    forward_kinematics(&hand.model, &mut ws.data, q);
    best.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hand::model::ShippedHand;
    use proptest::prelude::*;

    fn within(hand: &RobotHand, q: &[f64]) -> bool {
        q.iter().zip(&hand.limits).all(|(v, [lo, hi])| lo <= v && v <= hi)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]
        /// FK(IK(x)) = x for x = FK(q) of random in-limit joints, from the neutral start,
        /// on every finger of Allegro and LEAP, and the answer never leaves the limits.
        #[test]
        fn ik_reaches_what_forward_kinematics_reached(
            hand_i in 0usize..2, finger in 0usize..4, u in proptest::collection::vec(0.0f64..1.0, 16)
        ) {
            let hand = ShippedHand::find(["allegro", "leap"][hand_i]).unwrap().hand().unwrap();
            let mut ws = IkData::new(&hand);
            let mut q_true = hand.neutral.clone();
            for (i, &c) in hand.fingers[finger].coords.iter().enumerate() {
                let [lo, hi] = hand.limits[c];
                q_true[c] = lo + u[i] * (hi - lo);
            }
            forward_kinematics(&hand.model, &mut ws.data, &q_true);
            let target = hand.tip(&ws.data, finger);
            let mut q = hand.neutral.clone();
            let o = solve_restarts(&hand, &mut ws, finger, &target, &mut q, &IkOptions::default());
            prop_assert!(o.converged, "{o:?}");
            prop_assert!(within(&hand, &q));
            forward_kinematics(&hand.model, &mut ws.data, &q);
            prop_assert!((hand.tip(&ws.data, finger) - target).norm() <= 1e-6);
            // Only the finger's own coordinates moved.
            for c in 0..q.len() {
                if !hand.fingers[finger].coords.contains(&c) {
                    prop_assert_eq!(q[c], hand.neutral[c]);
                }
            }
        }
    }

    #[test]
    fn a_target_out_of_reach_ends_inside_the_limits_at_the_nearest_point() {
        let hand = ShippedHand::find("allegro").unwrap().hand().unwrap();
        let mut ws = IkData::new(&hand);
        let mut q = hand.neutral.clone();
        forward_kinematics(&hand.model, &mut ws.data, &q);
        let far = hand.tip(&ws.data, 1) + Vector3::new(0.0, 0.0, 500.0);
        let o = solve_restarts(&hand, &mut ws, 1, &far, &mut q, &IkOptions::default());
        assert!(!o.converged && o.error_mm > 300.0, "{o:?}");
        assert!(within(&hand, &q));
        // No joint configuration of the finger comes nearer (a coarse sweep).
        let f = &hand.fingers[1];
        let mut best = f64::INFINITY;
        let mut s = hand.neutral.clone();
        let steps: usize = 6;
        for i in 0..steps.pow(4) {
            let mut n = i;
            for &c in &f.coords {
                let [lo, hi] = hand.limits[c];
                s[c] = lo + (hi - lo) * (n % steps) as f64 / (steps - 1) as f64;
                n /= steps;
            }
            forward_kinematics(&hand.model, &mut ws.data, &s);
            best = best.min((hand.tip(&ws.data, 1) - far).norm());
        }
        assert!(o.error_mm <= best + 1e-6, "{} vs the sweep's {}", o.error_mm, best);
    }
}
