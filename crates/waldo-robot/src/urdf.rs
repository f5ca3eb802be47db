//! Reading a URDF file into a [`TreeModel`].
//!
//! The file is read by the `urdf-rs` crate. Before it, one pass over the XML tree checks
//! what urdf-rs would report without saying where, so that every fault is one line naming
//! its element (`joint `index_1`: …`): every `<link>` and `<joint>` named once; joint types
//! `revolute`, `continuous`, `prismatic` and `fixed` (the others are refused by name); a
//! `<parent>` and a `<child>`; numbers that are numbers; a `<limit>` on every revolute and
//! prismatic joint (its `effort` and `velocity`, which kinematics does not need, may be
//! left out). After it, the tree itself: one root (the one link that is no joint's child),
//! every link reachable from it, mimic joints naming a movable master, no mimic cycle.
//!
//! Attributes may be quoted with `"` or `'`; `origin` defaults to the identity, `axis` to
//! x, as the URDF standard says. Lengths are converted from metres to mm. Meshes are only
//! named, never opened: a missing mesh file is no error here.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};

use crate::error::RobotError;
use crate::tree::{Drive, Geometry, Joint, JointKind, Link, Mimic, TreeModel, Visual};

/// Metres to mm.
const MM: f64 = 1000.0;

/// Read a URDF file.
pub fn read_urdf(path: &Path) -> Result<TreeModel, RobotError> {
    let text = waldo_io::read_text(path)?;
    parse_urdf(&text, path)
}

/// Read URDF text; `path` names it in errors.
pub fn parse_urdf(text: &str, path: &Path) -> Result<TreeModel, RobotError> {
    parse_urdf_with(text, path, false)
}

/// The names of the six joints a free root adds (see [`parse_urdf_with`]).
pub const FREE_JOINT_NAMES: [&str; 6] = [
    "dummy_x_translation_joint",
    "dummy_y_translation_joint",
    "dummy_z_translation_joint",
    "dummy_x_rotation_joint",
    "dummy_y_rotation_joint",
    "dummy_z_rotation_joint",
];

/// [`parse_urdf`], with, when `free_root`, the hand's root carried by six joints that
/// let it move freely: prismatic along x, y, z (±5 m), then revolute about x, y, z
/// (±2π), named [`FREE_JOINT_NAMES`] (as retargeting tools that move the whole hand call
/// them).
pub fn parse_urdf_with(text: &str, path: &Path, free_root: bool) -> Result<TreeModel, RobotError> {
    let text = waldo_io::strip_bom(text);
    let err = |element: &str, msg: String| RobotError::Urdf { path: path.to_path_buf(), element: element.into(), msg };
    let mut root: xml::Element = text.parse().map_err(|e: xml::BuilderError| match e {
        xml::BuilderError::Parser(p) => err(&format!("line {}, column {}", p.line, p.col), p.msg.to_string()),
        xml::BuilderError::ImproperNesting => err("(XML)", "the elements are not properly nested".into()),
        xml::BuilderError::NoElement => err(
            &format!("line {} (the end of the text)", text.lines().count().max(1)),
            "no complete XML element: the file is empty, cut short, or not XML".into(),
        ),
    })?;
    if root.name != "robot" {
        return Err(err(&format!("<{}>", root.name), "the top element of a URDF file is <robot>".into()));
    }
    check_elements(&mut root, path)?;
    let mut robot = urdf_rs::read_from_string(&root.to_string())
        .map_err(|e| err("<robot>", waldo_io::one_line(&e).replace('\n', " ")))?;
    if free_root {
        add_free_root(&mut robot, path)?;
    }
    build(&robot, path)
}

/// Six joints and links in front of the root, as [`parse_urdf_with`] says.
fn add_free_root(robot: &mut urdf_rs::Robot, path: &Path) -> Result<(), RobotError> {
    let children: Vec<&str> = robot.joints.iter().map(|j| j.child.link.as_str()).collect();
    let Some(root) = robot.links.iter().find(|l| !children.contains(&l.name.as_str())).map(|l| l.name.clone()) else {
        return Err(RobotError::Urdf {
            path: path.to_path_buf(),
            element: "<robot>".into(),
            msg: "every link is some joint's child: the tree has no root".into(),
        });
    };
    let link_names: Vec<String> = ["x", "y", "z"]
        .iter()
        .map(|a| format!("dummy_{a}_translation_link"))
        .chain(["x", "y", "z"].iter().map(|a| format!("dummy_{a}_rotation_link")))
        .collect();
    let mut links: Vec<urdf_rs::Link> = link_names
        .iter()
        .map(|n| urdf_rs::Link { name: n.clone(), inertial: Default::default(), visual: vec![], collision: vec![] })
        .collect();
    let mut joints = Vec::new();
    for (i, name) in FREE_JOINT_NAMES.iter().enumerate() {
        let mut axis = [0.0; 3];
        axis[i % 3] = 1.0;
        let (joint_type, range) = if i < 3 {
            (urdf_rs::JointType::Prismatic, 5.0)
        } else {
            (urdf_rs::JointType::Revolute, 2.0 * std::f64::consts::PI)
        };
        joints.push(urdf_rs::Joint {
            name: name.to_string(),
            joint_type,
            origin: urdf_rs::Pose::default(),
            parent: urdf_rs::LinkName { link: link_names[i].clone() },
            child: urdf_rs::LinkName { link: if i < 5 { link_names[i + 1].clone() } else { root.clone() } },
            axis: urdf_rs::Axis { xyz: urdf_rs::Vec3(axis) },
            limit: urdf_rs::JointLimit { lower: -range, upper: range, ..Default::default() },
            calibration: None,
            dynamics: None,
            mimic: None,
            safety_controller: None,
        });
    }
    links.append(&mut robot.links);
    robot.links = links;
    joints.append(&mut robot.joints);
    robot.joints = joints;
    Ok(())
}

/// The name of an element for messages: `joint `j``, `link `l``.
fn label(e: &xml::Element) -> String {
    match e.get_attribute("name", None) {
        Some(n) => format!("{} `{n}`", e.name),
        None => format!("<{}>", e.name),
    }
}

/// `n` numbers separated by white space, all finite.
fn numbers(text: &str, n: usize) -> Result<Vec<f64>, String> {
    let v: Vec<&str> = text.split_whitespace().collect();
    if v.len() != n {
        return Err(format!("`{text}` is not {n} numbers"));
    }
    v.iter()
        .map(|s| match s.parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(x),
            _ => Err(format!("`{s}` in `{text}` is not a finite number")),
        })
        .collect()
}

/// The checks urdf-rs makes without naming the element, made here with its name; and the
/// `<limit>` attributes kinematics does not need, filled in.
fn check_elements(robot: &mut xml::Element, path: &Path) -> Result<(), RobotError> {
    let err = |element: String, msg: String| RobotError::Urdf { path: path.to_path_buf(), element, msg };
    let mut names: HashMap<(String, String), ()> = HashMap::new();
    for child in robot.children.iter_mut() {
        let xml::Xml::ElementNode(e) = child else { continue };
        if e.name != "link" && e.name != "joint" {
            continue;
        }
        let at = label(e);
        let Some(name) = e.get_attribute("name", None).map(str::to_string) else {
            return Err(err(at, "has no `name`".into()));
        };
        if names.insert((e.name.clone(), name.clone()), ()).is_some() {
            return Err(err(at, format!("a second {} of this name", e.name)));
        }
        let number_attr = |el: &xml::Element, attr: &str, n: usize| -> Result<(), RobotError> {
            match el.get_attribute(attr, None) {
                Some(v) => numbers(v, n).map(|_| ()).map_err(|m| err(at.clone(), format!("<{} {attr}>: {m}", el.name))),
                None => Ok(()),
            }
        };
        if e.name == "link" {
            for part in e.children.iter() {
                let xml::Xml::ElementNode(p) = part else { continue };
                if let Some(o) = p.get_child("origin", None) {
                    number_attr(o, "xyz", 3)?;
                    number_attr(o, "rpy", 3)?;
                }
            }
            continue;
        }
        let kind = e.get_attribute("type", None).unwrap_or("").to_string();
        match kind.as_str() {
            "revolute" | "continuous" | "prismatic" | "fixed" => {}
            "floating" | "planar" | "spherical" => {
                return Err(err(at, format!("type `{kind}` is not supported (revolute, continuous, prismatic, fixed)")))
            }
            "" => return Err(err(at, "has no `type`".into())),
            other => return Err(err(at, format!("unknown type `{other}` (revolute, continuous, prismatic, fixed)"))),
        }
        for end in ["parent", "child"] {
            match e.get_child(end, None).and_then(|p| p.get_attribute("link", None)) {
                Some(l) if !l.is_empty() => {}
                _ => return Err(err(at, format!("has no <{end} link=…>"))),
            }
        }
        if let Some(o) = e.get_child("origin", None) {
            number_attr(o, "xyz", 3)?;
            number_attr(o, "rpy", 3)?;
        }
        if let Some(a) = e.get_child("axis", None) {
            number_attr(a, "xyz", 3)?;
        }
        if let Some(m) = e.get_child("mimic", None) {
            if m.get_attribute("joint", None).map_or(true, str::is_empty) {
                return Err(err(at, "<mimic> names no `joint`".into()));
            }
            number_attr(m, "multiplier", 1)?;
            number_attr(m, "offset", 1)?;
        }
        let needs_limit = kind == "revolute" || kind == "prismatic";
        let limit = e.children.iter_mut().find_map(|c| match c {
            xml::Xml::ElementNode(l) if l.name == "limit" => Some(l),
            _ => None,
        });
        match limit {
            Some(l) => {
                for attr in ["lower", "upper", "effort", "velocity"] {
                    if let Some(v) = l.get_attribute(attr, None) {
                        numbers(v, 1).map_err(|m| err(at.clone(), format!("<limit {attr}>: {m}")))?;
                    }
                }
                if needs_limit && (l.get_attribute("lower", None).is_none() || l.get_attribute("upper", None).is_none())
                {
                    return Err(err(at, format!("a {kind} joint needs <limit lower=… upper=…>")));
                }
                for attr in ["effort", "velocity"] {
                    if l.get_attribute(attr, None).is_none() {
                        l.set_attribute(attr.into(), None, "0".into());
                    }
                }
            }
            None if needs_limit => return Err(err(at, format!("a {kind} joint needs <limit lower=… upper=…>"))),
            None => {}
        }
    }
    Ok(())
}

fn pose(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let [r, pi, y] = p.rpy.0;
    Isometry3::from_parts(
        Translation3::new(p.xyz[0] * MM, p.xyz[1] * MM, p.xyz[2] * MM),
        UnitQuaternion::from_euler_angles(r, pi, y),
    )
}

fn geometry(g: &urdf_rs::Geometry) -> Geometry {
    match g {
        urdf_rs::Geometry::Mesh { filename, scale } => {
            Geometry::Mesh { filename: filename.clone(), scale: scale.as_ref().map_or([1.0; 3], |s| s.0) }
        }
        urdf_rs::Geometry::Box { size } => Geometry::Box { size: size.0.map(|v| v * MM) },
        urdf_rs::Geometry::Cylinder { radius, length } => {
            Geometry::Cylinder { radius: radius * MM, length: length * MM }
        }
        urdf_rs::Geometry::Capsule { radius, length } => Geometry::Capsule { radius: radius * MM, length: length * MM },
        urdf_rs::Geometry::Sphere { radius } => Geometry::Sphere { radius: radius * MM },
    }
}

/// The model of a parsed file: indices, units, limits, the root, the order, the chains
/// and the mimic joints' drives.
fn build(robot: &urdf_rs::Robot, path: &Path) -> Result<TreeModel, RobotError> {
    let err = |element: String, msg: String| RobotError::Urdf { path: PathBuf::from(path), element, msg };
    if robot.links.is_empty() {
        return Err(err("<robot>".into(), "has no <link>".into()));
    }
    let links: Vec<Link> = robot
        .links
        .iter()
        .map(|l| Link {
            name: l.name.clone(),
            parent_joint: None,
            visuals: l
                .visual
                .iter()
                .map(|v| Visual { origin: pose(&v.origin), geometry: geometry(&v.geometry) })
                .collect(),
        })
        .collect();
    let mut links = links;
    let link_of: HashMap<&str, usize> = robot.links.iter().enumerate().map(|(i, l)| (l.name.as_str(), i)).collect();
    let mut joints = Vec::with_capacity(robot.joints.len());
    for (ji, j) in robot.joints.iter().enumerate() {
        let at = format!("joint `{}`", j.name);
        let find = |name: &str, end: &str| {
            link_of
                .get(name)
                .copied()
                .ok_or_else(|| err(at.clone(), format!("its {end} link `{name}` is not a <link> of the file")))
        };
        let (parent, child) = (find(&j.parent.link, "parent")?, find(&j.child.link, "child")?);
        if parent == child {
            return Err(err(at, "its parent and child are the same link".into()));
        }
        if let Some(other) = links[child].parent_joint {
            return Err(err(
                at,
                format!("link `{}` is already the child of joint `{}`", j.child.link, robot.joints[other].name),
            ));
        }
        links[child].parent_joint = Some(ji);
        let kind = match j.joint_type {
            urdf_rs::JointType::Revolute => JointKind::Revolute,
            urdf_rs::JointType::Continuous => JointKind::Continuous,
            urdf_rs::JointType::Prismatic => JointKind::Prismatic,
            urdf_rs::JointType::Fixed => JointKind::Fixed,
            _ => {
                return Err(err(at, "the joint type is not supported (revolute, continuous, prismatic, fixed)".into()))
            }
        };
        let axis = Vector3::from(j.axis.xyz.0);
        let axis = match Unit::try_new(axis, 1e-12) {
            Some(a) => a,
            None if kind == JointKind::Fixed => Vector3::x_axis(),
            None => return Err(err(at, "its <axis> is zero".into())),
        };
        let unit = if kind == JointKind::Prismatic { MM } else { 1.0 };
        let (file_lower, file_upper) = match kind {
            JointKind::Continuous => (f64::NEG_INFINITY, f64::INFINITY),
            JointKind::Fixed => (0.0, 0.0),
            _ => (j.limit.lower, j.limit.upper),
        };
        let (lower, upper) = (file_lower * unit, file_upper * unit);
        if lower > upper {
            return Err(err(at, format!("its <limit> lower {} is above upper {}", j.limit.lower, j.limit.upper)));
        }
        let mimic = j.mimic.as_ref().map(|m| Mimic {
            joint: m.joint.clone(),
            multiplier: m.multiplier.unwrap_or(1.0),
            offset: m.offset.unwrap_or(0.0) * unit,
            file_offset: m.offset.unwrap_or(0.0),
        });
        if mimic.is_some() && kind == JointKind::Fixed {
            return Err(err(at, "a fixed joint cannot mimic another".into()));
        }
        joints.push(Joint {
            name: j.name.clone(),
            kind,
            parent,
            child,
            origin: pose(&j.origin),
            axis,
            lower,
            upper,
            file_lower,
            file_upper,
            mimic,
            drive: None,
        });
    }
    let roots: Vec<usize> = (0..links.len()).filter(|&l| links[l].parent_joint.is_none()).collect();
    let root = match roots.as_slice() {
        [r] => *r,
        [] => return Err(err("<robot>".into(), "every link is some joint's child: the tree has no root".into())),
        [a, b, ..] => {
            return Err(err(
                "<robot>".into(),
                format!(
                    "two links are no joint's child (`{}` and `{}`): the tree needs one root",
                    links[*a].name, links[*b].name
                ),
            ))
        }
    };
    // Breadth first from the root: every joint after its parent link's joint.
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); links.len()];
    for (ji, j) in joints.iter().enumerate() {
        children[j.parent].push(ji);
    }
    let mut order = Vec::with_capacity(joints.len());
    let mut chains: Vec<Vec<usize>> = vec![Vec::new(); links.len()];
    let mut reached = vec![false; links.len()];
    reached[root] = true;
    let mut queue = std::collections::VecDeque::from([root]);
    while let Some(l) = queue.pop_front() {
        for &ji in &children[l] {
            let c = joints[ji].child;
            if reached[c] {
                continue;
            }
            reached[c] = true;
            order.push(ji);
            let mut chain = chains[l].clone();
            if joints[ji].kind.is_movable() {
                chain.push(ji);
            }
            chains[c] = chain;
            queue.push_back(c);
        }
    }
    if let Some(l) = reached.iter().position(|r| !r) {
        return Err(err(
            format!("link `{}`", links[l].name),
            format!("is not connected to the root `{}`", links[root].name),
        ));
    }
    // Coordinates, then the drives of the mimic joints (chains of mimics resolved).
    let movable: Vec<usize> = (0..joints.len()).filter(|&j| joints[j].kind.is_movable()).collect();
    let coords: Vec<usize> = movable.iter().copied().filter(|&j| joints[j].mimic.is_none()).collect();
    for (c, &j) in coords.iter().enumerate() {
        joints[j].drive = Some(Drive { coord: c, multiplier: 1.0, offset: 0.0 });
    }
    let joint_of: HashMap<String, usize> = joints.iter().enumerate().map(|(i, j)| (j.name.clone(), i)).collect();
    for &j in &movable {
        let (mut multiplier, mut offset, mut at) = (1.0, 0.0, j);
        let mut seen = vec![j];
        while let Some(m) = joints[at].mimic.clone() {
            let label = format!("joint `{}`", joints[j].name);
            let Some(&master) = joint_of.get(&m.joint) else {
                return Err(err(label, format!("mimics `{}`, which is not a joint of the file", m.joint)));
            };
            if !joints[master].kind.is_movable() {
                return Err(err(label, format!("mimics `{}`, a fixed joint", m.joint)));
            }
            if seen.contains(&master) {
                return Err(err(label, "its <mimic> chain comes back to itself".into()));
            }
            seen.push(master);
            // q_at = m·q_master + o, and q_j = multiplier·q_at + offset.
            offset += multiplier * m.offset;
            multiplier *= m.multiplier;
            at = master;
        }
        let coord = joints[at].drive.expect("the end of a mimic chain is a coordinate").coord;
        joints[j].drive = Some(Drive { coord, multiplier, offset });
    }
    let plain_origin = joints.iter().map(|j| j.origin.rotation == UnitQuaternion::identity()).collect();
    Ok(TreeModel { name: robot.name.clone(), links, joints, root, movable, coords, order, chains, plain_origin })
}
