//! The grasp: contacts on the object, their friction cones approximated by edges, and
//! the wrenches the edges exert on the object.
//!
//! Contact i at `p_i` with unit normal `n_i` (into the object) and friction μ has the
//! cone edges `f_ij = n_i + μ (cos(2πj/m) t1_i + sin(2πj/m) t2_i)`, j = 0..m−1, of unit
//! normal force; `t1_i = normalise(n_i × e)` for the coordinate axis e least aligned
//! with n_i (the smallest |n_i · e|, the first of x, y, z on a tie) and
//! `t2_i = n_i × t1_i`. Each edge exerts the wrench `(f_ij, (p_i − o) × f_ij / λ)` about
//! the origin `o`, the torque divided by the torque scale λ (mm) so that force and
//! torque have the same units. A soft-finger contact also resists a torsion about its
//! normal up to `γ` mm times the normal force: its edges come in pairs
//! `(f_ij, ((p_i − o) × f_ij ± γ n_i) / λ)`.

use nalgebra::{DMatrix, Vector3};

use crate::hull::Wrench;

/// How a contact transmits force.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ContactModel {
    /// A point contact with Coulomb friction.
    PointWithFriction,
    /// A soft finger: a point contact with friction that also resists a torsion about the
    /// normal of at most `torsion_mm` times the normal force.
    SoftFinger { torsion_mm: f64 },
}

/// A contact: where the finger touches and the surface normal there, pointing into the
/// object (unit length).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    pub point: Vector3<f64>,
    pub normal: Vector3<f64>,
}

/// A grasp: its contacts and how their wrenches are formed.
#[derive(Debug, Clone, PartialEq)]
pub struct Grasp {
    pub contacts: Vec<Contact>,
    /// μ, the same for every contact.
    pub friction: f64,
    /// m, the edges of each friction cone.
    pub cone_edges: usize,
    /// λ (mm): torques are divided by it.
    pub torque_scale: f64,
    /// The point torques are taken about (mm).
    pub origin: Vector3<f64>,
    pub model: ContactModel,
}

/// The default number of cone edges.
pub const DEFAULT_CONE_EDGES: usize = 8;

impl Grasp {
    /// A grasp of point contacts with friction, with the defaults: 8 cone edges, torques
    /// about the contacts' centroid, scaled by the largest distance of a contact from it
    /// (1 mm when every contact is at the centroid, where every torque is zero anyway).
    pub fn new(contacts: Vec<Contact>, friction: f64) -> Self {
        let origin = centroid(&contacts);
        let torque_scale = default_torque_scale(&contacts, &origin);
        Grasp {
            contacts,
            friction,
            cone_edges: DEFAULT_CONE_EDGES,
            torque_scale,
            origin,
            model: ContactModel::PointWithFriction,
        }
    }
}

/// The centroid of the contact points (the origin when there are none).
pub fn centroid(contacts: &[Contact]) -> Vector3<f64> {
    if contacts.is_empty() {
        return Vector3::zeros();
    }
    contacts.iter().map(|c| c.point).sum::<Vector3<f64>>() / contacts.len() as f64
}

/// The largest distance of a contact from `origin`, or 1 mm when it is 0.
pub fn default_torque_scale(contacts: &[Contact], origin: &Vector3<f64>) -> f64 {
    let r = contacts.iter().map(|c| (c.point - origin).norm()).fold(0.0, f64::max);
    if r > 0.0 {
        r
    } else {
        1.0
    }
}

/// The tangents `(t1, t2)` of a contact with unit normal `n`.
pub fn tangent_basis(n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let axes = [Vector3::x(), Vector3::y(), Vector3::z()];
    let mut k = 0;
    for i in 1..3 {
        if n[i].abs() < n[k].abs() {
            k = i;
        }
    }
    let t1 = n.cross(&axes[k]).normalize();
    let t2 = n.cross(&t1);
    (t1, t2)
}

/// Edge j of m of the friction cone of a contact with normal `n`: unit normal force.
pub fn cone_edge(n: &Vector3<f64>, t: &(Vector3<f64>, Vector3<f64>), mu: f64, j: usize, m: usize) -> Vector3<f64> {
    let a = std::f64::consts::TAU * j as f64 / m as f64;
    n + mu * (a.cos() * t.0 + a.sin() * t.1)
}

/// Wrenches per contact: m, or 2m for a soft finger.
pub fn wrenches_per_contact(g: &Grasp) -> usize {
    match g.model {
        ContactModel::PointWithFriction => g.cone_edges,
        ContactModel::SoftFinger { .. } => 2 * g.cone_edges,
    }
}

/// The primitive wrenches of every contact's cone edges, contact by contact, into `out`.
pub fn contact_wrenches(g: &Grasp, out: &mut Vec<Wrench>) {
    out.clear();
    let m = g.cone_edges;
    // Each angle's sine and cosine once for every contact (the edges are those of
    // `cone_edge` to the last bit).
    const TABLE: usize = 32;
    let angle = |j: usize| (std::f64::consts::TAU * j as f64 / m as f64).sin_cos();
    let mut table = [(0.0, 0.0); TABLE];
    for (j, e) in table.iter_mut().enumerate().take(m) {
        *e = angle(j);
    }
    for c in &g.contacts {
        let t = tangent_basis(&c.normal);
        let r = c.point - g.origin;
        for j in 0..m {
            let (sin, cos) = if j < TABLE { table[j] } else { angle(j) };
            let f = c.normal + g.friction * (cos * t.0 + sin * t.1);
            let tau = r.cross(&f) / g.torque_scale;
            match g.model {
                ContactModel::PointWithFriction => out.push([f.x, f.y, f.z, tau.x, tau.y, tau.z]),
                ContactModel::SoftFinger { torsion_mm } => {
                    let s = c.normal * (torsion_mm / g.torque_scale);
                    for sign in [1.0, -1.0] {
                        let t = tau + sign * s;
                        out.push([f.x, f.y, f.z, t.x, t.y, t.z]);
                    }
                }
            }
        }
    }
}

/// The grasp matrix G: the object wrench (force in N, torque in N·mm about the origin)
/// of the contact forces, three columns per contact in its frame (n, t1, t2), and a
/// fourth (the torsion about n) for a soft finger.
pub fn grasp_matrix(g: &Grasp) -> DMatrix<f64> {
    let per = match g.model {
        ContactModel::PointWithFriction => 3,
        ContactModel::SoftFinger { .. } => 4,
    };
    let mut m = DMatrix::zeros(6, per * g.contacts.len());
    for (i, c) in g.contacts.iter().enumerate() {
        let (t1, t2) = tangent_basis(&c.normal);
        let r = c.point - g.origin;
        for (k, d) in [c.normal, t1, t2].iter().enumerate() {
            let tau = r.cross(d);
            for a in 0..3 {
                m[(a, per * i + k)] = d[a];
                m[(3 + a, per * i + k)] = tau[a];
            }
        }
        if per == 4 {
            for a in 0..3 {
                m[(3 + a, per * i + 3)] = c.normal[a];
            }
        }
    }
    m
}

/// The manipulability of the hand–object system, `√det(A Aᵀ)` with `A = (Gᵀ)⁺ J`: the
/// volume of object twists (mm/s, rad/s about the origin) that unit joint velocities
/// make through contacts that neither slip nor separate. `j_hand` maps the joint
/// velocities to the contact points' velocities, in the same contact frames and order as
/// the columns of `g`. Zero when the hand cannot move the object in every direction.
pub fn manipulability(g: &DMatrix<f64>, j_hand: &DMatrix<f64>) -> f64 {
    if g.ncols() != j_hand.nrows() || g.nrows() != 6 {
        return 0.0;
    }
    let Ok(gt_pinv) = g.transpose().pseudo_inverse(1e-12) else { return 0.0 };
    let a = gt_pinv * j_hand;
    let d = (&a * a.transpose()).determinant();
    if d > 0.0 && d.is_finite() {
        d.sqrt()
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tangents_are_orthonormal_and_follow_the_least_aligned_axis() {
        for n in [
            Vector3::z(),
            Vector3::new(1.0, 2.0, -0.5).normalize(),
            -Vector3::x(),
            Vector3::new(1.0, 1.0, 0.0).normalize(),
        ] {
            let (t1, t2) = tangent_basis(&n);
            assert!(t1.dot(&n).abs() < 1e-15 && t2.dot(&n).abs() < 1e-15 && t1.dot(&t2).abs() < 1e-15);
            assert!((t1.norm() - 1.0).abs() < 1e-15 && (t2.norm() - 1.0).abs() < 1e-15);
        }
        // n = z: x and y tie at 0; x comes first: t1 = z × x = y.
        let (t1, t2) = tangent_basis(&Vector3::z());
        assert!((t1 - Vector3::y()).norm() < 1e-15 && (t2 - Vector3::z().cross(&Vector3::y())).norm() < 1e-15);
        // n = (1, 1, 0)/√2: z is least aligned: t1 = n × z.
        let n = Vector3::new(1.0, 1.0, 0.0).normalize();
        assert!((tangent_basis(&n).0 - n.cross(&Vector3::z()).normalize()).norm() < 1e-15);
    }

    #[test]
    fn the_wrenches_are_the_cone_edges_to_the_last_bit() {
        let contacts = vec![
            Contact { point: Vector3::new(10.0, 2.0, -3.0), normal: Vector3::new(-1.0, 0.2, 0.1).normalize() },
            Contact { point: Vector3::new(-9.0, 3.0, 1.0), normal: Vector3::new(0.9, -0.3, 0.2).normalize() },
        ];
        for (m, model) in [(8, ContactModel::PointWithFriction), (40, ContactModel::SoftFinger { torsion_mm: 2.0 })] {
            let mut g = Grasp::new(contacts.clone(), 0.6);
            g.cone_edges = m;
            g.model = model;
            let mut w = Vec::new();
            contact_wrenches(&g, &mut w);
            let per = wrenches_per_contact(&g);
            assert_eq!(w.len(), per * 2);
            for (i, c) in g.contacts.iter().enumerate() {
                let t = tangent_basis(&c.normal);
                for j in 0..m {
                    let f = cone_edge(&c.normal, &t, 0.6, j, m);
                    let tau = (c.point - g.origin).cross(&f) / g.torque_scale;
                    let k = i * per + (per / m) * j;
                    assert_eq!(w[k][..3], [f.x, f.y, f.z]);
                    if per == m {
                        assert_eq!(w[k][3..], [tau.x, tau.y, tau.z]);
                    }
                }
            }
        }
    }

    #[test]
    fn edges_lie_on_the_cone() {
        let n = Vector3::new(0.3, -0.4, 0.866).normalize();
        let t = tangent_basis(&n);
        for j in 0..8 {
            let f = cone_edge(&n, &t, 0.5, j, 8);
            assert!((f.dot(&n) - 1.0).abs() < 1e-14);
            assert!(((f - n).norm() - 0.5).abs() < 1e-14);
        }
    }

    #[test]
    fn the_grasp_matrix_maps_contact_forces_to_the_wrenches() {
        let contacts = vec![
            Contact { point: Vector3::new(10.0, 0.0, 0.0), normal: -Vector3::x() },
            Contact { point: Vector3::new(-10.0, 3.0, 0.0), normal: Vector3::x() },
        ];
        let mut g = Grasp::new(contacts, 0.4);
        g.cone_edges = 6;
        let gm = grasp_matrix(&g);
        let mut w = Vec::new();
        contact_wrenches(&g, &mut w);
        for (i, c) in g.contacts.iter().enumerate() {
            let t = tangent_basis(&c.normal);
            for j in 0..6 {
                let f = cone_edge(&c.normal, &t, 0.4, j, 6);
                let mut x = nalgebra::DVector::zeros(6);
                x[3 * i] = f.dot(&c.normal);
                x[3 * i + 1] = f.dot(&t.0);
                x[3 * i + 2] = f.dot(&t.1);
                let y = &gm * x;
                let wr = w[6 * i + j];
                for a in 0..3 {
                    assert!((y[a] - wr[a]).abs() < 1e-12);
                    assert!((y[3 + a] / g.torque_scale - wr[3 + a]).abs() < 1e-12);
                }
            }
        }
    }

    #[test]
    fn manipulability_of_a_hand_that_moves_the_object_through_m() {
        // Three contacts at 120°, G of rank 6; a hand whose contact velocities are Gᵀ M
        // moves the object by M exactly: √det(M Mᵀ).
        let contacts: Vec<Contact> = (0..3)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / 3.0;
                let p = Vector3::new(20.0 * a.cos(), 20.0 * a.sin(), 0.0);
                Contact { point: p, normal: -p.normalize() }
            })
            .collect();
        let g = grasp_matrix(&Grasp::new(contacts, 0.5));
        let m = DMatrix::from_fn(6, 8, |r, c| ((r * 7 + c * 3) % 5) as f64 - 2.0 + if r == c { 3.0 } else { 0.0 });
        let j = g.transpose() * &m;
        let want = (&m * m.transpose()).determinant().sqrt();
        let got = manipulability(&g, &j);
        assert!((got - want).abs() < 1e-6 * want, "{got} {want}");
        // A hand that can only push along one direction cannot move the object freely.
        let j1 = g.transpose() * DMatrix::from_fn(6, 8, |r, _| if r == 0 { 1.0 } else { 0.0 });
        assert_eq!(manipulability(&g, &j1), 0.0);
    }
}
