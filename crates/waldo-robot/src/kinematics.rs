//! Forward kinematics and analytic frame Jacobians of a [`TreeModel`], as free functions
//! over (model, data) as in Pinocchio (`forwardKinematics`, `computeFrameJacobian`).
//!
//! A link's frame is its parent's, then the joint's origin, then the joint's motion:
//! ⁰T_child = ⁰T_parent · T_origin · M(q), with M a rotation about the axis by the
//! joint's value (revolute, continuous) or a translation along it (prismatic). The
//! Jacobian of a point p of a link, for coordinate i, sums over the movable joints j on
//! the link's path from the root that coordinate i drives (itself and its mimics, each
//! with its multiplier m_j):
//!
//! - revolute or continuous: m_j · [a_j × (p − o_j); a_j],
//! - prismatic: m_j · [a_j; 0],
//!
//! with a_j the joint's axis and o_j its origin in the root frame: the linear velocity of
//! p, then the link's angular velocity, per unit q̇_i.

use nalgebra::{Matrix6xX, Point3, Translation3, UnitQuaternion, Vector3};

use crate::tree::{JointKind, TreeData, TreeModel};

/// Every link's and joint's frame for the configuration `q` (one value per coordinate,
/// [`TreeModel::coords`]). Allocates nothing.
pub fn forward_kinematics(model: &TreeModel, data: &mut TreeData, q: &[f64]) {
    debug_assert_eq!(q.len(), model.dof());
    data.link_poses[model.root] = nalgebra::Isometry3::identity();
    for &j in &model.order {
        let joint = &model.joints[j];
        let parent = &data.link_poses[joint.parent];
        // ⁰T_parent · T_origin; most origins turn nothing, and then the product is a shift.
        let frame = if model.plain_origin[j] {
            let mut f = *parent;
            f.translation.vector += parent.rotation * joint.origin.translation.vector;
            f
        } else {
            parent * joint.origin
        };
        let pose = match joint.kind {
            JointKind::Fixed => frame,
            JointKind::Revolute | JointKind::Continuous => {
                let v = joint.value(q);
                data.joint_values[j] = v;
                let mut pose = frame;
                pose.rotation = frame.rotation * UnitQuaternion::from_axis_angle(&joint.axis, v);
                pose
            }
            JointKind::Prismatic => {
                let v = joint.value(q);
                data.joint_values[j] = v;
                frame * Translation3::from(joint.axis.into_inner() * v)
            }
        };
        data.joint_frames[j] = frame;
        data.link_poses[joint.child] = pose;
    }
}

/// The Jacobian (6 × dof: linear velocity of the point, then angular velocity of the
/// link, per unit coordinate rate, both in the root frame) of the point `local` (given in
/// the link's frame) of link `link`, at the configuration of the last
/// [`forward_kinematics`]. `out` must be 6 × dof; it is overwritten.
pub fn point_jacobian(model: &TreeModel, data: &TreeData, link: usize, local: &Point3<f64>, out: &mut Matrix6xX<f64>) {
    out.fill(0.0);
    let p = data.link_poses[link] * local;
    for &j in &model.chains[link] {
        let joint = &model.joints[j];
        let Some(drive) = joint.drive else { continue };
        let frame = &data.joint_frames[j];
        let a: Vector3<f64> = frame.rotation * joint.axis.into_inner();
        let (linear, angular) = match joint.kind {
            JointKind::Prismatic => (a, Vector3::zeros()),
            _ => (a.cross(&(p - Point3::from(frame.translation.vector))), a),
        };
        let mut col = out.column_mut(drive.coord);
        for k in 0..3 {
            col[k] += drive.multiplier * linear[k];
            col[3 + k] += drive.multiplier * angular[k];
        }
    }
}

/// [`point_jacobian`] of a link's origin.
pub fn link_jacobian(model: &TreeModel, data: &TreeData, link: usize, out: &mut Matrix6xX<f64>) {
    point_jacobian(model, data, link, &Point3::origin(), out);
}
