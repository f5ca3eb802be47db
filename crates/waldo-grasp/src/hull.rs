//! The distance from the origin of wrench space to the boundary of a convex set given by
//! its support function: the Ferrari–Canny quality is this distance for the hull of the
//! contact wrenches (L1) or for the Minkowski sum of the contacts' hulls (L∞).
//!
//! The set is grown from a simplex around the origin, as the expanding polytope
//! algorithm grows it: the polytope P built so far lies inside the set, so its nearest
//! facet (distance d, outward normal u) bounds the quality from below, and the support
//! h(u) from above. When h(u) ≤ d the nearest facet lies on the set's boundary and the
//! quality is d; otherwise the support point is added, the facets it sees are removed,
//! and new facets join it to the horizon. Only the part of the hull near the origin's
//! nearest facet is ever built.
//!
//! The start is the simplex of a basic feasible solution of the phase-1 linear program
//! `Σ λ_j w_j = 0, Σ λ_j = 1, λ ≥ 0` (Bland's rule): seven wrenches whose hull holds the
//! origin, or the proof that no such seven exist (the origin outside the hull, or the
//! wrenches not spanning wrench space).
//!
//! [`HullData`] holds every buffer, so that a computation allocates nothing once the
//! buffers have grown to the size of the problem.

/// Dimension of wrench space: force and torque.
pub const DIM: usize = 6;

/// A point of wrench space.
pub type Wrench = [f64; DIM];

const NONE: u32 = u32::MAX;

/// The most facets a computation may hold; beyond it the computation stops (a set of
/// this many facets around the origin's nearest one does not occur for grasps).
const MAX_FACETS: usize = 200_000;

/// A convex set of wrench space, known by its support function.
pub trait Support {
    /// The point of the set farthest along `u`, and `u · point`.
    fn support(&self, u: &Wrench) -> (Wrench, f64);
}

/// The support of a finite set of points: the hull of the points.
pub struct PointSet<'a>(pub &'a [Wrench]);

impl Support for PointSet<'_> {
    fn support(&self, u: &Wrench) -> (Wrench, f64) {
        let mut best = (self.0[0], dot(u, &self.0[0]));
        for w in &self.0[1..] {
            let h = dot(u, w);
            if h > best.1 {
                best = (*w, h);
            }
        }
        best
    }
}

/// Why the distance could not be found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HullOutcome {
    /// The origin is outside the set (or the set has no points).
    OriginOutside,
    /// The points do not span wrench space: the set is flat, the origin on its boundary.
    Flat,
    /// Rounding made the polytope inconsistent, or it grew past its limits.
    Numerical,
}

/// A facet of the polytope: its plane `normal · x = offset` (the normal in `plane[..6]`,
/// the offset in `plane[6]`, one cache line), its vertices, and across the ridge
/// opposite `verts[i]` the facet `neigh[i]`.
#[derive(Clone, Copy)]
#[repr(C, align(64))]
struct Facet {
    plane: [f64; 8],
    verts: [u32; DIM],
    neigh: [u32; DIM],
}

/// Buffers of the computations; reuse one for many grasps.
#[derive(Default)]
pub struct HullData {
    points: Vec<Wrench>,
    facets: Vec<Facet>,
    /// The offset of each facet, +∞ for a free slot: the nearest facet is found here.
    dist: Vec<f64>,
    visible: Vec<bool>,
    free: Vec<u32>,
    stack: Vec<u32>,
    seen: Vec<u32>,
    /// The facets of an expansion: (new facet, the visible facet it replaces a ridge of,
    /// the slot of that ridge).
    fresh: Vec<(u32, u32, usize)>,
    tableau: Vec<f64>,
    basis: Vec<usize>,
    in_basis: Vec<bool>,
}

impl HullData {
    pub fn new() -> Self {
        Self::default()
    }
}

#[inline]
pub fn dot(a: &Wrench, b: &Wrench) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] + a[4] * b[4] + a[5] * b[5]
}

/// The largest absolute coordinate of the points: the scale of the tolerances.
pub fn scale_of(points: &[Wrench]) -> f64 {
    points.iter().flat_map(|w| w.iter()).fold(0.0_f64, |m, v| m.max(v.abs())).max(f64::MIN_POSITIVE)
}

/// Seven of `points` whose hull holds the origin, as indices, by the phase-1 simplex
/// method on `Σ λ_j [w_j; 1] = [0; 1]`, `λ ≥ 0`: the column of the most negative reduced
/// cost enters (Dantzig), and after `DANTZIG_PIVOTS` pivots the first one (Bland's rule,
/// which cannot cycle).
pub fn origin_simplex(data: &mut HullData, points: &[Wrench]) -> Result<[usize; DIM + 1], HullOutcome> {
    const M: usize = DIM + 1;
    const DANTZIG_PIVOTS: usize = 4 * M;
    let n = points.len();
    if n < M {
        return Err(if n == 0 { HullOutcome::OriginOutside } else { HullOutcome::Flat });
    }
    let tol = 1e-11 * scale_of(points).max(1.0);
    // A pivot smaller than this would blow the tableau up by its inverse and lose the
    // digits the infeasibility test needs (a grasp in force closure then looked as if it
    // were not, at isolated contact positions): such a row does not leave.
    let pivot_tol = 1e-9 * scale_of(points).max(1.0);
    // Columns: the n points, then the right-hand side (the artificials' columns, never
    // to enter again once they leave, are not kept); rows: the M constraints, then the
    // reduced costs of minimising the artificials' sum.
    let cols = n + 1;
    let t = &mut data.tableau;
    t.clear();
    t.resize((M + 1) * cols, 0.0);
    for (j, w) in points.iter().enumerate() {
        let mut c = 0.0;
        for r in 0..DIM {
            t[r * cols + j] = w[r];
            c -= w[r];
        }
        t[DIM * cols + j] = 1.0;
        t[M * cols + j] = c - 1.0;
    }
    t[DIM * cols + cols - 1] = 1.0;
    t[M * cols + cols - 1] = -1.0;
    let basis = &mut data.basis;
    basis.clear();
    basis.extend(n..n + M);
    let in_basis = &mut data.in_basis;
    in_basis.clear();
    in_basis.resize(n, false);
    // The first row (by basic variable) of the ratio test for entering column `j`, among
    // the rows whose element is a safe pivot.
    let leaving = |t: &[f64], basis: &[usize], j: usize| -> Option<usize> {
        let mut leave: Option<(usize, f64)> = None;
        for r in 0..M {
            let a = t[r * cols + j];
            if a > pivot_tol {
                let ratio = t[r * cols + cols - 1] / a;
                let better = match leave {
                    None => true,
                    Some((lr, lratio)) => ratio < lratio - tol || (ratio <= lratio + tol && basis[r] < basis[lr]),
                };
                if better {
                    leave = Some((r, ratio));
                }
            }
        }
        leave.map(|(r, _)| r)
    };
    for pivots in 0..(50 * (n + M)) {
        // A column that lowers the objective and has a safe pivot enters (a column whose
        // only positive elements are below the pivot tolerance is passed over, not taken
        // for the end of phase 1), and the ratio test's row leaves.
        let mut enter: Option<(usize, f64)> = None;
        for j in 0..n {
            let c = t[M * cols + j];
            if in_basis[j] || c >= -tol || enter.is_some_and(|e| c >= e.1) {
                continue;
            }
            if (0..M).any(|r| t[r * cols + j] > pivot_tol) {
                enter = Some((j, c));
                if pivots >= DANTZIG_PIVOTS {
                    break;
                }
            }
        }
        let Some((j, _)) = enter else { break };
        let Some(r) = leaving(t, basis, j) else { break };
        pivot(t, cols, M + 1, r, j);
        if basis[r] < n {
            in_basis[basis[r]] = false;
        }
        basis[r] = j;
        in_basis[j] = true;
    }
    let infeasibility: f64 = (0..M).filter(|&r| basis[r] >= n).map(|r| t[r * cols + cols - 1]).sum();
    if infeasibility > 1e-9 {
        return Err(HullOutcome::OriginOutside);
    }
    // Drive the artificials left at zero out of the basis; one that cannot leave marks a
    // redundant row: the points do not span wrench space.
    for r in 0..M {
        if basis[r] >= n {
            let Some(j) = (0..n).filter(|&j| !in_basis[j]).max_by(|&a, &b| {
                t[r * cols + a].abs().partial_cmp(&t[r * cols + b].abs()).unwrap_or(std::cmp::Ordering::Equal)
            }) else {
                return Err(HullOutcome::Flat);
            };
            if t[r * cols + j].abs() <= 1e-9 {
                return Err(HullOutcome::Flat);
            }
            pivot(t, cols, M + 1, r, j);
            basis[r] = j;
            in_basis[j] = true;
        }
    }
    let mut out = [0; M];
    out.copy_from_slice(&basis[..M]);
    Ok(out)
}

/// A pivot of the tableau `t` (`rows` rows of `cols`) on row `r`, column `j`.
fn pivot(t: &mut [f64], cols: usize, rows: usize, r: usize, j: usize) {
    let p = t[r * cols + j];
    let (before, rest) = t.split_at_mut(r * cols);
    let (row, after) = rest.split_at_mut(cols);
    for x in row.iter_mut() {
        *x /= p;
    }
    for other in before.chunks_exact_mut(cols).chain(after.chunks_exact_mut(cols)).take(rows - 1) {
        let f = other[j];
        if f != 0.0 {
            for (x, y) in other.iter_mut().zip(row.iter()) {
                *x -= f * y;
            }
        }
    }
}

/// The distance from the origin to the boundary of the set `s`, starting from the seven
/// points `start` (whose hull holds the origin, from [`origin_simplex`]).
pub fn boundary_distance(data: &mut HullData, start: &[Wrench; DIM + 1], s: &dyn Support) -> Result<f64, HullOutcome> {
    let scale = start.iter().flat_map(|w| w.iter()).fold(0.0_f64, |m, v| m.max(v.abs())).max(1e-300);
    let eps = 1e-12 * scale;
    data.points.clear();
    data.points.extend_from_slice(start);
    data.facets.clear();
    data.dist.clear();
    data.visible.clear();
    data.free.clear();
    let mut interior = [0.0; DIM];
    for p in start {
        for i in 0..DIM {
            interior[i] += p[i] / (DIM + 1) as f64;
        }
    }
    // The start's facets: facet k leaves out vertex k; across the ridge opposite vertex v
    // lies the facet that leaves out v. Their planes are the rows of the inverse of
    // [w_k; 1] (the barycentric coordinates: row k vanishes on facet k and is 1 at
    // vertex k), or, when that is not accurate to the tolerance, each from its vertices.
    let from_inverse = start_planes(start, scale);
    for k in 0..=DIM {
        let mut verts = [0u32; DIM];
        let mut i = 0;
        for v in 0..=DIM {
            if v != k {
                verts[i] = v as u32;
                i += 1;
            }
        }
        let (normal, offset) = match &from_inverse {
            Some(planes) => planes[k],
            None => match plane(&data.points, &verts, &interior) {
                Some(pl) => pl,
                None => return Err(HullOutcome::Flat),
            },
        };
        let mut pl = [0.0; 8];
        pl[..DIM].copy_from_slice(&normal);
        pl[DIM] = offset;
        data.facets.push(Facet { plane: pl, verts, neigh: verts });
        data.dist.push(offset);
        data.visible.push(false);
    }
    let max_iterations = 10_000;
    for _ in 0..max_iterations {
        // The nearest facet (free slots are at +∞).
        let mut f = NONE;
        let mut d = f64::INFINITY;
        for (i, &o) in data.dist.iter().enumerate() {
            if o < d {
                d = o;
                f = i as u32;
            }
        }
        if f == NONE {
            return Err(HullOutcome::Numerical);
        }
        let u = normal_of(&data.facets[f as usize]);
        let (p, h) = s.support(&u);
        if h <= d + eps * (1.0 + h.abs()) {
            // The answer's plane again from its own vertices, free of the rounding that
            // the pencil construction of the new facets accumulates.
            let verts = data.facets[f as usize].verts;
            let d = plane(&data.points, &verts, &interior).map_or(d, |(_, b)| b);
            return Ok(d.max(0.0));
        }
        if data.points.len() >= NONE as usize || !expand(data, f, p, eps) {
            return Err(HullOutcome::Numerical);
        }
        if data.facets.len() > MAX_FACETS {
            return Err(HullOutcome::Numerical);
        }
    }
    Err(HullOutcome::Numerical)
}

/// The planes of the facets of the simplex `start` (facet k leaves out vertex k), unit
/// normals pointing out, from the inverse of the 7 × 7 matrix of columns [w_k; 1]; None
/// when it is singular or a vertex lies off its facets' planes by more than 1e-9 of the
/// scale (the planes then come from the vertices one facet at a time).
fn start_planes(start: &[Wrench; DIM + 1], scale: f64) -> Option<[(Wrench, f64); DIM + 1]> {
    let a = nalgebra::SMatrix::<f64, { DIM + 1 }, { DIM + 1 }>::from_fn(|r, c| if r < DIM { start[c][r] } else { 1.0 });
    let inv = a.try_inverse()?;
    let mut out = [([0.0; DIM], 0.0); DIM + 1];
    for k in 0..=DIM {
        // Row k: λ_k(x) = r·x + r₆ > 0 inside; the outward normal is −r.
        let mut n = [0.0; DIM];
        for i in 0..DIM {
            n[i] = -inv[(k, i)];
        }
        let len = dot(&n, &n).sqrt();
        if !(len.is_finite() && len > 0.0) {
            return None;
        }
        for x in &mut n {
            *x /= len;
        }
        let offset = inv[(k, DIM)] / len;
        for (v, w) in start.iter().enumerate() {
            if v != k && (dot(&n, w) - offset).abs() > 1e-9 * scale {
                return None;
            }
        }
        out[k] = (n, offset);
    }
    Some(out)
}

#[inline]
fn normal_of(f: &Facet) -> Wrench {
    let mut u = [0.0; DIM];
    u.copy_from_slice(&f.plane[..DIM]);
    u
}

/// Where `x` is in `a` (`DIM` when it is not), without a branch per element.
#[inline]
fn slot_of(a: &[u32; DIM], x: u32) -> usize {
    // Σ t·[a_t = x] + DIM·[x absent], the vertices and neighbours being distinct.
    let mut s = 0;
    let mut found = 0;
    for (t, &y) in a.iter().enumerate() {
        let e = (y == x) as usize;
        s += e * t;
        found |= e;
    }
    s + (1 - found) * DIM
}

/// The signed distance of `p` above the plane of `f`.
#[inline]
fn above(f: &Facet, p: &Wrench) -> f64 {
    let a = &f.plane;
    a[0] * p[0] + a[1] * p[1] + a[2] * p[2] + a[3] * p[3] + a[4] * p[4] + a[5] * p[5] - a[6]
}

/// Add point `p` (seen by facet `f`): remove the facets that see it and join it to the
/// horizon. False when rounding left the polytope inconsistent.
fn expand(data: &mut HullData, f: u32, p: Wrench, eps: f64) -> bool {
    let q = data.points.len() as u32;
    data.points.push(p);
    let facets = &mut data.facets;
    let visible = &mut data.visible;
    // The facets that see p: a connected patch around f (a free slot is never a
    // neighbour of a facet of the polytope).
    data.seen.clear();
    data.stack.clear();
    data.stack.push(f);
    visible[f as usize] = true;
    // plane[7] keeps p's signed distance above each facet tested, for the new planes.
    facets[f as usize].plane[7] = above(&facets[f as usize], &p);
    while let Some(g) = data.stack.pop() {
        data.seen.push(g);
        let neigh = facets[g as usize].neigh;
        for n in neigh {
            let fc = &mut facets[n as usize];
            if !visible[n as usize] {
                let a = above(fc, &p);
                fc.plane[7] = a;
                if a > eps {
                    visible[n as usize] = true;
                    data.stack.push(n);
                }
            }
        }
    }
    // A new facet per horizon ridge (between a facet v that sees p and one g that does
    // not): v with p in place of the vertex across the ridge. Its plane holds the ridge,
    // as the planes of v and g do: it is in their pencil, s_v·u_g − s_g·u_v with s the
    // signed distances of p (s_v > 0, s_g ≤ 0), both weights non-negative, so the normal
    // points out. The ridge's slot in v then names the new facet, for the linking below.
    data.fresh.clear();
    for n in 0..data.seen.len() {
        let v = data.seen[n] as usize;
        let fv = facets[v];
        let sv = fv.plane[7];
        for i in 0..DIM {
            let g = fv.neigh[i] as usize;
            if visible[g] {
                continue;
            }
            let pg = facets[g].plane;
            let sg = pg[7];
            let mut pl = [0.0; 8];
            for k in 0..=DIM {
                pl[k] = sv * pg[k] - sg * fv.plane[k];
            }
            let len2 = pl[0] * pl[0] + pl[1] * pl[1] + pl[2] * pl[2] + pl[3] * pl[3] + pl[4] * pl[4] + pl[5] * pl[5];
            let len = len2.sqrt();
            if !(len > 1e-12 * sv) {
                return false;
            }
            let inv = 1.0 / len;
            for x in &mut pl[..=DIM] {
                *x *= inv;
            }
            let mut verts = fv.verts;
            verts[i] = q;
            let mut neigh = [NONE; DIM];
            neigh[i] = g as u32;
            let facet = Facet { plane: pl, verts, neigh };
            let id = match data.free.pop() {
                Some(id) => {
                    facets[id as usize] = facet;
                    data.dist[id as usize] = pl[DIM];
                    visible[id as usize] = false;
                    id
                }
                None => {
                    facets.push(facet);
                    data.dist.push(pl[DIM]);
                    visible.push(false);
                    (facets.len() - 1) as u32
                }
            };
            let slot = slot_of(&facets[g].neigh, v as u32);
            if slot == DIM {
                return false;
            }
            facets[g].neigh[slot] = id;
            facets[v].neigh[i] = id;
            data.fresh.push((id, v as u32, i));
        }
    }
    if data.fresh.len() < DIM {
        return false;
    }
    // The new facets meet one another across the ridges through p. New facet F (from
    // ridge i of v) across its ridge k holds p and T = v minus its vertices i and k; the
    // facets around T that see p form a chain from v, which is walked (leaving each
    // across the ridge that keeps T and drops the vertex shared with the last) to its
    // end, whose ridge onto the horizon names the new facet across. Both sides are
    // linked at once.
    let limit = data.seen.len() + 1;
    for n in 0..data.fresh.len() {
        let (id, v, i) = data.fresh[n];
        for k in 0..DIM {
            if facets[id as usize].neigh[k] != NONE {
                continue;
            }
            let mut cur = v as usize;
            let mut cslot = k;
            let mut oslot = i;
            let mut steps = 0;
            let across = loop {
                let leave = facets[cur].neigh[cslot] as usize;
                if !visible[leave] {
                    break leave;
                }
                steps += 1;
                if steps > limit {
                    return false;
                }
                let other = facets[cur].verts[oslot];
                let fl = &facets[leave];
                let (j, s) = (slot_of(&fl.neigh, cur as u32), slot_of(&fl.verts, other));
                if j == DIM || s == DIM {
                    return false;
                }
                cur = leave;
                cslot = s;
                oslot = j;
            };
            // The new facet across is cur with p in place of its vertex at cslot; the
            // vertex it does not share with F is at oslot.
            if facets[across].neigh[oslot] != NONE {
                return false;
            }
            facets[id as usize].neigh[k] = across as u32;
            facets[across].neigh[oslot] = id;
        }
    }
    for n in 0..data.seen.len() {
        let v = data.seen[n] as usize;
        data.dist[v] = f64::INFINITY;
        visible[v] = false;
        data.free.push(v as u32);
    }
    true
}

/// The hyperplane through six points, `normal · x = offset`, the normal of unit length
/// and pointing away from `interior`; None when the points are affinely dependent.
fn plane(points: &[Wrench], verts: &[u32; DIM], interior: &Wrench) -> Option<(Wrench, f64)> {
    let p0 = points[verts[0] as usize];
    // Rows p_k − p_0 (k = 1..5); the normal spans their null space. Gaussian elimination
    // with full pivoting, then back substitution with the free column set to 1.
    let mut a = [[0.0; DIM]; DIM - 1];
    let mut size = 0.0_f64;
    for k in 1..DIM {
        let pk = points[verts[k] as usize];
        for i in 0..DIM {
            a[k - 1][i] = pk[i] - p0[i];
            size = size.max(a[k - 1][i].abs());
        }
    }
    if size == 0.0 {
        return None;
    }
    let mut col = [0, 1, 2, 3, 4, 5];
    for r in 0..DIM - 1 {
        let (mut br, mut bc, mut bv) = (r, r, 0.0);
        for rr in r..DIM - 1 {
            for cc in r..DIM {
                let v = a[rr][col[cc]].abs();
                if v > bv {
                    (br, bc, bv) = (rr, cc, v);
                }
            }
        }
        if bv <= 1e-13 * size {
            return None;
        }
        a.swap(r, br);
        col.swap(r, bc);
        let piv = a[r][col[r]];
        for rr in r + 1..DIM - 1 {
            let f = a[rr][col[r]] / piv;
            if f != 0.0 {
                for cc in r..DIM {
                    a[rr][col[cc]] -= f * a[r][col[cc]];
                }
            }
        }
    }
    let mut x = [0.0; DIM];
    x[col[DIM - 1]] = 1.0;
    for r in (0..DIM - 1).rev() {
        let mut s = 0.0;
        for cc in r + 1..DIM {
            s += a[r][col[cc]] * x[col[cc]];
        }
        x[col[r]] = -s / a[r][col[r]];
    }
    let norm = dot(&x, &x).sqrt();
    if !(norm.is_finite() && norm > 0.0) {
        return None;
    }
    for v in &mut x {
        *v /= norm;
    }
    let mut offset = dot(&x, &p0);
    if dot(&x, interior) > offset {
        for v in &mut x {
            *v = -*v;
        }
        offset = -offset;
    }
    Some((x, offset))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cross-polytope ±e_i: its facets are at distance 1/√6 from the origin.
    #[test]
    fn the_cross_polytope_is_one_over_root_six_away() {
        let mut pts = Vec::new();
        for i in 0..DIM {
            for s in [1.0, -1.0] {
                let mut w = [0.0; DIM];
                w[i] = s;
                pts.push(w);
            }
        }
        let mut data = HullData::new();
        let idx = origin_simplex(&mut data, &pts).unwrap();
        let start = idx.map(|i| pts[i]);
        let d = boundary_distance(&mut data, &start, &PointSet(&pts)).unwrap();
        assert!((d - 1.0 / 6f64.sqrt()).abs() < 1e-12, "{d}");
    }

    /// The cube [−1, 1]⁶ with the origin moved to (0.5, 0, …): the nearest facet is the
    /// face x₀ = 1, 0.5 away.
    #[test]
    fn an_offset_cube_is_as_far_as_its_nearest_face() {
        let mut pts = Vec::new();
        for bits in 0..64u32 {
            let mut w = [0.0; DIM];
            for i in 0..DIM {
                w[i] = if bits >> i & 1 == 1 { 1.0 } else { -1.0 };
            }
            w[0] -= 0.5;
            pts.push(w);
        }
        let mut data = HullData::new();
        let idx = origin_simplex(&mut data, &pts).unwrap();
        let start = idx.map(|i| pts[i]);
        let d = boundary_distance(&mut data, &start, &PointSet(&pts)).unwrap();
        assert!((d - 0.5).abs() < 1e-12, "{d}");
    }

    #[test]
    fn the_origin_outside_or_a_flat_set_is_said_so() {
        let mut data = HullData::new();
        let shifted: Vec<Wrench> =
            (0..10).map(|i| [1.0 + i as f64, 1.0, (i * i) as f64, 0.5, -1.0, i as f64]).collect();
        assert_eq!(origin_simplex(&mut data, &shifted), Err(HullOutcome::OriginOutside));
        // Points in the hyperplane w₅ = 0, around the origin.
        let mut flat = Vec::new();
        for i in 0..5 {
            for s in [1.0, -1.0] {
                let mut w = [0.0; DIM];
                w[i] = s;
                flat.push(w);
            }
        }
        assert_eq!(origin_simplex(&mut data, &flat), Err(HullOutcome::Flat));
    }
}
