//! `waldo robot show`: a robot hand's kinematic tree, read from its URDF file.

use std::path::PathBuf;

use anyhow::Result;
use clap::Subcommand;
use serde_json::{json, Value};
use waldo_robot::{read_urdf, JointKind, TreeModel};

use crate::output::print_json;

#[derive(Subcommand)]
pub enum RobotCommand {
    /// The chains of a URDF hand: its joints (type, limits, mimic) and links.
    Show {
        /// The robot's URDF file.
        urdf: PathBuf,
        /// Print one JSON document.
        #[arg(long)]
        json: bool,
    },
}

pub fn robot(c: RobotCommand) -> Result<()> {
    match c {
        RobotCommand::Show { urdf, json } => {
            let m = read_urdf(&urdf)?;
            if json {
                print_json(&show_json(&m))
            } else {
                print_tree(&m)
            }
        }
    }
}

/// The limit as the file gives it, or null where there is none (a continuous joint).
fn limit(v: f64) -> Value {
    if v.is_finite() {
        json!(v)
    } else {
        Value::Null
    }
}

/// The `--json` document: name, root, the count of coordinates, the movable joints in
/// the file's order and every link.
pub fn show_json(m: &TreeModel) -> Value {
    let joints: Vec<Value> = m
        .movable
        .iter()
        .map(|&j| {
            let joint = &m.joints[j];
            json!({
                "name": joint.name,
                "type": joint.kind.name(),
                "lower": limit(joint.file_lower),
                "upper": limit(joint.file_upper),
                "mimic": joint.mimic.as_ref().map(|mm| json!({
                    "joint": mm.joint,
                    "multiplier": mm.multiplier,
                    "offset": mm.file_offset,
                })),
            })
        })
        .collect();
    json!({
        "name": m.name,
        "root": m.links[m.root].name,
        "dof": m.dof(),
        "joints": joints,
        "links": m.links.iter().map(|l| l.name.clone()).collect::<Vec<_>>(),
    })
}

/// The tree as text: each link under its parent, with the joint that carries it.
fn print_tree(m: &TreeModel) -> Result<()> {
    outln!("{} ({} degrees of freedom, {} links), root `{}`", m.name, m.dof(), m.links.len(), m.links[m.root].name)?;
    fn walk(m: &TreeModel, link: usize, depth: usize) -> Result<()> {
        for (ji, joint) in m.joints.iter().enumerate() {
            if joint.parent != link {
                continue;
            }
            let what = match joint.kind {
                JointKind::Fixed => "fixed".to_string(),
                JointKind::Continuous => "continuous".to_string(),
                k => {
                    let unit = if k == JointKind::Prismatic { "m" } else { "rad" };
                    format!("{} [{:.4}, {:.4}] {unit}", k.name(), joint.file_lower, joint.file_upper)
                }
            };
            let mimic = joint
                .mimic
                .as_ref()
                .map(|mm| format!(", mimics `{}` × {} + {}", mm.joint, mm.multiplier, mm.file_offset))
                .unwrap_or_default();
            let coord = m.coords.iter().position(|c| *c == ji).map(|c| format!(" q[{c}]")).unwrap_or_default();
            outln!("{}└ {} ({what}{mimic}){coord} → {}", "  ".repeat(depth), joint.name, m.links[joint.child].name)?;
            walk(m, joint.child, depth + 1)?;
        }
        Ok(())
    }
    walk(m, m.root, 0)
}
