//! Object surfaces (Sec. 6.2: "a mathematical representation of the object surface"):
//! signed distance, closest surface point, outward normal and the local principal
//! curvatures that the rolling step of Sec. 6.3.4 needs.
//!
//! Every shape is given in its own object frame (the frame of the scene's `pose`) and is
//! convex. All queries are total: any finite point gives a finite answer, the centre of
//! a sphere included (an arbitrary but fixed direction is chosen there).
//!
//! Sharp features (the rim of a cylinder's flat caps, the edges and corners of a box with
//! `corner_radius` 0) have an infinite principal curvature across the feature. The
//! tracker only ever uses curvatures through [`Curvature::offset`], the curvature of the
//! surface swept by the centre of a fingertip sphere of radius r, which is finite
//! everywhere (κ/(1 + rκ) → 1/r).

use nalgebra::{Isometry3, Matrix2, Point3, Vector3};

/// The result of a closest-point query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfacePoint {
    /// The surface point nearest the query point (object frame).
    pub point: Point3<f64>,
    /// The outward unit normal there: the gradient of the signed distance at the query
    /// point (at a sharp feature, the direction from the feature to the query point).
    pub normal: Vector3<f64>,
    /// Signed distance of the query point: negative inside.
    pub distance: f64,
}

/// Principal curvatures at a surface point, positive where the surface bends away from
/// its outward normal (every shape here is convex, so both are ≥ 0). `k[0] ≥ k[1]`;
/// `dirs` are the unit principal directions, tangent to the surface, `dirs[0] × dirs[1]`
/// along the outward normal. A curvature is `f64::INFINITY` across a sharp feature.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Curvature {
    pub k: [f64; 2],
    pub dirs: [Vector3<f64>; 2],
}

impl Curvature {
    /// Both curvatures equal (a sphere, or a flat face with k = 0), with any tangent pair.
    pub fn umbilic(k: f64, normal: &Vector3<f64>) -> Self {
        let (e1, e2) = tangent_basis(normal);
        Curvature { k: [k, k], dirs: [e1, e2] }
    }

    /// Euler's formula: the normal curvature in the tangent direction `dir` (unit).
    /// Infinite when `dir` has a component across a sharp feature.
    pub fn normal_curvature(&self, dir: &Vector3<f64>) -> f64 {
        let c0 = self.dirs[0].dot(dir);
        let c1 = self.dirs[1].dot(dir);
        let term = |k: f64, c: f64| if c == 0.0 { 0.0 } else { k * c * c };
        term(self.k[0], c0) + term(self.k[1], c1)
    }

    /// The curvature of the offset surface at distance `r` along the normal (the
    /// surface swept by the centre of a sphere of radius `r` rolling on this one):
    /// κ/(1 + rκ), which is 1/r across a sharp feature. Same principal directions.
    pub fn offset(&self, r: f64) -> Curvature {
        let off = |k: f64| if k.is_infinite() { 1.0 / r } else { k / (1.0 + r * k) };
        Curvature { k: [off(self.k[0]), off(self.k[1])], dirs: self.dirs }
    }

    /// The (finite) shape operator as a 2 × 2 matrix in the tangent basis (e1, e2).
    /// Infinite curvatures are not finite matrices: call this on an [`offset`](Self::offset).
    pub fn matrix_in(&self, e1: &Vector3<f64>, e2: &Vector3<f64>) -> Matrix2<f64> {
        let mut m = Matrix2::zeros();
        for i in 0..2 {
            let a = self.dirs[i].dot(e1);
            let b = self.dirs[i].dot(e2);
            let k = self.k[i];
            m += Matrix2::new(a * a, a * b, a * b, b * b) * k;
        }
        m
    }
}

/// A right-handed orthonormal pair (e1, e2) with e1 × e2 = n (n unit), chosen
/// continuously away from n = ±x.
pub fn tangent_basis(n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let helper = if n.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
    let e1 = (helper - n * n.dot(&helper)).normalize();
    let e2 = n.cross(&e1);
    (e1, e2)
}

/// An object surface.
pub trait Surface {
    /// Signed distance of `p` from the surface (object frame, mm; negative inside).
    fn sdf(&self, p: &Point3<f64>) -> f64;
    /// The surface point nearest `p`, the outward normal and the signed distance.
    fn closest(&self, p: &Point3<f64>) -> SurfacePoint;
    /// Principal curvatures at `at` (a result of [`closest`](Self::closest); its normal
    /// selects the side of a sharp feature).
    fn curvature(&self, at: &SurfacePoint) -> Curvature;
    /// Radius of a sphere about the origin that contains the object.
    fn bounding_radius(&self) -> f64;

    /// The signed distance of a base-frame point `p` from the surface placed by `pose`
    /// (object → base frame), as parry passes the pose to its queries.
    #[inline]
    fn sdf_posed(&self, pose: &Isometry3<f64>, p: &Point3<f64>) -> f64 {
        self.sdf(&pose.inverse_transform_point(p))
    }

    /// [`closest`](Self::closest) for the surface placed by `pose`: the query point and
    /// the result (point and normal) in the base frame.
    #[inline]
    fn closest_posed(&self, pose: &Isometry3<f64>, p: &Point3<f64>) -> SurfacePoint {
        let at = self.closest(&pose.inverse_transform_point(p));
        SurfacePoint {
            point: pose.transform_point(&at.point),
            normal: pose.rotation * at.normal,
            distance: at.distance,
        }
    }
}

/// A sphere of radius `radius` about the origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    pub radius: f64,
}

/// An ellipsoid x²/a² + y²/b² + z²/c² = 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ellipsoid {
    pub radii: [f64; 3],
}

/// A cylinder of `radius` about the z axis, from z = −half_length to +half_length, with
/// flat caps (an exact signed distance; the rim is a sharp edge).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cylinder {
    pub radius: f64,
    pub half_length: f64,
}

/// A box of outer half sizes `half_extents` whose edges and corners are rounded with
/// `corner_radius` (0 ≤ corner_radius ≤ the smallest half extent): the Minkowski sum of
/// the inner box `half_extents − corner_radius` and a ball, so it lies inside the plain
/// box and touches its faces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoundedBox {
    pub half_extents: [f64; 3],
    pub corner_radius: f64,
}

/// Any of the scene's shapes (static dispatch, no allocation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    Sphere(Sphere),
    Ellipsoid(Ellipsoid),
    Cylinder(Cylinder),
    Box(RoundedBox),
}

impl Shape {
    /// The shape's name in a scene file (`object.shape`).
    pub fn name(&self) -> &'static str {
        match self {
            Shape::Sphere(_) => "sphere",
            Shape::Ellipsoid(_) => "ellipsoid",
            Shape::Cylinder(_) => "cylinder",
            Shape::Box(_) => "box",
        }
    }
}

macro_rules! dispatch {
    ($self:ident, $s:ident => $e:expr) => {
        match $self {
            Shape::Sphere($s) => $e,
            Shape::Ellipsoid($s) => $e,
            Shape::Cylinder($s) => $e,
            Shape::Box($s) => $e,
        }
    };
}

impl Surface for Shape {
    #[inline]
    fn sdf(&self, p: &Point3<f64>) -> f64 {
        dispatch!(self, s => s.sdf(p))
    }
    #[inline]
    fn closest(&self, p: &Point3<f64>) -> SurfacePoint {
        dispatch!(self, s => s.closest(p))
    }
    #[inline]
    fn curvature(&self, at: &SurfacePoint) -> Curvature {
        dispatch!(self, s => s.curvature(at))
    }
    fn bounding_radius(&self) -> f64 {
        dispatch!(self, s => s.bounding_radius())
    }
}

/// Unit vector of `v`, or `fallback` when `v` is (numerically) zero.
#[inline]
fn unit_or(v: Vector3<f64>, fallback: Vector3<f64>) -> Vector3<f64> {
    let n = v.norm();
    if n > 1e-300 && n.is_finite() {
        v / n
    } else {
        fallback
    }
}

impl Surface for Sphere {
    #[inline]
    fn sdf(&self, p: &Point3<f64>) -> f64 {
        p.coords.norm() - self.radius
    }
    #[inline]
    fn closest(&self, p: &Point3<f64>) -> SurfacePoint {
        let d = p.coords.norm();
        let n = unit_or(p.coords, Vector3::z());
        SurfacePoint { point: Point3::from(n * self.radius), normal: n, distance: d - self.radius }
    }
    fn curvature(&self, at: &SurfacePoint) -> Curvature {
        Curvature::umbilic(1.0 / self.radius, &at.normal)
    }
    fn bounding_radius(&self) -> f64 {
        self.radius
    }
}

impl Ellipsoid {
    /// The outward unit normal at a surface point: ∇(Σ x_i²/a_i²) normalised.
    fn surface_normal(&self, x: &Point3<f64>) -> Vector3<f64> {
        let a = &self.radii;
        let g = Vector3::new(x.x / (a[0] * a[0]), x.y / (a[1] * a[1]), x.z / (a[2] * a[2]));
        unit_or(g, Vector3::z())
    }

    /// The closest surface point to `p` (inside or outside), after D. Eberly, "Distance
    /// from a point to an ellipse, an ellipsoid, or a hyperellipsoid": reduced to the
    /// first octant, the foot point is x_i = a_i² y_i / (a_i² + t) with t the unique root
    /// of Σ (a_i y_i / (a_i² + t))² = 1 above −min a_i², where that function decreases;
    /// found by a bracketed Newton iteration. Zero coordinates reduce the dimension.
    fn foot(&self, p: &Point3<f64>) -> Point3<f64> {
        // Sort the axes by decreasing radius so the degenerate cases are Eberly's.
        let mut idx = [0usize, 1, 2];
        idx.sort_by(|&i, &j| self.radii[j].partial_cmp(&self.radii[i]).unwrap_or(std::cmp::Ordering::Equal));
        let e = [self.radii[idx[0]], self.radii[idx[1]], self.radii[idx[2]]];
        let y = [p[idx[0]].abs(), p[idx[1]].abs(), p[idx[2]].abs()];
        let x = foot_sorted(e, y);
        let mut out = Point3::origin();
        for k in 0..3 {
            out[idx[k]] = x[k].copysign(if p[idx[k]] == 0.0 { 1.0 } else { p[idx[k]] });
        }
        out
    }
}

/// Root t > −e_min² of Σ (e_i y_i/(e_i² + t))² − 1 over the axes with y_i > 0, all of
/// which are given (decreasing function of t there).
fn ellipse_root(e: &[f64], y: &[f64]) -> f64 {
    let f = |t: f64| -> (f64, f64) {
        let (mut v, mut d) = (-1.0, 0.0);
        for i in 0..e.len() {
            let q = e[i] * y[i] / (e[i] * e[i] + t);
            v += q * q;
            d += -2.0 * q * q / (e[i] * e[i] + t);
        }
        (v, d)
    };
    let emin2 = e.iter().fold(f64::INFINITY, |m, v| m.min(v * v));
    // Bracket: lo just above the pole (f → +∞), hi where f < 0.
    let mut lo = -emin2;
    let ymax = y.iter().zip(e).fold(0.0_f64, |m, (y, e)| m.max(y * e));
    let mut hi = (ymax * (e.len() as f64).sqrt()).max(1e-300);
    // f(hi) < 0 since every term < (e_i y_i / hi)² ≤ 1/len.
    let (f_lo_side, _) = f(lo + emin2 * 1e-12 + 1e-300);
    if f_lo_side <= 0.0 {
        return lo;
    }
    let mut t = if f(0.0).0 > 0.0 { 0.5 * hi } else { 0.5 * lo };
    for _ in 0..200 {
        let (v, d) = f(t);
        if v > 0.0 {
            lo = t;
        } else {
            hi = t;
        }
        let mut next = if d < 0.0 { t - v / d } else { f64::NAN };
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        if (next - t).abs() <= 1e-15 * (1.0 + t.abs()) {
            return next;
        }
        t = next;
    }
    t
}

/// Eberly's first-octant foot point with e0 ≥ e1 ≥ e2 and y ≥ 0.
fn foot_sorted(e: [f64; 3], y: [f64; 3]) -> [f64; 3] {
    let foot2 = |ea: f64, eb: f64, ya: f64, yb: f64| -> (f64, f64) {
        // The ellipse (ea ≥ eb) in the first quadrant.
        if yb > 0.0 {
            if ya > 0.0 {
                let t = ellipse_root(&[ea, eb], &[ya, yb]);
                (ea * ea * ya / (ea * ea + t), eb * eb * yb / (eb * eb + t))
            } else {
                (0.0, eb)
            }
        } else {
            let denom = ea * ea - eb * eb;
            let numer = ea * ya;
            if numer < denom {
                let xa = numer / denom;
                (ea * xa, eb * (1.0 - xa * xa).max(0.0).sqrt())
            } else {
                (ea, 0.0)
            }
        }
    };
    if y[2] > 0.0 {
        if y[1] > 0.0 {
            if y[0] > 0.0 {
                let t = ellipse_root(&e, &y);
                return [0, 1, 2].map(|i| e[i] * e[i] * y[i] / (e[i] * e[i] + t));
            }
            let (a, b) = foot2(e[1], e[2], y[1], y[2]);
            return [0.0, a, b];
        }
        if y[0] > 0.0 {
            let (a, b) = foot2(e[0], e[2], y[0], y[2]);
            return [a, 0.0, b];
        }
        return [0.0, 0.0, e[2]];
    }
    // y2 = 0: the foot may leave the x0x1 plane (inside points near the centre).
    let d0 = e[0] * e[0] - e[2] * e[2];
    let d1 = e[1] * e[1] - e[2] * e[2];
    let n0 = e[0] * y[0];
    let n1 = e[1] * y[1];
    if n0 < d0 && n1 < d1 && d0 > 0.0 && d1 > 0.0 {
        let x0 = n0 / d0;
        let x1 = n1 / d1;
        let disc = 1.0 - x0 * x0 - x1 * x1;
        if disc > 0.0 {
            return [e[0] * x0, e[1] * x1, e[2] * disc.sqrt()];
        }
    }
    let (a, b) = foot2(e[0], e[1], y[0], y[1]);
    [a, b, 0.0]
}

impl Surface for Ellipsoid {
    fn sdf(&self, p: &Point3<f64>) -> f64 {
        self.closest(p).distance
    }
    fn closest(&self, p: &Point3<f64>) -> SurfacePoint {
        let x = self.foot(p);
        let a = &self.radii;
        let level = (p.x / a[0]).powi(2) + (p.y / a[1]).powi(2) + (p.z / a[2]).powi(2);
        let d = (p - x).norm();
        let distance = if level < 1.0 { -d } else { d };
        SurfacePoint { point: x, normal: self.surface_normal(&x), distance }
    }
    /// From the second fundamental form of the implicit surface F = Σ x_i²/a_i² − 1:
    /// the shape operator is P ∇²F P / ‖∇F‖ on the tangent plane (P the projector),
    /// here a symmetric 2 × 2 matrix whose eigenpairs are the principal curvatures and
    /// directions.
    fn curvature(&self, at: &SurfacePoint) -> Curvature {
        let a = &self.radii;
        let x = &at.point;
        let g = 2.0 * Vector3::new(x.x / (a[0] * a[0]), x.y / (a[1] * a[1]), x.z / (a[2] * a[2]));
        let gn = g.norm();
        let n = g / gn;
        let (e1, e2) = tangent_basis(&n);
        let h = Vector3::new(2.0 / (a[0] * a[0]), 2.0 / (a[1] * a[1]), 2.0 / (a[2] * a[2]));
        let form = |u: &Vector3<f64>, v: &Vector3<f64>| u.component_mul(&h).dot(v) / gn;
        let m = Matrix2::new(form(&e1, &e1), form(&e1, &e2), form(&e2, &e1), form(&e2, &e2));
        sym2_to_curvature(&m, &e1, &e2)
    }
    fn bounding_radius(&self) -> f64 {
        self.radii.iter().fold(0.0_f64, |m, v| m.max(*v))
    }
}

/// Principal curvatures and directions from a symmetric 2 × 2 shape operator in the
/// tangent basis (e1, e2).
fn sym2_to_curvature(m: &Matrix2<f64>, e1: &Vector3<f64>, e2: &Vector3<f64>) -> Curvature {
    let (a, b, c) = (m[(0, 0)], m[(0, 1)], m[(1, 1)]);
    let mean = 0.5 * (a + c);
    let half = (0.5 * (a - c)).hypot(b);
    let (k0, k1) = (mean + half, mean - half);
    // Eigenvector of k0: angle θ with tan 2θ = 2b/(a − c).
    let theta = 0.5 * (2.0 * b).atan2(a - c);
    let (s, co) = theta.sin_cos();
    let d0 = e1 * co + e2 * s;
    let n = e1.cross(e2);
    let d1 = n.cross(&d0);
    Curvature { k: [k0, k1], dirs: [d0, d1] }
}

impl Cylinder {
    #[inline]
    fn radial(p: &Point3<f64>) -> (f64, Vector3<f64>) {
        let rho = p.x.hypot(p.y);
        let u = if rho > 1e-300 { Vector3::new(p.x / rho, p.y / rho, 0.0) } else { Vector3::x() };
        (rho, u)
    }
    fn eps(&self) -> f64 {
        1e-9 * (self.radius + self.half_length)
    }
}

impl Surface for Cylinder {
    #[inline]
    fn sdf(&self, p: &Point3<f64>) -> f64 {
        let (rho, _) = Self::radial(p);
        let dr = rho - self.radius;
        let dz = p.z.abs() - self.half_length;
        dr.max(dz).min(0.0) + dr.max(0.0).hypot(dz.max(0.0))
    }
    fn closest(&self, p: &Point3<f64>) -> SurfacePoint {
        let (rho, u) = Self::radial(p);
        let (rr, h) = (self.radius, self.half_length);
        let sz = if p.z >= 0.0 { 1.0 } else { -1.0 };
        let dr = rho - rr;
        let dz = p.z.abs() - h;
        if dr <= 0.0 && dz <= 0.0 {
            // Inside or on the surface: the nearer of the side and the cap.
            if dr == 0.0 && dz == 0.0 {
                let n = (u + Vector3::z() * sz).normalize();
                return SurfacePoint { point: *p, normal: n, distance: 0.0 };
            }
            if dr >= dz {
                let point = Point3::from(u * rr + Vector3::z() * p.z);
                SurfacePoint { point, normal: u, distance: dr }
            } else {
                let point = Point3::new(p.x, p.y, sz * h);
                SurfacePoint { point, normal: Vector3::z() * sz, distance: dz }
            }
        } else if dz <= 0.0 {
            // Beside the side: the exact radial normal (not a difference of nearby points).
            SurfacePoint { point: Point3::from(u * rr + Vector3::z() * p.z), normal: u, distance: dr }
        } else if dr <= 0.0 {
            SurfacePoint { point: Point3::new(p.x, p.y, sz * h), normal: Vector3::z() * sz, distance: dz }
        } else {
            // Beyond the rim: the nearest point is on the rim circle.
            let point = Point3::from(u * rr + Vector3::z() * (sz * h));
            let diff = p - point;
            let d = diff.norm();
            SurfacePoint { point, normal: diff / d, distance: d }
        }
    }
    fn curvature(&self, at: &SurfacePoint) -> Curvature {
        let (rho, u) = Self::radial(&at.point);
        let eps = self.eps();
        let on_rim = (rho - self.radius).abs() <= eps && (at.point.z.abs() - self.half_length).abs() <= eps;
        let on_cap = (at.point.z.abs() - self.half_length).abs() <= eps;
        let phi = Vector3::z().cross(&u); // circumferential direction
        let n = at.normal;
        if on_rim {
            let nr = n.dot(&u);
            // Along the rim: the circle's curvature seen by this normal (Meusnier);
            // across the rim: a sharp edge.
            let across = n.cross(&phi).normalize();
            let along = phi;
            let c = Curvature { k: [f64::INFINITY, nr.max(0.0) / self.radius], dirs: [across, along] };
            orient(c, &n)
        } else if on_cap {
            Curvature::umbilic(0.0, &n)
        } else {
            orient(Curvature { k: [1.0 / self.radius, 0.0], dirs: [phi, Vector3::z()] }, &n)
        }
    }
    fn bounding_radius(&self) -> f64 {
        self.radius.hypot(self.half_length)
    }
}

/// Flip the second direction so that dirs[0] × dirs[1] is along `n`.
fn orient(mut c: Curvature, n: &Vector3<f64>) -> Curvature {
    if c.dirs[0].cross(&c.dirs[1]).dot(n) < 0.0 {
        c.dirs[1] = -c.dirs[1];
    }
    c
}

impl RoundedBox {
    fn inner(&self) -> Vector3<f64> {
        let r = self.corner_radius;
        Vector3::new(self.half_extents[0] - r, self.half_extents[1] - r, self.half_extents[2] - r)
    }
}

impl Surface for RoundedBox {
    #[inline]
    fn sdf(&self, p: &Point3<f64>) -> f64 {
        // length(max(|p| − b, 0)) + min(max component, 0) − r, with b = h − r.
        let b = self.inner();
        let q = p.coords.abs() - b;
        q.sup(&Vector3::zeros()).norm() + q.max().min(0.0) - self.corner_radius
    }
    fn closest(&self, p: &Point3<f64>) -> SurfacePoint {
        let b = self.inner();
        let r = self.corner_radius;
        let q = p.coords.abs() - b;
        if q.max() > 0.0 {
            // Outside the inner box: nearest point of the inner box, pushed out by r.
            let inside = Point3::new(p.x.clamp(-b.x, b.x), p.y.clamp(-b.y, b.y), p.z.clamp(-b.z, b.z));
            let diff = p - inside;
            let d = diff.norm();
            let n = diff / d;
            SurfacePoint { point: inside + n * r, normal: n, distance: d - r }
        } else {
            // Inside the inner box (or on it when r = 0): the nearest flat face.
            let i = q.imax();
            let s = if p[i] >= 0.0 { 1.0 } else { -1.0 };
            let mut point = *p;
            point[i] = s * self.half_extents[i];
            let mut n = Vector3::zeros();
            n[i] = s;
            if q[i] == 0.0 && r == 0.0 {
                // On the surface of a sharp box: an edge or a corner takes the bisector.
                for k in 0..3 {
                    if q[k] == 0.0 {
                        n[k] = if p[k] >= 0.0 { 1.0 } else { -1.0 };
                    }
                }
                n.normalize_mut();
            }
            SurfacePoint { point, normal: n, distance: q[i] - r }
        }
    }
    fn curvature(&self, at: &SurfacePoint) -> Curvature {
        let n = at.normal;
        let b = self.inner();
        let r = self.corner_radius;
        let eps = 1e-9 * (self.half_extents[0] + self.half_extents[1] + self.half_extents[2]);
        // Which axes the point lies beyond the inner box on (the rounded zones).
        let beyond = [0, 1, 2].map(|k| at.point[k].abs() > b[k] + eps || (r == 0.0 && n[k].abs() > 1e-12));
        let count = beyond.iter().filter(|v| **v).count();
        let k_round = if r > 0.0 { 1.0 / r } else { f64::INFINITY };
        match count {
            0 | 1 => Curvature::umbilic(0.0, &n),
            2 => {
                let axis = beyond.iter().position(|v| !*v).unwrap_or(2);
                let mut along = Vector3::zeros();
                along[axis] = 1.0;
                let across = along.cross(&n).normalize();
                orient(Curvature { k: [k_round, 0.0], dirs: [across, along] }, &n)
            }
            _ => Curvature::umbilic(k_round, &n),
        }
    }
    fn bounding_radius(&self) -> f64 {
        Vector3::from(self.half_extents).norm()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shapes() -> Vec<Shape> {
        vec![
            Shape::Sphere(Sphere { radius: 25.0 }),
            Shape::Ellipsoid(Ellipsoid { radii: [30.0, 20.0, 12.0] }),
            Shape::Ellipsoid(Ellipsoid { radii: [10.0, 25.0, 18.0] }),
            Shape::Cylinder(Cylinder { radius: 4.0, half_length: 70.0 }),
            Shape::Box(RoundedBox { half_extents: [20.0, 15.0, 10.0], corner_radius: 3.0 }),
            Shape::Box(RoundedBox { half_extents: [20.0, 15.0, 10.0], corner_radius: 0.0 }),
        ]
    }

    /// Deterministic pseudo-random points in a cube of half size `s`.
    fn points(n: usize, s: f64) -> Vec<Point3<f64>> {
        let mut x = 0x2545F4914F6CDD1Du64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        (0..n).map(|_| Point3::new(next() * s, next() * s, next() * s)).collect()
    }

    #[test]
    fn closest_point_is_on_the_surface_at_the_signed_distance() {
        for sh in shapes() {
            let s = sh.bounding_radius() * 1.6;
            for p in points(3000, s) {
                let c = sh.closest(&p);
                assert!(
                    sh.sdf(&c.point).abs() < 1e-9,
                    "{}: {:?} foot off the surface by {}",
                    sh.name(),
                    p,
                    sh.sdf(&c.point)
                );
                assert!((c.distance - sh.sdf(&p)).abs() < 1e-9, "{}: {} vs {}", sh.name(), c.distance, sh.sdf(&p));
                assert!(((p - c.point).norm() - c.distance.abs()).abs() < 1e-8, "{}: {:?}", sh.name(), p);
                assert!((c.normal.norm() - 1.0).abs() < 1e-12);
                if c.distance.abs() > 1e-6 {
                    // The query lies on the normal line through its foot.
                    let along = c.point + c.normal * c.distance;
                    assert!((along - p).norm() < 1e-7, "{}: {:?} vs {:?}", sh.name(), along, p);
                }
            }
        }
    }

    #[test]
    fn distance_is_the_true_nearest_distance() {
        // Brute force over a dense set of surface points for the ellipsoid (whose
        // signed distance is the foot point's): no surface point is nearer.
        let e = Ellipsoid { radii: [30.0, 20.0, 12.0] };
        let mut surf = Vec::new();
        for i in 0..200 {
            for j in 0..100 {
                let th = std::f64::consts::PI * (j as f64 + 0.5) / 100.0;
                let ph = std::f64::consts::TAU * i as f64 / 200.0;
                surf.push(Point3::new(30.0 * th.sin() * ph.cos(), 20.0 * th.sin() * ph.sin(), 12.0 * th.cos()));
            }
        }
        for p in points(60, 40.0) {
            let d = e.closest(&p).distance.abs();
            let brute = surf.iter().map(|s| (s - p).norm()).fold(f64::INFINITY, f64::min);
            assert!(d <= brute + 1e-9, "{p:?}: {d} > {brute}");
            assert!(brute - d < 0.6, "{p:?}: {d} far below the sampled {brute}");
        }
    }

    #[test]
    fn normal_is_the_sdf_gradient() {
        let h = 1e-6;
        for sh in shapes() {
            let s = sh.bounding_radius() * 1.5;
            for p in points(500, s) {
                let c = sh.closest(&p);
                let g = Vector3::new(
                    sh.sdf(&(p + Vector3::x() * h)) - sh.sdf(&(p - Vector3::x() * h)),
                    sh.sdf(&(p + Vector3::y() * h)) - sh.sdf(&(p - Vector3::y() * h)),
                    sh.sdf(&(p + Vector3::z() * h)) - sh.sdf(&(p - Vector3::z() * h)),
                ) / (2.0 * h);
                // Skip the medial set inside (ties between faces), where sdf has a kink.
                if (g.norm() - 1.0).abs() > 1e-4 {
                    continue;
                }
                assert!((g - c.normal).norm() < 1e-4, "{}: {:?}: {:?} vs {:?}", sh.name(), p, g, c.normal);
            }
        }
    }

    /// dn/ds along a principal direction is k·dir (smooth parts only).
    fn check_curvature(sh: &Shape, at: &SurfacePoint) {
        let c = sh.curvature(at);
        let h = 1e-4;
        for i in 0..2 {
            if !c.k[i].is_finite() {
                continue;
            }
            let d = c.dirs[i];
            assert!(d.dot(&at.normal).abs() < 1e-9, "{}: principal direction not tangent", sh.name());
            let np = sh.closest(&(at.point + d * h)).normal;
            let nm = sh.closest(&(at.point - d * h)).normal;
            let dn = (np - nm) / (2.0 * h);
            assert!(
                (dn - d * c.k[i]).norm() < 1e-5 * (1.0 + c.k[i]),
                "{}: at {:?} dir {i}: dn/ds {:?} vs k {} · {:?}",
                sh.name(),
                at.point,
                dn,
                c.k[i],
                d
            );
        }
        assert!(c.k[0] >= c.k[1] || c.k[0].is_infinite());
        assert!(c.dirs[0].cross(&c.dirs[1]).dot(&at.normal) > 0.999);
    }

    #[test]
    fn curvature_matches_finite_differences_of_the_normal() {
        for sh in shapes() {
            let s = sh.bounding_radius() * 1.5;
            for p in points(400, s) {
                let at = sh.closest(&p);
                // Stay away from the seams between faces, edges and caps, where the
                // curvature jumps and a finite difference straddles two patches.
                let near_seam = match sh {
                    Shape::Cylinder(c) => {
                        let rho = at.point.x.hypot(at.point.y);
                        (rho - c.radius).hypot(at.point.z.abs() - c.half_length) < 1e-3
                    }
                    Shape::Box(b) => {
                        let inner = b.inner();
                        let near = (0..3).filter(|&k| (at.point[k].abs() - inner[k]).abs() < 1e-3).count();
                        if b.corner_radius > 0.0 {
                            near > 0
                        } else {
                            near > 1
                        }
                    }
                    _ => false,
                };
                if !near_seam {
                    check_curvature(&sh, &at);
                }
            }
        }
    }

    #[test]
    fn known_curvatures() {
        let sp = Sphere { radius: 25.0 };
        let at = sp.closest(&Point3::new(1.0, 2.0, 3.0));
        assert_eq!(sp.curvature(&at).k, [0.04, 0.04]);
        // Ellipsoid at the tip of its long axis: curvatures a/b², a/c².
        let e = Ellipsoid { radii: [30.0, 20.0, 12.0] };
        let at = e.closest(&Point3::new(50.0, 0.0, 0.0));
        assert!((at.point - Point3::new(30.0, 0.0, 0.0)).norm() < 1e-12);
        let c = e.curvature(&at);
        assert!((c.k[0] - 30.0 / 144.0).abs() < 1e-12 && (c.k[1] - 30.0 / 400.0).abs() < 1e-12, "{:?}", c.k);
        assert!(c.dirs[0].z.abs() > 0.999999);
        // Cylinder side: 1/R around, 0 along; cap: flat; rim: sharp across.
        let cy = Cylinder { radius: 4.0, half_length: 70.0 };
        let c = cy.curvature(&cy.closest(&Point3::new(10.0, 0.0, 5.0)));
        assert_eq!(c.k, [0.25, 0.0]);
        assert!(c.dirs[1].z.abs() > 0.999999);
        let c = cy.curvature(&cy.closest(&Point3::new(1.0, 1.0, 80.0)));
        assert_eq!(c.k, [0.0, 0.0]);
        let rim = cy.closest(&Point3::new(10.0, 0.0, 80.0));
        let c = cy.curvature(&rim);
        assert!(c.k[0].is_infinite());
        assert!((c.offset(8.0).k[0] - 0.125).abs() < 1e-15);
        // Rounded box: face flat, edge 1/r across, corner 1/r both.
        let bx = RoundedBox { half_extents: [20.0, 15.0, 10.0], corner_radius: 3.0 };
        assert_eq!(bx.curvature(&bx.closest(&Point3::new(0.0, 0.0, 30.0))).k, [0.0, 0.0]);
        let edge = bx.curvature(&bx.closest(&Point3::new(0.0, 30.0, 30.0)));
        assert!((edge.k[0] - 1.0 / 3.0).abs() < 1e-15 && edge.k[1] == 0.0 && edge.dirs[1].x.abs() > 0.999999);
        assert_eq!(bx.curvature(&bx.closest(&Point3::new(30.0, 30.0, 30.0))).k, [1.0 / 3.0, 1.0 / 3.0]);
    }

    #[test]
    fn box_lies_inside_the_plain_box_and_touches_its_faces() {
        let bx = RoundedBox { half_extents: [20.0, 15.0, 10.0], corner_radius: 3.0 };
        assert!(bx.sdf(&Point3::new(20.0, 0.0, 0.0)).abs() < 1e-12);
        assert!(bx.sdf(&Point3::new(0.0, 15.0, 0.0)).abs() < 1e-12);
        assert!(bx.sdf(&Point3::new(0.0, 0.0, -10.0)).abs() < 1e-12);
        // The plain box's corner is outside by (√3 − 1) r.
        let d = bx.sdf(&Point3::new(20.0, 15.0, 10.0));
        assert!((d - (3f64.sqrt() - 1.0) * 3.0).abs() < 1e-12, "{d}");
        assert!((bx.sdf(&Point3::origin()) + 10.0).abs() < 1e-12);
    }

    #[test]
    fn cylinder_distance_is_exact() {
        let cy = Cylinder { radius: 4.0, half_length: 70.0 };
        assert!((cy.sdf(&Point3::new(7.0, 0.0, 0.0)) - 3.0).abs() < 1e-12);
        assert!((cy.sdf(&Point3::new(0.0, 0.0, 75.0)) - 5.0).abs() < 1e-12);
        assert!((cy.sdf(&Point3::new(7.0, 0.0, 74.0)) - 5.0).abs() < 1e-12);
        assert!((cy.sdf(&Point3::new(0.0, 1.0, 0.0)) + 3.0).abs() < 1e-12);
        assert!((cy.sdf(&Point3::new(0.0, 0.0, 69.0)) + 1.0).abs() < 1e-12);
    }

    #[test]
    fn posed_queries_answer_in_the_base_frame() {
        use nalgebra::{Translation3, UnitQuaternion};
        let pose =
            Isometry3::from_parts(Translation3::new(1.0, 2.0, 3.0), UnitQuaternion::from_euler_angles(0.3, -0.2, 0.1));
        for sh in shapes() {
            for local in points(50, sh.bounding_radius() * 1.5) {
                let p = pose * local;
                let (at, posed) = (sh.closest(&local), sh.closest_posed(&pose, &p));
                assert!((posed.point - pose * at.point).norm() < 1e-12, "{}", sh.name());
                assert!((posed.normal - pose.rotation * at.normal).norm() < 1e-12);
                assert!((posed.distance - at.distance).abs() < 1e-12);
                assert!((sh.sdf_posed(&pose, &p) - sh.sdf(&local)).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn offset_curvature() {
        let c = Curvature::umbilic(1.0 / 25.0, &Vector3::z());
        let o = c.offset(8.0);
        assert!((o.k[0] - 1.0 / 33.0).abs() < 1e-15);
        let m = o.matrix_in(&Vector3::x(), &Vector3::y());
        assert!((m - Matrix2::identity() / 33.0).norm() < 1e-15);
        assert_eq!(c.normal_curvature(&Vector3::x()), 0.04);
    }
}
