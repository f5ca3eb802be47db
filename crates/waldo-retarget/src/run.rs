//! A whole sequence through a [`Retargeter`] (`waldo retarget`'s library side): every
//! movable joint of every frame in the URDF's own units, checked inside its limits.

use std::time::Instant;

use crate::human::HumanFrame;
use crate::retargeter::Retargeter;

/// A retargeted sequence.
#[derive(Debug, Clone, PartialEq)]
pub struct RetargetRun {
    /// The movable joints' names, in the URDF's order.
    pub joints: Vec<String>,
    /// Frame-major, `frames × joints.len()` values (rad, or m for a prismatic joint).
    pub values: Vec<f64>,
    /// Wall time of each frame's solve and filter (µs).
    pub us_per_frame: Vec<f64>,
    /// The solver's iterations over all frames.
    pub iterations: usize,
}

/// Joint values outside their URDF limits (or not finite): the whole run is refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0} joint values fell outside their limits: nothing written")]
pub struct LimitViolations(pub usize);

/// Retarget every frame in order; `filtered` false gives the optimiser's own solution
/// of each frame, without the low-pass filter.
pub fn retarget_frames(
    r: &mut Retargeter,
    frames: &[HumanFrame],
    filtered: bool,
) -> Result<RetargetRun, LimitViolations> {
    let m = &r.model;
    let mut run = RetargetRun {
        joints: m.movable.iter().map(|&j| m.joints[j].name.clone()).collect(),
        values: Vec::with_capacity(frames.len() * m.movable.len()),
        us_per_frame: Vec::with_capacity(frames.len()),
        iterations: 0,
    };
    run.iterations = retarget_frames_into(r, frames, filtered, &mut run.values, &mut run.us_per_frame)?;
    Ok(run)
}

/// [`retarget_frames`] appending to `values` and `us_per_frame` (a stream of calls
/// reuses them); returns the solver's iterations over the frames.
pub fn retarget_frames_into(
    r: &mut Retargeter,
    frames: &[HumanFrame],
    filtered: bool,
    values: &mut Vec<f64>,
    us_per_frame: &mut Vec<f64>,
) -> Result<usize, LimitViolations> {
    let mut joint_values = Vec::with_capacity(r.model.movable.len());
    let mut q = Vec::new();
    let (mut violations, mut iterations) = (0usize, 0usize);
    for f in frames {
        let start = Instant::now();
        let out = r.retarget(f);
        q.clear();
        q.extend_from_slice(out);
        us_per_frame.push(start.elapsed().as_secs_f64() * 1e6);
        iterations += r.last_report.iterations;
        let q = if filtered { &q[..] } else { r.solution() };
        let model = &r.model;
        model.movable_values(q, &mut joint_values);
        for (&j, v) in model.movable.iter().zip(&joint_values) {
            let joint = &model.joints[j];
            let out = joint.to_file_unit(*v);
            if !(joint.file_lower <= out && out <= joint.file_upper && out.is_finite()) {
                violations += 1;
            }
            values.push(out);
        }
    }
    if violations > 0 {
        return Err(LimitViolations(violations));
    }
    Ok(iterations)
}
