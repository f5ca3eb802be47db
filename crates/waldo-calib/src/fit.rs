//! The closed-loop fit (Sec. 4.2, Appendix B).
//!
//! For each row n the thumb tip should meet its pair's tip; the residual is
//! Δd_n = d_T − d_f (Eq. 4-2, B-11), whose parameter Jacobian is Ĵ_T − Ĵ_f (B-14) over
//! the free parameters. Every free parameter also has a potential-well row (Eq. 4-17,
//! B-16, scaled per ERRATA): residual √N·((p_i − p0_i)/ρ_i)¹⁰ mm, so that each point
//! feels ((p0_i − p_i)/ρ_i)¹⁰ mm of correction whatever N. Both are stacked (Eq. 4-18,
//! 4-23, B-21) and minimised by Gauss–Newton steps with Marquardt's damping: the step
//! solves (CᵀC + λW) Δp = −Cᵀe (ERRATA's Eq. 4-22), W_ii = (max over rows of
//! ‖∂Δd/∂p_i‖)² (ERRATA's Eq. 4-19), by QR, never by an inverse. A step that does not
//! lower the cost, or that moves a parameter by more than a fraction of its ρ in one go,
//! is refused and λ raised (the adaptive step reduction of Sec. 4.2.1.3).

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use waldo_hand::{
    forward_kinematics_record, tip_param_jacobian, Finger, GloveRecord, GloveRow, HandData, HandModel, HandProfile,
    ParamId,
};

use crate::error::CalibError;
use crate::qr::{damped_solve, householder_in_place, DampedScratch};
use crate::report::{Mode, PairReport, ParamReport, Report, RodsReport, RowClosure, Stop, PRESSED_RHO};
use crate::select::{Method, Selection};

/// The exponent m of the potential well (Eq. 4-17 with m = 10, B-16).
const WELL_POWER: i32 = 10;

/// The Gauss–Newton row of the well, (e + e′Δ)², models the well's cost e² = N·u²⁰ with
/// curvature 2e′² = 200·N·u¹⁸/ρ², but its true curvature is 380·N·u¹⁸/ρ². The well is
/// separable, so its exact second-order model costs nothing: the row (e/k + k·e′Δ)²
/// with k² = 19/10 has the true gradient 2ee′ and the true curvature. Near a well wall
/// the plain Gauss–Newton row overshoots and the steps oscillate (about twice as many
/// iterations on noisy data); the minimum sought is the same.
const NEWTON_WELL_RESIDUAL: f64 = 0.725_476_250_110_011_6; // sqrt(10/19)

/// Options of a calibration. `Default` is the thesis's full calibration with the pairs
/// present, the well centred on the starting profile.
#[derive(Debug, Clone, PartialEq)]
pub struct CalibOptions {
    /// Which kinds of parameter to fit (default: full).
    pub method: Method,
    /// The pairs to calibrate; `None` = every pair present in the recording. A pair
    /// asked for must have rows; rows of other pairs are skipped.
    pub pairs: Option<Vec<Finger>>,
    /// Parameters to hold at their starting values, on top of the method's defaults.
    pub fix: Vec<ParamId>,
    /// Parameters to fit although the defaults hold them (applied after `fix`).
    pub free: Vec<ParamId>,
    /// Centre p0 of the potential well; `None` = the starting profile.
    pub well: Option<HandProfile>,
    /// Iteration limit (outer iterations, see [`Report::iterations`]).
    pub max_iterations: usize,
    /// Largest change of any parameter in one step, in units of its ρ.
    pub max_step_rho: f64,
    /// Converged when an accepted step lowers the cost by less than this fraction ...
    pub cost_tolerance: f64,
    /// ... and moves no parameter by more than this, in units of ρ.
    pub step_tolerance_rho: f64,
    /// A recording whose scaled Jacobian has σmin/σmax below this is degenerate.
    pub degenerate_ratio: f64,
    /// Rows with a `separation_mm` (rods of known length, Figure 4-2) fix the hand's
    /// scale, which pinches alone cannot see. With this set and rod rows present:
    /// - the length and the gain held against the trivial solutions (the index's L1
    ///   and the thumb's TR gain by default) are fitted too: rods of several lengths
    ///   rule out both the zero-length hand and the frozen one;
    /// - the well's lengths and knuckle offsets (base_z) follow the hand's size: they
    ///   are the well centre's, scaled by the factor s that best maps them onto the
    ///   fitted lengths (least squares in units of ρ), s found again after each fit
    ///   until it settles. The relative bone lengths vary little between people (Sec.
    ///   4.2.1.1), the size a great deal (a hand 13 % larger than the defaults has
    ///   bones 1–1.5 ρ longer), so a well held at the defaults' size pulls a large hand
    ///   toward a small one.
    ///
    /// This needs [`MIN_SCALE_ROD_ROWS`] rod rows at [`MIN_SCALE_ROD_LENGTHS`] lengths
    /// or more (with fewer, the rods are fitted as rows and the guards stay held); an
    /// explicit well centre ([`CalibOptions::well`]) is not rescaled; the factor stays
    /// within [`WELL_SCALE_RANGE`]; the rounds share one iteration budget, and a factor
    /// that has not settled within them is reported as not converged
    /// ([`Stop::WellScaleUnsettled`]).
    ///
    /// Off by default, so that the default held parameters and the well are the spec's
    /// whatever the recording holds (`waldo calibrate --rods` sets it).
    pub rods_scale: bool,
}

/// Rounds of (well size, then profile) at most.
const MAX_ROUNDS: usize = 12;

/// The fewest rod rows, and distinct rod lengths, that [`CalibOptions::rods_scale`]
/// takes to fix the hand's size. With fewer, nothing stops the fit from trading the
/// pinches against a handful of rods: a single rod row, both guards free and the well
/// following, shrank a hand to a quarter of its size. The thesis's rod test has 300
/// rows at five lengths (Figure 4-2).
pub const MIN_SCALE_ROD_ROWS: usize = 20;
pub const MIN_SCALE_ROD_LENGTHS: usize = 2;

/// The range of the well's size factor (adult hands span about ±25 %).
pub const WELL_SCALE_RANGE: (f64, f64) = (0.7, 1.4);

/// Whether the rod rows among `used` are enough to fix the hand's size.
fn rods_fix_scale(used: &[Sample]) -> bool {
    let mut lengths: Vec<f64> = used.iter().filter(|s| s.separation > 0.0).map(|s| s.separation).collect();
    let rows = lengths.len();
    lengths.sort_by(f64::total_cmp);
    lengths.dedup_by(|a, b| (*a - *b).abs() < 0.5);
    rows >= MIN_SCALE_ROD_ROWS && lengths.len() >= MIN_SCALE_ROD_LENGTHS
}

impl Default for CalibOptions {
    fn default() -> Self {
        CalibOptions {
            method: Method::Full,
            pairs: None,
            fix: Vec::new(),
            free: Vec::new(),
            well: None,
            max_iterations: 200,
            max_step_rho: 0.5,
            cost_tolerance: 1e-10,
            step_tolerance_rho: 1e-7,
            degenerate_ratio: 1e-8,
            rods_scale: false,
        }
    }
}

/// What the fit reports while it runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Iterations done.
    pub iteration: usize,
    /// Current RMS closure (mm).
    pub rms_mm: f64,
    /// Current damping λ.
    pub lambda: f64,
}

/// A finished calibration: the fitted profile and its report.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    pub profile: HandProfile,
    pub report: Report,
}

/// Calibrate a profile to a recording's paired rows (spec §6 `waldo calibrate`).
pub fn calibrate(rows: &[GloveRow], initial: &HandProfile, opts: &CalibOptions) -> Result<Calibration, CalibError> {
    calibrate_with_progress(rows, initial, opts, &mut |_| {})
}

/// [`calibrate`], calling `progress` after every iteration.
pub fn calibrate_with_progress(
    rows: &[GloveRow],
    initial: &HandProfile,
    opts: &CalibOptions,
    progress: &mut dyn FnMut(Progress),
) -> Result<Calibration, CalibError> {
    initial.validate().map_err(|source| CalibError::Profile { what: "starting", source })?;
    let well = opts.well.unwrap_or(*initial);
    well.validate().map_err(|source| CalibError::Profile { what: "well-centre", source })?;

    let (pairs, used, skipped) = choose_rows(rows, opts.pairs.as_deref())?;
    let mut selection = Selection::for_pairs(&pairs, opts.method);
    // Rods of known length fix the hand's scale, which pinches alone cannot see: the
    // length and gain held against the trivial solutions are then free.
    let rods = opts.rods_scale && rods_fix_scale(&used);
    if rods {
        let [gain, length] = Selection::default_fixed(&pairs);
        if opts.method.includes(waldo_hand::ParamKind::Length) {
            selection.free(length)?;
        }
        if opts.method.includes(waldo_hand::ParamKind::Gain) {
            selection.free(gain)?;
        }
    }
    for id in &opts.fix {
        selection.fix(*id);
    }
    for id in &opts.free {
        selection.free(*id)?;
    }
    let ids = selection.free_ids();
    if ids.is_empty() {
        return Err(CalibError::NothingFree);
    }
    // Each row gives three equations (Δd): at least as many equations as unknowns.
    let needed = ids.len().div_ceil(3);
    if used.len() < needed {
        return Err(CalibError::TooFewRows { rows: used.len(), free: ids.len(), needed });
    }
    let mut fit = Fit::new(used, ids, initial, &well);
    let mut outcome = fit.run(opts, progress)?;
    let mut well = well;
    // An explicit well centre (`--well`) is the user's and stays where it is.
    let scaled = rods && opts.well.is_none() && fit.ids.iter().any(|id| id.kind() == waldo_hand::ParamKind::Length);
    if scaled {
        let centre = well;
        let mut settled = false;
        for _ in 0..MAX_ROUNDS {
            // One iteration budget for all the rounds; a round that did not converge
            // ends the rescaling.
            let left = opts.max_iterations.saturating_sub(outcome.iterations);
            if !outcome.stop.converged() || left == 0 {
                break;
            }
            let (s0, well0) = (fit.well_scale, well);
            fit.well_scale = fit.best_well_scale(&centre);
            if (fit.well_scale - s0).abs() <= 1e-6 {
                fit.well_scale = s0;
                settled = true;
                break;
            }
            well = scaled_well(&centre, fit.well_scale);
            fit.p0 = fit.ids.iter().map(|id| well.param(*id)).collect();
            let round = CalibOptions { max_iterations: left, ..opts.clone() };
            match fit.run(&round, progress) {
                Ok(more) => outcome = Outcome { iterations: outcome.iterations + more.iterations, ..more },
                // No lower cost for the new well: the fit stays where it was, with the
                // well it had.
                Err(CalibError::NoProgress { .. }) => {
                    fit.well_scale = s0;
                    well = well0;
                    fit.p0 = fit.ids.iter().map(|id| well.param(*id)).collect();
                    settled = true;
                    break;
                }
                Err(e) => return Err(e),
            }
        }
        if !settled && outcome.stop.converged() {
            outcome.stop = Stop::WellScaleUnsettled;
        }
    }

    let profile = fit.profile_at(&fit.x);
    let mut report = fit.report(&profile, initial, &well, &pairs, opts, &selection, outcome, skipped);
    report.well_scale = scaled.then_some(fit.well_scale);
    if let Some(r) = report.rods.as_mut() {
        r.fix_scale = rods;
    }
    Ok(Calibration { profile, report })
}

/// The well centre with its lengths and knuckle offsets scaled by `s`.
fn scaled_well(centre: &HandProfile, s: f64) -> HandProfile {
    let mut w = *centre;
    for id in ParamId::all() {
        if matches!(id.kind(), waldo_hand::ParamKind::Length | waldo_hand::ParamKind::BaseZ) {
            w.set_param(id, centre.param(id) * s);
        }
    }
    w
}

/// The pairs to calibrate and the rows that go with them.
fn choose_rows(rows: &[GloveRow], asked: Option<&[Finger]>) -> Result<(Vec<Finger>, Vec<Sample>, usize), CalibError> {
    let present: Vec<Finger> =
        Finger::PARALLEL.into_iter().filter(|f| rows.iter().any(|r| r.pair == Some(*f))).collect();
    let pairs: Vec<Finger> = match asked {
        None => present.clone(),
        Some(a) => {
            for f in a {
                if *f == Finger::Thumb {
                    return Err(CalibError::BadParam {
                        name: "thumb".into(),
                        why: "the thumb is in every pair; pairs are index, middle or ring".into(),
                    });
                }
                if !present.contains(f) {
                    return Err(CalibError::PairMissing { pair: *f });
                }
            }
            Finger::PARALLEL.into_iter().filter(|f| a.contains(f)).collect()
        }
    };
    if pairs.contains(&Finger::Pinky) {
        let line = rows.iter().find(|r| r.pair == Some(Finger::Pinky)).map_or(0, |r| r.line);
        return Err(CalibError::PinkyPair { line });
    }
    if pairs.is_empty() {
        return Err(CalibError::NoPairs);
    }
    let used: Vec<Sample> = rows
        .iter()
        .filter_map(|r| match r.pair {
            Some(f) if pairs.contains(&f) => {
                Some(Sample { record: r.record, pair: f, line: r.line, separation: r.separation_mm.unwrap_or(0.0) })
            }
            _ => None,
        })
        .collect();
    let skipped = rows.len() - used.len();
    Ok((pairs, used, skipped))
}

/// What is not finite about the thumb–`pair` closure of one record under `model` (a
/// fingertip, the closure, or the closure being too large to square), or `None`. Leaves
/// the record's forward kinematics in `data`.
pub(crate) fn non_finite_closure(
    model: &HandModel,
    data: &mut HandData,
    record: &GloveRecord,
    pair: Finger,
) -> Option<String> {
    forward_kinematics_record(model, data, record);
    for f in [Finger::Thumb, pair] {
        if !data.tip(f).iter().all(|v| v.is_finite()) {
            return Some(format!("a non-finite {} fingertip", f.name()));
        }
    }
    let d = data.tip(Finger::Thumb) - data.tip(pair);
    if !d.iter().all(|v| v.is_finite()) {
        return Some(format!("a non-finite thumb–{} closure", pair.name()));
    }
    if !d.norm_squared().is_finite() {
        return Some(format!("a thumb–{} closure too large to square ({:.1e} mm)", pair.name(), d.amax()));
    }
    None
}

/// Where a row is, for messages: its line of the recording, or (a row not read from a
/// file) its place among the rows used.
pub(crate) fn row_place(line: u64, k: usize) -> String {
    if line > 0 {
        format!("on line {line} of the recording")
    } else {
        format!("in row {} of those used (it has no line in a file)", k + 1)
    }
}

#[derive(Debug, Clone, Copy)]
struct Sample {
    record: GloveRecord,
    pair: Finger,
    line: u64,
    /// The known thumb–pair separation (mm): 0 for a pinch, a rod's length in a
    /// separation row (Figure 4-2), which makes the hand's scale observable.
    separation: f64,
}

impl Sample {
    /// The row's residual from the closure Δd = d_T − d_f: Δd itself for a pinch, and
    /// Δd − s·Δd/‖Δd‖ (the closure less the rod) for a rod of length s; with the
    /// matrix that maps ∂Δd to ∂residual, I − (s/‖Δd‖)(I − u uᵀ), u = Δd/‖Δd‖.
    #[inline]
    fn residual(&self, d: &Vector3<f64>) -> (Vector3<f64>, Option<Matrix3<f64>>) {
        let r = d.norm();
        if self.separation == 0.0 || r == 0.0 {
            return (*d, None);
        }
        let u = d / r;
        let k = self.separation / r;
        (d - u * self.separation, Some(Matrix3::identity() * (1.0 - k) + u * u.transpose() * k))
    }
}

/// How the iteration ended.
#[derive(Debug, Clone, Copy)]
struct Outcome {
    iterations: usize,
    stop: Stop,
    singular_ratio: f64,
}

/// The state of one fit: the data, the free parameters and every buffer the iterations
/// reuse (model and data apart: a new `HandModel` per trial, one `HandData`).
struct Fit {
    samples: Vec<Sample>,
    ids: Vec<ParamId>,
    rho: Vec<f64>,
    /// Starting profile: the fixed parameters keep its values.
    base: HandProfile,
    /// Well centre p0 of each free parameter.
    p0: Vec<f64>,
    /// Current free parameter values.
    x: Vec<f64>,
    /// Column of each ParamId in the Jacobian, or usize::MAX when fixed.
    col_of: [usize; ParamId::COUNT],
    sqrt_n: f64,
    data: HandData,
    /// Data Jacobian (3N × n), scaled and factored in place each iteration.
    jac: DMatrix<f64>,
    /// Data residual Δd (3N), then −Qᵀ Δd after the factorisation.
    res: DVector<f64>,
    /// Trial residuals.
    trial_res: DVector<f64>,
    /// Marquardt scale w_i = max over rows of ‖∂Δd_n/∂p_i‖ (running maximum).
    w: Vec<f64>,
    /// The factor on the well centre's lengths (1 unless rods scale it).
    well_scale: f64,
}

impl Fit {
    fn new(samples: Vec<Sample>, ids: Vec<ParamId>, initial: &HandProfile, well: &HandProfile) -> Self {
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

    fn profile_at(&self, x: &[f64]) -> HandProfile {
        let mut p = self.base;
        for (id, v) in self.ids.iter().zip(x) {
            p.set_param(*id, *v);
        }
        p
    }

    /// Well residual and its derivative for free parameter i at value v (Eq. 4-17,
    /// ERRATA): e = √N·u¹⁰, de/dp = √N·10·u⁹/ρ with u = (v − p0)/ρ.
    #[inline]
    fn well_row(&self, i: usize, v: f64) -> (f64, f64) {
        let u = (v - self.p0[i]) / self.rho[i];
        let u9 = u.powi(WELL_POWER - 1);
        (self.sqrt_n * u9 * u, self.sqrt_n * WELL_POWER as f64 * u9 / self.rho[i])
    }

    fn well_cost(&self, x: &[f64]) -> f64 {
        (0..x.len()).map(|i| self.well_row(i, x[i]).0.powi(2)).sum()
    }

    /// Data residuals Δd_n = d_T − d_f (B-11) at `x` into `out`; the sum of squares, or
    /// `None` when the profile is unusable (a length ≤ 0) or a tip is not finite.
    fn residuals(&mut self, x: &[f64], jacobian: bool, into_trial: bool) -> Option<f64> {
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

    /// Update the Marquardt scale from the current Jacobian (ERRATA's Eq. 4-19, B-24):
    /// w_i = max over rows of ‖∂Δd_n/∂p_i‖, kept as a running maximum (Moré).
    fn update_scale(&mut self) {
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

    fn run(&mut self, opts: &CalibOptions, progress: &mut dyn FnMut(Progress)) -> Result<Outcome, CalibError> {
        let n = self.ids.len();
        let rows = self.samples.len() as f64;
        let x0 = self.x.clone();
        let Some(mut data_cost) = self.residuals(&x0, true, false) else {
            return Err(self.non_finite_error(&x0, "starting"));
        };
        let mut cost = data_cost + self.well_cost(&self.x);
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
    fn gradient_cosine(&self, dw: &[f64], rw: &[f64]) -> f64 {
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
    fn check_rank(&self, threshold: f64) -> Result<f64, CalibError> {
        let n = self.ids.len();
        let r = self.jac.view((0, 0), (n, n)).upper_triangle();
        let svd = r.svd(false, true);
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
    fn zero_length_behind(&self, v: impl Iterator<Item = f64>) -> Option<String> {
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
    fn non_finite_error(&mut self, x: &[f64], what: &'static str) -> CalibError {
        let profile = self.profile_at(x);
        if let Err(source) = profile.validate() {
            return CalibError::Profile { what, source };
        }
        let model = HandModel::new(profile);
        let mut sum = 0.0f64;
        let mut largest: Option<(f64, usize)> = None;
        for (k, s) in self.samples.iter().enumerate() {
            if let Some(why) = non_finite_closure(&model, &mut self.data, &s.record, s.pair) {
                return CalibError::NonFinite { what, detail: format!("gives {why} {}", row_place(s.line, k)) };
            }
            let closure = self.data.tip(Finger::Thumb) - self.data.tip(s.pair);
            let (d, map) = s.residual(&closure);
            let d2 = d.norm_squared();
            if !d2.is_finite() {
                return CalibError::NonFinite {
                    what,
                    detail: format!(
                        "gives a thumb–{} residual too large to square {}",
                        s.pair.name(),
                        row_place(s.line, k)
                    ),
                };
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
                    return CalibError::NonFinite {
                        what,
                        detail: format!(
                            "gives a non-finite derivative of the thumb–{} closure {}",
                            s.pair.name(),
                            row_place(s.line, k)
                        ),
                    };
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
    fn best_well_scale(&self, centre: &HandProfile) -> f64 {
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
    fn closures(&mut self, profile: &HandProfile) -> Vec<RowClosure> {
        let model = HandModel::new(*profile);
        self.samples
            .iter()
            .map(|s| {
                forward_kinematics_record(&model, &mut self.data, &s.record);
                let (d, _) = s.residual(&(self.data.tip(Finger::Thumb) - self.data.tip(s.pair)));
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
    fn report(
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
        // The pinch rows' closure is the thumb–pair tip distance (spec §6); a rod row's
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
    use waldo_hand::SENSOR_COUNT;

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
        // ERRATA (Eq. 4-17, B-16): the corrective residual per point is ((p − p0)/ρ)¹⁰ mm.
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
