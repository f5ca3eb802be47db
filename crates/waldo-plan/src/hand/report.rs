//! The figures of a multi-fingered plan and its simulated run, as `waldo plan` and
//! `waldo demo` print them (`--json`: this struct).

use nalgebra::Isometry3;
use serde::Serialize;
use waldo_scene::compare;

use super::execute::HandExecution;
use super::gait::GaitCause;
use super::model::RobotHand;
use super::HandPlan;

/// The human digits' names, thumb first.
const DIGITS: [&str; 5] = ["thumb", "index", "middle", "ring", "pinky"];

/// Position and rotation errors of an object motion: RMS and largest.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MotionErrors {
    /// Samples compared.
    pub samples: usize,
    pub rms_mm: f64,
    pub rms_rad: f64,
    pub max_mm: f64,
    pub max_rad: f64,
}

impl MotionErrors {
    /// `got` against `want`, sample by sample over the samples both have where `keep`.
    pub fn between(got: &[Isometry3<f64>], want: &[Isometry3<f64>], keep: &dyn Fn(usize) -> bool) -> Self {
        let idx: Vec<usize> = (0..got.len().min(want.len())).filter(|i| keep(*i)).collect();
        if idx.is_empty() {
            return MotionErrors { samples: 0, rms_mm: 0.0, rms_rad: 0.0, max_mm: 0.0, max_rad: 0.0 };
        }
        let g: Vec<_> = idx.iter().map(|&i| got[i]).collect();
        let w: Vec<_> = idx.iter().map(|&i| want[i]).collect();
        let e = compare(&g, &w);
        MotionErrors {
            samples: idx.len(),
            rms_mm: e.rms_all_mm,
            rms_rad: e.rms_rad,
            max_mm: e.max_mm,
            max_rad: e.max_rad,
        }
    }
}

/// One virtual finger: the robot finger and the human digits it stands for.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VirtualFingerReport {
    pub finger: String,
    pub human: Vec<String>,
}

/// A finger that could not follow.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DeviationReport {
    pub finger: String,
    pub from_t: f64,
    pub samples: usize,
}

/// A gait the plan makes (`waldo_plan::hand::gait`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GaitReport {
    pub finger: String,
    pub cause: GaitCause,
    /// When its share starts to fade out (or it starts to join) and when it lands on
    /// its new contact (s; its share then fades in, and the program's grasp event is
    /// where that ends).
    pub lift_t: f64,
    pub land_t: f64,
    /// How far its contact moved on the object (mm; `null` for a join from free space).
    pub moved_mm: Option<f64>,
    /// ε of the fingers that hold during the swing, and of the grasp after it.
    pub holding_epsilon: f64,
    pub landed_epsilon: f64,
}

/// A gait asked for and not made, and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SkippedGaitReport {
    pub finger: String,
    pub cause: GaitCause,
    pub lift_t: f64,
    pub reason: String,
}

/// The plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlanReport {
    pub robot: String,
    pub samples: usize,
    /// The grasping fingers (fingertip links), thumb first, and what each stands for.
    pub fingers: Vec<String>,
    pub virtual_fingers: Vec<VirtualFingerReport>,
    /// A finger no human digit maps to, added so that the others hold in force closure
    /// while one gaits.
    pub added_for_gaits: Option<String>,
    /// The chosen grasp's Ferrari–Canny ε at the start, and the virtual fingers' own
    /// grasp's (before the search moved any contact; `null` when it was not feasible).
    pub epsilon: f64,
    pub epsilon_initial: Option<f64>,
    /// Grasps tried and feasible; samples the chosen grasp carries with fixed contacts.
    pub candidates: usize,
    pub feasible: usize,
    pub carried_samples: usize,
    /// The balanced springs at the start: each finger's depth along the normal (mm) and
    /// the largest tangential / normal ratio friction must hold.
    pub depth_mm: Vec<f64>,
    pub friction_ratio: f64,
    /// The object's start in the robot's base frame (mm).
    pub object_start_mm: [f64; 3],
    /// Where the plan leaves the demonstration.
    pub deviating_samples: usize,
    pub deviation_first_t: Option<f64>,
    pub deviation_rms_mm: f64,
    pub deviation_rms_rad: f64,
    pub deviation_max_mm: f64,
    pub deviation_max_rad: f64,
    pub deviations: Vec<DeviationReport>,
    pub max_tip_miss_mm: f64,
    /// Samples whose rolling fixed point had not converged to 1e-7 mm.
    pub unconverged_rolls: usize,
    pub gaits: Vec<GaitReport>,
    pub skipped_gaits: Vec<SkippedGaitReport>,
    /// The two fingertips that come closest over the planned motion (any two of the
    /// hand's, in the grasp or not); `None` for a hand of one finger.
    pub closest_tips: Option<ClosestTips>,
    /// The smoothing of the tracked demonstration the plan follows: its window (s) and
    /// how far it moved the poses (RMS).
    pub smoothing: super::Smoothing,
}

/// Two fingertips at their closest: their gap beyond touching (centre distance − 2r, mm;
/// negative where the spheres overlap) and when.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClosestTips {
    pub fingers: [String; 2],
    pub gap_mm: f64,
    pub t: f64,
}

/// [`ClosestTips`] over the planned motion's configurations (`None` with fewer than two
/// fingers or no motion).
pub fn closest_tips(hand: &RobotHand, plan: &HandPlan) -> Option<ClosestTips> {
    let mut data = waldo_robot::TreeData::new(&hand.model);
    let n = hand.fingers.len();
    let mut best = (f64::INFINITY, 0, 1, 0);
    for (s, q) in plan.motion.q.iter().enumerate() {
        waldo_robot::forward_kinematics(&hand.model, &mut data, q);
        for a in 0..n {
            for b in a + 1..n {
                let gap = (hand.tip(&data, a) - hand.tip(&data, b)).norm() - 2.0 * hand.tip_radius;
                if gap < best.0 {
                    best = (gap, a, b, s);
                }
            }
        }
    }
    if !best.0.is_finite() {
        return None;
    }
    let t = plan.program.samples.get(best.3).map_or(0.0, |s| s.t);
    Some(ClosestTips {
        fingers: [hand.fingers[best.1].name.clone(), hand.fingers[best.2].name.clone()],
        gap_mm: best.0,
        t,
    })
}

/// The simulated run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunReport {
    pub samples_run: usize,
    pub dropped_at: Option<f64>,
    pub slides: usize,
    pub first_slide_t: Option<f64>,
    /// Fingers that stopped pushing while the program held them, with the time.
    pub lost: Vec<(String, f64)>,
    pub min_epsilon: f64,
    pub max_force_n: f64,
    /// The object's executed motion against the demonstration (carried into the
    /// robot's frame): over every sample, and over the samples where the plan follows.
    pub against_demonstration: MotionErrors,
    pub against_demonstration_where_followed: MotionErrors,
    pub against_plan: MotionErrors,
}

/// The program's run on the rapier physics engine (`waldo plan --rapier`, feature
/// `rapier`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DynamicReport {
    /// The object's mass (kg) and the physics step (ms).
    pub object_mass_kg: f64,
    pub physics_step_ms: f64,
    pub samples_run: usize,
    pub dropped_at: Option<f64>,
    /// Samples where a touching fingertip slid faster than the slip speed, the first
    /// one's time, the fastest slide (mm/s).
    pub slips: usize,
    pub first_slip_t: Option<f64>,
    pub max_slip_mm_s: f64,
    pub lost: Vec<(String, f64)>,
    pub max_force_n: f64,
    /// The object's motion against the plan's, and against the demonstration where the
    /// plan follows it.
    pub against_plan: MotionErrors,
    pub against_demonstration_where_followed: MotionErrors,
}

/// Both.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HandReport {
    pub plan: PlanReport,
    pub run: RunReport,
    /// The rapier run, when asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dynamic: Option<DynamicReport>,
}

/// The report of a plan and its run.
pub fn report(hand: &RobotHand, plan: &HandPlan, run: &HandExecution) -> HandReport {
    let name = |k: usize| hand.fingers[k].name.clone();
    let m = &plan.motion;
    let d = &m.deviation;
    let p = &plan.placed;
    let t = p.start.translation.vector;
    let time = |i: usize| plan.program.samples.get(i).map_or(0.0, |s| s.t);
    let plan_r = PlanReport {
        robot: hand.name().into(),
        samples: plan.program.samples.len(),
        fingers: p.grasp.fingers.iter().map(|&k| name(k)).collect(),
        virtual_fingers: plan
            .choice
            .virtual_fingers
            .iter()
            .map(|v| VirtualFingerReport {
                finger: name(v.robot),
                human: v.human.iter().map(|h| DIGITS[*h].into()).collect(),
            })
            .collect(),
        added_for_gaits: plan.choice.added_for_gaits.map(name),
        epsilon: p.epsilon,
        epsilon_initial: plan.choice.initial.map(|(e, _)| e),
        candidates: plan.choice.candidates,
        feasible: plan.choice.feasible,
        carried_samples: p.carried,
        depth_mm: p.balance.depths.clone(),
        friction_ratio: p.balance.friction_ratio,
        object_start_mm: [t.x, t.y, t.z],
        deviating_samples: d.samples_deviating,
        deviation_first_t: d.first_t,
        deviation_rms_mm: d.rms_mm,
        deviation_rms_rad: d.rms_rad,
        deviation_max_mm: d.max_mm,
        deviation_max_rad: d.max_rad,
        deviations: d
            .fingers
            .iter()
            .map(|f| DeviationReport { finger: f.finger.clone(), from_t: f.from_t, samples: f.samples })
            .collect(),
        max_tip_miss_mm: d.max_tip_miss_mm,
        unconverged_rolls: d.unconverged_rolls,
        gaits: m
            .gaits
            .iter()
            .map(|g| GaitReport {
                finger: name(g.finger),
                cause: g.cause,
                lift_t: time(g.lift),
                land_t: time(g.land),
                moved_mm: g.from.map(|f| (g.to - f).norm()),
                holding_epsilon: g.holding_epsilon,
                landed_epsilon: g.landed_epsilon,
            })
            .collect(),
        closest_tips: closest_tips(hand, plan),
        smoothing: plan.smoothing,
        skipped_gaits: m
            .skipped
            .iter()
            .map(|k| SkippedGaitReport {
                finger: name(k.window.finger),
                cause: k.window.cause,
                lift_t: time(k.window.lift),
                reason: k.reason.clone(),
            })
            .collect(),
    };
    let follows = |i: usize| m.follows.get(i).copied().unwrap_or(false);
    let run_r = RunReport {
        samples_run: run.poses.len(),
        dropped_at: run.dropped_at,
        slides: run.slides,
        first_slide_t: run.first_slide_t,
        lost: run.lost.clone(),
        min_epsilon: run.min_epsilon,
        max_force_n: run.max_force_n,
        against_demonstration: MotionErrors::between(&run.poses, &m.wanted, &|_| true),
        against_demonstration_where_followed: MotionErrors::between(&run.poses, &m.wanted, &follows),
        against_plan: MotionErrors::between(&run.poses, &m.planned, &|_| true),
    };
    HandReport { plan: plan_r, run: run_r, dynamic: None }
}
