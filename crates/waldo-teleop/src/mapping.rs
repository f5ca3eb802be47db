//! The mapping from the person's hand to the robot's fingertips (Sec. 5.1.1).
//!
//! A glove record goes through the calibrated hand model (its sensor model and forward
//! kinematics, `waldo-hand`) to the thumb and middle fingertips; the distance between
//! them is the distance between the robot's fingertip surfaces, mm for mm, the two
//! robot fingertips facing each other across the object along a horizontal line (the
//! thesis constrains the pinch to a line in the work plane), so that the robot's fingers
//! touch when the person's do. A zero offset, measured while the person touches thumb to
//! middle finger, takes out what the hand model gets wrong at contact (the thesis
//! recalibrated per user "so that the robot fingers are in contact when the user's
//! middle finger and thumb are in contact").
//!
//! [`MappingKind::Single`] is the stiffness test's mapping (Sec. 5.1.2.3): the middle
//! finger drives the right robot finger alone, its surface the thumb–middle distance
//! from the wall the object rests against; the left finger is parked.
//!
//! [`MappingKind::Roll`] is knob turning's (Sec. 5.2.4.2; the thesis's second set of
//! experiments uses the thumb and the index): the model-based mapping that the
//! calibrated hand makes possible. The robot's two fingertips follow the thumb and
//! index tips in the plane of the person's roll: their distance as above, their shear
//! past each other (the index tip's motion along the roll direction against the
//! thumb's) scaled so that the person's roll fills the robot's stroke, and their common
//! motion along the roll mm for mm. The roll's plane and scale come from the person showing both ends
//! of their roll ([`Mapping::calibrate_roll`]); the thesis customised the mapping per
//! subject "to best allow the robot fingers to follow the motions of the subject's
//! fingers".
//!
//! Every command is checked at this boundary: a distance that is not finite keeps the
//! previous command; distances are clamped to what the robot reaches within its joint
//! ranges.

use nalgebra::{Point2, Point3, Vector3};
use waldo_hand::{forward_kinematics_record, Finger, GloveRecord, HandData, HandModel};

/// The largest surface distance any mapping commands (mm).
pub const MAX_SEPARATION_MM: f64 = 160.0;

/// Which mapping.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MappingKind {
    /// Thumb–middle distance → fingertip surface distance, both fingers (the default).
    Distance,
    /// The middle finger drives the right fingertip against a wall (Sec. 5.1.2.3).
    Single,
    /// Thumb and index tips → both fingertips in the roll's plane (Sec. 5.2.4.2).
    Roll,
}

impl MappingKind {
    pub fn name(self) -> &'static str {
        match self {
            MappingKind::Distance => "distance",
            MappingKind::Single => "single",
            MappingKind::Roll => "roll",
        }
    }
}

/// The largest common motion of the two fingertips a roll mapping commands (mm).
pub const MAX_COMMON_MM: f64 = 10.0;
/// The widest surface distance the roll mapping commands (mm): room around a 50 mm knob.
pub const ROLL_MAX_OPEN_MM: f64 = 70.0;
/// The robot's stroke each way that the person's roll is scaled to (mm).
pub const ROLL_STROKE_MM: f64 = 20.0;

/// The roll's plane and scale under the calibrated hand ([`Mapping::calibrate_roll`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RollFrame {
    /// Across the pinch (thumb to index) and along the roll (the index's way), unit and
    /// square to each other.
    pub across: Vector3<f64>,
    pub along: Vector3<f64>,
    /// The shear at the middle of the roll.
    pub shear0: f64,
    /// The tips' midpoint where the person touches thumb to index and where they roll,
    /// with the distance across the pinch at each: the reference of the common motion,
    /// interpolated between the two by that distance (a person's pinch does not close
    /// about a fixed point).
    pub mid_touch: Point3<f64>,
    pub across_touch: f64,
    pub mid: Point3<f64>,
    pub across_roll: f64,
    /// Robot surface distance per hand distance across the pinch (from touching), so
    /// that the hand's roll separation is the knob's diameter.
    pub distance_gain: f64,
    /// Robot shear per hand shear, and the largest robot shear commanded (mm).
    pub gain: f64,
    pub max_shear: f64,
}

/// The mapping: the person's calibrated hand and where the robot works.
#[derive(Debug, Clone)]
pub struct Mapping {
    pub kind: MappingKind,
    pub hand: HandModel,
    /// The thumb–middle distance the hand model measures when they touch (mm).
    pub zero_mm: f64,
    /// The working line's height (mm) and the centre the fingertips close on (mm).
    pub line_y: f64,
    pub centre_x: f64,
    /// Single: the wall's x (mm), the right fingertip surface's zero.
    pub wall_x: f64,
    /// The robot's fingertip radius (mm).
    pub tip_radius: f64,
    /// The widest surface distance whose command both fingers reach within their joint
    /// ranges (mm; [`Mapping::fit_reach`]).
    pub max_mm: f64,
    /// The finger that opposes the thumb: the middle (Sec. 5.1), the index for the roll.
    pub opposing: Finger,
    /// The roll's frame, once calibrated.
    pub roll: Option<RollFrame>,
}

/// Both commanded fingertip centres (left, right).
pub type Command = [Point2<f64>; 2];

impl Mapping {
    /// The default mapping on the working line `line_y` about `centre_x`.
    pub fn new(hand: HandModel, tip_radius: f64, centre_x: f64, line_y: f64) -> Self {
        Mapping {
            kind: MappingKind::Distance,
            hand,
            zero_mm: 0.0,
            line_y,
            centre_x,
            wall_x: centre_x,
            tip_radius,
            max_mm: MAX_SEPARATION_MM,
            opposing: Finger::Middle,
            roll: None,
        }
    }

    /// The roll mapping about the knob's centre (`centre_x`, `line_y`).
    pub fn roll(hand: HandModel, tip_radius: f64, centre_x: f64, line_y: f64) -> Self {
        Mapping { kind: MappingKind::Roll, opposing: Finger::Index, ..Mapping::new(hand, tip_radius, centre_x, line_y) }
    }

    /// The thumb and opposing tips of a record under the hand model.
    fn tips(&self, data: &mut HandData, record: &GloveRecord) -> (Point3<f64>, Point3<f64>) {
        forward_kinematics_record(&self.hand, data, record);
        (data.tip(Finger::Thumb), data.tip(self.opposing))
    }

    /// The roll's frame from records of the person touching thumb to index and holding
    /// each end of their roll with the fingers as far apart as around the knob
    /// (`knob_mm` across): the along direction the difference of the two ends, the
    /// across direction their mean square to it; the distance scaled so that the roll's
    /// separation is the knob's diameter (the calibrated hand's lengths need not be
    /// right), the shear so that the person's roll is the robot's [`ROLL_STROKE_MM`]
    /// each way. `None` when the ends do not differ.
    pub fn calibrate_roll(
        &mut self,
        knob_mm: f64,
        touch: &[GloveRecord],
        minus: &[GloveRecord],
        plus: &[GloveRecord],
        robot: &waldo_robot::RobotModel,
    ) -> Option<RollFrame> {
        let mut data = HandData::new();
        let mut mean = |rs: &[GloveRecord]| -> Option<(Vector3<f64>, Vector3<f64>)> {
            let (mut d, mut m) = (Vector3::zeros(), Vector3::zeros());
            for r in rs {
                let (t, i) = self.tips(&mut data, r);
                d += i - t;
                m += (t.coords + i.coords) / 2.0;
            }
            let n = rs.len() as f64;
            (n > 0.0 && d.iter().chain(m.iter()).all(|v| v.is_finite())).then(|| (d / n, m / n))
        };
        let ((dm, mm), (dp, mp), (dt, mt)) = (mean(minus)?, mean(plus)?, mean(touch)?);
        // Along: the way the roll moves the index against the thumb; across: the rest of
        // their separation, square to it, so that rolling does not open the grip.
        let diff = dp - dm;
        let along = diff.try_normalize(1e-9)?;
        let sum = dp + dm;
        let across = (sum - along * sum.dot(&along)).try_normalize(1e-9)?;
        let half = diff.dot(&along) / 4.0;
        if half < 0.5 {
            return None;
        }
        let (across_touch, across_roll) = (dt.dot(&across), (dp + dm).dot(&across) / 2.0);
        if across_roll - across_touch < 1.0 {
            return None;
        }
        let mut frame = RollFrame {
            across,
            along,
            distance_gain: knob_mm / (across_roll - across_touch),
            shear0: (dp + dm).dot(&along) / 4.0,
            mid_touch: Point3::from(mt),
            across_touch,
            mid: Point3::from((mp + mm) / 2.0),
            across_roll,
            gain: ROLL_STROKE_MM / half,
            max_shear: ROLL_STROKE_MM,
        };
        // The roll opens no wider than it needs to around a knob; the widest shear, with
        // the fingertips anywhere in their common range and separation, that both
        // fingers reach.
        self.max_mm = self.max_mm.min(ROLL_MAX_OPEN_MM);
        let ok = |s: f64| {
            [0.0, self.max_mm / 2.0, self.max_mm].iter().all(|&d| {
                [-1.0, 1.0].iter().all(|&sg| {
                    [-1.0, 1.0].iter().all(|&oy| {
                        let c = self.roll_command(d, sg * s, oy * MAX_COMMON_MM);
                        robot.fingers.iter().zip(c.iter()).all(|(f, p)| f.reachable(*p))
                    })
                })
            })
        };
        let mut s = 0.0;
        while s + 0.5 <= ROLL_STROKE_MM * 1.5 && ok(s + 0.5) {
            s += 0.5;
        }
        frame.max_shear = s;
        self.roll = Some(frame);
        Some(frame)
    }

    /// The roll's command: surface distance `d` about the centre, shear `s` (the left
    /// fingertip +s along y, the right −s), common motion `oy` along y (mm).
    pub fn roll_command(&self, d: f64, s: f64, oy: f64) -> Command {
        let r = self.tip_radius;
        [
            Point2::new(self.centre_x - d / 2.0 - r, self.line_y + s + oy),
            Point2::new(self.centre_x + d / 2.0 + r, self.line_y - s + oy),
        ]
    }

    /// Limit the commanded distance to what `robot` reaches: the largest distance, in
    /// 0.5 mm steps from zero, up to which every command lies within the joint ranges.
    pub fn fit_reach(&mut self, robot: &waldo_robot::RobotModel) {
        let ok = |d: f64| {
            let c = self.command(d);
            robot.fingers.iter().zip(c.iter()).all(|(f, p)| f.reachable(*p))
        };
        let mut d = 0.0;
        while d + 0.5 <= MAX_SEPARATION_MM && ok(d + 0.5) {
            d += 0.5;
        }
        self.max_mm = d;
    }

    /// The distance of the thumb and the opposing finger of a record under the hand
    /// model (mm).
    pub fn hand_distance(&self, data: &mut HandData, record: &GloveRecord) -> f64 {
        let (t, o) = self.tips(data, record);
        (t - o).norm()
    }

    /// The robot surface distance for a hand distance, checked and clamped.
    pub fn surface_distance(&self, hand_mm: f64) -> Option<f64> {
        let d = hand_mm - self.zero_mm;
        d.is_finite().then(|| d.clamp(0.0, self.max_mm))
    }

    /// The fingertip command for a robot surface distance `d` (mm).
    pub fn command(&self, d: f64) -> Command {
        let r = self.tip_radius;
        match self.kind {
            MappingKind::Distance => [
                Point2::new(self.centre_x - d / 2.0 - r, self.line_y),
                Point2::new(self.centre_x + d / 2.0 + r, self.line_y),
            ],
            MappingKind::Single => {
                [Point2::new(self.wall_x - r - 5.0, self.line_y), Point2::new(self.wall_x + d + r, self.line_y)]
            }
            MappingKind::Roll => self.roll_command(d, 0.0, 0.0),
        }
    }

    /// A glove record to a fingertip command, or `None` when the record gives no finite
    /// distance (the caller keeps its previous command).
    pub fn map(&self, data: &mut HandData, record: &GloveRecord) -> Option<Command> {
        match (self.kind, self.roll) {
            (MappingKind::Roll, Some(f)) => {
                let (t, i) = self.tips(data, record);
                // The distance across the pinch: the shear does not open the grip.
                let d = (f.distance_gain * ((i - t).dot(&f.across) - f.across_touch)).clamp(0.0, self.max_mm);
                if !d.is_finite() {
                    return None;
                }
                let s = (f.gain * ((i - t).dot(&f.along) / 2.0 - f.shear0)).clamp(-f.max_shear, f.max_shear);
                let a = ((i - t).dot(&f.across) - f.across_touch) / (f.across_roll - f.across_touch);
                let reference = f.mid_touch + (f.mid - f.mid_touch) * a.clamp(0.0, 1.0);
                let m = Point3::from((t.coords + i.coords) / 2.0) - reference;
                // The index's way along the roll is the right fingertip's −y; the common
                // motion across the pinch is left out: the fingers close about the knob.
                let oy = (-m.dot(&f.along)).clamp(-MAX_COMMON_MM, MAX_COMMON_MM);
                (s.is_finite() && oy.is_finite()).then(|| self.roll_command(d, s, oy))
            }
            _ => self.surface_distance(self.hand_distance(data, record)).map(|d| self.command(d)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::operator::{Behaviour, Feel, Operator, OperatorSource};
    use std::sync::Arc;

    /// The roll mapping of a person whose calibrated hand is their true one: touching
    /// maps to fingertips on each other, the roll's separation to the knob's diameter,
    /// the two ends of the roll to the robot's full stroke each way (within the reach),
    /// the left fingertip up where the right goes down; the common motion stays small.
    #[test]
    fn the_roll_mapping_spans_the_knob_and_the_stroke() {
        let op = Operator::new(1001, Behaviour::Roll { target_n: 2.0, turn_rad: 6.3 }, true).unwrap();
        let hand = HandModel::new(op.wearer.profile);
        let robot = waldo_robot::RobotModel::dexter();
        let mut m = Mapping::roll(hand, 10.0, 0.0, 165.0);
        m.fit_reach(&robot);
        let mut src = OperatorSource::new(op, Arc::new(Feel::default()), 100.0, 1, false);
        let touch = src.touching_records(50);
        let [minus, plus] = src.roll_end_records(50);
        let f = m.calibrate_roll(50.0, &touch, &minus, &plus, &robot).expect("the ends differ");
        assert!(f.max_shear >= 15.0, "{f:?}");
        let mut data = HandData::new();
        let mean = |rs: &[GloveRecord], data: &mut HandData| {
            let cs: Vec<Command> = rs.iter().map(|r| m.map(data, r).unwrap()).collect();
            let n = cs.len() as f64;
            let avg = |k: usize| cs.iter().fold(nalgebra::Vector2::zeros(), |a, c| a + c[k].coords) / n;
            [avg(0), avg(1)]
        };
        let surface = |c: &[nalgebra::Vector2<f64>; 2]| c[1].x - c[0].x - 20.0;
        let t = mean(&touch, &mut data);
        assert!(surface(&t).abs() < 1.0, "touching: {t:?}");
        let (lo, hi) = (mean(&minus, &mut data), mean(&plus, &mut data));
        for c in [lo, hi] {
            assert!((surface(&c) - 50.0).abs() < 1.0, "rolling: {c:?}");
            assert!(((c[0].y + c[1].y) / 2.0 - 165.0).abs() < 1.0, "common motion: {c:?}");
        }
        let stroke = ROLL_STROKE_MM.min(f.max_shear);
        // The index reaching out (+b) drives the right fingertip down, the left up.
        assert!((hi[0].y - 165.0 - stroke).abs() < 1.0 && (hi[1].y - 165.0 + stroke).abs() < 1.0, "{hi:?}");
        assert!((lo[0].y - 165.0 + stroke).abs() < 1.0 && (lo[1].y - 165.0 - stroke).abs() < 1.0, "{lo:?}");
        // Fresh records (new sensor noise, not those it was calibrated on) map the same.
        let touch = src.touching_records(50);
        let [minus, plus] = src.roll_end_records(50);
        let t = mean(&touch, &mut data);
        assert!(surface(&t).abs() < 1.5, "touching, fresh: {t:?}");
        for c in [mean(&minus, &mut data), mean(&plus, &mut data)] {
            assert!((surface(&c) - 50.0).abs() < 1.5, "rolling, fresh: {c:?}");
            assert!(((c[0].y + c[1].y) / 2.0 - 165.0).abs() < 1.5, "common motion, fresh: {c:?}");
        }
    }
}
