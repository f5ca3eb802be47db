//! The grip squeeze: how far the measured (commanded) fingertips sit inside the true ones.
//!
//! A person grips what they hold: the pads deform, and the glove, which measures the
//! bones, sees fingertips a few millimetres inside the object. The tracker turns the
//! difference between commanded and current tips into spring forces k(d_comm − d_curr)
//! (Eq. 6-1, 6-2). For the true object pose to be the springs' equilibrium, the
//! squeeze must have zero net force and zero net moment. Squeezes along the chords
//! between pairs of fingertip points do (each pair is equal and opposite on one line);
//! a finger whose force is given (a pusher: along its normal, plus a tangential drag
//! while it slides) gets that force split onto its chords to two others, which is
//! possible when the force lies in the plane of the three fingertip points.
//!
//! A sliding finger's force is Coulomb's kinetic friction: on the edge of its friction
//! cone, tan ψ = μ (Eq. 6-3), its tangential part along the finger's motion over the
//! object. The holding fingers carry that drag with their pads (their commanded tips
//! shift sideways against it), so the object stays where it is.

use nalgebra::{Matrix3x2, Point3, Vector3};
use waldo_hand::Finger;

/// A squeeze of `mm` between two fingertips along the line joining their points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Chord {
    pub a: Finger,
    pub b: Finger,
    pub mm: f64,
}

/// A finger whose squeeze is `mm` along its inward normal (plus the drag that
/// [`squeeze`] is given), carried by its chords to two partner fingertips.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct NormalPush {
    pub finger: Finger,
    pub mm: f64,
    pub partners: [Finger; 2],
}

/// The commanded-minus-true displacement of every fingertip (thumb first), or an error
/// when a push cannot be carried by its partners: the three points and the pusher's
/// force not coplanar, or (without drag) a partner on the wrong side. `drag` is the
/// pusher's tangential displacement (mm, base frame; zero for a pure normal push).
pub(crate) fn squeeze(
    tips: &[Point3<f64>; 5],
    normals: &[Vector3<f64>; 5],
    chords: &[Chord],
    push: Option<NormalPush>,
    drag: Vector3<f64>,
) -> Result<[Vector3<f64>; 5], String> {
    let mut w = [Vector3::zeros(); 5];
    let mut add = |a: Finger, b: Finger, mm: f64| {
        let u = (tips[b.index()] - tips[a.index()]).normalize();
        w[a.index()] += u * mm;
        w[b.index()] -= u * mm;
    };
    for c in chords {
        if c.mm > 0.0 {
            add(c.a, c.b, c.mm);
        }
    }
    if let Some(p) = push {
        if p.mm > 0.0 {
            let f = p.finger.index();
            let want = -normals[f] * p.mm + drag;
            let u1 = (tips[p.partners[0].index()] - tips[f]).normalize();
            let u2 = (tips[p.partners[1].index()] - tips[f]).normalize();
            let m = Matrix3x2::from_columns(&[u1, u2]);
            let ab = (m.transpose() * m)
                .try_inverse()
                .map(|inv| inv * (m.transpose() * want))
                .ok_or_else(|| format!("the {} push has collinear partners", p.finger))?;
            let residual = (m * ab - want).norm();
            // With a drag a share may pull: what matters then is that each partner's
            // whole squeeze pushes inside its cone, which the callers check.
            let pulls = drag == Vector3::zeros() && (ab[0] < 0.0 || ab[1] < 0.0);
            if residual > 1e-6 * p.mm.max(1.0) || pulls {
                return Err(format!(
                    "the {}'s normal push cannot be carried by the {} and the {} (residual {residual:.2e} mm, shares {:.3}, {:.3})",
                    p.finger, p.partners[0], p.partners[1], ab[0], ab[1]
                ));
            }
            add(p.finger, p.partners[0], ab[0]);
            add(p.finger, p.partners[1], ab[1]);
        }
    }
    Ok(w)
}

/// The friction use of a squeeze on a contact: tan ψ = tangential / normal part
/// (Eq. 6-3); infinite when the squeeze does not push into the object.
pub(crate) fn tan_psi(w: &Vector3<f64>, normal: &Vector3<f64>) -> f64 {
    let push = -w.dot(normal);
    let tangential = (w + normal * push).norm();
    if push <= 0.0 {
        f64::INFINITY
    } else {
        tangential / push
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chords_and_pushes_balance() {
        let o = Point3::new(10.0, 20.0, 30.0);
        let n = |x: f64, y: f64, z: f64| Vector3::new(x, y, z).normalize();
        let mut normals = [Vector3::zeros(); 5];
        normals[0] = n(1.0, 0.0, 0.0);
        normals[1] = n(-0.5, 0.8, 0.0);
        normals[2] = n(-0.5, -0.8, 0.0);
        let mut tips = [o; 5];
        for i in 0..3 {
            tips[i] = o + normals[i] * 33.0;
        }
        let chords = [Chord { a: Finger::Thumb, b: Finger::Middle, mm: 2.0 }];
        let push = NormalPush { finger: Finger::Index, mm: 3.0, partners: [Finger::Thumb, Finger::Middle] };
        let w = squeeze(&tips, &normals, &chords, Some(push), Vector3::zeros()).unwrap();
        let f: Vector3<f64> = w.iter().sum();
        let m: Vector3<f64> = (0..5).map(|i| (tips[i] - o).cross(&w[i])).sum();
        assert!(f.norm() < 1e-12 && m.norm() < 1e-10, "{f} {m}");
        assert!(tan_psi(&w[1], &normals[1]) < 1e-9);
        assert!((-w[1].dot(&normals[1]) - 3.0).abs() < 1e-9);
        // A sliding pusher's drag in the plane: balanced, on the cone's edge.
        let t = Vector3::z().cross(&normals[1]) * 3.0;
        let w = squeeze(&tips, &normals, &chords, Some(push), t).unwrap();
        let f: Vector3<f64> = w.iter().sum();
        let m: Vector3<f64> = (0..5).map(|i| (tips[i] - o).cross(&w[i])).sum();
        assert!(f.norm() < 1e-12 && m.norm() < 1e-10, "{f} {m}");
        assert!((tan_psi(&w[1], &normals[1]) - 1.0).abs() < 1e-9);
        // Out of plane, the push cannot be carried.
        normals[1] = n(-0.5, 0.8, 0.3);
        tips[1] = o + normals[1] * 33.0;
        assert!(squeeze(&tips, &normals, &chords, Some(push), Vector3::zeros()).is_err());
    }
}
