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
    let model = r.model.clone();
    let n = model.movable.len();
    let mut run = RetargetRun {
        joints: model.movable.iter().map(|&j| model.joints[j].name.clone()).collect(),
        values: Vec::with_capacity(frames.len() * n),
        us_per_frame: Vec::with_capacity(frames.len()),
        iterations: 0,
    };
    let mut values = Vec::with_capacity(n);
    let mut q = Vec::new();
    let mut violations = 0usize;
    for f in frames {
        let start = Instant::now();
        let out = r.retarget(f);
        q.clear();
        q.extend_from_slice(out);
        run.us_per_frame.push(start.elapsed().as_secs_f64() * 1e6);
        run.iterations += r.last_report.iterations;
        let q = if filtered { &q[..] } else { r.solution() };
        model.movable_values(q, &mut values);
        for (&j, v) in model.movable.iter().zip(&values) {
            let joint = &model.joints[j];
            let out = joint.to_file_unit(*v);
            if !(joint.file_lower <= out && out <= joint.file_upper && out.is_finite()) {
                violations += 1;
            }
            run.values.push(out);
        }
    }
    if violations > 0 {
        return Err(LimitViolations(violations));
    }
    Ok(run)
}
