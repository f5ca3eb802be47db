//! The simulated world (Sec. 3.3.3): the object on the palm between two round fingertips,
//! quasi-static (no inertia, as the thesis's simulation), with friction at every contact.
//!
//! The fingertips go where they are commanded (the impedance controller's stiffness is
//! lumped with the soft tips' into one contact stiffness). Each contact pushes along the
//! object's normal in proportion to its penetration and holds the object tangentially by
//! a spring stretched by the relative motion of the two surfaces there, limited by μ
//! times the normal force (past that it slides). The palm is a rubber strip: every
//! outline point below it pushes up, with one friction spring at the centre of pressure.
//! Each step finds the object's pose at which the contact forces balance its weight, by
//! Newton's method on the three pose coordinates. This is the truth the procedure never
//! reads; it sees only the sensors ([`crate::sensors`]).

use nalgebra::{Isometry2, Matrix3, Point2, Vector2, Vector3};

use crate::shape::{Outline, SPACING_MM};

/// Gravity (N per gram), acting along −y, towards the palm.
pub const G_N_PER_G: f64 = 9.81e-3;

/// Contact stiffnesses and the solver's limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorldParams {
    /// Normal stiffness of a fingertip contact, tip and impedance in series (N/mm).
    pub tip_normal: f64,
    /// Tangential stiffness of a fingertip contact (N/mm).
    pub tip_tangential: f64,
    /// Palm stiffness per millimetre of outline pressed into it (N/mm per mm).
    pub palm_per_mm: f64,
    /// Tangential stiffness of the palm contact (N/mm).
    pub palm_tangential: f64,
    /// Rolling resistance of the rubber palm: the torque it holds against the object's
    /// rolling is at most this arm times the palm's normal force (mm), reached through a
    /// torsional stiffness (N·mm/rad).
    pub palm_rolling_mm: f64,
    pub palm_roll_stiffness: f64,
    /// Palm surface height and extent (mm).
    pub palm_y: f64,
    pub palm_x: [f64; 2],
}

impl Default for WorldParams {
    fn default() -> Self {
        WorldParams {
            tip_normal: 1.0,
            tip_tangential: 1.0,
            palm_per_mm: 2.0,
            palm_tangential: 5.0,
            palm_rolling_mm: 0.3,
            palm_roll_stiffness: 50.0,
            palm_y: 0.0,
            palm_x: [-50.0, 50.0],
        }
    }
}

/// A fingertip's centre and orientation (the last link's direction).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TipPose {
    pub centre: Point2<f64>,
    pub phi: f64,
}

/// What one contact did in the last step (truth, for scoring and the sensors).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ContactState {
    /// Tangential spring stretch (mm).
    pub stretch: f64,
    pub normal_force: f64,
    pub sliding: bool,
    /// Force the object applies to the fingertip (N, world).
    pub on_tip: Vector2<f64>,
    /// The palm's: the twist of its rolling resistance (rad).
    pub roll: f64,
}

/// The simulated object and fingertips.
pub struct World {
    pub outline: Outline,
    pub params: WorldParams,
    pub mu: f64,
    pub weight_n: f64,
    /// Area centroid of the outline (object frame).
    pub centroid: Point2<f64>,
    bounding: f64,
    /// The object's true pose (object frame → world).
    pub pose: Isometry2<f64>,
    pub tips: [TipPose; 2],
    pub tip_radius: [f64; 2],
    /// Fingertips 0 and 1, then the palm.
    pub contacts: [ContactState; 3],
    /// The object has left the palm and fallen.
    pub fallen: bool,
}

/// The force and torque of every contact and gravity for a trial pose.
struct Balance {
    residual: Vector3<f64>,
    contacts: [ContactState; 3],
}

impl World {
    /// The object resting on the palm at `x`, orientation 0, the fingertips where given.
    pub fn new(
        outline: Outline,
        mu: f64,
        mass_g: f64,
        params: WorldParams,
        tips: [TipPose; 2],
        tip_radius: [f64; 2],
    ) -> Self {
        let x = 0.5 * (params.palm_x[0] + params.palm_x[1]);
        let y = params.palm_y - outline.lowest_y(0.0);
        let centroid = area_centroid(&outline.points);
        let bounding = outline.bounding_radius();
        World {
            outline,
            params,
            mu,
            weight_n: mass_g * G_N_PER_G,
            centroid,
            bounding,
            pose: Isometry2::new(Vector2::new(x, y), 0.0),
            tips,
            tip_radius,
            contacts: [ContactState::default(); 3],
            fallen: false,
        }
    }

    /// Move the fingertips to `cmd` and let the object settle (one quasi-static step).
    pub fn step(&mut self, cmd: [TipPose; 2]) {
        let old = self.tips;
        self.tips = cmd;
        if self.fallen {
            return;
        }
        let mut xi = Vector3::zeros();
        let mut bal = self.balance(&old, &xi);
        for _ in 0..12 {
            let r0 = scaled_norm(&bal.residual);
            if r0 < 1e-5 {
                break;
            }
            let mut jac = Matrix3::zeros();
            for k in 0..3 {
                let h = if k == 2 { 1e-7 } else { 1e-6 };
                let mut e = xi;
                e[k] += h;
                let col = (self.balance(&old, &e).residual - bal.residual) / h;
                jac.set_column(k, &col);
            }
            let step = match jac.try_inverse() {
                Some(inv) => -(inv * bal.residual),
                None => {
                    let svd = jac.svd(true, true);
                    svd.solve(&(-bal.residual), 1e-9).unwrap_or_else(|_| Vector3::zeros())
                }
            };
            let mut step = cap(step, 0.5, 0.02);
            let mut improved = false;
            for _ in 0..6 {
                let trial = self.balance(&old, &(xi + step));
                if scaled_norm(&trial.residual) < r0 {
                    xi += step;
                    bal = trial;
                    improved = true;
                    break;
                }
                step *= 0.5;
            }
            if !improved {
                // No balance nearby (the object is falling): let it go down the step.
                xi += step;
                bal = self.balance(&old, &xi);
            }
        }
        self.pose = moved(&self.pose, &xi);
        self.contacts = bal.contacts;
        let low = self.outline.lowest_y(self.pose.rotation.angle()) + self.pose.translation.y;
        let x = self.pose.translation.x;
        if low < self.params.palm_y - 5.0 || x.abs() > 150.0 || !xi.iter().all(|v| v.is_finite()) {
            self.fallen = true;
        }
    }

    /// Forces on the object for the pose moved by `xi` this step, the tips having moved
    /// from `old` to `self.tips`.
    fn balance(&self, old: &[TipPose; 2], xi: &Vector3<f64>) -> Balance {
        let p = &self.params;
        let start = self.pose;
        let pose = moved(&start, xi);
        let origin = Point2::from(pose.translation.vector);
        let mut force = Vector2::zeros();
        let mut torque = 0.0;
        let mut contacts = [ContactState::default(); 3];
        let apply = |f: Vector2<f64>, at: Point2<f64>, force: &mut Vector2<f64>, torque: &mut f64| {
            *force += f;
            *torque += (at - origin).perp(&f);
        };
        for i in 0..2 {
            let tip = self.tips[i];
            let local = pose.inverse_transform_point(&tip.centre);
            let near = self.outline.nearest(&local);
            let depth = self.tip_radius[i] - near.distance;
            if depth <= 0.0 {
                continue;
            }
            let normal_force = p.tip_normal * depth;
            let at = pose * near.point;
            let n = pose.rotation * near.normal;
            let t = Vector2::new(-n.y, n.x);
            // Relative motion of the two surfaces at the contact this step.
            let dphi = tip.phi - old[i].phi;
            let tip_move = (tip.centre - old[i].centre) + perp(at - tip.centre) * dphi;
            let obj_move = at - start * near.point;
            let mut stretch = self.contacts[i].stretch + t.dot(&(tip_move - obj_move));
            let limit = self.mu * normal_force / p.tip_tangential;
            let sliding = stretch.abs() > limit;
            if sliding {
                stretch = stretch.signum() * limit;
            }
            let on_object = -n * normal_force + t * (p.tip_tangential * stretch);
            apply(on_object, at, &mut force, &mut torque);
            contacts[i] = ContactState { stretch, normal_force, sliding, on_tip: -on_object, roll: 0.0 };
        }
        // The palm: only when the object may reach it.
        if pose.translation.y - self.bounding < p.palm_y {
            let mut n_sum = 0.0;
            let mut x_sum = 0.0;
            for q in &self.outline.points {
                let w = pose * q;
                let depth = p.palm_y - w.y;
                if depth > 0.0 && w.x >= p.palm_x[0] && w.x <= p.palm_x[1] {
                    let f = p.palm_per_mm * SPACING_MM * depth;
                    n_sum += f;
                    x_sum += f * w.x;
                    apply(Vector2::new(0.0, f), w, &mut force, &mut torque);
                }
            }
            if n_sum > 0.0 {
                let cp = Point2::new(x_sum / n_sum, p.palm_y);
                let cp_obj = pose.inverse_transform_point(&cp);
                let obj_move = cp - start * cp_obj;
                let mut stretch = self.contacts[2].stretch - obj_move.x;
                let limit = self.mu * n_sum / p.palm_tangential;
                let sliding = stretch.abs() > limit;
                if sliding {
                    stretch = stretch.signum() * limit;
                }
                let f = Vector2::new(p.palm_tangential * stretch, 0.0);
                apply(f, cp, &mut force, &mut torque);
                // Rolling resistance: the rubber holds a torque against the object's turning
                // up to its arm times the normal force, past which the object rolls on.
                let roll_limit = p.palm_rolling_mm * n_sum / p.palm_roll_stiffness;
                let roll = (self.contacts[2].roll - xi[2]).clamp(-roll_limit, roll_limit);
                torque += p.palm_roll_stiffness * roll;
                contacts[2] = ContactState { stretch, normal_force: n_sum, sliding, on_tip: Vector2::zeros(), roll };
            }
        }
        let g = Vector2::new(0.0, -self.weight_n);
        apply(g, pose * self.centroid, &mut force, &mut torque);
        // A trace of viscosity keeps neutral directions (a circle rolling on the palm) put.
        let c = 1e-4;
        force -= Vector2::new(xi[0], xi[1]) * c;
        torque -= xi[2] * c * self.bounding * self.bounding;
        Balance { residual: Vector3::new(force.x, force.y, torque / self.bounding.max(1.0)), contacts }
    }

    /// Whether fingertip `i` touches the object (truth).
    pub fn touching(&self, i: usize) -> bool {
        self.contacts[i].normal_force > 0.0
    }
}

fn perp(v: Vector2<f64>) -> Vector2<f64> {
    Vector2::new(-v.y, v.x)
}

fn scaled_norm(r: &Vector3<f64>) -> f64 {
    r.norm()
}

fn cap(v: Vector3<f64>, trans: f64, rot: f64) -> Vector3<f64> {
    let t = (v[0] * v[0] + v[1] * v[1]).sqrt();
    let s = (trans / t.max(1e-300)).min(rot / v[2].abs().max(1e-300)).min(1.0);
    v * s
}

/// The pose translated by (ξ₀, ξ₁) and turned by ξ₂ about its own origin.
fn moved(pose: &Isometry2<f64>, xi: &Vector3<f64>) -> Isometry2<f64> {
    Isometry2::new(pose.translation.vector + Vector2::new(xi[0], xi[1]), pose.rotation.angle() + xi[2])
}

/// Area centroid of a closed outline.
pub fn area_centroid(pts: &[Point2<f64>]) -> Point2<f64> {
    let n = pts.len();
    let (mut a, mut cx, mut cy) = (0.0, 0.0, 0.0);
    for i in 0..n {
        let (p, q) = (pts[i], pts[(i + 1) % n]);
        let c = p.x * q.y - q.x * p.y;
        a += c;
        cx += (p.x + q.x) * c;
        cy += (p.y + q.y) * c;
    }
    if a.abs() < 1e-12 {
        return Point2::origin();
    }
    Point2::new(cx / (3.0 * a), cy / (3.0 * a))
}
