//! What a calibration reports: the closure of every pair and row, how the fit went, and
//! how far each parameter moved in units of its well radius ρ. Serialises to the JSON
//! of `waldo calibrate --json` (docs/commands.md: `rms_mm`, `pairs`, `iterations`, `converged`, and more) and prints as text.

use std::collections::BTreeMap;
use std::fmt;

use serde::Serialize;
use waldo_hand::Finger;

use crate::select::Method;

/// A parameter is reported as pressed against its well when it sits farther than this
/// from the well centre, in units of ρ (at 0.9ρ the well's corrective residual is
/// 0.9¹⁰ ≈ 0.35 mm per point and rising steeply).
pub const PRESSED_RHO: f64 = 0.9;

/// Which calibration the pairs chose (docs/commands.md, `waldo calibrate`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Mode {
    /// One pair: the two-fingered calibration of Sec. 4.2.1.
    TwoFinger,
    /// Several pairs at once: Sec. 4.2.2.4, Eq. 4-23 / B-21.
    Simultaneous,
}

/// Closure of one pair under the fitted profile.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PairReport {
    /// RMS over the pair's rows of the thumb–pair tip distance (mm).
    pub rms_mm: f64,
    /// Number of rows.
    pub points: usize,
    /// The same RMS under the starting profile (mm).
    pub initial_rms_mm: f64,
    /// The largest distance (mm).
    pub max_mm: f64,
}

/// The rod rows' fit (Figure 4-2): the thumb–pair tip distance less the rod's length.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RodsReport {
    /// RMS over the rod rows of ‖Δd‖ − separation, i.e. of the residual Δd − s·u (mm).
    pub rms_mm: f64,
    pub points: usize,
    /// The same under the starting profile (mm).
    pub initial_rms_mm: f64,
    /// Whether the rods fixed the hand's size ([`crate::CalibOptions::rods_scale`] with
    /// enough of them): the held length and gain fitted, the well scaled.
    pub fix_scale: bool,
}

/// Closure of one row: Δd = d_thumb − d_pair (Eq. 4-2, B-11) under the fitted profile;
/// for a rod row, Δd less the rod along it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RowClosure {
    /// Line of the row in its file (0 when not read from a file).
    pub line: u64,
    pub pair: Finger,
    /// The rod's length, for a separation row.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub separation_mm: Option<f64>,
    /// ‖Δd‖ (mm).
    pub closure_mm: f64,
    /// Δd (mm, base frame).
    pub delta_mm: [f64; 3],
}

/// One free parameter: where it started, where it ended, and where the well is.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParamReport {
    /// Dotted field name (`thumb.gain.mpj`).
    pub name: String,
    pub start: f64,
    pub fitted: f64,
    /// Centre p0 of the potential well.
    pub well: f64,
    /// The well radius ρ.
    pub rho: f64,
    /// (fitted − start) / ρ.
    pub moved_rho: f64,
    /// (fitted − well) / ρ.
    pub from_well_rho: f64,
    /// |from_well_rho| > [`PRESSED_RHO`].
    pub pressed: bool,
}

/// Why the iteration stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Stop {
    /// The closure is zero to rounding (exact data).
    ExactFit,
    /// The relative cost change and the step (in units of ρ) both fell below tolerance.
    Converged,
    /// No step of any damping lowers the cost, and the gradient is negligible: a minimum
    /// to rounding.
    NoFurtherReduction,
    /// No step lowers the cost, but the gradient is not negligible.
    Stuck,
    /// The iteration limit was reached.
    IterationLimit,
    /// The fit converged for each well size, but the size the rods give the well
    /// ([`crate::CalibOptions::rods_scale`]) had not settled within its rounds.
    WellScaleUnsettled,
}

impl std::fmt::Display for Stop {
    /// The name of the JSON report (`iteration-limit`), for messages.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Stop::ExactFit => "exact-fit",
            Stop::Converged => "converged",
            Stop::NoFurtherReduction => "no-further-reduction",
            Stop::Stuck => "stuck",
            Stop::IterationLimit => "iteration-limit",
            Stop::WellScaleUnsettled => "well-scale-unsettled",
        })
    }
}

impl Stop {
    /// Whether the fit counts as converged.
    pub fn converged(self) -> bool {
        matches!(self, Stop::ExactFit | Stop::Converged | Stop::NoFurtherReduction)
    }
}

/// The report of one calibration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// RMS over the pinch rows of the thumb–pair tip distance under the fitted profile
    /// (mm; docs/commands.md).
    pub rms_mm: f64,
    /// The same under the starting profile (mm).
    pub initial_rms_mm: f64,
    /// Per pair with pinch rows, keyed by finger name.
    pub pairs: BTreeMap<String, PairReport>,
    /// The rod rows (rows with `separation_mm`), if any: fitted as distance less rod.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rods: Option<RodsReport>,
    /// Outer iterations: each one Jacobian and one accepted (or finally refused) damped
    /// Gauss–Newton step, however many λ it tried.
    pub iterations: usize,
    pub converged: bool,
    pub stop: Stop,
    pub mode: Mode,
    pub method: Method,
    /// Smallest over largest singular value of the scaled data Jacobian at the start
    /// (the conditioning of the recording for the free parameters).
    pub singular_ratio: f64,
    /// The free parameters, in profile order.
    pub params: Vec<ParamReport>,
    /// The parameters held at their starting values although their digit was paired.
    pub fixed: Vec<String>,
    /// Names of the parameters pressed against their well.
    pub pressed: Vec<String>,
    /// Rows of the recording that were not used (no pair, or a pair not asked for).
    pub skipped_rows: usize,
    /// Every used row's closure, in file order.
    pub rows: Vec<RowClosure>,
    /// The factor on the well centre's lengths found from the rods
    /// ([`crate::CalibOptions::rods_scale`]): about the hand's size against the centre's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub well_scale: Option<f64>,
}

impl Report {
    /// The report as one JSON value.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(self).expect("a report serialises (its numbers are finite)")
    }
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mode = match self.mode {
            Mode::TwoFinger => "two-finger (Sec. 4.2.1)",
            Mode::Simultaneous => "simultaneous (Sec. 4.2.2.4)",
        };
        writeln!(f, "calibration: {mode}, method {}", self.method.name())?;
        writeln!(
            f,
            "RMS closure {:.3} mm (start {:.3} mm); {} iterations, {}",
            self.rms_mm,
            self.initial_rms_mm,
            self.iterations,
            if self.converged { "converged".to_string() } else { format!("NOT converged ({})", self.stop) }
        )?;
        for (name, p) in &self.pairs {
            writeln!(
                f,
                "  {name:<7} {:>4} points  RMS {:>7.3} mm  max {:>7.3} mm  (start RMS {:.3} mm)",
                p.points, p.rms_mm, p.max_mm, p.initial_rms_mm
            )?;
        }
        if let Some(r) = &self.rods {
            writeln!(
                f,
                "  rods    {:>4} points  RMS {:>7.3} mm of distance less rod  (start RMS {:.3} mm)",
                r.points, r.rms_mm, r.initial_rms_mm
            )?;
        }
        if self.skipped_rows > 0 {
            writeln!(f, "  {} rows without a used pair were skipped", self.skipped_rows)?;
        }
        writeln!(f, "scaled Jacobian conditioning (σmin/σmax): {:.2e}", self.singular_ratio)?;
        writeln!(f, "fixed: {}", if self.fixed.is_empty() { "none".into() } else { self.fixed.join(", ") })?;
        writeln!(
            f,
            "{:<24} {:>11} {:>11} {:>7} {:>9} {:>9}",
            "parameter", "start", "fitted", "rho", "moved/ρ", "well/ρ"
        )?;
        let mut order: Vec<&ParamReport> = self.params.iter().collect();
        order.sort_by(|a, b| b.moved_rho.abs().total_cmp(&a.moved_rho.abs()));
        for p in order {
            writeln!(
                f,
                "{:<24} {:>11.5} {:>11.5} {:>7.2} {:>+9.3} {:>+9.3}{}",
                p.name,
                p.start,
                p.fitted,
                p.rho,
                p.moved_rho,
                p.from_well_rho,
                if p.pressed { "  pressed against the well" } else { "" }
            )?;
        }
        if !self.pressed.is_empty() {
            writeln!(
                f,
                "warning: {} parameter(s) pressed against the well (|p − p0| > {PRESSED_RHO}ρ): {}",
                self.pressed.len(),
                self.pressed.join(", ")
            )?;
        }
        Ok(())
    }
}
