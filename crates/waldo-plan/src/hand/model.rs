//! A multi-fingered robot hand for planning: a URDF [`TreeModel`] with its fingertips
//! named (thumb first), each fingertip a sphere of radius r whose centre is a fixed point
//! of the fingertip link, and the coordinates that move each finger.
//!
//! The fingertip sphere: its centre lies r behind the fingertip link's origin, along the
//! fingertip's last segment (from the finger's last movable joint to the fingertip link,
//! at the neutral configuration). For Allegro that is the tip mesh itself (a 12 mm
//! hemisphere whose centre is 12 mm behind `link_*_tip`); for LEAP and Shadow, whose tip
//! links mark the pad's end, it is waldo's approximation of the pad.
//!
//! Coordinates on the path of more than one finger (Shadow's wrist) belong to the palm:
//! they stay at the neutral configuration and no finger's inverse kinematics moves them.

use nalgebra::{Point3, Vector3};
use waldo_robot::{forward_kinematics, parse_urdf, read_urdf, RobotError, TreeData, TreeModel};

/// A hand that ships with waldo: its URDF (in the repository's `fixtures/robots`,
/// embedded in the program) and the fingertip links of dex-retargeting's DexPilot
/// configuration for it (`fixtures/retargeting/*_dexpilot.yml`, `finger_tip_link_names`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShippedHand {
    /// The short name (`allegro`, `leap`, `shadow`).
    pub name: &'static str,
    /// The URDF's `<robot name=..>`.
    pub urdf_name: &'static str,
    /// The URDF's path in the repository.
    pub urdf_path: &'static str,
    urdf: &'static str,
    /// Fingertip links, thumb first.
    pub tips: &'static [&'static str],
    /// The fingertip sphere's radius (mm).
    pub tip_radius_mm: f64,
}

/// The hands that ship with waldo.
pub const SHIPPED_HANDS: [ShippedHand; 3] = [
    ShippedHand {
        name: "allegro",
        urdf_name: "allegro_right",
        urdf_path: "fixtures/robots/allegro_hand/allegro_hand_right.urdf",
        urdf: include_str!("../../../../fixtures/robots/allegro_hand/allegro_hand_right.urdf"),
        tips: &["link_15.0_tip", "link_3.0_tip", "link_7.0_tip", "link_11.0_tip"],
        tip_radius_mm: 12.0,
    },
    ShippedHand {
        name: "leap",
        urdf_name: "leap_right",
        urdf_path: "fixtures/robots/leap_hand/leap_hand_right.urdf",
        urdf: include_str!("../../../../fixtures/robots/leap_hand/leap_hand_right.urdf"),
        tips: &["thumb_tip_head", "index_tip_head", "middle_tip_head", "ring_tip_head"],
        tip_radius_mm: 10.0,
    },
    ShippedHand {
        name: "shadow",
        urdf_name: "shadow_right",
        urdf_path: "fixtures/robots/shadow_hand/shadow_hand_right.urdf",
        urdf: include_str!("../../../../fixtures/robots/shadow_hand/shadow_hand_right.urdf"),
        tips: &["thtip", "fftip", "mftip", "rftip", "lftip"],
        tip_radius_mm: 9.0,
    },
];

impl ShippedHand {
    /// A shipped hand by its short name or its URDF's robot name.
    pub fn find(name: &str) -> Option<&'static ShippedHand> {
        SHIPPED_HANDS.iter().find(|h| h.name == name || h.urdf_name == name)
    }

    /// The hand, from the embedded URDF.
    pub fn hand(&self) -> Result<RobotHand, HandError> {
        let model = parse_urdf(self.urdf, self.urdf_path.as_ref())?;
        let tips: Vec<String> = self.tips.iter().map(|s| s.to_string()).collect();
        RobotHand::new(model, &tips, self.tip_radius_mm)
    }

    /// The hand's URDF file on this machine, beside its meshes: [`Self::urdf_path`]
    /// under the working folder, else under a folder holding the running program (a
    /// build inside the repository: `target/release/waldo`), else in the repository
    /// this waldo was built from. `None` when none has it (an installed waldo away from
    /// its sources): the hand itself is embedded, only its meshes are missing.
    pub fn urdf_file(&self) -> Option<std::path::PathBuf> {
        let rel = std::path::Path::new(self.urdf_path);
        let exe = std::env::current_exe().ok();
        let mut roots: Vec<std::path::PathBuf> = vec![std::path::PathBuf::from(".")];
        if let Some(exe) = &exe {
            roots.extend(exe.ancestors().skip(1).map(|d| d.to_path_buf()));
        }
        roots.push(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../.."));
        roots.into_iter().map(|r| r.join(rel)).find(|p| p.is_file())
    }
}

/// Why a hand could not be built.
#[derive(Debug, thiserror::Error)]
pub enum HandError {
    #[error(transparent)]
    Robot(#[from] RobotError),
    #[error("robot {robot}: {msg}")]
    Tips { robot: String, msg: String },
}

/// One finger: its fingertip link, the fingertip sphere's centre in that link's frame,
/// and the coordinates that move it (palm coordinates excluded).
#[derive(Debug, Clone, PartialEq)]
pub struct HandFinger {
    /// The fingertip link's name: the finger's name in programs and reports.
    pub name: String,
    pub link: usize,
    /// The fingertip sphere's centre in the fingertip link's frame (mm).
    pub centre: Point3<f64>,
    /// Indices into the configuration `q` ([`TreeModel::coords`]).
    pub coords: Vec<usize>,
}

/// A robot hand for planning (see the module docs).
#[derive(Debug, Clone)]
pub struct RobotHand {
    pub model: TreeModel,
    /// Thumb first.
    pub fingers: Vec<HandFinger>,
    /// The fingertip spheres' radius (mm).
    pub tip_radius: f64,
    /// The coordinates' ranges ([`TreeModel::coord_limits`]).
    pub limits: Vec<[f64; 2]>,
    /// The configuration the palm's coordinates keep and IK starts from.
    pub neutral: Vec<f64>,
}

/// The longest finger list the tracker's object model takes (thumb and four fingers).
pub const MAX_FINGERS: usize = 5;

impl RobotHand {
    /// A hand from its tree, its fingertip links (thumb first, 2 to 5 of them) and the
    /// fingertip radius (mm).
    pub fn new(model: TreeModel, tips: &[String], tip_radius: f64) -> Result<Self, HandError> {
        let bad = |msg: String| HandError::Tips { robot: model.name.clone(), msg };
        if !(2..=MAX_FINGERS).contains(&tips.len()) {
            return Err(bad(format!("{} fingertip links given; a hand needs 2 to {MAX_FINGERS}", tips.len())));
        }
        if !(tip_radius.is_finite() && tip_radius > 0.0 && tip_radius < 100.0) {
            return Err(bad(format!("the fingertip radius {tip_radius} mm is not between 0 and 100 mm")));
        }
        let neutral = model.neutral();
        let mut data = TreeData::new(&model);
        forward_kinematics(&model, &mut data, &neutral);
        let mut paths = Vec::new();
        for name in tips {
            let link = model.link(name).ok_or_else(|| bad(format!("no link `{name}`")))?;
            // The coordinates on the way from the root to the fingertip, and the last
            // movable joint's frame.
            let mut coords = Vec::new();
            let mut last_joint = None;
            let mut l = link;
            while let Some(j) = model.links[l].parent_joint {
                let joint = &model.joints[j];
                if let Some(d) = joint.drive {
                    coords.push(d.coord);
                    last_joint.get_or_insert(j);
                }
                l = joint.parent;
            }
            let Some(last) = last_joint else {
                return Err(bad(format!("the fingertip link `{name}` has no movable joint on its path")));
            };
            coords.reverse();
            coords.dedup();
            let tip_pose = data.link_poses[link];
            let along = tip_pose.translation.vector - data.joint_frames[last].translation.vector;
            if along.norm() < 1e-6 {
                return Err(bad(format!("the fingertip link `{name}` sits on its last joint's axis origin")));
            }
            let dir_local: Vector3<f64> = tip_pose.rotation.inverse() * along.normalize();
            paths.push((name.clone(), link, Point3::from(-dir_local * tip_radius), coords));
        }
        // Palm coordinates: on more than one finger's path.
        let shared = |c: usize| paths.iter().filter(|p| p.3.contains(&c)).count() > 1;
        let fingers: Vec<HandFinger> = paths
            .iter()
            .map(|(name, link, centre, coords)| HandFinger {
                name: name.clone(),
                link: *link,
                centre: *centre,
                coords: coords.iter().copied().filter(|c| !shared(*c)).collect(),
            })
            .collect();
        if let Some(f) = fingers.iter().find(|f| f.coords.len() < 2) {
            return Err(bad(format!(
                "finger `{}` has {} joint of its own; the planner needs 2 or more",
                f.name,
                f.coords.len()
            )));
        }
        let limits = model.coord_limits();
        Ok(RobotHand { model, fingers, tip_radius, limits, neutral })
    }

    /// A hand from a URDF file.
    pub fn read(path: &std::path::Path, tips: &[String], tip_radius: f64) -> Result<Self, HandError> {
        RobotHand::new(read_urdf(path)?, tips, tip_radius)
    }

    /// The robot's name (the URDF's).
    pub fn name(&self) -> &str {
        &self.model.name
    }

    /// The middle of each coordinate's range (the neutral value for an unbounded one).
    pub fn mid_range(&self) -> Vec<f64> {
        self.limits
            .iter()
            .zip(&self.neutral)
            .map(|([lo, hi], n)| if lo.is_finite() && hi.is_finite() { 0.5 * (lo + hi) } else { *n })
            .collect()
    }

    /// The fingertip sphere's centre of finger `k` at the configuration of the last
    /// forward kinematics in `data`.
    #[inline]
    pub fn tip(&self, data: &TreeData, k: usize) -> Point3<f64> {
        let f = &self.fingers[k];
        data.point(f.link, &f.centre)
    }

    /// Every movable joint's value (URDF order, mimic joints included) in the file's
    /// unit (rad, or metres for a prismatic joint), inside its URDF range exactly.
    pub fn joint_values(&self, q: &[f64], out: &mut Vec<f64>) {
        out.clear();
        for &j in &self.model.movable {
            let joint = &self.model.joints[j];
            out.push(joint.to_file_unit(joint.value(q)));
        }
    }

    /// The movable joints' names in URDF order: a program's `joints`.
    pub fn joint_names(&self) -> Vec<String> {
        self.model.movable.iter().map(|&j| self.model.joints[j].name.clone()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_hands_have_their_fingers_and_allegro_its_tip_sphere() {
        for h in SHIPPED_HANDS {
            let hand = h.hand().unwrap();
            assert_eq!(hand.name(), h.urdf_name);
            assert_eq!(hand.fingers.len(), h.tips.len());
            // Each finger moves by joints of its own, no two share one.
            for (a, fa) in hand.fingers.iter().enumerate() {
                for fb in &hand.fingers[a + 1..] {
                    assert!(fa.coords.iter().all(|c| !fb.coords.contains(c)), "{}", h.name);
                }
            }
        }
        let allegro = ShippedHand::find("allegro").unwrap().hand().unwrap();
        // The tip mesh of Allegro is a 12 mm hemisphere centred 12 mm behind the tip link.
        for f in &allegro.fingers {
            assert!((f.centre - Point3::new(0.0, 0.0, -12.0)).norm() < 1e-9, "{}: {}", f.name, f.centre);
            assert_eq!(f.coords.len(), 4);
        }
        // Shadow's wrist is the palm's: no finger moves it.
        let shadow = ShippedHand::find("shadow_right").unwrap().hand().unwrap();
        for w in ["WRJ1", "WRJ2"] {
            let c = shadow.model.coord(w).unwrap();
            assert!(shadow.fingers.iter().all(|f| !f.coords.contains(&c)));
        }
        assert!(ShippedHand::find("dexter").is_none());
    }

    #[test]
    fn bad_fingertips_are_named() {
        let h = ShippedHand::find("allegro").unwrap();
        let model = parse_urdf(h.urdf, h.urdf_path.as_ref()).unwrap();
        let e = RobotHand::new(model.clone(), &["link_15.0_tip".into(), "nope".into()], 12.0).unwrap_err();
        assert!(e.to_string().contains("no link `nope`"), "{e}");
        let e = RobotHand::new(model.clone(), &["link_15.0_tip".into()], 12.0).unwrap_err();
        assert!(e.to_string().contains("2 to 5"), "{e}");
        let e = RobotHand::new(model, &["link_15.0_tip".into(), "link_3.0_tip".into()], f64::NAN).unwrap_err();
        assert!(e.to_string().contains("radius"), "{e}");
    }
}
