//! The teleoperated robots' dynamics: Dexter (Sec. 5.2.2.1), two planar fingers of two
//! 100 mm links each, driven by small, low-friction, backdrivable motors through cable
//! drums; and the exploration hand of Ch. 3 (Sec. 3.2.1), two coplanar fingers of three
//! joints, as a second robot. `N` is the joints per finger.
//!
//! The geometry is `waldo-robot`'s shipped description of each; the thesis gives no
//! masses, so [`Dynamics`] holds waldo's choices (light links, a small reflected rotor
//! inertia, a little viscous joint friction, a torque limit per motor), stated in
//! `docs/teleoperation.md`. For uniform links,
//!
//!   M(q) q̈ + c(q, q̇) + b q̇ = τ + Jᵀ f_contact
//!
//! with, for two joints, [`mass_matrix`] and [`bias`] the textbook two-link manipulator
//! equations, and for more, M = Σ_k (m J_kᵀ J_k + I_k j_kᵀ j_k) + rotor (J_k the Jacobian
//! of link k's centre, j_k of its angle) and c = Σ_k m J_kᵀ (J̇_k q̇): the centripetal
//! acceleration of each link's centre, −Σ_j l_j θ̇_j² (cos θ_j, sin θ_j) along the chain
//! (the links' angular Jacobians are constant in the plane, so they add no bias).
//!
//! Units: mm, rad, s, kg; inertias in kg·mm², torques in N·mm (1 N·mm = 1000 kg·mm²/s²).

use nalgebra::{Point2, SMatrix, SVector, Vector2};
use waldo_robot::{RobotFinger, RobotModel};

/// kg·mm²/s² per N·mm.
pub const NMM: f64 = 1000.0;

/// The dynamic parameters of one finger (the same for both).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dynamics {
    /// Mass of each link (kg), spread uniformly along it.
    pub link_mass_kg: f64,
    /// Rotor inertia reflected through the cable drum, per joint (kg·mm²).
    pub rotor_kg_mm2: f64,
    /// Viscous joint friction (N·mm·s/rad): "low friction" (Sec. 5.2.2.1).
    pub joint_friction: f64,
    /// The largest torque a motor gives (N·mm).
    pub torque_max_nmm: f64,
}

impl Default for Dynamics {
    fn default() -> Self {
        Dynamics { link_mass_kg: 0.04, rotor_kg_mm2: 2.0, joint_friction: 0.5, torque_max_nmm: 3000.0 }
    }
}

/// A robot: its planar geometry (two fingers of `N` joints) and its dynamics. Immutable
/// while the loops run.
#[derive(Debug, Clone)]
pub struct Robot<const N: usize = 2> {
    pub model: RobotModel,
    pub dynamics: Dynamics,
    /// Joint angle resolution of the encoders (rad).
    pub encoder_step: f64,
    /// Where the fingertips face each other across the object unless the object says
    /// otherwise: the pinch line's height in the robot's frame (mm).
    pub pinch_line_y: f64,
}

impl Robot<2> {
    /// Dexter as shipped, with the default dynamics: encoders of the thesis's 0.08 mm at
    /// the tip over the 200 mm finger, the pinch 150 mm up.
    pub fn dexter() -> Self {
        Robot {
            model: RobotModel::dexter(),
            dynamics: Dynamics::default(),
            encoder_step: 0.08 / 200.0,
            pinch_line_y: 150.0,
        }
    }
}

impl Robot<3> {
    /// The exploration hand of Ch. 3 (`waldo-robot`'s `explorer`), with the default
    /// dynamics: encoders of its 0.05 mm at the tip over the 155 mm finger (Sec. 3.2.1),
    /// the pinch 40 mm above its palm, where its fingers reach widest apart.
    pub fn explorer() -> Self {
        Robot {
            model: RobotModel::explorer(),
            dynamics: Dynamics::default(),
            encoder_step: 0.05 / 155.0,
            pinch_line_y: 40.0,
        }
    }
}

impl<const N: usize> Robot<N> {
    /// Finger `i` (0 left, 1 right).
    pub fn finger(&self, i: usize) -> &RobotFinger {
        &self.model.fingers[i]
    }

    /// Whether the model's fingers have `N` joints each: the check a robot built by hand
    /// must pass.
    pub fn is_consistent(&self) -> bool {
        self.model.fingers.len() == 2
            && self.model.fingers.iter().all(|f| f.dof() == N && f.links.len() == N && N <= MAX_JOINTS)
    }
}

/// The most joints per finger the dynamics take (that of `waldo-robot`'s planar
/// Jacobian).
pub const MAX_JOINTS: usize = waldo_robot::MAX_JOINTS;

/// The true state of both fingers (the simulator's truth).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotState<const N: usize = 2> {
    pub q: [SVector<f64, N>; 2],
    pub qd: [SVector<f64, N>; 2],
}

/// The fingertip centre of finger `i` at joint angles `q`.
pub fn tip<const N: usize>(robot: &Robot<N>, i: usize, q: &SVector<f64, N>) -> Point2<f64> {
    robot.finger(i).tip(q.as_slice()).0
}

/// The 2 × N tip Jacobian (mm/rad) of finger `i`.
pub fn jacobian<const N: usize>(robot: &Robot<N>, i: usize, q: &SVector<f64, N>) -> SMatrix<f64, 2, N> {
    let c = robot.finger(i).jacobian(q.as_slice());
    SMatrix::<f64, 2, N>::from_fn(|r, k| c[k][r])
}

/// The joint-space mass matrix (kg·mm²) of a finger of uniform links.
pub fn mass_matrix<const N: usize>(robot: &Robot<N>, i: usize, q: &SVector<f64, N>) -> SMatrix<f64, N, N> {
    let f = robot.finger(i);
    let d = &robot.dynamics;
    let m = d.link_mass_kg;
    if N == 2 {
        let (l1, l2) = (f.links[0], f.links[1]);
        let (i1, i2) = (m * l1 * l1 / 12.0, m * l2 * l2 / 12.0);
        let (c1, c2) = (l1 / 2.0, l2 / 2.0);
        let cos2 = q[1].cos();
        let m11 = i1 + m * c1 * c1 + i2 + m * (l1 * l1 + c2 * c2 + 2.0 * l1 * c2 * cos2) + d.rotor_kg_mm2;
        let m12 = i2 + m * (c2 * c2 + l1 * c2 * cos2);
        let m22 = i2 + m * c2 * c2 + d.rotor_kg_mm2;
        let two = [[m11, m12], [m12, m22]];
        return SMatrix::<f64, N, N>::from_fn(|r, c| two[r][c]);
    }
    mass_matrix_of_links(robot, i, q)
}

/// [`mass_matrix`] link by link, for any number of joints.
fn mass_matrix_of_links<const N: usize>(robot: &Robot<N>, i: usize, q: &SVector<f64, N>) -> SMatrix<f64, N, N> {
    let f = robot.finger(i);
    let d = &robot.dynamics;
    let m = d.link_mass_kg;
    // Σ_k m J_kᵀ J_k + I_k j_kᵀ j_k over the links, J_k the Jacobian of link k's centre
    // (joint j ≤ k swings it about joint j), j_k = [1 … 1 0 …] of its angle.
    let mut out = SMatrix::<f64, N, N>::identity() * d.rotor_kg_mm2;
    let (joints, theta) = chain(f, q);
    for k in 0..N {
        let centre = joints[k] + Vector2::new(theta[k].cos(), theta[k].sin()) * (f.links[k] / 2.0);
        let inertia = m * f.links[k] * f.links[k] / 12.0;
        let col = |j: usize| {
            let r = centre - joints[j];
            Vector2::new(-r.y, r.x)
        };
        for a in 0..=k {
            for b in 0..=k {
                out[(a, b)] += m * col(a).dot(&col(b)) + inertia;
            }
        }
    }
    out
}

/// The joints' positions along a finger (`N + 1` points: every joint, then the tip) and
/// each link's absolute angle.
fn chain<const N: usize>(f: &RobotFinger, q: &SVector<f64, N>) -> ([Point2<f64>; MAX_JOINTS + 1], [f64; MAX_JOINTS]) {
    let mut p = [f.base; MAX_JOINTS + 1];
    let mut theta = [0.0; MAX_JOINTS];
    let mut a = f.base_angle;
    for k in 0..N {
        a += q[k];
        theta[k] = a;
        p[k + 1] = p[k] + Vector2::new(a.cos(), a.sin()) * f.links[k];
    }
    (p, theta)
}

/// The Coriolis and centrifugal terms c(q, q̇) (kg·mm²/s²); the plane is horizontal, so
/// no gravity.
pub fn bias<const N: usize>(robot: &Robot<N>, i: usize, q: &SVector<f64, N>, qd: &SVector<f64, N>) -> SVector<f64, N> {
    let f = robot.finger(i);
    let m = robot.dynamics.link_mass_kg;
    if N == 2 {
        let h = m * f.links[0] * (f.links[1] / 2.0) * q[1].sin();
        let two = [-h * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]), h * qd[0] * qd[0]];
        return SVector::<f64, N>::from_fn(|r, _| two[r]);
    }
    bias_of_links(robot, i, q, qd)
}

/// [`bias`] link by link, for any number of joints.
fn bias_of_links<const N: usize>(
    robot: &Robot<N>,
    i: usize,
    q: &SVector<f64, N>,
    qd: &SVector<f64, N>,
) -> SVector<f64, N> {
    let f = robot.finger(i);
    let m = robot.dynamics.link_mass_kg;
    // c = Σ_k m J_kᵀ a_k, a_k = J̇_k q̇ the centripetal acceleration of link k's centre.
    let (joints, theta) = chain(f, q);
    let mut rate = [0.0; MAX_JOINTS];
    let mut w = 0.0;
    for k in 0..N {
        w += qd[k];
        rate[k] = w;
    }
    let mut out = SVector::<f64, N>::zeros();
    let mut before = Vector2::zeros();
    for k in 0..N {
        let e = Vector2::new(theta[k].cos(), theta[k].sin());
        let a = before - e * (f.links[k] / 2.0 * rate[k] * rate[k]);
        before -= e * (f.links[k] * rate[k] * rate[k]);
        let centre = joints[k] + e * (f.links[k] / 2.0);
        for j in 0..=k {
            let r = centre - joints[j];
            out[j] += m * Vector2::new(-r.y, r.x).dot(&a);
        }
    }
    out
}

/// Kinetic energy ½ q̇ᵀ M q̇ of both fingers (J).
pub fn kinetic_energy<const N: usize>(robot: &Robot<N>, s: &RobotState<N>) -> f64 {
    (0..2).map(|i| 0.5 * s.qd[i].dot(&(mass_matrix(robot, i, &s.q[i]) * s.qd[i]))).sum::<f64>() * 1e-6
}

/// One semi-implicit Euler step of finger `i` under motor torques `tau` (N·mm) and a
/// contact force `f` (N) on the fingertip: (q, q̇, τ, f) ⇒ (q, q̇).
pub fn step_finger<const N: usize>(
    robot: &Robot<N>,
    s: &mut RobotState<N>,
    i: usize,
    tau: &SVector<f64, N>,
    f: &Vector2<f64>,
    dt: f64,
) {
    let (q, qd) = (s.q[i], s.qd[i]);
    let j = jacobian(robot, i, &q);
    let b = robot.dynamics.joint_friction;
    let gen = (tau - qd * b + j.transpose() * f) * NMM - bias(robot, i, &q, &qd);
    let m = mass_matrix(robot, i, &q);
    let qdd = if N == 2 {
        // M is symmetric positive definite: solve by its 2 × 2 inverse.
        let det = m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)];
        let two = [m[(1, 1)] * gen[0] - m[(0, 1)] * gen[1], m[(0, 0)] * gen[1] - m[(1, 0)] * gen[0]];
        SVector::<f64, N>::from_fn(|r, _| two[r] / det)
    } else {
        match m.cholesky() {
            Some(c) => c.solve(&gen),
            None => SVector::zeros(),
        }
    };
    s.qd[i] = qd + qdd * dt;
    s.q[i] = q + s.qd[i] * dt;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mass_matrix_is_positive_definite_and_jacobian_matches_differences() {
        let r = Robot::dexter();
        for k in 0..20 {
            let q = Vector2::new(-0.5 + 0.05 * k as f64, -1.2 + 0.06 * k as f64);
            for i in 0..2 {
                let m = mass_matrix(&r, i, &q);
                assert!(m[(0, 0)] > 0.0 && m.determinant() > 0.0);
                let j = jacobian(&r, i, &q);
                for c in 0..2 {
                    let mut dq = Vector2::zeros();
                    dq[c] = 1e-6;
                    let fd = (tip(&r, i, &(q + dq)) - tip(&r, i, &(q - dq))) / 2e-6;
                    assert!((j.column(c) - fd).norm() < 1e-5);
                }
            }
        }
    }

    /// The link-by-link M and c, which the three-joint robot uses, equal the two-link
    /// formulas on Dexter; on the explorer M is positive definite, its Jacobian matches
    /// differences, and c is the Christoffel form of M's derivatives (by differences):
    /// c_i = Σ_jk (∂M_ij/∂q_k − ½ ∂M_jk/∂q_i) q̇_j q̇_k.
    #[test]
    fn the_link_by_link_dynamics_agree_with_the_two_link_formulas_and_with_m() {
        let r = Robot::dexter();
        for k in 0..10 {
            let q = Vector2::new(-0.4 + 0.07 * k as f64, -1.1 + 0.09 * k as f64);
            let qd = Vector2::new(2.0 - 0.3 * k as f64, -1.5 + 0.4 * k as f64);
            for i in 0..2 {
                let (m, g) = (mass_matrix(&r, i, &q), mass_matrix_of_links(&r, i, &q));
                assert!((m - g).norm() < 1e-9 * m.norm(), "{m} {g}");
                let (b, c) = (bias(&r, i, &q, &qd), bias_of_links(&r, i, &q, &qd));
                assert!((b - c).norm() < 1e-9 * (1.0 + b.norm()), "{b} {c}");
            }
        }
        let e = Robot::explorer();
        assert!(e.is_consistent() && r.is_consistent());
        for k in 0..10 {
            let q = SVector::<f64, 3>::new(0.3 + 0.05 * k as f64, 0.6 - 0.04 * k as f64, -0.2 + 0.06 * k as f64);
            let qd = SVector::<f64, 3>::new(1.5, -2.0 + 0.3 * k as f64, 0.7);
            for i in 0..2 {
                let m = mass_matrix(&e, i, &q);
                assert!(m.cholesky().is_some() && (m - m.transpose()).norm() < 1e-12);
                let j = jacobian(&e, i, &q);
                let h = 1e-6;
                let mut dm = [SMatrix::<f64, 3, 3>::zeros(); 3];
                for c in 0..3 {
                    let mut dq = SVector::<f64, 3>::zeros();
                    dq[c] = h;
                    let fd = (tip(&e, i, &(q + dq)) - tip(&e, i, &(q - dq))) / (2.0 * h);
                    assert!((j.column(c) - fd).norm() < 1e-5);
                    dm[c] = (mass_matrix(&e, i, &(q + dq)) - mass_matrix(&e, i, &(q - dq))) / (2.0 * h);
                }
                let mut want = SVector::<f64, 3>::zeros();
                for a in 0..3 {
                    for b in 0..3 {
                        for c in 0..3 {
                            want[a] += (dm[c][(a, b)] - 0.5 * dm[a][(b, c)]) * qd[b] * qd[c];
                        }
                    }
                }
                let got = bias(&e, i, &q, &qd);
                assert!((got - want).norm() < 1e-5 * (1.0 + want.norm()), "{got} {want}");
            }
        }
    }

    #[test]
    fn a_free_three_joint_finger_conserves_energy_without_friction() {
        let mut r = Robot::explorer();
        r.dynamics.joint_friction = 0.0;
        let q = SVector::<f64, 3>::new(0.4, 0.8, -0.3);
        let qd = SVector::<f64, 3>::new(3.0, -4.0, 2.0);
        let mut s = RobotState { q: [q; 2], qd: [qd; 2] };
        let e0 = kinetic_energy(&r, &s);
        for _ in 0..20_000 {
            for i in 0..2 {
                step_finger(&r, &mut s, i, &SVector::zeros(), &Vector2::zeros(), 1e-5);
            }
        }
        let e1 = kinetic_energy(&r, &s);
        assert!((e1 - e0).abs() < 2e-3 * e0, "{e0} → {e1}");
    }

    #[test]
    fn a_free_finger_conserves_energy_without_friction() {
        let mut r = Robot::dexter();
        r.dynamics.joint_friction = 0.0;
        let mut s = RobotState { q: [Vector2::new(0.2, -0.8); 2], qd: [Vector2::new(3.0, -4.0); 2] };
        let e0 = kinetic_energy(&r, &s);
        for _ in 0..20_000 {
            for i in 0..2 {
                step_finger(&r, &mut s, i, &Vector2::zeros(), &Vector2::zeros(), 1e-5);
            }
        }
        let e1 = kinetic_energy(&r, &s);
        assert!((e1 - e0).abs() < 2e-3 * e0, "{e0} → {e1}");
    }
}
