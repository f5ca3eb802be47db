//! A robot hand as a kinematic tree (what a URDF file describes), Model and Data apart as
//! in Pinocchio: [`TreeModel`] is built once and never changes; [`TreeData`] holds every
//! frame of one evaluation and is reused, so a frame of retargeting or a servo tick
//! allocates nothing.
//!
//! Units inside: mm and rad (a URDF's metres are converted where it is read). A
//! configuration `q` has one value per *coordinate*: each movable joint that is not a
//! mimic joint, in the file's order ([`TreeModel::coords`]); a mimic joint follows its
//! master, q_mimic = multiplier · q_master + offset (chains of mimics resolved to the
//! coordinate at their root).

use nalgebra::{Isometry3, Point3, Unit, Vector3};

/// How a joint moves its child link.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// A rotation about the axis, within limits.
    Revolute,
    /// A rotation about the axis, without limits.
    Continuous,
    /// A translation along the axis (mm), within limits.
    Prismatic,
    /// No motion.
    Fixed,
}

impl JointKind {
    /// The URDF name of the joint type.
    pub fn name(self) -> &'static str {
        match self {
            JointKind::Revolute => "revolute",
            JointKind::Continuous => "continuous",
            JointKind::Prismatic => "prismatic",
            JointKind::Fixed => "fixed",
        }
    }

    /// Whether the joint moves at all.
    pub fn is_movable(self) -> bool {
        self != JointKind::Fixed
    }
}

/// A mimic joint's relation to its master: q = multiplier · q_master + offset.
#[derive(Debug, Clone, PartialEq)]
pub struct Mimic {
    /// The master joint's name, as the file gives it.
    pub joint: String,
    pub multiplier: f64,
    /// In the joint's own unit (rad, or mm for a prismatic joint).
    pub offset: f64,
    /// The offset as the file gives it (rad, or metres).
    pub file_offset: f64,
}

/// One joint of the tree.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    pub name: String,
    pub kind: JointKind,
    /// The parent and child link (indices into [`TreeModel::links`]).
    pub parent: usize,
    pub child: usize,
    /// The joint frame in the parent link's frame (the URDF `origin`, mm).
    pub origin: Isometry3<f64>,
    /// The unit axis of motion in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// The range of the joint's value (rad, or mm), `lower ≤ upper`; ±∞ for a continuous
    /// joint, 0 for a fixed one.
    pub lower: f64,
    pub upper: f64,
    /// The same range as the file gives it (rad, or metres for a prismatic joint), to
    /// hold values written in the file's unit inside it exactly.
    pub file_lower: f64,
    pub file_upper: f64,
    /// Its relation to its master, for a mimic joint.
    pub mimic: Option<Mimic>,
    /// The coordinate that drives it and the affine map from that coordinate's value to
    /// the joint's (1, 0 for a joint that is its own coordinate); `None` for a fixed one.
    pub drive: Option<Drive>,
}

/// The coordinate that drives a joint: value = multiplier · q[coord] + offset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drive {
    pub coord: usize,
    pub multiplier: f64,
    pub offset: f64,
}

impl Joint {
    /// A value of this joint in the file's unit (metres for a prismatic joint, else
    /// rad), inside the file's range exactly.
    pub fn to_file_unit(&self, v: f64) -> f64 {
        let v = if self.kind == JointKind::Prismatic { v / 1000.0 } else { v };
        v.clamp(self.file_lower, self.file_upper)
    }

    /// The joint's value for a configuration.
    #[inline]
    pub fn value(&self, q: &[f64]) -> f64 {
        match self.drive {
            Some(d) => d.multiplier * q[d.coord] + d.offset,
            None => 0.0,
        }
    }
}

/// How a link looks, for the viewer (not needed for kinematics).
#[derive(Debug, Clone, PartialEq)]
pub enum Geometry {
    /// A mesh file (as the URDF names it) and its scale.
    Mesh {
        filename: String,
        scale: [f64; 3],
    },
    /// Full sizes (mm).
    Box {
        size: [f64; 3],
    },
    Cylinder {
        radius: f64,
        length: f64,
    },
    Sphere {
        radius: f64,
    },
    Capsule {
        radius: f64,
        length: f64,
    },
}

/// One visual element of a link: a geometry placed in the link's frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Visual {
    pub origin: Isometry3<f64>,
    pub geometry: Geometry,
}

/// One link of the tree.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    pub name: String,
    /// The joint whose child it is (`None` for the root).
    pub parent_joint: Option<usize>,
    pub visuals: Vec<Visual>,
}

/// The immutable kinematic tree of a robot hand.
#[derive(Debug, Clone, PartialEq)]
pub struct TreeModel {
    pub name: String,
    pub links: Vec<Link>,
    /// Every joint, in the file's order.
    pub joints: Vec<Joint>,
    /// The root link: the one link that is no joint's child.
    pub root: usize,
    /// The movable joints in the file's order, mimic joints included: the columns of a
    /// joint trajectory.
    pub movable: Vec<usize>,
    /// The coordinates: the movable joints that are not mimic joints, in the file's
    /// order (`q[i]` is the value of joint `coords[i]`).
    pub coords: Vec<usize>,
    /// The joints in an order where every joint comes after the joint of its parent link.
    pub(crate) order: Vec<usize>,
    /// Per link, the movable joints on its path from the root, root first.
    pub(crate) chains: Vec<Vec<usize>>,
    /// Per joint, whether its origin turns nothing (a shift alone is cheaper to apply).
    pub(crate) plain_origin: Vec<bool>,
}

impl TreeModel {
    /// The number of coordinates (degrees of freedom).
    pub fn dof(&self) -> usize {
        self.coords.len()
    }

    /// A link's index by name.
    pub fn link(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    /// A joint's index by name.
    pub fn joint(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// The coordinate of a joint by name (`None` for a fixed or mimic joint, or no such
    /// joint).
    pub fn coord(&self, joint_name: &str) -> Option<usize> {
        let j = self.joint(joint_name)?;
        self.coords.iter().position(|c| *c == j)
    }

    /// The coordinates' ranges, `[lower, upper]` each: the joint's own, narrowed so that
    /// every mimic joint it drives stays within its range too.
    pub fn coord_limits(&self) -> Vec<[f64; 2]> {
        let mut lim: Vec<[f64; 2]> =
            self.coords.iter().map(|&j| [self.joints[j].lower, self.joints[j].upper]).collect();
        for j in &self.joints {
            let (Some(d), Some(_)) = (j.drive, &j.mimic) else { continue };
            if d.multiplier == 0.0 || !(j.lower.is_finite() || j.upper.is_finite()) {
                continue;
            }
            // lower ≤ m·q + o ≤ upper, solved for q.
            let (a, b) = ((j.lower - d.offset) / d.multiplier, (j.upper - d.offset) / d.multiplier);
            let (lo, hi) = if d.multiplier > 0.0 { (a, b) } else { (b, a) };
            let l = &mut lim[d.coord];
            l[0] = l[0].max(lo);
            l[1] = l[1].min(hi);
        }
        lim
    }

    /// The configuration where every coordinate is 0, or the middle of its range when 0
    /// is outside it.
    pub fn neutral(&self) -> Vec<f64> {
        self.coord_limits()
            .iter()
            .map(|[lo, hi]| {
                if (*lo..=*hi).contains(&0.0) {
                    0.0
                } else if lo.is_finite() && hi.is_finite() {
                    0.5 * (lo + hi)
                } else if lo.is_finite() {
                    *lo
                } else {
                    *hi
                }
            })
            .collect()
    }

    /// The values of every movable joint (mimic joints included, [`movable`](Self::movable)
    /// order) for a configuration, each inside its joint's range: a mimic joint's value
    /// is its master's image, moved by at most rounding onto its range.
    pub fn movable_values(&self, q: &[f64], out: &mut Vec<f64>) {
        out.clear();
        for &j in &self.movable {
            let joint = &self.joints[j];
            out.push(joint.value(q).clamp(joint.lower, joint.upper));
        }
    }
}

/// The frames of one configuration of a [`TreeModel`], reused from one evaluation to the
/// next.
#[derive(Debug, Clone)]
pub struct TreeData {
    /// Every link's frame in the root's frame.
    pub link_poses: Vec<Isometry3<f64>>,
    /// Every joint's frame (its origin, before its motion) in the root's frame: the joint
    /// axis there is `joint_frames[j].rotation * axis`.
    pub joint_frames: Vec<Isometry3<f64>>,
    /// Every joint's value (0 for a fixed joint).
    pub joint_values: Vec<f64>,
}

impl TreeData {
    /// A workspace for `model`.
    pub fn new(model: &TreeModel) -> Self {
        TreeData {
            link_poses: vec![Isometry3::identity(); model.links.len()],
            joint_frames: vec![Isometry3::identity(); model.joints.len()],
            joint_values: vec![0.0; model.joints.len()],
        }
    }

    /// A point given in a link's frame, in the root's frame.
    #[inline]
    pub fn point(&self, link: usize, local: &Point3<f64>) -> Point3<f64> {
        self.link_poses[link] * local
    }
}
