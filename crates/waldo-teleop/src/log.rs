//! The servo log: one CSV row per tick (`docs/formats.md`), the header of
//! docs/formats.md, then a `hold` column (1 while the watchdog holds the robot).

use std::fmt::Write;

use nalgebra::{Point2, Vector2};

/// The log's header (docs/formats.md), then waldo's further column.
pub const HEADER: &str = "t,glove_t,cmd_left_x,cmd_left_y,cmd_right_x,cmd_right_y,pos_left_x,pos_left_y,pos_right_x,pos_right_y,force_left_x,force_left_y,force_right_x,force_right_y,render_thumb,render_middle,delivered_thumb,delivered_middle,hold";

/// One servo tick as logged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogRow {
    pub t: f64,
    pub glove_t: f64,
    pub cmd: [Point2<f64>; 2],
    pub pos: [Point2<f64>; 2],
    pub force: [Vector2<f64>; 2],
    /// Thumb (left fingertip), middle (right fingertip).
    pub render: [f64; 2],
    pub delivered: [f64; 2],
    pub hold: bool,
    /// The simulator's truth, for scoring an experiment (not in the CSV): the object's
    /// angle (rad, counter-clockwise; the knob's turn) and the net force of the two
    /// fingertips on the object (N).
    pub object_angle: f64,
    pub object_force: Vector2<f64>,
    /// The object's centre (mm, base frame).
    pub object_centre: Point2<f64>,
    /// Whether each fingertip touches the object (as the person sees it).
    pub touching: [bool; 2],
    /// The encoders' joint angles of each finger (rad), its first [`MAX_LOGGED_JOINTS`]
    /// joints, the rest 0 (not in the CSV: for the view).
    pub joints: [[f64; MAX_LOGGED_JOINTS]; 2],
}

/// The joints per finger a row keeps.
pub const MAX_LOGGED_JOINTS: usize = 3;

impl LogRow {
    /// Every number of the row, in column order.
    pub fn values(&self) -> [f64; 18] {
        [
            self.t,
            self.glove_t,
            self.cmd[0].x,
            self.cmd[0].y,
            self.cmd[1].x,
            self.cmd[1].y,
            self.pos[0].x,
            self.pos[0].y,
            self.pos[1].x,
            self.pos[1].y,
            self.force[0].x,
            self.force[0].y,
            self.force[1].x,
            self.force[1].y,
            self.render[0],
            self.render[1],
            self.delivered[0],
            self.delivered[1],
        ]
    }

    /// The monitor's force (Sec. 5.1.2.2): the mean of the two fingertips' sensed force
    /// magnitudes (N).
    pub fn display_force(&self) -> f64 {
        0.5 * (self.force[0].norm() + self.force[1].norm())
    }

    /// Whether every number is finite.
    pub fn is_finite(&self) -> bool {
        self.values().iter().all(|v| v.is_finite())
    }

    /// Append the row as a CSV line (times to the microsecond, the rest to 10⁻⁶).
    pub fn write_csv(&self, out: &mut String) {
        let v = self.values();
        let _ = write!(out, "{:.6},{:.6}", v[0], v[1]);
        for x in &v[2..] {
            let _ = write!(out, ",{x:.6}");
        }
        let _ = writeln!(out, ",{}", u8::from(self.hold));
    }
}
