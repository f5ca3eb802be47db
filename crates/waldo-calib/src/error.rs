//! Typed errors of the calibration. Each message is one line; a fit that fails with one
//! of these produced no profile.

use thiserror::Error;
use waldo_hand::{Finger, HandError};

/// Why a calibration (or a separation test) could not be done.
#[derive(Debug, Error)]
pub enum CalibError {
    /// The starting profile, the well centre or a fitted step is not a usable profile.
    #[error("{what} profile: {source}")]
    Profile {
        what: &'static str,
        #[source]
        source: HandError,
    },
    /// No row of the recording names a `pair`.
    #[error("the recording has no row with a `pair` (index, middle or ring), so there is nothing to calibrate")]
    NoPairs,
    /// A pair was asked for but the recording has no row of it.
    #[error("the {pair} pair was asked for, but the recording has no row with pair `{pair}`")]
    PairMissing { pair: Finger },
    /// The little finger is not calibrated (Sec. 4.2.2: it has no palmar arch and no
    /// absolute abduction sensor).
    #[error("line {line}: pair `pinky`: the little finger is not calibrated (thesis Sec. 4.2.2: no palmar-arch and no absolute abduction sensor); pairs are index, middle or ring")]
    PinkyPair { line: u64 },
    /// A parameter named in `--fix`/`--free` cannot be used so.
    #[error("parameter `{name}`: {why}")]
    BadParam { name: String, why: String },
    /// Fewer rows than the free parameters need.
    #[error("too few rows: {rows} paired rows for {free} free parameters (at least {needed} are needed, 3 equations per row)")]
    TooFewRows { rows: usize, free: usize, needed: usize },
    /// The selection leaves nothing to fit.
    #[error("no parameter is free to fit")]
    NothingFree,
    /// The recording cannot determine the free parameters: the poses are too alike, or a
    /// free parameter does not affect the tips of the recorded pairs.
    #[error("degenerate recording: the poses do not determine the free parameters (smallest/largest singular value of the scaled Jacobian {ratio:.1e}; weakest direction mostly {weakest}); record more varied poses or fix those parameters")]
    Degenerate { ratio: f64, weakest: String },
    /// The model gave a non-finite tip for the starting profile.
    #[error("the {what} profile gives non-finite fingertips on line {line} of the recording")]
    NonFinite { what: &'static str, line: u64 },
    /// The iteration limit was reached without any reduction of the cost.
    #[error("the fit made no progress in {iterations} iterations (RMS closure stays {rms_mm:.3} mm)")]
    NoProgress { iterations: usize, rms_mm: f64 },
    /// The separation test found no row with a `separation_mm`.
    #[error("the recording has no row with a `separation_mm` value, so there is no separation to test")]
    NoSeparations,
}
