//! The least-squares kernels of the damped step, on buffers the fit reuses.
//!
//! The step of Eq. 4-21/4-22 as corrected (docs/thesis-corrections.md) minimises ‖J Δ + r‖² + ‖D_w Δ + r_w‖² + λ‖Δ‖²
//! (data rows, the diagonal potential-well rows, the damping rows; all in the scaled
//! variables). Instead of forming (JᵀJ + ...)⁻¹ it factors the data block once per
//! iteration, J = Q R (Householder, in place), and then, for each trial λ, eliminates
//! the diagonal rows into R with Givens rotations (MINPACK's `qrsolv`): a QR of the whole
//! augmented system [J; D_w; √λ I] at O(n³) per λ instead of O(m n²).

use nalgebra::{DMatrix, DVector};

/// Householder QR of the m × n column-major matrix `a` (m ≥ n) in place, applying the
/// same reflections to `b`. Afterwards the upper triangle of `a`'s top n rows is R,
/// `b[..n]` is (Qᵀb)[..n] and ‖b[n..]‖ is the residual of min ‖a x − b‖.
/// A zero column leaves a zero on R's diagonal.
pub fn householder_in_place(a: &mut DMatrix<f64>, b: &mut DVector<f64>) {
    let (m, n) = a.shape();
    debug_assert!(m >= n && b.len() == m);
    let data = a.as_mut_slice();
    let b = b.as_mut_slice();
    for k in 0..n {
        let (left, right) = data.split_at_mut((k + 1) * m);
        let v = &mut left[k * m + k..(k + 1) * m];
        let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm == 0.0 {
            continue;
        }
        let alpha = if v[0] > 0.0 { -norm } else { norm };
        v[0] -= alpha;
        // H = I − v vᵀ / (vᵀv/2); vᵀv/2 = norm² − alpha·v0_old = −alpha·v[0] (new v[0]).
        let half_vtv = -alpha * v[0];
        for j in 0..(n - k - 1) {
            let col = &mut right[j * m + k..(j + 1) * m];
            let dot: f64 = v.iter().zip(col.iter()).map(|(x, y)| x * y).sum();
            let s = dot / half_vtv;
            for (c, x) in col.iter_mut().zip(v.iter()) {
                *c -= s * x;
            }
        }
        let bk = &mut b[k..];
        let dot: f64 = v.iter().zip(bk.iter()).map(|(x, y)| x * y).sum();
        let s = dot / half_vtv;
        for (c, x) in bk.iter_mut().zip(v.iter()) {
            *c -= s * x;
        }
        v[0] = alpha;
        for x in v[1..].iter_mut() {
            *x = 0.0;
        }
    }
}

/// Scratch space of [`damped_solve`], allocated once.
#[derive(Debug, Clone)]
pub struct DampedScratch {
    s: DMatrix<f64>,
    c: DVector<f64>,
    row: DVector<f64>,
}

impl DampedScratch {
    /// Scratch for n unknowns.
    pub fn new(n: usize) -> Self {
        DampedScratch { s: DMatrix::zeros(n, n), c: DVector::zeros(n), row: DVector::zeros(n) }
    }
}

/// Solve min ‖R x − c‖² + Σᵢ (dᵢ xᵢ − eᵢ)² for x, where R is the upper triangle of the
/// top n × n block of `r` (from [`householder_in_place`]) and `d`, `e` describe n extra
/// diagonal rows. Givens rotations fold each diagonal row into a copy of R; then back
/// substitution. A zero pivot (a direction neither the data nor the diagonal rows see)
/// gives a zero component.
pub fn damped_solve(
    r: &DMatrix<f64>,
    c: &[f64],
    d: &[f64],
    e: &[f64],
    scratch: &mut DampedScratch,
    x: &mut DVector<f64>,
) {
    let n = d.len();
    let s = &mut scratch.s;
    for j in 0..n {
        for i in 0..n {
            s[(i, j)] = if i <= j { r[(i, j)] } else { 0.0 };
        }
    }
    scratch.c.as_mut_slice().copy_from_slice(&c[..n]);
    let cc = &mut scratch.c;
    let row = &mut scratch.row;
    for i in 0..n {
        if d[i] == 0.0 && e[i] == 0.0 {
            continue;
        }
        row.fill(0.0);
        row[i] = d[i];
        let mut rhs = e[i];
        for k in i..n {
            if row[k] == 0.0 {
                continue;
            }
            let (a, b) = (s[(k, k)], row[k]);
            let h = a.hypot(b);
            let (co, si) = (a / h, b / h);
            s[(k, k)] = h;
            row[k] = 0.0;
            for j in (k + 1)..n {
                let (u, w) = (s[(k, j)], row[j]);
                s[(k, j)] = co * u + si * w;
                row[j] = -si * u + co * w;
            }
            let (u, w) = (cc[k], rhs);
            cc[k] = co * u + si * w;
            rhs = -si * u + co * w;
        }
    }
    for i in (0..n).rev() {
        let mut acc = cc[i];
        for j in (i + 1)..n {
            acc -= s[(i, j)] * x[j];
        }
        x[i] = if s[(i, i)] != 0.0 { acc / s[(i, i)] } else { 0.0 };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    #[test]
    fn damped_solve_equals_the_normal_equations() {
        let (m, n) = (40, 7);
        let mut seed = 7;
        let a = DMatrix::from_fn(m, n, |_, _| lcg(&mut seed));
        let b = DVector::from_fn(m, |_, _| lcg(&mut seed));
        let d: Vec<f64> = (0..n).map(|i| 0.3 + 0.1 * i as f64).collect();
        let e: Vec<f64> = (0..n).map(|i| 0.05 * i as f64 - 0.1).collect();
        // Reference: (AᵀA + D²) x = Aᵀb + D e, by an SVD-free Cholesky of a well-conditioned matrix.
        let dm = DMatrix::from_diagonal(&DVector::from_vec(d.clone()));
        let lhs = a.transpose() * &a + &dm * &dm;
        let rhs = a.transpose() * &b + &dm * DVector::from_vec(e.clone());
        let want = lhs.cholesky().unwrap().solve(&rhs);

        let (mut qa, mut qb) = (a.clone(), b.clone());
        householder_in_place(&mut qa, &mut qb);
        // R is upper triangular and RᵀR = AᵀA.
        let r = qa.rows(0, n).upper_triangle();
        assert!((r.transpose() * &r - a.transpose() * &a).norm() < 1e-10);
        let mut scratch = DampedScratch::new(n);
        let mut x = DVector::zeros(n);
        damped_solve(&qa, qb.as_slice(), &d, &e, &mut scratch, &mut x);
        assert!((&x - &want).norm() < 1e-10, "{x} vs {want}");
        // The residual of the plain least squares is the tail of Qᵀb.
        let ls = a.clone().svd(true, true).solve(&b, 1e-14).unwrap();
        let tail = qb.rows(n, m - n).norm();
        assert!(((&a * ls - &b).norm() - tail).abs() < 1e-10);
    }
}
