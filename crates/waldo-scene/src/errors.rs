//! The error of an object trajectory against another, row by row: the one measure that
//! the tracker's figures (Sec. 6.4, against the true motion), the plots and the robot's
//! simulated run (against the plan and the demonstration) all report.
//!
//! Absolute: the RMS over rows of the object centre's error per axis and in 3-D
//! ("all", the RMS of the distance), and the RMS of the rotation angle of q_truth⁻¹·q.
//! Motion from start (Sec. 6.4.1 measures "the relative motion of the object from its
//! starting location"): the same after removing the constant initial offset, i.e. on
//! the displacement p_k − p_0 against p*_k − p*_0 and the rotation R_k R_0⁻¹ against
//! R*_k R*_0⁻¹ (both in the base frame).

use nalgebra::Isometry3;

/// RMS and largest errors of an estimated trajectory against a reference.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TrajectoryErrors {
    pub rows: usize,
    /// Centre error per axis x, y, z (mm).
    pub rms_mm: [f64; 3],
    /// RMS of the 3-D centre distance (mm).
    pub rms_all_mm: f64,
    /// RMS rotation angle (rad).
    pub rms_rad: f64,
    /// The same for the motion from the start.
    pub motion_rms_mm: [f64; 3],
    pub motion_rms_all_mm: f64,
    pub motion_rms_rad: f64,
    /// Largest 3-D centre error and rotation error (absolute).
    pub max_mm: f64,
    pub max_rad: f64,
}

/// Compare `estimate` with `truth` row by row (the shorter length counts): the centre
/// error per axis and in 3-D, and the rotation angle of q_truth⁻¹·q, absolute and for the
/// motion from the first row.
pub fn compare(estimate: &[Isometry3<f64>], truth: &[Isometry3<f64>]) -> TrajectoryErrors {
    let n = estimate.len().min(truth.len());
    let mut e = TrajectoryErrors { rows: n, ..Default::default() };
    if n == 0 {
        return e;
    }
    let (e0, t0) = (estimate[0], truth[0]);
    let (mut sq, mut sq_m) = ([0.0; 3], [0.0; 3]);
    let (mut rot, mut rot_m) = (0.0, 0.0);
    for k in 0..n {
        let (a, b) = (&estimate[k], &truth[k]);
        let d = a.translation.vector - b.translation.vector;
        let dm = (a.translation.vector - e0.translation.vector) - (b.translation.vector - t0.translation.vector);
        for i in 0..3 {
            sq[i] += d[i] * d[i];
            sq_m[i] += dm[i] * dm[i];
        }
        e.max_mm = e.max_mm.max(d.norm());
        let ang = b.rotation.angle_to(&a.rotation);
        e.max_rad = e.max_rad.max(ang);
        rot += ang * ang;
        let ma = a.rotation * e0.rotation.inverse();
        let mb = b.rotation * t0.rotation.inverse();
        let angm = mb.angle_to(&ma);
        rot_m += angm * angm;
    }
    let nf = n as f64;
    e.rms_mm = sq.map(|s| (s / nf).sqrt());
    e.motion_rms_mm = sq_m.map(|s| (s / nf).sqrt());
    e.rms_all_mm = ((sq[0] + sq[1] + sq[2]) / nf).sqrt();
    e.motion_rms_all_mm = ((sq_m[0] + sq_m[1] + sq_m[2]) / nf).sqrt();
    e.rms_rad = (rot / nf).sqrt();
    e.motion_rms_rad = (rot_m / nf).sqrt();
    e
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn a_constant_offset_is_removed_from_the_motion_error() {
        let truth: Vec<_> = (0..10)
            .map(|k| Isometry3::new(Vector3::new(k as f64, 0.0, 0.0), Vector3::new(0.0, 0.01 * k as f64, 0.0)))
            .collect();
        let offset = Isometry3::new(Vector3::new(3.0, 4.0, 0.0), Vector3::zeros());
        let est: Vec<_> = truth.iter().map(|t| offset * t).collect();
        let e = compare(&est, &truth);
        assert!((e.rms_all_mm - 5.0).abs() < 1e-12 && (e.rms_mm[0] - 3.0).abs() < 1e-12);
        assert!(e.motion_rms_all_mm < 1e-12 && e.rms_rad < 1e-12 && e.motion_rms_rad < 1e-12);
    }
}
