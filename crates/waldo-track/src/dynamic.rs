//! The comparison the thesis argues against (Sec. 6.3.1): a force-based dynamic virtual
//! object, f = ma.
//!
//! The same virtual springs as the quasi-static solve — each finger in contact pulls its
//! virtual fingertip point, fixed on the object, toward its commanded point with
//! k(d_comm − d_curr), and only while it pushes — plus a damper on the virtual tip's
//! velocity, act on an object of mass m and inertia I (a solid ball, 2/5 m R², or the
//! box's or cylinder's own); the object is integrated by semi-implicit (symplectic)
//! Euler. Contacts are acquired and released with the same hysteresis; rolling and
//! sliding are left out, so the two differ only in how the pose follows the springs.
//! Its equilibrium is the quasi-static pose: the difference is the motion on the way.
//!
//! A small explicit integrator on the tracker's own springs. The same comparison on a
//! real physics engine, rigid fingertip balls against a rigid object with the engine's
//! contacts and friction, is `dynamic_rapier` (feature `rapier`, off by default since
//! the engine is a few minutes' build); `docs/dynamic.md` tabulates all three models.
//!
//! ## What it shows (measured by `tests/dynamic.rs`, same inputs for both)
//!
//! A 50 mm sphere held by thumb, index and middle squeezed 3 mm, k = 1 N/mm per finger,
//! m = 50 g; every commanded tip jumps 5 mm along x at once and stays there:
//!
//! | model | integration | peak (mm) | overshoot | settles within 0.1 mm | final (mm) |
//! |---|---|---|---|---|---|
//! | quasi-static | — | 4.952 | 0 % | 10 ms (the first record) | 4.950 |
//! | dynamic, b = 2 N·s/m per finger | 1 ms | 6.09 | 22 % | 50 ms | 5.000 |
//! | dynamic, b = 5 N·s/m per finger | 1 ms | 5.25 | 5 % | 30 ms | 5.000 |
//! | dynamic, b = 2 N·s/m per finger | 10 ms (the glove's rate) | diverges | — | — | object lost |
//!
//! (The quasi-static object ends 0.05 mm short of 5 mm because its fingertips roll as
//! the fingers' orientations change with the tips' translation; the dynamic model does
//! not roll.) Heavier damping is not available either: an explicit damper is itself
//! unstable once its rate (b r²/I for the rotation) times the step exceeds 2 — at 1 ms
//! that happens already at b = 10 N·s/m here.
//!
//! The watermelon seed: the same sphere between thumb and index commanded 20 mm inside
//! along their line (the thesis's "each two cm inside"), m = 20 g, k = 1 N/mm,
//! b = 2 N·s/m; then the thumb's command moves 2 mm sideways. Quasi-static: the object
//! moves 1.8 mm and stays held. Dynamic at the glove's rate (10 ms steps): the explicit
//! integration is unstable (ω Δt = √(2k/m) Δt ≈ 3.2 > 2), the object is thrown
//! 6.7 m out of the grasp and both fingers lose contact; at 1 ms steps it stays held,
//! moving the same 1.8 mm after ringing.
//!
//! The test asserts the qualitative facts (no quasi-static overshoot, dynamic overshoot
//! and slower settling, loss of the object at the glove's rate) and prints the table.

use nalgebra::{Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3};
use waldo_scene::{Scene, Shape, Surface};

/// Parameters of the dynamic object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynamicParams {
    /// Object mass (kg).
    pub mass_kg: f64,
    /// Spring per finger (N/mm).
    pub stiffness_n_per_mm: f64,
    /// Damper per finger on the virtual tip's velocity (N·s/mm).
    pub damping_ns_per_mm: f64,
    /// Integration steps per glove record.
    pub substeps: usize,
}

/// The dynamic object's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynamicState {
    pub pose: Isometry3<f64>,
    /// Linear velocity of the centre (mm/s) and angular velocity (rad/s), base frame.
    pub velocity: Vector3<f64>,
    pub omega: Vector3<f64>,
    pub contact: [bool; 5],
    /// Virtual fingertip points fixed on the object (object frame).
    pub tips_obj: [Point3<f64>; 5],
}

/// Principal moments of inertia (kg·mm²) of a solid of mass `m` (kg).
pub fn inertia(shape: &Shape, m: f64) -> Vector3<f64> {
    match shape {
        Shape::Sphere(s) => Vector3::repeat(0.4 * m * s.radius * s.radius),
        Shape::Ellipsoid(e) => {
            let [a, b, c] = e.radii;
            Vector3::new(b * b + c * c, a * a + c * c, a * a + b * b) * (m / 5.0)
        }
        Shape::Cylinder(c) => {
            let (r, l) = (c.radius, 2.0 * c.half_length);
            let side = m * (3.0 * r * r + l * l) / 12.0;
            Vector3::new(side, side, 0.5 * m * r * r)
        }
        Shape::Box(b) => {
            let [x, y, z] = b.half_extents.map(|h| 2.0 * h);
            Vector3::new(y * y + z * z, x * x + z * z, x * x + y * y) * (m / 12.0)
        }
    }
}

impl DynamicState {
    /// At the scene's pose, at rest; fingers within r in contact at the projection of
    /// their commanded tips.
    pub fn new(scene: &Scene, commanded: &[Point3<f64>; 5], fingers: &[bool; 5]) -> Self {
        let mut s = DynamicState {
            pose: scene.pose,
            velocity: Vector3::zeros(),
            omega: Vector3::zeros(),
            contact: [false; 5],
            tips_obj: [Point3::origin(); 5],
        };
        s.update_contacts(scene, commanded, fingers);
        s
    }

    /// Start at a given pose and contacts (e.g. the quasi-static tracker's).
    pub fn at(pose: Isometry3<f64>, contact: [bool; 5], tips_obj: [Point3<f64>; 5]) -> Self {
        DynamicState { pose, velocity: Vector3::zeros(), omega: Vector3::zeros(), contact, tips_obj }
    }

    /// The hysteresis of Sec. 6.3.2 on the commanded tips.
    fn update_contacts(&mut self, scene: &Scene, commanded: &[Point3<f64>; 5], fingers: &[bool; 5]) {
        let r = scene.fingertip_radius;
        for i in 0..5 {
            if !fingers[i] {
                continue;
            }
            let sp = scene.object.closest(&self.pose.inverse_transform_point(&commanded[i]));
            if !self.contact[i] && sp.distance <= r {
                self.contact[i] = true;
                self.tips_obj[i] = sp.point + sp.normal * r;
            } else if self.contact[i] && sp.distance > 2.0 * r {
                self.contact[i] = false;
            }
        }
    }

    /// One glove record's worth of time `dt` (s) under the commanded tips.
    pub fn step(
        &mut self,
        scene: &Scene,
        p: &DynamicParams,
        commanded: &[Point3<f64>; 5],
        fingers: &[bool; 5],
        dt: f64,
    ) {
        let r = scene.fingertip_radius;
        let inertia_body = inertia(&scene.object, p.mass_kg);
        let n = p.substeps.max(1);
        let h = dt / n as f64;
        for _ in 0..n {
            let centre = self.pose.translation.vector;
            let (mut force, mut torque) = (Vector3::zeros(), Vector3::zeros());
            for i in 0..5 {
                if !self.contact[i] {
                    continue;
                }
                if scene.object.sdf_posed(&self.pose, &commanded[i]) >= r {
                    continue; // springs only push
                }
                let tip = self.pose * self.tips_obj[i];
                let lever = tip.coords - centre;
                let v_tip = self.velocity + self.omega.cross(&lever);
                // N: k [N/mm]·mm, b [N·s/mm]·mm/s
                let f = (commanded[i] - tip) * p.stiffness_n_per_mm - v_tip * p.damping_ns_per_mm;
                force += f;
                torque += lever.cross(&f); // N·mm
            }
            // Semi-implicit Euler: velocities from the forces, then the pose from them.
            let rot = *self.pose.rotation.to_rotation_matrix().matrix();
            let i_world = rot * Matrix3::from_diagonal(&inertia_body) * rot.transpose();
            let l = i_world * self.omega;
            let i_inv = i_world.try_inverse().unwrap_or_else(Matrix3::zeros);
            // a [mm/s²] = 1000 F[N]/m[kg]; α [rad/s²] = 1000 τ[N·mm]/I[kg·mm²]
            self.velocity += force * (1000.0 / p.mass_kg) * h;
            self.omega += i_inv * (torque * 1000.0 - self.omega.cross(&l)) * h;
            let t = self.pose.translation.vector + self.velocity * h;
            let q = UnitQuaternion::from_scaled_axis(self.omega * h) * self.pose.rotation;
            self.pose = Isometry3::from_parts(Translation3::from(t), q);
            if !(t.iter().all(|v| v.is_finite()) && self.velocity.iter().all(|v| v.is_finite())) {
                // Diverged: the object is gone; park it far away, at rest.
                self.pose = Isometry3::translation(1e6, 1e6, 1e6);
                self.velocity = Vector3::zeros();
                self.omega = Vector3::zeros();
                break;
            }
        }
        self.update_contacts(scene, commanded, fingers);
    }
}
