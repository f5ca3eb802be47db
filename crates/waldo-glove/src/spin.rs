//! The spin a two-digit hold cannot drive: the object's true motion while two
//! fingertips hold it (Sec. 6.3.1).

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

/// The motion over one integration substep [t, t + h] of an object held by two digits.
///
/// Two fingertips (spheres about their fingertip points) hold an object in every way but
/// one: turning it about the line through the two fingertip points keeps both at their
/// distance from the surface (a rotation about an axis through a point does not change
/// the point's distance from the object), so nothing the fingers do resists or causes
/// that spin, and a light object held so does not spin (the tracker's pose solve makes
/// the same choice for two contacts, Sec. 6.3.1). Over the substep the scripted
/// increment D(τ) = S(τ) S(t)⁻¹ keeps its rotation vector less the component along the
/// line (as it is at t), and moves the line's midpoint as the script does.
pub(crate) struct SpinFree {
    s0_inv: Isometry3<f64>,
    u: Vector3<f64>,
    mid: Point3<f64>,
    p0: Isometry3<f64>,
}

impl SpinFree {
    /// For fingertip points `a`, `b` and the pose `p0` at t; `None` when the scripted
    /// motion over the substep has no spin about their line to remove.
    pub(crate) fn new(
        scripted: &dyn Fn(f64) -> Isometry3<f64>,
        t: f64,
        h: f64,
        p0: &Isometry3<f64>,
        a: &Point3<f64>,
        b: &Point3<f64>,
    ) -> Option<Self> {
        let u = (b - a).try_normalize(1e-12)?;
        let s0_inv = scripted(t).inverse();
        if (scripted(t + h) * s0_inv).rotation.scaled_axis().dot(&u) == 0.0 {
            return None;
        }
        Some(SpinFree { s0_inv, u, mid: Point3::from((a.coords + b.coords) * 0.5), p0: *p0 })
    }

    /// The true pose at τ in the substep, from the scripted pose S(τ).
    pub(crate) fn at(&self, scripted_tau: &Isometry3<f64>) -> Isometry3<f64> {
        let d = scripted_tau * self.s0_inv;
        let phi = d.rotation.scaled_axis();
        let rot = UnitQuaternion::from_scaled_axis(phi - self.u * phi.dot(&self.u));
        let moved = d * self.mid;
        unit_rotation(Isometry3::from_parts(Translation3::from(moved.coords - rot * self.mid.coords), rot) * self.p0)
    }
}

/// The pose with its rotation renormalised (products of unit quaternions drift from
/// unit length by rounding, and the truth file keeps only unit ones bit for bit).
pub(crate) fn unit_rotation(p: Isometry3<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(p.translation, UnitQuaternion::new_normalize(p.rotation.into_inner()))
}
