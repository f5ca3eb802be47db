//! A teleoperation run as the command line sets it up: the glove source, the person's
//! calibrated hand, the object, the feedback, the stiffness, the mapping.

use std::path::PathBuf;
use std::sync::Arc;

use waldo_device::port::SerialSpec;
use waldo_device::SerialGlove;
use waldo_glove::{GloveSource, Pacing, ReplaySource};
use waldo_hand::{HandData, HandModel, HandProfile};

use crate::error::TeleopError;
use crate::impedance::STIFFNESS_N_PER_M;
use crate::log::LogRow;
use crate::loops::{run, Report, RunOptions};
use crate::mapping::{Mapping, MappingKind};
use crate::object::{ObjectSpec, Shape};
use crate::operator::{Behaviour, Feel, Operator, OperatorSource};
use crate::robot::Robot;
use crate::servo::Setup;

/// The working line's height above Dexter's base (mm): the fingertips close along it
/// (Dexter's [`Robot::pinch_line_y`]).
pub const LINE_Y_MM: f64 = 150.0;
/// The simulated glove's rate (records/s; the thesis's 100 Hz position channel).
pub const SIM_GLOVE_HZ: f64 = 100.0;
/// How long an unplugged serial glove is waited for before the run ends, by default.
pub const SERIAL_RECONNECT: std::time::Duration = std::time::Duration::from_secs(30);
/// Records of the touching pinch averaged for the mapping's zero.
const ZERO_RECORDS: usize = 50;

/// The zero of the mapping (Sec. 5.1.1): the person touches thumb to middle finger, and
/// the mean distance the hand model measures becomes the robot's contact.
pub fn set_zero(mapping: &mut Mapping, src: &mut OperatorSource) {
    let touch = src.touching_records(ZERO_RECORDS);
    set_zero_from(mapping, &touch);
}

/// The zero of the mapping from records of the person touching thumb to the opposing
/// finger: their mean distance under the hand model (kept when not finite).
pub fn set_zero_from(mapping: &mut Mapping, touch: &[waldo_hand::GloveRecord]) {
    let mut data = HandData::new();
    let zero = touch.iter().map(|r| mapping.hand_distance(&mut data, r)).sum::<f64>() / touch.len().max(1) as f64;
    if zero.is_finite() && !touch.is_empty() {
        mapping.zero_mm = zero;
    }
}

/// Where the glove records come from (`--glove`).
#[derive(Debug, Clone, PartialEq)]
pub enum GloveChoice {
    /// The simulated wearer, who operates the robot (`sim[:SEED]`).
    Sim { seed: u64 },
    /// A glove recording, replayed at its own timing (`file:REC.csv`).
    File(PathBuf),
    /// A glove on a serial port (`serial:PATH[@BAUD]`, docs/devices.md).
    Serial(SerialSpec),
}

impl GloveChoice {
    /// Parse `sim[:SEED]`, `file:PATH` or `serial:PATH[@BAUD]`.
    pub fn parse(s: &str) -> Result<Self, String> {
        let (kind, rest) = match s.split_once(':') {
            Some((k, r)) => (k, Some(r)),
            None => (s, None),
        };
        match (kind, rest) {
            ("sim", None) => Ok(GloveChoice::Sim { seed: 1 }),
            ("sim", Some(r)) => r
                .parse()
                .map(|seed| GloveChoice::Sim { seed })
                .map_err(|_| format!("--glove sim:SEED needs a whole number, got `{r}`")),
            ("file", Some(p)) if !p.is_empty() => Ok(GloveChoice::File(p.into())),
            ("serial", Some(_)) => SerialSpec::parse(s).map(GloveChoice::Serial).map_err(|e| format!("--glove {e}")),
            _ => Err(format!("--glove expects sim[:SEED], file:REC.csv or serial:PATH[@BAUD], got `{s}`")),
        }
    }
}

/// The choices of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionOptions {
    pub glove: GloveChoice,
    /// How long an unplugged serial glove is waited for (the robot held meanwhile)
    /// before the run ends.
    pub reconnect: std::time::Duration,
    /// The person's calibrated hand; the default profile when absent.
    pub hand: Option<HandProfile>,
    pub object: Option<ObjectSpec>,
    pub feedback: bool,
    pub stiffness_n_per_m: f64,
    pub mapping: MappingKind,
    /// What the simulated person does.
    pub behaviour: Behaviour,
    pub run: RunOptions,
}

impl Default for SessionOptions {
    fn default() -> Self {
        SessionOptions {
            glove: GloveChoice::Sim { seed: 1 },
            reconnect: SERIAL_RECONNECT,
            hand: None,
            object: Some(ObjectSpec::rigid_block(75.0)),
            feedback: true,
            stiffness_n_per_m: STIFFNESS_N_PER_M,
            mapping: MappingKind::Distance,
            behaviour: Behaviour::Squeeze { target_n: 3.0, hold_s: 2.0 },
            run: RunOptions::default(),
        }
    }
}

/// A set-up run: what the servo reads, the mapping, the source; the robot's fingers
/// have `N` joints (Dexter 2, the Ch. 3 robot 3).
pub struct Session<const N: usize = 2> {
    pub setup: Setup<N>,
    pub mapping: Mapping,
    source: Box<dyn GloveSource + Send>,
    /// The simulated person, when the glove is `sim` (the source owns it while running).
    feel: Option<Arc<Feel>>,
    pub run: RunOptions,
}

impl Session<2> {
    /// Check the options and build the run on Dexter.
    pub fn new(o: &SessionOptions) -> Result<Self, TeleopError> {
        Session::with_robot(Robot::dexter(), o)
    }
}

impl<const N: usize> Session<N> {
    /// Check the options and build the run on `robot`.
    pub fn with_robot(robot: Robot<N>, o: &SessionOptions) -> Result<Self, TeleopError> {
        if !(o.stiffness_n_per_m > 0.0 && o.stiffness_n_per_m <= 5000.0) {
            return Err(TeleopError::Options(format!(
                "--impedance must be in (0, 5000] N/m, got {}",
                o.stiffness_n_per_m
            )));
        }
        let setup = Setup::new(robot, o.object, o.stiffness_n_per_m, o.feedback);
        let centre_x = o.object.and_then(|ob| ob.position_mm).map_or(0.0, |p| p[0]);
        let line_y = o.object.and_then(|ob| ob.position_mm).map_or(setup.robot.pinch_line_y, |p| p[1]);
        let operator = match &o.glove {
            GloveChoice::Sim { seed } => Some(
                Operator::new(*seed, o.behaviour, o.feedback)
                    .map_err(|e| TeleopError::Options(format!("the simulated wearer (seed {seed}): {e}")))?,
            ),
            _ => None,
        };
        // The person's calibrated hand: given, or for the simulated wearer calibrated from
        // its own pinches (Ch. 4); otherwise the default hand.
        let profile = match (&o.hand, &operator, &o.glove) {
            (Some(p), _, _) => *p,
            (None, Some(op), GloveChoice::Sim { seed }) => op.calibrated_hand(*seed).map_err(TeleopError::Options)?,
            _ => HandProfile::default(),
        };
        let mut mapping = Mapping::new(HandModel::new(profile), setup.tip_radius(), centre_x, line_y);
        mapping.kind = o.mapping;
        if o.mapping == MappingKind::Single {
            match o.object.map(|ob| ob.shape) {
                Some(Shape::Block { width_mm, .. }) => mapping.wall_x = centre_x - width_mm / 2.0,
                _ => return Err(TeleopError::Options("--mapping single needs a block against a wall".into())),
            }
        }
        mapping.fit_reach(&setup.robot.model);
        let (source, feel): (Box<dyn GloveSource + Send>, _) = match (&o.glove, operator) {
            (GloveChoice::Sim { seed }, Some(op)) => {
                let feel = Arc::new(Feel::default());
                let mut src = OperatorSource::new(op, feel.clone(), SIM_GLOVE_HZ, *seed, o.run.realtime);
                set_zero(&mut mapping, &mut src);
                (Box::new(src), Some(feel))
            }
            (GloveChoice::Sim { .. }, None) => unreachable!("the simulated wearer is made above"),
            (GloveChoice::File(path), _) => {
                let pacing = if o.run.realtime { Pacing::Recorded { speed: 1.0 } } else { Pacing::AsFastAsPossible };
                // Read whole first, as every glove CSV is: a bad row is an error naming
                // its line and column, and nothing is half-read.
                let rec = waldo_hand::GloveRecording::read(path)?;
                (Box::new(ReplaySource::from_recording(rec, &path.display().to_string(), pacing)), None)
            }
            // The driver's reader thread owns the port; the glove thread takes each record
            // as it arrives (Sec. 5.2.3), and the watchdog holds the robot when none comes:
            // through an unplug too, until the glove returns (within `reconnect`).
            (GloveChoice::Serial(spec), _) => (Box::new(SerialGlove::open_reconnecting(spec, o.reconnect)?), None),
        };
        Ok(Session { setup, mapping, source, feel, run: o.run })
    }

    /// Run it, each row to `sink`.
    pub fn run(&mut self, sink: &mut (dyn FnMut(&LogRow) + Send)) -> Result<Report, TeleopError> {
        run(&self.setup, &self.mapping, self.source.as_mut(), self.feel.as_deref(), &self.run, sink)
    }
}
