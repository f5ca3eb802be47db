//! # waldo-calib
//!
//! Closed-loop calibration of the hand model to one person (thesis Sec. 4.2 and
//! Appendix B), with no external sensor: the person touches the thumb's tip to a
//! finger's tip and moves while keeping contact; every glove record is then a closed
//! kinematic chain, and the distance between the two modelled tips is the model's error.
//!
//! - [`calibrate`]: fits the free parameters of a [`waldo_hand::HandProfile`] to a
//!   recording's paired rows. One pair (thumb–index) is the two-fingered calibration of
//!   Sec. 4.2.1; several pairs are fitted simultaneously (Sec. 4.2.2.4, Eq. 4-23, B-21).
//!   The fit is Gauss–Newton on the stacked closures Δd = d_T − d_f with a potential
//!   well around p0 (Eq. 4-17, B-16), Marquardt scaling and damping (Eq. 4-19,
//!   4-22) and adaptive step reduction; [`CalibOptions`] chooses the method (offsets,
//!   gains, full), the well centre and the fixed/free parameters ([`Selection`]).
//!   With rods of known length among the rows (`rods_scale`), the hand's size is
//!   observed: nothing need be held, and the well's lengths follow the fitted size.
//! - [`Report`]: RMS closure per pair and per row, iterations, convergence, how far each
//!   parameter moved in units of its well radius ρ, and which ones press against the
//!   well; text via `Display`, JSON via serde.
//! - [`separation`]: the rod test of Figure 4-2 (computed vs known tip separation per
//!   rod, regression slope through the origin).
//! - [`calibrate_coupled`]: the same fit with the glove's abduction–flexion coupling
//!   ([`waldo_hand::GloveCoupling`]) fitted around it.
//! - [`rezero`]: a calibrated profile brought to a later session of the glove from two
//!   recordings of the flat hand (the re-seat and drift shift taken up by the offsets).
//! - `synth` (feature `synth`): simulated calibration recordings from a known hand,
//!   for tests and benchmarks.
//!
//! ```
//! use waldo_calib::{calibrate, CalibOptions};
//! use waldo_hand::{GloveRecording, HandProfile};
//! # fn run(rec: &GloveRecording) -> Result<(), waldo_calib::CalibError> {
//! let fit = calibrate(&rec.rows, &HandProfile::default(), &CalibOptions::default())?;
//! println!("RMS closure {:.2} mm after {} iterations", fit.report.rms_mm, fit.report.iterations);
//! # Ok(()) }
//! ```

pub mod coupling;
pub mod error;
pub mod fit;
mod iteration;
pub mod qr;
pub mod report;
pub mod rezero;
mod rows;
pub mod select;
pub mod separation;
#[cfg(feature = "synth")]
pub mod synth;

pub use coupling::{calibrate_coupled, report_json, CouplingOptions, CouplingReport};
pub use error::CalibError;
pub use fit::{
    calibrate, calibrate_with_progress, CalibOptions, Calibration, Progress, MIN_SCALE_ROD_LENGTHS, MIN_SCALE_ROD_ROWS,
    WELL_SCALE_RANGE,
};
pub use report::{Mode, PairReport, ParamReport, Report, RodsReport, RowClosure, Stop, PRESSED_RHO};
pub use rezero::{rezero, RezeroReport};
pub use select::{parse_param, Method, Selection};
pub use separation::{
    separation_test, RodReport, SeparationFile, SeparationReport, SeparationSeries, MAX_REPORT_FIGURE,
    SEPARATION_FORMAT,
};
