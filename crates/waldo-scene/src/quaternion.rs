//! Reading an orientation quaternion [w, x, y, z] from a file: normalised whatever its
//! scale (a zero quaternion is an error). The algebra is nalgebra's; this adds only the
//! guard against overflow and underflow that a file's arbitrary scale needs.
//!
//! The squared norm of [1e160, 0, 0, 0] overflows to infinity and that of
//! [1e-170, 0, 0, 0] underflows to zero, so the components are first divided by the
//! largest magnitude among them (exact for that component, and it brings the norm into
//! [1, 2]); only a quaternion whose components are all zero is refused.

use nalgebra::{Quaternion, UnitQuaternion};

/// Why a quaternion read from a file is not a rotation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QuaternionError {
    /// A component is NaN or infinite.
    NotFinite,
    /// Every component is zero (±0).
    Zero,
}

/// The rotation of a non-zero quaternion [w, x, y, z] of any finite scale. A quaternion
/// that is already unit (to 4 ulp), e.g. one this project wrote, is kept bit for bit.
pub fn unit_quaternion(q: [f64; 4]) -> Result<UnitQuaternion<f64>, QuaternionError> {
    if !q.iter().all(|v| v.is_finite()) {
        return Err(QuaternionError::NotFinite);
    }
    let m = q.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    if m == 0.0 {
        return Err(QuaternionError::Zero);
    }
    let raw = Quaternion::new(q[0], q[1], q[2], q[3]);
    // A unit quaternion has its largest component in [1/2, 1]: its norm cannot overflow.
    if (0.5..=1.0).contains(&m) && (raw.norm() - 1.0).abs() <= 4.0 * f64::EPSILON {
        return Ok(UnitQuaternion::new_unchecked(raw));
    }
    // Scaled by its largest component, the norm lies in [1, 2].
    Ok(UnitQuaternion::new_normalize(raw / m))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn any_finite_scale_normalises() {
        let s = 0.5f64.sqrt();
        for scale in [1e-320, 1e-300, 1e-160, 1e-20, 1e-13, 1.0, 3.0, 1e20, 1e160, 1e200, 1e300, f64::MAX] {
            let u = unit_quaternion([scale, 0.0, 0.0, 0.0]).unwrap();
            assert_eq!(u.quaternion().coords, Quaternion::new(1.0, 0.0, 0.0, 0.0).coords, "{scale}");
            let u = unit_quaternion([scale, scale, 0.0, 0.0]).unwrap();
            assert!((u.w - s).abs() < 1e-15 && (u.i - s).abs() < 1e-15 && u.j == 0.0, "{scale}: {u:?}");
            assert!((u.quaternion().norm() - 1.0).abs() < 1e-15);
            let u = unit_quaternion([-scale, 0.0, 0.0, -scale]).unwrap();
            assert!((u.w + s).abs() < 1e-15 && (u.k + s).abs() < 1e-15, "{scale}: {u:?}");
        }
        // Already unit: kept as written.
        let q = [0.6, 0.0, 0.8, 0.0];
        let u = unit_quaternion(q).unwrap();
        assert_eq!([u.w, u.i, u.j, u.k], q);
    }

    #[test]
    fn only_all_zero_or_non_finite_is_refused() {
        assert_eq!(unit_quaternion([0.0, 0.0, 0.0, 0.0]), Err(QuaternionError::Zero));
        assert_eq!(unit_quaternion([-0.0, 0.0, -0.0, 0.0]), Err(QuaternionError::Zero));
        assert_eq!(unit_quaternion([1.0, f64::NAN, 0.0, 0.0]), Err(QuaternionError::NotFinite));
        assert_eq!(unit_quaternion([f64::INFINITY, 0.0, 0.0, 0.0]), Err(QuaternionError::NotFinite));
        assert!(unit_quaternion([0.0, 0.0, 0.0, 5e-324]).is_ok());
    }
}
