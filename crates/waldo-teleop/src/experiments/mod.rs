//! The experiments of Sec. 5.1.2 and 5.2.4 as runnable protocols on simulated operators:
//! size discrimination ([`size`]), force regulation ([`force`]), stiffness
//! discrimination ([`stiffness`]), knob turning ([`knob`]) and block stacking
//! ([`stacking`], the arm of [`crate::scara`] carrying Dexter); [`timed`] is the
//! protocol and analysis of the timed tasks of Sec. 5.2.4 (twelve trials in the pattern
//! AAAA-BBBB-AA-BB, best runs, completion-time ratios with bootstrap intervals,
//! failures); [`person`] runs them with a person at the terminal. Each operator is a
//! simulated person ([`crate::operator`]) with their own hand, drawn from the seed, whose
//! glove is calibrated from their own pinches; every
//! trial is a full run of the loops on simulated time, and every decision is the
//! operator's, from what the operator perceives.

pub mod force;
pub mod knob;
pub mod person;
pub mod size;
pub mod stacking;
pub mod stiffness;
pub mod timed;

use std::sync::Arc;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use waldo_hand::{HandModel, HandProfile};

use crate::error::TeleopError;
use crate::impedance::STIFFNESS_N_PER_M;
use crate::log::LogRow;
use crate::loops::{run, RunOptions};
use crate::mapping::{Mapping, MappingKind};
use crate::object::{ObjectSpec, Shape};
use crate::operator::{Behaviour, Feel, Judgment, Operator, OperatorSource};
use crate::servo::Setup;
use crate::session::{set_zero, LINE_Y_MM, SIM_GLOVE_HZ};

/// Gravity (m/s²), for the experiments' objects.
pub const G_M_S2: f64 = 9.81;

/// The experiments by name.
pub const NAMES: [&str; 5] = ["size", "force", "stiffness", "stacking", "knob"];

/// One simulated operator: the hand seed and their calibrated hand.
pub struct Subject {
    pub seed: u64,
    pub hand: HandProfile,
}

impl Subject {
    /// Operator `k` of an experiment seeded `seed`.
    pub fn new(seed: u64, k: usize) -> Result<Self, TeleopError> {
        let s = seed.wrapping_mul(1000).wrapping_add(k as u64 + 1);
        let op = Operator::new(s, Behaviour::Size { target_n: 1.0 }, true).map_err(TeleopError::Options)?;
        Ok(Subject { seed: s, hand: op.calibrated_hand(s).map_err(TeleopError::Options)? })
    }
}

/// One trial's run: the operator's judgment and the servo rows (when `keep_rows`).
pub struct Trial {
    pub judgment: Judgment,
    pub rows: Vec<LogRow>,
}

/// Run one trial of `subject` on `object` for `seconds`, with a fresh stream of noise.
#[allow(clippy::too_many_arguments)]
pub fn trial(
    subject: &Subject,
    noise_seed: u64,
    object: ObjectSpec,
    behaviour: Behaviour,
    feedback: bool,
    mapping_kind: MappingKind,
    seconds: f64,
    keep_rows: bool,
) -> Result<Trial, TeleopError> {
    let op =
        Operator::new(subject.seed, behaviour, feedback).map_err(TeleopError::Options)?.with_noise_seed(noise_seed);
    let setup = Setup::dexter(Some(object), STIFFNESS_N_PER_M, feedback);
    let centre_x = object.position_mm.map_or(0.0, |p| p[0]);
    let mut mapping = Mapping::new(HandModel::new(subject.hand), setup.tip_radius(), centre_x, LINE_Y_MM);
    mapping.kind = mapping_kind;
    if let Shape::Block { width_mm, .. } = object.shape {
        mapping.wall_x = centre_x - width_mm / 2.0;
    }
    mapping.fit_reach(&setup.robot.model);
    let feel = Arc::new(Feel::default());
    let mut src = OperatorSource::new(op, feel.clone(), SIM_GLOVE_HZ, noise_seed, false);
    set_zero(&mut mapping, &mut src);
    let opts = RunOptions { seconds, seed: noise_seed, ..RunOptions::default() };
    let mut rows = Vec::new();
    run(&setup, &mapping, &mut src, Some(&feel), &opts, &mut |r| {
        if keep_rows {
            rows.push(*r)
        }
    })?;
    Ok(Trial { judgment: src.operator.judgment, rows })
}

/// A seeded generator for an experiment's random choices.
pub fn chooser(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed ^ 0xe4e4)
}

/// A fair coin.
pub fn coin(rng: &mut ChaCha8Rng) -> bool {
    rng.gen_bool(0.5)
}
