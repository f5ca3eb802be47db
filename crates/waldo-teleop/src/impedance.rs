//! The impedance control law (Sec. 5.1.1: "an impedance control law which drives the
//! fingertips to a specified position", 525 N/m in the experiments), each fingertip on
//! its own:
//!
//!   f = K (x_cmd − x) − D ẋ,   τ = Jᵀ f, each motor clamped to its torque limit.
//!
//! The damping keeps the fingertip from ringing: D = 2ζ √K Λ^½, with Λ = (J M⁻¹ Jᵀ)⁻¹
//! the fingertip's operational-space inertia, so that each direction of the tip is a
//! mass–spring–damper with damping ratio ζ (1 by default, critical). J, M and so D are
//! the robot's kinematics, refreshed at 200 Hz (Sec. 5.2.3: "hand kinematics (mass
//! matrix, Jacobian) are updated at 200 Hz") as a [`Kinematics`] snapshot.
//!
//! With a fixed command, the law is passive for a finger of two joints: the energy
//! ½q̇ᵀMq̇ + ½K|x_cmd − x|² can only fall (the damping and the joint friction dissipate
//! it). The posture of a third joint, below, is a projected joint spring and is not
//! passive in general while the tip moves.
//!
//! A finger of three joints (the Ch. 3 robot) has one joint more than its fingertip's
//! position needs. The motion the fingertip does not see is held by a joint-space spring
//! and damper toward the posture the finger started in, acting only in the null space
//! of the tip: τ += Nᵀ (K_n (q_rest − q) − D_n q̇), Nᵀ = I − Jᵀ Λ J M⁻¹ (the dynamically
//! consistent projection, so that it exerts no force at the fingertip), with the gains
//! of [`Gains::posture`].

use nalgebra::{Matrix2, Point2, SMatrix, SVector, SymmetricEigen, Vector2};

use crate::robot::{jacobian, mass_matrix, Robot};

/// The default stiffness (N/m, Sec. 5.1.2.3).
pub const STIFFNESS_N_PER_M: f64 = 525.0;

/// The gains of the law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains {
    /// K (N/mm).
    pub stiffness: f64,
    /// ζ of the damping.
    pub damping_ratio: f64,
    /// The null-space posture's stiffness (N·mm/rad) and damping (N·mm·s/rad), for a
    /// finger with more joints than its tip needs.
    pub posture: [f64; 2],
}

impl Gains {
    /// K in N/m, critically damped; the posture 100 N·mm/rad, 3 N·mm·s/rad.
    pub fn new(stiffness_n_per_m: f64) -> Self {
        Gains { stiffness: stiffness_n_per_m * 1e-3, damping_ratio: 1.0, posture: [100.0, 3.0] }
    }
}

/// The 200 Hz kinematics of one finger: its Jacobian, mass matrix, damping matrix and the
/// null-space projection of joint torques (zero for a finger of two joints).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FingerKinematics<const N: usize = 2> {
    pub jacobian: SMatrix<f64, 2, N>,
    pub mass: SMatrix<f64, N, N>,
    /// D (N·s/mm).
    pub damping: Matrix2<f64>,
    /// Nᵀ = I − Jᵀ Λ J M⁻¹.
    pub null: SMatrix<f64, N, N>,
}

/// Both fingers' kinematics at one instant.
pub type Kinematics<const N: usize = 2> = [FingerKinematics<N>; 2];

/// J, M, D and Nᵀ of both fingers at the measured joint angles `q`: (q) ⇒ (J, M, D, Nᵀ).
pub fn kinematics<const N: usize>(robot: &Robot<N>, gains: &Gains, q: &[SVector<f64, N>; 2]) -> Kinematics<N> {
    let one = |i: usize| {
        let j = jacobian(robot, i, &q[i]);
        let m = mass_matrix(robot, i, &q[i]);
        let minv = m.try_inverse().unwrap_or_else(SMatrix::identity);
        // Λ⁻¹ = J M⁻¹ Jᵀ (1/kg); near a singularity an eigenvalue of Λ⁻¹ goes to zero,
        // its Λ to infinity: bounded at 1 kg.
        let inv = SymmetricEigen::new(j * minv * j.transpose());
        let mut sqrt_l = Matrix2::zeros();
        for k in 0..2 {
            let lam = 1.0 / inv.eigenvalues[k].max(1.0);
            let v = inv.eigenvectors.column(k);
            sqrt_l += v * v.transpose() * lam.sqrt();
        }
        // D = 2ζ √(K Λ): K in N/mm is 1000 kg/s²; the result in kg/s is 10⁻³ N·s/mm.
        let damping = sqrt_l * (2.0 * gains.damping_ratio * (gains.stiffness * 1e3).sqrt() * 1e-3);
        let null = if N > 2 {
            let lambda = (j * minv * j.transpose()).try_inverse().unwrap_or_else(Matrix2::zeros);
            SMatrix::<f64, N, N>::identity() - j.transpose() * lambda * j * minv
        } else {
            SMatrix::zeros()
        };
        FingerKinematics { jacobian: j, mass: m, damping, null }
    };
    [one(0), one(1)]
}

/// The posture a finger of more joints than its tip needs is held toward, and its
/// measured joints and joint velocities: (q_rest, q, q̇).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Posture<'a, const N: usize> {
    pub rest: &'a SVector<f64, N>,
    pub q: &'a SVector<f64, N>,
    pub qd: &'a SVector<f64, N>,
}

/// The law for one finger: commanded tip `cmd`, measured tip `x` and tip velocity `xd`
/// (and for a redundant finger its posture) ⇒ the motor torques (N·mm), clamped to the
/// torque limit.
pub fn torque<const N: usize>(
    robot: &Robot<N>,
    gains: &Gains,
    k: &FingerKinematics<N>,
    cmd: &Point2<f64>,
    x: &Point2<f64>,
    xd: &Vector2<f64>,
    posture: Posture<'_, N>,
) -> SVector<f64, N> {
    let f = (cmd - x) * gains.stiffness - k.damping * xd;
    let mut tau = k.jacobian.transpose() * f;
    if N > 2 {
        let [kn, dn] = gains.posture;
        tau += k.null * ((posture.rest - posture.q) * kn - posture.qd * dn);
    }
    let lim = robot.dynamics.torque_max_nmm;
    tau.map(|t| t.clamp(-lim, lim))
}
