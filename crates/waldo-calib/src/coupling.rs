//! The glove's abduction–flexion coupling fitted with the hand (`docs/hand.md`,
//! "Glove coupling"; `waldo calibrate --coupling`).
//!
//! A CyberGlove's abduction sensors sit between the knuckles and bend with them: each
//! reads part of the flexion beside it, which the linear sensor model of Eq. 4-10 has no
//! term for. [`waldo_hand::GloveCoupling`] gives each abduction sensor a coefficient c
//! on the mean raw MPJ value of its neighbours. The closures see it: a thumb–finger pinch
//! whose abduction is misread by c·MPJ closes worse the more the finger flexes.
//!
//! The coefficients are not entries of the parameter vector p (B-1), whose layout the
//! profile and its reports share; they are fitted around the calibration by block
//! rounds: one Gauss–Newton step of the joint problem in (p, c) over the same residuals
//! the calibration fits (pinch closures Δd, rods ‖Δd‖ − s), of which the step on c is
//! kept, with c in a potential well of radius ρ about 0 (as Eq. 4-17 holds p about p0);
//! then the hand calibrated again from the same start with the new c. A round that
//! does not lower the RMS closure ends the fit with the last better one.

use nalgebra::{DMatrix, DVector, Vector3};
use serde::Serialize;
use waldo_hand::{
    forward_kinematics_record, tip_param_jacobian, Finger, GloveCoupling, GloveRow, HandData, HandModel, HandProfile,
    ParamId,
};

use crate::error::CalibError;
use crate::fit::{calibrate, selection_for, CalibOptions, Calibration};
use crate::report::Report;
use crate::rows::{choose_rows, Sample};

/// Options of the coupling fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CouplingOptions {
    /// Rounds (a step on c, then the hand) at most.
    pub rounds: usize,
    /// The well radius of every coefficient about 0 (raw units per raw unit).
    pub rho: f64,
    /// Stop when no coefficient moves by more than this in a round.
    pub tolerance: f64,
}

impl Default for CouplingOptions {
    fn default() -> Self {
        CouplingOptions { rounds: 3, rho: 0.25, tolerance: 1e-3 }
    }
}

/// What the coupling fit did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CouplingReport {
    /// The fitted coefficients, by abduction sensor.
    pub coupling: GloveCoupling,
    /// Rounds run (accepted or not).
    pub rounds: usize,
    /// RMS closure of the calibration without coupling, and with the fitted one (mm).
    pub linear_rms_mm: f64,
    pub rms_mm: f64,
    /// Whether the coefficients settled within the rounds.
    pub settled: bool,
}

/// The JSON report of a calibration (`waldo calibrate --json`, without `out`): the
/// report's own, with the coupling fit's under `coupling` when there was one.
pub fn report_json(report: &Report, coupling: Option<&CouplingReport>) -> serde_json::Value {
    let mut v = report.to_json();
    if let Some(c) = coupling {
        v["coupling"] = serde_json::to_value(c).expect("a coupling report serialises");
    }
    v
}

/// Calibrate a profile and the glove's coupling together (see the module's header). The
/// profile's own coupling in `initial` is the starting point of c.
pub fn calibrate_coupled(
    rows: &[GloveRow],
    initial: &HandProfile,
    opts: &CalibOptions,
    copts: &CouplingOptions,
) -> Result<(Calibration, CouplingReport), CalibError> {
    if !(copts.rho.is_finite() && copts.rho > 0.0 && copts.tolerance.is_finite() && copts.tolerance >= 0.0) {
        return Err(CalibError::BadParam {
            name: "coupling".into(),
            why: format!("the well radius must be positive and the tolerance not negative ({copts:?})"),
        });
    }
    let (pairs, used, _) = choose_rows(rows, opts.pairs.as_deref())?;
    let ids = selection_for(&pairs, &used, opts)?.0.free_ids();
    let mut best = calibrate(rows, initial, opts)?;
    let linear_rms_mm = best.report.rms_mm;
    let mut c = initial.coupling.as_array();
    let (mut rounds, mut settled) = (0, false);
    for _ in 0..copts.rounds {
        rounds += 1;
        let Some(step) = coupling_step(&used, &best.profile, &ids, copts.rho) else { break };
        let next_c: [f64; 4] =
            std::array::from_fn(|k| (c[k] + step[k]).clamp(-waldo_hand::MAX_COUPLING, waldo_hand::MAX_COUPLING));
        let moved = (0..4).map(|k| (next_c[k] - c[k]).abs()).fold(0.0, f64::max);
        let start = HandProfile { coupling: GloveCoupling::from_array(next_c), ..*initial };
        let next = calibrate(rows, &start, opts)?;
        if !(next.report.rms_mm < best.report.rms_mm) {
            settled = moved <= copts.tolerance;
            break;
        }
        best = next;
        c = next_c;
        if moved <= copts.tolerance {
            settled = true;
            break;
        }
    }
    let report =
        CouplingReport { coupling: best.profile.coupling, rounds, linear_rms_mm, rms_mm: best.report.rms_mm, settled };
    Ok((best, report))
}

/// The stacked residuals of the rows under a profile (each row's three entries, as the
/// calibration fits them); `None` when one is not finite.
fn residuals(samples: &[Sample], profile: &HandProfile, data: &mut HandData) -> Option<DVector<f64>> {
    let model = HandModel::new(*profile);
    let mut r = DVector::zeros(3 * samples.len());
    for (i, s) in samples.iter().enumerate() {
        forward_kinematics_record(&model, data, &s.record);
        let d: Vector3<f64> = data.tip(Finger::Thumb) - data.tip(s.pair);
        let (e, _) = s.residual(&d);
        if !e.iter().all(|v| v.is_finite()) {
            return None;
        }
        r.fixed_rows_mut::<3>(3 * i).copy_from(&e);
    }
    Some(r)
}

/// One Gauss–Newton step of the joint problem in (the calibration's free parameters, c),
/// of which only the step on c is kept (the hand is then fitted again by the
/// calibration itself): the step on c accounts for what the free parameters would
/// absorb of it, where a step with the hand held would not (variable projection). The
/// residuals' Jacobian in p is the calibration's own (`tip_param_jacobian`, Eq. 4-11..
/// 4-14), in c by central differences; the free parameters are damped at 1/ρ_p², the
/// coefficients held in their well (c/ρ)².
fn coupling_step(samples: &[Sample], profile: &HandProfile, ids: &[ParamId], rho: f64) -> Option<[f64; 4]> {
    let mut data = HandData::new();
    let r0 = residuals(samples, profile, &mut data)?;
    let c = profile.coupling.as_array();
    let (np, n) = (ids.len(), ids.len() + 4);
    let mut j = DMatrix::zeros(r0.len(), n);
    // In p: the closure's columns mapped as the row's residual is.
    let model = HandModel::new(*profile);
    let col_of: std::collections::HashMap<ParamId, usize> = ids.iter().enumerate().map(|(i, id)| (*id, i)).collect();
    for (i, s) in samples.iter().enumerate() {
        forward_kinematics_record(&model, &mut data, &s.record);
        let d: Vector3<f64> = data.tip(Finger::Thumb) - data.tip(s.pair);
        let (_, map) = s.residual(&d);
        for (f, sign) in [(Finger::Thumb, 1.0), (s.pair, -1.0)] {
            for (id, col) in tip_param_jacobian(&model, &data, &s.record, f).iter() {
                if let Some(&k) = col_of.get(&id) {
                    let v = map.map_or(col, |m| m * col) * sign;
                    for r in 0..3 {
                        j[(3 * i + r, k)] += v[r];
                    }
                }
            }
        }
    }
    // In c: central differences.
    const H: f64 = 1e-4;
    for k in 0..4 {
        let at = |d: f64, data: &mut HandData| {
            let mut cc = c;
            cc[k] += d;
            residuals(samples, &HandProfile { coupling: GloveCoupling::from_array(cc), ..*profile }, data)
        };
        let (rp, rm) = (at(H, &mut data)?, at(-H, &mut data)?);
        j.set_column(np + k, &((rp - rm) / (2.0 * H)));
    }
    let mut a = j.transpose() * &j;
    let mut g = j.transpose() * &r0;
    for (i, id) in ids.iter().enumerate() {
        a[(i, i)] += 1.0 / (id.rho() * id.rho());
    }
    let w = 1.0 / (rho * rho);
    for k in 0..4 {
        a[(np + k, np + k)] += w;
        g[np + k] += w * c[k];
    }
    let step = a.cholesky()?.solve(&(-g));
    let dc = [step[np], step[np + 1], step[np + 2], step[np + 3]];
    dc.iter().all(|v| v.is_finite()).then_some(dc)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Perfect pinch rows of a coupled glove (`synth`: exact closed chains recorded
    /// through `truth`'s sensor model, its coupling included), `n` per pair.
    fn coupled_rows(truth: &HandProfile, n: usize) -> Vec<GloveRow> {
        let pairs = [Finger::Index, Finger::Middle, Finger::Ring];
        let opts = crate::synth::SynthOptions { rows_per_pair: n, ..Default::default() };
        crate::synth::pinch_recording(truth, &pairs, &opts).rows
    }

    /// On perfect data from a coupled glove the fit finds the coupling: the closure falls
    /// from millimetres to nearly nothing and the coefficients approach the truth.
    #[test]
    fn the_fit_finds_a_known_coupling_on_perfect_data() {
        let truth =
            HandProfile { coupling: GloveCoupling::from_array([0.08, 0.1, -0.06, 0.05]), ..HandProfile::default() };
        let rows = coupled_rows(&truth, 50);
        // Offsets and gains fitted, the true lengths given: the coupling is then the one
        // thing the linear model lacks.
        let opts = CalibOptions { method: crate::Method::Gains, ..CalibOptions::default() };
        let (fit, report) =
            calibrate_coupled(&rows, &truth_without_coupling(&truth), &opts, &CouplingOptions::default())
                .expect("the coupled fit runs");
        eprintln!("{report:?}");
        assert!(report.linear_rms_mm > 1.0, "the coupling shows in the linear fit: {}", report.linear_rms_mm);
        assert!(report.rms_mm < 0.2 * report.linear_rms_mm, "{report:?}");
        let c = fit.profile.coupling.as_array();
        // The thumb's and the middle–index coefficients show most in thumb–finger closures.
        assert!((c[0] - 0.08).abs() < 0.02 && (c[1] - 0.1).abs() < 0.03, "{c:?}");
    }

    fn truth_without_coupling(p: &HandProfile) -> HandProfile {
        HandProfile { coupling: GloveCoupling::default(), ..*p }
    }

    /// A glove without coupling keeps the calibration's own result.
    #[test]
    fn no_coupling_is_found_where_there_is_none() {
        let truth = HandProfile::default();
        let rows = coupled_rows(&truth, 30);
        let opts = CalibOptions { method: crate::Method::Gains, ..CalibOptions::default() };
        let (_, report) = calibrate_coupled(&rows, &truth, &opts, &CouplingOptions::default()).unwrap();
        assert!(report.coupling.as_array().iter().all(|c| c.abs() < 0.01), "{report:?}");
        assert!(report.rms_mm <= report.linear_rms_mm + 1e-12);
    }
}
