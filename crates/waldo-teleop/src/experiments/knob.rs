//! Knob turning (Sec. 5.2.4.2, Figures 5-6, 5-7): the operator rolls a cylinder held in
//! two V-notched supports through a full clockwise turn with Dexter's two fingers, six
//! times with force feedback and six without, in the pattern of [`super::timed`].
//!
//! The knob is the thesis's 400 mm long, 50 mm diameter cylinder; waldo takes it to be
//! wood of 0.7 g/cm³ (0.55 kg: the thesis gives no mass), turning on its axis against the
//! supports' friction. Dexter hangs above it, its fingers pointing down, and the mapping
//! is the roll mapping of [`crate::mapping`]. A trial is done when the knob has turned
//! 360° clockwise, and fails when the fingers knock the knob out of its supports or when
//! it has not turned within [`LIMIT_S`]. The supports' notches have 45° walls, so the
//! knob stays while the fingers' net force F on it, with its weight W, still points into
//! the notch: F_up + |F_side| ≤ W; a load beyond that held for [`KNOCK_S`] lifts it out.

use std::f64::consts::TAU;
use std::sync::Arc;

use serde::Serialize;
use waldo_hand::HandModel;

use super::timed::{order, summarise, SubjectRuns, TimedSummary, TimedTrial};
use super::{chooser, coin, Subject};
use crate::error::TeleopError;
use crate::impedance::STIFFNESS_N_PER_M;
use crate::log::LogRow;
use crate::loops::{run as run_loops, RunOptions};
use crate::mapping::Mapping;
use crate::object::{ObjectSpec, Shape};
use crate::operator::{Behaviour, Feel, Operator, OperatorSource};
use crate::servo::Setup;
use crate::session::{set_zero, SIM_GLOVE_HZ};

/// The knob's radius (mm) and mass (kg).
pub const KNOB_RADIUS_MM: f64 = 25.0;
pub const KNOB_KG: f64 = 0.55;
/// The knob's axis above Dexter's base (mm): where its fingertips have most room to
/// roll it (Dexter's workspace; the thesis's hand was lowered onto it by the arm).
pub const KNOB_Y_MM: f64 = 165.0;
/// The grip the operator holds with feedback (N, felt).
pub const GRIP_N: f64 = 2.0;
/// A trial not done within this fails (s).
pub const LIMIT_S: f64 = 90.0;
/// A dislodging load held this long knocks the knob out of its supports (s).
pub const KNOCK_S: f64 = 0.03;
/// Records of each end of the roll shown for the mapping.
const ROLL_RECORDS: usize = 50;

/// The knob's weight (N).
pub fn knob_weight_n() -> f64 {
    KNOB_KG * super::G_M_S2
}

/// Whether a net finger force (base frame, N; the hand above the knob, its +y pointing
/// down) would lift the knob out of 45° notches against its weight.
pub fn dislodges(force: &nalgebra::Vector2<f64>) -> bool {
    -force.y + force.x.abs() > knob_weight_n()
}

/// The experimenter's watch over one trial: the full turn, the knob knocked out, how
/// far it turned and the largest fingertip force.
#[derive(Debug, Clone, Copy, Default)]
pub struct Judge {
    done: Option<f64>,
    knocked: Option<f64>,
    over_s: f64,
    /// The last row's time (s).
    last_t: f64,
    pub turned_rad: f64,
    pub max_force_n: f64,
}

impl Judge {
    /// One servo row (`dt` its period); `true` when the trial has just ended.
    pub fn see(&mut self, r: &LogRow, dt: f64) -> bool {
        self.turned_rad = self.turned_rad.max(-r.object_angle);
        self.last_t = r.t;
        self.max_force_n = self.max_force_n.max(r.force[0].norm()).max(r.force[1].norm());
        if self.done.is_some() || self.knocked.is_some() {
            return false;
        }
        if -r.object_angle >= TAU {
            self.done = Some(r.t);
            return true;
        }
        self.over_s = if dislodges(&r.object_force) { self.over_s + dt } else { 0.0 };
        if self.over_s >= KNOCK_S {
            self.knocked = Some(r.t);
            return true;
        }
        false
    }

    /// The trial's outcome.
    pub fn outcome(&self, feedback: bool) -> TimedTrial {
        match (self.done, self.knocked) {
            (Some(t), _) => TimedTrial::done(feedback, t),
            (None, Some(t)) => {
                TimedTrial::failed(feedback, format!("knocked the knob out of its supports at {t:.1} s"))
            }
            // The operator stopped before the limit, believing the turn done.
            (None, None) if self.last_t < LIMIT_S - 0.01 => TimedTrial::failed(
                feedback,
                format!(
                    "stopped at {:.1} s with the knob turned {:.0}°, short of a full turn",
                    self.last_t,
                    self.turned_rad.to_degrees()
                ),
            ),
            (None, None) => TimedTrial::failed(
                feedback,
                format!("not turned a full turn in {LIMIT_S} s ({:.0}°)", self.turned_rad.to_degrees()),
            ),
        }
    }
}

/// The knob (the 50 mm cylinder in its supports, above Dexter) and the set-up that
/// turns it: Dexter with the knob's inertia, and the roll mapping of `hand` about its
/// axis, within Dexter's reach (not yet calibrated to the person's roll).
pub fn knob_setup(feedback: bool, hand: waldo_hand::HandProfile) -> (Setup, Mapping) {
    let setup = knob_world(feedback);
    let mut mapping = Mapping::roll(HandModel::new(hand), setup.tip_radius(), 0.0, KNOB_Y_MM);
    mapping.fit_reach(&setup.robot.model);
    (setup, mapping)
}

/// The knob and Dexter alone, for a trial whose mapping is already calibrated.
pub fn knob_world(feedback: bool) -> Setup {
    let object = ObjectSpec {
        shape: Shape::Cylinder { radius_mm: KNOB_RADIUS_MM },
        position_mm: Some([0.0, KNOB_Y_MM]),
        against_wall: false,
    };
    let mut setup = Setup::dexter(Some(object), STIFFNESS_N_PER_M, feedback);
    setup.contact.cylinder_kg_mm2 = KNOB_KG * KNOB_RADIUS_MM * KNOB_RADIUS_MM / 2.0;
    setup
}

/// What one trial did, beside its time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct KnobRun {
    /// The knob's clockwise turn at the end (rad), the largest fingertip force (N).
    pub turned_rad: f64,
    pub max_force_n: f64,
}

/// One trial of `subject`: done in some seconds, or failed and why.
pub fn trial(subject: &Subject, noise_seed: u64, feedback: bool) -> Result<(TimedTrial, KnobRun), TeleopError> {
    let behaviour = Behaviour::Roll { target_n: GRIP_N, turn_rad: TAU };
    let op =
        Operator::new(subject.seed, behaviour, feedback).map_err(TeleopError::Options)?.with_noise_seed(noise_seed);
    let (setup, mut mapping) = knob_setup(feedback, subject.hand);
    let feel = Arc::new(Feel::default());
    let mut src = OperatorSource::new(op, feel.clone(), SIM_GLOVE_HZ, noise_seed, false);
    set_zero(&mut mapping, &mut src);
    let touch = src.touching_records(ROLL_RECORDS);
    let [minus, plus] = src.roll_end_records(ROLL_RECORDS);
    mapping.calibrate_roll(2.0 * KNOB_RADIUS_MM, &touch, &minus, &plus, &setup.robot.model).ok_or_else(|| {
        TeleopError::Options(format!(
            "operator {}: the ends of the roll do not differ under the calibrated hand",
            subject.seed
        ))
    })?;
    let opts = RunOptions { seconds: LIMIT_S, seed: noise_seed, end_with_source: true, ..RunOptions::default() };
    let mut judge = Judge::default();
    let ender = feel.clone();
    run_loops(&setup, &mapping, &mut src, Some(&feel), &opts, &mut |r| {
        if judge.see(r, setup.dt) {
            ender.end_task();
        }
    })?;
    let run = KnobRun { turned_rad: judge.turned_rad, max_force_n: judge.max_force_n };
    let t = judge.outcome(feedback);
    Ok((t, run))
}

/// The protocol on `operators` simulated operators: their runs and the analysis.
pub fn run(operators: usize, seed: u64) -> Result<(Vec<SubjectRuns>, TimedSummary), TeleopError> {
    let mut subjects = Vec::with_capacity(operators);
    for k in 0..operators {
        let subject = Subject::new(seed, k)?;
        let first_on = coin(&mut chooser(seed.wrapping_mul(7919).wrapping_add(k as u64)));
        let mut trials = Vec::with_capacity(super::timed::TRIALS);
        for (n, on) in order(first_on).into_iter().enumerate() {
            let noise = seed.wrapping_mul(104_729).wrapping_add((k * super::timed::TRIALS + n) as u64);
            trials.push(trial(&subject, noise, on)?.0);
        }
        subjects.push(SubjectRuns::new(k, first_on, trials));
    }
    let summary = summarise(&subjects, &mut chooser(seed ^ 0xb007));
    Ok((subjects, summary))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    /// The notch's rule by hand: the 5.4 N knob stays under a sideways push of 5 N, or an
    /// upward 3 N with 2 N sideways, and leaves under 6 N sideways or 3 N up with 3 N
    /// sideways; pushing down never lifts it.
    #[test]
    fn the_notches_hold_the_knob_against_its_weight() {
        let w = knob_weight_n();
        assert!((w - 5.3955).abs() < 1e-9);
        assert!(!dislodges(&Vector2::new(5.0, 0.0)));
        assert!(!dislodges(&Vector2::new(2.0, -3.0)));
        assert!(dislodges(&Vector2::new(6.0, 0.0)));
        assert!(dislodges(&Vector2::new(-3.0, -3.0)));
        assert!(!dislodges(&Vector2::new(0.0, 50.0)));
    }

    /// One operator turns the knob a full turn in both conditions, in strokes of the
    /// roll (each under about 2 rad, so at least four), within the time a person takes.
    #[test]
    fn an_operator_turns_the_knob_with_feedback_and_without() {
        let s = Subject::new(1, 0).unwrap();
        for feedback in [true, false] {
            let (t, run) = trial(&s, 3, feedback).unwrap();
            let secs = t.seconds.unwrap_or_else(|| panic!("feedback {feedback}: {t:?}"));
            assert!((8.0..45.0).contains(&secs), "feedback {feedback}: {secs} s");
            assert!(run.turned_rad >= TAU && run.turned_rad < TAU + 0.2, "{run:?}");
            // With feedback the grip is held near its 2 N; without, firmer.
            assert!(run.max_force_n < 25.0, "{run:?}");
        }
    }
}
