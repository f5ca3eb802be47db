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
    /// free parameter does not affect the tips of the recorded pairs. When the weakest
    /// direction lies in a digit whose starting profile has a zero bone length, that
    /// length is the cause and `zero_length` names it (`ring.lengths[2]`).
    #[error("{}", degenerate_message(*ratio, weakest, zero_length.as_deref()))]
    Degenerate { ratio: f64, weakest: String, zero_length: Option<String> },
    /// The model gave something non-finite (a fingertip, a closure, its square or its
    /// derivative) for a profile; `detail` says what and on which row, e.g. `gives a
    /// thumb–index closure too large to square (1.0e200 mm) on line 5 of the recording`.
    #[error("the {what} profile {detail}")]
    NonFinite { what: &'static str, detail: String },
    /// A re-zero cannot be done (no records, a hand not held still).
    #[error("re-zero: {0}")]
    Rezero(String),
    /// The iteration limit was reached without any reduction of the cost.
    #[error("the fit made no progress in {iterations} iterations (RMS closure stays {rms_mm:.3} mm)")]
    NoProgress { iterations: usize, rms_mm: f64 },
    /// The separation test found no row with a `separation_mm`.
    #[error("the recording has no row with a `separation_mm` value, so there is no separation to test")]
    NoSeparations,
}

fn degenerate_message(ratio: f64, weakest: &str, zero_length: Option<&str>) -> String {
    let figures = format!(
        "smallest/largest singular value of the scaled Jacobian {ratio:.1e}; weakest direction mostly {weakest}"
    );
    match zero_length {
        Some(field) => format!(
            "degenerate starting profile: {field} is 0, so the free parameters of that digit are not determined ({figures}); give the bone a length or fix those parameters"
        ),
        None => format!(
            "degenerate recording: the poses do not determine the free parameters ({figures}); record more varied poses or fix those parameters"
        ),
    }
}
