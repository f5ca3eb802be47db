//! One fit's iterations (Sec. 4.2.1.3, App. B): the stacked residuals and Jacobian of the
//! closures and the potential well (Eq. 4-18, 4-23, B-21), Marquardt's scaling and the
//! damped Gauss–Newton step solved by QR, the adaptive step reduction, the rank check,
//! and the report of where the fit ended. [`crate::fit`] drives it; its header gives the
//! equations and their thesis numbers.

use nalgebra::{DMatrix, DVector};
use waldo_hand::{forward_kinematics_record, tip_param_jacobian, Finger, HandData, HandModel, HandProfile, ParamId};

use crate::error::CalibError;
use crate::fit::{CalibOptions, Progress, WELL_SCALE_RANGE};
use crate::qr::{damped_solve, householder_in_place, DampedScratch};
use crate::report::{Mode, PairReport, ParamReport, Report, RodsReport, RowClosure, Stop, PRESSED_RHO};
use crate::rows::{non_finite_closure, row_place, Sample};
use crate::select::Selection;

/// The exponent m of the potential well (Eq. 4-17 with m = 10, B-16).
const WELL_POWER: i32 = 10;

/// The Gauss–Newton row of the well, (e + e′Δ)², models the well's cost e² = N·u²⁰ with
/// curvature 2e′² = 200·N·u¹⁸/ρ², but its true curvature is 380·N·u¹⁸/ρ². The well is
/// separable, so its exact second-order model costs nothing: the row (e/k + k·e′Δ)²
/// with k² = 19/10 has the true gradient 2ee′ and the true curvature. Near a well wall
/// the plain Gauss–Newton row overshoots and the steps oscillate (about twice as many
/// iterations on noisy data); the minimum sought is the same.
const NEWTON_WELL_RESIDUAL: f64 = 0.725_476_250_110_011_6; // sqrt(10/19)

/// How the iteration ended.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Outcome {
    pub(crate) iterations: usize,
    pub(crate) stop: Stop,
    pub(crate) singular_ratio: f64,
}

/// The state of one fit: the data, the free parameters and every buffer the iterations
/// reuse (model and data apart: a new `HandModel` per trial, one `HandData`).
pub(crate) struct Fit {
    pub(crate) samples: Vec<Sample>,
    pub(crate) ids: Vec<ParamId>,
    pub(crate) rho: Vec<f64>,
    /// Starting profile: the fixed parameters keep its values.
    pub(crate) base: HandProfile,
    /// Well centre p0 of each free parameter.
    pub(crate) p0: Vec<f64>,
    /// Current free parameter values.
    pub(crate) x: Vec<f64>,
    /// Column of each ParamId in the Jacobian, or usize::MAX when fixed.
    pub(crate) col_of: [usize; ParamId::COUNT],
    pub(crate) sqrt_n: f64,
    pub(crate) data: HandData,
    /// Data Jacobian (3N × n), scaled and factored in place each iteration.
    pub(crate) jac: DMatrix<f64>,
    /// Data residual Δd (3N), then −Qᵀ Δd after the factorisation.
    pub(crate) res: DVector<f64>,
    /// Trial residuals.
    pub(crate) trial_res: DVector<f64>,
    /// Marquardt scale w_i = max over rows of ‖∂Δd_n/∂p_i‖ (running maximum).
    pub(crate) w: Vec<f64>,
    /// The factor on the well centre's lengths (1 unless rods scale it).
    pub(crate) well_scale: f64,
}

impl Fit {
    pub(crate) fn new(samples: Vec<Sample>, ids: Vec<ParamId>, initial: &HandProfile, well: &HandProfile) -> Self {
        let n = ids.len();
        let m = 3 * samples.len();
        let mut col_of = [usize::MAX; ParamId::COUNT];
        for (c, id) in ids.iter().enumerate() {
            col_of[id.0] = c;
        }
        Fit {
            sqrt_n: (samples.len() as f64).sqrt(),
            rho: ids.iter().map(|id| id.rho()).collect(),
            p0: ids.iter().map(|id| well.param(*id)).collect(),
            x: ids.iter().map(|id| initial.param(*id)).collect(),
            base: *initial,
            col_of,
            data: HandData::new(),
            jac: DMatrix::zeros(m, n),
            res: DVector::zeros(m),
            trial_res: DVector::zeros(m),
            w: vec![0.0; n],
            well_scale: 1.0,
            samples,
            ids,
        }
    }

    pub(crate) fn profile_at(&self, x: &[f64]) -> HandProfile {
        let mut p = self.base;
        for (id, v) in self.ids.iter().zip(x) {
            p.set_param(*id, *v);
        }
        p
    }

    /// Well residual and its derivative for free parameter i at value v (Eq. 4-17,
    /// docs/thesis-corrections.md): e = √N·u¹⁰, de/dp = √N·10·u⁹/ρ with u = (v − p0)/ρ.
    #[inline]
    pub(crate) fn well_row(&self, i: usize, v: f64) -> (f64, f64) {
        let u = (v - self.p0[i]) / self.rho[i];
        let u9 = u.powi(WELL_POWER - 1);
        (self.sqrt_n * u9 * u, self.sqrt_n * WELL_POWER as f64 * u9 / self.rho[i])
    }

    pub(crate) fn well_cost(&self, x: &[f64]) -> f64 {
        (0..x.len()).map(|i| self.well_row(i, x[i]).0.powi(2)).sum()
    }

    /// Data residuals Δd_n = d_T − d_f (B-11) at `x` into `out`; the sum of squares, or
    /// `None` when the profile is unusable (a length ≤ 0) or a tip is not finite.
    pub(crate) fn residuals(&mut self, x: &[f64], jacobian: bool, into_trial: bool) -> Option<f64> {
        let profile = self.profile_at(x);
        if profile.validate().is_err() {
            return None;
        }
        let model = HandModel::new(profile);
        if jacobian {
            self.jac.fill(0.0);
        }
        let mut sum = 0.0;
        for (n, s) in self.samples.iter().enumerate() {
            forward_kinematics_record(&model, &mut self.data, &s.record);
            let closure = self.data.tip(Finger::Thumb) - self.data.tip(s.pair); // Eq. 4-2
            let (d, map) = s.residual(&closure);
            let out = if into_trial { &mut self.trial_res } else { &mut self.res };
            out[3 * n] = d.x;
            out[3 * n + 1] = d.y;
            out[3 * n + 2] = d.z;
            sum += d.norm_squared();
            if jacobian {
                // B-14: Ĵ_T Δp_T − Ĵ_f Δp_f, over the free columns (through the rod's
                // map for a separation row).
                for (digit, sign) in [(Finger::Thumb, 1.0), (s.pair, -1.0)] {
                    for (id, col) in tip_param_jacobian(&model, &self.data, &s.record, digit).iter() {
                        let c = self.col_of[id.0];
                        if c != usize::MAX {
                            let col = map.map_or(col, |m| m * col);
                            for k in 0..3 {
                                self.jac[(3 * n + k, c)] += sign * col[k];
                            }
                        }
                    }
                }
            }
        }
        let jacobian_finite = !jacobian || self.jac.iter().all(|v| v.is_finite());
        (sum.is_finite() && jacobian_finite).then_some(sum)
    }

    /// Update the Marquardt scale from the current Jacobian (Eq. 4-19, B-24 as corrected in docs/thesis-corrections.md):
    /// w_i = max over rows of ‖∂Δd_n/∂p_i‖, kept as a running maximum (Moré).
    pub(crate) fn update_scale(&mut self) {
        let rows = self.samples.len();
        for (c, w) in self.w.iter_mut().enumerate() {
            let col = self.jac.column(c);
            let mut best = 0.0f64;
            for n in 0..rows {
                let v = col[3 * n].powi(2) + col[3 * n + 1].powi(2) + col[3 * n + 2].powi(2);
                best = best.max(v);
            }
            *w = w.max(best.sqrt());
        }
    }

    pub(crate) fn run(
        &mut self,
        opts: &CalibOptions,
        progress: &mut dyn FnMut(Progress),
    ) -> Result<Outcome, CalibError> {
        let n = self.ids.len();
        let rows = self.samples.len() as f64;
        let x0 = self.x.clone();
        let Some(mut data_cost) = self.residuals(&x0, true, false) else {
            return Err(self.non_finite_error(&x0, "starting"));
        };
        let mut cost = data_cost + self.well_cost(&self.x);
        if !cost.is_finite() {
            // The well's residual ((p − p0)/ρ)¹⁰ overflows: name the parameter farthest out.
            let (i, u) = (0..n).map(|i| (i, ((x0[i] - self.p0[i]) / self.rho[i]).abs())).fold((0, 0.0), |a, b| {
                if b.1 > a.1 {
                    b
                } else {
                    a
                }
            });
            return Err(CalibError::NonFinite {
                what: "well-centre",
                detail: format!(
                    "is {u:.1e} ρ from the starting profile in `{}`, where the potential well's residual overflows",
                    self.ids[i].field()
                ),
            });
        }
        let start_cost = cost;
        let mut scratch = DampedScratch::new(n);
        let mut step = DVector::zeros(n);
        let mut trial = vec![0.0; n];
        let (mut d, mut e, mut dw, mut rw) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut lambda = 0.0;
        let mut nu = 2.0;
        let mut singular_ratio = 0.0;
        let mut iterations = 0;
        let mut accepted_any = false;
        let stop = loop {
            // Scale the columns (Δp = S Δq, S = W^(-1/2)) and factor the data block.
            self.update_scale();
            for c in 0..n {
                let s = if self.w[c] > 0.0 { 1.0 / self.w[c] } else { 1.0 };
                self.jac.column_mut(c).scale_mut(s);
            }
            self.res.neg_mut();
            householder_in_place(&mut self.jac, &mut self.res);
            if iterations == 0 {
                singular_ratio = self.check_rank(opts.degenerate_ratio)?;
                // Initial damping: 1e-3 of the largest diagonal of the scaled CᵀC.
                let max_diag = (0..n).map(|c| self.jac.view((0, c), (c + 1, 1)).norm_squared()).fold(0.0, f64::max);
                lambda = 1e-3 * max_diag.max(1e-12);
            }
            if data_cost <= rows * 1e-20 && self.well_cost(&self.x) <= rows * 1e-20 {
                break Stop::ExactFit; // closure below 1e-10 mm everywhere
            }
            if iterations >= opts.max_iterations {
                break Stop::IterationLimit;
            }
            iterations += 1;
            for i in 0..n {
                let s = if self.w[i] > 0.0 { 1.0 / self.w[i] } else { 1.0 };
                let (r, dr) = self.well_row(i, self.x[i]);
                rw[i] = r * NEWTON_WELL_RESIDUAL;
                dw[i] = dr * s / NEWTON_WELL_RESIDUAL;
            }
            let c_norm2: f64 = self.res.rows(0, n).norm_squared();
            // Inner loop: raise λ until a step lowers the cost (Levenberg–Marquardt).
            let mut accepted = None;
            for _trial in 0..64 {
                for i in 0..n {
                    d[i] = (dw[i] * dw[i] + lambda).sqrt();
                    e[i] = if d[i] > 0.0 { -dw[i] * rw[i] / d[i] } else { 0.0 };
                }
                damped_solve(&self.jac, self.res.as_slice(), &d, &e, &mut scratch, &mut step);
                let mut max_rho = 0.0f64;
                for i in 0..n {
                    let s = if self.w[i] > 0.0 { 1.0 / self.w[i] } else { 1.0 };
                    let dp = step[i] * s;
                    trial[i] = self.x[i] + dp;
                    max_rho = max_rho.max((dp / self.rho[i]).abs());
                }
                if !max_rho.is_finite() || max_rho > opts.max_step_rho {
                    lambda *= nu;
                    nu *= 2.0;
                    continue;
                }
                // Reduction predicted by the linearised system (damping excluded).
                let mut rs = 0.0;
                for i in 0..n {
                    let mut acc = -self.res[i];
                    for j in i..n {
                        acc += self.jac[(i, j)] * step[j];
                    }
                    rs += acc * acc;
                }
                let mut pred = c_norm2 - rs;
                for i in 0..n {
                    pred += rw[i] * rw[i] - (rw[i] + dw[i] * step[i]).powi(2);
                }
                let new_cost = self.residuals(&trial, false, true).map(|dc| (dc, dc + self.well_cost(&trial)));
                match new_cost {
                    Some((dc, c)) if c < cost && pred > 0.0 => {
                        let gain = (cost - c) / pred;
                        lambda *= (1.0f64 / 3.0).max(1.0 - (2.0 * gain - 1.0).powi(3));
                        nu = 2.0;
                        accepted = Some((dc, c, max_rho));
                        break;
                    }
                    _ => {
                        lambda *= nu;
                        nu *= 2.0;
                        if lambda > 1e30 {
                            break;
                        }
                    }
                }
            }
            let Some((dc, new_cost, max_rho)) = accepted else {
                // No damping gives a lower cost: at a minimum to rounding, unless the
                // gradient says otherwise.
                break if self.gradient_cosine(&dw, &rw) <= 1e-6 { Stop::NoFurtherReduction } else { Stop::Stuck };
            };
            accepted_any = true;
            let rel = (cost - new_cost) / cost;
            self.x.copy_from_slice(&trial);
            cost = new_cost;
            data_cost = dc;
            progress(Progress { iteration: iterations, rms_mm: (data_cost / rows).sqrt(), lambda });
            if rel <= opts.cost_tolerance && max_rho <= opts.step_tolerance_rho {
                break Stop::Converged;
            }
            if self.residuals(&trial, true, false).is_none() {
                return Err(self.non_finite_error(&trial, "fitted"));
            }
        };
        if !accepted_any && !stop.converged() && cost >= start_cost {
            return Err(CalibError::NoProgress { iterations, rms_mm: (data_cost / rows).sqrt() });
        }
        Ok(Outcome { iterations, stop, singular_ratio })
    }

    /// The largest cosine between the stacked residual and a column of the stacked
    /// scaled Jacobian (MINPACK's gradient test), from the factored data block.
    pub(crate) fn gradient_cosine(&self, dw: &[f64], rw: &[f64]) -> f64 {
        let n = self.ids.len();
        let r_norm = (self.res.norm_squared() + rw.iter().map(|v| v * v).sum::<f64>()).sqrt();
        if r_norm == 0.0 {
            return 0.0;
        }
        let mut worst = 0.0f64;
        for j in 0..n {
            // (JS)ᵀ(−b) column j = −Σ_i R_ij b_i; plus the well row.
            let mut g = 0.0;
            let mut col2 = dw[j] * dw[j];
            for i in 0..=j {
                g -= self.jac[(i, j)] * self.res[i];
                col2 += self.jac[(i, j)].powi(2);
            }
            g += dw[j] * rw[j];
            if col2 > 0.0 {
                worst = worst.max(g.abs() / (col2.sqrt() * r_norm));
            }
        }
        worst
    }

    /// Rank check on the scaled data Jacobian (no well rows): its singular values are
    /// those of R. Returns σmin/σmax, or the degenerate error naming the parameters
    /// that dominate the weakest direction.
    pub(crate) fn check_rank(&self, threshold: f64) -> Result<f64, CalibError> {
        let n = self.ids.len();
        let r = self.jac.view((0, 0), (n, n)).upper_triangle();
        // Bounded: a Jacobian of extreme values must not stall the iterative SVD.
        let Some(svd) = nalgebra::SVD::try_new(r, false, true, 5.0 * f64::EPSILON, 1000) else {
            return Err(CalibError::Degenerate {
                ratio: 0.0,
                weakest: "(the SVD did not converge)".into(),
                zero_length: None,
            });
        };
        let (mut lo, mut hi, mut k_lo) = (f64::INFINITY, 0.0f64, 0);
        for (k, s) in svd.singular_values.iter().enumerate() {
            if *s < lo {
                lo = *s;
                k_lo = k;
            }
            hi = hi.max(*s);
        }
        let ratio = if hi > 0.0 { lo / hi } else { 0.0 };
        if ratio.is_finite() && ratio >= threshold {
            return Ok(ratio);
        }
        let weakest = match &svd.v_t {
            Some(vt) => {
                let v = vt.row(k_lo);
                let mut idx: Vec<usize> = (0..n).collect();
                idx.sort_by(|a, b| v[*b].abs().total_cmp(&v[*a].abs()));
                idx.iter()
                    .take(3)
                    .filter(|i| v[**i].abs() > 0.1)
                    .map(|i| self.ids[*i].field())
                    .collect::<Vec<_>>()
                    .join(", ")
            }
            None => String::new(),
        };
        let zero_length = svd.v_t.as_ref().and_then(|vt| self.zero_length_behind(vt.row(k_lo).iter().copied()));
        Err(CalibError::Degenerate { ratio, weakest, zero_length })
    }

    /// A zero bone length of the current profile (the starting one, at the rank check)
    /// in the digit that dominates the weakest direction `v` (weights of the free
    /// parameters): the field of the first such length, e.g. `ring.lengths[2]`.
    pub(crate) fn zero_length_behind(&self, v: impl Iterator<Item = f64>) -> Option<String> {
        let profile = self.profile_at(&self.x);
        let mut weight = [0.0f64; 5];
        for (id, w) in self.ids.iter().zip(v) {
            weight[Finger::ALL.iter().position(|f| *f == id.digit())?] += w * w;
        }
        let (k, _) = weight.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1))?;
        let digit = Finger::ALL[k];
        ParamId::of(digit)
            .find(|id| id.kind() == waldo_hand::ParamKind::Length && profile.param(*id) == 0.0)
            .map(|id| id.field())
    }

    /// Why the residuals (or their Jacobian) at `x` are not finite: the first row whose
    /// fingertip, closure, squared closure or closure derivative is not, or the sum of
    /// squares overflowing, named by the row's line (or its place among the paired rows
    /// when it has no line).
    pub(crate) fn non_finite_error(&mut self, x: &[f64], what: &'static str) -> CalibError {
        let profile = self.profile_at(x);
        if let Err(source) = profile.validate() {
            return CalibError::Profile { what, source };
        }
        let model = HandModel::new(profile);
        let mut sum = 0.0f64;
        let mut largest: Option<(f64, usize)> = None;
        for (k, s) in self.samples.iter().enumerate() {
            let fail =
                |why: String| CalibError::NonFinite { what, detail: format!("gives {why} {}", row_place(s.line, k)) };
            if let Some(why) = non_finite_closure(&model, &mut self.data, &s.record, s.pair) {
                return fail(why);
            }
            let closure = self.data.tip(Finger::Thumb) - self.data.tip(s.pair);
            let (d, map) = s.residual(&closure);
            let d2 = d.norm_squared();
            if !d2.is_finite() {
                return fail(format!("a thumb–{} residual too large to square", s.pair.name()));
            }
            sum += d2;
            if !matches!(largest, Some((v, _)) if v >= d2) {
                largest = Some((d2, k));
            }
            for (digit, _) in [(Finger::Thumb, 1.0), (s.pair, -1.0)] {
                let finite = tip_param_jacobian(&model, &self.data, &s.record, digit)
                    .iter()
                    .all(|(_, col)| map.map_or(col, |m| m * col).iter().all(|v| v.is_finite()));
                if !finite {
                    return fail(format!("a non-finite derivative of the thumb–{} closure", s.pair.name()));
                }
            }
        }
        let detail = match largest {
            Some((d2, k)) if !sum.is_finite() => format!(
                "gives closures whose sum of squares overflows (the largest, thumb–{} {:.1e} mm, {})",
                self.samples[k].pair.name(),
                d2.sqrt(),
                row_place(self.samples[k].line, k)
            ),
            _ => "gives a non-finite closure".to_string(),
        };
        CalibError::NonFinite { what, detail }
    }

    /// The factor s on the well centre's free lengths L0 that best maps them onto the
    /// fitted ones: min Σ ((L − s·L0)/ρ)², s = Σ L·L0/ρ² / Σ L0²/ρ².
    pub(crate) fn best_well_scale(&self, centre: &HandProfile) -> f64 {
        let (mut num, mut den) = (0.0, 0.0);
        for (id, v) in self.ids.iter().zip(&self.x) {
            if id.kind() == waldo_hand::ParamKind::Length {
                let (l0, r2) = (centre.param(*id), id.rho().powi(2));
                num += v * l0 / r2;
                den += l0 * l0 / r2;
            }
        }
        let s = num / den;
        if s.is_finite() && s > 0.0 {
            s.clamp(WELL_SCALE_RANGE.0, WELL_SCALE_RANGE.1)
        } else {
            self.well_scale
        }
    }

    /// The closure of every row under a profile, and the per-pair RMS.
    pub(crate) fn closures(&mut self, profile: &HandProfile) -> Vec<RowClosure> {
        let model = HandModel::new(*profile);
        self.samples
            .iter()
            .map(|s| {
                forward_kinematics_record(&model, &mut self.data, &s.record);
                let d = s.error(&(self.data.tip(Finger::Thumb) - self.data.tip(s.pair)));
                let separation_mm = (s.separation > 0.0).then_some(s.separation);
                RowClosure {
                    line: s.line,
                    pair: s.pair,
                    separation_mm,
                    closure_mm: d.norm(),
                    delta_mm: [d.x, d.y, d.z],
                }
            })
            .collect()
    }

    #[allow(clippy::too_many_arguments)]
    pub(crate) fn report(
        &mut self,
        fitted: &HandProfile,
        initial: &HandProfile,
        well: &HandProfile,
        pairs: &[Finger],
        opts: &CalibOptions,
        selection: &Selection,
        outcome: Outcome,
        skipped_rows: usize,
    ) -> Report {
        let rows = self.closures(fitted);
        let start_rows = self.closures(initial);
        // The pinch rows' closure is the thumb–pair tip distance (docs/commands.md, `waldo calibrate`); a rod row's
        // error is its distance less the rod's length, reported apart.
        let rms = |rs: &[RowClosure], f: Option<Finger>, rods: bool| {
            let v: Vec<f64> = rs
                .iter()
                .filter(|r| (f.is_none() || f == Some(r.pair)) && r.separation_mm.is_some() == rods)
                .map(|r| r.closure_mm)
                .collect();
            ((v.iter().map(|x| x * x).sum::<f64>()) / v.len().max(1) as f64).sqrt()
        };
        let pair_reports = pairs
            .iter()
            .filter(|f| rows.iter().any(|r| r.pair == **f && r.separation_mm.is_none()))
            .map(|f| {
                let pinch = |r: &&RowClosure| r.pair == *f && r.separation_mm.is_none();
                let points = rows.iter().filter(pinch).count();
                let max_mm = rows.iter().filter(pinch).map(|r| r.closure_mm).fold(0.0, f64::max);
                let report = PairReport {
                    rms_mm: rms(&rows, Some(*f), false),
                    points,
                    initial_rms_mm: rms(&start_rows, Some(*f), false),
                    max_mm,
                };
                (f.name().to_string(), report)
            })
            .collect();
        let rod_points = rows.iter().filter(|r| r.separation_mm.is_some()).count();
        let rods = (rod_points > 0).then(|| RodsReport {
            rms_mm: rms(&rows, None, true),
            points: rod_points,
            initial_rms_mm: rms(&start_rows, None, true),
            fix_scale: false,
        });
        let params: Vec<ParamReport> = self
            .ids
            .iter()
            .map(|id| {
                let (start, v, p0, rho) = (initial.param(*id), fitted.param(*id), well.param(*id), id.rho());
                let from_well = (v - p0) / rho;
                ParamReport {
                    name: id.field(),
                    start,
                    fitted: v,
                    well: p0,
                    rho,
                    moved_rho: (v - start) / rho,
                    from_well_rho: from_well,
                    pressed: from_well.abs() > PRESSED_RHO,
                }
            })
            .collect();
        // Held although their digit is paired and the method fits their kind.
        let paired_digits: Vec<Finger> = std::iter::once(Finger::Thumb).chain(pairs.iter().copied()).collect();
        let fixed = ParamId::all()
            .filter(|id| paired_digits.contains(&id.digit()) && !id.is_definitional())
            .filter(|id| opts.method.includes(id.kind()) && !selection.is_free(*id))
            .map(|id| id.field())
            .collect();
        Report {
            rms_mm: rms(&rows, None, false),
            initial_rms_mm: rms(&start_rows, None, false),
            pairs: pair_reports,
            rods,
            iterations: outcome.iterations,
            converged: outcome.stop.converged(),
            stop: outcome.stop,
            mode: if pairs.len() == 1 { Mode::TwoFinger } else { Mode::Simultaneous },
            method: opts.method,
            singular_ratio: outcome.singular_ratio,
            pressed: params.iter().filter(|p| p.pressed).map(|p| p.name.clone()).collect(),
            params,
            fixed,
            skipped_rows,
            rows,
            well_scale: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rows::choose_rows;
    use crate::select::Method;
    use waldo_hand::SENSOR_COUNT;
    use waldo_hand::{GloveRecord, GloveRow};

    fn rows(pairs: &[Finger], n: usize) -> Vec<GloveRow> {
        (0..n)
            .map(|i| {
                let mut r = GloveRow { pair: Some(pairs[i % pairs.len()]), line: i as u64 + 2, ..Default::default() };
                for k in 0..SENSOR_COUNT {
                    r.record.0[k] = 0.6 * ((i * 7 + k * 3) as f64 * 0.37).sin() + 0.3;
                }
                r
            })
            .collect()
    }

    #[test]
    fn the_well_has_the_errata_scale() {
        // Eq. 4-17, B-16 as corrected (docs/thesis-corrections.md): the corrective residual per point is ((p − p0)/ρ)¹⁰ mm.
        let ids = vec![ParamId::thumb_length(2)];
        let p = HandProfile::default();
        let samples =
            vec![Sample { record: GloveRecord::default(), pair: Finger::Index, line: 0, separation: 0.0 }; 25];
        let fit = Fit::new(samples, ids, &p, &p);
        let rho = ParamId::thumb_length(2).rho();
        let p0 = p.param(ParamId::thumb_length(2));
        let (e, _) = fit.well_row(0, p0 + 0.9 * rho);
        assert!((e / 5.0 - 0.348_678_44).abs() < 1e-6, "{e}");
        let (e, de) = fit.well_row(0, p0 - 1.5 * rho);
        assert!((e / 5.0 - 57.665_04).abs() < 1e-3, "{e}");
        // Its derivative is the derivative of √N·u¹⁰.
        let h = 1e-6;
        let fd = (fit.well_row(0, p0 - 1.5 * rho + h).0 - fit.well_row(0, p0 - 1.5 * rho - h).0) / (2.0 * h);
        assert!((fd - de).abs() < 1e-6 * de.abs(), "{fd} vs {de}");
    }

    #[test]
    fn stacked_jacobian_equals_finite_differences() {
        let pairs = [Finger::Index, Finger::Middle, Finger::Ring];
        let mut data = rows(&pairs, 12);
        // Rod rows too: their residual is the closure less the rod's length.
        for (i, r) in data.iter_mut().enumerate().skip(9) {
            r.separation_mm = Some(20.0 + 10.0 * i as f64);
        }
        let (_, samples, _) = choose_rows(&data, None).unwrap();
        let mut sel = Selection::for_pairs(&pairs, Method::Full);
        sel.free(ParamId::THUMB_GAIN_TR).unwrap();
        let ids = sel.free_ids();
        let mut start = HandProfile::default();
        start.thumb.cross.mctwist_abd = 0.2;
        start.thumb.cross.tr_abd = -0.1;
        let mut fit = Fit::new(samples, ids.clone(), &start, &start);
        let x = fit.x.clone();
        fit.residuals(&x, true, false).unwrap();
        let analytic = fit.jac.clone();
        let h = 1e-6;
        for (c, id) in ids.iter().enumerate() {
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[c] += h;
            xm[c] -= h;
            fit.residuals(&xp, false, true).unwrap();
            let rp = fit.trial_res.clone();
            fit.residuals(&xm, false, true).unwrap();
            let fd = (rp - &fit.trial_res) / (2.0 * h);
            let err = (&fd - analytic.column(c)).amax();
            assert!(err < 1e-5 * (1.0 + fd.amax()), "{id}: |analytic − fd| = {err:e}");
        }
    }
}
