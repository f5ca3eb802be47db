//! The closed-loop fit (Sec. 4.2, Appendix B).
//!
//! For each row n the thumb tip should meet its pair's tip; the residual is
//! Δd_n = d_T − d_f (Eq. 4-2, B-11), whose parameter Jacobian is Ĵ_T − Ĵ_f (B-14) over
//! the free parameters. Every free parameter also has a potential-well row (Eq. 4-17,
//! B-16, scaled as docs/thesis-corrections.md derives): residual √N·((p_i − p0_i)/ρ_i)¹⁰ mm, so that each point
//! feels ((p0_i − p_i)/ρ_i)¹⁰ mm of correction whatever N. Both are stacked (Eq. 4-18,
//! 4-23, B-21) and minimised by Gauss–Newton steps with Marquardt's damping: the step
//! solves (CᵀC + λW) Δp = −Cᵀe (Eq. 4-22 corrected), W_ii = (max over rows of
//! ‖∂Δd/∂p_i‖)² (Eq. 4-19 corrected), by QR, never by an inverse. A step that does not
//! lower the cost, or that moves a parameter by more than a fraction of its ρ in one go,
//! is refused and λ raised (the adaptive step reduction of Sec. 4.2.1.3).

use waldo_hand::{Finger, GloveRow, HandProfile, ParamId};

use crate::error::CalibError;
use crate::iteration::{Fit, Outcome};
use crate::report::{Report, Stop};
use crate::rows::{choose_rows, Sample};
use crate::select::{Method, Selection};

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
    /// Off by default, so that the default held parameters and the well are those of docs/commands.md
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

/// Calibrate a profile to a recording's paired rows (`waldo calibrate`, docs/commands.md).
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
    let (selection, rods) = selection_for(&pairs, &used, opts)?;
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

/// The parameters a calibration of these rows fits, and whether the rods fix the scale.
pub(crate) fn selection_for(
    pairs: &[Finger],
    used: &[Sample],
    opts: &CalibOptions,
) -> Result<(Selection, bool), CalibError> {
    let mut selection = Selection::for_pairs(pairs, opts.method);
    // Rods of known length fix the hand's scale, which pinches alone cannot see: the
    // length and gain held against the trivial solutions are then free.
    let rods = opts.rods_scale && rods_fix_scale(used);
    if rods {
        let [gain, length] = Selection::default_fixed(pairs);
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
    Ok((selection, rods))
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
