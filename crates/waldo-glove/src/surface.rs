//! The little surface geometry the scripted motions need: closest points and outward
//! normals of spheres and cylinders (the tracking crate has the full shape library with
//! curvature; this stays minimal and private).

use nalgebra::{Isometry3, Point3, Vector3};

use waldo_scene::Shape;

/// A surface the simulated fingertips touch, in the object frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Surface {
    Sphere {
        radius: f64,
    },
    /// Axis along the object's z; only the lateral surface is used for contacts.
    Cylinder {
        radius: f64,
        half_length: f64,
    },
}

impl Surface {
    pub(crate) fn of(shape: &Shape) -> Option<Surface> {
        match *shape {
            Shape::Sphere(s) => Some(Surface::Sphere { radius: s.radius }),
            Shape::Cylinder(c) => Some(Surface::Cylinder { radius: c.radius, half_length: c.half_length }),
            _ => None,
        }
    }

    /// The outward unit normal at the surface point nearest to `p` (object frame), and
    /// the signed distance of `p` from the surface (positive outside). For a cylinder the
    /// lateral surface is used (the caps are not contact surfaces in the scripts); `None`
    /// when the normal is undefined (p on the axis or at the centre).
    pub(crate) fn normal_and_distance(&self, p: &Point3<f64>) -> Option<(Vector3<f64>, f64)> {
        match *self {
            Surface::Sphere { radius } => {
                let d = p.coords;
                let n = d.norm();
                (n > 1e-12).then(|| (d / n, n - radius))
            }
            Surface::Cylinder { radius, .. } => {
                let d = Vector3::new(p.x, p.y, 0.0);
                let n = d.norm();
                (n > 1e-12).then(|| (d / n, n - radius))
            }
        }
    }

    /// Whether an object-frame point lies on the part of the surface contacts may use
    /// (within the cylinder's length).
    pub(crate) fn in_contact_band(&self, p: &Point3<f64>) -> bool {
        match *self {
            Surface::Sphere { .. } => true,
            Surface::Cylinder { half_length, .. } => p.z.abs() <= half_length,
        }
    }

    /// The point at distance `d` outside the surface along the outward normal `n` taken
    /// at the surface point with the given object-frame location parameters: for a sphere
    /// `n` alone fixes the point; for a cylinder `axial` is the z of the point.
    pub(crate) fn offset_point(&self, n: &Vector3<f64>, axial: f64, d: f64) -> Point3<f64> {
        match *self {
            Surface::Sphere { radius } => Point3::from(n * (radius + d)),
            Surface::Cylinder { radius, .. } => {
                let radial = Vector3::new(n.x, n.y, 0.0).normalize();
                Point3::from(radial * (radius + d) + Vector3::z() * axial)
            }
        }
    }
}

/// A surface placed in the base frame by an object pose.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Placed<'a> {
    pub surface: &'a Surface,
    pub pose: &'a Isometry3<f64>,
}

impl Placed<'_> {
    /// Outward normal (base frame) and signed distance of a base-frame point.
    pub(crate) fn normal_and_distance(&self, p: &Point3<f64>) -> Option<(Vector3<f64>, f64)> {
        let local = self.pose.inverse_transform_point(p);
        let (n, d) = self.surface.normal_and_distance(&local)?;
        Some((self.pose.rotation * n, d))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    #[test]
    fn sphere_and_cylinder_distances() {
        let s = Surface::Sphere { radius: 25.0 };
        let (n, d) = s.normal_and_distance(&Point3::new(0.0, 33.0, 0.0)).unwrap();
        assert!((d - 8.0).abs() < 1e-12 && (n - Vector3::y()).norm() < 1e-12);
        let c = Surface::Cylinder { radius: 3.5, half_length: 60.0 };
        let (n, d) = c.normal_and_distance(&Point3::new(-11.5, 0.0, 20.0)).unwrap();
        assert!((d - 8.0).abs() < 1e-12 && (n + Vector3::x()).norm() < 1e-12);
        let p = c.offset_point(&Vector3::new(0.0, 1.0, 0.0), 7.0, 8.0);
        assert_eq!(p, Point3::new(0.0, 11.5, 7.0));
        let pose =
            Isometry3::from_parts(Translation3::new(1.0, 2.0, 3.0), UnitQuaternion::from_euler_angles(0.3, -0.2, 0.1));
        let placed = Placed { surface: &s, pose: &pose };
        let q = pose * Point3::new(0.0, 0.0, 30.0);
        let (n, d) = placed.normal_and_distance(&q).unwrap();
        assert!((d - 5.0).abs() < 1e-12 && (n - pose.rotation * Vector3::z()).norm() < 1e-12);
    }
}
