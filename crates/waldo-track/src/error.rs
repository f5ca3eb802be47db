//! Typed errors of the tracker.

use thiserror::Error;

/// Why a tracking step was refused. The state is left as it was before the step.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TrackError {
    /// A glove record value is NaN or infinite (checked at the boundary, as MuJoCo's
    /// `mj_checkPos` does, so that no NaN enters the state).
    #[error("glove sensor {sensor} is not finite ({value})")]
    NonFiniteRecord { sensor: &'static str, value: f64 },
    /// The time step is not a finite positive number.
    #[error("the time step {0} s is not a finite positive number")]
    BadTimeStep(f64),
    /// A commanded fingertip came out non-finite (a profile that maps the record far
    /// outside any posture).
    #[error("the commanded {finger} tip is not finite")]
    NonFiniteTip { finger: &'static str },
    /// A recording's time that goes back: its records cannot be a motion.
    #[error("time {t} s goes back from the previous record's {previous} s (a recording's times must not decrease)")]
    TimeBackwards { t: f64, previous: f64 },
    /// The step produced a non-finite state (a bug guard: never expected).
    #[error("the tracking step produced a non-finite {what}; the previous state is kept")]
    NonFiniteState { what: &'static str },
}
